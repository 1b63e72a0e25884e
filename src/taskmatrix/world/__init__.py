"""The world: scenes (fixtures, objects, agents), poses, and the world state.

Robot-independent and free of Pinocchio: task programs and conditions read these types.
"""

from taskmatrix.world.pose import Pose
from taskmatrix.world.scene import (
    Agent,
    Bounds,
    Color,
    Location,
    Motion,
    Scene,
    SceneObject,
    interpolate_pose,
    load_scene,
)
from taskmatrix.world.shapes import (
    SHAPE_TYPES,
    Box,
    Capsule,
    Cylinder,
    Mesh,
    Part,
    Shape,
    Sphere,
    aabb,
    read_mesh_vertices,
)

__all__ = [
    "SHAPE_TYPES",
    "Agent",
    "Bounds",
    "Box",
    "Capsule",
    "Color",
    "Cylinder",
    "Location",
    "Mesh",
    "Motion",
    "Part",
    "Pose",
    "Scene",
    "SceneObject",
    "Shape",
    "Sphere",
    "aabb",
    "interpolate_pose",
    "load_scene",
    "read_mesh_vertices",
]
