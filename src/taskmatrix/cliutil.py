"""What the command lines share: the exit codes, and a parser whose usage errors exit 2.

``taskmatrix`` (:mod:`taskmatrix.cli`) and the stand-alone ``python -m taskmatrix.viz.cli``
build their parsers from :class:`CommandParser`, so that a usage error reads the same from
either: one line on stderr, exit code :data:`EXIT_BAD_INPUT`. The module sits below the
command lines and imports nothing of taskmatrix, so every command line can use it without
importing another (see ``docs/architecture.md``, "The layers").
"""

from __future__ import annotations

import argparse
from typing import NoReturn

EXIT_OK = 0
"""The command did what it was asked."""
EXIT_FAILED = 1
"""The behaviour failed: a task failed and nothing caught it."""
EXIT_BAD_INPUT = 2
"""Bad input: a file, an argument, a robot or a scene that cannot be used."""


class CommandParser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line on stderr and exit code 2
    (argparse's own would print the whole usage first).

    Pass it as ``parser_class`` to ``add_subparsers`` so that the subcommands do the same.
    """

    def error(self, message: str) -> NoReturn:
        """Print ``taskmatrix: MESSAGE`` on stderr and exit with :data:`EXIT_BAD_INPUT`."""
        self.exit(EXIT_BAD_INPUT, f"taskmatrix: {message}\n")
