"""Behaviour files: Message-Driven Machines in YAML, checked before anything runs.

```yaml
machine: put_down
description: look at the object while it is put on the target, then let go (paper Fig. 6)
params:
  object: {type: string, default: ball, help: the held object}
  target: {type: string, required: true}
states:
  look:   {task: fixate, args: {target: $object}}
  place:  {task: position, args: {object: $object, target: $target}}
  let_go: {task: release, args: {object: $object}}
  # a state may run another machine: {machine: pick_up.yaml, args: {object: $object}}
start: [look, place]
transitions:
  - {from: place, on: task-complete, execute: let_go}
  - {from: let_go, on: task-complete, terminate: look}
```

Two shorter forms are machines too: ``task: NAME`` with ``params`` (one program) and
``sequence:`` (a list of ``{task, params}``, each started when the one before completes).
A nested ``machine:`` names a file relative to the file that names it, or a bundled program
(``taskmatrix/examples/programs``, :mod:`taskmatrix.bundled`) by name. Every error names the
file, the line and the field; the checks themselves are
:meth:`taskmatrix.mdm.spec.MachineSpec.check`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from taskmatrix.bundled import example_names, examples_dir, find_example
from taskmatrix.errors import ProgramError
from taskmatrix.mdm.machine import Machine
from taskmatrix.mdm.spec import MachineSpec, ParamSpec, StateSpec, Transition, Where
from taskmatrix.tasks import PRIMITIVES
from taskmatrix.tasks.base import TaskProgram
from taskmatrix.yamlio import Node, load_yaml

PROGRAMS_DIR = examples_dir("programs")
"""Where ``taskmatrix demo NAME``, ``taskmatrix run NAME`` and a nested ``machine: NAME`` find
bundled programs (package data: :mod:`taskmatrix.bundled`)."""

_TOP = ["machine", "description", "params", "states", "start", "transitions"]


def _where(node: Node) -> Where:
    return Where(node.file, node.line, node.field or None)


def _names(node: Node) -> tuple[str, ...]:
    """A state name or a list of them."""
    if node.is_list():
        return tuple(n.str() for n in node.list())
    return (node.str(),)


def program_path(name: str, relative_to: Path | None = None) -> Path:
    """A behaviour file from a path (relative to ``relative_to``'s folder) or a bundled
    program's name (``put_down``).
    """
    p = Path(name)
    for candidate in ([relative_to.parent / p] if relative_to is not None else []) + [p]:
        if candidate.is_file():
            return candidate
    bundled = find_example("programs", name)
    if bundled is not None:
        return bundled
    known = ", ".join(example_names("programs"))
    raise ProgramError(f"no behaviour file '{name}'; bundled programs: {known}")


def load_behaviour(path: str | Path) -> MachineSpec:
    """Read and check a behaviour file (a machine, a sequence or one task) into a
    :class:`MachineSpec`; warnings are in :func:`check_behaviour`.
    """
    return _load(Path(path), ())


def check_behaviour(path: str | Path) -> tuple[MachineSpec, list[str]]:
    """Read and check a behaviour file; return it with the warnings."""
    spec = load_behaviour(path)
    return spec, spec.check()


def _load(path: Path, stack: tuple[Path, ...]) -> MachineSpec:
    resolved = path.resolve()
    if resolved in stack:
        chain = " -> ".join(p.name for p in (*stack, resolved))
        raise ProgramError(f"machines nest in a cycle: {chain}", file=path)
    root = load_yaml(path, error=ProgramError)
    if not root.is_mapping():
        raise root.fail("a behaviour file is a mapping with 'machine', 'sequence' or 'task'")
    keys = set(root.mapping())
    if "machine" in keys:
        spec = _machine(root, path, (*stack, resolved))
    elif "sequence" in keys:
        spec = _sequence(root, path)
    elif "task" in keys:
        spec = _single(root, path)
    else:
        raise root.fail("a behaviour file needs 'machine' (states and transitions), "
                        "'sequence' (tasks one after the other) or 'task' (one task)")
    spec.check()
    return spec


def _machine(root: Node, path: Path, stack: tuple[Path, ...]) -> MachineSpec:
    m = root.mapping(allowed=_TOP)
    name = m["machine"].str()
    params: dict[str, ParamSpec] = {}
    if "params" in m:
        for pname, pnode in m["params"].items():
            pm = pnode.mapping(allowed=["type", "items", "default", "required", "help"])
            params[pname] = ParamSpec(
                pname, type=pm["type"].str() if "type" in pm else "any",
                default=pm["default"].plain() if "default" in pm else None,
                required=pm["required"].bool() if "required" in pm else False,
                help=pm["help"].str() if "help" in pm else "",
                items=_items(pm["items"]) if "items" in pm else None, where=_where(pnode))
    states: dict[str, StateSpec] = {}
    for sname, snode in root.child("states").items():
        sm = snode.mapping(allowed=["task", "machine", "args", "foreach", "as"])
        args_node = sm.get("args")
        args = args_node.plain() if args_node is not None else {}
        if not isinstance(args, dict):
            raise (args_node or snode).fail("args is a mapping of parameter names to values")
        arg_where = ({k: _where(v) for k, v in args_node.items()} if args_node is not None
                     else {})
        nested = None
        if "machine" in sm:
            try:
                nested = _load(program_path(sm["machine"].str(), path), stack)
            except ProgramError as exc:
                if exc.file is not None and Path(exc.file).resolve() != path.resolve():
                    raise
                raise sm["machine"].fail(exc.message) from exc
        states[sname] = StateSpec(sname, task=sm["task"].str() if "task" in sm else None,
                                  machine=nested, args=args, where=_where(snode),
                                  arg_where=arg_where,
                                  foreach=sm["foreach"].str() if "foreach" in sm else None,
                                  loop=sm["as"].str() if "as" in sm else None)
    start = _names(m["start"]) if "start" in m else ()
    transitions = []
    for tnode in (m["transitions"].list() if "transitions" in m else []):
        tm = tnode.mapping(allowed=["from", "on", "execute", "terminate", "send"])
        transitions.append(Transition(
            source=tnode.child("from").str(), on=tnode.child("on").str(),
            execute=_names(tm["execute"]) if "execute" in tm else (),
            terminate=_names(tm["terminate"]) if "terminate" in tm else (),
            send=_names(tm["send"]) if "send" in tm else (), where=_where(tnode)))
    return MachineSpec(name=name, states=states, start=start, transitions=tuple(transitions),
                       params=params, description=m["description"].str()
                       if "description" in m else "", path=str(path), where=_where(root),
                       start_where=_where(m["start"]) if "start" in m else None)


def _items(node: Node) -> str | dict[str, str]:
    """A list's ``items``: a type name, or a record ``{field: type, ...}``."""
    if node.is_mapping():
        return {k: v.str() for k, v in node.items()}
    return node.str()


def _task_state(node: Node, name: str) -> StateSpec:
    m = node.mapping(allowed=["task", "params", "name"])
    params_node = m.get("params")
    params = params_node.plain() if params_node is not None else {}
    if not isinstance(params, dict):
        raise (params_node or node).fail("params is a mapping of parameter names to values")
    arg_where = ({k: _where(v) for k, v in params_node.items()} if params_node is not None
                 else {})
    task_node = node.child("task")
    return StateSpec(m["name"].str() if "name" in m else name, task=task_node.str(),
                     args=params, where=_where(node), arg_where=arg_where)


def _sequence(root: Node, path: Path) -> MachineSpec:
    m = root.mapping(allowed=["sequence", "description"])
    items = m["sequence"].list()
    if not items:
        raise m["sequence"].fail("the sequence is empty")
    states = [_task_state(item, f"{item.child('task').str()}_{i + 1}")
              for i, item in enumerate(items)]
    names = [s.name for s in states]
    if len(set(names)) != len(names):
        raise m["sequence"].fail("two steps of the sequence have the same name")
    transitions = tuple(Transition(a, "task-complete", execute=(b,), where=states[i].where)
                        for i, (a, b) in enumerate(zip(names, names[1:], strict=False)))
    return MachineSpec(name=path.stem.replace(".", "_"), states={s.name: s for s in states},
                       start=(names[0],), transitions=transitions,
                       description=m["description"].str() if "description" in m else "",
                       path=str(path), where=_where(root))


def _single(root: Node, path: Path) -> MachineSpec:
    m = root.mapping(allowed=["task", "params", "name", "description"])
    body = Node({k: v for k, v in m.items() if k != "description"}, file=root.file,
                line=root.line, field=root.field, error=root.error)
    state = _task_state(body, m["task"].str())
    return MachineSpec(name=path.stem.replace(".", "_"), states={state.name: state},
                       start=(state.name,), path=str(path), where=_where(root),
                       description=m["description"].str() if "description" in m else "")


def single_program(spec: MachineSpec, params: dict[str, Any] | None = None) -> TaskProgram:
    """The program to run for a behaviour: a one-task file runs that task itself (its
    instance named after the task), anything else runs as a machine.
    """
    if len(spec.states) == 1 and not spec.transitions and not spec.params:
        state = next(iter(spec.states.values()))
        if state.task is not None:
            if params:
                raise ProgramError(f"'{spec.path}' has no parameters (a one-task file)",
                                   field=next(iter(params)))
            return PRIMITIVES[state.task](name=state.name, **state.args)
    return Machine(spec, **(params or {}))
