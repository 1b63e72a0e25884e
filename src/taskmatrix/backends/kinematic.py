"""The kinematic backend: commands are carried out exactly, and objects obey a modelled
grasp and put-down instead of physics.

- A followed trajectory is sampled at each tick's time and the configuration set to it (no
  tracking error); a streamed target is reached at once.
- A closing hand holds its object when its fingers reach the closure the grasping skill found
  (that skill decided the fingers oppose) and the object is still where they closed on it:
  the object is then fixed in the hand's grasp frame.
- A hand that lets go puts what it held straight down on the support beneath it
  (:func:`settle`): no tipping, no sliding.

It is deterministic: the same commands give the same states. The world state it measures is
the one it moves.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from taskmatrix.backends.commands import DONE, Command, CommandBook, new_command
from taskmatrix.failures import FailureKind
from taskmatrix.skills.body import Body
from taskmatrix.skills.interfaces import Kinematics
from taskmatrix.skills.types import CommandState, CommandStatus, TimedTrajectory
from taskmatrix.world.pose import FloatArray, Pose
from taskmatrix.world.shapes import aabb
from taskmatrix.world.state import Attachment, WorldState

HOLD_DISTANCE = 0.005
"""Metres: an object that moved farther than this from where the fingers closed on it (it was
knocked, or its script moved it) is not held when they have closed."""

@dataclass
class _Grasp:
    side: str
    object: str
    contacts: tuple[str, ...]
    where: FloatArray  # the object's position when the fingers started closing


class KinematicBackend:
    """The :class:`~taskmatrix.skills.interfaces.Backend` of the kinematic simulation, on
    one world state (``state``, changed in place), for a robot described by ``body``;
    ``kinematics`` places the hands when a grasp closes.
    """

    def __init__(self, state: WorldState, body: Body, kinematics: Kinematics) -> None:
        self.state = state
        self.body = body
        self.kinematics = kinematics
        self._commands = CommandBook()

    # -- commands -------------------------------------------------------------------------
    def follow(self, owner: str, trajectories: Sequence[TimedTrajectory]) -> int:
        """Play ``trajectories`` in turn (see the protocol); the command's id."""
        return self._commands.add(new_command(self.body, owner, trajectories))

    def stream(self, owner: str, group: str, values: FloatArray) -> None:
        """Set ``group`` to ``values`` now (a kinematic robot is where it is told)."""
        idx = np.asarray(self.body.group_indices(group))
        self._commands.take_over(frozenset(int(i) for i in idx))
        self.state.q[idx] = values

    def close(self, owner: str, side: str, object_name: str, trajectory: TimedTrajectory,
              contacts: Sequence[str]) -> int:
        """Close the fingers along ``trajectory``; then hold ``object_name`` if it is still
        there (see the module's docstring).
        """
        where = np.asarray(self.state.object_poses[object_name].translation, dtype=float).copy()
        grasp = _Grasp(side, object_name, tuple(contacts), where)
        return self._commands.add(new_command(self.body, owner, [trajectory], grasp))

    def let_go(self, owner: str, side: str) -> str | None:
        """Let go of what ``side`` holds: it is put down on its support (:func:`settle`)."""
        held = self.state.attachments.pop(side, None)
        if held is None:
            return None
        settle(self.state, held.object)
        return held.object

    def status(self, command: int) -> CommandStatus:
        """Where command ``command`` stands."""
        return self._commands.status(command)

    # -- the executor's -------------------------------------------------------------------
    def advance(self, dt: float) -> None:
        """One tick: every running command moves on by ``dt`` (a trajectory's last point is
        met exactly; the next one starts at the next tick).
        """
        ended = []
        for command in self._commands:
            if not command.status.running:
                continue
            lost = self._lost(command.grasp)
            if lost is not None:
                command.status = lost
                continue
            if command.index < len(command.parts):
                idx, trajectory = command.parts[command.index]
                command.local += dt
                q, _, _ = trajectory.sample(command.local)
                self.state.q[idx] = q
                if command.local >= trajectory.duration - 1e-9:
                    command.index += 1
                    command.local = 0.0
                    self.state.q[idx] = trajectory.positions[-1]
            if command.index >= len(command.parts):
                ended.append(command)
        for command in ended:  # a hand takes hold once everything has moved
            command.status = self._finish(command)

    def stop(self, owner: str) -> None:
        """Stop ``owner``'s running commands where they are."""
        self._commands.stop(owner)

    # -- inside -----------------------------------------------------------------------------
    def _lost(self, grasp: _Grasp | None) -> CommandStatus | None:
        """The failure of a closing hand whose object went away (see :data:`HOLD_DISTANCE`),
        or None.
        """
        if grasp is None:
            return None
        state = self.state
        if grasp.object in state.removed:
            return CommandStatus(CommandState.FAILED, FailureKind.LOST_OBJECT,
                                 f"{grasp.object} was taken away while the {grasp.side} "
                                 "hand closed on it")
        moved = float(np.linalg.norm(np.asarray(state.object_poses[grasp.object].translation)
                                     - grasp.where))
        if moved > HOLD_DISTANCE:
            return CommandStatus(CommandState.FAILED, FailureKind.LOST_OBJECT,
                                 f"{grasp.object} moved {moved * 100:.1f} cm while the "
                                 f"{grasp.side} hand closed on it")
        return None

    def _finish(self, command: Command) -> CommandStatus:
        """A command played to its end: done; a grasp's hand takes hold of its object."""
        grasp = command.grasp
        if grasp is None:
            return DONE
        state = self.state
        self.kinematics.update(state)
        T_world_hand = state.frames[f"hand.{grasp.side}"]
        state.attachments[grasp.side] = Attachment(
            grasp.object, grasp.side, T_world_hand.inverse() @ state.object_poses[grasp.object],
            grasp.contacts)
        return DONE


def settle(state: WorldState, name: str) -> float:
    """Put object ``name`` down on the support beneath it; return the drop in metres.

    The support is the highest top, among the parts of the other objects and fixtures whose
    bounding boxes overlap the object's footprint, that is not above the object's bottom
    (1 cm of slack): a shelf's board, not the shelf's sides; when there is none, the floor.
    The object keeps its orientation and drops straight down: there is no physics, so an
    object released over an edge does not tip.
    """
    obj = state.scene.objects[name]
    lo, hi = obj.aabb(state.object_poses[name])
    support = state.scene.floor_height
    for other, pose in state.object_poses.items():
        if other == name or other in state.removed or state.holder(other) is not None:
            continue
        for part in state.scene.objects[other].parts:  # a shelf's board, not its sides
            o_lo, o_hi = aabb((part,), pose)
            overlap = np.all(lo[:2] < o_hi[:2]) and np.all(o_lo[:2] < hi[:2])
            if overlap and o_hi[2] <= lo[2] + 0.01:
                support = max(support, float(o_hi[2]))
    drop = float(lo[2] - support)
    T = state.object_poses[name]
    state.object_poses[name] = Pose(T.rotation, T.translation - np.array([0.0, 0.0, drop]))
    return drop
