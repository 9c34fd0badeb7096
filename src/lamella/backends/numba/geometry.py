"""Numba kernels of the point-set surface's local geometry (wrapped by ``lamella.geometry``,
which documents the method): oriented PCA frames, the weighted quadratic height fit and its
5x5 Cholesky solve, and the mean curvature from the fit.

Units: positions in m, ``support_radius`` (r_c) in m, curvature in 1/m; normals and tangents
are unit vectors; the fit's coordinates are scaled by r_c (dimensionless).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from lamella.backends.numba.kernels import kernel_value
from lamella.backends.numba.pairs import offset, tangent_offset

__all__ = ["CHUNK", "COLLINEAR_RATIO", "MIN_FIT_NEIGHBORS", "MIN_FRAME_NEIGHBORS",
           "PIVOT_TOLERANCE", "PLANAR_RATIO", "cholesky_in_place", "cholesky_solve",
           "fit_matrix", "height_fit_curvature", "pca_frames"]

MIN_FRAME_NEIGHBORS = 3
COLLINEAR_RATIO = 1e-3
PLANAR_RATIO = 0.5
MIN_FIT_NEIGHBORS = 6
PIVOT_TOLERANCE = 1e-9
CHUNK = 64  # particles per parallel task in loops that need scratch buffers


@njit(cache=True, inline="always")
def _eigen_smallest(a00: float, a01: float, a02: float, a11: float, a12: float, a22: float):
    """Eigenvalues (largest, middle, smallest) of a symmetric 3x3 matrix and the unit
    eigenvector (x, y, z) of the smallest; a zero vector when it is not defined."""
    p1 = a01 * a01 + a02 * a02 + a12 * a12
    q = (a00 + a11 + a22) / 3.0
    b00 = a00 - q
    b11 = a11 - q
    b22 = a22 - q
    p2 = b00 * b00 + b11 * b11 + b22 * b22 + 2.0 * p1
    if p2 <= 0.0:
        return q, q, q, 0.0, 0.0, 0.0
    p = math.sqrt(p2 / 6.0)
    inv = 1.0 / p
    c00 = b00 * inv
    c11 = b11 * inv
    c22 = b22 * inv
    c01 = a01 * inv
    c02 = a02 * inv
    c12 = a12 * inv
    det = c00 * (c11 * c22 - c12 * c12) - c01 * (c01 * c22 - c12 * c02) + \
        c02 * (c01 * c12 - c11 * c02)
    r = min(1.0, max(-1.0, 0.5 * det))
    phi = math.acos(r) / 3.0
    lam_max = q + 2.0 * p * math.cos(phi)
    lam_min = q + 2.0 * p * math.cos(phi + 2.0 * math.pi / 3.0)
    lam_mid = 3.0 * q - lam_max - lam_min
    # rows of A - lam_min I; the eigenvector is the largest cross product of two rows
    r0x, r0y, r0z = a00 - lam_min, a01, a02
    r1x, r1y, r1z = a01, a11 - lam_min, a12
    r2x, r2y, r2z = a02, a12, a22 - lam_min
    best = 0.0
    vx = vy = vz = 0.0
    for pair in range(3):
        if pair == 0:
            cx = r0y * r1z - r0z * r1y
            cy = r0z * r1x - r0x * r1z
            cz = r0x * r1y - r0y * r1x
        elif pair == 1:
            cx = r0y * r2z - r0z * r2y
            cy = r0z * r2x - r0x * r2z
            cz = r0x * r2y - r0y * r2x
        else:
            cx = r1y * r2z - r1z * r2y
            cy = r1z * r2x - r1x * r2z
            cz = r1x * r2y - r1y * r2x
        norm2 = cx * cx + cy * cy + cz * cz
        if norm2 > best:
            best = norm2
            vx, vy, vz = cx, cy, cz
    if best <= 0.0:
        return lam_max, lam_mid, lam_min, 0.0, 0.0, 0.0
    s = 1.0 / math.sqrt(best)
    return lam_max, lam_mid, lam_min, vx * s, vy * s, vz * s


@njit(cache=True, parallel=True)
def pca_frames(
    offsets: np.ndarray,
    indices: np.ndarray,
    positions: np.ndarray,
    previous_normals: np.ndarray,
    previous_tangent1: np.ndarray,
    support_radius: float,
    cos_max: float,
    kind: int,
):
    """Oriented PCA frames.

    Args:
        offsets, indices: CSR neighbour candidates (radius search, self included).
        positions: (N, 3) m. previous_normals, previous_tangent1: (N, 3) unit vectors, the last
        frame (or the initial orientation hint).
        support_radius: r_c, m. cos_max: cos of the normal-angle limit. kind: kernel code.

    Returns:
        normals (N, 3), tangent1 (N, 3), tangent2 (N, 3), degenerate (N,) bool.
    """
    n = positions.shape[0]
    normals = np.empty((n, 3))
    tangent1 = np.empty((n, 3))
    tangent2 = np.empty((n, 3))
    degenerate = np.empty(n, dtype=np.bool_)
    for i in prange(n):
        pnx, pny, pnz = previous_normals[i, 0], previous_normals[i, 1], previous_normals[i, 2]
        # one pass: weighted first and second moments of the offsets from x_i (small numbers,
        # so the centred covariance C = S2 - S1 S1^T / sw loses no precision worth having)
        sw = 0.0
        cx = cy = cz = 0.0
        a00 = a01 = a02 = a11 = a12 = a22 = 0.0
        count = 0
        for k in range(offsets[i], offsets[i + 1]):
            j = indices[k]
            if pnx * previous_normals[j, 0] + pny * previous_normals[j, 1] + \
                    pnz * previous_normals[j, 2] < cos_max:
                continue
            ex, ey, ez = offset(positions, j, positions, i)
            w = kernel_value(kind, 2, math.sqrt(ex * ex + ey * ey + ez * ez), support_radius)
            if w <= 0.0:
                continue
            if j != i:
                count += 1
            sw += w
            cx += w * ex
            cy += w * ey
            cz += w * ez
            a00 += w * ex * ex
            a01 += w * ex * ey
            a02 += w * ex * ez
            a11 += w * ey * ey
            a12 += w * ey * ez
            a22 += w * ez * ez
        nx, ny, nz = pnx, pny, pnz
        ok = count >= MIN_FRAME_NEIGHBORS
        if ok:
            inv = 1.0 / sw
            a00 -= cx * cx * inv
            a01 -= cx * cy * inv
            a02 -= cx * cz * inv
            a11 -= cy * cy * inv
            a12 -= cy * cz * inv
            a22 -= cz * cz * inv
            lam_max, lam_mid, lam_min, vx, vy, vz = _eigen_smallest(a00, a01, a02, a11, a12, a22)
            ok = (vx * vx + vy * vy + vz * vz > 0.0 and lam_mid > COLLINEAR_RATIO * lam_max
                  and lam_min <= PLANAR_RATIO * lam_mid)
            if ok:
                if vx * pnx + vy * pny + vz * pnz < 0.0:
                    vx, vy, vz = -vx, -vy, -vz
                nx, ny, nz = vx, vy, vz
        degenerate[i] = not ok
        normals[i, 0], normals[i, 1], normals[i, 2] = nx, ny, nz
        # transport the first tangent: project the previous one on the new tangent plane
        tx, ty, tz = previous_tangent1[i, 0], previous_tangent1[i, 1], previous_tangent1[i, 2]
        d = tx * nx + ty * ny + tz * nz
        tx -= d * nx
        ty -= d * ny
        tz -= d * nz
        norm = math.sqrt(tx * tx + ty * ty + tz * tz)
        if norm < 1e-6:  # the previous tangent is (nearly) the new normal: pick any tangent
            if abs(nx) < 0.9:
                tx, ty, tz = 1.0 - nx * nx, -nx * ny, -nx * nz
            else:
                tx, ty, tz = -ny * nx, 1.0 - ny * ny, -ny * nz
            norm = math.sqrt(tx * tx + ty * ty + tz * tz)
        tx /= norm
        ty /= norm
        tz /= norm
        tangent1[i, 0], tangent1[i, 1], tangent1[i, 2] = tx, ty, tz
        tangent2[i, 0] = ny * tz - nz * ty
        tangent2[i, 1] = nz * tx - nx * tz
        tangent2[i, 2] = nx * ty - ny * tx
    return normals, tangent1, tangent2, degenerate


@njit(cache=True, inline="always")
def fit_matrix(i, offsets, indices, positions, tangent1, tangent2, support_radius, kind,
               matrix, basis):
    """Weighted normal-equation matrix of the quadratic fit around particle i.

    Fills ``matrix`` (5, 5) with sum_j w_j phi_j phi_j^T and ``basis`` (n_i, 6) with the scaled
    basis phi_j = (u, v, u^2, u v, v^2) / (r_c, r_c, r_c^2, r_c^2, r_c^2) and the weight w_j in
    column 5 (the row of j = i is zero). Returns the number of neighbours besides i.
    """
    inv = 1.0 / support_radius
    for a in range(5):
        for b in range(5):
            matrix[a, b] = 0.0
    count = 0
    start = offsets[i]
    for k in range(start, offsets[i + 1]):
        row = k - start
        j = indices[k]
        if j == i:
            for a in range(6):
                basis[row, a] = 0.0
            continue
        u, v, _ = tangent_offset(positions, j, positions, tangent1, tangent2, i)
        u *= inv  # the fit's coordinates are in units of r_c; its weight is W(r_c |(u, v)|)
        v *= inv
        w = kernel_value(kind, 2, math.sqrt(u * u + v * v) * support_radius, support_radius)
        basis[row, 0] = u
        basis[row, 1] = v
        basis[row, 2] = u * u
        basis[row, 3] = u * v
        basis[row, 4] = v * v
        basis[row, 5] = w
        if w > 0.0:
            count += 1
        for a in range(5):
            wa = w * basis[row, a]
            for b in range(a, 5):
                matrix[a, b] += wa * basis[row, b]
    for a in range(5):
        for b in range(a):
            matrix[a, b] = matrix[b, a]
    return count


@njit(cache=True, inline="always")
def cholesky_in_place(matrix) -> bool:
    """Lower Cholesky factor of a symmetric positive definite 5x5 in place; False if a pivot
    falls below PIVOT_TOLERANCE times its diagonal entry."""
    size = matrix.shape[0]
    for a in range(size):
        diag = matrix[a, a]
        s = diag
        for k in range(a):
            s -= matrix[a, k] * matrix[a, k]
        if not s > PIVOT_TOLERANCE * diag:
            return False
        s = math.sqrt(s)
        matrix[a, a] = s
        for b in range(a + 1, size):
            t = matrix[b, a]
            for k in range(a):
                t -= matrix[b, k] * matrix[a, k]
            matrix[b, a] = t / s
    return True


@njit(cache=True, inline="always")
def cholesky_solve(factor, rhs) -> None:
    """Solve (L L^T) x = rhs in place with the factor of ``cholesky_in_place``."""
    size = factor.shape[0]
    for a in range(size):
        t = rhs[a]
        for k in range(a):
            t -= factor[a, k] * rhs[k]
        rhs[a] = t / factor[a, a]
    for a in range(size - 1, -1, -1):
        t = rhs[a]
        for k in range(a + 1, size):
            t -= factor[k, a] * rhs[k]
        rhs[a] = t / factor[a, a]


@njit(cache=True, inline="always")
def _curvature_one(i, offsets, indices, positions, normals, tangent1, tangent2, support_radius,
                   kind, matrix, basis, rhs):
    count = fit_matrix(i, offsets, indices, positions, tangent1, tangent2, support_radius, kind,
                       matrix, basis)
    if count < MIN_FIT_NEIGHBORS or not cholesky_in_place(matrix):
        return 0.0, False
    rhs[:] = 0.0
    start = offsets[i]
    for k in range(start, offsets[i + 1]):
        j = indices[k]
        if j == i:
            continue
        row = k - start
        ex, ey, ez = offset(positions, j, positions, i)
        z = (ex * normals[i, 0] + ey * normals[i, 1] + ez * normals[i, 2]) / support_radius
        wz = basis[row, 5] * z
        for a in range(5):
            rhs[a] += wz * basis[row, a]
    cholesky_solve(matrix, rhs)
    fu = rhs[0]
    fv = rhs[1]
    fuu = 2.0 * rhs[2] / support_radius
    fuv = rhs[3] / support_radius
    fvv = 2.0 * rhs[4] / support_radius
    g = 1.0 + fu * fu + fv * fv
    two_h = ((1.0 + fv * fv) * fuu - 2.0 * fu * fv * fuv + (1.0 + fu * fu) * fvv) / (g ** 1.5)
    return -two_h, True


@njit(cache=True, parallel=True)
def height_fit_curvature(offsets, indices, positions, normals, tangent1, tangent2,
                         support_radius, kind, max_row):
    """Mean curvature kappa = kappa1 + kappa2 (1/m, 2/R on a sphere with outward normals) from
    the weighted quadratic height fit over tangential neighbours, and a (N,) bool mask of failed
    fits (kappa = 0 there). ``max_row``: the longest neighbour row (scratch size)."""
    n = positions.shape[0]
    kappa = np.empty(n)
    failed = np.empty(n, dtype=np.bool_)
    for chunk in prange((n + CHUNK - 1) // CHUNK):
        matrix = np.empty((5, 5))
        basis = np.empty((max_row, 6))
        rhs = np.empty(5)
        for i in range(chunk * CHUNK, min(n, (chunk + 1) * CHUNK)):
            value, ok = _curvature_one(i, offsets, indices, positions, normals, tangent1,
                                       tangent2, support_radius, kind, matrix, basis, rhs)
            kappa[i] = value
            failed[i] = not ok
    return kappa, failed
