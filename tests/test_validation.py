"""Bad input: non-physical inertia, NaN or Inf give a ValueError naming it."""
import math

import pytest

from derive.model import rigid_body as model, numeric

GOOD = dict(ix=17581.0, iy=16533.0, iz=3529.0, ixz=482.0, omega_0=7.2722e-5)


def test_good_parameters_pass():
    assert model.validate_parameters(**GOOD) == (17581.0, 16533.0, 3529.0, 482.0, 7.2722e-5)


@pytest.mark.parametrize("field,value,word", [
    ("ix", -1.0, "Ix"), ("iy", 0.0, "Iy"), ("iz", -3.0, "Iz"),
    ("ixz", 9000.0, "positive definite: Ix Iz - Ixz^2 > 0"),
    ("ix", math.nan, "Ix"), ("omega_0", math.inf, "omega_0"), ("ixz", "abc", "Ixz"),
])
def test_bad_values_name_the_input(field, value, word):
    with pytest.raises(ValueError, match=word.replace("*", r"\*").replace("^", r"\^")):
        model.validate_parameters(**{**GOOD, field: value})


def test_triangle_inequality():
    # positive definite, but no body has principal moments (1, 1, 5)
    with pytest.raises(ValueError, match="triangle"):
        model.validate_parameters(1.0, 1.0, 5.0, 0.0, 1e-3)
    with pytest.raises(ValueError, match="triangle"):
        model.validate_parameters(10.0, 1.0, 1.0, 0.0, 1e-3)
    # a thin plate (equality) is physical
    model.validate_parameters(1.0, 2.0, 3.0, 0.0, 1e-3)


def test_negative_h_is_allowed():
    numeric.substitution({"Ix": 10.0, "Iy": 9.0, "Iz": 4.0, "Ixz": 0.1, "h": -5.0})


def test_numeric_substitution_rejects_unknown_and_nan():
    with pytest.raises(ValueError, match="unknown parameter"):
        numeric.substitution({"Ixx": 1.0})
    with pytest.raises(ValueError, match="h must be finite"):
        numeric.substitution({"h": math.nan})
    with pytest.raises(ValueError, match="positive definite"):
        numeric.substitution({"Ix": 1.0, "Iy": 1.0, "Iz": 1.0, "Ixz": 2.0})
