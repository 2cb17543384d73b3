"""Tether models (physics.md §4): the sticky-chain uncoiling law and the helix kernel's regimes."""

from __future__ import annotations

import math

import numpy as np
import pytest

import tetherflow as tf
from tetherflow import constants as C
from tetherflow.validation import ParameterError


def test_uncoiling_speed_zero_at_plateau_force():
    h = tf.HelixPilus(3e-6)
    assert h.uncoiling_speed(h.plateau_force_n) == pytest.approx(0.0, abs=1e-20)
    assert h.uncoiling_speed(29e-12) < 0 < h.uncoiling_speed(31e-12)


def test_corner_speed_and_recalled_rate_consistent():
    """v* = dL k_AB(F_ss) = 6 nm/s by construction; the derived k_AB0 matches the recalled 0.016 1/s, and the
    law gives ~70 pN at 2 um/s (physics.md §4)."""
    h = tf.HelixPilus(3e-6)
    kab_ss = h.k_ab0_1_s * math.exp(h.plateau_force_n * h.dx_ab_m / h.kbt_j)
    assert h.subunit_opening_m * kab_ss == pytest.approx(6e-9, rel=1e-12)
    assert h.k_ab0_1_s == pytest.approx(0.016, rel=0.02)
    # force at 2 um/s: invert the law by bisection on the monotone speed
    lo, hi = 30e-12, 200e-12
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if h.uncoiling_speed(mid) < 2e-6 else (lo, mid)
    assert lo == pytest.approx(70e-12, abs=2e-12)


def test_corner_of_force_velocity_curve():
    """Above the corner the speed grows like v* exp((T - F_ss) dx/kBT): the log-slope approaches dx/kBT."""
    h = tf.HelixPilus(3e-6)
    t = np.array([80e-12, 90e-12])
    v = h.uncoiling_speed(t)
    slope = np.diff(np.log(v))[0] / np.diff(t)[0]
    assert slope == pytest.approx(h.dx_ab_m / h.kbt_j, rel=1e-6)


def test_u_max_from_rod_geometry():
    h = tf.HelixPilus(3e-6)
    assert h.u_max_m == pytest.approx(3e-6 / C.PILUS_ROD_RISE_M * C.PILUS_SUBUNIT_OPENING_M)
    assert h.u_max_m == pytest.approx(21e-6, rel=0.01)


def test_helix_caps_force_while_uncoiling_and_stays_coiled_at_low_shear():
    """At 2300 1/s the pilus uncoils and the tension stays near the ~120 pN cap of Zakrisson 2013; at 100 1/s the
    tension never reaches F_ss and the pilus behaves as a stiff rod (same force history as Stiff)."""
    base = tf.presets.scenario(radius="1.5 um", length="3 um", shear_rate_1_s=2300)
    hx = tf.simulate(base.replace(tether=tf.HelixPilus(3e-6)))
    st = tf.simulate(base)
    assert hx.reached_wall
    assert 0 < hx["extension"].max() < tf.HelixPilus(3e-6).u_max_m
    assert 90e-12 < hx.peak()[1] < 140e-12 < st.peak()[1]
    lo = tf.presets.scenario(radius="1.5 um", length="3 um", shear_rate_1_s=100)
    hl = tf.simulate(lo.replace(tether=tf.HelixPilus(3e-6)))
    sl = tf.simulate(lo)
    assert hl["extension"].max() == 0.0
    np.testing.assert_allclose(hl.tension[5:-5], sl.tension[5:-5], rtol=2e-3, atol=1e-15)


def test_helix_fully_uncoiled_becomes_stiff_linker():
    base = tf.presets.scenario(radius="1.5 um", length="3 um", shear_rate_1_s=8000)
    h = tf.HelixPilus(3e-6)
    tr = tf.simulate(base.replace(tether=h))
    u = tr["extension"]
    assert u.max() == pytest.approx(h.u_max_m, rel=1e-12)
    full = u >= h.u_max_m
    # once fully uncoiled the distance to the anchor is fixed at r + L + u_max
    dist = np.hypot(tr["x"], tr["y"])[full]
    np.testing.assert_allclose(dist, 1.5e-6 + 3e-6 + h.u_max_m, rtol=1e-9)


@pytest.mark.parametrize(
    "kwargs, name",
    [({"length_m": -1e-6}, "tether.length_m"), ({"length_m": 3e-6, "dx_ab_m": 6e-9}, "tether.dx_ab_m"),
     ({"length_m": 3e-6, "plateau_force_n": float("nan")}, "tether.plateau_force_n")],
)
def test_helix_validation(kwargs, name):
    with pytest.raises(ParameterError, match=name):
        tf.HelixPilus(**kwargs)


def test_hookean_validation_and_slack():
    with pytest.raises(ParameterError, match="tether.stiffness_n_per_m"):
        tf.Hookean(3e-6, stiffness_n_per_m=0)
    tr = tf.simulate(tf.presets.scenario(shear_rate_1_s=100, tether=tf.Hookean(2e-6, stiffness_n_per_m=200e-6)))
    assert np.all(tr.tension >= 0)
    assert np.all(tr.tension[tr["extension"] <= 0] == 0)


def test_tether_presets():
    from tetherflow.tethers import TETHER_PRESETS, tether_preset

    assert isinstance(tether_preset("t4_pilus", 3e-6), tf.Stiff)
    assert tether_preset("hookean_200", 3e-6).stiffness_n_per_m == pytest.approx(200e-6)
    assert tether_preset("hookean_2000", 3e-6).stiffness_n_per_m == pytest.approx(2000e-6)
    assert isinstance(tether_preset("type1_pilus", 3e-6), tf.HelixPilus)
    assert set(TETHER_PRESETS) >= {"stiff", "t4_pilus", "hookean_200", "hookean_2000", "type1_pilus"}
    with pytest.raises(ParameterError, match="tether preset"):
        tether_preset("rope", 3e-6)


def test_hookean_2000_close_to_stiff_as_paper_says():
    """The paper: with k = 2000 pN/um the response is similar to the stiff tether's."""
    from tetherflow.tethers import tether_preset

    base = tf.presets.scenario(radius="1.5 um", length="3 um", shear_rate_1_s=2300)
    st = tf.simulate(base)
    hk = tf.simulate(base.replace(tether=tether_preset("hookean_2000", 3e-6)))
    assert hk.peak()[1] == pytest.approx(st.peak()[1], rel=0.02)
    assert hk.end_time == pytest.approx(st.end_time, rel=0.05)


def test_helix_series_spring_tends_to_rigid_yielding():
    """A region-I spring in series: as its stiffness grows the force history approaches the rigid-yield model;
    a soft spring delays the wall and lowers the force once the pilus is fully uncoiled (physics.md §4)."""
    base = tf.presets.scenario(radius="1.5 um", length="3 um", shear_rate_1_s=2300)
    rigid = tf.simulate(base.replace(tether=tf.HelixPilus(3e-6)))
    devs = []
    for ks in (1e-3, 1e-2, 1e-1, 1.0):
        sp = tf.simulate(base.replace(tether=tf.HelixPilus(3e-6, series_stiffness_n_per_m=ks)))
        t = np.linspace(0, 0.95, 200) * min(sp.end_time, rigid.end_time)
        devs.append(np.max(np.abs(np.interp(t, sp.t, sp.tension) - np.interp(t, rigid.t, rigid.tension))))
    devs = np.array(devs) / rigid.peak()[1]
    assert np.all(np.diff(devs) < 0)
    assert devs[-1] < 1e-3
    hi = base.replace(flow=tf.Flow(8000))
    stiff_end = tf.simulate(hi.replace(tether=tf.HelixPilus(3e-6)))
    soft_end = tf.simulate(hi.replace(tether=tf.HelixPilus(3e-6, series_stiffness_n_per_m=1e-2)))
    assert soft_end.peak()[1] < 0.5 * stiff_end.peak()[1]
    assert np.all(soft_end.tension >= 0)
