"""The naive exact collision check, written apart from the collision skill.

Robot self pairs as the robot's collision model has them, plus every robot geometry against
every scene part (no pruning), built here from the scene with coal primitives; Pinocchio's
``computeCollisions`` over the whole model decides. It is the baseline of the planning
benchmark and, in the tests, the independent check of what the collision skill returns.
"""

import coal
import numpy as np
import pinocchio as pin

from taskmatrix.world.shapes import Box, Capsule, Cylinder, Sphere


def _coal_shape(shape):
    if isinstance(shape, Box):
        return coal.Box(*np.asarray(shape.size, dtype=float))
    if isinstance(shape, Sphere):
        return coal.Sphere(float(shape.radius))
    if isinstance(shape, Cylinder):
        return coal.Cylinder(float(shape.radius), float(shape.length))
    if isinstance(shape, Capsule):
        return coal.Capsule(float(shape.radius), float(shape.length))
    lo, hi = shape.local_aabb()  # a mesh: its bounding box (conservative)
    return coal.Box(*(np.asarray(hi) - np.asarray(lo)))


class IndependentCheck:
    """Exact robot-vs-itself-and-scene check for one robot in one state (no held objects)."""

    def __init__(self, robot, state, ignore=()):
        self.robot = robot
        model = robot.model
        gm = robot.collision_model.copy()
        n_robot = len(gm.geometryObjects)
        self_pairs = [(p.first, p.second) for p in robot.collision_model.collisionPairs]
        scene_ids = []
        for name, obj in state.scene.objects.items():
            if name in ignore or name in state.removed:
                continue
            T = state.object_poses[name]
            for part in obj.parts:
                Tp = T @ part.T_object_part
                if not isinstance(part.shape, Box | Sphere | Cylinder | Capsule):
                    lo, hi = part.shape.local_aabb()
                    from taskmatrix.world.pose import Pose

                    Tp = Tp @ Pose(np.eye(3), (np.asarray(lo) + np.asarray(hi)) / 2)
                go = pin.GeometryObject(f"{name}/{part.name}", 0, 0,
                                        pin.SE3(Tp.rotation, Tp.translation),
                                        _coal_shape(part.shape))
                scene_ids.append(gm.addGeometryObject(go))
        gm.removeAllCollisionPairs()
        for a, b in self_pairs:
            gm.addCollisionPair(pin.CollisionPair(a, b))
        for i in range(n_robot):
            for j in scene_ids:
                gm.addCollisionPair(pin.CollisionPair(i, j))
        self.gm = gm
        self.gd = pin.GeometryData(gm)
        self.data = model.createData()
        self._split: dict = {}  # per group: path_hits's pairs that can change, and the rest

    def hit(self, q) -> bool:
        return bool(pin.computeCollisions(self.robot.model, self.data, self.gm, self.gd,
                                          np.asarray(q, dtype=float), True))

    def path_hits(self, q_base, group, waypoints, step=0.01, broad_phase=False) -> int:
        """Configurations in collision along a path, sampled at max-norm ``step``.

        Only ``group``'s joints move along the path, so a pair whose two geometries hang on
        the same side of every one of them (two finger links while the arm moves; a foot and
        the floor) keeps its relative pose: it is checked once, at the path's first
        configuration, and if it collides there every configuration counts as a hit. The
        pairs that can change are checked at every sample, exactly, as :meth:`hit` does;
        with ``broad_phase`` behind coal's dynamic AABB tree (the same answers: it only skips
        pairs whose bounding boxes are apart; five times faster on TALOS's 949 pairs).
        """
        varying, constant = self._pairs_of(group)
        if broad_phase:
            key = ("broad", tuple(int(i) for i in group.q_indices))
            if key not in self._split:
                manager = pin.BroadPhaseManager_DynamicAABBTreeCollisionManager(
                    self.robot.model, varying[0], varying[1])
                self._split[key] = (manager, self.robot.model.createData())
            manager, manager_data = self._split[key]
        q = np.array(q_base, dtype=float)
        q[group.q_indices] = waypoints[0]
        fixed_hit = bool(pin.computeCollisions(self.robot.model, constant[2], constant[0],
                                               constant[1], q, True))
        hits = 0
        for a, b in zip(waypoints[:-1], waypoints[1:], strict=True):
            n = max(1, int(np.ceil(np.max(np.abs(b - a)) / step)))
            for s in np.linspace(0.0, 1.0, n + 1):
                q[group.q_indices] = a + s * (b - a)
                if fixed_hit:
                    hits += 1
                elif broad_phase:
                    hits += bool(pin.computeCollisions(self.robot.model, manager_data, manager,
                                                       q, True))
                else:
                    hits += bool(pin.computeCollisions(
                        self.robot.model, varying[2], varying[0], varying[1], q, True))
        return hits

    def _pairs_of(self, group):
        """The pairs ``group``'s joints can move relative to each other, and the others,
        each as (geometry model, geometry data, model data); made once per group."""
        key = tuple(int(i) for i in group.q_indices)
        cache = self._split
        if key not in cache:
            model = self.robot.model
            moving = set(key)
            ancestors = [frozenset()] * model.njoints  # the moving joints above each joint
            for j in range(1, model.njoints):
                idx, nq = model.idx_qs[j], model.nqs[j]
                own = frozenset([j]) if moving & set(range(idx, idx + nq)) else frozenset()
                ancestors[j] = ancestors[model.parents[j]] | own
            split = {True: [], False: []}
            objects = self.gm.geometryObjects
            for p in self.gm.collisionPairs:
                ja, jb = objects[p.first].parentJoint, objects[p.second].parentJoint
                split[bool(ancestors[ja] ^ ancestors[jb])].append(p)
            built = []
            for changes in (True, False):
                gm = self.gm.copy()
                gm.removeAllCollisionPairs()
                for p in split[changes]:
                    gm.addCollisionPair(pin.CollisionPair(p.first, p.second))
                built.append((gm, pin.GeometryData(gm), model.createData()))
            cache[key] = tuple(built)
        return cache[key]
