"""Physical quantities in scene files: the one place where units are parsed.

A quantity field accepts a plain number, taken to be in SI, or a string with units
(``"0.7 mm"``, ``"7 km/s"``, ``"108.1 GPa"``) that pint converts to SI. Inside the
toolkit every quantity is a float in SI (m, s, kg, Pa).

The pint registry is built on first use (about 0.3 s, most of it importing pint), so
scenes written in plain SI numbers never pay for it.

Example
-------
>>> from pydantic import TypeAdapter
>>> TypeAdapter(Length).validate_python("0.7 mm")
0.0007
"""

from __future__ import annotations

import functools
import math
from typing import Annotated, Any

from pydantic import AfterValidator, BeforeValidator, Field, PlainSerializer

__all__ = [
    "Density",
    "Length",
    "Pressure",
    "Speed",
    "Time",
    "quantity",
    "to_si",
]


@functools.cache
def _registry():
    import pint

    try:  # pint keeps the parsed definitions in the user's cache folder: 5x faster start
        return pint.UnitRegistry(cache_folder=":auto:")
    except OSError:
        return pint.UnitRegistry()


def to_si(value: Any, unit: str) -> float:
    """Convert a number (already SI) or a string with units to a float in `unit`.

    Parameters
    ----------
    value : float, int or str
        ``3e-3`` or ``"3 mm"``.
    unit : str
        The SI unit the result is expressed in, e.g. ``"m"``, ``"m/s"``, ``"Pa"``.

    Raises
    ------
    ValueError
        If the string does not parse, or its dimension is not that of `unit`.
    """
    if isinstance(value, bool):
        raise ValueError(f"expected a number or a string with units of {unit}, got {value!r}")
    if isinstance(value, int | float):
        return float(value)
    if not isinstance(value, str):
        raise ValueError(f"expected a number or a string with units of {unit}, got {value!r}")
    ureg = _registry()
    try:
        parsed = ureg.Quantity(value.strip())
    except Exception as exc:  # pint's parser raises many kinds, AssertionError among them
        raise ValueError(f"cannot read {value!r} as a quantity in {unit} ({exc})") from None
    if not isinstance(parsed, ureg.Quantity):  # a bare number in a string, e.g. "3"
        return float(parsed)
    target = ureg.Quantity(1.0, unit)
    if parsed.dimensionality != target.dimensionality:
        raise ValueError(
            f"{value!r} is not in units of {unit}: it has dimension "
            f"{parsed.dimensionality}, expected {target.dimensionality}"
        )
    # 15 significant digits: "0.07 cm", "0.7 mm" and 7e-4 are one value, and one cache key
    return float(f"{float(parsed.to(unit).magnitude):.15g}")


def _finite(x: float) -> float:
    if not math.isfinite(x):
        raise ValueError(f"must be finite, got {x}")
    return x


def quantity(unit: str, **constraints: float) -> Any:
    """An annotated float type for pydantic models, in SI `unit`.

    ``constraints`` are pydantic's numeric bounds (``gt``, ``ge``, ``lt``, ``le``) in SI.

    Example
    -------
    >>> PositiveLength = quantity("m", gt=0)
    """
    return Annotated[
        float,
        BeforeValidator(functools.partial(to_si, unit=unit)),
        AfterValidator(_finite),
        Field(json_schema_extra={"unit": unit}, **constraints),
        PlainSerializer(float, return_type=float),
    ]


Length = quantity("m", gt=0)
Time = quantity("s", gt=0)
Speed = quantity("m/s")
Pressure = quantity("Pa")
Density = quantity("kg/m^3", gt=0)
