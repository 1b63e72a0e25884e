"""Pieces of trial scenes, as scene-file mappings (see :func:`taskmatrix.world.scene.load_scene`).

Every function returns plain dicts and lists ready for ``yaml.safe_dump``; units are metres
and radians, poses ``T_world_object``. Nothing here knows a robot model.
"""

from __future__ import annotations

from typing import Any

ROOM = {"min": [-3.0, -2.5], "max": [3.0, 2.5]}
"""The room's floor extents (as the living room's): 6 m by 5 m, the robot near its centre."""
WALL_HEIGHT = 2.5

TABLE_THICKNESS = 0.04
GLASS = "#a8d8e880"
"""A closed case's walls: translucent blue (only the look)."""
WALL = 0.01
"""Metres: the thickness of a case's walls."""

Mapping = dict[str, Any]


def r(x: float) -> float:
    """``x`` rounded to 0.1 mm (scene files stay short and exact)."""
    return round(float(x), 4)


def walls() -> list[Mapping]:
    """The four walls of the room, fixtures."""
    (x0, y0), (x1, y1) = ROOM["min"], ROOM["max"]
    h = WALL_HEIGHT
    return [
        {"name": "wall_north", "shape": {"box": [x1 - x0 + 0.2, 0.1, h]},
         "pose": {"xyz": [0.0, y1 + 0.05, h / 2]}, "color": "#e8e2d6"},
        {"name": "wall_south", "shape": {"box": [x1 - x0 + 0.2, 0.1, h]},
         "pose": {"xyz": [0.0, y0 - 0.05, h / 2]}, "color": "#e8e2d6"},
        {"name": "wall_east", "shape": {"box": [0.1, y1 - y0, h]},
         "pose": {"xyz": [x1 + 0.05, 0.0, h / 2]}, "color": "#e8e2d6"},
        {"name": "wall_west", "shape": {"box": [0.1, y1 - y0, h]},
         "pose": {"xyz": [x0 - 0.05, 0.0, h / 2]}, "color": "#e8e2d6"},
    ]


def table(name: str, x: float, y: float, depth: float, width: float, height: float,
          color: str = "#8b5a2b") -> Mapping:
    """A table centred at (x, y), ``depth`` along x, ``width`` along y, its top surface at
    ``height``; a frame ``surface`` at the top's centre.
    """
    legs = []
    lx, ly = depth / 2 - 0.05, width / 2 - 0.05
    leg_h = height - TABLE_THICKNESS
    for sx, sy, side in ((-1, 1, "front_left"), (-1, -1, "front_right"), (1, 1, "back_left"),
                         (1, -1, "back_right")):
        legs.append({"name": f"leg_{side}", "box": [0.05, 0.05, r(leg_h)],
                     "pose": {"xyz": [r(sx * lx), r(sy * ly), r(leg_h / 2)]}})
    return {
        "name": name, "pose": {"xyz": [r(x), r(y), 0.0]},
        "parts": [{"name": "top", "box": [r(depth), r(width), TABLE_THICKNESS],
                   "pose": {"xyz": [0.0, 0.0, r(height - TABLE_THICKNESS / 2)]}}, *legs],
        "frames": {"surface": {"xyz": [0.0, 0.0, r(height)]}},
        "mass": 25.0, "color": color,
    }


def cabinet(x: float, y: float, height: float) -> Mapping:
    """A tall cabinet, 0.5 m by 0.4 m, its top at ``height``: what stands on it is out of
    every bundled robot's reach when ``height`` is over 2.25 m.
    """
    return {"name": "cabinet", "shape": {"box": [0.5, 0.4, r(height)]},
            "pose": {"xyz": [r(x), r(y), r(height / 2)]},
            "frames": {"top": {"xyz": [0.0, 0.0, r(height / 2)]}},
            "mass": 60.0, "color": "#6d4c41"}


def case(x: float, y: float, z: float, inner: tuple[float, float, float]) -> Mapping:
    """A closed glass case standing on a surface at height ``z``: four walls and a lid
    around an inner space ``inner`` (x, y, z extents) whose bottom centre is (x, y, z); its
    frame ``inside`` is there.
    """
    ix, iy, iz = inner
    w = WALL
    return {
        "name": "case", "pose": {"xyz": [r(x), r(y), r(z)]},
        "parts": [
            {"name": "front", "box": [w, r(iy + 2 * w), r(iz)],
             "pose": {"xyz": [r(-(ix + w) / 2), 0.0, r(iz / 2)]}},
            {"name": "back", "box": [w, r(iy + 2 * w), r(iz)],
             "pose": {"xyz": [r((ix + w) / 2), 0.0, r(iz / 2)]}},
            {"name": "left", "box": [r(ix), w, r(iz)],
             "pose": {"xyz": [0.0, r((iy + w) / 2), r(iz / 2)]}},
            {"name": "right", "box": [r(ix), w, r(iz)],
             "pose": {"xyz": [0.0, r(-(iy + w) / 2), r(iz / 2)]}},
            {"name": "lid", "box": [r(ix + 2 * w), r(iy + 2 * w), w],
             "pose": {"xyz": [0.0, 0.0, r(iz + w / 2)]}},
        ],
        "frames": {"inside": {"xyz": [0.0, 0.0, 0.0]},
                   "centre": {"xyz": [0.0, 0.0, r(iz / 2)]}},
        "mass": 2.0, "color": GLASS,
    }


def block(x: float, y: float, z: float, size: tuple[float, float, float]) -> Mapping:
    """A solid block standing on a surface at height ``z``, centred on (x, y); its frames
    ``core`` at its centre, ``inside`` at its bottom's centre.
    """
    sx, sy, sz = size
    return {"name": "block", "shape": {"box": [r(sx), r(sy), r(sz)]},
            "pose": {"xyz": [r(x), r(y), r(z + sz / 2)]},
            "frames": {"core": {"xyz": [0.0, 0.0, 0.0]},
                       "inside": {"xyz": [0.0, 0.0, r(-sz / 2)]}},
            "mass": 20.0, "color": "#7f8c8d"}


def ball(name: str, x: float, y: float, z: float, radius: float,
         color: str = "#d4e84a") -> Mapping:
    """A ball resting on a surface at height ``z``."""
    return {"name": name, "shape": {"sphere": r(radius)},
            "pose": {"xyz": [r(x), r(y), r(z + radius)]},
            "graspable": True, "mass": 0.058, "color": color}


def cup(name: str, x: float, y: float, z: float, radius: float, height: float,
        color: str = "#f4f4f0") -> Mapping:
    """An upright cup (a cylinder) standing on a surface at height ``z``."""
    return {"name": name, "shape": {"cylinder": {"radius": r(radius), "length": r(height)}},
            "pose": {"xyz": [r(x), r(y), r(z + height / 2)]},
            "graspable": True, "mass": 0.25, "color": color}


def carton(name: str, x: float, y: float, z: float, size: tuple[float, float, float],
           yaw: float, color: str = "#c8a165") -> Mapping:
    """A small box standing on a surface at height ``z``, turned ``yaw`` about the vertical."""
    return {"name": name, "shape": {"box": [r(s) for s in size]},
            "pose": {"xyz": [r(x), r(y), r(z + size[2] / 2)], "rpy": [0.0, 0.0, r(yaw)]},
            "graspable": True, "mass": 0.2, "color": color}


def crate(name: str, x: float, y: float, size: tuple[float, float, float], yaw: float
          ) -> Mapping:
    """A crate on the floor (clutter the base walks around)."""
    return {"name": name, "shape": {"box": [r(s) for s in size]},
            "pose": {"xyz": [r(x), r(y), r(size[2] / 2)], "rpy": [0.0, 0.0, r(yaw)]},
            "mass": 8.0, "color": "#95a5a6"}


def half_extents(obj: Mapping) -> tuple[float, float, float]:
    """Half extents (x, y, z) of an object made by :func:`ball`, :func:`cup` or
    :func:`carton` (its turn about the vertical taken as the worst case on x and y).
    """
    shape = obj["shape"]
    if "sphere" in shape:
        rad = float(shape["sphere"])
        return rad, rad, rad
    if "cylinder" in shape:
        rad = float(shape["cylinder"]["radius"])
        return rad, rad, float(shape["cylinder"]["length"]) / 2
    sx, sy, sz = (float(v) for v in shape["box"])
    d = (sx * sx + sy * sy) ** 0.5 / 2
    return d, d, sz / 2


def tool(name: str, x: float, y: float, z: float, yaw: float, handle: tuple[float, float],
         head: tuple[float, float, float] | None = None,
         shaft: tuple[float, float] | None = None, color: str = "#8b4513") -> Mapping:
    """A tool lying flat on a surface at height ``z``: a handle (a cylinder of ``handle`` =
    (radius, length) along the object's x, its middle over the frame) and at its +x end a
    head (a box ``head`` = (x, y, z) sizes, resting on the surface: its z size is the
    handle's diameter, as a hammer's) or a shaft (a thin cylinder ``shaft`` = (radius,
    length) on the handle's axis, clear of the surface, as a screwdriver's). The frame is on
    the surface under the handle's middle, turned ``yaw``; a hand takes it by the handle
    (``graspable_parts``).
    """
    radius, length = handle
    parts: list[Mapping] = [{"name": "handle",
                             "cylinder": {"radius": r(radius), "length": r(length)},
                             "pose": {"xyz": [0.0, 0.0, r(radius)], "rpy": [0.0, 1.5708, 0.0]}}]
    if head is not None:
        parts.append({"name": "head", "box": [r(s) for s in head],
                      "pose": {"xyz": [r(length / 2 + head[0] / 2), 0.0, r(head[2] / 2)]}})
    if shaft is not None:
        parts.append({"name": "shaft", "cylinder": {"radius": r(shaft[0]), "length": r(shaft[1])},
                      "pose": {"xyz": [r(length / 2 + shaft[1] / 2), 0.0, r(radius)],
                               "rpy": [0.0, 1.5708, 0.0]}})
    return {"name": name, "pose": {"xyz": [r(x), r(y), r(z)], "rpy": [0.0, 0.0, r(yaw)]},
            "parts": parts, "graspable": True, "graspable_parts": ["handle"],
            "mass": 0.5 if head is not None else 0.15, "color": color}


def bottle(name: str, x: float, y: float, z: float, body: tuple[float, float],
           neck: tuple[float, float], color: str = "#3c8c50") -> Mapping:
    """An upright bottle standing on a surface at height ``z``: a body (``body`` = (radius,
    length)) and a neck on it (``neck`` = (radius, length)); the frame at the bottom's centre;
    a hand takes it by the body.
    """
    (br, bl), (nr, nl) = body, neck
    return {"name": name, "pose": {"xyz": [r(x), r(y), r(z)]},
            "parts": [{"name": "body", "cylinder": {"radius": r(br), "length": r(bl)},
                       "pose": {"xyz": [0.0, 0.0, r(bl / 2)]}},
                      {"name": "neck", "cylinder": {"radius": r(nr), "length": r(nl)},
                       "pose": {"xyz": [0.0, 0.0, r(bl + nl / 2)]}}],
            "graspable": True, "graspable_parts": ["body"], "mass": 0.8, "color": color}


def panel(x: float, y: float, z: float, size: tuple[float, float, float]) -> Mapping:
    """A board standing upright on a surface at height ``z`` (a partition, a cabinet's side),
    centred on (x, y): what an object stands near, as near a wall.
    """
    sx, sy, sz = size
    return {"name": "panel", "shape": {"box": [r(sx), r(sy), r(sz)]},
            "pose": {"xyz": [r(x), r(y), r(z + sz / 2)]}, "mass": 5.0, "color": "#c8b08a"}


def shelf(x: float, y: float, z: float, depth: float, inner: float, clear: float) -> Mapping:
    """A shelf standing on a surface at height ``z`` (a hutch): a 2 cm board ``clear`` over
    the surface on two 2 cm side boards ``inner`` apart, ``depth`` along x, centred on
    (x, y).
    """
    t = 0.02
    return {"name": "shelf", "pose": {"xyz": [r(x), r(y), r(z)]},
            "parts": [{"name": "board", "box": [r(depth), r(inner + 2 * t), t],
                       "pose": {"xyz": [0.0, 0.0, r(clear + t / 2)]}},
                      {"name": "side_left", "box": [r(depth), t, r(clear)],
                       "pose": {"xyz": [0.0, r((inner + t) / 2), r(clear / 2)]}},
                      {"name": "side_right", "box": [r(depth), t, r(clear)],
                       "pose": {"xyz": [0.0, r(-(inner + t) / 2), r(clear / 2)]}}],
            "mass": 6.0, "color": "#c8b08a"}


def counter(edge: float, depth: float, height: float, far: float) -> Mapping:
    """A solid counter from the floor to ``height``, its front at x = ``edge``, ``depth``
    deep (to the room's far wall), from one side wall of the room to the other (nothing walks
    round it); frames
    ``surface`` (its top's centre) and ``far`` (on its top, ``far`` in from its front, at
    y = 0).
    """
    (_, y0), (_, y1) = ROOM["min"], ROOM["max"]
    width = y1 - y0 - 0.002
    return {"name": "counter", "pose": {"xyz": [r(edge + depth / 2), r((y0 + y1) / 2), 0.0]},
            "parts": [{"name": "top", "box": [r(depth), r(width), r(height)],
                       "pose": {"xyz": [0.0, 0.0, r(height / 2)]}}],
            "frames": {"surface": {"xyz": [0.0, 0.0, r(height)]},
                       "far": {"xyz": [r(far - depth / 2), 0.0, r(height)]}},
            "mass": 200.0, "color": "#a1887f"}


def _rot(rpy: list[float] | tuple[float, ...]) -> Any:
    import numpy as np

    a, b, c = (float(v) for v in rpy)
    rx = np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])
    ry = np.array([[np.cos(b), 0, np.sin(b)], [0, 1, 0], [-np.sin(b), 0, np.cos(b)]])
    rz = np.array([[np.cos(c), -np.sin(c), 0], [np.sin(c), np.cos(c), 0], [0, 0, 1]])
    return rz @ ry @ rx


def _corners(part: Mapping) -> Any:
    """The corners of a shape's bounding box in its own frame (a box, a cylinder along z, a
    sphere).
    """
    import numpy as np

    if "box" in part:
        h = np.asarray(part["box"], dtype=float) / 2
    elif "cylinder" in part:
        c = part["cylinder"]
        h = np.array([c["radius"], c["radius"], c["length"] / 2], dtype=float)
    else:
        h = np.full(3, float(part["sphere"]))
    return np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * h


def bounds(obj: Mapping) -> tuple[Any, Any]:
    """(low, high), shape (3,) each: an object's world-aligned bounding box, less its
    position (``pose.xyz``). An object of one shape made by :func:`ball`, :func:`cup` or
    :func:`carton`: ± :func:`half_extents` (its turn as the worst case); one of parts: the
    box of its parts' boxes, turned as they are.
    """
    import numpy as np

    if "shape" in obj:
        h = np.asarray(half_extents(obj))
        return -h, h
    R = _rot(obj["pose"].get("rpy", (0.0, 0.0, 0.0)))
    points = []
    for part in obj["parts"]:
        pose = part.get("pose", {})
        local = _corners(part) @ _rot(pose.get("rpy", (0.0, 0.0, 0.0))).T + np.asarray(
            pose.get("xyz", (0.0, 0.0, 0.0)), dtype=float)
        points.append(local @ R.T)
    every = np.vstack(points)
    return every.min(axis=0), every.max(axis=0)
