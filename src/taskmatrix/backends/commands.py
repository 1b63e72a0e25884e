"""The command table every backend keeps: what each command moves, how far it has played,
where it stands; a newer command on the same joints takes over, an owner's commands stop.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from taskmatrix.failures import FailureKind
from taskmatrix.skills.body import Body
from taskmatrix.skills.types import CommandState, CommandStatus, TimedTrajectory

RUNNING = CommandStatus(CommandState.RUNNING)
DONE = CommandStatus(CommandState.DONE)


@dataclass
class Command:
    """One command: its owner, its trajectories (each with the configuration entries it
    moves), the entries in all, a backend's grasp data (a closing hand), how far it has
    played, and where it stands.
    """

    owner: str
    parts: list[tuple[np.ndarray, TimedTrajectory]]
    joints: frozenset[int]
    grasp: Any = None
    index: int = 0  # the part being played
    local: float = 0.0  # seconds into it
    status: CommandStatus = field(default=RUNNING)


def new_command(body: Body, owner: str, trajectories: Sequence[TimedTrajectory],
            grasp: Any = None) -> Command:
    """A command of ``owner`` playing ``trajectories`` in turn (``grasp``: a closing's data)."""
    parts = [(np.asarray(body.group_indices(t.group)), t) for t in trajectories]
    return Command(owner, parts, frozenset(int(i) for idx, _ in parts for i in idx), grasp)


class CommandBook:
    """The commands a backend was sent, by id (their index)."""

    def __init__(self) -> None:
        self.commands: list[Command] = []

    def __iter__(self) -> Iterator[Command]:
        return iter(self.commands)

    def add(self, new: Command) -> int:
        """Keep ``new`` (the running commands on its joints are taken over); its id."""
        self.take_over(new.joints)
        self.commands.append(new)
        return len(self.commands) - 1

    def take_over(self, joints: frozenset[int]) -> list[Command]:
        """Stop the running commands that move any of ``joints`` (a newer command has
        them); those stopped.
        """
        taken = [c for c in self.commands if c.status.running and c.joints & joints]
        for other in taken:
            other.status = CommandStatus(CommandState.STOPPED, FailureKind.RESOURCE,
                                         "stopped: a newer command took over its joints")
        return taken

    def status(self, command_id: int) -> CommandStatus:
        """Where command ``command_id`` stands."""
        if not 0 <= command_id < len(self.commands):
            raise ValueError(f"no command {command_id}: the backend has sent "
                             f"{len(self.commands)}")
        return self.commands[command_id].status

    def stop(self, owner: str) -> list[Command]:
        """Stop ``owner``'s running commands; those stopped."""
        stopped = [c for c in self.commands if c.owner == owner and c.status.running]
        for c in stopped:
            c.status = CommandStatus(CommandState.STOPPED, FailureKind.INTERNAL,
                                     f"stopped: '{owner}' ended")
        return stopped
