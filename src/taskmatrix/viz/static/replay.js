// taskmatrix HTML replay: a recorded run drawn with three.js, from disk, with no server and no
// network. The page embeds two JSON documents written by taskmatrix.viz.replay:
// - script#three-js: the vendored three.js (its two ES module files, deflated), imported here
//   from blob URLs;
// - script#taskmatrix-data: meshes (the robot's geometry objects, the scene's bodies), pose
//   tracks (a position and a quaternion per tick, computed by Pinocchio in Python: the robot's
//   oMg, the bodies' recorded poses), states, messages, targets and hand paths.
// This script does no kinematics: it puts each mesh at the pose its track gives for the tick.
// window.taskmatrixReplay exposes setTick, placed, project, ... for tests.
"use strict";
(function () {
  const DATA = JSON.parse(document.getElementById("taskmatrix-data").textContent);
  const $ = (id) => document.getElementById(id);

  // ---------------------------------------------------------------- decoding
  function b64bytes(text) {
    const bin = atob(text);
    const out = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; i++) out[i] = bin.charCodeAt(i);
    return out;
  }
  async function inflate(text) {
    const stream = new Blob([b64bytes(text)]).stream().pipeThrough(new DecompressionStream("deflate"));
    return new Uint8Array(await new Response(stream).arrayBuffer());
  }
  async function blob(spec) {  // {dtype, data}
    const bytes = await inflate(spec.data);
    const buf = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength);
    if (spec.dtype === "float32") return new Float32Array(buf);
    if (spec.dtype === "uint16") return new Uint16Array(buf);
    if (spec.dtype === "uint32") return new Uint32Array(buf);
    throw new Error("unknown dtype " + spec.dtype);
  }
  // Pose tracks (taskmatrix.viz.replay.encode_tracks): stored columns, each the `order`-th
  // differences over ticks of integer multiples of `step`, as zigzag LEB128 bytes; number c
  // of track k is stored column columns[7 k + c]. Out: pose number c of track k at tick t is
  // out[(k * T + t) * 7 + c], the numbers being x y z qx qy qz qw.
  function decodeTracks(spec, bytes, T) {
    const K = spec.n, columns = spec.columns, stored = columns.reduce((a, c) => Math.max(a, c + 1), 0);
    const values = new Float64Array(stored * T), sums = new Float64Array(spec.order);
    let i = 0;
    for (let s = 0; s < stored; s++) {
      sums.fill(0);
      for (let t = 0; t < T; t++) {
        let z = 0, scale = 1, b;
        do { b = bytes[i++]; z += (b & 127) * scale; scale *= 128; } while (b & 128);
        let v = (z % 2 === 1) ? -(z + 1) / 2 : z / 2;
        for (let o = 0; o < spec.order; o++) { sums[o] += v; v = sums[o]; }
        values[s * T + t] = v * spec.step;
      }
    }
    if (i !== bytes.length) throw new Error("pose tracks: " + (bytes.length - i) + " bytes left over");
    const out = new Float32Array(K * T * 7);
    for (let k = 0; k < K; k++) for (let c = 0; c < 7; c++) {
      const from = columns[k * 7 + c] * T;
      for (let t = 0; t < T; t++) out[(k * T + t) * 7 + c] = values[from + t];
    }
    return out;
  }
  async function loadThree() {  // the vendored three.js, as ES modules from blob URLs
    const lib = JSON.parse($("three-js").textContent);
    const text = async (b64) => new TextDecoder().decode(await inflate(b64));
    const url = (code) => URL.createObjectURL(new Blob([code], { type: "text/javascript" }));
    const core = url(await text(lib.core));
    const parts = (await text(lib.module)).split('"./three.core.min.js"');
    if (parts.length < 2) throw new Error("three.module.min.js does not import three.core.min.js");
    return import(url(parts.join(JSON.stringify(core))));
  }

  // ---------------------------------------------------------------- state
  const state = { tick: 0, playing: false, speed: 1, ready: false, camera: null, robotVisible: true };
  let THREE = null, renderer = null, scene = null, camera = null, robotGroup = null;
  let T = 0, times = null, poses = null;
  const robot = [], bodies = [], targets = [], paths = [];

  function place(object, track, tick) {
    const o = (track * T + tick) * 7;
    object.position.set(poses[o], poses[o + 1], poses[o + 2]);
    object.quaternion.set(poses[o + 3], poses[o + 4], poses[o + 5], poses[o + 6]).normalize();
  }
  function hiddenAt(body, tick) { return body.hidden.some(([a, b]) => a <= tick && tick <= b); }

  // ---------------------------------------------------------------- scene
  const srgb = (c) => new THREE.Color().setRGB(c[0], c[1], c[2], THREE.SRGBColorSpace);
  function material(color, opacity) {
    const m = new THREE.MeshLambertMaterial({ color: srgb(color), flatShading: true, side: THREE.DoubleSide });
    if (opacity < 1) { m.transparent = true; m.opacity = opacity; m.depthWrite = false; }
    return m;
  }
  async function geometry(spec) {
    const qv = await blob(spec.vertices), faces = await blob(spec.faces), v = new Float32Array(qv.length);
    for (let i = 0; i < qv.length; i++) { const k = i % 3; v[i] = spec.lo[k] + (spec.hi[k] - spec.lo[k]) * qv[i] / 65535; }
    const g = new THREE.BufferGeometry();
    g.setAttribute("position", new THREE.BufferAttribute(v, 3));
    g.setIndex(new THREE.BufferAttribute(faces, 1));
    return g;
  }
  function lines(points, color) {  // a polyline (x y z x y z ...) as segments, drawn over everything
    const n = points.length / 3, v = new Float32Array(Math.max(0, 6 * (n - 1)));
    for (let i = 0; i + 1 < n; i++) v.set(points.subarray(3 * i, 3 * i + 6), 6 * i);
    const g = new THREE.BufferGeometry();
    g.setAttribute("position", new THREE.BufferAttribute(v, 3));
    const object = new THREE.LineSegments(g, new THREE.LineBasicMaterial({ color: srgb(color), depthTest: false }));
    object.renderOrder = 10;
    return object;
  }
  async function buildScene() {
    renderer = new THREE.WebGLRenderer({ canvas: $("view"), antialias: true, preserveDrawingBuffer: true });
    renderer.setPixelRatio(window.devicePixelRatio || 1);
    scene = new THREE.Scene();
    scene.background = srgb([0.96, 0.965, 0.975]);
    camera = new THREE.PerspectiveCamera(45, 1, 0.03, 100);
    camera.up.set(0, 0, 1);
    scene.add(camera);
    scene.add(new THREE.AmbientLight(0xffffff, 1.3));
    const headlight = new THREE.DirectionalLight(0xffffff, 2.2);
    camera.add(headlight, headlight.target);
    headlight.position.set(0.3, 0.6, 0);  // a little above and right of the eye
    headlight.target.position.set(0, 0, -1);

    const [lo, hi] = DATA.floor;
    const floor = new THREE.Mesh(new THREE.PlaneGeometry(hi[0] - lo[0], hi[1] - lo[1]),
      new THREE.MeshBasicMaterial({ color: srgb([0.90, 0.90, 0.88]), polygonOffset: true, polygonOffsetFactor: 1, polygonOffsetUnits: 1 }));
    floor.position.set((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, 0);
    scene.add(floor);
    const g = [];
    for (let x = Math.ceil(lo[0] * 2) / 2; x <= hi[0]; x += 0.5) g.push(x, lo[1], 0.002, x, hi[1], 0.002);
    for (let y = Math.ceil(lo[1] * 2) / 2; y <= hi[1]; y += 0.5) g.push(lo[0], y, 0.002, hi[0], y, 0.002);
    const gridGeometry = new THREE.BufferGeometry();
    gridGeometry.setAttribute("position", new THREE.BufferAttribute(new Float32Array(g), 3));
    scene.add(new THREE.LineSegments(gridGeometry, new THREE.LineBasicMaterial({ color: srgb([0.75, 0.75, 0.75]) })));

    robotGroup = new THREE.Group();
    scene.add(robotGroup);
    for (const r of DATA.robot.geometries) {
      const mesh = new THREE.Mesh(await geometry(r.mesh), material(r.mesh.color, 1));
      mesh.name = r.name;
      robotGroup.add(mesh);
      robot.push({ name: r.name, track: r.track, mesh });
    }
    for (const b of DATA.bodies) {
      const body = { name: b.name, kind: b.kind, track: b.track, hidden: b.hidden || [], lo: b.lo, hi: b.hi, mesh: null };
      if (b.mesh) {
        body.opaque = material(b.mesh.color, 1);
        body.faded = material(b.mesh.color, 0.12);
        body.mesh = new THREE.Mesh(await geometry(b.mesh), body.opaque);
        body.mesh.name = b.name;
        if (b.pose) {
          body.mesh.position.set(b.pose[0], b.pose[1], b.pose[2]);
          body.mesh.quaternion.set(b.pose[3], b.pose[4], b.pose[5], b.pose[6]).normalize();
        }
        scene.add(body.mesh);
      }
      bodies.push(body);
    }
    const sphere = new THREE.SphereGeometry(0.05, 12, 8);
    for (const target of DATA.targets) {
      const mesh = new THREE.Mesh(sphere, material([1.0, 0.55, 0.0], 0.45));
      mesh.position.set(target.position[0], target.position[1], target.position[2]);
      scene.add(mesh);
      targets.push({ ...target, mesh });
    }
    for (const p of DATA.paths) {
      const object = lines(await blob(p.points), p.side === "base" ? [0.47, 0.24, 0.78] : [0.16, 0.43, 0.9]);
      scene.add(object);
      paths.push({ ...p, object });
    }
  }

  // ---------------------------------------------------------------- camera
  function initialCamera() {
    const v = DATA.view, e = v.eye, t = v.target;
    const dx = e[0] - t[0], dy = e[1] - t[1], dz = e[2] - t[2], r = Math.hypot(dx, dy, dz);
    return { target: t.slice(), radius: r, yaw: Math.atan2(dy, dx), pitch: Math.asin(dz / r), fov: v.fov };
  }
  function eyeOf(c) {
    return [c.target[0] + c.radius * Math.cos(c.pitch) * Math.cos(c.yaw),
            c.target[1] + c.radius * Math.cos(c.pitch) * Math.sin(c.yaw),
            c.target[2] + c.radius * Math.sin(c.pitch)];
  }
  function resize() {
    const canvas = $("view"), rect = canvas.getBoundingClientRect();
    const w = Math.max(1, Math.round(rect.width)), h = Math.max(1, Math.round(rect.height));
    const size = renderer.getSize(new THREE.Vector2());
    if (size.x !== w || size.y !== h) renderer.setSize(w, h, false);
    return [w, h];
  }
  function updateCamera() {
    const c = state.camera, [w, h] = resize(), e = eyeOf(c);
    camera.fov = c.fov; camera.aspect = w / h;
    camera.position.set(e[0], e[1], e[2]);
    camera.lookAt(c.target[0], c.target[1], c.target[2]);
    camera.updateProjectionMatrix();
    camera.updateMatrixWorld(true);
  }
  function project(p) {  // world point -> CSS pixels in the page
    updateCamera();
    const v = new THREE.Vector3(p[0], p[1], p[2]).project(camera), rect = $("view").getBoundingClientRect();
    return [rect.left + (v.x + 1) / 2 * rect.width, rect.top + (1 - v.y) / 2 * rect.height];
  }
  function segmentHitsBox(a, b, lo, hi) {
    let t0 = 0, t1 = 1;
    for (let k = 0; k < 3; k++) {
      const d = b[k] - a[k];
      if (Math.abs(d) < 1e-12) { if (a[k] < lo[k] || a[k] > hi[k]) return false; continue; }
      let u0 = (lo[k] - a[k]) / d, u1 = (hi[k] - a[k]) / d;
      if (u0 > u1) [u0, u1] = [u1, u0];
      t0 = Math.max(t0, u0); t1 = Math.min(t1, u1);
      if (t0 > t1) return false;
    }
    return true;
  }

  // ---------------------------------------------------------------- drawing
  let pending = false;
  function redraw() { if (!pending) { pending = true; requestAnimationFrame(draw); } }
  function draw() {
    pending = false;
    if (!state.ready) return;
    updateCamera();
    const eye = eyeOf(state.camera), xray = $("xray").checked, t = times[state.tick], shown = $("paths").checked;
    robotGroup.visible = state.robotVisible;
    for (const b of bodies) {
      if (!b.mesh || b.kind !== "fixture" || !b.lo) continue;
      b.mesh.material = xray && segmentHitsBox(eye, state.camera.target, b.lo, b.hi) ? b.faded : b.opaque;
    }
    for (const target of targets) target.mesh.visible = shown && target.start <= t + 1e-9 && t <= target.end + 1e-9;
    for (const p of paths) p.object.visible = shown && p.start <= t + 1e-9 && t <= p.end + 1e-9;
    renderer.render(scene, camera);
  }

  // ---------------------------------------------------------------- time and panel
  function running(t) { return DATA.states.filter((s) => s.start <= t + 1e-9 && t <= s.end + 1e-9); }
  function setTick(tick) {
    tick = Math.max(0, Math.min(T - 1, Math.round(tick)));
    state.tick = tick;
    for (const r of robot) place(r.mesh, r.track, tick);
    for (const b of bodies) {
      if (!b.mesh || b.track === undefined) continue;
      b.mesh.visible = !hiddenAt(b, tick);
      place(b.mesh, b.track, tick);
    }
    const t = times[tick];
    $("slider").value = String(tick);
    $("clock").textContent = t.toFixed(2) + " s / " + times[T - 1].toFixed(2) + " s";
    const list = running(t).map((s) => {
      const open = s.end > t + 1e-9, mark = open ? "●" : (s.status === "task-complete" ? "✓" : "✗");
      return `<div class="state" style="padding-left:${s.depth * 14}px"><span class="mark ${open ? "" : s.status}">${mark}</span> ${escapeHtml(s.label)}</div>`;
    });
    $("running").innerHTML = list.join("") || "<div class=state>no state running</div>";
    drawTimelineCursor();
    redraw();
  }
  function escapeHtml(s) { return s.replace(/[&<>"]/g, (c) => ({ "&": "&amp;", "<": "&lt;", ">": "&gt;", "\"": "&quot;" })[c]); }
  function setTime(t) {
    let lo = 0, hi = T - 1;
    while (lo < hi) { const mid = (lo + hi + 1) >> 1; if (times[mid] <= t + 1e-9) lo = mid; else hi = mid - 1; }
    setTick(lo);
  }

  const STATUS_COLORS = { "task-complete": "#4d9e59", "task-failed": "#cc4038", "force-quit": "#d99933" };
  let timelineImage = null;
  function drawTimeline() {
    const c = $("timeline"), ctx = c.getContext("2d"), dpr = window.devicePixelRatio || 1;
    const rect = c.getBoundingClientRect();
    c.width = Math.round(rect.width * dpr); c.height = Math.round(rect.height * dpr);
    ctx.scale(dpr, dpr);
    const rows = DATA.states.length, w = rect.width, h = rect.height, d = times[T - 1] || 1;
    const rowH = Math.max(3, Math.min(12, (h - 6) / Math.max(rows, 1)));
    ctx.clearRect(0, 0, w, h);
    DATA.states.forEach((s, i) => {
      ctx.fillStyle = STATUS_COLORS[s.status] || "#5a80cc";
      ctx.fillRect(s.start / d * w, 3 + i * rowH, Math.max(1, (s.end - s.start) / d * w), rowH - 1);
    });
    ctx.fillStyle = "#222";
    for (const m of DATA.messages) if (m.kind !== "planning-started") ctx.fillRect(m.time / d * w - 0.5, 0, 1, 3);
    timelineImage = ctx.getImageData(0, 0, c.width, c.height);
  }
  function drawTimelineCursor() {
    const c = $("timeline"), ctx = c.getContext("2d");
    if (!timelineImage) return;
    ctx.putImageData(timelineImage, 0, 0);
    const x = times[state.tick] / (times[T - 1] || 1) * c.width;
    ctx.save(); ctx.setTransform(1, 0, 0, 1, 0, 0); ctx.fillStyle = "#000"; ctx.fillRect(x - 1, 0, 2, c.height); ctx.restore();
  }

  let lastFrame = null;
  function playStep(now) {
    if (!state.playing) { lastFrame = null; return; }
    if (lastFrame !== null) {
      const t = times[state.tick] + (now - lastFrame) / 1000 * state.speed;
      if (t >= times[T - 1]) { setTick(T - 1); pause(); return; }
      setTime(t);
    }
    lastFrame = now;
    requestAnimationFrame(playStep);
  }
  function play() { if (state.tick >= T - 1) setTick(0); state.playing = true; $("play").textContent = "Pause"; requestAnimationFrame(playStep); }
  function pause() { state.playing = false; $("play").textContent = "Play"; }

  function bindControls() {
    const canvas = $("view");
    $("slider").max = String(T - 1);
    $("slider").addEventListener("input", (e) => { pause(); setTick(Number(e.target.value)); });
    $("play").addEventListener("click", () => (state.playing ? pause() : play()));
    $("speed").addEventListener("change", (e) => { state.speed = Number(e.target.value); });
    $("paths").addEventListener("change", redraw);
    $("xray").addEventListener("change", redraw);
    $("timeline").addEventListener("click", (e) => {
      const r = e.target.getBoundingClientRect(); setTime((e.clientX - r.left) / r.width * times[T - 1]);
    });
    let drag = null;
    canvas.addEventListener("contextmenu", (e) => e.preventDefault());
    canvas.addEventListener("pointerdown", (e) => { drag = { x: e.clientX, y: e.clientY, pan: e.button === 2 || e.shiftKey }; canvas.setPointerCapture(e.pointerId); });
    canvas.addEventListener("pointerup", () => { drag = null; });
    canvas.addEventListener("pointermove", (e) => {
      if (!drag) return;
      const dx = e.clientX - drag.x, dy = e.clientY - drag.y, c = state.camera;
      drag.x = e.clientX; drag.y = e.clientY;
      if (drag.pan) {
        const s = c.radius * 0.0015, sy = Math.sin(c.yaw), cy = Math.cos(c.yaw), sp = Math.sin(c.pitch), cp = Math.cos(c.pitch);
        const right = [-sy, cy, 0], up = [-sp * cy, -sp * sy, cp];
        for (let k = 0; k < 3; k++) c.target[k] += -right[k] * dx * s + up[k] * dy * s;
      } else {
        c.yaw -= dx * 0.008; c.pitch = Math.max(-1.45, Math.min(1.45, c.pitch + dy * 0.008));
      }
      redraw();
    });
    canvas.addEventListener("wheel", (e) => { e.preventDefault(); state.camera.radius *= Math.exp(e.deltaY * 0.001); redraw(); }, { passive: false });
    canvas.addEventListener("dblclick", () => { state.camera = initialCamera(); redraw(); });
    window.addEventListener("resize", () => { drawTimeline(); drawTimelineCursor(); redraw(); });
    window.addEventListener("keydown", (e) => {
      if (e.target.tagName === "SELECT") return;
      if (e.key === " ") { e.preventDefault(); state.playing ? pause() : play(); }
      if (e.key === "ArrowRight") setTick(state.tick + 1);
      if (e.key === "ArrowLeft") setTick(state.tick - 1);
    });
  }

  async function load() {
    if (typeof DecompressionStream === "undefined") throw new Error("this browser lacks DecompressionStream");
    THREE = await loadThree();
    times = await blob(DATA.times); T = times.length;
    const tracks = DATA.tracks;
    if (tracks.ticks !== T) throw new Error("pose tracks have " + tracks.ticks + " ticks, the run " + T);
    poses = decodeTracks(tracks, await inflate(tracks.data), T);
    await buildScene();
    state.camera = initialCamera();
    bindControls();
    drawTimeline();
    state.ready = true;
    setTick(0);
  }

  function matrixOf(object) {  // column-major 4x4, as three.js keeps it
    object.updateWorldMatrix(true, false);
    return object.matrixWorld.toArray();
  }
  window.taskmatrixReplay = {
    ready: false, error: null,
    setTime, setTick,
    get tick() { return state.tick; },
    get nTicks() { return T; },
    get duration() { return times ? times[T - 1] : 0; },
    get three() { return THREE ? THREE.REVISION : null; },
    time: () => times[state.tick],
    running: () => running(times[state.tick]).map((s) => s.name),
    robotNames: () => robot.map((r) => r.name),
    // world matrices of robot geometry objects (all, or those named) as placed at this tick
    placed: (names) => Object.fromEntries(robot.filter((r) => !names || names.includes(r.name)).map((r) => [r.name, matrixOf(r.mesh)])),
    robotOrigins: () => robot.map((r) => { const m = matrixOf(r.mesh); return [m[12], m[13], m[14]]; }),
    bodyMatrix: (name) => { const b = bodies.find((x) => x.name === name); return b && b.mesh && b.mesh.visible ? matrixOf(b.mesh) : null; },
    project,
    setRobotVisible: (on) => { state.robotVisible = !!on; redraw(); },
    drawn: () => new Promise((done) => requestAnimationFrame(() => requestAnimationFrame(() => done(true)))),
  };
  load().then(() => { window.taskmatrixReplay.ready = true; document.body.dataset.ready = "1"; },
    (err) => { window.taskmatrixReplay.error = String(err); $("running").textContent = "cannot show the replay: " + err; console.error(err); });
})();
