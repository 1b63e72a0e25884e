"""The fast check's numpy descent, as it ran before the compiled kernels: the tests' reference.

:class:`NumpyFastCheck` wraps a :class:`~taskmatrix.skills.pinocchio.collision.PinocchioChecker`
and answers :meth:`in_collision_batch` by the breadth-first numpy descent that the checker
used for batches of more than two configurations (box pairs, body pairs with their
joint-space tables, bodies against parts; single precision), copied from it unchanged but
for reading the checker's arrays and taking its kinematics. ``tests/test_collision.py``
compares the compiled kernels' verdicts with it. Not used by the library.
"""

from __future__ import annotations

import numpy as np

from taskmatrix.skills.pinocchio.collision import MARGIN, PinocchioChecker, boxes_overlap

_BOX = 0
_BIG = 1e9


class NumpyFastCheck:
    """The numpy fast check of one checker's world (its arrays, read at construction)."""

    def __init__(self, checker: PinocchioChecker) -> None:
        self.c = checker
        f32 = np.float32
        ch = checker.node_children
        kid_ok = ch >= 0
        self.node_kc = np.ascontiguousarray(np.where(
            kid_ok[..., None], checker.node_c[ch], 0.0).transpose(2, 0, 1), dtype=f32)
        self.node_kr = np.where(kid_ok, checker.node_r[ch], -1e4).astype(f32)
        self.node_r32 = checker.node_r.astype(f32)
        self.root_c = np.ascontiguousarray(checker.node_c[checker.body_root].T)
        self.part_box = checker.part_kind == _BOX
        self.part_params = checker.part_params.astype(f32)
        self.part_rounding = checker.part_rounding.astype(f32)
        self.moving_parts = np.flatnonzero(checker.part_slot > 0)

    def in_collision_batch(self, qs: np.ndarray) -> np.ndarray:
        c = self.c
        q = c.full(np.atleast_2d(np.asarray(qs, dtype=float)))
        B = q.shape[0]
        if c.static_contacts:
            return np.ones(B, dtype=bool)
        R, t = c.kin.compute(q)
        S = c.kin.n_slots
        hit = np.zeros(B, dtype=bool)
        poses = self._part_poses(R, t)
        if len(c._bb_a):
            self._box_box(poses, B, hit)
        R9 = R.reshape(B * S, 9).astype(np.float32)
        T3 = t.reshape(B * S, 3).astype(np.float32)
        X = self._roots(R9, T3, S, B)
        self._self_check(q, X, R9, T3, S, B, hit)
        self._scene_check(X, R9, T3, S, B, poses, hit)
        return hit

    def _box_box(self, poses, B, hit):
        c = self.c
        P = len(c.part_kind)
        a = (np.arange(B)[:, None] * P + c._bb_a[None, :]).ravel()
        b = (np.arange(B)[:, None] * P + c._bb_b[None, :]).ravel()
        At = poses[0][a].reshape(-1, 3, 3).astype(float)
        Bt = poses[0][b].reshape(-1, 3, 3).astype(float)
        ha = self.part_params[np.tile(c._bb_a, B)].astype(float) + MARGIN
        hb = self.part_params[np.tile(c._bb_b, B)].astype(float) + MARGIN
        apart = ~boxes_overlap(At, poses[1][a].astype(float), ha, Bt,
                               poses[1][b].astype(float), hb)
        hit |= (~apart.reshape(B, -1)).any(1)

    def _part_poses(self, R, t):
        c = self.c
        B, P = R.shape[0], len(c.part_kind)
        R9 = np.repeat(c._part_R9[None], B, axis=0)
        T3 = np.repeat(c._part_T3[None], B, axis=0)
        m = self.moving_parts
        if len(m):
            Rs = R[:, c.part_slot[m]]
            Rw = Rs @ c._part_R[m]
            tw = np.einsum("bmij,mj->bmi", Rs, c._part_t[m]) + t[:, c.part_slot[m]]
            R9[:, m] = Rw.transpose(0, 1, 3, 2).reshape(B, len(m), 9)
            T3[:, m] = tw
        return R9.reshape(B * P, 9), T3.reshape(B * P, 3)

    def _roots(self, R9, T3, S, B):
        idx = np.arange(B)[:, None] * S + self.c.body_slot[None, :]
        Rg = R9[idx].astype(float)
        tg = T3[idx].astype(float)
        cx, cy, cz = self.root_c
        return np.stack([Rg[..., 3 * i] * cx + Rg[..., 3 * i + 1] * cy + Rg[..., 3 * i + 2] * cz
                         + tg[..., i] for i in range(3)])

    def _children(self, R9, T3, S, fb, nodes):
        idx = fb * S + self.c.node_slot[nodes]
        Rg = R9[idx]
        tg = T3[idx]
        kx, ky, kz = self.node_kc[:, nodes]
        out = []
        for i in range(3):
            w = kx * Rg[:, 3 * i, None]
            w += ky * Rg[:, 3 * i + 1, None]
            w += kz * Rg[:, 3 * i + 2, None]
            w += tg[:, i, None]
            out.append(w)
        return out[0], out[1], out[2]

    def _self_check(self, q, X, R9, T3, S, B, hit):
        c = self.c
        if not len(c.pair_a):
            return
        pa, pb = c.pair_a, c.pair_b
        d2 = ((X[0][:, pa] - X[0][:, pb]) ** 2 + (X[1][:, pa] - X[1][:, pb]) ** 2
              + (X[2][:, pa] - X[2][:, pb]) ** 2)
        fb, p = np.nonzero(d2 <= c.pair_thresh + 1e-9)
        if c._tables and len(fb):
            tid = c.pair_tid[p]
            tabled = np.flatnonzero(tid >= 0)
            if len(tabled):
                free = np.stack([tb.lookup(q) for tb in c._tables])
                keep = np.ones(len(fb), dtype=bool)
                keep[tabled[free[tid[tabled], fb[tabled]]]] = False
                fb, p = fb[keep], p[keep]
        a, b = pa[p], pb[p]
        c1 = X[:, fb, a].astype(np.float32)
        c2 = X[:, fb, b].astype(np.float32)
        self._descend_self(R9, T3, S, fb, c.body_root[a], c.body_root[b], c1, c2, hit)

    def _descend_self(self, R9, T3, S, fb, n1, n2, c1, c2, hit):
        r, leaf = self.node_r32, self.c.node_leaf
        kr, kids_of = self.node_kr, self.c.node_children
        margin = np.float32(MARGIN)
        while len(fb):
            l1, l2 = leaf[n1], leaf[n2]
            both = l1 & l2
            if both.any():
                hit[fb[both]] = True
                keep = ~hit[fb]
                fb, n1, n2, l1, l2 = fb[keep], n1[keep], n2[keep], l1[keep], l2[keep]
                c1, c2 = c1[:, keep], c2[:, keep]
                if not len(fb):
                    return
            s1 = ~l1 & (l2 | (r[n1] >= r[n2]))
            split = np.where(s1, n1, n2)
            other = np.where(s1, n2, n1)
            co = np.where(s1, c2, c1)
            wx, wy, wz = self._children(R9, T3, S, fb, split)
            dx = wx - co[0][:, None]
            dy = wy - co[1][:, None]
            dz = wz - co[2][:, None]
            rr = kr[split] + (r[other] + margin)[:, None]
            ok = (dx * dx + dy * dy + dz * dz <= rr * rr) & (rr > 0)
            fi, ki = np.nonzero(ok)
            fb = fb[fi]
            n1 = kids_of[split[fi], ki]
            c1 = np.stack([wx[fi, ki], wy[fi, ki], wz[fi, ki]])
            n2 = other[fi]
            c2 = co[:, fi]

    def _part_distance(self, x, y, z, parts, pose, poses):
        Rt = poses[0][pose]
        t = poses[1][pose]
        dx, dy, dz = x - t[:, 0], y - t[:, 1], z - t[:, 2]
        px = Rt[:, 0] * dx + Rt[:, 1] * dy + Rt[:, 2] * dz
        py = Rt[:, 3] * dx + Rt[:, 4] * dy + Rt[:, 5] * dz
        pz = np.abs(Rt[:, 6] * dx + Rt[:, 7] * dy + Rt[:, 8] * dz)
        prm = self.part_params[parts]
        box = self.part_box[parts]
        radial = np.sqrt(px * px + py * py)
        q0 = np.where(box, np.abs(px), radial) - prm[:, 0]
        q1 = np.where(box, np.abs(py), pz) - prm[:, 1]
        q2 = np.where(box, pz - prm[:, 2], -_BIG)
        o0, o1, o2 = np.maximum(q0, 0), np.maximum(q1, 0), np.maximum(q2, 0)
        inside = np.minimum(np.maximum(np.maximum(q0, q1), q2), 0)
        return np.sqrt(o0 * o0 + o1 * o1 + o2 * o2) + inside - self.part_rounding[parts]

    def _scene_check(self, X, R9, T3, S, B, poses, hit):
        c = self.c
        if not len(c.scene_body):
            return
        sb, sp = c.scene_body, c.scene_part
        P = len(c.part_kind)
        r, kr, leaf, kids_of = self.node_r32, self.node_kr, c.node_leaf, c.node_children
        margin = np.float32(MARGIN)
        pc = poses[1].reshape(B, P, 3)[:, sp].astype(float)
        d2 = ((X[0][:, sb] - pc[..., 0]) ** 2 + (X[1][:, sb] - pc[..., 1]) ** 2
              + (X[2][:, sb] - pc[..., 2]) ** 2)
        fb, k = np.nonzero(d2 <= c._part_pair_thresh)
        keep = ~hit[fb]
        fb, k = fb[keep], k[keep]
        parts = sp[k]
        x, y, z = (X[i][fb, sb[k]].astype(np.float32) for i in range(3))
        d = self._part_distance(x, y, z, parts, fb * P + parts, poses)
        sel = np.flatnonzero(d <= r[c.body_root[sb[k]]] + margin)
        fb, parts = fb[sel], parts[sel]
        nodes = c.body_root[sb[k[sel]]]
        while len(fb):
            lf = leaf[nodes]
            if lf.any():
                hit[fb[lf]] = True
                keep = ~hit[fb]
                fb, nodes, parts, lf = fb[keep], nodes[keep], parts[keep], lf[keep]
            inner = ~lf
            fb, nodes, parts = fb[inner], nodes[inner], parts[inner]
            if not len(fb):
                return
            wx, wy, wz = self._children(R9, T3, S, fb, nodes)
            K = wx.shape[1]
            pf = np.repeat(parts, K)
            d = self._part_distance(wx.ravel(), wy.ravel(), wz.ravel(), pf,
                                    np.repeat(fb * P + parts, K), poses)
            rr = kr[nodes].ravel()
            sel = np.flatnonzero((d <= rr + margin) & (rr > 0))
            fi, ki = np.divmod(sel, K)
            fb = fb[fi]
            parts = pf[sel]
            nodes = kids_of[nodes[fi], ki]
