"""The default skill set, on Pinocchio and coal (robot-dependent).

:func:`make_skills` builds everything task programs need for one robot: the robot-independent
:class:`~taskmatrix.skills.body.Body` and the skills behind their interfaces.
"""

from __future__ import annotations

import numpy as np

from taskmatrix.robot.model import Robot
from taskmatrix.skills.body import Body, HandInfo
from taskmatrix.skills.interfaces import SkillSet


def make_body(robot: Robot) -> Body:
    """The robot as task programs see it: roles, groups, postures, resources."""
    groups = {name: np.asarray(g.q_indices) for name, g in robot.groups.items()}
    hands = {}
    resources: dict[str, np.ndarray] = {}
    torso = robot.profile.torso
    for side, hand in robot.hands.items():
        hands[side] = HandInfo(side, hand.arm.name, f"{side}_arm_torso", hand.fingers.name,
                               hand.open.copy(), hand.closed.copy(),
                               np.asarray(hand.approach_axis, dtype=float).copy())
        resources[f"{side}_arm"] = np.asarray(hand.arm.q_indices)
        resources[f"{side}_hand"] = np.asarray(hand.fingers.q_indices)
    if robot.head is not None:
        resources["head"] = np.asarray(robot.head.group.q_indices)
    if torso is not None:
        resources["torso"] = np.asarray(robot.groups[torso].q_indices)
    base = "base" if "base" in robot.groups else None
    if base is not None:
        resources["base"] = np.asarray(robot.groups["base"].q_indices)
    postures = {}
    index = {n: i for i, n in enumerate(robot.coordinate_names)}
    for name, values in robot.postures.items():
        idx = np.array([index[j] for j in values if j in index], dtype=int)
        vals = np.array([v for j, v in values.items() if j in index])
        postures[name] = (idx, vals)
    return Body(
        name=robot.name,
        coordinates=tuple(robot.coordinate_names),
        groups=groups,
        postures=postures,
        hands=hands,
        head=robot.head.group.name if robot.head is not None else None,
        torso=torso,
        base=base,
        resources=resources,
        lower=robot.lower.copy(),
        upper=robot.upper.copy(),
        view_axis=robot.head.view_axis.copy() if robot.head is not None else None,
        velocity_limits=np.asarray(robot.model.velocityLimit).copy(),
        continuous=robot.continuous.copy(),
        root=robot.root_indices.copy(),
    )


def make_skills(robot: Robot, *, seed: int = 0) -> SkillSet:
    """The default skill set for ``robot``."""
    # imported here: OMPL and TOPP-RA load with the skills, not with make_body or
    # taskmatrix.skills.pinocchio.world
    from taskmatrix.skills.pinocchio.collision import PinocchioCollision
    from taskmatrix.skills.pinocchio.grasping import PinocchioGrasping
    from taskmatrix.skills.pinocchio.kinematics import PinocchioKinematics
    from taskmatrix.skills.pinocchio.planning import OmplPlanner
    from taskmatrix.skills.pinocchio.timing import ToppraTiming
    from taskmatrix.skills.pinocchio.tracking import KinematicTracking

    kinematics = PinocchioKinematics(robot)
    collision = PinocchioCollision(robot)
    return SkillSet(
        body=make_body(robot),
        kinematics=kinematics,
        collision=collision,
        planner=OmplPlanner(robot, collision, seed=seed),
        timing=ToppraTiming(robot),
        tracking=KinematicTracking(robot),
        grasping=PinocchioGrasping(robot, kinematics, collision),
    )
