"""The methods analyst's form: lines of left-hand, right-hand, eye and body elements, with
the limiting-motion rule, totals, and text, CSV and JSON renderings.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass, field
from typing import Any, Literal

from taskmatrix.mtm.elements import Element
from taskmatrix.mtm.tables import CONFIDENCE_MEANING, SOURCES, load_tables

Column = Literal["left", "right", "eyes", "body"]
COLUMNS: tuple[Column, ...] = ("left", "right", "eyes", "body")
COLUMN_TITLES = {"left": "left hand", "right": "right hand", "eyes": "eyes", "body": "body"}

LIMITING_MOTION_RULE = (
    "Elements on one line are made at the same time (by the two hands, the eyes and the "
    "body). Each column of a line is a series: its time is the sum of its elements. "
    "The line takes the time of its longest column, the limiting motion; the elements of the "
    "other columns are printed in parentheses and not added. The MTM-1 table of "
    "simultaneous motions (which pairs can be made at once easily, with practice, or only "
    "with difficulty) is not applied: every pair is taken as easy."
)
"""The rule for simultaneous motions that :class:`Line` implements."""


@dataclass
class Entry:
    """One element in one column of the form.

    Attributes:
        element: the element and its value.
        column: ``left``, ``right``, ``eyes`` or ``body``.
        description: what was done, in words (``reach ball 0.41 m``).
        task: the task instance in the trace that made it, or None.
        start: simulated seconds at its start in the trace, or None.
        end: simulated seconds at its end, or None.
        measured: what was measured for it (``distance_m``, ``weight_kg`` ...).
        counted: whether its TMU is added (False when another column limits its line).
    """

    element: Element
    column: Column
    description: str = ""
    task: str | None = None
    start: float | None = None
    end: float | None = None
    measured: dict[str, Any] = field(default_factory=dict)
    counted: bool = True

    @property
    def robot_s(self) -> float | None:
        """Simulated seconds the robot took, or None (a sequence written by hand)."""
        if self.start is None or self.end is None:
            return None
        return self.end - self.start

    def to_dict(self, line: int) -> dict[str, Any]:
        """A JSON-friendly description, with the line number."""
        out = {"line": line, "column": self.column, **self.element.to_dict(),
               "counted": self.counted}
        if self.description:
            out["description"] = self.description
        if self.task is not None:
            out["task"] = self.task
        if self.robot_s is not None:
            out["start"] = round(float(self.start or 0.0), 4)
            out["end"] = round(float(self.end or 0.0), 4)
            out["robot_s"] = round(self.robot_s, 4)
        if self.measured:
            out["measured"] = self.measured
        return out


@dataclass
class Line:
    """Elements made at the same time, by column; :meth:`limit` applies the rule."""

    entries: list[Entry]

    def column(self, name: Column) -> list[Entry]:
        """Return the entries of one column, in order."""
        return [e for e in self.entries if e.column == name]

    def limit(self) -> Column | None:
        """Apply the limiting-motion rule: mark the entries of the columns that do not limit
        the line as not counted; return the limiting column (None on an empty line).
        """
        sums = {c: sum(e.element.tmu for e in self.column(c)) for c in COLUMNS
                if self.column(c)}
        if not sums:
            return None
        limiting = max(sums, key=lambda c: sums[c])  # the first of equals, in COLUMNS order
        for entry in self.entries:
            entry.counted = entry.column == limiting
        return limiting

    @property
    def tmu(self) -> float:
        """The line's time: the sum of its counted elements."""
        return round(sum(e.element.tmu for e in self.entries if e.counted), 1)

    @property
    def robot_s(self) -> float | None:
        """Simulated seconds from the first start to the last end, or None."""
        spans = [(e.start, e.end) for e in self.entries
                 if e.start is not None and e.end is not None]
        if not spans:
            return None
        return max(float(b) for _, b in spans) - min(float(a) for a, _ in spans)


@dataclass
class Analysis:
    """An MTM-1 analysis: the form's lines and what they were made from.

    Attributes:
        title: what was analysed (``R20B G1A M30B RL1``, ``put_down on talos``).
        lines: the form's lines, in order.
        source: where it came from (``{"sequence": text}`` or the trace's run data).
        robot_total_s: the run's simulated seconds (None for a sequence).
        notes: remarks for the reader (tasks without an MTM element, failures).
        robot_planning_s: of ``robot_total_s``, the seconds the robot spent planning when
            the run charged planning to its clock (``--planning-time charged``); None when
            it did not (planning then took no simulated time) or for a sequence.
    """

    title: str
    lines: list[Line]
    source: dict[str, Any] = field(default_factory=dict)
    robot_total_s: float | None = None
    notes: list[str] = field(default_factory=list)
    robot_planning_s: float | None = None

    def __post_init__(self) -> None:
        for line in self.lines:
            line.limit()

    @property
    def tmu_seconds(self) -> float:
        """Seconds per TMU (0.036)."""
        return load_tables().tmu_seconds

    @property
    def entries(self) -> list[Entry]:
        """Every entry, line by line."""
        return [e for line in self.lines for e in line.entries]

    @property
    def total_tmu(self) -> float:
        """The human standard time in TMU: the sum of the lines."""
        return round(sum(line.tmu for line in self.lines), 1)

    @property
    def total_seconds(self) -> float:
        """The human standard time in seconds."""
        return round(self.total_tmu * self.tmu_seconds, 3)

    @property
    def robot_elements_s(self) -> float | None:
        """Simulated seconds of the lines (their spans), or None for a sequence."""
        spans = [line.robot_s for line in self.lines if line.robot_s is not None]
        return round(sum(spans), 4) if spans else None

    @property
    def unverified(self) -> list[str]:
        """Codes of the elements whose value has confidence U."""
        return sorted({e.element.code for e in self.entries if e.element.confidence == "U"})

    # -- renderings -------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """One JSON object: elements (each with ``code``, ``tmu`` ...), lines and totals."""
        out: dict[str, Any] = {
            "format": "taskmatrix-mtm", "version": 1, "title": self.title,
            "source": self.source,
            "elements": [e.to_dict(i + 1) for i, line in enumerate(self.lines)
                         for e in line.entries],
            "lines": [{"line": i + 1, "tmu": line.tmu, "limiting": line.limit(),
                       **({"robot_s": round(r, 4)} if (r := line.robot_s) is not None else {})}
                      for i, line in enumerate(self.lines)],
            "total_tmu": self.total_tmu,
            "total_seconds": self.total_seconds,
            "tmu_seconds": self.tmu_seconds,
            "limiting_motion_rule": LIMITING_MOTION_RULE,
        }
        if self.robot_total_s is not None:
            out["robot_seconds"] = self.robot_elements_s
            out["robot_total_s"] = round(self.robot_total_s, 4)
            out["robot_planning_s"] = None if self.robot_planning_s is None else round(
                self.robot_planning_s, 4)
            if self.robot_planning_s is not None:
                out["robot_motion_s"] = round(self.robot_total_s - self.robot_planning_s, 4)
        if self.unverified:
            out["unverified"] = self.unverified
            out["confidence_U"] = CONFIDENCE_MEANING["U"]
        if self.notes:
            out["notes"] = self.notes
        return out

    def to_csv(self) -> str:
        """One CSV row per element, then a ``total`` row."""
        buffer = io.StringIO()
        writer = csv.writer(buffer, lineterminator="\n")
        writer.writerow(["line", "column", "code", "tmu", "counted", "confidence", "seconds",
                         "description", "task", "start", "end", "robot_s", "rule"])
        for i, line in enumerate(self.lines):
            for e in line.entries:
                writer.writerow([
                    i + 1, e.column, e.element.code, f"{e.element.tmu:.1f}",
                    "yes" if e.counted else "no", e.element.confidence,
                    f"{e.element.tmu * self.tmu_seconds:.3f}", e.description, e.task or "",
                    "" if e.start is None else f"{e.start:.3f}",
                    "" if e.end is None else f"{e.end:.3f}",
                    "" if e.robot_s is None else f"{e.robot_s:.3f}", e.element.rule])
        robot = self.robot_elements_s
        writer.writerow(["total", "", "", f"{self.total_tmu:.1f}", "", "",
                         f"{self.total_seconds:.3f}", "human standard time", "", "", "",
                         "" if robot is None else f"{robot:.3f}", ""])
        return buffer.getvalue()

    def to_text(self) -> str:
        """The form as a methods analyst writes it, in plain text."""
        with_robot = any(e.robot_s is not None for e in self.entries)
        shown = [c for c in COLUMNS if c in ("left", "right")
                 or any(e.column == c for e in self.entries)]
        code_w = {c: max([len(e.element.code) + (0 if e.counted else 2)
                          for e in self.entries if e.column == c] + [4]) for c in COLUMNS}
        desc_w = {c: max([len(self._cell(e, with_robot)[1]) for e in self.entries
                          if e.column == c] + [0]) for c in COLUMNS}
        width = {c: max(code_w[c] + 9 + (desc_w[c] + 1 if desc_w[c] else 0),
                        len(COLUMN_TITLES[c])) for c in COLUMNS}

        def cell(c: Column, code: str, tmu: str, desc: str) -> str:
            text = f"{code:<{code_w[c]}} {tmu:>8}" + (f" {desc}" if desc else "")
            return f"{text:<{width[c]}}"

        def row(first: str, cells: list[str], robot: str) -> str:
            out = f"{first:>5} | " + " | ".join(cells)
            return (out + f" | {robot:>7}" if with_robot else out).rstrip()

        titles = row("line", [f"{COLUMN_TITLES[c]:<{width[c]}}" for c in shown], "robot s")
        heads = row("", [cell(c, "code", "TMU", "what" if desc_w[c] else "") for c in shown],
                    "")
        rule = "-" * max(len(titles), len(heads))
        out = [f"MTM-1 analysis: {self.title}",
               f"distances in inches; 1 TMU = {self.tmu_seconds} s; (in parentheses): not "
               f"counted, another column limits the line", rule, titles, heads, rule]
        for i, line in enumerate(self.lines):
            depth = max(len(line.column(c)) for c in COLUMNS)
            for k in range(depth):
                cells = []
                for c in shown:
                    col = line.column(c)
                    if k < len(col):
                        code, desc = self._cell(col[k], with_robot)
                        tmu = col[k].element.tmu_text
                        if not col[k].counted:
                            code, tmu = f"({code})", f"({tmu})"
                        cells.append(cell(c, code, tmu, desc))
                    else:
                        cells.append(" " * width[c])
                r = line.robot_s
                robot = f"{r:.2f}" if k == 0 and r is not None else ""
                out.append(row(str(i + 1) if k == 0 else "", cells, robot))
        out.append(rule)
        total = (f"total: {self.total_tmu:.1f} TMU = {self.total_seconds:.2f} s human "
                 f"standard time")
        if self.robot_total_s is not None:
            total += (f"; robot {self.robot_elements_s or 0.0:.2f} s in these elements, "
                      f"{self.robot_total_s:.2f} s simulated in all")
            total += (" (planning not counted)" if self.robot_planning_s is None else
                      f" ({self.robot_planning_s:.2f} s planning, "
                      f"{self.robot_total_s - self.robot_planning_s:.2f} s moving)")
        out.append(total)
        if self.unverified:
            out.append(f"U: {CONFIDENCE_MEANING['U']} ({', '.join(self.unverified)})")
        sources = sorted({s for e in self.entries for s in e.element.sources})
        if sources:
            out.append("sources: " + "; ".join(f"{s} = {SOURCES[s]}" for s in sources
                                               if s in SOURCES))
        out += [f"note: {n}" for n in self.notes]
        return "\n".join(out)

    @staticmethod
    def _cell(entry: Entry, with_robot: bool) -> tuple[str, str]:
        desc = entry.description
        if with_robot and entry.robot_s is not None:
            desc = f"{desc} ({entry.robot_s:.2f} s)" if desc else f"({entry.robot_s:.2f} s)"
        return entry.element.code, desc


def side_by_side(analyses: list[Analysis], names: list[str]) -> str:
    """Several analyses (runs of one behaviour on different robots, say) line by line: each
    line's elements (those not counted in parentheses), TMU and robot seconds, then totals.
    """
    cells: list[list[tuple[str, str, str]]] = []
    for analysis in analyses:
        column = []
        for line in analysis.lines:
            codes = " ".join(e.element.code if e.counted else f"({e.element.code})"
                             for e in line.entries)
            span = line.robot_s
            column.append((codes, f"{line.tmu:.1f}", "" if span is None else f"{span:.2f}"))
        cells.append(column)
    code_w = [max([len(c[0]) for c in column] + [8]) for column in cells]
    width = [w + 17 for w in code_w]

    def cell(k: int, codes: str, tmu: str, robot: str) -> str:
        return f"{codes:<{code_w[k]}} {tmu:>7} {robot:>8}"

    out = [f"MTM-1 side by side: {', '.join(a.title for a in analyses)}",
           "distances in inches; 1 TMU = 0.036 s; (in parentheses): not counted",
           " line | " + " | ".join(f"{n:<{width[k]}}" for k, n in enumerate(names)),
           "      | " + " | ".join(cell(k, "elements", "TMU", "robot s")
                                   for k in range(len(names)))]
    rule = "-" * max(len(s) for s in out[2:])
    out.insert(2, rule)
    out.append(rule)
    for i in range(max(len(c) for c in cells)):
        row = [cell(k, *column[i]) if i < len(column) else " " * width[k]
               for k, column in enumerate(cells)]
        out.append(f"{i + 1:>5} | " + " | ".join(row))
    out.append(rule)
    human = [f"{a.total_tmu:.1f} TMU = {a.total_seconds:.2f} s" for a in analyses]
    out.append("human | " + " | ".join(f"{h:<{width[k]}}" for k, h in enumerate(human)))
    robot = [(f"{a.robot_total_s:.2f} s simulated" + (
        f", {a.robot_planning_s:.2f} s of it planning" if a.robot_planning_s is not None
        else "")) if a.robot_total_s is not None else "—" for a in analyses]
    out.append("robot | " + " | ".join(f"{r:<{width[k]}}" for k, r in enumerate(robot)))
    ratio = [f"{a.robot_total_s / a.total_seconds:.1f} x the human time"
             if a.robot_total_s and a.total_seconds else "—" for a in analyses]
    out.append("ratio | " + " | ".join(f"{r:<{width[k]}}" for k, r in enumerate(ratio)))
    unverified = sorted({c for a in analyses for c in a.unverified})
    if unverified:
        out.append(f"U: {CONFIDENCE_MEANING['U']} ({', '.join(unverified)})")
    return "\n".join(line.rstrip() for line in out)
