"""One trial in a process of its own, forked from a process that has loaded the robot.

Loading a robot takes seconds, so a worker loads it once; but a trial run after others in
the same process would not be a function of its key alone (the skills keep caches: the
collision skill's checkers, the planner's measured check costs, which decide which check
goes first and so the time a query takes). So the worker never runs a
trial itself: it forks, and the child runs the trial from the worker's state as it was right
after loading, sends its :class:`~taskmatrix.trials.execute.Outcome` back through a pipe
and exits. Every trial of a robot thus starts from the same process state, whichever worker
(local or on a Ray node) and whatever ran before.

The worker watches the child's processor time (``/proc/PID/stat``, every
:data:`POLL_S`) and kills it once it has spent the trial's budget, so whether a trial is
killed depends on the trial and not on what else the machine runs. (Not ``RLIMIT_CPU``: a
process under a processor-time limit reads its own processor clock in scheduler ticks,
milliseconds, and the planner's budget and its check-cost measurements run on that clock.)
The worker also kills a child that spends no processor time for :data:`WALL_FACTOR` times
the budget by the wall clock: one that hangs, blocked or waiting (where there is no
``/proc``, one that runs that long in all). A child that computes is never killed by the
wall clock, however slowly a loaded machine lets it run. A
child ended either way is ``killed``; one that dies without an answer is ``crashed``. A
trial can therefore never hang the suite.
"""

from __future__ import annotations

import json
import os
import select
import signal
import time
from typing import Any

from taskmatrix.trials.execute import Outcome, run_trial
from taskmatrix.trials.spec import Trial

WALL_FACTOR = 4.0
"""The wall-clock backstop, in multiples of a trial's processor budget: a trial whose
processor time stands still this long (one blocked, or waiting) is killed."""
POLL_S = 0.25
"""Wall seconds between two looks at a running child's processor time."""


def processor_seconds(pid: int) -> float | None:
    """The processor time (user and system) process ``pid`` has spent, from
    ``/proc/PID/stat``; None where it cannot be read.
    """
    try:
        with open(f"/proc/{pid}/stat", "rb") as f:
            fields = f.read().rsplit(b")", 1)[1].split()
    except OSError:
        return None
    # after the command's closing parenthesis: state is field 3, utime 14 and stime 15
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def can_fork() -> bool:
    """Whether this platform forks (POSIX)."""
    return hasattr(os, "fork")


def run_forked(trial: Trial, robot: Any, skills: Any, *, budget: float | None = None
               ) -> Outcome:
    """Run ``trial`` in a forked child within ``budget`` processor seconds (the trial's own
    when None); see the module's docstring.
    """
    budget = trial.processor_budget if budget is None else budget
    if not can_fork():  # pragma: no cover - POSIX only
        return run_trial(trial, robot, skills)
    t0 = time.perf_counter()
    read_end, write_end = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: run, answer, leave without running the parent's exit hooks
        code = 0
        try:
            os.close(read_end)
            data = json.dumps(run_trial(trial, robot, skills).to_dict()).encode()
            view = memoryview(data)
            while view:
                view = view[os.write(write_end, view):]
        except BaseException:  # noqa: BLE001 - the parent reports a silent child as crashed
            code = 1
        finally:
            os._exit(code)
    os.close(write_end)
    chunks: list[bytes] = []
    killed = spent = False
    deadline = time.monotonic() + WALL_FACTOR * budget
    last_cpu = -1.0
    try:
        while True:
            cpu = processor_seconds(pid)
            if cpu is not None and cpu > last_cpu:  # it computes: the backstop waits on
                last_cpu = cpu
                deadline = time.monotonic() + WALL_FACTOR * budget
            remaining = deadline - time.monotonic()
            spent = cpu is not None and cpu >= budget
            if remaining <= 0 or spent:
                os.kill(pid, signal.SIGKILL)
                killed = True
                break
            ready, _, _ = select.select([read_end], [], [], min(remaining, POLL_S))
            if ready:
                chunk = os.read(read_end, 1 << 16)
                if not chunk:
                    break
                chunks.append(chunk)
    finally:
        os.close(read_end)
        _, status = os.waitpid(pid, 0)
    elapsed = 1000 * (time.perf_counter() - t0)
    outcome = Outcome.blank(trial)
    if killed and spent:
        outcome.status = "killed"
        outcome.verdict = f"spent its processor budget of {budget:g} s: killed"
    elif killed:
        outcome.status = "killed"
        outcome.verdict = (f"spent no processor time for {WALL_FACTOR * budget:g} s by the "
                           f"wall clock ({WALL_FACTOR:g} times its processor budget of "
                           f"{budget:g} s): hung, killed")
    elif chunks:
        try:
            return Outcome(**json.loads(b"".join(chunks)))
        except (ValueError, TypeError) as exc:
            outcome.status = "crashed"
            outcome.verdict = f"its answer could not be read: {exc}"
    else:
        outcome.status = "crashed"
        how = (f"signal {os.WTERMSIG(status)}" if os.WIFSIGNALED(status)
               else f"exit code {os.WEXITSTATUS(status)}")
        outcome.verdict = f"its process died ({how}) without an answer"
    outcome.reason = outcome.verdict
    outcome.total_ms = elapsed
    return outcome
