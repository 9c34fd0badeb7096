"""Initial conditions that give a film a thickness pattern: band-limited noise in the thickness,
divergence-free tangential velocity (vortices, band-limited noise). Pure functions of the
particles' positions (m), normals and areas (m^2); ``docs/design/initial_conditions.md`` says
why each has the form it has.

- ``noise_field``: a Gaussian random field of unit variance with covariance
  exp(-r^2 / (2 l^2)) (l the correlation length, m), r the distance in space, by random Fourier
  modes: f(x) = sqrt(2 / M) sum_m cos(k_m . x + phi_m), k_m ~ N(0, I / l^2), phi_m ~ U(0, 2 pi).
  It is a function of the position alone, so the same seed gives the same field at any
  resolution, on any surface (its restriction to the surface keeps the covariance in terms of
  the distance in space), and its gradient is exact.
- ``thickness_factor``: exp(s f) / <exp(s f)>_V with s^2 = ln(1 + a^2): a log-normal factor,
  positive by construction, with volume-weighted mean 1 (applied to the particles' volumes it
  leaves the film's liquid unchanged) and a relative rms of about ``a`` (exactly a for a
  Gaussian f).
- ``surface_curl``: v = n x grad psi, the tangential velocity of a stream function psi (m^2/s).
  n x g only sees the tangential part of g, so the 3-D gradient serves; on a smooth surface
  div_s(n x grad_s psi) = 0 exactly (the discrete divergence of the sampled field is of order
  the operator's truncation error).
- ``vortex_stream_gradient``: a Lamb-Oseen vortex of circulation Gamma (m^2/s) and core radius
  r_c (m) about a centre c: grad psi = Gamma / (2 pi) (1 - exp(-d^2 / r_c^2)) / d^2 (x - c) with
  d = |x - c| in space, so on a flat film v_theta(d) = Gamma / (2 pi d) (1 - exp(-d^2 / r_c^2))
  about the normal (anticlockwise seen from the side the normal points to for Gamma > 0): the
  circulation round a circle well outside the core is Gamma. On a closed surface psi is a
  smooth function of the point, so the field is too (on a sphere it turns about the axis through
  c and vanishes at both ends of it).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["NOISE_MODES", "noise_field", "random_vortex_centres", "surface_curl",
           "thickness_factor", "vortex_stream_gradient", "weighted_rms"]

NOISE_MODES = 256
"""Fourier modes of ``noise_field``: its one-point distribution is Gaussian to about
1 / sqrt(M), and its covariance over a realisation within a few per cent."""

_BLOCK = 32  # modes per block: bounds the (N, block) temporaries


def noise_field(positions: np.ndarray, correlation_length: float, seed: int,
                modes: int = NOISE_MODES) -> tuple[np.ndarray, np.ndarray]:
    """(f, grad f): the unit-variance Gaussian field of the module docstring at ``positions``
    (N, 3) m, its values (N,) and its gradient (N, 3) in 1/m."""
    if not correlation_length > 0.0:
        raise ValueError(f"correlation_length: {correlation_length!r}; allowed: > 0 m")
    rng = np.random.default_rng(seed)
    wave = rng.standard_normal((modes, 3)) / correlation_length
    phase = rng.uniform(0.0, 2.0 * math.pi, modes)
    x = np.asarray(positions, dtype=np.float64)
    values = np.zeros(len(x))
    gradient = np.zeros((len(x), 3))
    for start in range(0, modes, _BLOCK):
        k, p = wave[start:start + _BLOCK], phase[start:start + _BLOCK]
        arg = x @ k.T + p
        values += np.cos(arg).sum(axis=1)
        gradient -= np.sin(arg) @ k
    scale = math.sqrt(2.0 / modes)
    return scale * values, scale * gradient


def weighted_rms(values: np.ndarray, weights: np.ndarray) -> float:
    """sqrt(sum w |v|^2 / sum w) of (N,) or (N, 3) ``values``."""
    squares = values * values if values.ndim == 1 else np.einsum("ij,ij->i", values, values)
    return math.sqrt(float(weights @ squares) / float(weights.sum()))


def thickness_factor(field: np.ndarray, weights: np.ndarray, amplitude: float) -> np.ndarray:
    """The log-normal factor exp(s f) / <exp(s f)>_w, s^2 = ln(1 + amplitude^2), of a field
    ``field`` (N,) that is normalised here to zero mean and unit variance with the ``weights``
    (N,) (the particles' volumes, m^3); (N,), dimensionless, > 0, sum w factor = sum w."""
    if not 0.0 <= amplitude:
        raise ValueError(f"amplitude: {amplitude!r}; allowed: >= 0 (a relative rms)")
    weights = np.asarray(weights, dtype=np.float64)
    centred = field - float(weights @ field) / float(weights.sum())
    spread = weighted_rms(centred, weights)
    unit = centred / spread if spread > 0.0 else centred
    factor = np.exp(math.sqrt(math.log1p(amplitude * amplitude)) * unit)
    return factor * (float(weights.sum()) / float(weights @ factor))


def surface_curl(normals: np.ndarray, stream_gradient: np.ndarray) -> np.ndarray:
    """The tangential velocity n x grad psi (N, 3), m/s, of a stream function whose gradient in
    space is ``stream_gradient`` (N, 3), m/s, with unit ``normals`` (N, 3)."""
    return np.cross(normals, stream_gradient)


def vortex_stream_gradient(positions: np.ndarray, center, radius: float,
                           circulation: float) -> np.ndarray:
    """grad psi (N, 3), m/s, of a Lamb-Oseen vortex (module docstring): ``center`` (3,) m,
    core ``radius`` r_c m, ``circulation`` Gamma m^2/s."""
    if not radius > 0.0:
        raise ValueError(f"radius: {radius!r}; allowed: > 0 m")
    offset = np.asarray(positions, dtype=np.float64) - np.asarray(center, dtype=np.float64)
    d2 = np.einsum("ij,ij->i", offset, offset) / (radius * radius)
    # (1 - exp(-q)) / q, -> 1 at q = 0
    shape = np.where(d2 > 1e-12, -np.expm1(-d2) / np.maximum(d2, 1e-300), 1.0 - 0.5 * d2)
    return (circulation / (2.0 * math.pi * radius * radius)) * shape[:, None] * offset


def random_vortex_centres(positions: np.ndarray, count: int, seed: int
                          ) -> tuple[np.ndarray, np.ndarray]:
    """(centres (count, 3) m, signs (count,) of +-1): ``count`` of the ``positions`` drawn without
    replacement (with replacement if there are fewer) and random signs, from ``seed``."""
    rng = np.random.default_rng(seed)
    pick = rng.choice(len(positions), size=count, replace=count > len(positions))
    return np.asarray(positions)[pick].copy(), rng.choice((-1.0, 1.0), size=count)
