"""FilmParameters and the force terms' parameters: defaults, and every bad value is a ValueError
that names the parameter, the value and the allowed range (or the allowed names)."""

import dataclasses
import math

import numpy as np
import pytest

from lamella.kernels import KernelKind
from lamella.params import FilmParameters
from lamella.physics.surfactant import EquationOfState
from lamella.terms import Hyperviscosity, Marangoni, MarangoniForm, Viscosity


def test_defaults_construct_and_are_documented_values():
    p = FilmParameters()
    assert p.density == 1000.0
    assert p.viscosity == 1.0e-3
    assert p.equation_of_state is EquationOfState.LINEAR
    assert p.kernel is KernelKind.WENDLAND_C2
    assert p.gravity == (0.0, 0.0, 0.0)
    assert isinstance(p.gravity, tuple)
    assert 0.0 < p.courant <= 1.0
    assert 0.0 <= p.xsph < 1.0
    assert p.support_factor > 1.0


def test_strings_are_parsed_to_enums_and_gravity_to_a_float_tuple():
    p = FilmParameters(equation_of_state="langmuir", kernel="cubic_spline",
                       gravity=np.array([0, 0, -9.81]))
    assert p.equation_of_state is EquationOfState.LANGMUIR
    assert p.kernel is KernelKind.CUBIC_SPLINE
    assert Marangoni(form="corrected").form is MarangoniForm.CORRECTED
    assert Marangoni().form is MarangoniForm.SYMMETRIC
    assert p.gravity == (0.0, 0.0, -9.81)
    assert all(type(g) is float for g in p.gravity)


def test_parameters_are_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        FilmParameters().density = 1.0  # type: ignore[misc]


# (parameter, bad value, text of the allowed range that the message must contain)
BAD_VALUES = [
    ("density", 0.0, "> 0"),
    ("density", -1000.0, "> 0"),
    ("viscosity", -1e-3, ">= 0"),
    ("tension_clean", 0.0, "> 0"),
    ("tension_clean", -0.04, "> 0"),
    ("temperature", 0.0, "> 0"),
    ("temperature", -10.0, "> 0"),
    ("saturation_concentration", 0.0, "> 0"),
    ("surface_diffusivity", -1e-9, ">= 0"),
    ("air_added_mass", -0.01, ">= 0"),
    ("support_factor", 1.0, "> 1"),
    ("support_factor", 0.5, "> 1"),
    ("thickness_blend_rate", -1.0, ">= 0"),
    ("courant", 0.0, "0 < courant <= 1"),
    ("courant", 1.5, "0 < courant <= 1"),
    ("courant", -0.5, "0 < courant <= 1"),
    ("xsph", 1.0, "0 <= xsph < 1"),
    ("xsph", -0.1, "0 <= xsph < 1"),
    ("max_dt", 0.0, "> 0"),
    ("max_dt", -1e-3, "> 0"),
    ("max_speed", 0.0, "> 0"),
]


@pytest.mark.parametrize(("name", "value", "allowed"), BAD_VALUES,
                         ids=[f"{n}={v}" for n, v, _ in BAD_VALUES])
def test_bad_value_names_parameter_value_and_range(name, value, allowed):
    with pytest.raises(ValueError) as info:
        FilmParameters(**{name: value})
    message = str(info.value)
    assert message.startswith(f"{name}:"), message
    assert repr(value) in message, message
    assert "allowed" in message, message
    assert allowed in message, message


NAN_FIELDS = ["density", "viscosity", "tension_clean", "temperature", "saturation_concentration",
              "surface_diffusivity", "air_added_mass", "support_factor", "thickness_blend_rate",
              "courant", "xsph", "max_dt", "max_speed"]


@pytest.mark.parametrize("name", NAN_FIELDS)
def test_nan_is_rejected(name):
    with pytest.raises(ValueError) as info:
        FilmParameters(**{name: math.nan})
    message = str(info.value)
    assert message.startswith(f"{name}:"), message
    assert "nan" in message and "allowed" in message, message


@pytest.mark.parametrize("name", ["density", "max_dt", "viscosity"])
def test_infinity_is_rejected(name):
    with pytest.raises(ValueError, match=f"^{name}: inf"):
        FilmParameters(**{name: math.inf})


@pytest.mark.parametrize("gravity", [(0.0, -9.81), (0.0, 0.0, -9.81, 0.0), (),
                                     [[0.0, 0.0, -9.81]], (0.0, math.nan, 0.0),
                                     (0.0, 0.0, -math.inf)],
                         ids=["2", "4", "empty", "nested", "nan", "inf"])
def test_bad_gravity(gravity):
    with pytest.raises(ValueError) as info:
        FilmParameters(gravity=gravity)
    message = str(info.value)
    assert message.startswith("gravity:"), message
    assert "three finite numbers" in message, message


@pytest.mark.parametrize(("name", "allowed"), [
    ("equation_of_state", ["'linear'", "'langmuir'"]),
    ("kernel", ["'wendland_c2'", "'cubic_spline'"]),
])
def test_unknown_names_list_the_allowed_ones(name, allowed):
    with pytest.raises(ValueError) as info:
        FilmParameters(**{name: "bogus"})
    message = str(info.value)
    assert message.startswith(f"{name}:"), message
    assert "'bogus'" in message, message
    for option in allowed:
        assert option in message, message


def test_non_numbers_are_rejected():
    with pytest.raises(ValueError, match=r"^density: '1000'"):
        FilmParameters(density="1000")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"^courant: None"):
        FilmParameters(courant=None)  # type: ignore[arg-type]


@pytest.mark.parametrize("value", [np.float32(1000.0), np.int64(1000)],
                         ids=["float32", "int64"])
def test_numpy_scalars_in_range_are_accepted(value):
    # 1000 kg/m^3 is inside the allowed range whatever its numeric type: rejecting it with
    # "allowed: a finite value > 0.0" would contradict the message itself.
    p = FilmParameters(density=value)
    assert p.density == 1000.0


def test_replace_returns_a_checked_copy():
    p = FilmParameters()
    q = p.replace(density=900.0, equation_of_state="langmuir", gravity=[0, 0, -1])
    assert q is not p
    assert q.density == 900.0
    assert q.equation_of_state is EquationOfState.LANGMUIR
    assert q.gravity == (0.0, 0.0, -1.0)
    assert p.density == 1000.0 and p.equation_of_state is EquationOfState.LINEAR
    for f in dataclasses.fields(p):
        if f.name not in ("density", "equation_of_state", "gravity"):
            assert getattr(q, f.name) == getattr(p, f.name), f.name
    with pytest.raises(ValueError, match=r"^density:"):
        p.replace(density=-1.0)
    with pytest.raises(ValueError, match=r"^courant:"):
        p.replace(courant=1.5)
    with pytest.raises(TypeError):
        p.replace(no_such_parameter=1.0)
    assert p.replace() is not p
    assert p.replace().density == p.density


# the terms' own parameters: (term class, parameter, bad value, allowed text)
BAD_TERM_VALUES = [
    (Marangoni, "background_pressure", -0.02, ">= 0"),
    (Marangoni, "background_pressure", math.nan, ">= 0"),
    (Hyperviscosity, "factor", -0.3, ">= 0"),
    (Hyperviscosity, "factor", math.inf, ">= 0"),
    (Viscosity, "artificial_viscosity", -1e-6, ">= 0"),
]


@pytest.mark.parametrize(("term", "name", "value", "allowed"), BAD_TERM_VALUES,
                         ids=[f"{t.__name__}.{n}={v}" for t, n, v, _ in BAD_TERM_VALUES])
def test_bad_term_value_names_parameter_value_and_range(term, name, value, allowed):
    with pytest.raises(ValueError) as info:
        term(**{name: value})
    message = str(info.value)
    assert message.startswith(f"{name}:"), message
    assert repr(value) in message and "allowed" in message and allowed in message, message


def test_unknown_marangoni_form_lists_the_allowed_ones():
    with pytest.raises(ValueError, match=r"marangoni_form: 'bogus'.*'symmetric'.*'corrected'"):
        Marangoni(form="bogus")
