"""How fitted quantities are reported: the SI unit of each quantity kind (JSON, the samples file) and the display
unit a fit file writes (that pint and scenario files read back). Below the fit result, the fit file and the sampler,
which all use it."""

from __future__ import annotations

__all__ = ["DISPLAY_UNITS", "SI_UNITS", "display_quantity"]

#: SI unit of each quantity kind, as reported in JSON.
SI_UNITS = {"rate": "1/s", "length": "m", "stiffness": "N/m", "force": "N", "velocity": "m/s",
            "density": "kg/m^3", "viscosity": "Pa*s"}

#: Display unit and factor from SI per quantity kind (bond spring constants in pN/nm, tether stiffness in pN/um).
DISPLAY_UNITS = {"rate": ("1/s", 1.0), "length": ("nm", 1e9), "stiffness": ("pN/nm", 1e3), "force": ("pN", 1e12),
                 "velocity": ("nm/s", 1e9), "density": ("kg/m^3", 1.0), "viscosity": ("mPa*s", 1e3)}
_DISPLAY_BY_KEY = {"tether.stiffness": ("pN/um", 1e6), "tether.length": ("um", 1e6), "cell.radius": ("um", 1e6)}


def display_quantity(name: str, kind: str, value_si: float, digits: int = 10) -> str:
    """A value as a string with a unit that pint (and scenario files) read back: ``"0.7123 nm"``."""
    unit, fac = _DISPLAY_BY_KEY.get(name, DISPLAY_UNITS.get(kind, ("", 1.0)))
    return f"{value_si * fac:.{digits}g} {unit}".strip()
