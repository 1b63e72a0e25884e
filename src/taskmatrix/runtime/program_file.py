"""Task program files: one primitive, or a sequence of them, in YAML.

```yaml
task: reach
params: {target: ball, hand: auto}
```

```yaml
sequence:
  - {task: reach, params: {target: ball}}
  - {task: grasp, params: {object: ball}}
```

Every error names the file, the line and the field (an unknown task, an unknown or missing
parameter, a wrong type). Message-Driven Machines extend this format.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from taskmatrix.errors import ProgramError
from taskmatrix.tasks import PRIMITIVES
from taskmatrix.tasks.base import TaskProgram
from taskmatrix.yamlio import Node, load_yaml


@dataclass(frozen=True)
class ProgramFile:
    """The programs of a file, to run one after the other."""

    path: str
    programs: tuple[TaskProgram, ...]


def _program(node: Node, index: int | None) -> TaskProgram:
    m = node.mapping(allowed=["task", "params", "name"])
    task_node = node.child("task")
    task = task_node.str()
    if task not in PRIMITIVES:
        raise task_node.fail(f"unknown task '{task}'; tasks: {', '.join(sorted(PRIMITIVES))}")
    params = m["params"].plain() if "params" in m else {}
    if not isinstance(params, dict):
        raise m["params"].fail("params is a mapping of parameter names to values")
    name = m["name"].str() if "name" in m else (f"{task}#{index + 1}" if index is not None
                                                  else task)
    try:
        return PRIMITIVES[task](name=name, **params)
    except ProgramError as exc:
        where = m["params"].child(exc.field) if exc.field and "params" in m \
            and m["params"].has(exc.field) else m.get("params") or task_node
        raise where.fail(exc.message) from exc


def load_program(path: str | Path) -> ProgramFile:
    """Read a task program file; raises ProgramError naming file, line and field."""
    root = load_yaml(path, error=ProgramError)
    m = root.mapping(allowed=["task", "params", "name", "sequence", "description"])
    if "sequence" in m:
        if "task" in m:
            raise m["task"].fail("a file has either 'task' or 'sequence', not both")
        items = m["sequence"].list()
        if not items:
            raise m["sequence"].fail("the sequence is empty")
        programs = tuple(_program(item, i) for i, item in enumerate(items))
    elif "task" in m:
        programs = (_program(root, None),)
    else:
        raise root.fail("a program file needs 'task' (one program) or 'sequence'")
    return ProgramFile(str(path), programs)
