"""Thermal motion of the tethered sphere in the single-tether engine (``forces.brownian``; physics.md §11).

The overdamped Ito equation of Brownian dynamics (Ermak & McCammon 1978, J. Chem. Phys. 69, 1352; physics.md §11)

    dq = M F dt + k_BT (div M) dt + sqrt(2 k_BT) M^(1/2) dW

is taken into the engine's overdamped step as a **thermal force** F_B added to the fluid force of the step:
the step solves R v = F + F_B with R = M^-1 the engine's own wall-corrected resistance (the drag of
:func:`tetherflow.engine.forces.wall_factors`, so that noise and friction obey the fluctuation-dissipation theorem
with the same mobility and the equilibrium is Boltzmann), and

    F_B = sqrt(2 k_BT / dt) R^(1/2) xi + R k_BT div M

gives the displacement M F_B dt = sqrt(2 k_BT dt) M^(1/2) xi + k_BT div M dt of the Ito equation when nothing else
acts, and lets the tether (a spring, a constraint) respond to it as to any force. The sphere of this engine does
not rotate (physics.md §3.1), so M is diagonal in (x, y): M_xx = 1/(6 pi eta a c_trans(h)), M_yy =
1/(6 pi eta a c_normal(h)) (:func:`tetherflow.brownian.mobility` with f_r = 0), and div M = (0, dM_yy/dy).

By tether kind:

- **free sphere, Hookean tether** (x and y free): F_B as above in (x, y), the drift k_BT dM_yy/dy from the
  analytic slope of the normal factor (:func:`tetherflow.brownian.schaffer_normal_slope`,
  :func:`tetherflow.brownian.fitted_normal_slope`), i.e. the force F_y = -k_BT d ln c_normal/dy. The Hookean
  step moves the centre in polar coordinates about the anchor (R' = R + v_r dt, theta' = theta + v_t dt/R), which
  drops the second-order (Ito) terms of the change of coordinates: for X = (R sin theta, R cos theta) with
  diffusion D = k_BT M, Ito's lemma gives dR = ... + (t.D.t / R) dt and R dtheta = ... - 2 (e_r.D.t / R) dt
  (e_r = (sin, cos), t = (cos, -sin); the Hessians of R and of atan2(x, y)). They are added as the force R times
  that velocity (without them the mean gap of a spring-held sphere 0.15 a above the wall came out 3 % low,
  tests/test_brownian_engine.py; with them it is Boltzmann's). The implicit
  spring step damps the noise as backward Euler damps an Ornstein-Uhlenbeck process: the stretch variance is
  (k_BT/k)/(1 + dt/(2 tau)), tau = 6 pi eta a C/k the relaxation time; choose dt << tau.
- **stiff tether** (the centre on the arc R = R0 about the anchor, angle theta): the rod is a holonomic constraint
  and its configuration space is the arc, with the constant metric R0^2 (the arc length is R0 theta). The noise and
  the drift are those of the 1-D Ito equation on the arc, with the angular mobility about the anchor
  M_theta = 1/(R0^2 zeta_t), zeta_t = t.R.t = 6 pi eta a (c_trans cos^2 theta + c_normal sin^2 theta) the
  resistance along the tangent t = (cos theta, -sin theta): F_B = t [sqrt(2 k_BT zeta_t/dt) xi + F_d], with the drift
  force F_d = zeta_t R0 k_BT dM_theta/dtheta = -k_BT zeta_t'(theta)/(R0 zeta_t) (the tangential velocity
  R0 k_BT dM_theta/dtheta, derived here). No radial noise is added: the rod takes up radial forces as tension, and
  a white radial force would make the tension, and so the bond's rate, white noise of variance ~1/dt. No Fixman
  metric term is needed: the Fixman correction is k_BT/2 ln det G of the metric G of the constrained coordinates
  (Fixman 1974, PNAS 71, 3050; Hinch 1994, J. Fluid Mech. 271, 219), and on a circle of fixed radius G = R0^2 is a
  constant, so a rigid rod and the stiff limit of a spring give the same Boltzmann distribution in theta,
  P(theta) ~ exp(-U(theta)/k_BT). zeta_t' takes the exact slope of c_normal and a central difference of c_trans
  (relative step 1e-6 of the gap; truncation ~1e-12, round-off ~1e-10 relative).
- **helix pilus**: as the stiff rod, on the arc at its current length R0 + u: the pilus' length follows its
  uncoiling law, which is already a thermally activated (Bell-type) rate law of the helix (physics.md §4), and
  the tension it sees is not made white noise.

The drift "rfd" replaces the analytic slopes by one random-finite-difference sample (Delong, Usabiaga & Donev 2014,
J. Chem. Phys. 140, 134110): (k_BT/delta) [M(q + delta w/2) - M(q - delta w/2)] w with w a standard normal (in y,
or in theta on the arc), the same drift in the mean; "none" leaves it out (wrong: for the validation tests).

The Gaussian numbers come from the engines' splitmix64 generator (:func:`tetherflow.brownian.rng_normal`), its state
from ``numerics.seed`` (:func:`thermal_state`): the same seed gives the same numbers, bit for bit.
"""

from __future__ import annotations

import math

import numpy as np

from .._codes import DRIFT_ITO, DRIFT_RFD, KIND_FREE, KIND_HOOKEAN, NORMAL_BRENNER
from .._jit import jit
from .._rng import rng_uniform
from ..brownian import RFD_DELTA_RADII, fitted_normal_slope, rng_normal, schaffer_normal_slope
from ..hydro.resistance import NORMAL_FIT_COEFS
from .forces import wall_factors

__all__ = ["arc_resistance", "thermal_force", "thermal_normals", "thermal_state", "thermal_summary"]

#: Relative step (of the gap h - 1) of the central difference of the parallel factor c_trans(h).
TRANS_SLOPE_STEP = 1e-6


def thermal_state(seed: int) -> int:
    """The splitmix64 state a run starts from, from ``numerics.seed`` (numpy's SeedSequence, as
    :func:`tetherflow.brownian.simulate_free_sphere`), kept to 63 bits so that it travels in the int64 flag vector
    (tetherflow._codes F_SEED) without a sign."""
    s = int(np.random.SeedSequence(int(seed)).generate_state(1, np.uint64)[0])
    return s & (2**63 - 1)


def thermal_summary(scenario) -> str:
    """One line for people (``tetherflow run``/``info``): the temperature, k_BT, the drift, the seed and the free
    sphere's far-field diffusion coefficient D = k_BT/(6 pi eta a) (Einstein 1905)."""
    kbt = scenario.fluid.kbt_j
    d = kbt / (6 * math.pi * scenario.fluid.viscosity_pa_s * scenario.cell.radius_m)
    return (f"Brownian motion on: T = {scenario.fluid.temperature_k:.5g} K (k_BT = {kbt * 1e21:.4g} pN nm), drift "
            f"{scenario.forces.brownian_drift}, seed {scenario.numerics.seed}; far from the wall D = {d * 1e12:.4g} "
            "um^2/s")


@jit
def thermal_normals(state, drift):
    """(xi_1, xi_2, w): the step's two standard normals of the noise, both branches of one Box-Muller pair (Box &
    Muller 1958: R cos(phi) and R sin(phi) are independent), and, for the "rfd" drift, the one of the random finite
    difference (:func:`tetherflow.brownian.rng_normal`; 0 otherwise: no number drawn), from the splitmix64
    ``state``."""
    u1 = rng_uniform(state)
    u2 = rng_uniform(state)
    rad = math.sqrt(-2.0 * math.log1p(-u1))
    phi = 2.0 * math.pi * u2
    w = rng_normal(state) if drift == DRIFT_RFD else 0.0
    return rad * math.cos(phi), rad * math.sin(phi), w


@jit
def normal_factor_slope(h, norm, norm_model):
    """(c_normal, dc_normal/dh) of the engine's normal factor (forces.wall_factors): Brenner's lambda through the
    fit the engine evaluates (:func:`tetherflow.brownian.fitted_normal_slope`), Schaffer's interpolation
    (:func:`tetherflow.brownian.schaffer_normal_slope`), or (1, 0) with the correction off."""
    if norm == 0:
        return 1.0, 0.0
    if norm_model == NORMAL_BRENNER:
        return fitted_normal_slope(h, NORMAL_FIT_COEFS)
    return schaffer_normal_slope(h)


@jit
def trans_factor_slope(h, par, par_model):
    """(c_trans, dc_trans/dh) of the engine's parallel translation factor (forces.wall_factors); the slope by a
    central difference of relative step TRANS_SLOPE_STEP of the gap (0 with the correction off)."""
    ct = wall_factors(h, par, par_model, 0, 0)[1]
    if par == 0:
        return ct, 0.0
    d = TRANS_SLOPE_STEP * (h - 1.0)
    hi = wall_factors(h + d, par, par_model, 0, 0)[1]
    lo = wall_factors(h - d, par, par_model, 0, 0)[1]
    return ct, (hi - lo) / (2.0 * d)


@jit
def arc_resistance(rad, sn, cs, r, d6, par, par_model, norm, norm_model):
    """zeta_t = 6 pi eta a (c_trans cos^2 theta + c_normal sin^2 theta) (N s/m): the resistance along the tangent of
    the arc of radius ``rad`` about the anchor at angle theta (sin, cos = sn, cs), centre height rad cos theta."""
    h = rad * cs / r
    ct = wall_factors(h, par, par_model, 0, 0)[1]
    cn = wall_factors(h, 0, 0, norm, norm_model)[2]
    return d6 * (ct * cs * cs + cn * sn * sn)


@jit
def thermal_force(kind, drift, d6, r, kbt, dt, ys, sn, cs, rad, ctd, cnd, par, par_model, norm, norm_model, xi1, xi2,
                  w):
    """The thermal force (F_Bx, F_By) (N) of one step of length dt (s) and the thermal velocity u_x (m/s) of the
    sphere it stands for (the lift is given the velocity without it), by tether kind (see the module doc).

    ``d6`` = 6 pi eta a, ``r`` = a, ``kbt`` = k_BT (J); the geometry at the start of the step (Ito): the centre
    height ``ys``, the angle's (sin, cos) and the anchor distance ``rad`` (tethered kinds); the drag's resistances
    there, ``ctd`` = 6 pi eta a c_trans and ``cnd`` = 6 pi eta a c_normal (N s/m, :func:`.forces.fluid_affine`'s);
    the switches and models of the drag; ``xi1``, ``xi2``, ``w`` from :func:`thermal_normals`. NaN where a factor
    is not defined (h <= 1).
    """
    s = math.sqrt(2.0 * kbt / dt)
    if kind == KIND_FREE or kind == KIND_HOOKEAN:
        h = ys / r
        cn = cnd / d6
        dcn = normal_factor_slope(h, norm, norm_model)[1]
        fx = s * math.sqrt(ctd) * xi1
        fy = s * math.sqrt(cnd) * xi2
        if drift == DRIFT_ITO:
            fy -= kbt * dcn / (r * cn)  # R_yy k_BT dM_yy/dy = -k_BT d ln c_normal / dy
        elif drift == DRIFT_RFD:
            dh = 0.5 * RFD_DELTA_RADII * w
            if not (h - abs(dh) > 1.0):
                return math.nan, math.nan, math.nan
            cp = wall_factors(h + dh, 0, 0, norm, norm_model)[2]
            cm = wall_factors(h - dh, 0, 0, norm, norm_model)[2]
            fy += cnd * kbt / (RFD_DELTA_RADII * r) * (1.0 / (d6 * cp) - 1.0 / (d6 * cm)) * w
        if kind == KIND_HOOKEAN:
            # the spring's step moves the centre in polar form (R, theta) about the anchor (tethers._polar): the
            # Ito terms of that change of coordinates (second order in the noise, see the module doc)
            dxx = kbt / ctd
            dyy = kbt / cnd
            v_r = (cs * cs * dxx + sn * sn * dyy) / rad
            v_t = -2.0 * sn * cs * (dxx - dyy) / rad
            fx += ctd * (v_r * sn + v_t * cs)
            fy += cnd * (v_r * cs - v_t * sn)
        return fx, fy, fx / ctd
    # on the arc about the anchor (stiff rod, pilus): tangent t = (cos, -sin)
    zeta = ctd * cs * cs + cnd * sn * sn  # arc_resistance at the step's geometry, from the drag's own values
    ft = s * math.sqrt(zeta) * xi1
    if drift == DRIFT_ITO:
        h = rad * cs / r
        dct = trans_factor_slope(h, par, par_model)[1]
        dcn = normal_factor_slope(h, norm, norm_model)[1]
        ct = ctd / d6
        cn = cnd / d6
        dh_dth = -rad * sn / r
        dzeta = d6 * ((dct * cs * cs + dcn * sn * sn) * dh_dth + 2.0 * sn * cs * (cn - ct))
        ft -= kbt * dzeta / (rad * zeta)
    elif drift == DRIFT_RFD:
        th = math.atan2(sn, cs)
        dth = RFD_DELTA_RADII * r / rad
        tp = th + 0.5 * dth * w
        tm = th - 0.5 * dth * w
        zp = arc_resistance(rad, math.sin(tp), math.cos(tp), r, d6, par, par_model, norm, norm_model)
        zm = arc_resistance(rad, math.sin(tm), math.cos(tm), r, d6, par, par_model, norm, norm_model)
        # tangential drift velocity rad * (k_BT/dth) [M_th(+) - M_th(-)] w, M_th = 1/(rad^2 zeta); force zeta * it
        ft += zeta * kbt / (dth * rad) * (1.0 / zp - 1.0 / zm) * w
    return ft * cs, -ft * sn, ft * cs / zeta
