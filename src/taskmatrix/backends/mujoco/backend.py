"""The MuJoCo backend: the robot's commands drive position servos in a physics simulation,
and the world state is what the simulation measures.

Nothing is teleported. Each tick (:meth:`MujocoBackend.advance`):

1. what the world state moves by script is pushed into the simulation: a scripted object's
   pose (a mocap body); an object taken out of the world (``state.removed``: a vacuum took
   it in) is parked: its geoms stop touching anything and it is put out of the way, held
   still;
2. every running command sets its joints' servo targets: a ``follow`` samples its
   trajectory at its own time (the target leads by the trajectory's velocity times
   ``kv / kp``, so that the servo's law is the ``pd`` tracker's ``kp (q_d - q) + kd (v_d -
   v)``); a ``stream`` target; a closing hand's fingers along the closing found by the
   grasping skill, then squeezing under force control (:meth:`MujocoBackend.close`);
3. MuJoCo steps ``dt / timestep`` times;
4. the state is measured: ``state.q`` (a fixed base's mount entries are left as they are:
   MuJoCo has no joint for them; a joint that MuJoCo's soft limit lets a hair past its
   range reads at its limit, as an encoder at a hard stop does, so that the planners and
   the timing, which refuse a start outside the limits, get one inside), every free
   object's pose, and what each hand holds.

**Held** is measured, not declared. A hand holds an object when the object touches at
least two links of that hand (fingers and palm) that push it from opposing sides: two of the
contact normals, as pushes on the object, from different links, are more than
:data:`OPPOSITION_ANGLE` apart (the grasping skill's rule, on the simulated contacts). A
closing that stalls holding the object so makes ``state.attachments[side]`` an
:class:`~taskmatrix.world.state.Attachment` with the hand-to-object pose measured this tick;
every tick after, while the hand holds it, that pose is measured again (so the executor's
``kinematics.update`` puts the object where the simulation has it). When the hand has not
held it for :data:`DROP_TIME` (it slipped, it was knocked out), the attachment is removed;
the object is then wherever physics takes it. The object is held by friction alone.

Deterministic: MuJoCo is, for the same model and the same inputs, and nothing here reads
the wall clock.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import mujoco
import numpy as np

from taskmatrix.backends.commands import DONE, RUNNING, Command, CommandBook, new_command
from taskmatrix.backends.mujoco.model import MujocoModel
from taskmatrix.failures import FailureKind
from taskmatrix.skills.body import Body
from taskmatrix.skills.interfaces import Kinematics
from taskmatrix.skills.types import CommandState, CommandStatus, TimedTrajectory
from taskmatrix.world.pose import FloatArray, Pose
from taskmatrix.world.state import Attachment, WorldState

TRACK_BOUND = 0.02
"""Radians (or metres), on every joint: how near a followed trajectory's last point the
joints must be for the motion to be done."""
SETTLE_TIME = 0.5
"""Seconds after a followed trajectory's end that the joints may take to come within
:data:`TRACK_BOUND` of its last point; later, the command fails (``timeout``)."""
OPPOSITION_ANGLE = math.radians(100.0)
"""Radians: two pushes on an object from different links of a hand oppose when they are more
than this apart (the grasping skill's ``opposition_angle``)."""
STALL_SPEED = 0.05
"""Radians (or metres) per second: a closing hand's fingers have stalled when none moves
faster."""
STALL_TIME = 0.1
"""Seconds the fingers must stay stalled for a closing to be judged."""
CLOSE_TIME = 1.5
"""Seconds after the closing's trajectory ends within which the fingers must stall; after
that it is judged as it stands."""
DROP_TIME = 0.1
"""Seconds a held object may go without an opposing grasp (the contacts flicker as it
settles in the fingers) before the hand no longer holds it."""
LOST_DISTANCE = 0.05
"""Metres: an object that moves farther than this from where it was when the fingers started
closing, the hand not holding it, went away (``lost-object``)."""
PARK_DEPTH = 50.0
"""Metres below the floor where an object taken out of the world is put, held still."""
GRIP_FORCE = 10.0
"""Newtons: how hard a closing hand's fingers squeeze, once they have played the closing:
each finger joint pushes with this force at the object's centre (a slide joint: this force;
a hinge: this force times the centre's distance from its axis), within the URDF's effort,
until a newer command takes the fingers (the release's opening)."""
SQUEEZE_BAND = (0.2, 0.01)
"""Radians (a hinge), metres (a slide): how far past where it was when the squeeze began (its
contact) a finger joint pushes; a finger that closes farther has lost the object, and stops
pushing (so the fingers do not chase an object out of the hand, nor crush on)."""
IMPRATIO = 10.0
"""MuJoCo's ratio of frictional to normal constraint impedance (with elliptic friction
cones): friction that holds, as MuJoCo's documentation advises for grasping."""
NOSLIP_ITERATIONS = 5
"""MuJoCo's no-slip solver iterations, while a hand squeezes (none otherwise: they cost a
third of a step): without them a held object creeps out of soft contacts under a constant
squeeze."""
CONTACT_DISTANCE = 1e-3
"""Metres: a contact of MuJoCo's nearer than this (negative: interpenetrating) is a touch."""



@dataclass
class _Grasp:
    side: str
    object: str
    closed: FloatArray  # the fingers' targets once the closing is played: the closed posture
    where: FloatArray  # the object's position when the fingers started closing
    stalled: float = 0.0  # seconds the fingers have not moved
    squeezing: bool = False
    touched: list[str] = field(default_factory=list)  # links that touched it while closing


@dataclass(frozen=True)
class _Squeeze:
    joints: frozenset[int]  # the fingers' configuration entries
    entries: np.ndarray  # the same, in the order of the arrays below
    dofs: np.ndarray  # their MuJoCo dofs
    force: np.ndarray  # signed, toward closed: generalised force (N or N m)
    start: np.ndarray  # where each was when the squeeze began (the contact)
    band: np.ndarray  # how far past ``start`` it pushes


@dataclass(frozen=True)
class _Touch:
    link: str
    push: FloatArray  # unit: the direction the link pushes the object


class MujocoBackend:
    """The :class:`~taskmatrix.skills.interfaces.Backend` of a MuJoCo simulation of
    ``sim`` (built by :func:`~taskmatrix.backends.mujoco.build` for this world), measuring
    into ``state`` (changed in place); ``body`` names the robot's groups and hands.

    The backend simulates on its own copy of the model (a parked object's geoms are
    switched off in it) and its own ``mujoco.MjData``, starting at ``state``.
    ``kinematics`` is kept for the protocol's sake: the hand's frame is measured in the
    simulation.
    """

    def __init__(self, state: WorldState, body: Body, kinematics: Kinematics,
                 sim: MujocoModel) -> None:
        self.state = state
        self.body = body
        self.kinematics = kinematics
        self.sim = sim
        self.model = copy.deepcopy(sim.model)
        self.model.opt.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
        self.model.opt.impratio = IMPRATIO
        self.data = sim.make_data(state)
        mujoco.mj_forward(self.model, self.data)
        self.target = np.array(state.q, dtype=float)  # the servos' targets (nq,)
        self.lead = np.zeros_like(self.target)  # the targets' velocity feed-forward (nq,)
        act = sim.actuators
        ratio = np.zeros(len(state.q))
        kp = self.model.actuator_gainprm[act, 0]
        ratio[sim.q_indices] = np.where(kp > 0, -self.model.actuator_biasprm[act, 2] / kp, 0.0)
        self.kv_over_kp = ratio
        joints = [self._joint_of_entry(int(i)) for i in sim.q_indices]
        limited = np.array([bool(self.model.jnt_limited[j]) for j in joints])
        ranges = np.array([self.model.jnt_range[j] for j in joints]).reshape(-1, 2)
        self._lower = np.where(limited, ranges[:, 0], -np.inf)
        self._upper = np.where(limited, ranges[:, 1], np.inf)
        self._commands = CommandBook()
        self._streams: dict[str, set[int]] = {}
        self._parked: set[str] = set()
        self._unheld: dict[str, float] = {}
        self._squeeze: dict[str, _Squeeze] = {}
        self._joint_of = {int(i): int(mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_JOINT,
                                                         state.coordinate_names[int(i)]))
                          for i in sim.q_indices}
        self._hand_geoms = {side: self._hand_geom_mask(side) for side in body.hands}
        self._geom_object = [owner[len("scene:"):] if owner.startswith("scene:") else None
                             for owner in sim.geom_owner]
        self._geom_link = [owner[len("robot:"):] if owner.startswith("robot:") else None
                           for owner in sim.geom_owner]

    def _joint_of_entry(self, i: int) -> int:
        return int(mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_JOINT,
                                     self.state.coordinate_names[i]))

    # -- commands -------------------------------------------------------------------------
    def follow(self, owner: str, trajectories: Sequence[TimedTrajectory]) -> int:
        """Play ``trajectories`` in turn on the servos (see the module's docstring)."""
        return self._add(new_command(self.body, owner, trajectories))

    def stream(self, owner: str, group: str, values: FloatArray) -> None:
        """Set ``group``'s servo targets to ``values``: the joints get there as the servos
        take them (the newest target counts).
        """
        idx = np.asarray(self.body.group_indices(group))
        joints = frozenset(int(i) for i in idx)
        self._take_over(joints)
        for other, held in self._streams.items():
            if other != owner:
                held -= joints
        self._streams.setdefault(owner, set()).update(joints)
        self.target[idx] = values
        self.lead[idx] = 0.0

    def close(self, owner: str, side: str, object_name: str, trajectory: TimedTrajectory,
              contacts: Sequence[str]) -> int:
        """Close the fingers of ``side`` along ``trajectory`` (to where the grasping skill
        found they touch), then squeeze: each finger joint's servo only damps, and it pushes
        toward the hand's closed posture with :data:`GRIP_FORCE` (within the URDF's effort),
        up to :data:`SQUEEZE_BAND` past where the squeeze began, until they stall.
        ``done`` when they stall holding the object from opposing sides (it is then in
        ``state.attachments``); ``failed``, kind ``no-grasp``, when they stall without (the
        reason names the links that touch); ``lost-object`` when the object is taken away
        or moves off while they close. ``contacts`` (the skill's prediction) is not used:
        the simulation says which links touch.
        """
        where = np.asarray(self.state.object_poses[object_name].translation, dtype=float).copy()
        closed = np.asarray(self.body.hands[side].closed, dtype=float)
        grasp = _Grasp(side, object_name, closed, where)
        return self._add(new_command(self.body, owner, [trajectory], grasp))

    def let_go(self, owner: str, side: str) -> str | None:
        """The hand of ``side`` no longer holds what it held; the object stays in the
        fingers until they open (the release's ``follow``), then falls as physics has it.
        """
        held = self.state.attachments.pop(side, None)
        self._unheld.pop(side, None)
        return None if held is None else held.object

    def status(self, command: int) -> CommandStatus:
        """Where command ``command`` stands."""
        return self._commands.status(command)

    # -- the executor's -------------------------------------------------------------------
    def advance(self, dt: float) -> None:
        """One tick of ``dt`` seconds: push the script's changes, set the servo targets,
        step, measure (see the module's docstring).
        """
        state, sim, data = self.state, self.sim, self.data
        for name in sim.mocap:
            if name not in state.removed and name in state.object_poses:
                sim.set_object_pose(data, name, state.object_poses[name])
        for name in sorted(state.removed - self._parked):
            self._park(name)
        for command in self._commands:
            if command.status.running and command.index < len(command.parts):
                self._drive(command, dt)
        data.qfrc_applied[:] = 0.0
        for squeeze in self._squeeze.values():
            # force control: within its band a finger's servo only damps, and it pushes with
            # the squeeze; one that closed past its band stops there
            sign = np.sign(squeeze.force)
            inside = (state.q[squeeze.entries] - squeeze.start) * sign <= squeeze.band
            self.target[squeeze.entries] = np.where(
                inside, state.q[squeeze.entries], squeeze.start + sign * squeeze.band)
            self.lead[squeeze.entries] = 0.0
            data.qfrc_applied[squeeze.dofs] += np.where(inside, squeeze.force, 0.0)
        sim.set_targets(data, self.target + self.kv_over_kp * self.lead)
        self.model.opt.noslip_iterations = NOSLIP_ITERATIONS if self._squeeze else 0
        for _ in range(max(1, round(dt / float(self.model.opt.timestep)))):
            mujoco.mj_step(self.model, data)
        self._measure()
        touches = self._touches()
        for command in self._commands:
            if command.status.running:
                command.status = self._judge(command, dt, touches)
        self._hold(dt, touches)

    def stop(self, owner: str) -> None:
        """``owner``'s running commands stop: their joints hold where they are now."""
        here = self.state.q
        for command in self._commands.stop(owner):  # their joints hold where they are
            idx = np.fromiter(command.joints, dtype=int)
            self.target[idx] = here[idx]
            self.lead[idx] = 0.0
            if command.grasp is not None:
                self._squeeze.pop(command.grasp.side, None)
        streamed = self._streams.pop(owner, set())
        if streamed:
            idx = np.fromiter(streamed, dtype=int)
            self.target[idx] = here[idx]
            self.lead[idx] = 0.0

    # -- inside -----------------------------------------------------------------------------
    def _add(self, command: Command) -> int:
        self._take_over(command.joints)
        for held in self._streams.values():
            held -= command.joints
        return self._commands.add(command)

    def _take_over(self, joints: frozenset[int]) -> None:
        """Stop the running commands that move any of ``joints``: a newer command has them
        (and a hand's squeeze on them ends).
        """
        for side in [s for s, sq in self._squeeze.items() if sq.joints & joints]:
            del self._squeeze[side]
        self._commands.take_over(joints)

    def _drive(self, command: Command, dt: float) -> None:
        """Move a running command's targets on by ``dt``."""
        idx, trajectory = command.parts[command.index]
        command.local += dt
        q, v, _ = trajectory.sample(command.local)
        grasp = command.grasp
        if grasp is not None and command.local >= trajectory.duration:
            v = np.zeros_like(q)  # the servos hold the closing's end; the squeeze pushes on
            if not grasp.squeezing:
                grasp.squeezing = True
                self._squeeze[grasp.side] = self._squeeze_law(grasp, idx)
        self.target[idx] = q
        self.lead[idx] = v

    def _squeeze_law(self, grasp: _Grasp, idx: np.ndarray) -> _Squeeze:
        """A hand's squeeze (:data:`GRIP_FORCE`, within :data:`SQUEEZE_BAND` of where each
        finger joint is now).
        """
        model, data = self.model, self.data
        centre = np.asarray(self.sim.object_pose(data, grasp.object).translation)
        opened = np.asarray(self.body.hands[grasp.side].open, dtype=float)
        entries, dofs, forces, bands = [], [], [], []
        for k, i in enumerate(idx):
            j = self._joint_of.get(int(i), -1)
            if j < 0:
                continue
            lever, band = 1.0, SQUEEZE_BAND[1]
            if int(model.jnt_type[j]) == int(mujoco.mjtJoint.mjJNT_HINGE):
                axis = np.asarray(data.xaxis[j])
                lever = float(np.linalg.norm(np.cross(centre - data.xanchor[j], axis)))
                band = SQUEEZE_BAND[0]
            force = GRIP_FORCE * lever
            act = int(self.sim.actuators[int(np.searchsorted(self.sim.q_indices, i))])
            if model.actuator_forcelimited[act]:
                force = min(force, float(np.abs(model.actuator_forcerange[act]).max()))
            entries.append(int(i))
            dofs.append(int(model.jnt_dofadr[j]))
            forces.append(force * float(np.sign(grasp.closed[k] - opened[k])))
            bands.append(band)
        where = np.array(entries, dtype=int)
        return _Squeeze(frozenset(int(i) for i in idx), where, np.array(dofs, dtype=int),
                        np.array(forces, dtype=float), self.state.q[where].copy(),
                        np.array(bands, dtype=float))

    def _park(self, name: str) -> None:
        """Take ``name`` out of the simulation: no contacts, out of the way, held still."""
        self._parked.add(name)
        if name not in self.sim.objects:
            return
        body = self.sim.objects[name]
        for g in range(self.model.ngeom):
            if int(self.model.geom_bodyid[g]) == body:
                self.model.geom_contype[g] = 0
                self.model.geom_conaffinity[g] = 0
        self.model.body_gravcomp[body] = 1.0
        pose = self.sim.object_pose(self.data, name)
        floor = self.state.scene.floor_height
        self.sim.set_object_pose(self.data, name, Pose(
            pose.rotation, np.array([0.0, 0.0, floor - PARK_DEPTH - len(self._parked)])))
        if name in self.sim.object_qpos:
            jnt = int(self.model.body_jntadr[body])
            dof = int(self.model.jnt_dofadr[jnt])
            self.data.qvel[dof:dof + 6] = 0.0
        mujoco.mj_forward(self.model, self.data)

    def _measure(self) -> None:
        """The robot's configuration and the free objects' poses, from the simulation."""
        state, sim, data = self.state, self.sim, self.data
        state.q[sim.q_indices] = np.clip(data.qpos[sim.qpos_addresses], self._lower,
                                         self._upper)
        for name in sim.object_qpos:
            if name not in state.removed:
                state.object_poses[name] = sim.object_pose(data, name)

    def _hand_geom_mask(self, side: str) -> np.ndarray:
        """Per geom, whether it is the hand's: on the body of its grasp frame or on a body
        that a finger joint of the hand moves (and the bodies beyond).
        """
        model, sim = self.model, self.sim
        roots = {int(model.site_bodyid[sim.sites[f"hand.{side}"]])}
        for i in self.body.group_indices(self.body.hands[side].fingers):
            j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, self.body.coordinates[int(i)])
            if j >= 0:
                roots.add(int(model.jnt_bodyid[j]))
        inside = np.zeros(model.nbody, dtype=bool)
        for b in range(model.nbody):  # parents come before children
            inside[b] = b in roots or (b > 0 and bool(inside[int(model.body_parentid[b])]))
        return np.array([bool(inside[int(model.geom_bodyid[g])]) for g in range(model.ngeom)])

    def _touches(self) -> dict[str, dict[str, list[_Touch]]]:
        """By hand side, by object: the links of the hand that touch it and how they push."""
        out: dict[str, dict[str, list[_Touch]]] = {side: {} for side in self._hand_geoms}
        data = self.data
        for k in range(int(data.ncon)):
            c = data.contact[k]
            if float(c.dist) > CONTACT_DISTANCE:
                continue
            g1, g2 = int(c.geom1), int(c.geom2)
            normal = np.array(c.frame[:3], dtype=float)  # from geom1 to geom2
            for hand_geom, obj_geom, push in ((g1, g2, normal), (g2, g1, -normal)):
                obj = self._geom_object[obj_geom]
                link = self._geom_link[hand_geom]
                if obj is None or link is None:
                    continue
                for side, mask in self._hand_geoms.items():
                    if mask[hand_geom]:
                        out[side].setdefault(obj, []).append(_Touch(link, push))
        return out

    def _judge(self, command: Command, dt: float,
               touches: dict[str, dict[str, list[_Touch]]]) -> CommandStatus:
        """A running command's status after this tick."""
        idx, trajectory = command.parts[command.index]
        grasp = command.grasp
        if grasp is not None:
            return self._judge_grasp(command, grasp, idx, trajectory, dt, touches)
        if command.local < trajectory.duration - 1e-9:
            return RUNNING
        error = np.abs(self.state.q[idx] - trajectory.positions[-1])
        if float(error.max(initial=0.0)) <= TRACK_BOUND:
            command.index += 1
            command.local = 0.0
            self.lead[idx] = 0.0
            return DONE if command.index >= len(command.parts) else RUNNING
        late = command.local - trajectory.duration
        if late > SETTLE_TIME:
            worst = int(np.argmax(error))
            self.target[idx] = self.state.q[idx]  # a failed motion holds where it is
            self.lead[idx] = 0.0
            return CommandStatus(
                CommandState.FAILED, FailureKind.TIMEOUT,
                f"'{trajectory.joints[worst]}' is {float(error[worst]):.3f} from the end of "
                f"the '{trajectory.group}' trajectory {SETTLE_TIME:g} s after it ended (the "
                f"bound is {TRACK_BOUND:g})")
        return RUNNING

    def _judge_grasp(self, command: Command, grasp: _Grasp, idx: np.ndarray,
                     trajectory: TimedTrajectory, dt: float,
                     touches: dict[str, dict[str, list[_Touch]]]) -> CommandStatus:
        state = self.state
        if grasp.object in state.removed:
            return CommandStatus(CommandState.FAILED, FailureKind.LOST_OBJECT,
                                 f"{grasp.object} was taken away while the {grasp.side} "
                                 "hand closed on it")
        on_object = touches[grasp.side].get(grasp.object, [])
        for touch in on_object:
            if touch.link not in grasp.touched:
                grasp.touched.append(touch.link)
        moved = float(np.linalg.norm(
            np.asarray(state.object_poses[grasp.object].translation) - grasp.where))
        if moved > LOST_DISTANCE and not on_object:
            return CommandStatus(CommandState.FAILED, FailureKind.LOST_OBJECT,
                                 f"{grasp.object} moved {moved * 100:.1f} cm away while the "
                                 f"{grasp.side} hand closed on it{_touched(grasp)}")
        if command.local < trajectory.duration - 1e-9:
            return RUNNING
        speed = float(np.abs(self.sim.velocity(self.data)[idx]).max(initial=0.0))
        grasp.stalled = grasp.stalled + dt if speed < STALL_SPEED else 0.0
        if grasp.stalled < STALL_TIME and command.local < trajectory.duration + CLOSE_TIME:
            return RUNNING
        problem = not_held(grasp.side, grasp.object, on_object)
        if problem:
            return CommandStatus(CommandState.FAILED, FailureKind.NO_GRASP,
                                 problem + _touched(grasp, on_object))
        state.attachments[grasp.side] = Attachment(
            grasp.object, grasp.side, self._hand_object(grasp.side, grasp.object),
            tuple(dict.fromkeys(t.link for t in on_object)))
        self._unheld[grasp.side] = 0.0
        command.index += 1
        return DONE

    def _hand_object(self, side: str, name: str) -> Pose:
        """``T_hand_object`` as the simulation has it now."""
        site = self.sim.sites[f"hand.{side}"]
        T_world_hand = Pose(np.array(self.data.site_xmat[site]).reshape(3, 3),
                            np.array(self.data.site_xpos[site]))
        return T_world_hand.inverse() @ self.sim.object_pose(self.data, name)

    def _hold(self, dt: float, touches: dict[str, dict[str, list[_Touch]]]) -> None:
        """Measure what each hand holds: a held object's pose in the hand, or it is dropped."""
        state = self.state
        for side, att in list(state.attachments.items()):
            name = att.object
            if name in state.removed or name not in self.sim.object_qpos:
                continue  # taken away (the world state says so) or moved by its script
            on_object = touches.get(side, {}).get(name, [])
            if not_held(side, name, on_object):
                self._unheld[side] = self._unheld.get(side, 0.0) + dt
                if self._unheld[side] > DROP_TIME:
                    del state.attachments[side]
                    del self._unheld[side]
                    continue
            else:
                self._unheld[side] = 0.0
            state.attachments[side] = Attachment(
                name, side, self._hand_object(side, name),
                tuple(dict.fromkeys(t.link for t in on_object)) or att.contacts)


def not_held(side: str, name: str, touches: Sequence[_Touch]) -> str:
    """Why the hand of ``side`` does not hold ``name`` with ``touches`` (empty when it
    does): it holds it when two links push it from opposing sides, more than
    :data:`OPPOSITION_ANGLE` apart.
    """
    links = list(dict.fromkeys(t.link for t in touches))
    if not links:
        return f"no link of the {side} hand touches {name}: it is not held"
    if len(links) == 1:
        return f"only {links[0]} touches {name}: it is not held"
    best = 0.0
    for i, a in enumerate(touches):
        for b in touches[i + 1:]:
            if a.link != b.link:
                best = max(best, math.acos(float(np.clip(a.push @ b.push, -1.0, 1.0))))
    if best > OPPOSITION_ANGLE:
        return ""
    return (f"{', '.join(links)} touch {name} on one side (their pushes span "
            f"{math.degrees(best):.0f} degrees, not more than "
            f"{math.degrees(OPPOSITION_ANGLE):.0f}): it is not held")


def _touched(grasp: _Grasp, now: Sequence[_Touch] = ()) -> str:
    """What touched the object while the hand closed, when more than touches it now."""
    if set(grasp.touched) <= {t.link for t in now}:
        return ""
    return f" ({', '.join(grasp.touched)} touched it as the fingers closed)"


