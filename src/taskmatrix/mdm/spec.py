"""What a Message-Driven Machine is made of, and the checks made before anything runs.

A :class:`MachineSpec` is the static description — parameters, states, the states to start
with, transitions — whether it came from a behaviour file (:mod:`taskmatrix.mdm.loader`) or
from the Python builder (:mod:`taskmatrix.mdm.builder`). It is data only and knows nothing of
running: ``Machine(spec, **params)`` (:mod:`taskmatrix.mdm.machine`, the layer above) makes a
runnable one. :meth:`MachineSpec.check` is the one place where a machine is checked, so both
ways of writing one give the same errors:

- every state names a primitive task (:data:`taskmatrix.tasks.PRIMITIVES`) or a machine;
- every argument is a parameter of that task or machine, every required one is given, a
  literal value has the right type, a ``$param`` reference names a parameter of this machine
  whose type the argument accepts;
- ``start`` and every transition name states that exist, every ``on`` is a system message
  or a user message that the ``from`` state can send (a nested machine's ``send``);
- a state that no ``start`` nor ``execute`` can reach is reported as a warning.

Arguments are bound when a state starts: a value that is exactly ``"$name"`` is replaced
by the machine's parameter ``name`` (any type); ``"${name}"`` inside a longer string is
replaced by the parameter's text (``"${tool}.nozzle"``); lists and mappings are bound
element by element. ``"$name.field"`` (and ``"${name.field}"``) is a field of a record: the
loop variable of a ``foreach`` over a list whose ``items`` are records.

Lists (scene-independent behaviours):

- a ``list`` parameter may say what its ``items`` are: a type (``items: string``) or a record
  of typed fields (``items: {object: string, place: string}``); every element is checked;
- a list of object names (``items: string``, or no ``items``) may be given as a *selector*,
  ``{tagged: WORD}``: every object of the scene tagged ``WORD`` that is still there, in the
  scene file's order, resolved when the machine starts (:func:`resolve_selector`);
- a state with ``foreach: $list`` and ``as: NAME`` runs its task or machine once per element,
  one after the other, ``$NAME`` being the element in its ``args``
  (:class:`taskmatrix.mdm.foreach.ForEach`).
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from taskmatrix.errors import ProgramError
from taskmatrix.tasks import PRIMITIVES
from taskmatrix.tasks.base import TaskProgram
from taskmatrix.tasks.messages import PLANNING_STARTED, SYSTEM_MESSAGES
from taskmatrix.world.state import WorldState

PARAM_TYPES: dict[str, tuple[type, ...]] = {
    "string": (str,), "number": (float, int), "integer": (int,), "boolean": (bool,),
    "list": (list,), "mapping": (dict,), "any": (str, float, int, bool, list, dict),
}
"""The parameter types of a behaviour file, and the Python values each accepts."""

_REF = re.compile(r"^\$([A-Za-z_][A-Za-z0-9_]*)(?:\.([A-Za-z_][A-Za-z0-9_]*))?$")
_INTERP = re.compile(r"\$\{([A-Za-z_][A-Za-z0-9_]*)(?:\.([A-Za-z_][A-Za-z0-9_]*))?\}")
_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_\-]*$")


@dataclass(frozen=True)
class Where:
    """Where a part of a machine was written: file, line, field (for error messages)."""

    file: str | None = None
    line: int | None = None
    field: str | None = None

    def fail(self, message: str) -> ProgramError:
        """A ProgramError naming this place."""
        return ProgramError(message, file=self.file, line=self.line, field=self.field)

    def sub(self, key: str, line: int | None = None) -> Where:
        """The place of a field below this one."""
        name = f"{self.field}.{key}" if self.field else key
        return Where(self.file, line if line is not None else self.line, name)


def _of_type(type_name: str, value: Any) -> bool:
    types = PARAM_TYPES[type_name]
    if isinstance(value, bool) and bool not in types:
        return False
    return isinstance(value, types)


def is_selector(value: Any) -> bool:
    """Whether ``value`` is a selector of objects, ``{tagged: WORD}``."""
    return (isinstance(value, dict) and set(value) == {"tagged"}
            and isinstance(value["tagged"], str) and bool(value["tagged"]))


def resolve_selector(selector: Mapping[str, Any], state: WorldState) -> list[str]:
    """The objects a selector stands for: every object of the scene tagged
    ``selector["tagged"]`` that has not been removed (taken in by a tool), in the scene
    file's order. A tag that no object of the scene has is a ProgramError (a misspelling, or
    the wrong scene); a tag whose objects are all gone gives an empty list.
    """
    tag = selector["tagged"]
    objects = state.scene.objects.values()
    if not any(tag in o.tags for o in objects):
        tags = sorted({t for o in objects for t in o.tags})
        raise ProgramError(f"no object of scene '{state.scene.name}' is tagged '{tag}'; its "
                           f"tags: {', '.join(tags) or 'none'}", field="tagged")
    return [o.name for o in objects if tag in o.tags and o.name not in state.removed]


@dataclass(frozen=True)
class ParamSpec:
    """A machine parameter: its type (a key of :data:`PARAM_TYPES`), default, meaning.

    A ``list`` may say what its ``items`` are: a type name, or a record (a mapping of field
    names to type names). A ``mapping`` with ``fields`` is such a record: the loop variable
    of a ``foreach`` over a list of records.
    """

    name: str
    type: str = "any"
    default: Any = None
    required: bool = False
    help: str = ""
    items: str | dict[str, str] | None = None
    fields: dict[str, str] | None = None
    where: Where | None = None

    def accepts(self, value: Any) -> bool:
        """Whether ``value`` is of this parameter's type (a list's elements of its items'
        type; a selector for a list of names).
        """
        if not _of_type(self.type, value):
            return self.type == "list" and self.items in (None, "string") \
                and is_selector(value)
        if self.type == "list" and self.items is not None:
            return all(_item_ok(self.items, v) for v in value)
        if self.fields is not None:
            return _item_ok(self.fields, value)
        return True

    def type_name(self) -> str:
        """The type in words: ``list of string``, ``list of {object: string}``."""
        if self.type == "list" and self.items is not None:
            return f"list of {_items_text(self.items)}"
        return self.type

    def item(self, name: str) -> ParamSpec:
        """The loop variable ``name`` of a ``foreach`` over this list."""
        if isinstance(self.items, dict):
            return ParamSpec(name, "mapping", fields=dict(self.items))
        return ParamSpec(name, self.items or "any")


def _items_text(items: str | dict[str, str]) -> str:
    if isinstance(items, str):
        return items
    return "{" + ", ".join(f"{k}: {v}" for k, v in items.items()) + "}"


def _item_ok(items: str | dict[str, str], value: Any) -> bool:
    if isinstance(items, str):
        return _of_type(items, value) or (items == "number" and _of_type("integer", value))
    return (isinstance(value, dict) and set(value) == set(items)
            and all(_item_ok(t, value[k]) for k, t in items.items()))


@dataclass(frozen=True)
class StateSpec:
    """A state: a primitive task (``task``) or a machine (``machine``), with arguments;
    with ``foreach`` (a ``$list`` parameter) and ``as`` (``loop``), run once per element.
    """

    name: str
    task: str | None = None
    machine: MachineSpec | None = None
    args: dict[str, Any] = field(default_factory=dict)
    where: Where = Where()
    arg_where: dict[str, Where] = field(default_factory=dict)
    foreach: str | None = None
    loop: str | None = None

    @property
    def kind(self) -> str:
        """The task's name, or ``machine NAME``."""
        return self.task if self.task is not None else f"machine {self.machine_spec.name}"

    @property
    def machine_spec(self) -> MachineSpec:
        """The nested machine (a state that names a task has none)."""
        assert self.machine is not None
        return self.machine


@dataclass(frozen=True)
class Transition:
    """``(from state, on message) -> execute S | terminate S | send M``.

    When the message arrives, the actions are taken in this order: ``terminate`` (each named
    state that is running is force-quit), ``execute`` (each named state is started), ``send``
    (each user message is sent to the machine's parent).
    """

    source: str
    on: str
    execute: tuple[str, ...] = ()
    terminate: tuple[str, ...] = ()
    send: tuple[str, ...] = ()
    where: Where = Where()


@dataclass(frozen=True)
class MachineSpec:
    """A Message-Driven Machine's description (see the module docstring for its checks)."""

    name: str
    states: dict[str, StateSpec]
    start: tuple[str, ...]
    transitions: tuple[Transition, ...] = ()
    params: dict[str, ParamSpec] = field(default_factory=dict)
    description: str = ""
    path: str | None = None
    where: Where = Where()
    start_where: Where | None = None

    # -- what it says ---------------------------------------------------------------------
    def sends(self) -> frozenset[str]:
        """The user messages this machine can send to its parent."""
        return frozenset(m for t in self.transitions for m in t.send)

    def messages_of(self, state: str) -> frozenset[str]:
        """The messages a state can send: the system ones (``planning-started`` only from a
        task that plans: :attr:`TaskProgram.plans`), and a machine's user messages.
        """
        spec = self.states[state]
        if spec.machine is not None:
            return frozenset(SYSTEM_MESSAGES) - {PLANNING_STARTED} | spec.machine_spec.sends()
        task = PRIMITIVES.get(spec.task or "")
        if task is not None and not task.plans:
            return frozenset(SYSTEM_MESSAGES) - {PLANNING_STARTED}
        return frozenset(SYSTEM_MESSAGES)

    def describe(self) -> dict[str, Any]:
        """A JSON-friendly description (nested machines included), for traces and tools."""
        return {
            "name": self.name, "description": self.description, "path": self.path,
            "params": {n: {"type": p.type, "default": p.default, "required": p.required}
                       | ({"items": p.items} if p.items is not None else {})
                       for n, p in self.params.items()},
            "states": {n: ({"task": s.task} if s.task is not None
                           else {"machine": s.machine_spec.describe()}) | {"args": s.args}
                       | ({"foreach": s.foreach, "as": s.loop} if s.foreach else {})
                       for n, s in self.states.items()},
            "start": list(self.start),
            "transitions": [{"from": t.source, "on": t.on,
                             **({"execute": list(t.execute)} if t.execute else {}),
                             **({"terminate": list(t.terminate)} if t.terminate else {}),
                             **({"send": list(t.send)} if t.send else {})}
                            for t in self.transitions],
        }

    # -- checks ---------------------------------------------------------------------------
    def check(self) -> list[str]:
        """Check the machine (and the machines it nests); return warnings, raise
        ProgramError naming the file, line and field of the first error.
        """
        warnings: list[str] = []
        if not _NAME.match(self.name):
            raise self.where.fail(f"a machine's name is a word (letters, digits, _ and -), "
                                  f"got {self.name!r}")
        for p in self.params.values():
            where = p.where or self.where.sub(f"params.{p.name}")
            if p.type not in PARAM_TYPES:
                raise where.fail(
                    f"unknown parameter type '{p.type}'; types: {', '.join(PARAM_TYPES)}")
            if p.items is not None:
                self._check_items(p, where.sub("items"))
            if p.default is not None and not p.accepts(p.default):
                raise where.fail(
                    f"the default {p.default!r} is not of type {p.type_name()}"
                    + (" (nor a selector {tagged: WORD})" if p.type == "list"
                       and p.items in (None, "string") else ""))
        if not self.states:
            raise self.where.sub("states").fail("a machine needs at least one state")
        for state in self.states.values():
            warnings += self._check_state(state)
        start_where = self.start_where or self.where.sub("start")
        if not self.start:
            raise start_where.fail("a machine starts at least one state")
        for s in self.start:
            self._known_state(s, start_where)
        reachable = set(self.start)
        for t in self.transitions:
            self._known_state(t.source, t.where.sub("from"))
            if t.on not in self.messages_of(t.source):
                sends = self.messages_of(t.source)
                said = [m for m in SYSTEM_MESSAGES if m in sends] + sorted(
                    sends - set(SYSTEM_MESSAGES))
                why = ""
                if t.on == PLANNING_STARTED:
                    what = self.states[t.source]
                    why = (" (a machine does not plan: its states do)" if what.machine
                           is not None else f" (task '{what.task}' does not plan)")
                raise t.where.sub("on").fail(
                    f"state '{t.source}' never sends message '{t.on}'{why}; it sends "
                    f"{', '.join(said)}")
            if not (t.execute or t.terminate or t.send):
                raise t.where.fail("a transition needs 'execute', 'terminate' or 'send'")
            for s in t.execute:
                self._known_state(s, t.where.sub("execute"))
                reachable.add(s)
            for s in t.terminate:
                self._known_state(s, t.where.sub("terminate"))
            for m in t.send:
                if m in SYSTEM_MESSAGES:
                    raise t.where.sub("send").fail(
                        f"'{m}' is a system message: a machine sends it by itself; "
                        "'send' is for user messages")
                if not _NAME.match(m):
                    raise t.where.sub("send").fail(f"a message's name is a word, got {m!r}")
        for name, state in self.states.items():
            if name not in reachable:
                warnings.append(f"{state.where.file or self.name}:{state.where.line or '?'}: "
                                f"states.{name}: state '{name}' can never start (it is not in "
                                "'start' and no transition executes it)")
        return warnings

    @staticmethod
    def _check_items(p: ParamSpec, where: Where) -> None:
        if p.type != "list":
            raise where.fail(f"'items' is for a list; '{p.name}' is a {p.type}")
        fields = p.items if isinstance(p.items, dict) else {"": p.items}
        if not fields:
            raise where.fail("a record of items has at least one field")
        for key, t in fields.items():
            if key and not _NAME.match(key):
                raise where.fail(f"a field's name is a word, got {key!r}")
            if not isinstance(t, str) or t not in PARAM_TYPES or t == "list":
                raise (where.sub(key) if key else where).fail(
                    f"an item's type is one of {', '.join(n for n in PARAM_TYPES if n != 'list')}"
                    f", got {t!r}")

    def _known_state(self, name: str, where: Where) -> None:
        if name not in self.states:
            raise where.fail(f"no state '{name}' in machine '{self.name}'; its states: "
                             f"{', '.join(self.states)}")

    def _check_state(self, state: StateSpec) -> list[str]:
        if not _NAME.match(state.name):
            raise state.where.fail(f"a state's name is a word, got {state.name!r}")
        if (state.task is None) == (state.machine is None):
            raise state.where.fail("a state names either a 'task' or a 'machine'")
        scope = self._scope(state)
        if state.machine is not None:
            warnings = state.machine.check()
            self._check_args(state, _machine_checker(state.machine), scope)
            return warnings
        assert state.task is not None
        if state.task not in PRIMITIVES:
            raise state.where.sub("task").fail(
                f"unknown task '{state.task}'; tasks: {', '.join(sorted(PRIMITIVES))}")
        self._check_args(state, _task_checker(PRIMITIVES[state.task]), scope)
        return []

    def foreach_list(self, state: StateSpec) -> ParamSpec:
        """The list parameter a ``foreach`` state runs over."""
        assert state.foreach is not None
        m = _REF.match(state.foreach)
        assert m is not None
        return self.params[m.group(1)]

    def _scope(self, state: StateSpec) -> dict[str, ParamSpec]:
        """What a state's arguments may name: the parameters, and a foreach's loop
        variable.
        """
        if state.foreach is None and state.loop is None:
            return self.params
        where = state.where.sub("foreach")
        if state.foreach is None:
            raise state.where.sub("as").fail("'as' names the element of a 'foreach'; this "
                                             "state has no 'foreach'")
        m = _REF.match(state.foreach) if isinstance(state.foreach, str) else None
        lists = [n for n, p in self.params.items() if p.type == "list"]
        if m is None or m.group(2) is not None or m.group(1) not in self.params \
                or self.params[m.group(1)].type != "list":
            raise where.fail(f"'foreach' names a list parameter of machine '{self.name}' as "
                             f"'$name'; got {state.foreach!r}; its lists: "
                             f"{', '.join(lists) or 'none'}")
        if state.loop is None:
            raise state.where.sub("as").fail("a 'foreach' needs 'as', the name its element "
                                             "has in 'args' (as: piece, then $piece)")
        if not _NAME.match(state.loop) or "-" in state.loop:
            raise state.where.sub("as").fail(f"'as' is a name (letters, digits, _), got "
                                             f"{state.loop!r}")
        if state.loop in self.params:
            raise state.where.sub("as").fail(f"'{state.loop}' is already a parameter of "
                                             f"machine '{self.name}'; 'as' needs another name")
        return self.params | {state.loop: self.params[m.group(1)].item(state.loop)}

    def _check_args(self, state: StateSpec, checker: _ArgChecker,
                    scope: Mapping[str, ParamSpec]) -> None:
        for key, value in state.args.items():
            where = state.arg_where.get(key, state.where.sub(f"args.{key}"))
            if key not in checker.known:
                raise where.fail(f"{checker.what} has no parameter '{key}'; its parameters: "
                                 f"{', '.join(checker.known) or 'none'}")
            self._check_value(checker, key, value, where, scope)
        for key in checker.required:
            if key not in state.args:
                raise state.where.sub("args").fail(
                    f"{checker.what} needs argument '{key}'")

    def _check_value(self, checker: _ArgChecker, key: str, value: Any, where: Where,
                     scope: Mapping[str, ParamSpec]) -> None:
        refs = _references(value)
        for ref, sub in refs:
            if ref not in scope:
                raise where.fail(f"'${ref}' names no parameter of machine '{self.name}'; its "
                                 f"parameters: {', '.join(scope) or 'none'}")
            fields = scope[ref].fields
            if sub is not None and (fields is None or sub not in fields):
                raise where.fail(f"'${ref}.{sub}': " + (
                    f"'{ref}' has no field '{sub}'; its fields: {', '.join(fields)}"
                    if fields is not None else f"'{ref}' is a {scope[ref].type_name()}, "
                    "not a record of fields"))
        m = _REF.match(value) if isinstance(value, str) else None
        if m is not None:
            param = scope[m.group(1)]
            if m.group(2) is not None:
                assert param.fields is not None
                param = ParamSpec(f"{param.name}.{m.group(2)}", param.fields[m.group(2)])
            if not checker.accepts_type(key, PARAM_TYPES[param.type]):
                raise where.fail(f"{checker.what}: parameter '{key}' must be "
                                 f"{checker.type_names(key)}; '${param.name}' is a "
                                 f"{param.type_name()}")
            if param.default is not None and not is_selector(param.default):
                self._check_literal(checker, key, param.default, where)
            return
        if refs:  # a value built from parameters: check it with the defaults, if all given
            names = {r for r, _ in refs}
            if all(scope[r].default is not None and not is_selector(scope[r].default)
                   for r in names):
                self._check_literal(checker, key, bind(value, {
                    r: scope[r].default for r in names}), where)
            return
        self._check_literal(checker, key, value, where)

    @staticmethod
    def _check_literal(checker: _ArgChecker, key: str, value: Any, where: Where) -> None:
        try:
            checker.check(key, value)
        except ProgramError as exc:
            raise where.fail(exc.message) from exc

    # -- running --------------------------------------------------------------------------
    def bind_params(self, given: Mapping[str, Any]) -> dict[str, Any]:
        """This machine's parameter values: ``given`` checked, defaults filled in."""
        out: dict[str, Any] = {}
        for key in given:
            if key not in self.params:
                raise ProgramError(f"machine '{self.name}' has no parameter '{key}'; its "
                                   f"parameters: {', '.join(self.params) or 'none'}",
                                   field=key)
        for key, p in self.params.items():
            value = given.get(key, p.default)
            if value is None:
                if p.required:
                    raise ProgramError(f"machine '{self.name}' needs parameter '{key}'"
                                       + (f" ({p.help})" if p.help else ""), field=key)
                out[key] = None
                continue
            if p.type == "number" and isinstance(value, int) and not isinstance(value, bool):
                value = float(value)
            if not p.accepts(value):
                raise ProgramError(f"machine '{self.name}': parameter '{key}' is a "
                                   f"{p.type_name()}, got {value!r}", field=key)
            out[key] = value
        return out


# -- arguments ---------------------------------------------------------------------------------
def _references(value: Any) -> list[tuple[str, str | None]]:
    """The parameters a value refers to (``$name``, ``${name}``, ``$name.field``), in order:
    (name, field or None) pairs.
    """
    if isinstance(value, str):
        m = _REF.match(value)
        if m:
            return [(m.group(1), m.group(2))]
        return [(g.group(1), g.group(2)) for g in _INTERP.finditer(value)]
    if isinstance(value, list):
        return [r for v in value for r in _references(v)]
    if isinstance(value, dict):
        return [r for v in value.values() for r in _references(v)]
    return []


def bind(value: Any, params: Mapping[str, Any]) -> Any:
    """``value`` with its parameter references replaced (see the module docstring)."""
    if isinstance(value, str):
        m = _REF.match(value)
        if m:
            return _lookup(params, m.group(1), m.group(2))
        return _INTERP.sub(lambda g: str(_lookup(params, g.group(1), g.group(2))), value)
    if isinstance(value, list):
        return [bind(v, params) for v in value]
    if isinstance(value, dict):
        return {k: bind(v, params) for k, v in value.items()}
    return value


def _lookup(params: Mapping[str, Any], name: str, sub: str | None) -> Any:
    value = params[name]
    return value if sub is None else value[sub]


@dataclass(frozen=True)
class _ArgChecker:
    """What a state's target (a task or a machine) accepts as arguments."""

    what: str
    known: tuple[str, ...]
    required: tuple[str, ...]
    types: dict[str, tuple[type, ...]]
    check: Any  # (key, value) -> None, raising ProgramError

    def accepts_type(self, key: str, types: tuple[type, ...]) -> bool:
        """Whether a parameter of Python ``types`` may feed argument ``key``."""
        wanted = self.types[key]
        return any(t in wanted or (t is int and float in wanted) for t in types)

    def type_names(self, key: str) -> str:
        """The types argument ``key`` accepts, in words."""
        names = {bool: "true/false", int: "a whole number", float: "a number", str: "a string",
                 list: "a list", dict: "a mapping"}
        return " or ".join(names.get(t, t.__name__) for t in self.types[key])


def _task_checker(cls: type[TaskProgram]) -> _ArgChecker:
    return _ArgChecker(
        what=cls.task_name, known=tuple(cls.parameters),
        required=tuple(k for k, p in cls.parameters.items() if p.required),
        types={k: p.types for k, p in cls.parameters.items()},
        check=lambda key, value: cls.check_value(key, value))


def _machine_checker(spec: MachineSpec) -> _ArgChecker:
    def check(key: str, value: Any) -> None:
        p = spec.params[key]
        if not p.accepts(value) and not (p.type == "number" and isinstance(value, int)):
            raise ProgramError(f"machine '{spec.name}': parameter '{key}' is a "
                               f"{p.type_name()}, got {value!r}", field=key)

    return _ArgChecker(
        what=f"machine '{spec.name}'", known=tuple(spec.params),
        required=tuple(k for k, p in spec.params.items() if p.required and p.default is None),
        types={k: PARAM_TYPES[p.type] for k, p in spec.params.items()}, check=check)
