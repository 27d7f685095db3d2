"""Units at the edges: brake line pressure parsing and formatting (FRF value units are in :mod:`modaltool.io.units`).

Inside modaltool everything is SI (Pa, m, s, N, rad/s); text at the CLI and in files may use
other units and is converted here, once.
"""

from __future__ import annotations

import math
import re

from .errors import ParameterError

#: Pascal per unit for the pressure units a brake engineer writes.
PRESSURE_UNITS: dict[str, float] = {
    "pa": 1.0,
    "kpa": 1e3,
    "mpa": 1e6,
    "bar": 1e5,
    "mbar": 1e2,
    "psi": 6894.757293168361,
}

_PRESSURE_RE = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([a-zA-Z]*)\s*$")


def parse_pressure(text: str) -> float:
    """Parse a line pressure such as ``0.6MPa``, ``600kPa``, ``6bar``, ``87psi`` into Pa.

    A bare number is accepted only for zero (``0``): any other value without a unit is
    ambiguous (MPa? bar?) and refused.

    Raises
    ------
    ParameterError
        Unknown unit, missing unit, negative or non-finite value.
    """
    match = _PRESSURE_RE.match(str(text))
    if not match:
        raise ParameterError(f"pressure {text!r} is not a number with a unit (e.g. 0.6MPa, 6bar, 87psi)")
    value, unit = float(match.group(1)), match.group(2).lower()
    if not math.isfinite(value) or value < 0:
        raise ParameterError(f"pressure {text!r} must be a finite value >= 0")
    if unit == "":
        if value == 0:
            return 0.0
        raise ParameterError(f"pressure {text!r} has no unit; write e.g. {value:g}MPa or {value:g}bar")
    if unit not in PRESSURE_UNITS:
        known = ", ".join(("Pa", "kPa", "MPa", "bar", "mbar", "psi"))
        raise ParameterError(f"pressure {text!r}: unknown unit {match.group(2)!r} (known: {known})")
    return value * PRESSURE_UNITS[unit]


def format_pressure(pressure_pa: float | None) -> str:
    """Format a pressure in Pa as MPa for labels and keys, e.g. ``600000.0 -> '0.6MPa'``.

    ``None`` (an unknown condition) formats as ``'unknown'``.
    """
    if pressure_pa is None:
        return "unknown"
    return f"{pressure_pa / 1e6:.6g}MPa"


def same_pressure(a_pa: float | None, b_pa: float | None) -> bool:
    """Whether two pressures name the same test condition.

    Tolerance max(1 kPa, 1 %): ``87psi`` (0.59985 MPa) is the 0.6 MPa condition, but 0.5 MPa is not.
    """
    if a_pa is None or b_pa is None:
        return a_pa is None and b_pa is None
    return abs(a_pa - b_pa) <= max(1e3, 0.01 * max(abs(a_pa), abs(b_pa)))
