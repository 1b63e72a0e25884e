"""Backends: what moves the robot under the tasks.

Each implements :class:`~taskmatrix.skills.interfaces.Backend`. ``kinematic`` follows every
command exactly, as the paper's kinematic simulation does; see ``docs/backends.md``.
"""
