"""Putting a robot into a scene: the initial world state."""

from __future__ import annotations

from taskmatrix.robot.model import Robot
from taskmatrix.skills.pinocchio.kinematics import PinocchioKinematics
from taskmatrix.skills.pinocchio.placement import Standing, stand
from taskmatrix.world.scene import Scene
from taskmatrix.world.state import WorldState


def place(robot: Robot, scene: Scene) -> tuple[WorldState, Standing]:
    """The world at time 0, and where the robot stands in it and why.

    The robot is at rest at :func:`~taskmatrix.skills.pinocchio.placement.stand`'s spot:
    ``scene.placement_for(robot.name)`` (the scene's ``default`` spot when it has none for
    this robot), or the nearest collision-free spot to it with the same heading when that
    one is in collision (:meth:`Standing.note` says so). Frames are computed for the rest
    configuration; objects are as placed.
    """
    standing = stand(robot, scene)
    q = robot.with_base(robot.q_rest, standing.spot, standing.height)
    state = WorldState(
        scene=scene,
        q=q,
        coordinate_names=tuple(robot.coordinate_names),
        object_poses={name: obj.pose for name, obj in scene.objects.items()},
    )
    PinocchioKinematics(robot).update(state)
    return state, standing


def initial_state(robot: Robot, scene: Scene) -> WorldState:
    """The world at time 0: the robot at rest where :func:`place` puts it."""
    return place(robot, scene)[0]
