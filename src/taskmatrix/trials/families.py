"""The families of object a trial is about, their sizes, and which of them a hand takes.

A feasible trial's object is of one family (:data:`FAMILIES`), chosen by its seed: the
families a body's hands take (:func:`drawable`), in turn (seed modulo their number). Each
family draws an object of one of its kinds (:data:`KINDS`) at a size drawn from the kind's
ranges (:data:`SIZES`, what people meet: never sized to pass):

- ``upright``: a ball, a cup or a small carton standing on the table (the kinds the trials
  always drew, drawn as they always were);
- ``tool``: a tool lying flat on the table, a handle and a head (a hammer) or a handle and a
  shaft (a screwdriver), taken by the handle;
- ``flat``: a phone or a book lying flat;
- ``bottle``: an upright bottle with a neck, taken by its body;
- ``by_wall``: a cup or a carton 1 cm to 3 cm from a board standing on the table (beside it or
  behind it: a partition, a cabinet's side);
- ``under_shelf``: a cup or a carton under a shelf's board, 5 cm to 8 cm over its top
  (``reach`` and ``grasp`` only: every other task lifts the object straight up, into the
  board; :data:`FAMILY_TASKS`);
- ``table``: a ball, a cup or a carton on a table of another height (0.66 m to 0.92 m: a
  low desk to a kitchen counter) and depth (0.5 m to 1.0 m).

**What a hand takes** (:func:`measure`): some kinds a hand cannot take, by its build: a
phone lying flat is too thin for fingers that meet the table first, a book wider than the
hand opens. Each such kind (:data:`MEASURED`) is measured on the body's own hands with the
grasp skill (its placements of the part a hand takes, resting on a surface as the trial lays
it, or standing upright), at the kind's smallest and at its largest size: the kind is drawn
for the body when one hand has a placement at both. The upright kinds, which every hand
with the width takes, are measured by the hand's opening alone: drawn when a hand opens
wider than the kind is across at its largest (Baxter's grippers, 5.7 cm open, take no ball,
cup or carton so, and its trials draw the tools it takes; an infeasible trial's object is a
ball where a hand takes balls, else the first kind it takes). A kind no hand takes is not drawn (the
family draws its other kinds; a family none of whose kinds a hand takes is not drawn: the
seed cycles through the others), and the trials' records say what was measured
(:class:`~taskmatrix.trials.spec.Parts` ``takes``). The measurement reads the hand, never the
robot's name; a grasp skill that cannot say (no ``rest_placements``) takes every kind.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from taskmatrix.world.shapes import Box, Cylinder, Shape

UPRIGHT = "upright"
TOOL = "tool"
FLAT = "flat"
BOTTLE = "bottle"
BY_WALL = "by_wall"
UNDER_SHELF = "under_shelf"
TABLES = "table"

FAMILIES = (UPRIGHT, TOOL, FLAT, BOTTLE, BY_WALL, UNDER_SHELF, TABLES)
"""The families, in the order the seed cycles through them (see the module's docstring)."""

KINDS: dict[str, tuple[str, ...]] = {
    UPRIGHT: ("ball", "cup", "carton"),
    TOOL: ("hammer", "screwdriver"),
    FLAT: ("phone", "book"),
    BOTTLE: ("bottle",),
    BY_WALL: ("cup", "carton"),
    UNDER_SHELF: ("cup", "carton"),
    TABLES: ("ball", "cup", "carton"),
}
"""The kinds of object each family draws from."""

FAMILY_TASKS: dict[str, tuple[str, ...]] = {UNDER_SHELF: ("reach", "grasp")}
"""The tasks a family is drawn for when not all (a family not listed: every task)."""

SIZES: dict[str, dict[str, tuple[float, float]]] = {
    # metres; what people meet
    "hammer": {"radius": (0.014, 0.018), "length": (0.22, 0.32), "head_x": (0.025, 0.035),
               "head_y": (0.09, 0.12)},
    "screwdriver": {"radius": (0.014, 0.018), "length": (0.09, 0.12),
                    "shaft": (0.08, 0.15)},
    "phone": {"x": (0.14, 0.165), "y": (0.068, 0.078), "z": (0.0075, 0.010)},
    "book": {"x": (0.17, 0.24), "y": (0.11, 0.17), "z": (0.015, 0.035)},
    "bottle": {"radius": (0.030, 0.040), "length": (0.16, 0.26), "neck_radius": (0.012, 0.015),
               "neck_length": (0.05, 0.08)},
}
"""The ranges of the sizes of the kinds the upright draw does not have: a hammer's handle 2.8
cm to 3.6 cm across and 22 cm to 32 cm long, its head 9 cm to 12 cm across; a screwdriver's
handle as thick, 9 cm to 12 cm long, its shaft 8 cm to 15 cm; a phone 14 cm to 16.5 cm by
6.8 cm to 7.8 cm, 7.5 mm to 10 mm thick; a book from a paperback's 17 cm by 11 cm to 24 cm by
17 cm, 1.5 cm to 3.5 cm thick; a bottle 6 cm to 8 cm across, its body 16 cm to 26 cm tall, a
neck 2.4 cm to 3 cm across and 5 cm to 8 cm tall."""

UPRIGHT_SIZES: dict[str, dict[str, tuple[float, float]]] = {
    "ball": {"radius": (0.03, 0.036)},
    "cup": {"radius": (0.035, 0.042), "length": (0.09, 0.11)},
    "carton": {"x": (0.045, 0.06), "y": (0.045, 0.06), "z": (0.08, 0.10)},
}
"""Metres: the ranges of the sizes of the kinds the trials always drew, standing upright: a
ball 6 cm to 7.2 cm across, a cup 7 cm to 8.4 cm across and 9 cm to 11 cm tall, a carton 4.5
cm to 6 cm by as much, 8 cm to 10 cm tall."""

MEASURED = ("hammer", "screwdriver", "phone", "book", "bottle")
"""The kinds whose take by a hand is measured by its placements (:func:`measure`); the
upright kinds by its opening alone (:func:`upright_width`)."""


def upright_width(kind: str) -> float:
    """Metres: how wide an upright kind of :data:`UPRIGHT_SIZES` is across its narrowest, at
    its largest size (a carton across its narrower side).
    """
    u = UPRIGHT_SIZES[kind]
    if kind in ("ball", "cup"):
        return 2.0 * u["radius"][1]
    return min(u["x"][1], u["y"][1])

_SIDEWAYS = np.array([1.0, 0.0, 0.0])  # from a lying cylinder's axis down to the surface
_DOWN = np.array([0.0, 0.0, -1.0])  # from a flat box down to the surface


def probes(kind: str) -> list[tuple[Shape, Any]]:
    """The part a hand takes of ``kind`` at its smallest and its largest size, with the
    direction (the part's frame) to the surface it rests on (None: upright, taken as it
    stands).
    """
    ends = (0, 1)
    s = SIZES[kind]
    if kind in ("hammer", "screwdriver"):
        return [(Cylinder(s["radius"][i], s["length"][i]), _SIDEWAYS) for i in ends]
    if kind == "bottle":
        return [(Cylinder(s["radius"][i], s["length"][i]), None) for i in ends]
    return [(Box(np.array([s["x"][i], s["y"][i], s["z"][i]])), _DOWN) for i in ends]


def measure(grasping: Any) -> frozenset[str]:
    """The kinds of :data:`MEASURED` some hand of ``grasping`` (a grasp skill) takes at both
    ends of their sizes (see the module's docstring), and every other kind.
    """
    every = {k for kinds in KINDS.values() for k in kinds}
    rest = getattr(grasping, "holds_resting", None) or getattr(grasping, "rest_placements",
                                                                None)
    upright = getattr(grasping, "placements", None)
    hands = sorted(getattr(getattr(grasping, "robot", None), "hands", {}) or {})
    if rest is None or upright is None or not hands:
        return frozenset(every)
    taken = set(every) - set(MEASURED) - set(UPRIGHT_SIZES)
    # the upright kinds every hand took as the trials always drew them, but one narrower than
    # them (Baxter's grippers, 5.7 cm open): by the opening, no search (seconds a kind)
    openings = [grasping.hand_axes(side)[3] for side in hands] if hasattr(
        grasping, "hand_axes") else [float("inf")]
    taken |= {k for k in UPRIGHT_SIZES if max(openings) > upright_width(k)}
    for kind in MEASURED:
        for side in hands:
            if all((upright(side, shape) if down is None else rest(side, shape, down))
                   for shape, down in probes(kind)):
                taken.add(kind)
                break
    return frozenset(taken)


def drawable(takes: frozenset[str] | None, task: str) -> tuple[str, ...]:
    """The families drawn for a body whose hands take the kinds ``takes`` (None: every
    kind) in trials of ``task``: those with a kind taken, drawn for the task.
    """
    return tuple(f for f in FAMILIES if task in FAMILY_TASKS.get(f, (task,))
                 and (takes is None or any(k in takes for k in KINDS[f])))


def kinds_taken(family: str, takes: frozenset[str] | None) -> tuple[str, ...]:
    """The kinds of ``family`` drawn for hands that take ``takes`` (None: every kind)."""
    return tuple(k for k in KINDS[family] if takes is None or k in takes)
