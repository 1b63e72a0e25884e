"""A failure's reason is a headline; its details are its causes.

The reason of a ``task-failed`` (a :class:`~taskmatrix.tasks.base.Fail`'s) is one line of at
most :data:`MAX_REASON` characters that names the decisive cause: the object or link in
collision, the condition or limit that failed, the distance that was missing. What else was
tried and why each was given up goes into the failure's ``causes``: one line per candidate
(per thing tried), each said once.

- :func:`clip` is the one place the bound is enforced (``Fail`` calls it): a reason too
  long is cut at a clause boundary and ends with ``…``; the first collision pair it named
  (``wrist ~ block``) is kept, and the whole text goes into the causes.
- :func:`labelled` gives the details of several tries, labelled, each once; with it,
  :func:`~taskmatrix.tasks.base.gather` makes one failure of several tries: the headline is
  the decisive try's reason under a summary, the causes the tries' details.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from typing import Protocol


class Said(Protocol):
    """What a failure says: its headline and its details (a
    :class:`~taskmatrix.tasks.base.Fail`).
    """

    @property
    def reason(self) -> str:
        """The headline."""
        ...

    @property
    def causes(self) -> tuple[str, ...]:
        """The details."""
        ...

MAX_REASON = 200
"""Characters a failure's reason may have at most (its headline: one line)."""
ELLIPSIS = " …"
_PAIR = re.compile(r"[\w.\-]+ ~ [\w.\-]+")


def one_line(text: str) -> str:
    """``text`` on one line: every run of white space (newlines too) one space."""
    return " ".join(text.split())


def clip(text: str, limit: int = MAX_REASON) -> str:
    """``text`` on one line and at most ``limit`` characters.

    A text too long is cut at the last clause boundary that fits (:func:`_cut`) and ends
    with ``…``; the first
    collision pair it names (``a ~ b``), when cut off, is added back in brackets: the headline
    still names what collided. The names that come first (the object, the state) stay.
    """
    text = one_line(text)
    if len(text) <= limit:
        return text
    pair = _PAIR.search(text)
    keep = f" ({pair.group(0)})" if pair and len(pair.group(0)) < limit // 2 else ""
    head = _cut(text, limit - len(ELLIPSIS) - len(keep))
    if not keep or pair and pair.group(0) in head:
        head, keep = _cut(text, limit - len(ELLIPSIS)), ""
    return (head + ELLIPSIS + keep)[:limit]


def _cut(text: str, room: int) -> str:
    """The longest start of ``text`` of at most ``room`` characters that ends at a boundary:
    a ``;`` in its second half, else a ``:`` or ``,`` in its last third, else a space in its
    second half, else a ``:`` or ``,`` past its first quarter (a cut loses little).
    """
    room = max(room, 1)

    def last(*marks: str) -> int:
        return max(text.rfind(m, 0, room + 1) for m in marks)

    for marks, least in ((("; ",), room // 2), ((": ", ", "), 2 * room // 3),
                         ((" ",), room // 2), ((": ", ", "), room // 4)):
        at = last(*marks)
        if at >= least:
            return text[:at].rstrip(" ;:,")
    return text[:room].rstrip()


def fit(first: str, then: str, limit: int = MAX_REASON) -> str:
    """``first; then then`` within ``limit`` characters: ``first`` is shortened before
    ``then`` (each keeps at least its leading part), for a machine's headline that names the
    first failure and the one that ended it.
    """
    first, then = one_line(first), one_line(then)
    joint = "; then "
    whole = f"{first}{joint}{then}"
    if len(whole) <= limit:
        return whole
    room_then = max(limit // 3, limit - len(joint) - len(first))
    then = clip(then, room_then)
    return f"{clip(first, limit - len(joint) - len(then))}{joint}{then}"


def dedupe(causes: Sequence[str]) -> tuple[str, ...]:
    """``causes`` on one line each, each said once, in the order first said."""
    return tuple(dict.fromkeys(one_line(c) for c in causes if c.strip()))


def labelled(tried: Sequence[tuple[str, Said]]) -> tuple[str, ...]:
    """The details of the tries ``(label, failure)``, one line per thing tried: a try's
    causes each under its label (a try made of tries keeps one line per candidate), else its
    reason. Tries that failed for the same detail share one line, their labels joined
    (:func:`joined`: ``candidates 1, 2 (right hand): ...``).
    """
    by_detail: dict[str, list[str]] = {}
    for label, failed in tried:
        for detail in (failed.causes or (failed.reason,)):
            labels = by_detail.setdefault(one_line(detail), [])
            if label not in labels:
                labels.append(label)
    return tuple(f"{joined(labels)}: {detail}" if any(labels) else detail
                 for detail, labels in by_detail.items())


_NUMBERED = re.compile(r"(\w+) (\d+) \((.+)\)")


def joined(labels: Sequence[str]) -> str:
    """Labels joined with commas; numbered ones of the same kind said once
    (``candidate 1 (right hand)``, ``candidate 2 (right hand)``: ``candidates 1, 2 (right
    hand)``).
    """
    out: list[str] = []
    groups: dict[tuple[str, str], list[str]] = {}
    for label in labels:
        numbered = _NUMBERED.fullmatch(label)
        if numbered is None:
            out.append(label)
            continue
        word, n, what = numbered.groups()
        if (word, what) not in groups:
            groups[(word, what)] = []
            out.append(f"\0{word}\0{what}")  # where the group goes, filled in below
        groups[(word, what)].append(n)
    for (word, what), numbers in groups.items():
        said = (f"{word} {numbers[0]} ({what})" if len(numbers) == 1
                else f"{word}s {', '.join(numbers)} ({what})")
        out[out.index(f"\0{word}\0{what}")] = said
    return ", ".join(out)
