"""Analytic references the validation tests and the demo compare against.

Bubble shape modes with elasticity couple normal and tangential motion (PHYSICS.md 3b): for a
degree-l mode with normal displacement a w Y_l and tangential displacement a v R grad_s(Y_l), the
area strain is a (2 w - L v) Y_l / R and

    K = [[T0 (l-1)(l+2) + 4 E, -2 E L], [-2 E L, E L^2]] / R^2,   M = diag(m_n, m_t L),

with T0 = 2 gamma (N/m), E the film elasticity (N/m), L = l (l + 1), m_n = rho h + m_air (the
air's added mass moves with normal motion only) and m_t = rho h (kg/m^2); omega^2 = eig(M^-1 K).
Without elasticity the normal mode is the membrane's, omega^2 = 2 gamma (l-1)(l+2) / (m_n R^2).
"""

from __future__ import annotations

import numpy as np

__all__ = ["coupled_shape_modes", "kernel_smoothed_step", "l2_energy", "laplace_pressure",
           "rayleigh_taylor_film_rate", "shape_amplitude", "shape_mode_displacement",
           "taylor_culick_speed", "viscous_shape_mode_rate"]


def taylor_culick_speed(tension: float, density: float, thickness: float) -> float:
    """The Taylor-Culick speed sqrt(2 gamma / (rho h_film)) (m/s) at which the rim of a hole in
    a film of ``thickness`` (m) retracts; ``tension`` gamma per interface in N/m, ``density``
    rho in kg/m^3."""
    return float(np.sqrt(2.0 * tension / (density * thickness)))


def laplace_pressure(tension: float, radius: float) -> float:
    """The pressure excess 4 gamma / R (Pa) inside a soap bubble of ``radius`` R (m) with two
    interfaces of ``tension`` gamma (N/m) each."""
    return 4.0 * tension / radius


def coupled_shape_modes(radius: float, tension: float, elasticity: float, film_mass: float,
                        air_mass: float = 0.0, degree: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """omega (rad/s) of the two coupled modes, low then high, and their eigenvectors (w, v) as
    columns; radius in m, tension and elasticity in N/m, masses per area in kg/m^2."""
    t0, big_l = 2.0 * tension, degree * (degree + 1)
    stiffness = np.array([
        [t0 * (degree - 1) * (degree + 2) + 4 * elasticity, -2 * elasticity * big_l],
        [-2 * elasticity * big_l, elasticity * big_l**2],
    ]) / radius**2
    mass = np.diag([film_mass + air_mass, film_mass * big_l])
    values, vectors = np.linalg.eig(np.linalg.solve(mass, stiffness))
    order = np.argsort(values.real)
    return np.sqrt(np.maximum(values.real[order], 0.0)), vectors.real[:, order]


def shape_mode_displacement(positions: np.ndarray, normal: float, tangential: float,
                            amplitude: float) -> np.ndarray:
    """The l = 2 displacement a (w P2 r_hat + v dP2/dtheta e_theta) (m, (N, 3)) of points on a
    sphere centred at the origin, with (w, v) = (``normal``, ``tangential``), a = ``amplitude``
    (m) and theta measured from +z."""
    r = np.linalg.norm(positions, axis=1)
    cos_t = positions[:, 2] / r
    sin_t = np.sqrt(np.maximum(0.0, 1.0 - cos_t**2))
    rho = np.maximum(r * sin_t, 1e-300)
    e_theta = np.column_stack([cos_t * positions[:, 0] / rho, cos_t * positions[:, 1] / rho,
                               -sin_t])
    p2 = 0.5 * (3.0 * cos_t**2 - 1.0)
    dp2 = -3.0 * cos_t * sin_t
    return amplitude * (normal * p2[:, None] * positions / r[:, None]
                        + tangential * dp2[:, None] * e_theta)


def shape_amplitude(positions: np.ndarray) -> tuple[float, float]:
    """Mean radius (m) and the P_2 coefficient of r(theta) - mean r (m) of a near-sphere, from
    the particles' current directions about their centroid (an Eulerian shape measure)."""
    offset = positions - positions.mean(axis=0)
    r = np.linalg.norm(offset, axis=1)
    p2 = 0.5 * (3.0 * (offset[:, 2] / r) ** 2 - 1.0)
    mean = r.mean()
    return float(mean), float(np.sum((r - mean) * p2) / np.sum(p2 * p2))


def viscous_shape_mode_rate(kinematic_viscosity: float, radius: float, normal: float,
                            tangential: float, film_mass: float = 1.0,
                            air_mass: float = 0.0) -> float:
    """The amplitude decay rate (1/s) of the l = 2 mode (w P2 r_hat + v dP2/dtheta e_theta),
    (w, v) = (``normal``, ``tangential``), of a sphere of ``radius`` m under lamella's viscous
    stress rho h nu (2 D + tr(D) I) (``physics.viscosity``: LB u + 2 grad div u on a flat
    film), ``kinematic_viscosity`` nu in m^2/s. D is the surface rate of strain: the tangential
    velocity's gradient plus the normal velocity times the curvature, D_thth = (v P2'' + w P2) /
    R, D_phph = (v cot(theta) P2' + w P2) / R; the rate is rho h nu int Phi / (2 int (m_n U_n^2
    + m_t U_t^2)) with Phi = 2 D:D + tr(D)^2, U the mode's velocity shape, m_t = rho h
    (``film_mass``, kg/m^2) and m_n = rho h + ``air_mass`` (the air's added mass moves with
    normal motion only); without air the masses cancel."""
    theta = np.linspace(0.0, np.pi, 20001)
    c, s = np.cos(theta), np.sin(theta)
    p2, dp2, ddp2 = 0.5 * (3 * c * c - 1), -3 * c * s, -3 * (c * c - s * s)
    d_tt = (tangential * ddp2 + normal * p2) / radius
    d_pp = (tangential * (-3 * c * c) + normal * p2) / radius
    phi = 2 * (d_tt**2 + d_pp**2) + (d_tt + d_pp) ** 2
    inertia = ((film_mass + air_mass) * normal**2 * p2 * p2
               + film_mass * tangential**2 * dp2 * dp2)
    return float(kinematic_viscosity * film_mass * np.trapezoid(phi * s, theta)
                 / (2 * np.trapezoid(inertia * s, theta)))


def l2_energy(positions: np.ndarray, velocities: np.ndarray, omega: float) -> float:
    """sum over the five real l = 2 harmonics of a_m^2 + (da_m/dt / omega)^2, m^2: a_m the
    coefficients of r - mean r about the centroid, da_m/dt those of the radial velocity. It
    does not depend on how the sampling orients the mode (the five m are degenerate and a
    sampled sphere mixes them) and, for one mode of frequency ``omega`` (rad/s), decays as
    exp(-2 lambda t)."""
    offset = positions - positions.mean(axis=0)
    r = np.linalg.norm(offset, axis=1)
    x, y, z = (offset / r[:, None]).T
    harmonics = np.stack([x * y, y * z, 0.5 * (3 * z * z - 1) / np.sqrt(3.0), x * z,
                          0.5 * (x * x - y * y)])
    norms = np.sum(harmonics * harmonics, axis=1)
    radial = np.sum(velocities * (offset / r[:, None]), axis=1)
    shape, rate = harmonics @ (r - r.mean()) / norms, harmonics @ radial / norms
    return float(np.sum(shape**2 + (rate / omega) ** 2))


def rayleigh_taylor_film_rate(thickness, wavenumber: float, gravity: float,
                              kinematic_viscosity: float = 0.0, half_height: float = 0.01,
                              nodes: int = 600) -> float:
    """Growth rate s (1/s) of a thickness interface's Rayleigh-Taylor mode exp(s t + i k x) in a
    vertical film, heavy (thick) over light (thin): the film as a 2-D incompressible fluid of
    density per area rho h(z) (PHYSICS.md 3e: the elastic Mach number is small, each parcel keeps
    its thickness), with the film model's viscous acceleration nu LB(u) (``terms.viscosity``;
    LB u + 2 grad div u, and div u = 0). With w(z) the vertical velocity's profile and D = d/dz
    the linear modes satisfy (Chandrasekhar 1961, ch. X, in 2-D)

        s^2 [k^2 m w - D(m D w)] + s nu [D(m (D^2 - k^2) D w) - k^2 m (D^2 - k^2) w]
            = g k^2 (D m) w,      m = rho h(z),

    solved here by finite differences on ``nodes`` intervals over |z| <= ``half_height`` (m;
    w = 0 there) as a linearised quadratic eigenproblem; the largest real s is returned. For a
    sharp step and nu = 0 it is sqrt(A g k), A = (h_up - h_low) / (h_up + h_low); a finite
    interface width and viscosity lower it. ``thickness``: h(z), a callable of z (m, z up) in
    m (the density's scale drops out); ``wavenumber`` k 1/m; ``gravity`` g m/s^2 (> 0, along
    -z); ``kinematic_viscosity`` nu m^2/s."""
    import scipy.linalg

    z = np.linspace(-half_height, half_height, nodes + 1)
    dz = z[1] - z[0]
    m_mid = np.asarray(thickness(0.5 * (z[1:] + z[:-1])), dtype=np.float64)
    m_node = np.asarray(thickness(z[1:-1]), dtype=np.float64)
    k2 = wavenumber * wavenumber
    n = nodes - 1
    grad = (np.eye(nodes, n, -1) - np.eye(nodes, n)) / dz  # nodes -> midpoints, w = 0 at walls
    mass = k2 * np.diag(m_node) + grad.T @ np.diag(m_mid) @ grad
    buoyancy = gravity * k2 * np.diag((m_mid[1:] - m_mid[:-1]) / dz)
    damping = np.zeros((n, n))
    if kinematic_viscosity > 0.0:
        lap_node = -grad.T @ grad - k2 * np.eye(n)
        lap_mid = -grad @ grad.T - k2 * np.eye(nodes)
        damping = kinematic_viscosity * (grad.T @ np.diag(m_mid) @ (-lap_mid) @ grad
                                         + k2 * np.diag(m_node) @ (-lap_node))
    eye, zero = np.eye(n), np.zeros((n, n))
    values = scipy.linalg.eigvals(np.block([[zero, eye], [buoyancy, -damping]]),
                                  np.block([[eye, zero], [zero, mass]]))
    real = values[np.isfinite(values) & (np.abs(values.imag) < 1e-6 * np.abs(values) + 1e-12)]
    return float(real.real.max())


def kernel_smoothed_step(lower: float, upper: float, support_radius: float,
                         kind: str = "wendland_c2"):
    """h(z) of a thickness step from ``lower`` (z < 0) to ``upper`` (z > 0), m, seen through the
    2-D kernel of support ``support_radius`` r_c (m): lower + (upper - lower) F(z), F the
    kernel's mass above the line z' = 0 seen from height z (its 1-D marginal integrated),
    the interface a kernel sum over the particles' thicknesses (the thickness sum V_j W_ij of
    the paper, 0 to 1 over |z| < r_c). Returns a vectorised callable of z (m)."""
    from scipy.integrate import cumulative_trapezoid, trapezoid

    from lamella.kernels import evaluate

    zeta = np.linspace(-support_radius, support_radius, 801)
    r = np.hypot(zeta[:, None], zeta[None, :])
    marginal = trapezoid(evaluate(kind, 2, r, support_radius), zeta, axis=1)
    cumulative = cumulative_trapezoid(marginal, zeta, initial=0.0)
    cumulative /= cumulative[-1]

    def profile(z):
        return lower + (upper - lower) * np.interp(z, zeta, cumulative)
    return profile
