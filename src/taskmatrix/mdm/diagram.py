"""A machine draws itself: Graphviz dot and Mermaid text, nested machines included.

In both: a black dot points at the start states; a solid arrow is ``execute`` labelled with
the message, a dashed arrow ``terminate`` (``message / terminate``), and ``send`` is written
on a transition's label (``task-complete / send done``). A state that runs a machine is a
box around that machine's own diagram; a ``foreach`` state says what it loops over
(``for each piece in $pieces``). :func:`render` writes SVG or PNG when Graphviz's
``dot`` program is installed, and says so when it is not.
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

from taskmatrix.errors import InputError
from taskmatrix.mdm.spec import MachineSpec, StateSpec, Transition


def _loop(state: StateSpec) -> str:
    return f"for each {state.loop} in {state.foreach}" if state.foreach else ""


def _label(t: Transition, action: str = "") -> str:
    parts = [t.on] + ([action] if action else []) + [f"send {m}" for m in t.send]
    return " / ".join(parts)


def _quote(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def to_dot(spec: MachineSpec) -> str:
    """The machine as a Graphviz digraph."""
    lines = [f"digraph {_quote(spec.name)} {{", "  rankdir=LR; compound=true;",
             '  node [shape=box, style="rounded,filled", fillcolor="#eef3fb", '
             'fontname="Helvetica"];', '  edge [fontname="Helvetica", fontsize=10];',
             f"  label={_quote(spec.name + (': ' + spec.description if spec.description else ''))};"
             " labelloc=t;"]
    lines += _dot_body(spec, "m", "  ")
    lines.append("}")
    return "\n".join(lines) + "\n"


def _dot_body(spec: MachineSpec, prefix: str, indent: str) -> list[str]:
    out = [f'{indent}{prefix}__start [shape=point, width=0.15, label=""];']
    for name, state in spec.states.items():
        node = f"{prefix}_{name}"
        if state.machine is not None:
            out.append(f"{indent}subgraph cluster_{node} {{")
            what = ", ".join(filter(None, ["machine " + state.machine.name, _loop(state)]))
            out.append(f"{indent}  label={_quote(name + ' (' + what + ')')};"
                       ' style="rounded"; color="#7a8ca8";')
            out.append(f'{indent}  {node} [label={_quote(name)}, shape=folder];')
            out += _dot_body(state.machine, node, indent + "  ")
            out.append(f"{indent}}}")
        else:
            text = "\n".join(filter(None, [name, str(state.task), _loop(state)]))
            out.append(f"{indent}{node} [label={_quote(text)}];")
    for s in spec.start:
        out.append(f"{indent}{prefix}__start -> {prefix}_{s};")
    for i, t in enumerate(spec.transitions):
        for s in t.execute:
            out.append(f"{indent}{prefix}_{t.source} -> {prefix}_{s} "
                       f"[label={_quote(_label(t))}];")
        for s in t.terminate:
            out.append(f"{indent}{prefix}_{t.source} -> {prefix}_{s} "
                       f"[label={_quote(_label(t, 'terminate'))}, style=dashed, "
                       'color="#b03030"];')
        if t.send and not (t.execute or t.terminate):
            out.append(f'{indent}{prefix}_{t.source}__send{i} [shape=note, '
                       f'label={_quote("send " + ", ".join(t.send))}];')
            out.append(f"{indent}{prefix}_{t.source} -> {prefix}_{t.source}__send{i} "
                       f"[label={_quote(t.on)}];")
    return out


def to_mermaid(spec: MachineSpec) -> str:
    """The machine as a Mermaid ``stateDiagram-v2``."""
    lines = ["stateDiagram-v2", f"  %% {spec.name}: {spec.description}".rstrip(": ")]
    lines += _mermaid_body(spec, "m", "  ")
    return "\n".join(lines) + "\n"


def _mermaid_body(spec: MachineSpec, prefix: str, indent: str) -> list[str]:
    out: list[str] = []
    for name, state in spec.states.items():
        node = f"{prefix}_{name}"
        if state.machine is not None:
            what = ", ".join(filter(None, ["machine " + state.machine.name, _loop(state)]))
            out.append(f'{indent}state "{name} ({what})" as {node} {{')
            out += _mermaid_body(state.machine, node, indent + "  ")
            out.append(f"{indent}}}")
        else:
            loop = f" ({_loop(state)})" if state.foreach else ""
            out.append(f'{indent}state "{name}: {state.task}{loop}" as {node}')
    for s in spec.start:
        out.append(f"{indent}[*] --> {prefix}_{s}")
    for t in spec.transitions:
        for s in t.execute:
            out.append(f"{indent}{prefix}_{t.source} --> {prefix}_{s}: {_label(t)}")
        for s in t.terminate:
            out.append(f"{indent}{prefix}_{t.source} --> {prefix}_{s}: "
                       f"{_label(t, 'terminate')}")
        if t.send and not (t.execute or t.terminate):
            out.append(f"{indent}note right of {prefix}_{t.source}: {_label(t)}")
    return out


class DiagramError(InputError):
    """A diagram that cannot be written (no Graphviz, an unknown format)."""


def render(spec: MachineSpec, path: str | Path) -> Path:
    """Write the diagram to ``path``: ``.dot``, ``.mmd`` as text; ``.svg``/``.png`` through
    Graphviz (a DiagramError when ``dot`` is not installed).
    """
    out = Path(path)
    suffix = out.suffix.lower()
    if suffix == ".dot":
        out.write_text(to_dot(spec))
    elif suffix in (".mmd", ".mermaid"):
        out.write_text(to_mermaid(spec))
    elif suffix in (".svg", ".png"):
        dot = shutil.which("dot")
        if dot is None:
            raise DiagramError("Graphviz's 'dot' is not installed, so no SVG or PNG; write "
                               ".dot or .mmd, or install graphviz", file=out)
        result = subprocess.run([dot, f"-T{suffix[1:]}", "-o", str(out)], input=to_dot(spec),
                                text=True, capture_output=True, check=False, timeout=60)
        if result.returncode != 0:
            raise DiagramError(f"dot failed: {result.stderr.strip()}", file=out)
    else:
        raise DiagramError("a diagram is .dot, .mmd, .svg or .png", file=out)
    return out
