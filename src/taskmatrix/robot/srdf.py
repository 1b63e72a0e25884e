"""Reading SRDF files: groups, named postures (group states) and disabled collision pairs.

Pinocchio reads an SRDF's reference configurations and disabled pairs but not its groups, so
taskmatrix reads the whole file itself. A group is kept as the SRDF writes it (joints, chains
and sub-groups); :mod:`taskmatrix.robot.model` resolves it against the kinematic tree.

SRDFs written by MoveIt's setup assistant also name a ``virtual_joint``: the joint between the
robot's root link and the world (``world_joint`` of type ``planar`` on a mobile base,
``floating`` on a humanoid, ``fixed`` on an arm bolted down). It is not in the URDF; groups and
group states may name it. :mod:`taskmatrix.robot.model` reads it as the base description.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

from taskmatrix.errors import RobotDescriptionError


@dataclass(frozen=True)
class SrdfGroup:
    """A planning group as written: joint names, (base_link, tip_link) chains, sub-groups."""

    name: str
    joints: tuple[str, ...] = ()
    chains: tuple[tuple[str, str], ...] = ()
    subgroups: tuple[str, ...] = ()
    links: tuple[str, ...] = ()


@dataclass(frozen=True)
class SrdfState:
    """A named posture (``group_state``): joint values in radians or metres."""

    name: str
    group: str
    values: dict[str, tuple[float, ...]]


VIRTUAL_JOINT_TYPES = ("planar", "floating", "fixed")


@dataclass(frozen=True)
class SrdfVirtualJoint:
    """A ``virtual_joint``: how the robot's ``child_link`` moves in ``parent_frame``."""

    name: str
    type: str  # one of VIRTUAL_JOINT_TYPES
    parent_frame: str
    child_link: str


@dataclass
class Srdf:
    """The content of an SRDF file."""

    path: str
    robot_name: str
    groups: dict[str, SrdfGroup] = field(default_factory=dict)
    states: dict[str, SrdfState] = field(default_factory=dict)
    disabled_pairs: list[tuple[str, str, str]] = field(default_factory=list)
    passive_joints: list[str] = field(default_factory=list)
    virtual_joints: list[SrdfVirtualJoint] = field(default_factory=list)

    @property
    def virtual_joint_names(self) -> set[str]:
        """Names of the virtual joints (joints the URDF does not have)."""
        return {v.name for v in self.virtual_joints}


def _attr(elem: ET.Element, name: str, path: str) -> str:
    value = elem.get(name)
    if value is None:
        raise RobotDescriptionError(
            f"<{elem.tag}> has no '{name}' attribute", file=path, field=elem.tag
        )
    return value


def read_srdf(path: str | Path) -> Srdf:
    """Read the SRDF file at ``path``; a missing or malformed file raises RobotDescriptionError."""
    p = str(path)
    try:
        root = ET.parse(p).getroot()
    except FileNotFoundError as exc:
        raise RobotDescriptionError("no such SRDF file", file=p) from exc
    except ET.ParseError as exc:
        line = exc.position[0] if exc.position else None
        raise RobotDescriptionError(f"not valid XML: {exc}", file=p, line=line) from exc
    if root.tag != "robot":
        raise RobotDescriptionError(f"root element is <{root.tag}>, not <robot>", file=p)
    srdf = Srdf(path=p, robot_name=root.get("name", ""))
    for g in root.findall("group"):
        name = _attr(g, "name", p)
        srdf.groups[name] = SrdfGroup(
            name=name,
            joints=tuple(_attr(j, "name", p) for j in g.findall("joint")),
            chains=tuple(
                (_attr(c, "base_link", p), _attr(c, "tip_link", p)) for c in g.findall("chain")
            ),
            subgroups=tuple(_attr(s, "name", p) for s in g.findall("group")),
            links=tuple(_attr(link, "name", p) for link in g.findall("link")),
        )
    for s in root.findall("group_state"):
        name = _attr(s, "name", p)
        values: dict[str, tuple[float, ...]] = {}
        for j in s.findall("joint"):
            jname = _attr(j, "name", p)
            try:
                values[jname] = tuple(float(v) for v in _attr(j, "value", p).split())
            except ValueError as exc:
                raise RobotDescriptionError(
                    f"joint '{jname}' has a value that is not a number",
                    file=p,
                    field=f"group_state[{name}]",
                ) from exc
        srdf.states[name] = SrdfState(name=name, group=_attr(s, "group", p), values=values)
    for d in root.findall("disable_collisions"):
        srdf.disabled_pairs.append(
            (_attr(d, "link1", p), _attr(d, "link2", p), d.get("reason", ""))
        )
    srdf.passive_joints = [_attr(j, "name", p) for j in root.findall("passive_joint")]
    for v in root.findall("virtual_joint"):
        name, vtype = _attr(v, "name", p), _attr(v, "type", p)
        if vtype not in VIRTUAL_JOINT_TYPES:
            raise RobotDescriptionError(
                f"virtual joint '{name}' has type '{vtype}'; an SRDF virtual joint is "
                f"{', '.join(VIRTUAL_JOINT_TYPES)}", file=p, field=f"virtual_joint[{name}]")
        srdf.virtual_joints.append(SrdfVirtualJoint(
            name=name, type=vtype, parent_frame=v.get("parent_frame", ""),
            child_link=_attr(v, "child_link", p)))
    return srdf
