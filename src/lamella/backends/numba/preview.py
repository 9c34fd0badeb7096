"""Numba kernels of the software splat renderer (wrapped by ``lamella.render.preview``, which
documents it): the ray-cast of oriented disks and of shaded droplet spheres into an image and a
z-buffer. Positions and radii in m, the focal length in pixels, colours sRGB in [0, 1].
"""

from __future__ import annotations

import math

from numba import njit

__all__ = ["raster_spheres", "raster_splats"]


@njit(cache=True, inline="always")
def _splat_box(positions, radii, i, eye, right, up, forward, focal, width, height):
    """The screen box of splat ``i``: (umin, umax, vmin, vmax), empty (umin > umax) when it is
    behind the camera or off the image."""
    dx = positions[i, 0] - eye[0]
    dy = positions[i, 1] - eye[1]
    dz = positions[i, 2] - eye[2]
    z = dx * forward[0] + dy * forward[1] + dz * forward[2]
    if z <= radii[i]:
        return 1, 0, 1, 0
    x = dx * right[0] + dy * right[1] + dz * right[2]
    y = dx * up[0] + dy * up[1] + dz * up[2]
    u0 = 0.5 * width + focal * x / z
    v0 = 0.5 * height - focal * y / z
    reach = 1.2 * focal * radii[i] / (z - radii[i]) + 1.0
    return (max(0, int(u0 - reach)), min(width - 1, int(u0 + reach)),
            max(0, int(v0 - reach)), min(height - 1, int(v0 + reach)))


@njit(cache=True, inline="always")
def _splat_hit(normals, r2, i, u, v, dx, dy, dz, nd, right, up, forward, focal, width, height):
    """(t, q) of pixel (u, v)'s ray against splat ``i``'s disk, given its offset (dx, dy, dz)
    from the eye (m), nd = n . (p - eye) and its squared radius r2: t the depth along the
    camera's forward axis (m), q the squared distance of the hit from the centre over r2; t = -1
    for no hit (parallel, behind, or outside the disk)."""
    px = (u + 0.5 - 0.5 * width) / focal
    py = -(v + 0.5 - 0.5 * height) / focal
    rx = forward[0] + px * right[0] + py * up[0]
    ry = forward[1] + px * right[1] + py * up[1]
    rz = forward[2] + px * right[2] + py * up[2]
    nr = normals[i, 0] * rx + normals[i, 1] * ry + normals[i, 2] * rz
    if abs(nr) < 1e-12:
        return -1.0, 0.0
    t = nd / nr
    if t <= 0.0:
        return -1.0, 0.0
    hx = t * rx - dx
    hy = t * ry - dy
    hz = t * rz - dz
    q = (hx * hx + hy * hy + hz * hz) / r2
    if q > 1.0:
        return -1.0, 0.0
    return t, q


@njit(cache=True, inline="always")
def _splat_offset(positions, normals, i, eye):
    """(dx, dy, dz, nd): splat ``i``'s centre minus the eye (m) and n . (p - eye)."""
    dx = positions[i, 0] - eye[0]
    dy = positions[i, 1] - eye[1]
    dz = positions[i, 2] - eye[2]
    return dx, dy, dz, normals[i, 0] * dx + normals[i, 1] * dy + normals[i, 2] * dz


@njit(cache=True)
def raster_splats(positions, normals, radii, colors, eye, right, up, forward, focal, width, height,
                  image, depth, hits):
    """Ray-cast the oriented disks (``positions`` (N, 3) m, ``normals`` (N, 3), ``radii`` (N,)
    m, ``colors`` (N, 3)) into ``image`` (height, width, 3) through the z-buffer ``depth``
    (height, width), m along the ray, in place; ``hits[0]`` counts the pixels written. Camera:
    ``eye`` (3,) m, unit ``right``, ``up``, ``forward``; ``focal`` in pixels."""
    for i in range(positions.shape[0]):
        umin, umax, vmin, vmax = _splat_box(positions, radii, i, eye, right, up, forward, focal,
                                            width, height)
        dx, dy, dz, nd = _splat_offset(positions, normals, i, eye)
        r2 = radii[i] * radii[i]
        for v in range(vmin, vmax + 1):
            for u in range(umin, umax + 1):
                t, _ = _splat_hit(normals, r2, i, u, v, dx, dy, dz, nd, right, up, forward,
                                  focal, width, height)
                if t <= 0.0 or t >= depth[v, u]:
                    continue
                depth[v, u] = t
                image[v, u, 0] = colors[i, 0]
                image[v, u, 1] = colors[i, 1]
                image[v, u, 2] = colors[i, 2]
                hits[0] += 1


@njit(cache=True)
def raster_spheres(centres, radii, color, light, eye, right, up, forward, focal, min_pixels,
                   width, height, image, depth, hits):
    """Shaded sphere impostors (``centres`` (M, 3) m, ``radii`` (M,) m, one sRGB ``color`` (3,),
    ``light`` (3,) a unit direction in the camera frame) into ``image`` through ``depth``, in
    place, at least ``min_pixels`` wide; ``hits[0]`` counts the pixels written."""
    cx = 0.5 * width
    cy = 0.5 * height
    hx, hy, hz = light[0], light[1], light[2] + 1.0  # half vector of light and view
    hn = math.sqrt(hx * hx + hy * hy + hz * hz)
    hx, hy, hz = hx / hn, hy / hn, hz / hn
    for i in range(centres.shape[0]):
        dx = centres[i, 0] - eye[0]
        dy = centres[i, 1] - eye[1]
        dz = centres[i, 2] - eye[2]
        z = dx * forward[0] + dy * forward[1] + dz * forward[2]
        if z <= radii[i]:
            continue
        x = dx * right[0] + dy * right[1] + dz * right[2]
        y = dx * up[0] + dy * up[1] + dz * up[2]
        u0 = cx + focal * x / z
        v0 = cy - focal * y / z
        reach = max(focal * radii[i] / z, 0.5 * min_pixels)  # radius on screen, pixels
        umin = max(0, math.floor(u0 - reach))
        umax = min(width - 1, math.floor(u0 + reach))
        vmin = max(0, math.floor(v0 - reach))
        vmax = min(height - 1, math.floor(v0 + reach))
        for v in range(vmin, vmax + 1):
            for u in range(umin, umax + 1):
                a = (u + 0.5 - u0) / reach
                b = -(v + 0.5 - v0) / reach
                s = a * a + b * b
                if s > 1.0:
                    continue
                c = math.sqrt(1.0 - s)  # the sphere's normal (a, b, c) in the camera frame
                t = z - radii[i] * c
                if t <= 0.0 or t >= depth[v, u]:
                    continue
                diffuse = max(0.0, a * light[0] + b * light[1] + c * light[2])
                highlight = max(0.0, a * hx + b * hy + c * hz) ** 40
                shade = 0.35 + 0.65 * diffuse
                depth[v, u] = t
                for k in range(3):
                    image[v, u, k] = min(1.0, color[k] * shade + 0.6 * highlight)
                hits[0] += 1


@njit(cache=True)
def raster_layer(positions, normals, radii, values, eye, right, up, forward, focal, width, height,
                 front, depth, accum, mode):
    """One pass of the layered splat renderer (``lamella.render.preview.render_film``) over the
    oriented disks (``positions`` (N, 3) m, ``normals`` (N, 3), ``radii`` (N,) m, ``values``
    (N, m)). A hit of splat i at ray depth t (m) belongs to the layer behind ``front`` (height,
    width; -inf for the first layer) if t > front + 2 r_i. ``mode`` 0: ``depth`` (height, width)
    becomes the nearest such hit; ``mode`` 1: the hits within 2 r_i behind ``depth`` add
    w = (1 - q)^2 + 1e-3 (q = (distance from the splat's centre / r_i)^2) times [1, n, values]
    to ``accum`` (height, width, 4 + m), n the splat's normal turned towards the camera."""
    m = values.shape[1]
    for i in range(positions.shape[0]):
        umin, umax, vmin, vmax = _splat_box(positions, radii, i, eye, right, up, forward, focal,
                                            width, height)
        dx, dy, dz, nd = _splat_offset(positions, normals, i, eye)
        facing = -1.0 if nd > 0.0 else 1.0  # turns n towards the camera
        slack = 2.0 * radii[i]
        r2 = radii[i] * radii[i]
        for v in range(vmin, vmax + 1):
            for u in range(umin, umax + 1):
                t, q = _splat_hit(normals, r2, i, u, v, dx, dy, dz, nd, right, up, forward,
                                  focal, width, height)
                if t <= 0.0 or t <= front[v, u] + slack:
                    continue
                if mode == 0:
                    if t < depth[v, u]:
                        depth[v, u] = t
                elif t <= depth[v, u] + slack:
                    w = (1.0 - q) * (1.0 - q) + 1e-3
                    accum[v, u, 0] += w
                    accum[v, u, 1] += w * facing * normals[i, 0]
                    accum[v, u, 2] += w * facing * normals[i, 1]
                    accum[v, u, 3] += w * facing * normals[i, 2]
                    for k in range(m):
                        accum[v, u, 4 + k] += w * values[i, k]
