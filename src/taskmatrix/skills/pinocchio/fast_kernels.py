"""Compiled kernels of the fast (sphere) collision check, and of the finger closing's
broad phase (:func:`near_bodies`): plain loops, compiled by numba.

:meth:`~taskmatrix.skills.pinocchio.collision.PinocchioChecker.in_collision_batch` hands
:func:`fast_check` a batch's kinematics (every slot's world rotation and translation) and
the checker's arrays; the kernel answers, per configuration, whether any pair *may* touch.
It is the numpy descent it replaced, configuration by configuration, with an early exit:

1. the moving parts' world poses (the robot's and the held objects' primitives), from their
   slot's placement; the others' are the checker's ``_part_R9`` / ``_part_T3`` rows (R^T
   rows and translation), read as they are at the call;
2. pairs of boxes: the separating-axis test on 15 axes, half extents grown by the margin;
3. body pairs (:attr:`pair_a`, :attr:`pair_b`): the root balls' distance against the
   pair's threshold (the sum of the root radii and the margin, squared); a pair with a
   joint-space table (:class:`~taskmatrix.skills.pinocchio.collision.PairTable`) that
   certifies the configuration's cell free stops there; otherwise a depth-first descent of
   the two bounding-ball trees: the larger ball that has children is split (the first of the
   two on a tie, and a node is the first once it was split into), a child is kept when its
   ball meets the other's grown by the margin; two leaves that meet are a collision;
4. bodies against parts: the root ball against the part's bounding ball, then the signed
   distance from the ball centres to the part (exact for a box, a cylinder, a capsule or a
   sphere) against the radius grown by the margin, down the tree to a leaf.

Every test is the numpy one's, in double precision (the numpy descent ran in single
precision; the margin covers either's rounding), so the verdicts are the same up to
rounding at the margin's edge. The traversal is depth first rather than breadth first: it
reaches the same pairs of leaves, and stops at the first that meets.

A descent's stack is sized once a checker (``stack_size``): depth first, it never holds
more than the two trees' depths times the children a node has, and one; nothing is
allocated inside a descent and no array is returned (either costs more than the descent).
:func:`chain_kinematics` places the slots (the joints that move) for a batch.

Compiled with ``cache=True``: the first process compiles (about 4 s of processor time) and
writes the machine code beside this file (``__pycache__``, or ``NUMBA_CACHE_DIR``); later
processes load it (about 10 ms; importing numba itself takes about 0.3 s). The argument
types do not change from one checker to another (C-contiguous arrays of the dtypes the
checker builds), so one compilation serves them all. ``python -m
taskmatrix.skills.pinocchio.warm`` (run by ``make test`` before the tests) compiles them.
The part kinds are :mod:`.collision`'s (``BOX``, ``CYLINDER``, ``CAPSULE``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

BOX, CYLINDER, CAPSULE = 0, 1, 2
BIG = 1e9


@njit(cache=True, nogil=True)
def chain_kinematics(qs: np.ndarray, slot_parent: np.ndarray, slot_first: np.ndarray,
                     elem_R: np.ndarray, elem_t: np.ndarray, elem_revolute: np.ndarray,
                     elem_RK: np.ndarray, elem_Raa: np.ndarray, elem_Ra: np.ndarray,
                     elem_q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World rotations (B, S, 3, 3) and translations (B, S, 3) of the slots, for qs (B, nq).

    Slot 0 is the world; slot ``s`` >= 1 is its parent slot's placement (``slot_parent``)
    times its elementary motions ``slot_first[s - 1]`` to ``slot_first[s] - 1``, each a
    fixed placement (``elem_R``, ``elem_t``) times a rotation about, or a translation along,
    its axis by ``q[elem_q]``: R (c I + s K + (1 - c) a a^T) = c (R - R a a^T) + s R K + R a a^T
    (``elem_RK`` = R K, ``elem_Raa`` = R a a^T) for a revolute one, t + x R a (``elem_Ra``)
    for a prismatic one.
    """
    B = qs.shape[0]
    S = slot_parent.shape[0] + 1
    R = np.empty((B, S, 3, 3))
    t = np.empty((B, S, 3))
    N = np.empty((3, 3))
    n = np.empty(3)
    P = np.empty((3, 3))
    p = np.empty(3)
    for b in range(B):
        for i in range(3):
            for j in range(3):
                R[b, 0, i, j] = 1.0 if i == j else 0.0
            t[b, 0, i] = 0.0
        for s in range(1, S):
            ps = slot_parent[s - 1]
            for i in range(3):
                for j in range(3):
                    P[i, j] = R[b, ps, i, j]
                p[i] = t[b, ps, i]
            for e in range(slot_first[s - 1], slot_first[s]):
                x = qs[b, elem_q[e]]
                if elem_revolute[e]:
                    c, sn = math.cos(x), math.sin(x)
                    for i in range(3):
                        for j in range(3):
                            N[i, j] = (c * (elem_R[e, i, j] - elem_Raa[e, i, j])
                                       + sn * elem_RK[e, i, j] + elem_Raa[e, i, j])
                        n[i] = elem_t[e, i]
                else:
                    for i in range(3):
                        for j in range(3):
                            N[i, j] = elem_R[e, i, j]
                        n[i] = elem_t[e, i] + x * elem_Ra[e, i]
                # (P, p) <- (P N, P n + p)
                for i in range(3):
                    r0, r1, r2 = P[i, 0], P[i, 1], P[i, 2]
                    p[i] = r0 * n[0] + r1 * n[1] + r2 * n[2] + p[i]
                    for j in range(3):
                        R[b, s, i, j] = r0 * N[0, j] + r1 * N[1, j] + r2 * N[2, j]
                for i in range(3):
                    for j in range(3):
                        P[i, j] = R[b, s, i, j]
            for i in range(3):
                t[b, s, i] = p[i]
    return R, t


@njit(cache=True, nogil=True)
def _world(R: np.ndarray, t: np.ndarray, b: int, s: int, node_c: np.ndarray, n: int
           ) -> tuple[float, float, float]:
    """R[b, s] @ node_c[n] + t[b, s]."""
    x, y, z = node_c[n, 0], node_c[n, 1], node_c[n, 2]
    return (R[b, s, 0, 0] * x + R[b, s, 0, 1] * y + R[b, s, 0, 2] * z + t[b, s, 0],
            R[b, s, 1, 0] * x + R[b, s, 1, 1] * y + R[b, s, 1, 2] * z + t[b, s, 1],
            R[b, s, 2, 0] * x + R[b, s, 2, 1] * y + R[b, s, 2, 2] * z + t[b, s, 2])


@njit(cache=True, nogil=True)
def _part_distance(x: float, y: float, z: float, kind: int, Rt: np.ndarray, T: np.ndarray,
                   params: np.ndarray, rounding: float) -> float:
    """Signed distance from (x, y, z) to a part: a box, a cylinder or a capsule along z.

    ``Rt`` (9,) holds the rows of R^T (the part's axes), ``T`` (3,) its centre.
    """
    dx, dy, dz = x - T[0], y - T[1], z - T[2]
    px = Rt[0] * dx + Rt[1] * dy + Rt[2] * dz
    py = Rt[3] * dx + Rt[4] * dy + Rt[5] * dz
    pz = abs(Rt[6] * dx + Rt[7] * dy + Rt[8] * dz)
    if kind == BOX:
        q0 = abs(px) - params[0]
        q1 = abs(py) - params[1]
        q2 = pz - params[2]
    else:
        q0 = math.sqrt(px * px + py * py) - params[0]
        q1 = pz - params[1]
        q2 = -BIG
    o0, o1, o2 = max(q0, 0.0), max(q1, 0.0), max(q2, 0.0)
    inside = min(max(max(q0, q1), q2), 0.0)
    return math.sqrt(o0 * o0 + o1 * o1 + o2 * o2) + inside - rounding


@njit(cache=True, nogil=True)
def _boxes_overlap(Ra: np.ndarray, ta: np.ndarray, ha0: float, ha1: float, ha2: float,
                   Rb: np.ndarray, tb: np.ndarray, hb0: float, hb1: float, hb2: float
                   ) -> bool:
    """The separating-axis test of two boxes (rows of R^T (9,), centre (3,), half extents).

    The numpy ``boxes_overlap``'s arithmetic, with its 1e-9 allowance.
    """
    ha = (ha0, ha1, ha2)
    hb = (hb0, hb1, hb2)
    Rm = np.empty((3, 3))
    Ab = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            v = (Ra[3 * i] * Rb[3 * j] + Ra[3 * i + 1] * Rb[3 * j + 1]
                 + Ra[3 * i + 2] * Rb[3 * j + 2])
            Rm[i, j] = v
            Ab[i, j] = abs(v) + 1e-9
    d0, d1, d2 = tb[0] - ta[0], tb[1] - ta[1], tb[2] - ta[2]
    T = np.empty(3)
    for i in range(3):
        T[i] = Ra[3 * i] * d0 + Ra[3 * i + 1] * d1 + Ra[3 * i + 2] * d2
    for i in range(3):
        if abs(T[i]) > ha[i] + hb[0] * Ab[i, 0] + hb[1] * Ab[i, 1] + hb[2] * Ab[i, 2]:
            return False
    for j in range(3):
        lhs = abs(T[0] * Rm[0, j] + T[1] * Rm[1, j] + T[2] * Rm[2, j])
        if lhs > ha[0] * Ab[0, j] + ha[1] * Ab[1, j] + ha[2] * Ab[2, j] + hb[j]:
            return False
    for i in range(3):
        i1, i2 = (i + 1) % 3, (i + 2) % 3
        for j in range(3):
            j1, j2 = (j + 1) % 3, (j + 2) % 3
            lhs = abs(T[i2] * Rm[i1, j] - T[i1] * Rm[i2, j])
            rhs = (ha[i1] * Ab[i2, j] + ha[i2] * Ab[i1, j] + hb[j1] * Ab[i, j2]
                   + hb[j2] * Ab[i, j1])
            if lhs > rhs:
                return False
    return True


@njit(cache=True, nogil=True)
def _table_free(q: np.ndarray, b: int, k: int, tab_q: np.ndarray, tab_lo: np.ndarray,
                tab_hi: np.ndarray, tab_n: np.ndarray, tab_off: np.ndarray,
                tab_free: np.ndarray) -> bool:
    """Whether table ``k`` certifies configuration ``q[b]`` free (``PairTable.lookup``)."""
    flat = 0
    for i in range(2):
        qi = tab_q[k, i]
        if qi < 0:
            break
        v, lo, hi, n = q[b, qi], tab_lo[k, i], tab_hi[k, i], tab_n[k, i]
        if not (lo <= v <= hi):
            return False
        cell = int(math.floor((v - lo) / (hi - lo) * n))
        cell = min(max(cell, 0), n - 1)
        flat = flat * n + cell
    return tab_free[tab_off[k] + flat]


@njit(cache=True, nogil=True)
def _pair_meets(R: np.ndarray, t: np.ndarray, b: int, root1: int, root2: int,
                c1: np.ndarray, c2: np.ndarray, node_c: np.ndarray, node_r: np.ndarray,
                node_children: np.ndarray, node_leaf: np.ndarray, node_slot: np.ndarray,
                margin: float, stack_n: np.ndarray, stack_c: np.ndarray) -> bool:
    """Descend two trees from their roots (world centres ``c1``, ``c2``): whether two leaves
    meet. The stacks hold (depth of one tree + depth of the other) x children + 1 entries.
    """
    K = node_children.shape[1]
    stack_n[0, 0], stack_n[0, 1] = root1, root2
    for i in range(3):
        stack_c[0, i] = c1[i]
        stack_c[0, 3 + i] = c2[i]
    top = 1
    while top:
        top -= 1
        n1, n2 = stack_n[top, 0], stack_n[top, 1]
        l1, l2 = node_leaf[n1], node_leaf[n2]
        if l1 and l2:
            return True
        if (not l1) and (l2 or node_r[n1] >= node_r[n2]):
            split, other, o = n1, n2, 3  # the other's centre is at columns 3..5
        else:
            split, other, o = n2, n1, 0
        ox, oy, oz = stack_c[top, o], stack_c[top, o + 1], stack_c[top, o + 2]
        ro = node_r[other] + margin
        s = node_slot[split]
        for k in range(K):
            ch = node_children[split, k]
            if ch < 0:
                continue
            wx, wy, wz = _world(R, t, b, s, node_c, ch)
            dx, dy, dz = wx - ox, wy - oy, wz - oz
            rr = node_r[ch] + ro
            if dx * dx + dy * dy + dz * dz <= rr * rr:
                stack_n[top, 0], stack_n[top, 1] = ch, other
                stack_c[top, 0], stack_c[top, 1], stack_c[top, 2] = wx, wy, wz
                stack_c[top, 3], stack_c[top, 4], stack_c[top, 5] = ox, oy, oz
                top += 1
    return False


@njit(cache=True, nogil=True)
def _part_meets(R: np.ndarray, t: np.ndarray, b: int, root: int, kind: int, Rt: np.ndarray,
                T: np.ndarray, params: np.ndarray, rounding: float,
                node_c: np.ndarray, node_r: np.ndarray, node_children: np.ndarray,
                node_leaf: np.ndarray, node_slot: np.ndarray, margin: float,
                stack_n: np.ndarray) -> bool:
    """Descend a tree from its root (whose ball meets the part) against a part: whether a
    leaf meets it. The stack holds the tree's depth x children + 1 entries.
    """
    K = node_children.shape[1]
    stack_n[0, 0] = root
    top = 1
    while top:
        top -= 1
        n = stack_n[top, 0]
        if node_leaf[n]:
            return True
        s = node_slot[n]
        for k in range(K):
            ch = node_children[n, k]
            if ch < 0:
                continue
            wx, wy, wz = _world(R, t, b, s, node_c, ch)
            d = _part_distance(wx, wy, wz, kind, Rt, T, params, rounding)
            if d <= node_r[ch] + margin:
                stack_n[top, 0] = ch
                top += 1
    return False


BALL_BODY, SEGMENT_BODY, BOX_BODY = 0, 1, 2
"""Kinds of a row of :func:`near_bodies`' bodies (:class:`.grasping._BodySet`)."""


@njit(cache=True, nogil=True)
def near_bodies(point: np.ndarray, radius: float, bodies: np.ndarray, hits: np.ndarray
                ) -> int:
    """The bodies a ball (``point`` (3,), ``radius``) may meet: their row indices written
    into ``hits``, and how many.

    A row of ``bodies`` is ``kind, centre (3), radius, axis (3), half length, the box's axes
    (three columns of its rotation, 9), its half size (3)``; the gap is
    :meth:`.grasping._Body.gap`'s, in the same operations in the same order (so the same
    doubles): to a box itself, to a segment's capsule, to a ball. A body is kept when the
    gap is not positive.
    """
    n = 0
    px, py, pz = point[0], point[1], point[2]
    for b in range(bodies.shape[0]):
        dx, dy, dz = px - bodies[b, 1], py - bodies[b, 2], pz - bodies[b, 3]
        kind = bodies[b, 0]
        if kind == BOX_BODY:
            out = 0.0
            for a in range(3):
                excess = abs(dx * bodies[b, 9 + 3 * a] + dy * bodies[b, 10 + 3 * a]
                             + dz * bodies[b, 11 + 3 * a]) - bodies[b, 18 + a]
                if excess > 0.0:
                    out += excess * excess
            gap = math.sqrt(out) - radius
        else:
            if kind == SEGMENT_BODY:
                ux, uy, uz, half = bodies[b, 5], bodies[b, 6], bodies[b, 7], bodies[b, 8]
                along = max(-half, min(half, dx * ux + dy * uy + dz * uz))
                dx, dy, dz = dx - along * ux, dy - along * uy, dz - along * uz
            gap = math.sqrt(dx * dx + dy * dy + dz * dz) - radius - bodies[b, 4]
        if gap <= 0.0:
            hits[n] = b
            n += 1
    return n


@njit(cache=True, nogil=True)
def enclosing_ball(centers: np.ndarray, radii: np.ndarray, iterations: int
                   ) -> tuple[np.ndarray, float]:
    """:func:`~taskmatrix.skills.pinocchio.spheres.enclosing_ball`, compiled: the same
    arithmetic in the same order, so the same ball to the bit (a tree's every inner node is
    one, and the trees are cached and compared bit for bit).
    """
    n = centers.shape[0]
    c = np.empty(3)
    for i in range(3):
        lo, hi = np.inf, -np.inf
        for k in range(n):
            lo = min(lo, centers[k, i] - radii[k])
            hi = max(hi, centers[k, i] + radii[k])
        c[i] = (lo + hi) / 2.0
    dist = np.empty(n)

    def reach(c: np.ndarray) -> tuple[float, int]:
        best, far = -np.inf, 0
        for k in range(n):
            dx, dy, dz = centers[k, 0] - c[0], centers[k, 1] - c[1], centers[k, 2] - c[2]
            dist[k] = math.sqrt(dx * dx + dy * dy + dz * dz)
            if dist[k] + radii[k] > best:
                best, far = dist[k] + radii[k], k
        return best, far

    best_c = c.copy()
    best_r, far = reach(c)
    if n > 1:
        for k in range(1, iterations + 1):
            if dist[far] < 1e-12:
                break
            scale = dist[far] + radii[far]
            for i in range(3):  # each coordinate from its own old value: in place
                outer = c[i] + (centers[far, i] - c[i]) * scale / dist[far]
                c[i] = c[i] + (outer - c[i]) / (k + 1)
            r, far = reach(c)
            if r < best_r:
                best_c, best_r = c.copy(), r
    return best_c, best_r


@njit(cache=True, nogil=True)
def fast_check(R: np.ndarray, t: np.ndarray, q: np.ndarray,
               node_c: np.ndarray, node_r: np.ndarray, node_children: np.ndarray,
               node_leaf: np.ndarray, node_slot: np.ndarray, body_root: np.ndarray,
               pair_a: np.ndarray, pair_b: np.ndarray, pair_thresh: np.ndarray,
               pair_tid: np.ndarray, tab_q: np.ndarray, tab_lo: np.ndarray,
               tab_hi: np.ndarray, tab_n: np.ndarray, tab_off: np.ndarray,
               tab_free: np.ndarray, scene_body: np.ndarray, scene_part: np.ndarray,
               scene_thresh: np.ndarray, part_kind: np.ndarray, part_params: np.ndarray,
               part_rounding: np.ndarray, part_slot: np.ndarray, part_R: np.ndarray,
               part_t: np.ndarray, part_R9: np.ndarray, part_T3: np.ndarray,
               bb_a: np.ndarray, bb_b: np.ndarray, margin: float, stack_size: int,
               hit: np.ndarray) -> None:
    """The fast check of a batch: ``hit[b]`` set where configuration ``b`` may collide.

    ``R`` (B, S, 3, 3) and ``t`` (B, S, 3) place every kinematic slot; ``q`` (B, nq) are the
    configurations (for the tables); ``stack_size`` bounds a descent's stack (the sum of two
    trees' depths times the children a node has, and one). The other arguments are the
    checker's arrays (see
    :meth:`~taskmatrix.skills.pinocchio.collision.PinocchioChecker.in_collision_batch`).
    """
    B = R.shape[0]
    P = part_kind.shape[0]
    Rt = np.empty((P, 9))
    T = np.empty((P, 3))
    for p in range(P):  # the fixed parts' poses: as the checker holds them
        for i in range(9):
            Rt[p, i] = part_R9[p, i]
        for i in range(3):
            T[p, i] = part_T3[p, i]
    stack_n = np.empty((stack_size, 2), dtype=np.int64)
    stack_c = np.empty((stack_size, 6))
    nb = body_root.shape[0]
    X = np.empty((nb, 3))
    for b in range(B):
        if hit[b]:
            continue
        # the moving parts' poses: R^T rows of R_slot @ R_part, and R_slot @ t_part + t_slot
        for p in range(P):
            s = part_slot[p]
            if s == 0:
                continue
            for i in range(3):
                for j in range(3):
                    Rt[p, 3 * j + i] = (R[b, s, i, 0] * part_R[p, 0, j]
                                        + R[b, s, i, 1] * part_R[p, 1, j]
                                        + R[b, s, i, 2] * part_R[p, 2, j])
                T[p, i] = (R[b, s, i, 0] * part_t[p, 0] + R[b, s, i, 1] * part_t[p, 1]
                           + R[b, s, i, 2] * part_t[p, 2] + t[b, s, i])
        found = False
        for m in range(bb_a.shape[0]):
            pa, pb = bb_a[m], bb_b[m]
            if _boxes_overlap(Rt[pa], T[pa], part_params[pa, 0] + margin,
                              part_params[pa, 1] + margin, part_params[pa, 2] + margin,
                              Rt[pb], T[pb], part_params[pb, 0] + margin,
                              part_params[pb, 1] + margin, part_params[pb, 2] + margin):
                found = True
                break
        if found:
            hit[b] = True
            continue
        # every body's root ball, in the world
        for i in range(nb):
            root = body_root[i]
            X[i, 0], X[i, 1], X[i, 2] = _world(R, t, b, node_slot[root], node_c, root)
        for m in range(pair_a.shape[0]):
            a, c = pair_a[m], pair_b[m]
            dx, dy, dz = X[a, 0] - X[c, 0], X[a, 1] - X[c, 1], X[a, 2] - X[c, 2]
            if dx * dx + dy * dy + dz * dz > pair_thresh[m] + 1e-9:
                continue
            k = pair_tid[m]
            if k >= 0 and _table_free(q, b, k, tab_q, tab_lo, tab_hi, tab_n, tab_off,
                                      tab_free):
                continue
            found = _pair_meets(R, t, b, body_root[a], body_root[c], X[a], X[c], node_c,
                                node_r, node_children, node_leaf, node_slot, margin, stack_n,
                                stack_c)
            if found:
                break
        if found:
            hit[b] = True
            continue
        for m in range(scene_body.shape[0]):
            i, p = scene_body[m], scene_part[m]
            dx, dy, dz = X[i, 0] - T[p, 0], X[i, 1] - T[p, 1], X[i, 2] - T[p, 2]
            if dx * dx + dy * dy + dz * dz > scene_thresh[m]:
                continue
            root = body_root[i]
            kind, rounding = part_kind[p], part_rounding[p]
            d = _part_distance(X[i, 0], X[i, 1], X[i, 2], kind, Rt[p], T[p], part_params[p],
                               rounding)
            if d > node_r[root] + margin:
                continue
            found = _part_meets(R, t, b, root, kind, Rt[p], T[p], part_params[p], rounding,
                                node_c, node_r, node_children, node_leaf, node_slot, margin,
                                stack_n)
            if found:
                break
        if found:
            hit[b] = True
