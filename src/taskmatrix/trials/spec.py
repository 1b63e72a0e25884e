"""What a randomized trial is: its key, the scene it runs in, what runs, what must come out.

A trial is a pure function of its key, :class:`TrialKey` ``(robot, task, seed, feasible)``:
the generator (:func:`taskmatrix.trials.generator.generate`) turns the key into a
:class:`Trial` without looking at any robot model, and the runner runs it in a process of its
own forked from one that has loaded only that robot, so that the outcome does not depend on
which trials ran before it, nor on where (a local worker or a Ray node).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

ROBOTS = ("talos", "romeo", "g1", "tiago")
"""The bundled robots trials run on."""

TASKS = ("reach", "grasp", "position", "put_down", "pick_up")
"""What a trial tests: three primitives, and the two demos that compose them."""

FEASIBLE = "feasible"
OUT_OF_REACH = "out_of_reach"
ENCLOSED = "enclosed"
INSIDE_OBSTACLE = "inside_obstacle"

INFEASIBLE_KINDS: dict[str, tuple[str, ...]] = {
    "reach": (OUT_OF_REACH, ENCLOSED, INSIDE_OBSTACLE),
    "grasp": (OUT_OF_REACH, ENCLOSED),
    "position": (OUT_OF_REACH, ENCLOSED, INSIDE_OBSTACLE),
    "put_down": (OUT_OF_REACH, ENCLOSED, INSIDE_OBSTACLE),
    "pick_up": (OUT_OF_REACH, ENCLOSED),
}
"""Ways a trial of each task is made infeasible:

- ``out_of_reach``: the object (or the place) is on top of a cabinet 2.3 m to 2.4 m high,
  above every bundled robot's reach even when it walks; for ``grasp``, the hand is not at
  the object;
- ``enclosed``: the object (or, for ``position`` and ``put_down``, the place) is inside a
  closed glass case;
- ``inside_obstacle``: the object is embedded in a solid block (``reach``), or the place is
  inside one (``position``, ``put_down``).
"""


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
        kind: ``feasible`` or how it was made infeasible (:data:`INFEASIBLE_KINDS`).
        scene: the scene file's contents (a YAML-ready mapping).
        setup: programs run first, not measured (a reach and a grasp before a ``position``).
        program: the program under test.
        expect: what must come out of it.
        tags: what was drawn, for breakdowns: ``shape`` (ball, cup, carton), ``clutter``
            (objects on the table besides the object), ``crates`` (on the floor).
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
