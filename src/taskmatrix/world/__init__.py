"""The world: scenes (fixtures, objects, agents), poses, and the world state.

Robot-independent and free of Pinocchio: task programs and conditions read these types.
"""

from taskmatrix.world.pose import Pose

__all__ = ["Pose"]
