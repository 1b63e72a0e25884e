"""Backends: what moves the robot and the objects under the tasks (``docs/backends.md``).

A backend may import the robot layer, the world and the skills' types; never the tasks, the
runtime or the command line.
"""
