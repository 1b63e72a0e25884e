"""Backends: what moves the robot and the objects under the tasks (``docs/backends.md``).

Each implements :class:`~taskmatrix.skills.interfaces.Backend`. ``kinematic`` follows every
command exactly, as the paper's kinematic simulation does; ``mujoco`` builds the robot and
its scene for the MuJoCo physics simulator. A backend may import the robot layer, the world
and the skills' interfaces and types; never the tasks, the runtime or the command line.
"""

from taskmatrix.errors import InputError

BACKENDS = ("kinematic", "mujoco")
"""The backends a world can be loaded with (``World.load(..., backend=)``, ``--backend``)."""


class BackendError(InputError):
    """An unknown backend name, or a backend that cannot be made for a world."""


def check_backend(name: str) -> str:
    """``name`` when it is one of :data:`BACKENDS`; else a :class:`BackendError` naming them."""
    if name not in BACKENDS:
        raise BackendError(f"unknown backend '{name}'; backends: {', '.join(BACKENDS)}",
                           field="backend")
    return name
