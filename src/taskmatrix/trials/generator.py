"""The seeded generator of trial scenes: a :class:`~taskmatrix.trials.spec.Trial` from a key.

Every trial stands the robot in a room (the living room's walls and extents) facing a
table, at the living room's spot for that robot give or take a few centimetres and a turn of
up to 0.1 rad; the table's near edge is 0.37 m to 0.43 m ahead, its top 0.73 m to 0.77 m
high. On the table, 4 cm to 14 cm in from its near edge (its nearest point) and up to 0.3 m
to either side, lies the object, of the family (:mod:`taskmatrix.trials.families`) that is
the seed's turn (:func:`family_of`): a ball, a cup or a small carton upright (``upright``), a
tool lying flat, a phone or a book lying flat, a bottle with a neck, a cup or a carton by a
board or under a shelf, or a ball, a cup or a carton on a table of another height and depth
(``table``: :data:`TABLE_HEIGHTS`, :data:`TABLE_DEPTHS`), its size drawn too; a kind of
object the body's hands were measured not to take is not drawn (``tags["not_taken"]``
says which). Clutter: up to three other
objects on the table (never between the robot and the object, never within 15 cm of it) and
up to two crates on the floor, at least a metre from the robot and 0.6 m from each other
(:data:`CRATE_SPACING`: they never overlap). The arms start from the rest posture perturbed
by up to 0.12 rad a joint (the runner keeps it collision-free).

Feasible trials, per task (every one may walk: ``use_base: true`` wherever it applies):

- ``reach``: reach the object (either hand);
- ``grasp``: reach it (set-up, not measured), then grasp it;
- ``position``: reach and grasp it (set-up), then move it to a point 8 cm to 25 cm above
  the table near where it was (within 3 cm), or put it back on the table;
- ``pick_up``: the demo ``pick_up.yaml`` (reach, grasp, lift 15 cm);
- ``put_down``: the demo ``put_down.yaml``: pick it up, put it on the table or on a side
  table beside it (its top 0.6 m to 0.8 m high; from 0.7 m for a robot that cannot put an
  object lower, :data:`SIDE_TABLE_LOW`), let go.

A robot that cannot walk (its :class:`~taskmatrix.trials.spec.Parts`: a fixed base) stands
where it is put; its trials are drawn within reach of there (``tags["standing"]``, and the
description says so): the object 4 cm to 10 cm in from the table's edge and no more than
0.2 m to either side of the robot (:data:`STANDING_SIDE`, :data:`STANDING_DEPTH`), a point
target within 5 cm along and 10 cm across of where the object was, 8 cm to 20 cm over it, a
place on the table itself (never the side table, beside the table, which needs walking).

A trial whose task needs a part the robot lacks
(:data:`~taskmatrix.trials.spec.LACKING_KINDS`; a ``put_down``, which looks, on a robot
without a head) is drawn as a feasible one of the ``upright`` family (as such trials always
were: what it lacks is all that stands in its way), and must fail as :data:`EXPECTED_LACKS`
says, whether its key says feasible or not: it cannot be otherwise.

The object of an infeasible trial is always a ball, upright (which every bundled hand takes
from a table), so that the trial would be feasible but for what makes it not. (The PR2's hand is
the exception, by its grasp skill, which finds no placement in it for a ball 7 cm or more
across, as the draw, 6 cm to 7.2 cm, sometimes is: see ``docs/robustness.md``.)

Infeasible trials (the kind cycles with the seed through the task's
:data:`~taskmatrix.trials.spec.INFEASIBLE_KINDS`) add what makes them so, and say which
state must fail, with what kind of failure and naming what (:data:`EXPECTED_FAILURES`).
The hard one, ``beyond_reach``, makes the table a solid counter from wall to wall and puts
the object (or the place) on it just beyond any bundled robot's reach (:data:`BEYOND`).

The draws of the ``upright`` family are those the trials always had: a seed whose turn it is
draws the trial it drew before there were families.
"""

from __future__ import annotations

import zlib
from typing import Any

import numpy as np

from taskmatrix.failures import FailureKind
from taskmatrix.trials import families, scenes
from taskmatrix.trials.families import BY_WALL, SIZES, TABLES, UNDER_SHELF, UPRIGHT
from taskmatrix.trials.spec import (
    BEYOND_REACH,
    ENCLOSED,
    FEASIBLE,
    INFEASIBLE_KINDS,
    INSIDE_OBSTACLE,
    LACKING_KINDS,
    LACKS_HEAD,
    LACKS_UPRIGHT,
    OUT_OF_REACH,
    ROBOTS,
    TASKS,
    Expectation,
    Parts,
    Step,
    Trial,
    TrialKey,
)

BASE_X = {"talos": 0.0, "romeo": 0.03, "g1": 0.045, "tiago": -0.07}
"""Metres: where each robot stands along x in the living room (its table edge 0.355 m to
0.47 m ahead, by the robot's size); a robot not listed stands at 0."""
TABLE_EDGE = 0.40
"""Metres: the table's near edge along x, before the draw (±3 cm)."""
CABINET_TOP = (2.3, 2.4)
"""Metres: the top of the tall cabinet of ``out_of_reach`` trials. TALOS, the tallest
bundled robot, has its shoulders under 1.5 m and arms under 0.7 m long."""
PLACE_SIZE = (0.14, 0.18)
"""Metres: the inner size of the empty case a place is in (the first), the range of the
sizes of the block a place is inside. Either stands 30 cm to the side of the object, as far
in from the table's edge; the place is on the table's top (a point at the object's height
over it, or the bottom of the case or block, which ``put_down`` puts the object 1 cm
over)."""
SIDE_TABLE = (0.6, 0.8)
"""Metres: the range of the height of a ``put_down`` side table's top."""
SIDE_TABLE_LOW = {"romeo": 0.7}
"""Metres: the least side-table top for a robot whose hand cannot put an object lower: Romeo's
torso only turns, and its hand, held as when it took a cup or carton from the side off the
table (level, the object upright), comes no lower than 0.75 m, which with the object under the
hand is a top of 0.68 m at the least (``tests/test_trials.py`` measures both). A robot not
listed: :data:`SIDE_TABLE`'s."""
CRATE_SPACING = 0.6
"""Metres: the least distance between the centres of two crates (each at most 0.4 m by
0.4 m, turned any way: 0.57 m apart they cannot overlap)."""
STANDING_SIDE = 0.2
"""Metres: how far to either side of a robot that cannot walk its object is drawn (0.3 m of
the table's middle for one that walks)."""
STANDING_DEPTH = 0.10
"""Metres: how far in from the table's edge, at the most, the object of a robot that cannot
walk is drawn (0.14 m for one that walks)."""
BEYOND = (1.40, 1.50)
"""Metres: how far in from the front of the counter of a ``beyond_reach`` trial the object
(or the place) is, its centre: past 1.34 m, the farthest any bundled robot that walks
reaches from its base's origin across the floor (TIAGo's: its joints' distances along each
chain added up, and its collision geometry's farthest corner from its joint; no arm
stretches farther, however it turns), by the ball's radius and a few centimetres; a robot
that cannot walk stands where it is put, its base's origin 0.34 m at least from the front,
and reaches no farther than that and 1.36 m (Baxter's 1.69 m in all; Alex's 1.37 m)
(``tests/test_trials.py`` measures every bundled robot). The counter is solid and runs from
wall to wall (to the far wall too), so that no base's origin comes nearer than its front,
nor stands behind it."""
TABLE_HEIGHTS = (0.66, 0.92)
"""Metres: the range of the top's height of the ``table`` family's table (a low desk to a
kitchen counter; the other families': 0.73 m to 0.77 m)."""
TABLE_DEPTHS = (0.5, 1.0)
"""Metres: the range of the ``table`` family's table's depth (the others': 0.7 m to 0.9 m)."""
WALL_GAP = (0.01, 0.03)
"""Metres: how far the ``by_wall`` family's object stands from the board beside or behind it
(its bounding box, turned the worst way: a carton turned less is farther)."""
PANEL_CLEARANCE = 0.05
"""Metres: how far a ``position`` point target of the ``by_wall`` family keeps the object (its
bounding box there) from the board: the hand holding it needs room too (the first of the
drawn points that does, else the table; an object by a board may be moved up and away, not
into it)."""
SHELF_CLEARANCE = (0.05, 0.08)
"""Metres: how far over the ``under_shelf`` family's object's top the shelf's board is."""
POSTURE_SPREAD = 0.12
"""Radians: the standard deviation of the start posture's perturbation of each arm joint."""

MAX_TIME = {"reach": 60.0, "grasp": 30.0, "position": 60.0, "pick_up": 120.0,
            "put_down": 180.0}
"""Simulated seconds the program under test may run."""
PROCESSOR_BUDGET = {"reach": 120.0, "grasp": 120.0, "position": 180.0, "pick_up": 180.0,
                    "put_down": 300.0}
"""Processor seconds a whole trial (set-up included) may spend before it is killed: several
times what it takes. Processor time, not the wall clock: other processes' turns on a busy
machine do not count, so whether a trial is killed depends on the trial, not on the load."""

_NO_GRASP = ((FailureKind.NO_GRASP,), ("target",))
_NOT_AT_IT = ((FailureKind.PRECONDITION,), ("graspable", "target"))
_BEYOND = ((FailureKind.UNREACHABLE,), ())
_INTO_CASE = ((FailureKind.COLLISION,), ("case",))
_INTO_BLOCK = ((FailureKind.COLLISION,), ("block",))
_NO_STAND = ((FailureKind.NO_GRASP, FailureKind.COLLISION), ("target",))
_FAR_PLACE = ((FailureKind.UNREACHABLE, FailureKind.COLLISION), ())
EXPECTED_FAILURES: dict[tuple[str, str], tuple[str, tuple[FailureKind, ...], tuple[str, ...]]] = {
    # (task, kind of trial): (failing state, kinds of failure, names its reason must name)
    ("reach", OUT_OF_REACH): ("reach", *_NO_GRASP),
    ("reach", ENCLOSED): ("reach", *_NO_GRASP),
    ("reach", INSIDE_OBSTACLE): ("reach", *_NO_GRASP),
    ("reach", BEYOND_REACH): ("reach", *_NO_STAND),
    ("position", BEYOND_REACH): ("position", *_FAR_PLACE),
    ("put_down", BEYOND_REACH): ("put_down/place", *_FAR_PLACE),
    ("pick_up", BEYOND_REACH): ("pick_up/reach", *_NO_STAND),
    ("grasp", OUT_OF_REACH): ("grasp", *_NOT_AT_IT),
    ("grasp", ENCLOSED): ("grasp", *_NOT_AT_IT),
    ("position", OUT_OF_REACH): ("position", *_BEYOND),
    ("position", ENCLOSED): ("position", *_INTO_CASE),
    ("position", INSIDE_OBSTACLE): ("position", *_INTO_BLOCK),
    ("put_down", OUT_OF_REACH): ("put_down/place", *_BEYOND),
    ("put_down", ENCLOSED): ("put_down/place", *_INTO_CASE),
    ("put_down", INSIDE_OBSTACLE): ("put_down/place", *_INTO_BLOCK),
    ("pick_up", OUT_OF_REACH): ("pick_up/reach", *_NO_GRASP),
    ("pick_up", ENCLOSED): ("pick_up/reach", *_NO_GRASP),
}
"""For each infeasible (task, kind of trial): the state that must fail first (a suffix of
its instance name), the kinds of failure it may fail with
(:class:`~taskmatrix.failures.FailureKind`), and the names its reason must name (each as a
word, whatever its case). A place in a case or a block must be refused for a collision
(``collision``) naming the case or the block; a place on the tall cabinet as out of reach
(``unreachable``); a grasp with the hand away from the object by its precondition
``graspable(target…)`` (``precondition``). An object on the counter beyond reach is
refused as one on the cabinet (``no-grasp``) or, when the reach looks for a place to stand
nearer it, for every such place is inside the counter (``collision``), naming the target; a
place there as out of reach (``unreachable``) or, when every place to stand from which the
arm would reach it is inside the counter, as that collision (``collision``: the kind is that
of what walking found, as for a place in a case). ``reach`` (and the reach of
``pick_up``) says only that the grasp skill has no reachable, collision-free grasp of the target
(``no-grasp``), whatever the cause (out of reach, in a case, in a block): it does not ask
the skill which it was."""

EXPECTED_LACKS: dict[tuple[str, str], tuple[str, tuple[FailureKind, ...], tuple[str, ...]]] = {
    ("put_down", LACKS_HEAD): ("put_down/look", (FailureKind.BAD_INPUT,), ("head",)),
}
"""For each (task, part lacking) of a trial that is run: as :data:`EXPECTED_FAILURES`. The
``look`` of ``put_down`` (a fixate) refuses a robot whose profile names no head: the robot
has nothing to look with. (A robot without a hand with fingers can do no trial task; those
trials are not run.)"""

TARGET = "target"
"""The name of the object a trial is about (clutter is ``clutter_1``, ...)."""


def trial_rng(key: TrialKey) -> np.random.Generator:
    """The trial's random numbers: a function of its key alone (stable across processes and
    Python versions: no ``hash()``).
    """
    entropy = [key.seed, zlib.crc32(key.robot.encode()), zlib.crc32(key.task.encode()),
               int(key.feasible)]
    return np.random.default_rng(np.random.SeedSequence(entropy))


def kind_of(key: TrialKey) -> str:
    """``feasible``, or how an infeasible trial is made so: the task's kinds in turn."""
    if key.feasible:
        return FEASIBLE
    kinds = INFEASIBLE_KINDS[key.task]
    return kinds[key.seed % len(kinds)]


def keys(robots: tuple[str, ...] | list[str] = ROBOTS, tasks: tuple[str, ...] | list[str] = TASKS,
         feasible: int = 10, infeasible: int = 3, first_seed: int = 0) -> list[TrialKey]:
    """Keys of a suite: per robot and task, ``feasible`` feasible trials and ``infeasible``
    infeasible ones (seeds from ``first_seed`` on).
    """
    out = []
    for robot in robots:
        for task in tasks:
            out += [TrialKey(robot, task, first_seed + i, True) for i in range(feasible)]
            out += [TrialKey(robot, task, first_seed + i, False) for i in range(infeasible)]
    return out


class _Layout:
    """The room as it is drawn, with helpers to place things in it."""

    def __init__(self, key: TrialKey, rng: np.random.Generator, standing: bool) -> None:
        self.rng = rng
        self.robot = key.robot
        self.standing = standing  # it cannot walk: everything within reach of where it stands
        self.robot_xy = np.array([BASE_X.get(key.robot, 0.0) + rng.uniform(-0.03, 0.03),
                                  rng.uniform(-0.05, 0.05)])
        self.robot_yaw = float(rng.uniform(-0.1, 0.1))
        self.edge = TABLE_EDGE + float(rng.uniform(-0.03, 0.03))
        self.depth = float(rng.uniform(0.7, 0.9))
        self.width = float(rng.uniform(1.0, 1.4))
        self.table_y = float(rng.uniform(-0.1, 0.1))
        self.height = float(rng.uniform(0.73, 0.77))
        self.fixtures: list[dict[str, Any]] = [*scenes.walls(), scenes.table(
            "table", self.edge + self.depth / 2, self.table_y, self.depth, self.width,
            self.height)]
        self.objects: list[dict[str, Any]] = []
        self.kinds: dict[str, str] = {}  # the kind of each object drawn, by name
        self.taken: list[tuple[float, float, float]] = []  # (x, y, radius) on the table top
        side = 1.0 if rng.uniform() < 0.5 else -1.0
        self.beside_y = self.table_y + side * (self.width / 2 + float(rng.uniform(0.35, 0.6)))
        self.beside_x = self.edge + float(rng.uniform(0.0, 0.4))

    def draw_object(self, name: str, x: float, y: float, z: float, shape: str | None = None
                    ) -> dict[str, Any]:
        """A ball, a cup or a carton (``shape``, else drawn), or an object of another kind of
        :data:`~taskmatrix.trials.families.KINDS` (``shape``), of a drawn size, resting at
        (x, y) on height ``z``.
        """
        rng = self.rng
        drawn = str(rng.choice(["ball", "cup", "carton"]))
        shape = shape or drawn
        self.kinds[name] = shape
        if shape in SIZES:
            return self._draw_kind(name, x, y, z, shape)
        u = families.UPRIGHT_SIZES
        if shape == "ball":
            return scenes.ball(name, x, y, z, float(rng.uniform(*u["ball"]["radius"])))
        if shape == "cup":
            return scenes.cup(name, x, y, z, float(rng.uniform(*u["cup"]["radius"])),
                              float(rng.uniform(*u["cup"]["length"])))
        size = (float(rng.uniform(*u["carton"]["x"])), float(rng.uniform(*u["carton"]["y"])),
                float(rng.uniform(*u["carton"]["z"])))
        return scenes.carton(name, x, y, z, size, float(rng.uniform(-0.4, 0.4)))

    def _draw_kind(self, name: str, x: float, y: float, z: float, kind: str
                   ) -> dict[str, Any]:
        """An object of a kind of :data:`~taskmatrix.trials.families.SIZES`, its sizes
        drawn from their ranges, resting at (x, y) on height ``z``.
        """
        rng = self.rng
        size = {k: float(rng.uniform(*v)) for k, v in SIZES[kind].items()}
        if kind == "hammer":
            return scenes.tool(name, x, y, z, float(rng.uniform(-np.pi, np.pi)),
                               (size["radius"], size["length"]),
                               head=(size["head_x"], size["head_y"], 2 * size["radius"]))
        if kind == "screwdriver":
            return scenes.tool(name, x, y, z, float(rng.uniform(-np.pi, np.pi)),
                               (size["radius"], size["length"]), shaft=(0.003, size["shaft"]),
                               color="#d4a017")
        if kind == "bottle":
            return scenes.bottle(name, x, y, z, (size["radius"], size["length"]),
                                 (size["neck_radius"], size["neck_length"]))
        obj = scenes.carton(name, x, y, z, (size["x"], size["y"], size["z"]),
                            float(rng.uniform(-np.pi / 2, np.pi / 2)),
                            "#1f1f24" if kind == "phone" else "#7d2e2e")
        obj["mass"] = 0.18 if kind == "phone" else 0.4
        return obj

    def retable(self, depth: float, height: float) -> None:
        """The table made ``depth`` deep and its top ``height`` high (its near edge, width and
        place as drawn).
        """
        self.depth, self.height = depth, height
        self.fixtures[-1] = scenes.table("table", self.edge + depth / 2, self.table_y, depth,
                                         self.width, height)

    def make_counter(self, far: float) -> None:
        """The table made a solid counter from one side wall to the other, as high, its
        front where the table's near edge was, with a frame ``far`` in from its front.
        """
        (_, y0), (x1, y1) = scenes.ROOM["min"], scenes.ROOM["max"]
        self.depth = x1 - self.edge - 0.001  # to the far wall
        self.width, self.table_y = y1 - y0 - 0.002, (y0 + y1) / 2
        self.fixtures[-1] = scenes.counter(self.edge, self.depth, self.height, far)

    def wall_by(self, obj: dict[str, Any]) -> str:
        """A board standing on the table beside the object (left or right) or behind it,
        :data:`WALL_GAP` from it; where it is.
        """
        rng = self.rng
        where = str(rng.choice(["left", "right", "behind"]))
        gap = float(rng.uniform(*WALL_GAP))
        length, height = float(rng.uniform(0.3, 0.4)), float(rng.uniform(0.25, 0.45))
        lo, hi = scenes.bounds(obj)
        ox, oy = obj["pose"]["xyz"][0], obj["pose"]["xyz"][1]
        t = 0.02
        if where == "behind":
            x, y, size = ox + hi[0] + gap + t / 2, oy, (t, length, height)
        else:
            x = self.edge + 0.01 + length / 2
            y = oy + hi[1] + gap + t / 2 if where == "left" else oy + lo[1] - gap - t / 2
            size = (length, t, height)
        self.fixtures.append(scenes.panel(x, y, self.height, size))
        self.taken.append((x, y, length / 2 + 0.05))
        return f"{100 * gap:.0f} cm from a board {where} it"

    def shelf_over(self, obj: dict[str, Any]) -> str:
        """A shelf standing on the table over the object, its board :data:`SHELF_CLEARANCE`
        over the object's top; what it is.
        """
        rng = self.rng
        lo, hi = scenes.bounds(obj)
        ox, oy, oz = obj["pose"]["xyz"]
        clear = float(oz + hi[2] - self.height + rng.uniform(*SHELF_CLEARANCE))
        depth = float(rng.uniform(0.25, 0.35))
        half = float(max(hi[1], -lo[1]))
        inner = 2 * half + 2 * float(rng.uniform(0.08, 0.14))
        x = self.edge + float(rng.uniform(0.0, 0.03)) + depth / 2
        self.fixtures.append(scenes.shelf(x, oy, self.height, depth, inner, clear))
        self.taken.append((x, oy, max(depth, inner) / 2 + 0.05))
        return f"under a shelf's board {100 * (clear - (oz + hi[2] - self.height)):.0f} cm over it"

    def target_on_table(self, shape: str | None) -> dict[str, Any]:
        """The object, 4 cm to 14 cm in from the near edge, up to 0.3 m to either side (for
        a robot that cannot walk: up to :data:`STANDING_DEPTH` in, :data:`STANDING_SIDE` to
        either side of it).
        """
        half = self.width / 2 - 0.1
        if self.standing:
            y = self.robot_xy[1] + self.rng.uniform(-STANDING_SIDE, STANDING_SIDE)
        else:
            y = self.rng.uniform(-0.3, 0.3)
        y = float(np.clip(y, self.table_y - half, self.table_y + half))
        obj = self.draw_object(TARGET, 0.0, y, self.height, shape)
        lo, _ = scenes.bounds(obj)
        x = self.edge + float(self.rng.uniform(0.04, STANDING_DEPTH if self.standing
                                               else 0.14)) - float(lo[0])
        obj["pose"]["xyz"][0] = scenes.r(x)
        lo, hi = scenes.bounds(obj)
        self.taken.append((x, y, max(0.15, float(np.hypot(*(hi - lo)[:2])) / 2 + 0.06)))
        return obj

    def free_spot(self, radius: float, *, target: tuple[float, float] | None = None,
                  depth: tuple[float, float] | None = None, tries: int = 50
                  ) -> tuple[float, float] | None:
        """A spot on the table top ``radius`` clear of everything placed there, not in the
        corridor between the robot and ``target``, its centre ``depth`` (a range) in from
        the near edge (anywhere on the table when None); None when none is found.
        """
        near, far = depth or (radius + 0.03, self.depth - radius - 0.03)
        for _ in range(tries):
            x = self.edge + float(self.rng.uniform(near, far))
            y = self.table_y + float(self.rng.uniform(-1, 1)) * (self.width / 2 - radius - 0.03)
            if any(np.hypot(x - tx, y - ty) < radius + tr for tx, ty, tr in self.taken):
                continue
            if target is not None and x < target[0] + 0.05 and abs(y - target[1]) < 0.12:
                continue
            self.taken.append((x, y, radius))
            return x, y
        return None

    def place_spot(self, obj: dict[str, Any], half: float) -> tuple[float, float, float]:
        """Where a case or a block (``half`` its half width) for a place goes: 30 cm to the
        side of the object, as far in from the table's edge as it is (but clear of the
        edge), so that the place is as reachable as the object was. (x, y, top height).
        """
        ox, oy = obj["pose"]["xyz"][0], obj["pose"]["xyz"][1]
        x = max(ox, self.edge + half + 0.01)
        y = oy - 0.3 if oy > self.robot_xy[1] else oy + 0.3
        self.taken.append((x, y, half + 0.05))
        return x, y, self.height

    def clutter(self, target: tuple[float, float]) -> None:
        """Up to three objects on the table and two crates on the floor."""
        for i in range(int(self.rng.integers(0, 4))):
            spot = self.free_spot(0.06, target=target)
            if spot is not None:
                obj = self.draw_object(f"clutter_{i + 1}", spot[0], spot[1], self.height)
                obj["color"] = "#9b59b6"
                self.objects.append(obj)
        for i in range(int(self.rng.integers(0, 3))):
            for _ in range(50):
                x, y = self.rng.uniform(-2.5, 2.5), self.rng.uniform(-2.0, 2.0)
                far = np.hypot(x - self.robot_xy[0], y - self.robot_xy[1]) > 1.0
                off_table = not (self.edge - 0.4 < x < self.edge + self.depth + 0.4
                                 and abs(y - self.table_y) < self.width / 2 + 0.4)
                off_beside = np.hypot(x - self.beside_x, y - self.beside_y) > 0.8
                off_crates = all(np.hypot(x - f["pose"]["xyz"][0], y - f["pose"]["xyz"][1])
                                 > CRATE_SPACING for f in self.fixtures
                                 if f["name"].startswith("crate"))
                if far and off_table and off_beside and off_crates:
                    size = (float(self.rng.uniform(0.2, 0.4)), float(self.rng.uniform(0.2, 0.4)),
                            float(self.rng.uniform(0.2, 0.6)))
                    self.fixtures.append(scenes.crate(f"crate_{i + 1}", float(x), float(y), size,
                                                      float(self.rng.uniform(-1.5, 1.5))))
                    break

    def scene(self, key: TrialKey) -> dict[str, Any]:
        """The scene file's contents."""
        placement = {"x": scenes.r(self.robot_xy[0]), "y": scenes.r(self.robot_xy[1]),
                     "yaw": scenes.r(self.robot_yaw)}
        return {
            "name": f"trial_{key.robot}_{key.task}_{key.seed}_"
                    f"{'feasible' if key.feasible else 'infeasible'}",
            "description": f"generated trial {key.label}",
            "bounds": {"min": list(scenes.ROOM["min"]), "max": list(scenes.ROOM["max"])},
            "floor_height": 0.0,
            "placements": {"default": placement, key.robot: placement},
            "fixtures": self.fixtures,
            "objects": self.objects,
        }


def generate(key: TrialKey, parts: Parts | None = None) -> Trial:
    """The trial of ``key`` on a robot whose body has ``parts`` (all a trial may need when
    None; see the module's docstring). Unknown tasks are a ValueError.
    """
    if key.task not in TASKS:
        raise ValueError(f"unknown trial task '{key.task}'; known: {', '.join(TASKS)}")
    parts = parts or Parts()
    rng = trial_rng(key)
    lacking = parts.lacking(key.task)
    if (lacking is None and not key.feasible and parts.takes is not None
            and not families.kinds_taken(UPRIGHT, parts.takes)):
        lacking = LACKS_UPRIGHT  # no object to build the infeasible kinds about
    # a trial the robot lacks a part for is drawn as a feasible one: that part is all it lacks
    kind = kind_of(key) if lacking is None else FEASIBLE
    drawn_feasible = kind == FEASIBLE
    lay = _Layout(key, rng, standing=not parts.walks)
    place_kind = key.task in ("position", "put_down")  # infeasible by where it goes
    # an infeasible trial's object is a ball, which every bundled hand can take from a
    # table: without what makes the trial infeasible, it would be feasible
    # a trial the robot lacks a part for is drawn as the trials always drew them (upright):
    # what it lacks is then all that stands in its way
    family = family_of(key, parts) if drawn_feasible and lacking is None else UPRIGHT
    upright = families.kinds_taken(UPRIGHT, parts.takes)
    kind_drawn: str | None = None if drawn_feasible else _infeasible_kind(parts)
    if family not in (UPRIGHT, TABLES):  # (the upright draw is the one the trials always had)
        kind_drawn = str(rng.choice(families.kinds_taken(family, parts.takes)))
    elif drawn_feasible and len(upright) < len(families.KINDS[UPRIGHT]):
        # hands that take some upright kinds only (Baxter's, none): those (a body that
        # takes them all draws as the trials always drew)
        kind_drawn = str(rng.choice(upright)) if upright else _infeasible_kind(parts)
    if family == TABLES:
        lay.retable(float(rng.uniform(*TABLE_DEPTHS)), float(rng.uniform(*TABLE_HEIGHTS)))
    far = float(rng.uniform(*BEYOND)) if kind == BEYOND_REACH else 0.0
    if kind == BEYOND_REACH:
        lay.make_counter(far)
    obj = lay.target_on_table(kind_drawn)
    ox, oy = obj["pose"]["xyz"][0], obj["pose"]["xyz"][1]
    hx, hy, hz = scenes.half_extents(obj) if "shape" in obj else (0.0, 0.0, 0.0)
    expect = Expectation()
    what = (f"{lay.kinds[TARGET]} {100 * (ox + scenes.bounds(obj)[0][0] - lay.edge):.0f} cm in "
            f"from the table's edge")
    if family == TABLES:
        what += f", on a table {lay.height:.2f} m high and {lay.depth:.2f} m deep"
    elif family == BY_WALL:
        what += ", " + lay.wall_by(obj)
    elif family == UNDER_SHELF:
        what += ", " + lay.shelf_over(obj)

    if kind == OUT_OF_REACH:
        top = float(rng.uniform(*CABINET_TOP))
        lay.fixtures.append(scenes.cabinet(lay.beside_x, lay.beside_y, top))
        if not place_kind:  # the object stands on the cabinet
            obj = lay.draw_object(TARGET, lay.beside_x, lay.beside_y, top,
                                  _infeasible_kind(parts))
            what = f"{lay.kinds[TARGET]} on a cabinet {top:.2f} m high"
        else:
            what += f", to go on a cabinet {top:.2f} m high"
    elif kind == ENCLOSED:
        if not place_kind:
            gap = rng.uniform(0.02, 0.05, 3)
            inner = (2 * hx + 2 * gap[0], 2 * hy + 2 * gap[1], 2 * hz + gap[2])
            lay.fixtures.append(scenes.case(ox, oy, lay.height, inner))
            what += ", in a closed glass case"
        else:
            cx, cy, cz = lay.place_spot(obj, PLACE_SIZE[0] / 2 + scenes.WALL)
            side = PLACE_SIZE[0]
            lay.fixtures.append(scenes.case(cx, cy, cz, (side, side, side)))
            what += ", to go into a closed glass case"
    elif kind == BEYOND_REACH:
        where = f"on a counter that spans the room, {100 * far:.0f} cm in from its front"
        if not place_kind:  # the object is far in on the counter
            lay.taken.clear()
            y = float(lay.robot_xy[1] + rng.uniform(-STANDING_SIDE, STANDING_SIDE))
            obj = lay.draw_object(TARGET, lay.edge + far, y, lay.height, _infeasible_kind(parts))
            lay.taken.append((lay.edge + far, y, 0.15))
            what = f"{lay.kinds[TARGET]} {where}"
        else:
            what = what.replace("table's edge", "counter's front") + f", to go {where}"
    elif kind == INSIDE_OBSTACLE:
        if not place_kind:  # the object is embedded in a solid block
            pad = rng.uniform(0.02, 0.05, 3)
            size = (2 * hx + 2 * pad[0], 2 * hy + 2 * pad[1], 2 * hz + pad[2])
            lay.fixtures.append(scenes.block(ox, oy, lay.height, size))
            obj["overlaps"] = ["block"]  # on purpose (the scene check refuses overlaps)
            what += ", embedded in a solid block"
        else:
            sx, sy, sz = (float(s) for s in rng.uniform(*PLACE_SIZE, 3))
            bx, by, bz = lay.place_spot(obj, max(sx, sy) / 2)
            lay.fixtures.append(scenes.block(bx, by, bz, (sx, sy, sz)))
            what += ", to go inside a solid block"
    lay.objects.insert(0, obj)
    lay.clutter((obj["pose"]["xyz"][0], obj["pose"]["xyz"][1]))

    setup: tuple[Step, ...] = ()
    reach = Step("task", "reach", {"target": TARGET, "hand": "auto", "use_base": True})
    grasp = Step("task", "grasp", {"object": TARGET, "hand": "auto"})
    if key.task == "reach":
        program = reach
        expect = Expectation("reach", {"object": TARGET})
    elif key.task == "grasp":
        setup = (reach,) if drawn_feasible else ()
        program = grasp
        expect = Expectation("grasp", {"object": TARGET})
        if not drawn_feasible:
            what += " (the hand is not at it)"
    elif key.task == "position":
        setup = (reach, grasp)
        target = _position_target(lay, rng, obj, kind)
        program = Step("task", "position", {"object": TARGET, "target": target,
                                            "use_base": True})
        expect = Expectation("position", {"object": TARGET, "target": target})
    elif key.task == "pick_up":
        program = Step("behaviour", "pick_up", {"object": TARGET})
        expect = Expectation("pick_up", {"object": TARGET, "lift": 0.15})
    else:  # put_down
        target_name = _put_down_target(lay, rng, kind)
        program = Step("behaviour", "put_down", {"object": TARGET, "target": target_name})
        expect = Expectation("put_down", {"object": TARGET, "target": target_name})
        if kind == FEASIBLE:
            what += f", to go on the {target_name.replace('_', ' ')}"

    if lacking is not None:
        kind = lacking
        expected = EXPECTED_LACKS.get((key.task, lacking))
        if expected is None:  # not run (see LACKING_KINDS)
            expect = Expectation()
        else:
            failing, failure_kinds, names = expected
            expect = Expectation(failing=failing, kinds=tuple(str(k) for k in failure_kinds),
                                 names=names)
        what += (f"; {key.robot} lacks {LACKING_KINDS[lacking]}, which {key.task} needs: "
                 + ("it must fail saying so" if expected else "not run"))
    elif not key.feasible:
        failing, failure_kinds, names = EXPECTED_FAILURES[(key.task, kind)]
        expect = Expectation(failing=failing, kinds=tuple(str(k) for k in failure_kinds),
                             names=names)
    if lay.standing:
        what += (f"; {key.robot} cannot walk: " + ("drawn" if kind not in INFEASIBLE_KINDS[
            key.task] else "but for what makes it infeasible, drawn") + " within reach of "
                 "where it stands")
    clutter = len(lay.objects) - 1
    crates = sum(f["name"].startswith("crate") for f in lay.fixtures)
    tags = {"family": family, "shape": lay.kinds[TARGET], "clutter": clutter, "crates": crates}
    measured = set(families.MEASURED) | set(families.UPRIGHT_SIZES)
    if parts.takes is not None and not measured <= parts.takes:
        tags["not_taken"] = sorted(measured - parts.takes)
    if lay.standing:
        tags["standing"] = True
    return Trial(
        key=key, kind=kind, scene=lay.scene(key), setup=setup, program=program, expect=expect,
        tags=tags,
        posture_seed=int(rng.integers(0, 2**31 - 1)), posture_spread=POSTURE_SPREAD,
        max_time=MAX_TIME[key.task], processor_budget=PROCESSOR_BUDGET[key.task],
        description=f"{key.task} on {key.robot}: {what}; {clutter} clutter object(s) on the "
                    f"table, {crates} crate(s) on the floor",
    )


def _infeasible_kind(parts: Parts) -> str:
    """The object of an infeasible trial: a ball, which every bundled hand but Baxter's
    takes from a table, else the first upright kind the body's hands take, so that the trial
    would be feasible but for what makes it not. For hands that take no upright kind (whose
    infeasible trials are ``lacks_upright``, not run), the object of an upright draw: the
    first kind of any family they take (Baxter's: a hammer).
    """
    taken = families.kinds_taken(UPRIGHT, parts.takes)
    if taken:
        return "ball" if "ball" in taken else taken[0]
    every = [k for f in families.FAMILIES for k in families.kinds_taken(f, parts.takes)]
    return every[0] if every else "ball"  # (its infeasible trials are lacks_upright)


def family_of(key: TrialKey, parts: Parts | None = None) -> str:
    """The family of a feasible trial's object: the families drawn for the body's hands and
    the task (:func:`~taskmatrix.trials.families.drawable`), in turn with the seed.
    """
    drawn = families.drawable((parts or Parts()).takes, key.task)
    return drawn[key.seed % len(drawn)]


def _position_target(lay: _Layout, rng: np.random.Generator, obj: dict[str, Any],
                     kind: str) -> Any:
    """Where ``position`` moves the object: near where it was, or what makes it infeasible."""
    fixtures = {f["name"]: f for f in lay.fixtures}
    if kind == OUT_OF_REACH:
        cab = fixtures["cabinet"]
        top = 2 * cab["pose"]["xyz"][2]
        return {"xyz": [cab["pose"]["xyz"][0], cab["pose"]["xyz"][1], scenes.r(top + 0.1)],
                "tolerance": 0.03}
    if kind == BEYOND_REACH:  # over the counter's far frame
        counter = fixtures["counter"]
        x = counter["pose"]["xyz"][0] + counter["frames"]["far"]["xyz"][0]
        z = obj["pose"]["xyz"][2] - lay.height + counter["frames"]["far"]["xyz"][2]
        return {"xyz": [scenes.r(x), 0.0, scenes.r(z + 0.01)], "tolerance": 0.03}
    if kind in (ENCLOSED, INSIDE_OBSTACLE):  # where the object would rest, in the case
        f = fixtures["case" if kind == ENCLOSED else "block"]
        z = obj["pose"]["xyz"][2]
        return {"xyz": [f["pose"]["xyz"][0], f["pose"]["xyz"][1], scenes.r(z + 0.01)],
                "tolerance": 0.03}
    if rng.uniform() < 0.3:
        return "table"
    x, y, z = obj["pose"]["xyz"]
    lo, hi = scenes.bounds(obj)
    for _ in range(50):  # the first point where the object is clear of a board on the table
        if lay.standing:  # within reach of where it stands
            point = [scenes.r(x + rng.uniform(-0.05, 0.05)), scenes.r(y + rng.uniform(-0.1, 0.1)),
                     scenes.r(z + rng.uniform(0.08, 0.2))]
        else:
            point = [scenes.r(x + rng.uniform(-0.05, 0.1)), scenes.r(y + rng.uniform(-0.15, 0.15)),
                     scenes.r(z + rng.uniform(0.08, 0.25))]
        if "panel" not in fixtures or _clear(fixtures["panel"], np.asarray(point) + lo,
                                             np.asarray(point) + hi, PANEL_CLEARANCE):
            return {"xyz": point, "tolerance": 0.03}
    return "table"  # no point drawn clear of the board: put it back on the table


def _clear(fixture: dict[str, Any], lo: Any, hi: Any, margin: float) -> bool:
    """Whether a box (``lo``, ``hi``) is at least ``margin`` from a fixture of one box, not
    turned.
    """
    centre = np.asarray(fixture["pose"]["xyz"], dtype=float)
    half = np.asarray(fixture["shape"]["box"], dtype=float) / 2 + margin
    return bool(np.any(hi <= centre - half) or np.any(lo >= centre + half))


def _put_down_target(lay: _Layout, rng: np.random.Generator, kind: str) -> str:
    """What ``put_down`` puts the object on: the table or a side table, or what makes it
    infeasible.
    """
    if kind == OUT_OF_REACH:
        return "cabinet"
    if kind == ENCLOSED:
        return "case.inside"
    if kind == INSIDE_OBSTACLE:
        return "block.inside"
    if kind == BEYOND_REACH:
        return "counter.far"
    if rng.uniform() < 0.5 or lay.standing:  # the side table is beside the table: a walk
        return "table"
    height = float(rng.uniform(SIDE_TABLE_LOW.get(lay.robot, SIDE_TABLE[0]), SIDE_TABLE[1]))
    lay.fixtures.append(scenes.table("side_table", lay.beside_x, lay.beside_y, 0.5, 0.5,
                                     height, "#a0522d"))
    return "side_table"
