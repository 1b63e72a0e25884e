"""The robot profile: the short YAML file that names what tasks need of a robot.

A robot is its URDF, its SRDF and this profile. The profile names the semantic roles that task
programs use, never joint values a task would hard-code:

```yaml
name: talos
urdf: package://example-robot-data/robots/talos_data/robots/talos_full_v2.urdf
srdf: package://example-robot-data/robots/talos_data/srdf/talos.srdf
base: {type: planar, locked: [l_leg, r_leg], standing: half_sitting,
       soles: [left_sole_link, right_sole_link]}
torso: torso                      # an SRDF group
head: {group: head, view_frame: rgbd_link, view_axis: [1, 0, 0]}
hands:
  left:
    arm: l_arm                    # an SRDF group
    grasp_frame: {name: left_grasp, parent: gripper_left_base_link, xyz: [0, 0, -0.1]}
    approach_axis: [0, 0, -1]     # in the grasp frame
    fingers: {gripper_left_joint: {open: 0.0, closed: -0.96}}
postures:                         # added to the SRDF's group states
  arms_rest: {arm_left_1_joint: 0.2}
rest: [half_sitting, arms_rest, hands_open]
```

Paths are relative to the profile file, or ``package://`` URIs resolved against the package
directories (example-robot-data's is always among them).

``base.front`` (default ``+x``) is the root's axis the robot faces along, ``base.height`` a
fixed base's mounting height (see :class:`BaseSpec`); a hand may have no ``fingers`` (a tool
flange, a fixed hand: it reaches and positions, and cannot grasp). docs/porting.md has the
whole format.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from taskmatrix.errors import RobotDescriptionError
from taskmatrix.robot.srdf import SrdfGroup
from taskmatrix.world.pose import FloatArray, Pose
from taskmatrix.yamlio import Node, load_yaml

BASE_TYPES = ("planar", "fixed")
HAND_SIDES = ("left", "right")
FRONTS = ("+x", "-x", "+y", "-y")
"""The axes of the root link a robot may face along (``base.front``)."""
MAX_HEIGHT = 3.0
"""Metres: the highest root above the floor a profile may give (``base.height``)."""


@dataclass(frozen=True)
class FrameSpec:
    """A frame the tasks use: an existing URDF frame, or a new one fixed to ``parent``."""

    name: str
    parent: str | None = None
    T_parent_frame: Pose = field(default_factory=Pose.identity)


@dataclass(frozen=True)
class FingerSpec:
    """One finger joint and its open and closed values (radians or metres)."""

    joint: str
    open: float
    closed: float


@dataclass(frozen=True)
class HandSpec:
    """A hand: its arm group, grasp frame, approach axis (unit, in the grasp frame), fingers."""

    side: str
    arm: str
    grasp_frame: FrameSpec
    approach_axis: FloatArray
    fingers: tuple[FingerSpec, ...]


@dataclass(frozen=True)
class HeadSpec:
    """The head: its group, the view frame, and the view axis (unit, in the view frame)."""

    group: str
    view_frame: FrameSpec
    view_axis: FloatArray


@dataclass(frozen=True)
class BaseSpec:
    """How the robot moves about: ``planar`` (x, y, yaw; walking abstracted) or ``fixed``.

    ``locked`` names groups or joints held at the ``standing`` posture (a humanoid's legs),
    ``soles`` the frames put on the floor, ``xy_limit`` the base's reach in metres.
    ``type_given`` is False when the profile does not write ``type``: the SRDF's
    ``virtual_joint`` then decides (planar or floating: ``planar``; fixed: ``fixed``), and
    without one the base is ``planar``.

    ``height`` is the root link's height above the floor in metres, 0 to
    :data:`MAX_HEIGHT`: for a fixed base its mounting height (an arm on a table, a torso on
    a pedestal; a scene's placement may give its own ``z``), for a planar one the standing
    height in place of the one the soles give. None: the soles (or the lowest geometry of
    locked legs) on the floor, else the root on the floor.

    ``front`` is the axis of the root link the robot faces along (:data:`FRONTS`; the URDF
    convention is ``+x``). The robot's heading (a placement's or a walk's yaw, where a
    wave or a step back goes) is the direction of its front.
    """

    type: str = "planar"
    type_given: bool = False
    locked: tuple[str, ...] = ()
    standing: str | None = None
    soles: tuple[str, ...] = ()
    height: float | None = None
    xy_limit: float = 10.0
    front: str = "+x"


@dataclass(frozen=True)
class Profile:
    """A robot profile, as read from its YAML file."""

    name: str
    path: str
    urdf: str
    srdf: str | None
    package_dirs: tuple[str, ...]
    description: str
    base: BaseSpec
    torso: str | None
    head: HeadSpec | None
    hands: dict[str, HandSpec]
    postures: dict[str, dict[str, float]]
    rest: tuple[str, ...]
    locked_joints: dict[str, float]
    velocity_limits: dict[str, float]
    speed_factor: float
    gains: dict[str, float]
    groups: dict[str, SrdfGroup] = field(default_factory=dict)
    acceleration_limits: dict[str, float] = field(default_factory=dict)


def example_robot_data_share() -> Path:
    """The ``share`` directory that holds example-robot-data's ``robots`` folder."""
    import example_robot_data  # imported here: only the resolution of package:// needs it

    # .../cmeel.prefix/lib/python3.11/site-packages/example_robot_data/__init__.py
    return Path(example_robot_data.__file__).resolve().parents[4] / "share"


def resolve_path(value: Node, base_dir: Path, package_dirs: list[Path]) -> str:
    """A file path from ``value``: relative to ``base_dir`` or a ``package://`` URI."""
    text = value.str()
    if text.startswith("package://"):
        rest = text[len("package://") :]
        for d in package_dirs:
            candidate = d / rest
            if candidate.exists():
                return str(candidate)
        raise value.fail(
            f"'{text}' is not found in the package directories "
            f"({', '.join(str(d) for d in package_dirs)})"
        )
    candidate = (base_dir / text).resolve()
    if not candidate.exists():
        raise value.fail(f"no such file '{candidate}'")
    return str(candidate)


def _unit(node: Node) -> FloatArray:
    v = np.array(node.floats(3))
    n = float(np.linalg.norm(v))
    if n < 1e-9:
        raise node.fail("the axis must not be zero")
    return v / n


def _pose(node: Node | None) -> Pose:
    if node is None:
        return Pose.identity()
    m = node.mapping(allowed=["xyz", "rpy"])
    xyz = m["xyz"].floats(3) if "xyz" in m else [0.0, 0.0, 0.0]
    rpy = m["rpy"].floats(3) if "rpy" in m else [0.0, 0.0, 0.0]
    return Pose.from_xyz_rpy(xyz, rpy)


def _frame(node: Node) -> FrameSpec:
    if isinstance(node.value, str):
        return FrameSpec(name=node.str())
    m = node.mapping(allowed=["name", "parent", "xyz", "rpy"])
    parent = m["parent"].str() if "parent" in m else None
    offset = Pose.from_xyz_rpy(
        m["xyz"].floats(3) if "xyz" in m else [0.0, 0.0, 0.0],
        m["rpy"].floats(3) if "rpy" in m else [0.0, 0.0, 0.0],
    )
    if parent is None and ("xyz" in m or "rpy" in m):
        raise node.fail("a frame with an offset needs a 'parent'")
    return FrameSpec(name=node.child("name").str(), parent=parent, T_parent_frame=offset)


def _group(name: str, node: Node) -> SrdfGroup:
    """A group written in the profile: a list of joints, or ``{joints, chain, groups}``."""
    if node.is_list():
        return SrdfGroup(name=name, joints=tuple(node.strs()))
    m = node.mapping(allowed=["joints", "chain", "groups"])
    chains: tuple[tuple[str, str], ...] = ()
    if "chain" in m:
        ends = m["chain"].strs()
        if len(ends) != 2:
            raise m["chain"].fail("a chain is [base_link, tip_link]")
        chains = ((ends[0], ends[1]),)
    return SrdfGroup(
        name=name,
        joints=tuple(m["joints"].strs()) if "joints" in m else (),
        chains=chains,
        subgroups=tuple(m["groups"].strs()) if "groups" in m else (),
    )


def _hand(side: str, node: Node) -> HandSpec:
    m = node.mapping(allowed=["arm", "grasp_frame", "approach_axis", "fingers"])
    fingers = []
    # a hand without finger joints (a tool flange, a suction cup, a fixed hand) writes
    # 'fingers: {}' or leaves the field out: it reaches, positions and fixates, and a grasp
    # with it fails saying it has no fingers
    for joint, spec in m["fingers"].items() if "fingers" in m else []:
        s = spec.mapping(allowed=["open", "closed"])
        fingers.append(
            FingerSpec(joint=joint, open=spec.child("open").float(),
                       closed=spec.child("closed").float())
        )
        if fingers[-1].open == fingers[-1].closed:
            raise s["closed"].fail("open and closed values are the same")
    return HandSpec(
        side=side,
        arm=node.child("arm").str(),
        grasp_frame=_frame(node.child("grasp_frame")),
        approach_axis=_unit(m["approach_axis"]) if "approach_axis" in m else np.array(
            [0.0, 0.0, 1.0]),
        fingers=tuple(fingers),
    )


def load_profile(path: str | Path, *, extra_package_dirs: list[str] | None = None) -> Profile:
    """Read and check the robot profile at ``path`` (file names resolved, not yet the URDF)."""
    p = Path(path).resolve()
    root = load_yaml(p, error=RobotDescriptionError)
    allowed = ["name", "description", "urdf", "srdf", "package_dirs", "base", "torso", "head",
               "hands", "postures", "rest", "locked_joints", "velocity_limits", "speed_factor",
               "gains", "groups", "acceleration_limits"]
    m = root.mapping(allowed=allowed)
    base_dir = p.parent
    package_dirs = [base_dir]
    if "package_dirs" in m:
        package_dirs += [(base_dir / d).resolve() for d in m["package_dirs"].strs()]
    package_dirs += [Path(d) for d in (extra_package_dirs or [])]
    package_dirs.append(example_robot_data_share())

    base = BaseSpec()
    if "base" in m:
        b = m["base"].mapping(allowed=["type", "locked", "standing", "soles", "height",
                                       "xy_limit", "front"])
        btype = b["type"].str() if "type" in b else "planar"
        if btype not in BASE_TYPES:
            raise b["type"].fail(f"unknown base type '{btype}'; known: {', '.join(BASE_TYPES)}")
        front = "+x"
        if "front" in b:
            front = str(b["front"].plain()).strip()
            if front not in FRONTS:
                raise b["front"].fail(
                    f"'{b['front'].plain()}' is not an axis of the root link: write the axis "
                    f"the robot faces along, one of {', '.join(FRONTS)} (default +x)")
        height = None
        if "height" in b:
            height = b["height"].float()
            if not 0.0 <= height <= MAX_HEIGHT:
                raise b["height"].fail(
                    f"{height} m: the height is the root link's height above the floor in "
                    f"metres, from 0 to {MAX_HEIGHT:g} (a table top is about 0.75)")
        base = BaseSpec(
            type=btype,
            type_given="type" in b,
            locked=tuple(b["locked"].strs()) if "locked" in b else (),
            standing=b["standing"].str() if "standing" in b else None,
            soles=tuple(b["soles"].strs()) if "soles" in b else (),
            height=height,
            xy_limit=b["xy_limit"].float(positive=True) if "xy_limit" in b else 10.0,
            front=front,
        )
        if base.locked and base.standing is None:
            raise m["base"].fail("'locked' joints need a 'standing' posture to be held at")

    head = None
    if "head" in m:
        h = m["head"].mapping(allowed=["group", "view_frame", "view_axis"])
        head = HeadSpec(
            group=m["head"].child("group").str(),
            view_frame=_frame(m["head"].child("view_frame")),
            view_axis=_unit(h["view_axis"]) if "view_axis" in h else np.array([1.0, 0.0, 0.0]),
        )

    hands: dict[str, HandSpec] = {}
    for side, hnode in root.child("hands").items():
        if side not in HAND_SIDES:
            raise hnode.fail(f"unknown hand '{side}'; hands are named {', '.join(HAND_SIDES)}")
        hands[side] = _hand(side, hnode)

    postures: dict[str, dict[str, float]] = {}
    if "postures" in m:
        for pname, pnode in m["postures"].items():
            postures[pname] = {j: v.float() for j, v in pnode.items()}

    def float_map(key: str, positive: bool = False) -> dict[str, float]:
        if key not in m:
            return {}
        return {k: v.float(positive=positive) for k, v in m[key].items()}

    groups: dict[str, SrdfGroup] = {}
    if "groups" in m:
        for gname, gnode in m["groups"].items():
            groups[gname] = _group(gname, gnode)

    return Profile(
        groups=groups,
        name=root.child("name").str(),
        path=str(p),
        urdf=resolve_path(root.child("urdf"), base_dir, package_dirs),
        srdf=resolve_path(m["srdf"], base_dir, package_dirs) if "srdf" in m else None,
        package_dirs=tuple(str(d) for d in package_dirs),
        description=m["description"].str() if "description" in m else "",
        base=base,
        torso=m["torso"].str() if "torso" in m else None,
        head=head,
        hands=hands,
        postures=postures,
        rest=tuple(m["rest"].strs()) if "rest" in m else (),
        locked_joints=float_map("locked_joints"),
        velocity_limits=float_map("velocity_limits", positive=True),
        speed_factor=m["speed_factor"].float(positive=True, maximum=1.0)
        if "speed_factor" in m else 1.0,
        gains=float_map("gains", positive=True),
        acceleration_limits=float_map("acceleration_limits", positive=True),
    )
