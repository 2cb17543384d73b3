"""The linker's numbers for the many-bond loop: its code, stiffness and rest length, and the formation window
[length_min, reach] outside which its formation rate k_on(l) is negligible (found by scanning the formation factor
of :mod:`tetherflow.adhesion.kinetics`), with the one-line refusal of a linker whose bond outgrows its Boltzmann
factor; and :func:`formation_rate`, k_on(l) of a spec (kinetics module docstring).
"""

from __future__ import annotations

import math

import numpy as np

from ..validation import ParameterError
from . import defaults as D
from .kinetics import log_formation_factor, unbinding_terms
from .spec import LINKER_KINDS, AdhesionSpec

__all__ = ["formation_rate", "linker_numbers"]


def linker_numbers(spec: AdhesionSpec, formation_terms=None) -> dict:
    """The linker's kernel numbers: code, stiffness k (N/m), rest length (m), and the formation window
    [length_min, reach] (m) outside which k_on(l) < k_on0 exp(-FORMATION_ENERGY_CUTOFF_KBT), found by scanning the
    formation factor; window: the binding-window width used by the adaptive step (m)."""
    lk = spec.linker
    code = LINKER_KINDS.index(lk.kind)
    kbt = spec.kinetics.kbt_j
    k = lk.stiffness_n_per_m
    rest = lk.rest_length_m
    ulogk0, ua, ub, lk0 = formation_terms or unbinding_terms(spec.kinetics.bond)
    w = math.sqrt(kbt / k)
    cut = -D.FORMATION_ENERGY_CUTOFF_KBT
    lmin_hard = -1.0 if lk.two_sided else max(rest - lk.capture_width_m, 0.0)

    def f(ell):
        return log_formation_factor(ell, code, k, rest, lmin_hard, kbt, ulogk0, ua, ub, lk0)

    step = w / 8.0
    hi = rest
    peak = f(rest)
    for _ in range(D.REACH_SCAN_STEPS):
        v = f(hi + step)
        if v < cut:
            break
        peak = max(peak, v)
        hi += step
    else:
        raise ParameterError(_outgrown(spec, f"does not fall below e^{cut:g} of its rest value within "
                                             f"{D.REACH_SCAN_STEPS * step:g} m of the rest length"))
    if spec.kinetics.formation and spec.kinetics.on_rate_1_s > 0 and \
            not math.log(spec.kinetics.on_rate_1_s) + peak <= math.log(D.FORMATION_RATE_MAX_1_S):
        raise ParameterError(_outgrown(spec, f"peaks at k_on0 e^{peak:.3g} = "
                                             f"{_exp_text(math.log(spec.kinetics.on_rate_1_s) + peak)} 1/s, more "
                                             f"than {D.FORMATION_RATE_MAX_1_S:g} 1/s"))
    reach = hi + step
    if lk.two_sided:
        lo = rest
        while lo - step > 0.0 and f(lo - step) >= cut:
            lo -= step
        length_min = max(lo - step, 0.0)
    else:
        length_min = lmin_hard
    window = min(lk.window_m(kbt), (reach - length_min) / 2.0)
    return {"code": code, "k": k, "rest": rest, "length_min": length_min, "reach": reach, "window": window}


def _exp_text(log_value: float) -> str:
    """e^x as a number, or as 10^(x / ln 10) where it overflows."""
    return f"{math.exp(log_value):.3g}" if log_value < 700 else f"1e{log_value / math.log(10):.4g}"


def _outgrown(spec: AdhesionSpec, what: str) -> str:
    """The message for a formation rate k_on0 [k_off(F)/k_off(0)] exp(-E/k_BT) that the bond's force law outgrows.

    In terms of the force F = sigma x of a linker of stiffness sigma, E = F^2 / (2 sigma): the Boltzmann factor is
    exp(-F^2 / (2 sigma k_BT)), which a *softer* linker makes steeper at every force, while log k_off grows like
    a F + b F^2 (Bell: a = x_b / k_BT; Dembo: b = (sigma_b - sigma_ts) / (2 sigma_b^2 k_BT)). The rate falls off
    for every force law when sigma < 1 / (2 k_BT b) and its peak, exp(a^2 sigma k_BT / 2) at F = a sigma k_BT,
    keeps k_on0 times it below FORMATION_RATE_MAX_1_S when sigma < 2 ln(FORMATION_RATE_MAX_1_S / k_on0) /
    (a^2 k_BT): the advice names the softer of the two bounds."""
    lk = spec.linker
    kbt = spec.kinetics.kbt_j
    _, ua, ub, _ = unbinding_terms(spec.kinetics.bond)
    bounds = []
    b = float(np.max(ub)) if ub.size else 0.0
    if b > 0:
        bounds.append(1.0 / (2.0 * kbt * b))
    a = float(np.max(ua)) if ua.size else 0.0
    kon = spec.kinetics.on_rate_1_s
    room = math.log(D.FORMATION_RATE_MAX_1_S / kon) if kon > 0 else D.FORMATION_ENERGY_CUTOFF_KBT
    if a > 0:
        bounds.append(2.0 * max(room, 1.0) / (a * a * kbt))
    advice = (f"use a softer linker (linker.stiffness_n_per_m below ~{min(bounds):.3g} N/m)" if bounds else
              "use a softer linker")
    return (f"linker.stiffness_n_per_m = {lk.stiffness_n_per_m:g} N/m with the {spec.kinetics.bond.kind} bond "
            f"{spec.kinetics.bond.name!r}: its formation rate k_on(l) = k_on0 [k_off(F)/k_off(0)] e^(-E/k_BT) {what}: "
            f"the bond's off-rate grows with force faster than the linker's Boltzmann factor e^(-F^2/(2 k k_BT)) "
            f"falls (a stiffer linker weakens that factor); {advice} or a bond whose off-rate grows more slowly "
            "with force")


def formation_rate(spec, length_m):
    """k_on(l) (1/s) of the spec's linker and bond at base-ligand distance(s) ``length_m`` (vectorised; module doc)."""
    ln = linker_numbers(spec)
    ulogk0, ua, ub, lk0 = unbinding_terms(spec.kinetics.bond)
    lengths = np.asarray(length_m, dtype=float)
    out = np.array([spec.kinetics.on_rate_1_s * math.exp(log_formation_factor(
        float(v), ln["code"], ln["k"], ln["rest"], ln["length_min"], spec.kinetics.kbt_j, ulogk0, ua, ub, lk0))
        for v in lengths.ravel()]).reshape(lengths.shape)
    return float(out) if out.ndim == 0 else out
