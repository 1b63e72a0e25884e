"""Running one trial in this process, on a robot already loaded, and judging its outcome.

:func:`run_trial` writes the trial's scene to a temporary file and loads it, puts the robot
at its spot in its (perturbed, collision-free) start posture, runs the set-up programs, then
the program under test with a time limit, and judges the result (:class:`Outcome`):

- a feasible trial passes when the program completes and the world is as its check says
  (:mod:`taskmatrix.trials.checks`);
- an infeasible trial passes ("fails cleanly") when the program ends in ``task-failed``,
  the first failure in the run being the expected state's, of an expected kind
  (:class:`~taskmatrix.failures.FailureKind`), its reason naming what it must name (the
  case, the block, the target); a completion, a time-out, a wrong kind, a reason that does
  not name them, or an exception does not;
- a trial the robot lacks a part for (:data:`~taskmatrix.trials.spec.LACKING_KINDS`) is
  judged as an infeasible one, against what its lack must give
  (:data:`~taskmatrix.trials.generator.EXPECTED_LACKS`); one with nothing to expect (no
  hand with fingers) is not run: status ``not-run``, neither passed nor counted.

Planning time is the wall time the program under test spends in the skills that
deliberate — inverse kinematics, collision checks, the planner, the grasp skill, the timing
skill — measured by wrapping them (the per-tick kinematics update is left out); execution
time is the robot's: simulated seconds from start to end.
"""

from __future__ import annotations

import hashlib
import re
import tempfile
import time
import traceback
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from taskmatrix.trials.checks import CHECKS
from taskmatrix.trials.spec import FEASIBLE, LACKING_KINDS, Step, Trial

# The runtime, the skills and the machines are imported inside the functions that run a trial:
# the pool's parent process imports this module (for Outcome) and never loads Pinocchio.

EXCLUDED = {"kinematics": {"update"}}
"""Skill methods called every tick, not deliberation: left out of the planning time."""


@dataclass
class Outcome:
    """How a trial ended.

    Attributes:
        label: the trial's key, ``robot/task/seed/feasible``.
        robot, task, seed, feasible, kind: the key and how it is (in)feasible.
        status: ``complete``, ``failed`` or ``timeout`` (the run's), ``setup-failed``,
            ``error`` (an exception), ``killed`` (over its processor budget), ``crashed``
            (its process died) or ``not-run`` (the robot lacks a part every trial task needs).
        passed: a feasible trial succeeded (checked); an infeasible one failed cleanly.
        verdict: why it passed or not, one line.
        reason: the run's reason (the outermost failure's), empty when it completed; for a
            set-up that failed, the set-up run's (the verdict says which step it was).
        failed_state: the instance that failed first, ``failed_reason`` its reason and
            ``failed_kind`` the kind of its failure (a
            :class:`~taskmatrix.failures.FailureKind` value).
        plan_ms: processor milliseconds of deliberation of the program under test (the
            trial's process's: other processes' turns on a busy machine do not count).
        wall_ms: wall milliseconds of the program under test.
        cpu_ms: processor milliseconds of the program under test.
        exec_s: simulated seconds the program under test ran (the robot's time).
        setup_s: simulated seconds of the set-up programs.
        total_ms: wall milliseconds of the whole trial (loading its scene and set-up
            included).
        fingerprint: a digest of the final world and the messages: equal outcomes of the
            same trial have equal fingerprints.
    """

    label: str
    robot: str
    task: str
    seed: int
    feasible: bool
    kind: str
    status: str = ""
    passed: bool = False
    verdict: str = ""
    reason: str = ""
    failed_state: str = ""
    failed_reason: str = ""
    failed_kind: str = ""
    plan_ms: float = 0.0
    wall_ms: float = 0.0
    cpu_ms: float = 0.0
    exec_s: float = 0.0
    setup_s: float = 0.0
    total_ms: float = 0.0
    fingerprint: str = ""
    description: str = ""
    extra: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready copy."""
        return asdict(self)

    @staticmethod
    def blank(trial: Trial) -> Outcome:
        """An outcome of ``trial`` with nothing filled in yet."""
        k = trial.key
        return Outcome(k.label, k.robot, k.task, k.seed, k.feasible, trial.kind,
                       description=trial.description, extra=dict(trial.tags))


class _Timed:
    """A skill whose method calls add their processor time to a shared counter."""

    def __init__(self, skill: Any, clock: dict[str, float], skip: set[str]) -> None:
        self._skill, self._clock, self._skip = skill, clock, skip

    def __getattr__(self, name: str) -> Any:
        value = getattr(self._skill, name)
        if name in self._skip or name.startswith("_") or not callable(value):
            return value

        def timed(*args: Any, **kwargs: Any) -> Any:
            t0 = time.process_time()
            try:
                return value(*args, **kwargs)
            finally:
                self._clock["planning"] += time.process_time() - t0

        return timed


def timed_skills(skills: Any, clock: dict[str, float]) -> Any:
    """``skills`` with every deliberating skill wrapped by a timer into ``clock``."""
    from taskmatrix.skills.interfaces import SkillSet

    def wrap(name: str) -> Any:
        return _Timed(getattr(skills, name), clock, EXCLUDED.get(name, set()))

    return SkillSet(body=skills.body, kinematics=wrap("kinematics"),
                    collision=wrap("collision"), planner=wrap("planner"),
                    timing=wrap("timing"), tracking=skills.tracking,
                    grasping=wrap("grasping"))


def perturbed_posture(robot: Any, skills: Any, state: Any, seed: int, spread: float
                      ) -> np.ndarray:
    """The start configuration: the arms' joints moved by a normal draw of ``spread``
    radians each (kept 0.05 rad inside their limits), the first of 20 draws that is free of
    collision (the rest posture when none is).
    """
    q0 = np.array(state.q, dtype=float)
    if spread <= 0:
        return q0
    rng = np.random.default_rng(seed)
    idx = np.concatenate([np.asarray(h.arm.q_indices) for h in robot.hands.values()])
    lo, hi = robot.lower[idx] + 0.05, robot.upper[idx] - 0.05
    checker = skills.collision.checker(state)
    for _ in range(20):
        q = q0.copy()
        q[idx] = np.clip(q0[idx] + rng.normal(0.0, spread, len(idx)), lo, np.maximum(lo, hi))
        if not checker.exact_in_collision(q):
            return q
    return q0


def program_of(step: Step) -> Any:
    """The task program a step names."""
    if step.kind == "behaviour":
        from taskmatrix.mdm import PROGRAMS_DIR, load_behaviour, single_program

        return single_program(load_behaviour(PROGRAMS_DIR / f"{step.name}.yaml"),
                              dict(step.args))
    from taskmatrix.tasks import PRIMITIVES

    return PRIMITIVES[step.name](**step.args)


def fingerprint(result: Any) -> str:
    """A digest of a run's end: status, messages (kinds, sources, times, reasons, kinds of
    failure), the final configuration and object poses (rounded to 1e-6).
    """
    h = hashlib.sha1()
    h.update(f"{result.status}|{result.reason}|{result.simulated_time:.6f}".encode())
    for m in result.messages:
        h.update(f"{m.kind}|{m.source}|{m.time:.6f}|{m.reason}|{m.failure_kind}".encode())
    state = result.state
    h.update(np.round(np.asarray(state.q, dtype=float), 6).tobytes())
    for name in sorted(state.object_poses):
        h.update(name.encode())
        h.update(np.round(state.object_poses[name].matrix(), 6).tobytes())
    return h.hexdigest()[:16]


def judge(trial: Trial, outcome: Outcome, result: Any, state: Any, skills: Any,
          start: dict[str, Any]) -> None:
    """Fill in ``passed`` and ``verdict`` from the run's result (``skills``: the trial's
    skill set, for the checks).
    """
    expect = trial.expect
    if trial.kind == FEASIBLE:
        if result.status != "complete":
            outcome.verdict = f"did not complete: {result.status}: {result.reason}"
            return
        problem = CHECKS[expect.check](state, skills, expect.check_args, start)
        outcome.passed = not problem
        outcome.verdict = problem or "completed; the world is as it must be"
        return
    if result.status == "complete":
        outcome.verdict = "reported success on an infeasible trial"
        return
    if result.status != "failed":
        outcome.verdict = f"did not fail cleanly: {result.status}: {result.reason}"
        return
    if not outcome.failed_state.endswith(expect.failing):
        outcome.verdict = (f"the first failure is {outcome.failed_state}'s, not "
                           f"{expect.failing}'s: {outcome.failed_reason}")
        return
    if outcome.failed_kind not in expect.kinds:
        outcome.verdict = (f"the wrong kind of failure: {outcome.failed_kind or 'none'}, not "
                           f"{' or '.join(expect.kinds)}: {outcome.failed_reason}")
        return
    unnamed = [n for n in expect.names if not names(outcome.failed_reason, n)]
    if unnamed:
        outcome.verdict = (f"the reason does not name {', '.join(unnamed)}: "
                           f"{outcome.failed_reason}")
        return
    outcome.passed = True
    outcome.verdict = f"failed cleanly, of the expected kind ({outcome.failed_kind})"


def names(reason: str, name: str) -> bool:
    """Whether ``reason`` names ``name`` as a word of its own (``block`` in ``wrist ~
    block``, not in ``blocked``), whatever its case.
    """
    return name.lower() in re.findall(r"\w+", reason.lower())


def run_trial(trial: Trial, robot: Any, skills: Any) -> Outcome:
    """Run ``trial`` on ``robot`` (loaded) with its skill set; never raises."""
    outcome = Outcome.blank(trial)
    if trial.kind in LACKING_KINDS and not trial.expect.failing:
        outcome.status = "not-run"
        outcome.verdict = (f"not run: {trial.key.robot} lacks {LACKING_KINDS[trial.kind]}, "
                           f"which {trial.key.task} needs")
        return outcome
    t_start = time.perf_counter()
    try:
        _run(trial, robot, skills, outcome)
    except Exception as exc:  # a trial reports every failure, it never raises
        outcome.status = "error"
        outcome.passed = False
        outcome.reason = f"{type(exc).__name__}: {exc}"
        outcome.verdict = f"raised {type(exc).__name__}: {exc}"
        outcome.extra["traceback"] = traceback.format_exc(limit=8)
    outcome.total_ms = 1000 * (time.perf_counter() - t_start)
    return outcome


def _run(trial: Trial, robot: Any, skills: Any, outcome: Outcome) -> None:
    from taskmatrix.runtime.api import World, run
    from taskmatrix.skills.pinocchio.scene_check import load_checked_scene
    from taskmatrix.skills.pinocchio.world import initial_state
    from taskmatrix.tasks.messages import TASK_FAILED

    with tempfile.TemporaryDirectory(prefix="taskmatrix-trial-") as tmp:
        path = Path(tmp) / f"{trial.scene['name']}.yaml"
        path.write_text(yaml.safe_dump(trial.scene, sort_keys=False))
        scene = load_checked_scene(path)  # a generated scene that fails is an error
    state = initial_state(robot, scene)
    state.q[:] = perturbed_posture(robot, skills, state, trial.posture_seed,
                                   trial.posture_spread)
    skills.kinematics.update(state)
    clock = {"planning": 0.0}
    world = World(state, timed_skills(skills, clock))
    for step in trial.setup:
        result = run(program_of(step), world, max_time=trial.max_time, record=False)
        outcome.setup_s += result.simulated_time
        if not result.ok:
            outcome.status = "setup-failed"
            outcome.reason = result.reason  # the set-up run's headline, as it gave it
            outcome.verdict = f"set-up {step.describe()}: {result.status}: {result.reason}"
            return
        world.state.time = 0.0
    start = {n: p.translation.copy() for n, p in world.state.object_poses.items()}
    clock["planning"] = 0.0
    program = program_of(trial.program)
    cpu0 = time.process_time()
    result = run(program, world, max_time=trial.max_time, record=False)
    outcome.cpu_ms = 1000 * (time.process_time() - cpu0)
    outcome.status = result.status
    outcome.reason = result.reason
    outcome.plan_ms = 1000 * clock["planning"]
    outcome.wall_ms = 1000 * result.wall_time
    outcome.exec_s = result.simulated_time
    failures = [m for m in result.messages if m.kind == TASK_FAILED]
    if failures:
        first = failures[0]
        outcome.failed_state, outcome.failed_reason = first.source, first.reason
        outcome.failed_kind = "" if first.failure_kind is None else str(first.failure_kind)
    outcome.fingerprint = fingerprint(result)
    judge(trial, outcome, result, world.state, skills, start)
