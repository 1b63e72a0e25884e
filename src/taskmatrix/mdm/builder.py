"""Machines written in Python, with the same power and the same checks as behaviour files.

```python
from taskmatrix.mdm import MachineBuilder

put_down = (MachineBuilder("put_down", "look at it while it is put down, then let go")
            .param("object", "string", default="ball")
            .param("target", "string", required=True)
            .state("look", "fixate", target="$object")
            .state("place", "position", object="$object", target="$target")
            .state("let_go", "release", object="$object")
            .start("look", "place")
            .on("place", "task-complete", execute="let_go")
            .on("let_go", "task-complete", terminate="look")
            .build())
```

A state that runs another machine passes it as ``machine=`` (a spec or a builder); a state
run once per element of a list parameter passes ``foreach="$list"`` and ``as_="name"`` (the
file's ``as``). An error names the Python file and line where the state or transition was
written.
"""

from __future__ import annotations

import inspect
from typing import Any

from taskmatrix.mdm.spec import MachineSpec, ParamSpec, StateSpec, Transition, Where


def _caller(field: str) -> Where:
    frame = inspect.stack()[2]
    return Where(frame.filename, frame.lineno, field)


def _tuple(value: str | list[str] | tuple[str, ...] | None) -> tuple[str, ...]:
    if value is None:
        return ()
    return (value,) if isinstance(value, str) else tuple(value)


class MachineBuilder:
    """Builds a :class:`MachineSpec` step by step; :meth:`build` checks it."""

    def __init__(self, name: str, description: str = "") -> None:
        self.name = name
        self.description = description
        self._params: dict[str, ParamSpec] = {}
        self._states: dict[str, StateSpec] = {}
        self._start: list[str] = []
        self._transitions: list[Transition] = []
        self._where = _caller(name)

    def param(self, name: str, type: str = "any", *, default: Any = None,
              required: bool = False, help: str = "",
              items: str | dict[str, str] | None = None) -> MachineBuilder:
        """Declare a parameter (types: string, number, integer, boolean, list, mapping; a
        list's ``items``: a type, or a record ``{field: type}``).
        """
        self._params[name] = ParamSpec(name, type, default, required, help, items=items)
        return self

    def state(self, name: str, task: str | None = None, *,
              machine: MachineSpec | MachineBuilder | None = None,
              foreach: str | None = None, as_: str | None = None,
              **args: Any) -> MachineBuilder:
        """Add a state running primitive ``task`` (or ``machine``) with ``args``; with
        ``foreach`` and ``as_``, once per element of a list parameter.
        """
        where = _caller(f"states.{name}")
        nested = machine.build() if isinstance(machine, MachineBuilder) else machine
        if name in self._states:
            raise where.fail(f"machine '{self.name}' already has a state '{name}'")
        self._states[name] = StateSpec(name, task=task, machine=nested, args=dict(args),
                                       where=where, foreach=foreach, loop=as_)
        return self

    def start(self, *states: str) -> MachineBuilder:
        """The states started when the machine starts."""
        self._start += states
        return self

    def on(self, source: str, message: str, *,
           execute: str | list[str] | None = None, terminate: str | list[str] | None = None,
           send: str | list[str] | None = None) -> MachineBuilder:
        """A transition: when ``source`` sends ``message``, terminate, execute, send."""
        self._transitions.append(Transition(source, message, _tuple(execute),
                                            _tuple(terminate), _tuple(send),
                                            where=_caller(f"transitions[{len(self._transitions)}]")))
        return self

    def build(self) -> MachineSpec:
        """The machine's description, checked (a ProgramError names the line at fault)."""
        spec = MachineSpec(name=self.name, states=dict(self._states), start=tuple(self._start),
                           transitions=tuple(self._transitions), params=dict(self._params),
                           description=self.description, where=self._where)
        spec.check()
        return spec
