"""``grasp(object, hand)``: close the fingers until they touch (the pick-up grasp, §IV-C 3)."""

from __future__ import annotations

import numpy as np

from taskmatrix.conditions.graspable import Graspable
from taskmatrix.conditions.grasping import Grasping
from taskmatrix.errors import GraspError
from taskmatrix.failures import FailureKind
from taskmatrix.skills.types import CommandState
from taskmatrix.tasks.base import Done, Fail, Outcome, Parameter, TaskContext, TaskProgram


def reach_tolerance(ctx: TaskContext, side: str) -> float:
    """Metres: how far hand ``side``'s grasp frame may be from the object's graspable part
    for the grasp to start: as far as its fingers reach from the grasp frame as they close
    (the grasp skill's :meth:`~taskmatrix.skills.interfaces.Grasping.finger_reach`).

    A part farther than that cannot be touched by the closing; nearer, whether the fingers
    hold it is decided by the closing itself, which fails the task when they do not. The
    grasp skill places a part where its closing holds it, which may be well off the grasp
    frame: on G1 a tennis ball's surface sits 2.3 cm from it, and TIAGo takes a cup by its
    rim from above with the grasp frame 5 cm over it, between its long fingers.
    """
    return ctx.skills.grasping.finger_reach(side)


class Grasp(TaskProgram):
    """Close ``hand`` on ``object``: each segment of each finger moves toward its closed
    limit independently until it touches (the grasp skill simulates it), then the fingers
    move there and the object is held: it moves with the hand from then on.

    Returns at once when ``grasping(object)`` holds. Precondition: ``graspable(object,
    hand)`` within :func:`reach_tolerance` (the part within the fingers' touch: else a
    failure of kind ``precondition``); a closing that does not hold the object from opposing sides
    fails (``no-grasp``), naming the links that touched; an object that moves away while the
    fingers close, with ``lost-object``.
    """

    task_name = "grasp"
    parameters = {
        "object": Parameter((str,), required=True, help="the object to take hold of"),
        "hand": Parameter((str,), default="auto", choices=("left", "right", "auto"),
                          help="left, right, or auto (the hand that is there)"),
    }

    def check_world(self, ctx: TaskContext) -> str | None:
        """The object must exist, the hand too."""
        obj, hand = self.params["object"], self.params["hand"]
        if obj not in ctx.state.object_poses or obj in ctx.state.removed:
            return f"there is no object '{obj}' in the scene"
        if hand != "auto" and hand not in ctx.body.hands:
            return f"{ctx.body.name} has no {hand} hand"
        if hand != "auto" and not ctx.body.hands[hand].has_fingers:
            return (f"the {hand} hand of {ctx.body.name} has no fingers (no finger joints in "
                    "its profile): it cannot grasp")
        if hand == "auto" and not any(h.has_fingers for h in ctx.body.hands.values()):
            return f"{ctx.body.name} has no hand with fingers: it cannot grasp"
        return None

    def _side(self, ctx: TaskContext) -> str | None:
        """The hand to close: the one asked for, else the first free hand placed for a
        grasp (None when none is).
        """
        if self.params["hand"] != "auto":
            return str(self.params["hand"])
        for side in sorted(s for s, h in ctx.body.hands.items() if h.has_fingers):
            if Graspable(self.params["object"], side,
                         reach_tolerance(ctx, side)).evaluate(ctx.state, ctx.body):
                return side
        return None

    def preconditions(self, ctx: TaskContext) -> list:
        """The hand is where it can grasp (unless the object is held already)."""
        if Grasping(self.params["object"]).evaluate(ctx.state, ctx.body):
            return []
        side = self._side(ctx)
        if side is None:  # no hand is placed: the nearest one says how far it is
            return [Graspable(self.params["object"], None,
                              min(reach_tolerance(ctx, s) for s, h in ctx.body.hands.items()
                                  if h.has_fingers))]
        return [Graspable(self.params["object"], side, reach_tolerance(ctx, side))]

    def resources(self, ctx: TaskContext) -> frozenset[str]:
        """The fingers."""
        return frozenset({f"{self._side(ctx)}_hand"})

    def on_start(self, ctx: TaskContext) -> Outcome:
        """Simulate the closing; animate it."""
        obj = self.params["object"]
        if Grasping(obj).evaluate(ctx.state, ctx.body):
            return Done({"already": "grasping"})
        side = self._side(ctx)
        assert side is not None  # the precondition holds
        self.side = side
        try:
            closure = ctx.skills.grasping.close(ctx.state, self.side, obj)
        except GraspError as exc:
            return Fail(exc.failure_kind, str(exc))
        if not closure.grasped:
            links = ", ".join(closure.links_in_contact) or "no link"
            return Fail(closure.kind, f"the {self.side} hand does not hold {obj} ({links} "
                        f"touching): {closure.reason}")
        self.closure = closure
        hand = ctx.body.hands[self.side]
        idx = ctx.body.group_indices(hand.fingers)
        path = np.array([ctx.state.q[idx], closure.q_fingers])
        traj = ctx.skills.timing.rescale(hand.fingers, path)
        self.command = ctx.backend.close(self.name, self.side, obj, traj,
                                         closure.links_in_contact)
        return None

    def on_step(self, ctx: TaskContext) -> Outcome:
        """Close; then hold. Whether the hand holds the object is the backend's to say: an
        object that moves away while the fingers close (knocked, or moved by its script) is
        not held, and the grasp fails with the backend's reason.
        """
        status = ctx.backend.status(self.command)
        if status.running:
            return None
        if status.state is not CommandState.DONE:
            return Fail(status.kind or FailureKind.INTERNAL, status.reason)
        return Done({"hand": self.side, "contacts": list(self.closure.links_in_contact)})
