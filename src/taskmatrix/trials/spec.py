"""What a randomized trial is: its key, the scene it runs in, what runs, what must come out.

A trial is a pure function of its key, :class:`TrialKey` ``(robot, task, seed, feasible)``,
and of the :class:`Parts` the robot's body has (a base that walks, a head, a hand with
fingers: read from its body description, never from its name): the generator
(:func:`taskmatrix.trials.generator.generate`) turns them into a :class:`Trial` without
looking at any robot model, and the runner runs it in a process of its own forked from one
that has loaded only that robot, so that the outcome does not depend on which trials ran
before it, nor on where (a local worker or a Ray node).

A robot that lacks a part some trials need is measured on what it can do:

- one that cannot walk (a fixed base) gets trials drawn within reach of where it stands
  (:mod:`taskmatrix.trials.generator`), each one's description saying so;
- a trial whose task needs a part the robot lacks (``put_down`` looks at the object: a
  head) is of a class of its own, :data:`LACKING_KINDS`, whatever its key's ``feasible``:
  it must fail cleanly, saying what is missing, and it counts in neither the feasible
  success figures nor the infeasible ones (:func:`taskmatrix.trials.summary.summarize`).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

ROBOTS = ("talos", "romeo", "g1", "tiago", "panda", "pr2", "alex", "baxter")
"""The bundled robots trials run on: every one (``tests/test_trials.py`` checks it)."""

TASKS = ("reach", "grasp", "position", "put_down", "pick_up")
"""What a trial tests: three primitives, and the two demos that compose them."""

FEASIBLE = "feasible"
OUT_OF_REACH = "out_of_reach"
ENCLOSED = "enclosed"
INSIDE_OBSTACLE = "inside_obstacle"
BEYOND_REACH = "beyond_reach"

INFEASIBLE_KINDS: dict[str, tuple[str, ...]] = {
    "reach": (OUT_OF_REACH, ENCLOSED, INSIDE_OBSTACLE, BEYOND_REACH),
    "grasp": (OUT_OF_REACH, ENCLOSED),
    "position": (OUT_OF_REACH, ENCLOSED, INSIDE_OBSTACLE, BEYOND_REACH),
    "put_down": (OUT_OF_REACH, ENCLOSED, INSIDE_OBSTACLE, BEYOND_REACH),
    "pick_up": (OUT_OF_REACH, ENCLOSED, BEYOND_REACH),
}
"""Ways a trial of each task is made infeasible:

- ``out_of_reach``: the object (or the place) is on top of a cabinet 2.3 m to 2.4 m high,
  above every bundled robot's reach even when it walks; for ``grasp``, the hand is not at
  the object;
- ``enclosed``: the object (or, for ``position`` and ``put_down``, the place) is inside a
  closed glass case;
- ``inside_obstacle``: the object is embedded in a solid block (``reach``), or the place is
  inside one (``position``, ``put_down``);
- ``beyond_reach``: the hard one. The table is a solid counter from one side wall of the room
  to the other (nothing walks round it, nothing stands under it), and the object (or the
  place) is on it just beyond the reach of the longest bundled arm: farther in from its front
  than the whole chain from a robot's base to its grasp frame is long
  (:data:`~taskmatrix.trials.generator.BEYOND`; ``tests/test_trials.py`` measures every
  bundled robot's chain). Nothing else stands in the way.
"""


LACKS_HEAD = "lacks_head"
LACKS_FINGERS = "lacks_fingers"
LACKS_UPRIGHT = "lacks_upright"
LACKING_KINDS: dict[str, str] = {
    LACKS_HEAD: "a head (the view frame and the joints that aim it)",
    LACKS_FINGERS: "a hand with fingers",
    LACKS_UPRIGHT: "a hand that takes a ball, a cup or a carton (what an infeasible trial's "
                   "case, block and cabinet are made about)",
}
"""Kinds of trial that the robot cannot do by construction, for want of a part of its body,
and the part:

- ``lacks_head``: ``put_down`` (the demo) looks at the object while it puts it down; a
  robot without a head must fail at the look (``bad-input``), saying it has nothing to look
  with;
- ``lacks_fingers``: every trial task is a reach to a grasp, judged by a closing of the
  fingers: a robot without a hand with fingers can do none; its trials are not run (status
  ``not-run``);
- ``lacks_upright``: an infeasible trial is built about an object every hand with the width
  takes (a ball), so that it would be feasible but for what makes it not; a body whose hands
  take no ball, cup or carton (Baxter's grippers, 5.7 cm open, as measured) has no such
  object, and its infeasible trials are not run.
"""
NEEDS: dict[str, tuple[str, ...]] = {
    "reach": (LACKS_FINGERS,), "grasp": (LACKS_FINGERS,), "position": (LACKS_FINGERS,),
    "pick_up": (LACKS_FINGERS,), "put_down": (LACKS_FINGERS, LACKS_HEAD),
}
"""What each task needs beyond an arm, as the kind of trial it is without it, in the order
they are looked at."""


@dataclass(frozen=True)
class Parts:
    """What a robot's body has that a trial may need, read from its body description
    (:meth:`of`; a :class:`~taskmatrix.skills.body.Body`), never from its name.

    Attributes:
        walks: a base that moves (not ``fixed``): what is out of the arms' reach from where
            it stands can be walked to.
        looks: a head: a view frame and the joints that aim it.
        grasps: a hand with fingers.
        takes: the kinds of object (:data:`taskmatrix.trials.families.KINDS`) its hands
            take, as measured on them with its grasp skill
            (:func:`taskmatrix.trials.families.measure`); None: every kind.
    """

    walks: bool = True
    looks: bool = True
    grasps: bool = True
    takes: frozenset[str] | None = None

    @staticmethod
    def of(body: Any, takes: frozenset[str] | None = None) -> Parts:
        """The parts of ``body`` (a :class:`~taskmatrix.skills.body.Body`), its hands taking
        the kinds ``takes`` (None: every kind).
        """
        return Parts(walks=body.base is not None,
                     looks=body.head is not None and body.view_axis is not None,
                     grasps=any(h.has_fingers for h in body.hands.values()),
                     takes=takes)

    def lacking(self, task: str) -> str | None:
        """The kind (:data:`LACKING_KINDS`) of a trial of ``task`` for want of a part, or
        None when the robot has all the task needs.
        """
        has = {LACKS_FINGERS: self.grasps, LACKS_HEAD: self.looks}
        return next((kind for kind in NEEDS[task] if not has[kind]), None)

    def describe(self) -> str:
        """``no head, a fixed base`` (empty when nothing is missing)."""
        missing = [what for what, has in (("a fixed base", not self.walks),
                                          ("no head", not self.looks),
                                          ("no hand with fingers", not self.grasps)) if has]
        return ", ".join(missing)


@dataclass(frozen=True, order=True)
class TrialKey:
    """What a trial is a function of."""

    robot: str
    task: str
    seed: int
    feasible: bool

    @property
    def label(self) -> str:
        """``talos/reach/17/feasible``."""
        feasible = "feasible" if self.feasible else "infeasible"
        return f"{self.robot}/{self.task}/{self.seed}/{feasible}"


@dataclass(frozen=True)
class Step:
    """A program to run: a primitive (``task``) or a demo behaviour file (``behaviour``,
    a name in ``examples/programs``), with its arguments.
    """

    kind: str  # "task" or "behaviour"
    name: str
    args: dict[str, Any] = field(default_factory=dict)

    def describe(self) -> str:
        """``reach(target=ball, use_base=True)``."""
        args = ", ".join(f"{k}={v}" for k, v in self.args.items())
        return f"{self.name}({args})"


@dataclass(frozen=True)
class Expectation:
    """What must come out of the program under test.

    A feasible trial must complete and leave the world as ``check`` says (see
    :mod:`taskmatrix.trials.checks`). An infeasible one must end in ``task-failed``
    (status ``failed``), within its budget, the first failure being in the state
    ``failing`` (a suffix of the failing instance's name, ``reach`` or ``pick/reach``), of
    one of the ``kinds`` (:class:`~taskmatrix.failures.FailureKind` values), with a reason
    that names each of ``names`` (as a word, whatever its case: the object at fault, the
    condition).
    """

    check: str = ""
    check_args: dict[str, Any] = field(default_factory=dict)
    failing: str = ""
    kinds: tuple[str, ...] = ()
    names: tuple[str, ...] = ()


@dataclass(frozen=True)
class Trial:
    """A generated trial.

    Attributes:
        key: what it is a function of.
        kind: ``feasible``, how it was made infeasible (:data:`INFEASIBLE_KINDS`), or the
            part the robot lacks for it (:data:`LACKING_KINDS`).
        scene: the scene file's contents (a YAML-ready mapping).
        setup: programs run first, not measured (a reach and a grasp before a ``position``).
        program: the program under test.
        expect: what must come out of it.
        tags: what was drawn, for breakdowns: ``family`` (the object's family,
            :data:`taskmatrix.trials.families.FAMILIES`), ``shape`` (its kind: ball, cup,
            carton, hammer, screwdriver, phone, book, bottle), ``clutter``
            (objects on the table besides the object), ``crates`` (on the floor),
            ``standing`` (True: drawn within reach of where the robot stands, for it cannot
            walk).
        posture_seed: seed of the start posture's perturbation of the arms (radians).
        posture_spread: standard deviation of that perturbation, radians (0: the rest
            posture).
        max_time: simulated seconds the program under test may run.
        processor_budget: processor seconds the whole trial may spend before it is killed.
        description: one line saying what the trial is.
    """

    key: TrialKey
    kind: str
    scene: dict[str, Any]
    setup: tuple[Step, ...]
    program: Step
    expect: Expectation
    tags: dict[str, Any]
    posture_seed: int
    posture_spread: float
    max_time: float
    processor_budget: float
    description: str

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready copy."""
        return asdict(self)
