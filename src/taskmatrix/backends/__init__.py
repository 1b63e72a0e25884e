"""Backends: what moves the robot and the objects under the tasks (``docs/backends.md``).

Each implements :class:`~taskmatrix.skills.interfaces.Backend`. ``kinematic`` follows every
command exactly, as the paper's kinematic simulation does; ``mujoco`` builds the robot and
its scene for the MuJoCo physics simulator. A backend may import the robot layer, the world
and the skills' interfaces and types; never the tasks, the runtime or the command line.
"""
