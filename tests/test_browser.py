"""A real browser: headless Chromium (WebGL in software) opens the live viewer and the HTML
replay, takes screenshots, and checks that the robot is drawn where it stands and that
moving the time slider moves it; in the replay, that what three.js placed is Pinocchio's
``oMg``.

Chromium is Debian's ``chromium``, installed by ``scripts/ensure_chromium.sh``; without it
these tests are skipped, except under CI (``CI`` set), where a missing browser fails.
Screenshots are left in pytest's temporary directory for a look.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pytest

from conftest import HANG_S
from test_viz_support import grasp_playback_fixture, grasp_trace_fixture  # noqa: F401

pytestmark = pytest.mark.slow

WIDTH, HEIGHT = 900, 600


@pytest.fixture(scope="module")
def browser() -> Iterator:
    from taskmatrix.viz.browser import Chromium, find_chromium

    if find_chromium() is None:
        if os.environ.get("CI"):
            pytest.fail("no Chromium: CI must run scripts/ensure_chromium.sh first")
        pytest.skip("no Chromium installed (run scripts/ensure_chromium.sh)")
    with Chromium(WIDTH, HEIGHT, timeout=HANG_S) as b:
        yield b


def _changed(a: np.ndarray, b: np.ndarray, threshold: int = 40) -> np.ndarray:
    """Pixels whose colour differs by more than ``threshold`` (sum over RGB)."""
    return np.abs(a.astype(int) - b.astype(int)).sum(axis=2) > threshold


def _box(points: np.ndarray, margin: int, shape: tuple[int, ...]) -> tuple[slice, slice]:
    x0, y0 = np.floor(points.min(axis=0)).astype(int) - margin
    x1, y1 = np.ceil(points.max(axis=0)).astype(int) + margin
    return slice(max(y0, 0), min(y1, shape[0])), slice(max(x0, 0), min(x1, shape[1]))


def _until(condition: Callable[[], object], timeout: float, what: str) -> object:
    """``condition()``'s first true value, polled; ``timeout`` (wall seconds) bounds a hang:
    the tests pass :data:`~conftest.HANG_S`, never a bound on speed."""
    deadline = time.monotonic() + timeout
    while True:
        value = condition()
        if value is not None and value is not False:
            return value
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out after {timeout} s: {what}")
        time.sleep(0.3)


def test_replay_draws_the_robot_and_follows_the_slider(browser, grasp_trace: Path,
                                                       grasp_playback, tmp_path: Path) -> None:
    import pinocchio as pin

    from taskmatrix.viz.cli import write_replay
    from taskmatrix.viz.geometry import visual_model
    from taskmatrix.viz.replay import THREE_VERSION

    pb = grasp_playback
    page = write_replay(grasp_trace)
    browser.goto(page.as_uri(), timeout=HANG_S)  # from disk: no server
    browser.wait_for("window.taskmatrixReplay && (taskmatrixReplay.ready "
                     "|| taskmatrixReplay.error)", timeout=HANG_S)
    assert browser.evaluate("taskmatrixReplay.error") is None
    assert browser.evaluate("taskmatrixReplay.three") == THREE_VERSION.split(".")[1]
    n = browser.evaluate("taskmatrixReplay.nTicks")
    assert n == pb.n_ticks

    # what three.js placed is Pinocchio's oMg, for every object of the visual model
    model, geometry_model = pb.robot.model, visual_model(pb.robot)[0]
    data, geometry_data = model.createData(), geometry_model.createData()
    names = browser.evaluate("taskmatrixReplay.robotNames()")
    assert sorted(names) == sorted(g.name for g in geometry_model.geometryObjects)
    for tick in (0, n // 2, n - 1):
        browser.evaluate(f"taskmatrixReplay.setTick({tick})")
        placed = browser.evaluate("taskmatrixReplay.placed()")
        pin.forwardKinematics(model, data, pb.record.q[tick])
        pin.updateGeometryPlacements(model, data, geometry_model, geometry_data)
        for name, matrix in placed.items():
            oMg = geometry_data.oMg[geometry_model.getGeometryId(name)].homogeneous
            error = np.abs(np.array(matrix).reshape(4, 4).T - oMg).max()  # column-major
            assert error < 1e-4, f"tick {tick}, {name}: {error}"
    ball = next(b for b in pb.bodies if b.name == "ball")
    matrix = browser.evaluate("taskmatrixReplay.bodyMatrix('ball')")
    assert np.abs(np.array(matrix).reshape(4, 4).T - ball.pose(n - 1)).max() < 1e-4

    def shot(name: str) -> np.ndarray:
        browser.evaluate("taskmatrixReplay.drawn()", await_promise=True)
        return browser.screenshot(tmp_path / name)

    browser.evaluate("taskmatrixReplay.setTick(0)")
    start = shot("replay_start.png")
    browser.evaluate("taskmatrixReplay.setRobotVisible(false)")
    empty = shot("replay_no_robot.png")
    browser.evaluate("taskmatrixReplay.setRobotVisible(true)")
    projected = np.array(browser.evaluate(
        "taskmatrixReplay.robotOrigins().map(p => taskmatrixReplay.project(p))"))
    robot = _box(projected, 25, start.shape)
    drawn = _changed(start, empty)
    assert drawn[robot].mean() > 0.15, "the robot is not drawn where it stands"
    outside = drawn.copy()
    outside[_box(projected, 90, start.shape)] = False
    assert outside.mean() < 0.01, "hiding the robot changed the picture far from it"

    # the slider, moved with the mouse as a person would
    rect = browser.evaluate("(() => { const r = document.getElementById('slider')"
                            ".getBoundingClientRect(); return [r.left, r.top, r.width, "
                            "r.height]; })()")
    browser.click(rect[0] + 0.9 * rect[2], rect[1] + rect[3] / 2)
    tick = browser.evaluate("taskmatrixReplay.tick")
    assert abs(tick - 0.9 * (n - 1)) < 0.05 * n
    assert "grasp_ball/grasp_2" in browser.evaluate("taskmatrixReplay.running()")
    later = shot("replay_later.png")
    moved = _changed(start, later)
    assert moved[robot].mean() > 0.01, "moving the slider did not move the robot"
    hand_joint = pb.robot.hands[pb.record.meta["messages"][1]["data"]["hand"]].parent_joint
    palm = next(g.name for g in geometry_model.geometryObjects if g.parentJoint == hand_joint)
    before, after = (np.array(browser.evaluate(
        f"(taskmatrixReplay.setTick({k}), taskmatrixReplay.project("
        f"taskmatrixReplay.placed([{palm!r}])[{palm!r}].slice(12, 15)))")) for k in (0, tick))
    assert np.linalg.norm(after - before) > 5  # pixels


def test_viewer_draws_the_robot_and_follows_the_slider(browser, grasp_playback,
                                                       tmp_path: Path) -> None:
    from taskmatrix.viz.camera import View
    from taskmatrix.viz.viewer import Viewer

    pb = grasp_playback
    viewer = Viewer(pb, shadows=False)
    try:
        browser.goto(viewer.url, timeout=HANG_S)
        browser.wait_for("document.querySelector('.mantine-Slider-track') !== null "
                         "&& document.querySelector('canvas') !== null", timeout=HANG_S)
        canvas = browser.evaluate("(() => { const r = document.querySelector('canvas')"
                                  ".getBoundingClientRect(); return [r.left, r.top, r.width, "
                                  "r.height]; })()")
        view = pb.view(0)
        points = View(view.eye, view.target, view.fov_deg).project(
            pb.joint_poses(0)[1:, :3, 3], int(canvas[2]), int(canvas[3]))[:, :2]
        robot = _box(points + np.array(canvas[:2]), 25, (HEIGHT, WIDTH))
        shots = iter(range(1000))

        def shot() -> np.ndarray:
            return browser.screenshot(tmp_path / f"viewer_{next(shots)}.png")

        def settled(previous: list[np.ndarray]) -> np.ndarray | None:
            image = shot()
            same = previous and _changed(previous[-1], image)[robot].mean() < 0.002
            previous.append(image)
            return image if same and image[robot].std() > 10 else None

        seen: list[np.ndarray] = []
        start = _until(lambda: settled(seen), HANG_S, "the viewer drew a steady picture")
        for handle in viewer.link_handles:
            handle.visible = False
        empty = _until(lambda: (lambda im: im if _changed(start, im)[robot].mean() > 0.1
                                else None)(shot()), HANG_S, "the robot disappeared when hidden")
        drawn = _changed(start, empty)
        assert drawn[robot].mean() > 0.1, "the robot is not drawn where it stands"
        for handle in viewer.link_handles:
            handle.visible = True
        _until(lambda: _changed(start, shot())[robot].mean() < 0.01, HANG_S,
               "the robot came back")

        track = browser.evaluate("(() => { const r = document.querySelector("
                                 "'.mantine-Slider-track').getBoundingClientRect(); "
                                 "return [r.left, r.top, r.width, r.height]; })()")
        browser.click(track[0] + 0.9 * track[2], track[1] + track[3] / 2)
        _until(lambda: viewer.tick > 0.5 * pb.n_ticks, HANG_S, "the slider moved the time")
        assert viewer.time == pytest.approx(0.9 * pb.duration, abs=0.1 * pb.duration)
        later = _until(lambda: (lambda im: im if _changed(start, im)[robot].mean() > 0.01
                                else None)(shot()), HANG_S, "the robot moved on the screen")
        assert _changed(start, later)[robot].mean() > 0.01
        text = browser.evaluate("document.body.innerText")
        assert "grasp_2 (grasp)" in text
    finally:
        viewer.stop()
