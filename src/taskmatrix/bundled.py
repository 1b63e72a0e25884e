"""Where the bundled examples are: the one place that knows.

The scenes, behaviour programs, task files and MTM-1 sequences a user runs by name
(``taskmatrix demo pick_up``, ``--scene living_room``) ship inside the package, in
``taskmatrix/examples/``, as package data, and are found through :mod:`importlib.resources`
— so they are there whether taskmatrix runs from a checkout (where the top-level
``examples`` folder is a link to that folder) or from an installed wheel.

- ``scenes/NAME.yaml``: scenes (:func:`taskmatrix.world.scene.load_scene`);
- ``programs/NAME.yaml``: behaviour files, run by ``taskmatrix demo NAME`` or
  ``taskmatrix run NAME``, and named by a nested ``machine: NAME``;
- ``tasks/NAME.yaml``: single-task behaviour files;
- ``mtm/NAME.mtm``: MTM-1 sequences with bindings (``taskmatrix mtm --compile NAME``).

This module imports nothing of taskmatrix but its errors, so that every layer may use it.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path
from typing import Literal

from taskmatrix.errors import TaskMatrixError

Kind = Literal["scenes", "programs", "tasks", "mtm"]
"""The folders of the bundled examples."""

SUFFIX: dict[Kind, str] = {"scenes": ".yaml", "programs": ".yaml", "tasks": ".yaml",
                           "mtm": ".mtm"}
"""The file suffix of each kind: an example's name is its file name without it."""


def examples_dir(kind: Kind | None = None) -> Path:
    """The folder of the bundled examples (of one ``kind``), as a file-system path.

    Raises:
        TaskMatrixError: taskmatrix was installed in a way that leaves its package data
            off the file system (a zipped install); the examples are read as files.
    """
    root = resources.files("taskmatrix").joinpath("examples")
    if not isinstance(root, Path):
        raise TaskMatrixError(f"the bundled examples are not on the file system ({root}); "
                              "install taskmatrix unzipped (pip install taskmatrix)")
    return root / kind if kind is not None else root


def example_names(kind: Kind) -> list[str]:
    """The names of the bundled examples of ``kind``, sorted."""
    return sorted(p.name.removesuffix(SUFFIX[kind])
                  for p in examples_dir(kind).glob(f"*{SUFFIX[kind]}"))


def find_example(kind: Kind, name: str) -> Path | None:
    """The bundled example of ``kind`` called ``name`` (with or without its suffix), or None.

    A name with a folder in it (``a/b``) is never an example name.
    """
    stem = name.removesuffix(SUFFIX[kind])
    if not stem or Path(stem).name != stem or stem.startswith("."):
        return None
    path = examples_dir(kind) / f"{stem}{SUFFIX[kind]}"
    return path if path.is_file() else None


def file_or_example(kind: Kind, name_or_path: str) -> Path | None:
    """``name_or_path`` if it is a file that exists, else the bundled example of ``kind`` of
    that name, else None (the caller says what was expected).
    """
    path = Path(name_or_path)
    return path if path.exists() else find_example(kind, name_or_path)
