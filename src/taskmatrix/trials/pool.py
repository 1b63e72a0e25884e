"""Running many trials in parallel: local worker processes, or a Ray cluster.

The trials are split into chunks, each of one robot (a worker loads one robot, once); each
chunk runs in a fresh worker process (:mod:`taskmatrix.trials.worker`), which forks a child
per trial. Locally, up to ``workers`` worker processes run at once; with Ray
(``ray_address``), each chunk is a Ray task that starts the same worker process on the node
Ray picks. Either way each trial starts from the state of a process that has just loaded its
robot, so the same keys give the same outcomes (fingerprints included) — unless a planner
runs into its time budget (processor time), whose result depends on the processor's speed.

Ray is an optional dependency (``pip install 'taskmatrix[ray]'``); every node must have
taskmatrix installed in the interpreter Ray runs.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import tempfile
import threading
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import Any

from taskmatrix.errors import TaskMatrixError
from taskmatrix.trials import isolation
from taskmatrix.trials.generator import generate
from taskmatrix.trials.spec import TrialKey

Progress = Callable[[dict[str, Any]], None]

LOAD_BUDGET = 600.0
"""Wall seconds a worker may take to load its robot (the first fit of its collision model,
not yet cached, takes minutes)."""


class TrialPoolError(TaskMatrixError):
    """The trials could not be run: a worker died, or Ray is missing or unreachable."""


def chunks(keys: Sequence[TrialKey], workers: int) -> list[tuple[str, list[TrialKey]]]:
    """The keys in chunks of one robot each, at least ``workers`` chunks when there are
    enough keys, the largest first. Chunks never change outcomes, only how the work is
    shared.
    """
    by_robot: dict[str, list[TrialKey]] = {}
    for key in keys:
        by_robot.setdefault(key.robot, []).append(key)
    per_robot = max(1, math.ceil(workers / max(1, len(by_robot))))
    out: list[tuple[str, list[TrialKey]]] = []
    for robot, robot_keys in by_robot.items():
        n = min(per_robot, len(robot_keys))
        for i in range(n):
            out.append((robot, robot_keys[i::n]))
    return sorted(out, key=lambda c: -len(c[1]))


def run_chunk(robot: str, keys: Sequence[TrialKey], progress: Progress | None = None
              ) -> list[dict[str, Any]]:
    """Run one robot's trials in a fresh worker process; their outcomes, as dicts."""
    request = json.dumps({"robot": robot, "keys": [
        [k.robot, k.task, k.seed, k.feasible] for k in keys]})
    # the worker kills a trial past its budget; this kills a worker stuck outside trials
    # (loading its robot, say) once every trial could have waited out its whole backstop
    deadline = LOAD_BUDGET + sum(isolation.WALL_FACTOR * generate(k).processor_budget
                                 for k in keys)
    results: list[dict[str, Any]] = []
    with tempfile.TemporaryFile("w+") as errors:
        proc = subprocess.Popen([sys.executable, "-m", "taskmatrix.trials.worker"],
                                stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=errors,
                                text=True)
        watchdog = threading.Timer(deadline, proc.kill)
        watchdog.start()
        try:
            assert proc.stdin is not None and proc.stdout is not None
            proc.stdin.write(request)
            proc.stdin.close()
            for line in proc.stdout:
                if line.strip():
                    outcome = json.loads(line)
                    results.append(outcome)
                    if progress is not None:
                        progress(outcome)
            code = proc.wait()
        finally:
            watchdog.cancel()
        if len(results) != len(keys):
            errors.seek(0)
            tail = errors.read()[-2000:]
            raise TrialPoolError(f"the {robot} worker stopped after {len(results)} of "
                                 f"{len(keys)} trials (exit code {code}): {tail}")
    return results


def run_local(keys: Sequence[TrialKey], workers: int, progress: Progress | None = None
              ) -> list[dict[str, Any]]:
    """Run ``keys`` in up to ``workers`` local worker processes at once."""
    lock = threading.Lock()

    def said(outcome: dict[str, Any]) -> None:
        if progress is not None:
            with lock:
                progress(outcome)

    parts = chunks(keys, workers)
    with ThreadPoolExecutor(max_workers=max(1, workers)) as pool:
        futures = [pool.submit(run_chunk, robot, chunk, said) for robot, chunk in parts]
        return [outcome for f in futures for outcome in f.result()]


def run_ray(keys: Sequence[TrialKey], address: str, workers: int,
            progress: Progress | None = None) -> list[dict[str, Any]]:
    """Run ``keys`` on the Ray cluster at ``address``, one Ray task per chunk (of at least
    ``workers`` chunks), each running a worker process on its node.
    """
    try:
        import ray
    except ImportError as exc:
        raise TrialPoolError("--ray needs Ray: pip install 'taskmatrix[ray]'") from exc
    started_here = not ray.is_initialized()
    if started_here:
        try:
            ray.init(address=address, log_to_driver=False, include_dashboard=False)
        except Exception as exc:  # Ray raises ConnectionError, RuntimeError, ...
            raise TrialPoolError(f"cannot connect to the Ray cluster at {address}: {exc}"
                                 ) from exc
    try:
        remote = ray.remote(num_cpus=1, max_retries=0)(_ray_chunk)
        parts = chunks(keys, workers)
        pending = {remote.remote(robot, [[k.robot, k.task, k.seed, k.feasible] for k in chunk]):
                   robot for robot, chunk in parts}
        results: list[dict[str, Any]] = []
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1)
            for ref in done:
                pending.pop(ref)
                try:
                    outcomes = ray.get(ref)
                except Exception as exc:
                    raise TrialPoolError(f"a Ray task failed: {exc}") from exc
                for outcome in outcomes:
                    results.append(outcome)
                    if progress is not None:
                        progress(outcome)
        return results
    finally:
        if started_here:
            ray.shutdown()


def _ray_chunk(robot: str, keys: list[list[Any]]) -> list[dict[str, Any]]:
    """A Ray task: the same worker process as locally, on the node Ray chose."""
    return run_chunk(robot, [TrialKey(str(r), str(t), int(s), bool(f)) for r, t, s, f in keys])


def run_trials(keys: Sequence[TrialKey], *, workers: int = 2, ray_address: str | None = None,
               progress: Progress | None = None) -> list[dict[str, Any]]:
    """Run ``keys`` locally (``workers`` processes) or on Ray; the outcomes in key order."""
    if not keys:
        return []
    if ray_address:
        results = run_ray(keys, ray_address, workers, progress)
    else:
        results = run_local(keys, workers, progress)
    order = {k.label: i for i, k in enumerate(keys)}
    return sorted(results, key=lambda o: order.get(o["label"], len(order)))
