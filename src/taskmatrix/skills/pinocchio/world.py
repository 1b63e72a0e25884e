"""Putting a robot into a scene: the initial world state."""

from __future__ import annotations

from taskmatrix.robot.model import Robot
from taskmatrix.skills.pinocchio.kinematics import PinocchioKinematics
from taskmatrix.world.scene import Scene
from taskmatrix.world.state import WorldState


def initial_state(robot: Robot, scene: Scene) -> WorldState:
    """The world at time 0: the robot at rest at its spot in the scene, objects as placed.

    The robot stands at ``scene.placement_for(robot.name)`` (the scene's ``default`` spot
    when it has none for this robot); frames are computed for the rest configuration.
    """
    q = robot.with_base(robot.q_rest, scene.placement_for(robot.name))
    state = WorldState(
        scene=scene,
        q=q,
        coordinate_names=tuple(robot.coordinate_names),
        object_poses={name: obj.pose for name, obj in scene.objects.items()},
    )
    PinocchioKinematics(robot).update(state)
    return state
