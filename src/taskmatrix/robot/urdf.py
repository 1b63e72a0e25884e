"""Reading a URDF's structure (links, joints, limits, mimics) with line numbers, before Pinocchio.

Pinocchio's URDF parser says little when a file is wrong ("does not contain a valid URDF
model", with details on the C++ side's standard error). :func:`read_urdf` reads the kinematic
structure itself and reports the first problem as one line naming the file, the line and the
element: a joint type that URDF does not have, a joint without parent or child, a link named
by a joint but never defined, a link with two parents, or more than one root link.

:mod:`taskmatrix.robot.model` calls it before building the Pinocchio model;
:mod:`taskmatrix.robot.port` uses what it returns (types, limits, mimic joints) to draft a
profile.
"""

from __future__ import annotations

import math
import xml.parsers.expat
from dataclasses import dataclass, field
from pathlib import Path

from taskmatrix.errors import RobotDescriptionError

JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")
"""The joint types of the URDF format."""


@dataclass(frozen=True)
class UrdfJoint:
    """A joint as the URDF writes it; limits are None where the URDF gives none."""

    name: str
    type: str
    parent: str
    child: str
    line: int
    axis: tuple[float, float, float] = (1.0, 0.0, 0.0)
    lower: float | None = None
    upper: float | None = None
    velocity: float | None = None
    mimic: str | None = None


@dataclass
class Urdf:
    """The structure of a URDF file: links (name -> line), joints, the root link."""

    path: str
    robot_name: str
    links: dict[str, int] = field(default_factory=dict)
    joints: dict[str, UrdfJoint] = field(default_factory=dict)
    root: str = ""

    def joint_of_child(self, link: str) -> UrdfJoint | None:
        """The joint whose child is ``link`` (None for the root)."""
        for j in self.joints.values():
            if j.child == link:
                return j
        return None


@dataclass
class _JointDraft:
    """A joint being read: what its element and sub-elements have given so far."""

    name: str
    type: str
    line: int
    parent: str = ""
    child: str = ""
    axis: tuple[float, float, float] = (1.0, 0.0, 0.0)
    limits: dict[str, float | None] = field(default_factory=dict)
    mimic: str | None = None


def _number(text: str | None, what: str, path: str, line: int) -> float | None:
    if text is None or text.strip() == "":
        return None
    try:
        value = float(text)
    except ValueError as exc:
        raise RobotDescriptionError(f"{what} is '{text}', not a number", file=path,
                                    line=line) from exc
    return value if math.isfinite(value) else None


def read_urdf(path: str | Path) -> Urdf:
    """The links and joints of the URDF at ``path``; a problem raises RobotDescriptionError."""
    p = str(path)
    try:
        data = Path(p).read_bytes()
    except FileNotFoundError as exc:
        raise RobotDescriptionError("no such URDF file", file=p) from exc
    except IsADirectoryError as exc:
        raise RobotDescriptionError("is a directory, not a URDF file", file=p) from exc
    parser = xml.parsers.expat.ParserCreate()
    stack: list[str] = []
    urdf = Urdf(path=p, robot_name="")
    drafts: list[_JointDraft] = []  # the joint being read, if any

    def start(tag: str, attrs: dict[str, str]) -> None:
        line = parser.CurrentLineNumber
        depth = len(stack)
        stack.append(tag)
        if depth == 0:
            if tag != "robot":
                raise RobotDescriptionError(f"the root element is <{tag}>, not <robot>",
                                            file=p, line=line)
            urdf.robot_name = attrs.get("name", "")
            return
        if depth == 1 and tag == "link":
            name = attrs.get("name")
            if not name:
                raise RobotDescriptionError("a <link> has no name", file=p, line=line)
            if name in urdf.links:
                raise RobotDescriptionError(f"link '{name}' is defined twice (first at line "
                                            f"{urdf.links[name]})", file=p, line=line)
            urdf.links[name] = line
        elif depth == 1 and tag == "joint":
            name, jtype = attrs.get("name"), attrs.get("type")
            if not name:
                raise RobotDescriptionError("a <joint> has no name", file=p, line=line)
            if jtype not in JOINT_TYPES:
                what = f"type '{jtype}'" if jtype else "no type"
                raise RobotDescriptionError(
                    f"{what}, which is not a URDF joint type ({', '.join(JOINT_TYPES)}); "
                    "taskmatrix drives revolute, continuous and prismatic joints: write one of "
                    "those, or "
                    "fixed", file=p, line=line, field=f"joint[{name}].type")
            drafts[:] = [_JointDraft(name=name, type=jtype, line=line)]
        elif depth == 2 and stack[1] == "joint" and drafts:
            draft = drafts[0]
            if tag == "parent":
                draft.parent = attrs.get("link", "")
            elif tag == "child":
                draft.child = attrs.get("link", "")
            elif tag == "axis" and "xyz" in attrs:
                try:
                    xyz = [float(v) for v in attrs["xyz"].split()]
                except ValueError:
                    xyz = []
                if len(xyz) != 3:
                    raise RobotDescriptionError(
                        f"axis xyz '{attrs['xyz']}' is not three numbers", file=p, line=line,
                        field=f"joint[{draft.name}].axis")
                draft.axis = (xyz[0], xyz[1], xyz[2])
            elif tag == "limit":
                for key in ("lower", "upper", "velocity"):
                    draft.limits[key] = _number(attrs.get(key), f"limit {key}", p, line)
            elif tag == "mimic":
                draft.mimic = attrs.get("joint")

    def end(tag: str) -> None:
        stack.pop()
        if len(stack) == 1 and tag == "joint" and drafts:
            d = drafts.pop()
            for key, value in (("parent", d.parent), ("child", d.child)):
                if not value:
                    raise RobotDescriptionError(f"joint '{d.name}' has no <{key} link=...>",
                                                file=p, line=d.line, field=f"joint[{d.name}]")
            if d.name in urdf.joints:
                raise RobotDescriptionError(f"joint '{d.name}' is defined twice", file=p,
                                            line=d.line)
            urdf.joints[d.name] = UrdfJoint(
                name=d.name, type=d.type, parent=d.parent, child=d.child, line=d.line,
                axis=d.axis, lower=d.limits.get("lower"), upper=d.limits.get("upper"),
                velocity=d.limits.get("velocity"), mimic=d.mimic)

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    try:
        parser.Parse(data, True)
    except xml.parsers.expat.ExpatError as exc:
        raise RobotDescriptionError(f"not valid XML: {xml.parsers.expat.ErrorString(exc.code)}",
                                    file=p, line=exc.lineno) from exc
    _check_tree(urdf)
    return urdf


def _check_tree(urdf: Urdf) -> None:
    parent_of: dict[str, str] = {}
    for j in urdf.joints.values():
        for link in (j.parent, j.child):
            if link not in urdf.links:
                raise RobotDescriptionError(
                    f"joint '{j.name}' names link '{link}', which is not defined",
                    file=urdf.path, line=j.line, field=f"joint[{j.name}]")
        if j.child in parent_of:
            raise RobotDescriptionError(
                f"link '{j.child}' is the child of two joints ('{parent_of[j.child]}' and "
                f"'{j.name}'): a URDF is a tree", file=urdf.path, line=j.line,
                field=f"joint[{j.name}]")
        parent_of[j.child] = j.name
    if not urdf.links:
        raise RobotDescriptionError("the URDF defines no <link>", file=urdf.path)
    roots = [link for link in urdf.links if link not in parent_of]
    if len(roots) != 1:
        what = "no root link (a loop)" if not roots else f"{len(roots)} root links " \
            f"({', '.join(roots[:5])})"
        raise RobotDescriptionError(f"{what}; a URDF is a tree with one root link",
                                    file=urdf.path)
    urdf.root = roots[0]
