"""Numba kernels of the film mesher (wrapped by ``lamella.mesh``, whose docstring describes the
algorithm): the per-particle Delaunay umbrellas and the greedy triangle selection.

Lengths are in m; vertex and neighbour indices are int64.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

__all__ = ["select_triangles", "umbrellas"]

_TINY = 1e-12  # neighbours closer than this fraction of r_c (projected) are skipped


@njit(cache=True, parallel=True)
def umbrellas(offsets, indices, positions, normals, radius, cos_max, tol, cap, pairs, counts):
    """For each particle i, the Delaunay triangles (i, a, b) of its projected neighbourhood,
    as neighbour pairs (a, b) with a < b in ``pairs[i, :counts[i]]``; when ``counts[i]``
    exceeds ``cap`` only the first ``cap`` are stored (the caller retries with a larger cap).

    ``offsets``/``indices``: the CSR neighbour lists within ``radius`` (r_c, m); ``normals``:
    unit normals; ``cos_max``: cosine of the largest normal angle meshed together; ``tol``: the
    relative cocircularity slack; ``pairs``: (N, cap, 2) int64 and ``counts``: (N,) int64,
    written."""
    n = positions.shape[0]
    half = 2.0 * radius
    slack_cap = 0.25 * radius * radius
    tiny2 = (_TINY * radius) ** 2
    for i in prange(n):
        start = offsets[i]
        stop = offsets[i + 1]
        m = stop - start
        qu = np.empty(m)
        qv = np.empty(m)
        ids = np.empty(m, dtype=np.int64)
        nx, ny, nz = normals[i, 0], normals[i, 1], normals[i, 2]
        if abs(nx) < 0.9:
            hx, hy, hz = 1.0, 0.0, 0.0
        else:
            hx, hy, hz = 0.0, 1.0, 0.0
        d = hx * nx + hy * ny + hz * nz
        ax, ay, az = hx - d * nx, hy - d * ny, hz - d * nz
        norm = math.sqrt(ax * ax + ay * ay + az * az)
        ax, ay, az = ax / norm, ay / norm, az / norm
        bx, by, bz = ny * az - nz * ay, nz * ax - nx * az, nx * ay - ny * ax
        k = 0
        for e in range(start, stop):
            j = indices[e]
            if j == i:
                continue
            if normals[j, 0] * nx + normals[j, 1] * ny + normals[j, 2] * nz < cos_max:
                continue
            ex = positions[j, 0] - positions[i, 0]
            ey = positions[j, 1] - positions[i, 1]
            ez = positions[j, 2] - positions[i, 2]
            u = ex * ax + ey * ay + ez * az
            v = ex * bx + ey * by + ez * bz
            if u * u + v * v <= tiny2:
                continue
            qu[k] = u
            qv[k] = v
            ids[k] = j
            k += 1

        size = k + 5
        px = np.empty(size)
        py = np.empty(size)
        pl = np.empty(size, dtype=np.int64)
        ox = np.empty(size)
        oy = np.empty(size)
        ol = np.empty(size, dtype=np.int64)
        px[0], py[0] = -half, -half
        px[1], py[1] = half, -half
        px[2], py[2] = half, half
        px[3], py[3] = -half, half
        for c in range(4):
            pl[c] = -1
        count = 4
        for g in range(k):
            gu = qu[g]
            gv = qv[g]
            b = 0.5 * (gu * gu + gv * gv)
            outside = 0
            for c in range(count):
                if px[c] * gu + py[c] * gv - b > 0.0:
                    outside += 1
            if outside == 0:
                continue
            out = 0
            for c in range(count):
                c1 = c + 1 if c + 1 < count else 0
                s0 = px[c] * gu + py[c] * gv - b
                s1 = px[c1] * gu + py[c1] * gv - b
                if s0 <= 0.0:
                    ox[out] = px[c]
                    oy[out] = py[c]
                    ol[out] = pl[c]
                    out += 1
                    if s1 > 0.0:
                        t = s0 / (s0 - s1)
                        ox[out] = px[c] + t * (px[c1] - px[c])
                        oy[out] = py[c] + t * (py[c1] - py[c])
                        ol[out] = g
                        out += 1
                elif s1 <= 0.0:
                    t = s0 / (s0 - s1)
                    ox[out] = px[c] + t * (px[c1] - px[c])
                    oy[out] = py[c] + t * (py[c1] - py[c])
                    ol[out] = pl[c]
                    out += 1
            px, ox = ox, px
            py, oy = oy, py
            pl, ol = ol, pl
            count = out

        found = 0
        members = np.empty(k, dtype=np.int64)
        for c in range(count):
            la = pl[c - 1] if c > 0 else pl[count - 1]
            lb = pl[c]
            if la < 0 or lb < 0 or la == lb:
                continue
            vx = px[c]
            vy = py[c]
            rho2 = vx * vx + vy * vy
            limit = rho2 + tol * min(rho2, slack_cap)
            size_s = 0
            for g in range(k):
                if g == la or g == lb:
                    members[size_s] = g
                    size_s += 1
                    continue
                du = qu[g] - vx
                dv = qv[g] - vy
                if du * du + dv * dv <= limit:
                    members[size_s] = g
                    size_s += 1
            for s in range(size_s):
                for t in range(s + 1, size_s):
                    a = ids[members[s]]
                    b2 = ids[members[t]]
                    if a > b2:
                        a, b2 = b2, a
                    duplicate = False
                    for f in range(min(found, cap)):
                        if pairs[i, f, 0] == a and pairs[i, f, 1] == b2:
                            duplicate = True
                            break
                    if duplicate:
                        continue
                    if found < cap:
                        pairs[i, found, 0] = a
                        pairs[i, found, 1] = b2
                    found += 1
        counts[i] = found


@njit(cache=True)
def select_triangles(order, votes, forward, reverse, n_edges, min_votes):
    """Greedy acceptance in ``order``: no directed edge twice; then hole filling with the
    candidates below ``min_votes`` that border accepted triangles on >= 2 edges.

    ``forward``/``reverse``: (T, 3) ids of each candidate's directed edges and of their
    reversals, below ``n_edges``; returns the (T,) bool mask of the accepted candidates."""
    used = np.zeros(n_edges, dtype=np.bool_)
    keep = np.zeros(votes.shape[0], dtype=np.bool_)
    for t in order:
        if votes[t] < min_votes:
            continue
        if used[forward[t, 0]] or used[forward[t, 1]] or used[forward[t, 2]]:
            continue
        keep[t] = True
        for e in range(3):
            used[forward[t, e]] = True
    changed = True
    while changed:
        changed = False
        for t in order:
            if keep[t] or votes[t] >= min_votes:
                continue
            if used[forward[t, 0]] or used[forward[t, 1]] or used[forward[t, 2]]:
                continue
            attached = 0
            for e in range(3):
                if used[reverse[t, e]]:
                    attached += 1
            if attached < 2:
                continue
            keep[t] = True
            changed = True
            for e in range(3):
                used[forward[t, e]] = True
    return keep
