"""Property tests (Hypothesis) on the engine: invariants that must hold for every valid input."""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import tetherflow as tf

cases = st.fixed_dictionaries(
    {
        "radius": st.floats(0.3e-6, 10e-6),
        "length_over_r": st.floats(0.5, 8.0),
        "shear": st.floats(1.0, 1e4),
        "rho_s": st.floats(900.0, 2000.0),
        "preset": st.sampled_from(["zakrisson2015", "exact"]),
        "variant": st.sampled_from(list(tf.VARIANTS)),
        "tether": st.sampled_from(["stiff", "hookean", "helix"]),
    }
)


def _scenario(c):
    r = c["radius"]
    L = c["length_over_r"] * r
    teth = {"stiff": tf.Stiff(L), "hookean": tf.Hookean(L, stiffness_n_per_m=2e-3),
            "helix": tf.HelixPilus(L)}[c["tether"]]
    return tf.presets.scenario(
        c["preset"], radius_m=r, length_m=L, shear_rate_1_s=c["shear"], tether=teth, variant=c["variant"],
        cell_density_kg_m3=c["rho_s"], numerics=tf.Numerics(steps_per_shear_time=100, max_shear_times=40),
    )


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(cases)
def test_every_valid_scenario_gives_finite_forces_and_a_stop_reason(c):
    tr = tf.simulate(_scenario(c))
    if tr.status == "invalid":
        # only where a model's range was left grossly (the near-wall lift grows with y far from the wall and can
        # throw a buoyant cell on a soft spring away) or the numbers failed: the run says why, with no numbers that
        # look fine, and it does not crash (a pilus whose run blows up also reports its tension solve failing on the
        # non-finite state, e.g. helix, exact, no_basset, r = 7.97 um, S = 4125 1/s, rho_s = 900: Re 3658)
        assert tr.invalid
        assert all(r.split(":")[0] in ("lift", "reynolds", "non_finite", "resolution", "tension", "solver")
                   for r in tr.invalid)
        assert np.isnan(tr.peak()[1])
        return
    assert not tr.invalid
    assert tr.stop_reason in ("wall", "time_limit")
    for name, arr in tr.data.items():
        assert np.all(np.isfinite(arr)), name
    assert np.all(np.diff(tr.t) > 0)
    r = c["radius"]
    assert np.all(tr["y"] >= 1.2 * r * (1 - 1e-12))
    if tr.stop_reason == "wall":
        assert abs(tr["y"][-1] - 1.2 * r) < 1e-9 * r
    # the cell moves downstream of the anchor (it may climb back: buoyancy at low shear or lift at high shear can
    # hold it at an equilibrium angle above the wall)
    if c["tether"] == "stiff":
        assert np.all(tr["x"] >= -1e-15)
        assert np.all(np.hypot(tr["x"], tr["y"]) == np.hypot(tr["x"][0], tr["y"][0])) or np.allclose(
            np.hypot(tr["x"], tr["y"]), c["radius"] * (1 + c["length_over_r"]), rtol=1e-12
        )


@settings(max_examples=25, deadline=None)
@given(st.floats(1.0, 1e4), st.floats(0.5e-6, 5e-6), st.floats(500.0, 3000.0), st.floats(800.0, 1500.0))
def test_stokes_variant_is_independent_of_densities(shear, r, rho_s, rho_f):
    base = tf.presets.scenario(radius_m=r, length_m=2 * r, shear_rate_1_s=shear, variant="stokes")
    a = tf.simulate(base)
    b = tf.simulate(base.replace(cell=tf.Cell(r, rho_s), fluid=tf.Fluid(density_kg_m3=rho_f)))
    np.testing.assert_allclose(a.tension, b.tension, rtol=1e-12, atol=0)


@settings(max_examples=25, deadline=None)
@given(st.floats(1.0, 1e4), st.floats(0.5e-6, 5e-6))
def test_stokes_scales_linearly_with_shear_in_shear_time(shear, r):
    """Stokes drag only: T / (6 pi eta r R S) as a function of S t does not depend on S (exact scaling)."""
    a = tf.simulate(tf.presets.scenario(radius_m=r, length_m=2 * r, shear_rate_1_s=shear, variant="stokes"))
    b = tf.simulate(tf.presets.scenario(radius_m=r, length_m=2 * r, shear_rate_1_s=10 * shear, variant="stokes"))
    assert len(a.t) == len(b.t)
    np.testing.assert_allclose(10 * a.tension, b.tension, rtol=1e-9)
    np.testing.assert_allclose(a.t, 10 * b.t, rtol=1e-12)
