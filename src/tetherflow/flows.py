"""Time-dependent shear profiles S(t) as tables for :class:`~tetherflow.scenario.Flow`.

Every argument is named with its SI unit and takes a bare number in it, a string with units or a pint quantity
(``burst("230 1/s", "2300 1/s", start_s="2 ms", duration_s="0.5 ms")``; the one unit rule of
:mod:`tetherflow.units`).

Energetic turbulent events sweep into the viscous sublayer and raise the wall shear rate for milliseconds
(the paper's Discussion, refs 23, 46, 47); these helpers build such profiles as piecewise-linear tables.
"""

from __future__ import annotations

from .scenario import Flow
from .units import as_si
from .validation import check_real


def constant(rate_1_s: float) -> Flow:
    """Constant shear rate (1/s)."""
    return Flow(shear_rate_1_s=rate_1_s)


def step(before_1_s: float, after_1_s: float, at_s: float, rise_s: float = 0.0) -> Flow:
    """S = before until ``at_s``, then a linear ramp of ``rise_s`` (0 = a jump within one step) to ``after``."""
    before_1_s, after_1_s = as_si("flow.before_1_s", before_1_s, "rate"), as_si("flow.after_1_s", after_1_s, "rate")
    at_s, rise_s = as_si("flow.at_s", at_s, "time"), as_si("flow.rise_s", rise_s, "time")
    check_real("flow.at_s", at_s, gt=0, unit="s")
    rise = check_real("flow.rise_s", rise_s, ge=0, unit="s")
    rise = rise if rise > 0 else at_s * 1e-9
    ref = max(before_1_s, after_1_s)
    return Flow(ref, times_s=(0.0, at_s, at_s + rise), rates_1_s=(before_1_s, before_1_s, after_1_s))


def burst(base_1_s: float, peak_1_s: float, start_s: float, duration_s: float, rise_s: float | None = None) -> Flow:
    """A trapezoidal burst: base, ramp up over ``rise_s`` at ``start_s``, hold ``peak`` for ``duration_s``, ramp
    back down over ``rise_s``, base again. ``rise_s`` defaults to a tenth of the duration."""
    base_1_s, peak_1_s = as_si("flow.base_1_s", base_1_s, "rate"), as_si("flow.peak_1_s", peak_1_s, "rate")
    start_s, duration_s = as_si("flow.start_s", start_s, "time"), as_si("flow.duration_s", duration_s, "time")
    rise_s = None if rise_s is None else as_si("flow.rise_s", rise_s, "time")
    check_real("flow.start_s", start_s, ge=0, unit="s")
    dur = check_real("flow.duration_s", duration_s, gt=0, unit="s")
    rise = dur / 10 if rise_s is None else check_real("flow.rise_s", rise_s, gt=0, unit="s")
    t0 = start_s
    times = (0.0, t0, t0 + rise, t0 + rise + dur, t0 + 2 * rise + dur) if t0 > 0 else (
        0.0, rise, rise + dur, 2 * rise + dur)
    rates = (base_1_s, base_1_s, peak_1_s, peak_1_s, base_1_s) if t0 > 0 else (base_1_s, peak_1_s, peak_1_s, base_1_s)
    return Flow(max(base_1_s, peak_1_s), times_s=times, rates_1_s=rates)

