"""Rayleigh-Taylor in a vertical film (issue #12, item 7): the thickness step of the
``rayleigh_taylor_square`` preset (1 um over 500 nm, A = 1/3) started in its lambda = 1 cm
mode grows at the rate of the linear theory (``lamella.analytic.rayleigh_taylor_film_rate``:
the film as a 2-D incompressible fluid of density rho h(z) with the model's viscosity, a sharp
step: 43.2 /s; inviscid sqrt(A g k) = 45.3 /s), within 20 %. Measured by
``benchmarks/rt_single_mode.py`` (a velocity-started mode against a reference run at rest):
42.0 /s. With the regulariser before (the background pressure p_b = 0.01 N/m in the pair force,
the pressure referenced to the largest tension, no shifting) no mode grows: the perturbed and
the reference run part chaotically (a signal of +-1e-3 m/s that changes sign 7 times); with
shifting and p_b = 0 but the largest tension as reference it grows at 34.9 /s (0.81)."""

import importlib.util
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow

BENCH = Path(__file__).resolve().parents[2] / "benchmarks" / "rt_single_mode.py"


def bench():
    spec = importlib.util.spec_from_file_location("rt_single_mode", BENCH)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_single_mode_grows_at_the_linear_rate():
    record = bench().run(mode=4, velocity=1e-4, duration=0.06)
    ratio = record["growth_rate"] / record["theory_viscous_sharp"]
    print(f"\nRayleigh-Taylor, lambda = {record['wavelength_m'] * 100:.0f} cm, "
          f"{record['particles']} particles, {record['steps']} steps: growth rate "
          f"{record['growth_rate']:.1f} /s against {record['theory_viscous_sharp']:.1f} /s "
          f"(sharp step, viscous; inviscid {record['theory_inviscid_sharp']:.1f}, interface "
          f"smoothed over the kernel {record['theory_viscous_kernel_width']:.1f}): ratio "
          f"{ratio:.3f} (band 0.8-1.2); fit residual {record['fit_rms_log']:.3f} (band < 0.1), "
          f"sign changes {record['sign_changes']} (band 0)")
    assert record["sign_changes"] == 0 and record["fit_rms_log"] < 0.1  # a growing mode
    assert 0.8 <= ratio <= 1.2
