import math

import pytest
from pydantic import TypeAdapter, ValidationError

from pipelines.units import Length, Pressure, Speed, quantity, to_si


@pytest.mark.parametrize(
    "text, unit, expected",
    [
        ("0.7 mm", "m", 7e-4),
        ("7 km/s", "m/s", 7000.0),
        ("108.1 GPa", "Pa", 108.1e9),
        ("9440 kg/m^3", "kg/m^3", 9440.0),
        ("10 us", "s", 1e-5),
        ("1 inch", "m", 0.0254),
        ("20 um", "m", 2e-5),
    ],
)
def test_strings_with_units_convert_to_si(text, unit, expected):
    assert math.isclose(to_si(text, unit), expected, rel_tol=1e-12)


def test_plain_numbers_are_si():
    assert to_si(3, "m") == 3.0 and isinstance(to_si(3, "m"), float)
    assert to_si(2.5e-3, "m") == 2.5e-3


@pytest.mark.parametrize("bad", ["3 kg", "2 s", "5 MPa"])
def test_wrong_dimension_is_refused_with_what_was_expected(bad):
    with pytest.raises(ValueError, match=r"not in units of m.*dimension"):
        to_si(bad, "m")


@pytest.mark.parametrize("bad", [True, None, [1], "three metres", "1 furlongs/fortnight^"])
def test_non_quantities_are_refused(bad):
    with pytest.raises(ValueError):
        to_si(bad, "m")


def test_annotated_types_validate_and_bound():
    assert TypeAdapter(Length).validate_python("2 mm") == pytest.approx(2e-3)
    assert TypeAdapter(Speed).validate_python("-3 m/s") == -3.0  # speeds may be negative
    assert TypeAdapter(Pressure).validate_python("1 bar") == pytest.approx(1e5)
    with pytest.raises(ValidationError, match="greater than 0"):
        TypeAdapter(Length).validate_python("-1 mm")
    with pytest.raises(ValidationError, match="finite"):
        TypeAdapter(quantity("m")).validate_python(float("inf"))
