"""Many-bond runs that could not finish, could not fit, or would report noise (issue 18, items 10-13, 23-26):
each reproducer of ../shared/repro/ rebuilt from the example file, refused before any work (one line naming the
file's key, exit code 2, no file) or stopped as soon as it is invalid; summaries from every step, whatever the
sample interval; a velocity floor at vanishing shear; the file's keys in messages; area on-rates on sweep axes."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from typer.testing import CliRunner

from tetherflow import adhesion as ad
from tetherflow import scenario_file
from tetherflow.adhesion import layout as K
from tetherflow.adhesion import outcomes as O
from tetherflow.adhesion.engine import check_case, cost, pack
from tetherflow.adhesion.file import example_text, file_keys
from tetherflow.adhesion.hydro import parallel_diffusivity
from tetherflow.cli import app
from tetherflow.sweep import plan_sweep
from tetherflow.validation import ParameterError

runner = CliRunner()


def _example(*changes):
    """The example file (examples/rolling.toml: the PSGL-1 leukocyte at 10 1/s, 20000 sites, 0.5 s) with lines
    replaced, as the reproducers were made: ``(old line, new line)`` pairs, or a line to append."""
    text = example_text("case.toml")
    for ch in changes:
        if isinstance(ch, tuple):
            assert ch[0] in text, ch[0]
            text = text.replace(ch[0], ch[1])
        else:
            text += ch + "\n"
    return text


def _load(*changes):
    sf = scenario_file.loads(_example(*changes))
    return sf.scenario, sf.adhesion


def _refused(tmp_path, text, *words):
    """`tetherflow run` on the text: exit code 2, one line naming every word, no file left."""
    p = tmp_path / "case.toml"
    p.write_text(text)
    out = tmp_path / "case.nc"
    res = runner.invoke(app, ["run", str(p), "-o", str(out), "--seed", "1", "--csv"])
    assert res.exit_code == 2, res.output
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), res.stderr
    for w in words:
        assert w in lines[0], lines[0]
    assert sorted(x.name for x in tmp_path.iterdir()) == ["case.toml"]
    return lines[0]


SHEAR = ('shear_rate = "10 1/s"', )
NUM = ('duration = "0.5 s"\nsample_interval = "1 ms"', )

#: adh_hang: each would run for tens of minutes to hours, and is refused by its cost estimate before any work.
#: shear_1e5 and gap_huge (a cell far from the wall moving with the flow at 10 m/s) could not finish under the step
#: rule bounded by the binding window (a site moves at most max_move windows a step), which max_move = 1 restores;
#: with the default rule (formation hazards in closed form along a step) both are affordable
#: (test_fast_cells_are_affordable_without_the_window_bound).
OLD_RULE = 'max_move = 1\n'
HANG = {
    "shear_1e5": [(SHEAR[0], 'shear_rate = "1e5 1/s"'), (NUM[0], OLD_RULE + NUM[0])],
    "shear_huge": [(SHEAR[0], 'shear_rate = "1e9 1/s"')],
    "step_tiny": [(NUM[0], 'step = "1e-15 s"\n' + NUM[0])],
    "gap_huge": [('[adhesion.start]\ngap = "27.1 nm"', '[adhesion.start]\ngap = "1 m"'), (NUM[0], OLD_RULE + NUM[0])],
    "dur1e6": [(NUM[0], 'duration = "1e6 s"\nsample_interval = "100 s"')],
}


@pytest.mark.parametrize("name", sorted(HANG))
def test_runs_that_cannot_finish_are_refused_before_work(name, tmp_path):
    """The estimate (duration / step bound, plus the bond events, weighted by the sites near the wall) is above
    numerics.max_steps, whose default is the single-tether engine's MAX_STEPS."""
    from tetherflow import constants as C

    sc, spec = _load(*HANG[name])
    assert spec.numerics.max_steps == C.MAX_STEPS
    with pytest.raises(ParameterError, match="could cost .* steps .* more than numerics.max_steps = 1e\\+09"):
        check_case(sc, spec, 1)
    if name == "shear_1e5":  # the CLI: one line in the file's keys, exit 2, no file
        _refused(tmp_path, _example(*HANG[name]), "adhesion.numerics.max_steps", "adhesion.numerics.duration")


def test_fast_cells_are_affordable_without_the_window_bound():
    """With the default step rule the step does not shrink with the sliding speed: S = 1e5 1/s (a free cell slipping
    ~0.1 m/s past the wall) is estimated at ~1e5-1e7 steps (the formation integrals' pieces bound the step:
    64 pieces of at most 0.01 window widths' curvature each), a start gap of 1 m at duration / max_step; the same
    cases under the old rule (max_move = 1) are refused (test_runs_that_cannot_finish_are_refused_before_work)."""
    sc, spec = _load(*HANG["shear_1e5"][:1])
    c = check_case(sc, spec, 1)
    assert 1e4 < c["steps"] < 1e7 and c["work"] < spec.numerics.max_steps
    sc, spec = _load(*HANG["gap_huge"][:1])
    c = check_case(sc, spec, 1)
    assert c["steps"] == pytest.approx(spec.numerics.duration_s / spec.numerics.max_step_s, rel=1e-6)


def test_the_soft_linker_is_refused_with_its_valid_range(tmp_path):
    """adh_hang/stiff_tiny: a 1e-12 N/m linker stretches 65 um thermally, more than the cell: its bonds would form
    across the whole cell (each step over every site: ~10 min). Valid range: stiffness >= k_BT / r^2."""
    text = _example(('stiffness = "100 dyn/cm"', 'stiffness = "1e-12 N/m"'))
    line = _refused(tmp_path, text, "adhesion.linker.stiffness = 1e-12 N/m is out of range: must be >= ",
                    "use a stiffer linker")
    sc, spec = _load(('stiffness = "100 dyn/cm"', 'stiffness = "1e-12 N/m"'))
    k_min = spec.kinetics.kbt_j / sc.cell.radius_m**2
    assert f"{k_min:.3g} N/m" in line


def test_the_cost_estimate_is_of_the_right_size():
    """The estimate of a run that finishes (the example at 10 1/s, 0.05 s) is of the size of the steps it takes
    (from above: it takes the free cell's speed, and the cell binds and slows down; 2879 estimated, 914 taken when
    this was written; 5044 and 5560 over 0.5 s), and far below the limit."""
    sc, spec = _load(('duration = "0.5 s"', 'duration = "0.05 s"'))
    c = check_case(sc, spec, 1)
    res = ad.simulate_adhesion(sc, spec, 1)
    assert res.is_valid
    assert 0.5 < c["steps"] / res.info["steps"] < 5
    assert c["work"] < 1e-3 * spec.numerics.max_steps
    assert res.info["cost_estimate"] == c


def test_a_run_stops_stepping_as_soon_as_it_is_invalid():
    """S = 1e9 1/s with uniform steps (so that the cost estimate lets it start): the particle Reynolds number is
    above 10 after the first step, and the run stops there, invalid, instead of stepping to its end."""
    sc, spec = _load((SHEAR[0], 'shear_rate = "1e9 1/s"'), (NUM[0], 'duration = "1 ms"\nstep = "1 us"\n'
                                                            'sample_interval = "0.1 ms"'),
                     ("count = 20000", "count = 200"))
    res = ad.simulate_adhesion(sc, spec, 1)
    assert not res.is_valid and res.stop_reason == "failed"
    assert res.invalid[0].startswith("reynolds:") and any(w.startswith("stopped:") for w in res.invalid)
    assert res.info["steps"] == 1 and res.t[-1] == pytest.approx(1e-6)
    assert math.isnan(res.summary()["mean_velocity_m_s"])


def test_sample_interval_longer_than_the_run_is_refused(tmp_path):
    """adh_sample_interval_outcome: 10 s sampling of a 0.5 s run."""
    _refused(tmp_path, _example(('sample_interval = "1 ms"', 'sample_interval = "10 s"')),
             "adhesion.numerics.sample_interval = 10 s is out of range: must be > 0 s and <= 0.5 s")


@pytest.mark.parametrize("interval", ["1e-9 s", "1e-8 s"])
def test_too_many_samples_are_refused_by_their_memory(tmp_path, interval):
    """adh_samples_memory: 1e8 samples (~54 GiB; a MemoryError traceback) and 1e7 (~5 GiB) of a 0.1 s run."""
    text = _example((NUM[0], f'duration = "0.1 s"\nsample_interval = "{interval}"'))
    shown = f"{float(interval.split()[0]):g} s"
    _refused(tmp_path, text, f"adhesion.numerics.sample_interval = {shown}", "GiB in memory, more than 4 GiB")
    with pytest.raises(ParameterError):
        ad.AdhesionNumerics(duration_s=0.1, sample_interval_s=float(interval.split()[0]))
    ad.AdhesionNumerics(duration_s=0.1, sample_interval_s=1e-7)  # 1e6 samples: ~0.5 GiB, fine


def test_summary_comes_from_every_step_not_the_samples():
    """adh_sample_interval_outcome: the same seed sampled every 1 ms, 0.1 ms and 200 ms gives the same outcome and
    mean velocity, and the same summary numbers (the accumulators of the loop); the trajectory differs only in how
    often it is written. Accumulated from its 0.1 ms samples instead, the summary agrees with the loop's to the
    sampling's resolution."""
    sc, spec = _load()
    out = {}
    for si in (1e-3, 1e-4, 0.2):
        sp = spec.replace(numerics=dataclasses.replace(spec.numerics, sample_interval_s=si))
        out[si] = ad.simulate_adhesion(sc, sp, 1)
    ref = out[1e-3].summary()
    assert ref["outcome"] == "rolling" and out[1e-3].info["steps"] == out[0.2].info["steps"]
    for si in (1e-4, 0.2):
        s = out[si].summary()
        assert s["outcome"] == ref["outcome"] and s["mean_velocity_m_s"] == ref["mean_velocity_m_s"]
        for q, v in ref.items():
            if isinstance(v, float) and math.isfinite(v):
                assert s[q] == pytest.approx(v, rel=1e-12, abs=1e-300), q
    fine = out[1e-4]
    fine.info = {k: v for k, v in fine.info.items() if k != "accumulators"}
    fine._summary = None
    s = fine.summary()
    assert s["outcome"] == ref["outcome"]
    for q in ("mean_velocity_m_s", "rolling_velocity_m_s", "fraction_bound", "mean_bonds", "mean_gap_m"):
        assert s[q] == pytest.approx(ref[q], rel=2e-3), q


@pytest.mark.parametrize("shear", ["1e-300 1/s", "1e-4 1/s", "1e-2 1/s"])
def test_vanishing_shear_is_classified_by_the_bonds(shear):
    """adh_vanishing_shear: below the velocity floor (the Brownian displacement sqrt(2 D T) or a bond's reach over
    the window) the free cell's drift cannot be measured: a cell bound ~99 % of the time is firmly adherent, its
    velocity ratio finite and against the floor (it was NaN at 1e-300 and 57 .. 5.6e15 'faster than free')."""
    sc, spec = _load((SHEAR[0], f'shear_rate = "{shear}"'))
    res = ad.simulate_adhesion(sc, spec, 1)
    s = res.summary()
    assert res.is_valid and 0.9 < s["fraction_bound"] <= 1.0  # a fraction, never above 1 by rounding
    assert s["outcome"] == "firm_adhesion"
    assert s["free_velocity_m_s"] < s["velocity_floor_m_s"]
    assert math.isfinite(s["velocity_ratio"]) and abs(s["velocity_ratio"]) < 0.1
    span = res.t[-1] - s["window_start_s"]
    d = parallel_diffusivity(s["mean_gap_m"] + sc.cell.radius_m, sc.cell.radius_m, 1e-3, spec.kinetics.kbt_j)
    assert s["velocity_floor_m_s"] == pytest.approx(max(math.sqrt(2 * d * span), O.bond_reach_m(res)) / span,
                                                    rel=1e-12)


def test_the_floor_does_not_touch_flow_driven_outcomes():
    """At 10 1/s the free velocity (~22 um/s) is far above the floor (~0.26 um/s): the ratio is v / v_H."""
    sc, spec = _load(('duration = "0.5 s"', 'duration = "0.2 s"'))
    s = ad.simulate_adhesion(sc, spec, 1).summary()
    assert s["free_velocity_m_s"] > 20 * s["velocity_floor_m_s"]
    assert s["velocity_ratio"] == s["mean_velocity_m_s"] / s["free_velocity_m_s"]


@pytest.mark.parametrize("h", [3.0, 10.0, 100.0])
def test_parallel_diffusivity_against_faxen(h):
    """D / D0 of a sphere at centre height h a against Faxen's series for the parallel mobility, 1 - 9/16 h^-1 +
    1/8 h^-3 - 45/256 h^-4 - 1/16 h^-5 (Happel & Brenner 1965, 7-4.28; truncation error ~ h^-6)."""
    a, mu, kbt = 1e-6, 1e-3, 4.1e-21
    d0 = kbt / (6 * math.pi * mu * a)
    series = 1 - 9 / 16 / h + 1 / 8 / h**3 - 45 / 256 / h**4 - 1 / 16 / h**5
    assert parallel_diffusivity(h * a, a, mu, kbt) / d0 == pytest.approx(series, abs=2 * h**-6 + 1e-7)


def test_a_flow_chamber_fits_the_many_bond_cell():
    """chamber_adhesion_phantom_tether: the leukocyte (top at 2 r + gap = 9.03 um) in a 100 um chamber fits (it
    was refused for a phantom 9 um tether); in a 90 um one it does not, and the message names the file's keys."""
    flow = ('[flow]\nshear_rate = "10 1/s"',
            '[flow]\nflow_rate = "2 uL/min"\n[flow.channel]\nheight = "{h} um"\nwidth = "2 mm"')
    sc, spec = _load((flow[0], flow[1].format(h=100)))
    check_case(sc, spec, 1)
    assert sc.flow.shear_rate_1_s > 0
    with pytest.raises(ParameterError, match=r"\(2 cell.radius \+ adhesion.start.gap\) = 9.0271e-06 m does not fit"):
        _load((flow[0], flow[1].format(h=90)))
    # the Python API: the preset's placeholder tether in a chamber, and the engine's own check of the real gap
    from tetherflow.channel import ParallelPlate
    from tetherflow.scenario import Flow

    chamber = Flow.from_flow_rate("2 uL/min", ParallelPlate(height="91 um", width="2 mm"))
    sc = ad.psgl1_eselectin_scenario(flow=chamber)
    check_case(sc, spec.replace(start=ad.Start(gap_m=27.1e-9)), 1)
    with pytest.raises(ParameterError, match="2 cell.radius_m \\+ start.gap_m"):
        check_case(sc, spec.replace(start=ad.Start(gap_m=200e-9)), 1)


def test_negative_seed_on_a_sweep_axis_is_refused_up_front(tmp_path):
    """sweep_adh_seed_neg: "adhesion.seed" = [-1] is refused before any point runs (exit 2, no file)."""
    sc, spec = _load()
    with pytest.raises(ParameterError, match="axis 'adhesion.seed' value -1: adhesion.seed = -1 is out of range"):
        plan_sweep(sc, {"adhesion.seed": [1, -1]}, adhesion=spec)


def test_a_sweep_point_that_cannot_finish_is_refused_up_front():
    """No point may block the grid: a value that alone cannot finish is refused when the sweep is planned."""
    sc, spec = _load()
    with pytest.raises(ParameterError, match="axis 'flow.shear_rate' value .*could cost"):
        plan_sweep(sc, {"flow.shear_rate": ["10 1/s", "1e9 1/s"]}, adhesion=spec)
    with pytest.raises(ParameterError, match="axis 'adhesion.linker.stiffness' value 1e-12 N/m: "
                                             "adhesion.linker.stiffness = 1e-12 N/m is out of range"):
        plan_sweep(sc, {"adhesion.linker.stiffness": ["1e-12 N/m"]}, adhesion=spec)


def test_a_combination_that_cannot_finish_is_an_error_point_at_once():
    """Values fine alone but not together (a high shear and a short max_move): that point is refused before its
    work and recorded as an error, the others run."""
    from tetherflow.sweep.adhesion import run_point

    sc, spec = _load(('duration = "0.5 s"', 'duration = "0.02 s"'))
    plan = plan_sweep(sc, {"flow.shear_rate": ["10 1/s", "3000 1/s"], "adhesion.numerics.max_move": [1.0, 1e-3]},
                      adhesion=spec)
    row = run_point(plan.task(), 3)
    assert row["status"] == "error" and "could cost" in row["error"] and "adhesion.numerics.max_steps" in row["error"]
    assert run_point(plan.task(), 0)["status"] == "ok"


def test_area_on_rate_on_a_sweep_axis_follows_the_file_rule():
    """An on-rate per area on an axis is the rate it gives times the base's ligand density, as in the file."""
    from tetherflow.sweep.adhesion import point_case

    sc, spec = _load()
    plan = plan_sweep(sc, {"adhesion.kinetics.on_rate": ["0.03 um^2/s", "0.06 um^2/s", "90 1/s"]}, adhesion=spec)
    assert list(plan.axes[0].values) == pytest.approx([22.5, 45.0, 90.0], rel=1e-12)
    rates = [point_case(plan.task(), i)[1].kinetics.on_rate_1_s for i in range(3)]
    assert rates == pytest.approx([22.5, 45.0, 90.0], rel=1e-12)
    assert spec.kinetics.on_rate_1_s == pytest.approx(45.0, rel=1e-12)  # the file's "0.06 um^2/s": the same rule
    with pytest.raises(ParameterError, match="on_rate"):
        plan_sweep(sc, {"adhesion.kinetics.on_rate": ["0.06 um"]}, adhesion=spec)


def test_friendly_csv_units_for_a_many_bond_run(tmp_path):
    """csv_units_ignored_adhesion: --csv-units friendly writes ms, um, um/s and pN, as a single-tether CSV."""
    text = _example(('duration = "0.5 s"', 'duration = "0.02 s"'))
    p = tmp_path / "case.toml"
    p.write_text(text)
    csvs = {}
    for units in ("si", "friendly"):
        out = tmp_path / f"{units}.nc"
        res = runner.invoke(app, ["run", str(p), "-o", str(out), "--csv", "--csv-units", units])
        assert res.exit_code == 0, res.output
        lines = out.with_suffix(".csv").read_text(encoding="utf-8").splitlines()
        head = [ln for ln in lines if not ln.startswith("#")][0].split(",")
        units_line = [ln for ln in lines if ln.startswith("#")][-1].lstrip("# ").split(",")
        data = np.loadtxt(out.with_suffix(".csv"), delimiter=",", comments="#", skiprows=1 + len(
            [ln for ln in lines if ln.startswith("#")]))
        csvs[units] = (head, units_line, data)
    head, u_si, si = csvs["si"]
    _, u_fr, fr = csvs["friendly"]
    col = {n: i for i, n in enumerate(head)}
    assert u_si[col["time"]] == "s" and u_fr[col["time"]] == "ms"
    assert u_fr[col["x"]] == "µm" and u_fr[col["vx"]] == "µm/s" and u_fr[col["max_tension"]] == "pN"
    assert np.allclose(fr[:, col["time"]], 1e3 * si[:, col["time"]], rtol=1e-9)
    assert np.allclose(fr[:, col["x"]], 1e6 * si[:, col["x"]], rtol=1e-9)
    assert np.array_equal(fr[:, col["n_bonds"]], si[:, col["n_bonds"]])


def test_linker_advice_is_right_for_the_case(tmp_path):
    """messages/stiff_huge: at 1e12 N/m a Bell bond's detailed-balance formation rate peaks at e^(sigma x_b^2 /
    2 k_BT) ~ e^(3.8e10); a Dembo slip bond's never falls when the linker is stiffer than sigma^2 / (sigma -
    sigma_ts) (0.02 N/m for dembo_spring). Both need a softer linker, and the message says so with the bound."""
    line = _refused(tmp_path, _example(('stiffness = "100 dyn/cm"', 'stiffness = "1e12 N/m"')),
                    "adhesion.linker.stiffness = 1e+12 N/m", "use a softer linker")
    assert "use a stiffer linker" not in line
    bond = ('bond = {kind = "bell", k0 = "2.6 1/s", x_b = "0.018 nm"}', 'bond = "dembo_spring"')
    line = _refused(tmp_path, _example(('stiffness = "100 dyn/cm"', 'stiffness = "1 N/m"'), bond),
                    "dembo", "use a softer linker (adhesion.linker.stiffness below ~0.02 N/m)")
    sc, spec = _load(('stiffness = "100 dyn/cm"', 'stiffness = "0.015 N/m"'), bond)  # softer: it runs
    check_case(sc, spec, 1)


def test_repulsion_messages_name_the_file_keys(tmp_path):
    """messages/rep_force_neg: the file's key, not repulsion.force_n."""
    line = _refused(tmp_path, _example(('balance_force = "0.187 pN"', 'balance_force = "-1 pN"')),
                    "adhesion.repulsion.balance_force = -1e-12 N is out of range")
    assert "force_n" not in line
    line = _refused(tmp_path, _example(('balance_gap = "27.1 nm"', 'balance_gap = "1 um"')),
                    "adhesion.repulsion.balance_gap = 1e-06 m is out of range: must be <= 600 decay lengths")
    assert "gap_m" not in line and "decay_1_m" not in line
    assert file_keys("start.gap_m = 1 m; numerics.max_step_s; numerics.max_steps; cell.radius_m") == \
        "adhesion.start.gap = 1 m; adhesion.numerics.max_step; adhesion.numerics.max_steps; cell.radius"


def test_accumulators_of_a_hand_made_result_match_the_rules():
    """From samples (a result without the loop's accumulators): one bond all the time at a constant speed v from
    t = 0.2 on, none before: window from the settle time, mean velocity v, bound fraction 1, one pause."""
    sc = ad.psgl1_eselectin_scenario("100 1/s")
    spec = ad.psgl1_eselectin_spec(duration_s=1.0)
    t = np.linspace(0, 1, 1001)
    v = 1e-9
    nb = (t > 0.1).astype(int)
    x = v * t
    a = sc.cell.radius_m
    data = {"t": t, "x": x, "y": np.full(t.size, a + 20e-9), "angle": x / a, "vx": np.full(t.size, v),
            "vy": np.zeros(t.size), "omega": np.full(t.size, v / a), "n_bonds": nb, "gap": np.full(t.size, 20e-9),
            "max_tension": np.where(nb > 0, 5e-12, 0.0), "shear_rate": np.full(t.size, 100.0)}
    r = ad.AdhesionResult(data=data, events={"type": np.zeros(0), "t": np.zeros(0)},
                          bonds={"serial": np.arange(1), "t_formed": np.zeros(1), "t_ruptured": np.full(1, np.nan)},
                          scenario=sc, spec=spec, seed=0,
                          stop_reason="time_limit")
    s = r.summary()
    assert s["window_start_s"] == pytest.approx(0.2) and s["mean_velocity_m_s"] == pytest.approx(v, rel=1e-12)
    assert s["fraction_bound"] == pytest.approx(1.0, rel=1e-12) and s["mean_bonds"] == pytest.approx(1.0)
    assert s["mean_force_bonded_n"] == pytest.approx(5e-12) and s["outcome"] == "firm_adhesion"
    assert s["n_pauses"] == 1 and s["fraction_paused"] == pytest.approx(1.0)
    assert s["rotation_ratio"] == pytest.approx(1.0)


def test_kernel_layout_constants_are_consistent():
    assert len(K.ACC_COLUMNS) == K.N_A and len(K.ACC_ROWS) == K.N_ACC
    sc, spec = _load(('duration = "0.5 s"', 'duration = "0.01 s"'))
    arr, info, _ = pack(sc, spec, 1)
    assert arr["acc"].shape == (K.N_ACC, K.N_A) and arr["P"].shape == (K.N_P,) and arr["S"].shape == (K.N_S,)
    assert cost(sc, spec, arr, info)["sites"] > 0


@pytest.mark.parametrize("variant", ["stokes", None])
def test_free_cell_reference_follows_the_runs_force_model(variant):
    """adh_stokes_free_velocity (found by the fuzz): with ``variant = "stokes"`` (no wall corrections) the summary's
    free-cell velocity was the wall-corrected one, so a cell that never bound moved 2.3x 'faster than free'. The
    reference is now the free cell under the run's own force model: a cell that forms no bond has a velocity ratio
    of 1, and under free-space Stokes its free velocity is S y at its mean height (Faxen)."""
    changes = [('duration = "0.5 s"', 'duration = "20 ms"'),
               ("[adhesion.kinetics]\n", "[adhesion.kinetics]\nformation = false\n")]
    if variant:
        changes.append(('preset = "exact"', f'preset = "exact"\nvariant = "{variant}"'))
    text = _example(*changes)
    sf = scenario_file.loads(text)
    res = ad.simulate_adhesion(sf.scenario, sf.adhesion, 1)
    s = res.summary()
    assert res.is_valid and s["bonds_formed"] == 0 and s["outcome"] == "no_adhesion"
    assert s["velocity_ratio"] == pytest.approx(1.0, abs=1e-3)
    if variant == "stokes":
        ybar = s["mean_gap_m"] + sf.scenario.cell.radius_m
        assert s["free_velocity_m_s"] == pytest.approx(10.0 * ybar, rel=1e-9)
    else:  # the wall-corrected free sphere is slower than the flow at its centre
        assert s["free_velocity_m_s"] < 0.9 * 10.0 * (s["mean_gap_m"] + sf.scenario.cell.radius_m)
