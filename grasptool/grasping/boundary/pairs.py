"""Grasp candidates = pairs of finger candidates, and their criteria (thesis 4.3.2, 4.3.3).

Every pair (i < j) is evaluated at once as arrays: force balance γ_ij, facing, torque, grasp
range, variance ν, operability (Eq 4.2) and the gravity distance. `evaluate_pairs_naive` is the
same computation as a plain double loop; it exists as the reference the tests and the benchmark
compare against.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from grasptool.memory import check_allocation
from grasptool.perception.features import points_in_polygon

CRITERIA = ("facing", "force", "torque", "range", "variance", "operability")


@dataclass(frozen=True)
class PairLimits:
    """Thresholds and gripper geometry the pair criteria use (metres, radians)."""

    max_force_angle: float  # γ threshold
    max_torque: float  # moment of the two unit contact forces about the grasp centre (m)
    min_opening: float
    max_opening: float  # grasp range; widths above it are removed
    max_variance: float  # ν threshold (Σ d_i, m)
    hand_width: float  # w_h: finger size along the finger line
    finger_thickness: float
    open_width: float  # w_o: opening on approach
    contact_margin: float  # boundary points this close beyond a grasp side are the contact itself


@dataclass
class PairTable:
    i: np.ndarray
    j: np.ndarray
    force_angle: np.ndarray  # γ_ij (rad): 0 = the two unit forces cancel
    facing: np.ndarray  # each finger pushes towards the other
    torque: np.ndarray
    width: np.ndarray  # d_ij: opening that encloses both finger segments
    centre: np.ndarray  # (P,2) grasp centre in the plane
    closing: np.ndarray  # (P,2) unit closing direction, finger i -> finger j
    variance: np.ndarray  # ν_i + ν_j
    collisions: np.ndarray  # boundary points in the finger sweeps (Eq 4.2) + fingers landing
    # inside the contour; -1 = not evaluated
    gravity_distance: np.ndarray  # gravity centre to the grasp line through the two contacts
    passed: dict  # criterion -> bool array (True where that criterion holds)

    @property
    def feasible(self) -> np.ndarray:
        ok = np.ones(len(self.i), bool)
        for c in CRITERIA:
            ok &= self.passed[c]
        return ok

    def rejected_by(self) -> list[str | None]:
        """First criterion (thesis order) each pair fails, None for feasible pairs."""
        out: list[str | None] = [None] * len(self.i)
        code = np.full(len(self.i), -1)
        for k in range(len(CRITERIA) - 1, -1, -1):
            code = np.where(~self.passed[CRITERIA[k]], k, code)
        for n, c in enumerate(code):
            out[n] = None if c < 0 else CRITERIA[c]
        return out

    def ranking(self) -> np.ndarray:
        """Feasible pairs, best first: smallest gravity distance, then γ, then torque (4.3.3)."""
        idx = np.flatnonzero(self.feasible)
        order = np.lexsort((idx, self.torque[idx], self.force_angle[idx], self.gravity_distance[idx]))
        return idx[order]


def _cross(a, b):
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def evaluate_pairs(start, end, mid, inward, variance, boundary, gravity, lim: PairLimits,
                   block: int = 2_000_000) -> PairTable:
    """All pairs i < j of the m finger candidates, vectorised; operability only for the pairs
    that pass the cheaper criteria (the thesis's order), in blocks of `block` pair-points."""
    m = len(mid)

    # ~40 float64 columns per pair live at once below: refuse before allocating, not OOM-killed
    check_allocation("boundary", m * (m - 1) / 2, 600,
                     f"{m} finger candidates ({m * (m - 1) // 2:,} pairs)",
                     hint="is the cloud in metres? (millimetre files need --scale 0.001), or raise step_radius")
    i, j = np.triu_indices(m, 1)
    ni, nj = inward[i], inward[j]
    ci, cj = mid[i], mid[j]
    dot = np.clip(-np.einsum("pk,pk->p", ni, nj), -1.0, 1.0)
    gamma = np.arccos(dot)
    facing = (np.einsum("pk,pk->p", ni, cj - ci) > 0) & (np.einsum("pk,pk->p", nj, ci - cj) > 0)
    u = ni - nj
    un = np.linalg.norm(u, axis=1)
    u = u / np.where(un > 1e-12, un, 1.0)[:, None]
    v = np.column_stack([-u[:, 1], u[:, 0]])
    pi = np.stack([np.einsum("pk,pk->p", start[i], u), np.einsum("pk,pk->p", end[i], u)], 1)
    pj = np.stack([np.einsum("pk,pk->p", start[j], u), np.einsum("pk,pk->p", end[j], u)], 1)
    lo, hi = pi.min(axis=1), pj.max(axis=1)
    width = hi - lo
    along = (np.einsum("pk,pk->p", ci, v) + np.einsum("pk,pk->p", cj, v)) / 2
    centre = u * ((lo + hi) / 2)[:, None] + v * along[:, None]
    torque = np.abs(_cross(ci - centre, ni) + _cross(cj - centre, nj))
    var = variance[i] + variance[j]
    line = cj - ci
    ln = np.linalg.norm(line, axis=1)
    grav = np.abs(_cross(line, gravity[None, :] - ci)) / np.where(ln > 1e-12, ln, 1.0)
    passed = {
        "facing": facing & (un > 1e-12),
        "force": gamma <= lim.max_force_angle,
        "torque": torque <= lim.max_torque,
        "range": (width >= lim.min_opening) & (width <= lim.max_opening),
        "variance": var <= lim.max_variance,
    }
    pre = passed["facing"] & passed["force"] & passed["torque"] & passed["range"] & passed["variance"]
    collisions = np.full(len(i), -1, dtype=np.int64)
    idx = np.flatnonzero(pre)
    step = max(1, block // max(len(boundary), 1))
    outer = lim.open_width / 2 + lim.finger_thickness
    for s in range(0, len(idx), step):  # blocks bound the (pairs x boundary) memory
        b = idx[s:s + step]
        rel = boundary[None, :, :] - centre[b, None, :]
        x = np.abs(np.einsum("pnk,pk->pn", rel, v[b]))  # Eq 4.2 x: along the finger
        y = np.abs(np.einsum("pnk,pk->pn", rel, u[b]))  # Eq 4.2 y: along the closing direction
        hit = (x <= lim.hand_width / 2) & (y > width[b, None] / 2 + lim.contact_margin) & (y <= outer)
        collisions[b] = hit.sum(axis=1)
    # No boundary point in a finger's sweep leaves two cases: the sweep is wholly outside the
    # contour (free) or wholly inside it (the finger would land on the object): one probe per
    # finger, just beyond its grasp side, tells them apart.
    if len(idx):
        reach = (width[idx] / 2 + lim.contact_margin + lim.finger_thickness / 2)[:, None]
        probes = np.vstack([centre[idx] - u[idx] * reach, centre[idx] + u[idx] * reach])
        inside = points_in_polygon(probes, boundary).reshape(2, -1).sum(axis=0)
        collisions[idx] += inside
    passed["operability"] = collisions == 0
    return PairTable(i, j, gamma, passed["facing"], torque, width, centre, u, var, collisions, grav, passed)


def evaluate_pairs_naive(start, end, mid, inward, variance, boundary, gravity, lim: PairLimits) -> PairTable:
    """Reference implementation: a Python double loop over pairs (and over boundary points for
    the operability test), as the thesis describes the search. Same results as `evaluate_pairs`."""
    m = len(mid)
    rows = []
    outer = lim.open_width / 2 + lim.finger_thickness
    bnd = [tuple(p) for p in np.asarray(boundary, float)]
    for a in range(m):
        for b in range(a + 1, m):
            nax, nay = inward[a]
            nbx, nby = inward[b]
            cax, cay = mid[a]
            cbx, cby = mid[b]
            gamma = math.acos(max(-1.0, min(1.0, -(nax * nbx + nay * nby))))
            ux, uy = nax - nbx, nay - nby
            un = math.hypot(ux, uy)
            facing = (nax * (cbx - cax) + nay * (cby - cay) > 0) and (nbx * (cax - cbx) + nby * (cay - cby) > 0) and un > 1e-12
            if un > 1e-12:
                ux, uy = ux / un, uy / un
            vx, vy = -uy, ux
            lo = min(start[a][0] * ux + start[a][1] * uy, end[a][0] * ux + end[a][1] * uy)
            hi = max(start[b][0] * ux + start[b][1] * uy, end[b][0] * ux + end[b][1] * uy)
            width = hi - lo
            along = ((cax * vx + cay * vy) + (cbx * vx + cby * vy)) / 2
            gx, gy = ux * (lo + hi) / 2 + vx * along, uy * (lo + hi) / 2 + vy * along
            torque = abs(((cax - gx) * nay - (cay - gy) * nax) + ((cbx - gx) * nby - (cby - gy) * nbx))
            var = variance[a] + variance[b]
            lx, ly = cbx - cax, cby - cay
            ln = math.hypot(lx, ly)
            grav = abs(lx * (gravity[1] - cay) - ly * (gravity[0] - cax)) / (ln if ln > 1e-12 else 1.0)
            ok = {
                "facing": facing,
                "force": gamma <= lim.max_force_angle,
                "torque": torque <= lim.max_torque,
                "range": lim.min_opening <= width <= lim.max_opening,
                "variance": var <= lim.max_variance,
            }
            coll = -1
            if all(ok.values()):
                coll = 0
                for px, py in bnd:
                    rx, ry = px - gx, py - gy
                    x = abs(rx * vx + ry * vy)
                    y = abs(rx * ux + ry * uy)
                    if x <= lim.hand_width / 2 and width / 2 + lim.contact_margin < y <= outer:
                        coll += 1
                reach = width / 2 + lim.contact_margin + lim.finger_thickness / 2
                for sgn in (-1.0, 1.0):
                    probe = np.array([[gx + sgn * ux * reach, gy + sgn * uy * reach]])
                    coll += int(points_in_polygon(probe, boundary)[0])
            ok["operability"] = coll == 0
            rows.append((a, b, gamma, facing, torque, width, (gx, gy), (ux, uy), var, coll, grav, ok))
    if not rows:
        e = np.zeros(0)
        return PairTable(e.astype(int), e.astype(int), e, e.astype(bool), e, e, np.zeros((0, 2)),
                         np.zeros((0, 2)), e, e.astype(int), e, {c: e.astype(bool) for c in CRITERIA})
    cols = list(zip(*rows))
    passed = {c: np.array([r[c] for r in cols[11]], bool) for c in CRITERIA}
    return PairTable(np.array(cols[0]), np.array(cols[1]), np.array(cols[2]), np.array(cols[3], bool),
                     np.array(cols[4]), np.array(cols[5]), np.array(cols[6]), np.array(cols[7]),
                     np.array(cols[8]), np.array(cols[9]), np.array(cols[10]), passed)
