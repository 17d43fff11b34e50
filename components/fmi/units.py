"""Units of FMU variables and their conversion to SI, as FMI 2.0 and 3.0 define them.

A model description may declare ``<Unit name="MPa"><BaseUnit kg="1" m="-1" s="-2"
factor="1e6"/></Unit>`` in its ``UnitDefinitions``: a value ``x`` of a variable in that unit is
``factor * x + offset`` in the SI unit of the BaseUnit's exponents. :func:`si_conversion` reads
the unit a variable declares (its own ``unit`` or its ``declaredType``'s) and returns the
:class:`Conversion` between it and an SI unit of :data:`SI_UNITS`:

- no unit declared: taken as SI (identity);
- a unit with a BaseUnit whose exponents equal the SI unit's: its factor and offset;
- a unit the model description defines without a BaseUnit: accepted only if its name is the SI
  unit's name;
- anything else (a unit name UnitDefinitions lacks, which fmpy already refuses when it reads the
  model description; other exponents; a zero or non-finite factor; an offset on a
  ``relativeQuantity``) raises :class:`UnitError`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["BASE_UNITS", "SI_UNITS", "Conversion", "UnitError", "declared_unit", "si_conversion"]

#: The exponents of a BaseUnit, in FMI's order.
BASE_UNITS = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")

#: SI units by name: the exponents of their base units (absent = 0).
SI_UNITS: dict[str, dict[str, int]] = {
    "1": {},
    "m": {"m": 1},
    "m/s": {"m": 1, "s": -1},
    "Pa": {"kg": 1, "m": -1, "s": -2},
    "K": {"K": 1},
}


class UnitError(ValueError):
    """A variable's declared unit cannot be converted to the SI unit it is used as."""


@dataclass(frozen=True)
class Conversion:
    """``value_SI = factor * value_FMU + offset`` for a variable in unit ``unit`` (None: none
    declared, taken as SI)."""

    unit: str | None
    factor: float = 1.0
    offset: float = 0.0

    @property
    def identity(self) -> bool:
        """True if values pass unchanged (SI, or no unit declared)."""
        return self.factor == 1.0 and self.offset == 0.0

    def to_fmu(self, si: np.ndarray, out: np.ndarray) -> None:
        """Write ``(si - offset) / factor`` into ``out`` (in place, vectorised)."""
        if self.identity:
            out[...] = si
        else:
            np.subtract(si, self.offset, out=out)
            out /= self.factor

    def to_si(self, value: np.ndarray) -> np.ndarray:
        """``factor * value + offset`` (``value`` itself when the conversion is the identity)."""
        return value if self.identity else self.factor * value + self.offset

    def describe(self, si_unit: str) -> str:
        """E.g. ``MPa, converted: Pa = 1e+06 x``, ``degC, converted: K = x + 273.15``, ``Pa``,
        ``no unit (taken as Pa)``."""
        if self.unit is None:
            return f"no unit (taken as {si_unit})"
        if self.identity:
            return self.unit
        scale = "x" if self.factor == 1.0 else f"{self.factor:g} x"
        shift = f" {'+' if self.offset > 0 else '-'} {abs(self.offset):g}" if self.offset else ""
        return f"{self.unit}, converted: {si_unit} = {scale}{shift}"


def declared_unit(var) -> str | None:
    """The unit an fmpy ModelVariable declares: its own, else its declared type's (or None)."""
    unit = var.unit or (var.declaredType.unit if var.declaredType is not None else None)
    return unit or None


def _dimension(exponents: dict[str, int]) -> str:
    """``kg^1 m^-1 s^-2``; ``1`` when dimensionless."""
    return " ".join(f"{b}^{e}" for b, e in exponents.items() if e) or "1"


def si_conversion(md, var, si_unit: str, use: str) -> Conversion:
    """The conversion of fmpy variable ``var`` of model description ``md`` to ``si_unit`` (a key
    of :data:`SI_UNITS`); ``use`` names what needs it in messages (e.g. ``field T``)."""
    want = SI_UNITS[si_unit]
    unit = declared_unit(var)
    if unit is None:
        return Conversion(None)
    definition = next((u for u in md.unitDefinitions if u.name == unit), None)
    base = definition.baseUnit if definition is not None else None
    if base is None:
        if definition is not None and unit == si_unit:
            return Conversion(unit)
        where = "has no <BaseUnit> in" if definition is not None else "is not defined in"
        raise UnitError(
            f"variable {var.name!r} has unit {unit!r}, which {where} the model description's "
            f"UnitDefinitions, but {use} needs {si_unit}: define {unit!r} with a <BaseUnit> "
            "(its SI exponents, factor and offset)")
    exponents = {b: int(getattr(base, b)) for b in BASE_UNITS}
    if exponents != {b: want.get(b, 0) for b in BASE_UNITS}:
        raise UnitError(f"variable {var.name!r} has unit {unit!r} ({_dimension(exponents)}), "
                        f"but {use} needs {si_unit} ({_dimension(want)})")
    factor, offset = float(base.factor), float(base.offset)
    if not (math.isfinite(factor) and factor != 0.0 and math.isfinite(offset)):
        raise UnitError(f"variable {var.name!r} has unit {unit!r} with factor = {factor:g}, "
                        f"offset = {offset:g}, but {use} needs {si_unit} = factor x + offset "
                        "with a finite, non-zero factor")
    relative = var.relativeQuantity or bool(getattr(var.declaredType, "relativeQuantity", False))
    if relative and offset:
        raise UnitError(f"variable {var.name!r} has unit {unit!r} with relativeQuantity = true (a "
                        f"difference, whose offset FMI ignores), but {use} needs {si_unit} (an "
                        "absolute value)")
    return Conversion(unit, factor, offset)
