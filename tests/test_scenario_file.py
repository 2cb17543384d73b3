"""Scenario files: TOML -> Scenario + bond, one-line errors naming the key, results on disk, S(t) profiles.

The parser is fed random and malformed documents (Hypothesis): it either accepts them or raises ParameterError
with a one-line message, never another exception. The time-dependent shear tests check that a step and a burst
give forces that follow S(t), against constant-S runs on each constant piece.
"""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import tetherflow as tf
from tetherflow import scenario_file as sf
from tetherflow.bonds import bond_preset
from tetherflow.validation import ParameterError

EXAMPLE = sf.example_text()
EXAMPLE_DICT = tomllib.loads(EXAMPLE)


def replace_line(text: str, old: str, new: str) -> str:
    assert old in text, old
    return text.replace(old, new, 1)


def assert_one_line(msg: str):
    assert msg and "\n" not in msg and "\r" not in msg, repr(msg)
    assert "Traceback" not in msg


# ---------------------------------------------------------------------------------------------------------------
# the example file and unit conversion
# ---------------------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("flow", sf.EXAMPLE_FLOWS)
@pytest.mark.parametrize("tether", sf.EXAMPLE_TETHERS)
def test_every_example_parses_back(flow, tether):
    spec = sf.loads(sf.example_text(flow, tether))
    sc = spec.scenario
    assert sc.cell.radius_m == pytest.approx(1.5e-6, rel=1e-12)
    assert sc.tether.kind == tether and sc.tether.length_m == pytest.approx(3e-6, rel=1e-12)
    assert sc.flow.is_constant == (flow == "constant")
    assert sc.flow.max_rate_1_s == pytest.approx(2300.0)
    if tether == "free":  # a free sphere holds no bond: the template leaves [bond] commented out
        assert spec.bond is None
    else:
        assert spec.bond == bond_preset("fimh_mannose") and spec.bond_preset == "fimh_mannose"
    assert sc.preset == "zakrisson2015" and sc.forces == tf.presets.force_model("zakrisson2015")


def test_example_without_bond_has_no_bond():
    spec = sf.loads(sf.example_text(bond=None))
    assert spec.bond is None and spec.bond_preset is None


def test_quantities_are_converted_to_si_once():
    text = EXAMPLE
    for old, new in (('radius = "1.5 um"', 'radius = "1500 nm"'), ('kind = "stiff"', 'kind = "hookean"'),
                     ('# stiffness = "200 pN/um"', 'stiffness = "0.2 pN/nm"'),
                     ('viscosity = "1 mPa*s"', 'viscosity = "1.2 cP"'),
                     ('density = "1070 kg/m^3"', 'density = "1.07 g/cm^3"'),
                     ('shear_rate = "2300 1/s"', 'shear_rate = "2.3 kHz"')):
        text = replace_line(text, old, new)
    sc = sf.loads(text).scenario
    assert sc.cell.radius_m == pytest.approx(1.5e-6, rel=1e-12)
    assert sc.tether.stiffness_n_per_m == pytest.approx(200e-6, rel=1e-12)
    assert sc.fluid.viscosity_pa_s == pytest.approx(1.2e-3, rel=1e-12)
    assert sc.cell.density_kg_m3 == pytest.approx(1070.0, rel=1e-12)
    assert sc.flow.shear_rate_1_s == pytest.approx(2300.0, rel=1e-12)


def test_helix_keys_and_velocity_units():
    text = sf.example_text(tether="helix")
    text = replace_line(text, '# kbt = "4.11 pN*nm"', 'temperature = "310 K"')
    text = replace_line(text, 'corner_speed = "6 nm/s"', 'corner_speed = "0.36 um/min"')
    teth = sf.loads(text).scenario.tether
    assert teth.corner_speed_m_s == pytest.approx(6e-9, rel=1e-12)
    assert teth.kbt_j == pytest.approx(1.380649e-23 * 310, rel=1e-12)
    assert teth.dx_ab_m == pytest.approx(0.59e-9)


def test_flow_profiles_build_the_tables_of_tetherflow_flows():
    step = sf.loads(sf.example_text("step")).scenario.flow
    assert step == tf.flows.step(230.0, 2300.0, 2e-3)
    burst = sf.loads(sf.example_text("burst")).scenario.flow
    ref = tf.flows.burst(230.0, 2300.0, 2e-3, 1e-3, 0.1e-3)
    assert burst.times_s == pytest.approx(ref.times_s) and burst.rates_1_s == pytest.approx(ref.rates_1_s)
    table = sf.loads(sf.example_text("table")).scenario.flow
    assert table.times_s == pytest.approx((0.0, 2e-3, 3e-3, 5e-3))
    assert table.rates_1_s == (230.0, 2300.0, 2300.0, 230.0) and table.shear_rate_1_s == 2300.0


def test_forces_numerics_and_variant():
    text = EXAMPLE
    text = replace_line(text, "lift = true", "lift = false")
    text = replace_line(text, '# basset_integrand = "body"', 'basset_integrand = "relative"')
    text = replace_line(text, "# max_time = ", "max_time = ")
    text = replace_line(text, 'max_time = "30 ms"', 'max_time = "10 ms"')
    text = replace_line(text, 'history = "exp"', 'history = "l1"')
    text = replace_line(text, 'variant = "full"', 'variant = "no_inertia"')
    sc = sf.loads(text).scenario
    assert not sc.forces.lift and not sc.forces.inertia and sc.forces.basset
    assert sc.forces.basset_integrand == "relative"
    assert sc.numerics.max_time_s == pytest.approx(10e-3)
    assert sc.numerics.history == "l1"


def test_bond_overrides_and_user_bonds():
    text = replace_line(EXAMPLE, 'preset = "fimh_mannose"', 'preset = "fimh_mannose"\ninitial = "equilibrium"\n'
                        'kbt = "4.28 pN*nm"')
    spec = sf.loads(text)
    assert spec.bond.initial == "equilibrium" and spec.bond.kbt_j == pytest.approx(4.28e-21)
    assert spec.bond.provenance == "synthetic" and spec.bond_changes == ("initial", "kbt")
    text = replace_line(EXAMPLE, 'preset = "fimh_mannose"', 'kind = "bell"\nk0 = "1e-3 1/s"\nx_b = "0.5 nm"\n'
                        'name = "my_bond"')
    b = sf.loads(text).bond
    assert b == tf.bonds.BellBond(k0_1_s=1e-3, x_b_m=0.5e-9, name="my_bond", provenance="user")


BAD = [
    # (old, new, text the one-line message must contain)
    ('radius = "1.5 um"', 'radius = "3 s"', "cell.radius = '3 s' has the wrong dimension: expected a length"),
    ('radius = "1.5 um"', 'radius = "-1 um"',
     "cell.radius = '-1 um' (= -1e-06 m) is out of range: must be >= 1e-09 m and <= 0.01 m"),
    ('radius = "1.5 um"', "radius = 1.5", "cell.radius = 1.5 has no unit"),
    ('radius = "1.5 um"', "radius = true", "cell.radius = True is not a quantity"),
    ('radius = "1.5 um"', 'radius = ["1 um"]', "cell.radius = ['1 um'] is not a quantity"),
    ('radius = "1.5 um"', 'radiuss = "1.5 um"', "cell.radiuss is not a known key: allowed in [cell] are radius, "
                                                 "density (did you mean radius?)"),
    ('radius = "1.5 um"', 'radius = "100 um"', "tether.length = '3 um' (= 3e-06 m) puts the start height"),
    ('radius = "1.5 um"', "", "cell.radius is missing"),
    ('viscosity = "1 mPa*s"', 'viscosity = "9**9**9 Pa*s"', "fluid.viscosity = '9**9**9 Pa*s' does not parse"),
    ('viscosity = "1 mPa*s"', 'viscosity = "1 mPa*s\\n2"', "fluid.viscosity = '1 mPa*s\\n2' contains a control"),
    ('viscosity = "1 mPa*s"', 'viscosity = "nan mPa*s"', "fluid.viscosity = 'nan mPa*s' is not finite"),
    ('kind = "stiff"', 'kind = "rope"', "tether.kind = 'rope' is not one of: stiff, hookean, helix"),
    ('kind = "stiff"', 'kind = "stiff"\nstiffness = "1 pN/um"', "tether.stiffness is not a known key: allowed in "
                                                                "[tether] with kind = 'stiff'"),
    ('length_to = "surface"', 'length_to = "middle"', "tether.length_to = 'middle' is not one of: surface, centre"),
    ('preset = "zakrisson2015"', 'preset = "paper"', "preset = 'paper' is not one of: zakrisson2015, exact"),
    ('variant = "full"', 'variant = 3', "variant = 3 is not one of: full"),
    ('preset = "fimh_mannose"', 'preset = "velcro"', "bond.preset = 'velcro' is not one of: papg_galabiose"),
    ('preset = "fimh_mannose"', 'preset = "fimh_mannose"\nx_b = "1 nm"', "bond.x_b is not a known key: allowed in "
                                                                          "[bond] for a markov bond"),
    ('preset = "fimh_mannose"', 'preset = "fimh_mannose"\ninitial = "state7"', "bond.initial = 'state7' is not one "
                                                                               "of: equilibrium, state1, state2"),
    ('preset = "fimh_mannose"', 'preset = "papg_galabiose"\nx_b = "1 m"', "bond.x_b = '1 m' is out of range: "
                                                                           "must be >= 0 m and <= 1e-07 m"),
    ('preset = "fimh_mannose"', 'kind = "bell"\nk0 = "1 1/s"', "bond.x_b is missing: a bell bond needs k0, x_b"),
    ('preset = "fimh_mannose"', 'preset = "fimh_mannose"\nkbt = "4 J"', "bond.kbt = '4 J' is out of range"),
    ('shear_rate = "2300 1/s"', 'shear_rate = "2300 m/s"', "flow.shear_rate = '2300 m/s' has the wrong dimension"),
    ('shear_rate = "2300 1/s"', 'shear_rate = "-5 1/s"', "flow.shear_rate = '-5 1/s' is out of range: must be > 0 1/s"),
    ('shear_rate = "2300 1/s"', 'profile = "wave"', "flow.profile = 'wave' is not one of: constant, step, burst"),
    ('shear_rate = "2300 1/s"', 'profile = "step"\nbefore = "1 1/s"\nafter = "9 1/s"\nat = "-1 ms"',
     "flow.at = '-1 ms' (= -0.001 s) is out of range: must be > 0 s"),
    ('shear_rate = "2300 1/s"', 'profile = "step"\nbefore = "1 1/s"\nat = "1 ms"', "flow.after is missing"),
    ('shear_rate = "2300 1/s"', 'profile = "burst"\nbase = "1 1/s"\npeak = "9 1/s"\nstart = "1 ms"\n'
                                'duration = "1 ms"\nshear_rate = "1 1/s"', "flow.shear_rate is not a known key: "
                                                                           "allowed in [flow] with profile = 'burst'"),
    ('shear_rate = "2300 1/s"', 'times = ["0 ms", "1 ms"]\nrates = ["1 1/s"]', "flow.times has 2 entries and "
                                                                               "flow.rates 1: must be equal"),
    ('shear_rate = "2300 1/s"', 'times = ["0 ms", "1 ms"]\nrates = ["1 1/s", "2 m"]', "flow.rates[1] = '2 m' has "
                                                                                      "the wrong dimension"),
    ('shear_rate = "2300 1/s"', 'times = ["1 ms", "0 ms"]\nrates = ["1 1/s", "2 1/s"]', "flow.times = [0.001, 0.0] "
                                                                                        "is not strictly increasing"),
    ("parallel = true", "parallel = 1", "forces.parallel = 1 is not one of: true, false"),
    ("parallel = true", "paralel = false", "forces.paralel is not a known key"),
    ('# normal_model = "schaffer"', 'normal_model = "oseen"', "forces.normal_model = 'oseen' is not one of"),
    ("steps_per_shear_time = 400", "steps_per_shear_time = 2", "numerics.steps_per_shear_time = 2 is out of range"),
    ("steps_per_shear_time = 400", "steps_per_shear_time = 40.5", "numerics.steps_per_shear_time = 40.5 is not an "
                                                                  "integer"),
    ("# max_shear_times = 60", 'max_shear_times = 60\nmax_time = "1 ms"', "numerics.max_time and "
                                                                        "numerics.max_shear_times are both given"),
    ("# max_shear_times = 60", 'max_shear_times = "60"', "numerics.max_shear_times = '60' is not a number"),
    ("[cell]", "[cell.extra]", "cell.extra is not a known key"),
    ('preset = "fimh_mannose"', "", "bond: the [bond] table is empty"),
    ("[forces]", "[force]", "force is not a known key: allowed at the top level are preset"),
    ('density = "1000 kg/m^3"', 'density = "1000 kg/m^3"\ndensity = "1 kg/m^3"', "not valid TOML"),
]


@pytest.mark.parametrize("old, new, expected", BAD)
def test_bad_input_is_one_line_naming_the_key(old, new, expected):
    with pytest.raises(ParameterError) as e:
        sf.loads(replace_line(EXAMPLE, old, new), source="case.toml")
    msg = str(e.value)
    assert_one_line(msg)
    assert expected in msg


def test_helix_cross_check_names_both_keys():
    text = replace_line(sf.example_text(tether="helix"), 'subunit_opening = "5 nm"', 'subunit_opening = "0.5 nm"')
    with pytest.raises(ParameterError, match=r"tether\.dx_ab .* must be < tether\.subunit_opening"):
        sf.loads(text)


def test_file_errors(tmp_path):
    for path, expected in ((tmp_path / "missing.toml", "no such file"), (tmp_path, "is a folder")):
        with pytest.raises(ParameterError, match=expected):
            sf.load(path)
    bad = tmp_path / "latin1.toml"
    bad.write_bytes('description = "caf\xe9"'.encode("latin-1"))
    with pytest.raises(ParameterError, match="is not UTF-8"):
        sf.load(bad)


def test_write_example_refuses_to_overwrite(tmp_path):
    p = tmp_path / "case.toml"
    sf.write_example(p)
    p.write_text("# mine\n")
    with pytest.raises(ParameterError, match="already exists: use --force"):
        sf.write_example(p)
    assert p.read_text() == "# mine\n"
    sf.write_example(p, force=True, flow="burst", tether="helix")
    assert sf.load(p).scenario.tether.kind == "helix"
    assert sorted(x.name for x in tmp_path.iterdir()) == ["case.toml"]  # no temporary files left behind


# ---------------------------------------------------------------------------------------------------------------
# Hypothesis: random and malformed documents
# ---------------------------------------------------------------------------------------------------------------

KNOWN_KEYS = {
    "": ["preset", "variant", "description", "gravity"],
    "fluid": ["density", "viscosity"],
    "cell": ["radius", "density"],
    "flow": ["shear_rate", "profile", "before", "after", "at", "rise", "base", "peak", "start", "duration",
             "times", "rates", "flow_rate", "channel"],
    "tether": ["kind", "length", "length_to", "stiffness", "plateau_force", "corner_speed", "subunit_opening",
               "dx_ab", "rod_rise", "max_extension", "kbt", "temperature"],
    "bond": ["preset", "kind", "name", "initial", "kbt", "temperature", "k0", "x_b", "k_c", "x_c", "k_s", "x_s",
             "sigma", "sigma_ts", "unbind_k0", "unbind_x", "switch_k0", "switch_x", "unbind_sign", "switch_sign"],
    "forces": ["parallel", "normal", "lift", "buoyancy", "basset", "inertia", "added_mass", "parallel_model",
               "normal_model", "basset_integrand", "basset_wall"],
    "numerics": ["steps_per_shear_time", "max_shear_times", "max_time", "history", "history_tol", "stop_height"],
}
CHOICES = ["zakrisson2015", "exact", "full", "stokes", "stiff", "hookean", "helix", "surface", "centre", "step",
           "burst", "table", "constant", "fimh_mannose", "papg_galabiose", "bell", "markov", "dembo", "catch_slip",
           "state1", "state2", "equilibrium", "exp", "l1", "gcb", "gcb_split", "brenner", "relative", "none"]
UNITS = ["um", "nm", "m", "mm", "s", "ms", "us", "1/s", "Hz", "kHz", "pN", "N", "pN/um", "pN/nm", "N/m", "kg/m^3",
         "g/cm**3", "mPa*s", "Pa s", "cP", "K", "degC", "pN*nm", "J", "m/s^2", "nm/s", "um/min", "", "furlong",
         "1/um", "m**2", "um^-1", "µm", "dimensionless", "%", "1/s/s"]

numbers = st.one_of(st.integers(-10**20, 10**20), st.floats(allow_nan=True, allow_infinity=True))
unit_strings = st.builds(lambda n, sep, u: f"{n}{sep}{u}", numbers, st.sampled_from(["", " ", "  ", "*"]),
                         st.sampled_from(UNITS))
garbage = st.text(alphabet="0123456789.eE+-*/^()[]{} umsNpkgHzPa_%µ#=\"'\\", max_size=25)
scalars = st.one_of(unit_strings, garbage, st.text(max_size=12), numbers, st.booleans(), st.sampled_from(CHOICES))
values = st.recursive(scalars, lambda ch: st.one_of(st.lists(ch, max_size=3),
                                                    st.dictionaries(st.text(max_size=6), ch, max_size=2)),
                      max_leaves=4)


def toml_string(s: str) -> str:
    """A TOML basic string (JSON's escapes would split characters beyond the BMP into surrogates TOML rejects)."""
    out = []
    for c in s:
        if c in '"\\':
            out.append("\\" + c)
        elif ord(c) < 32 or ord(c) == 127:
            out.append(f"\\u{ord(c):04x}")
        else:
            out.append(c)
    return '"' + "".join(out) + '"'


def toml_value(v) -> str:
    """A minimal TOML serialiser for the generated values (inline arrays and tables)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return toml_string(v)
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    return "{" + ", ".join(f"{toml_string(k)} = {toml_value(x)}" for k, x in v.items()) + "}"


def toml_document(d: dict) -> str:
    top = [f"{toml_string(k)} = {toml_value(v)}" for k, v in d.items() if not isinstance(v, dict)]
    tables = [f"[{toml_string(k)}]\n" + "\n".join(f"{toml_string(kk)} = {toml_value(vv)}" for kk, vv in v.items())
              for k, v in d.items() if isinstance(v, dict)]
    return "\n".join(top + tables) + "\n"


def accepts_or_one_line_error(text_or_dict):
    """Parse; return the ScenarioFile or the ParameterError message (asserted one line). Anything else fails."""
    try:
        if isinstance(text_or_dict, str):
            return sf.loads(text_or_dict, source="random.toml")
        return sf.parse(text_or_dict, source="random.toml")
    except ParameterError as e:
        assert_one_line(str(e))
        return str(e)


section_names = st.one_of(st.sampled_from([k for k in KNOWN_KEYS if k]), st.text(min_size=1, max_size=8))
key_names = st.one_of(st.sampled_from(sorted({k for ks in KNOWN_KEYS.values() for k in ks})),
                      st.text(min_size=1, max_size=8))
documents = st.dictionaries(
    st.one_of(section_names, key_names),
    st.one_of(values, st.dictionaries(key_names, values, max_size=4)),
    max_size=5,
)

FAST = settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@FAST
@given(documents)
def test_random_documents_are_accepted_or_rejected_in_one_line(doc):
    accepts_or_one_line_error(doc)
    accepts_or_one_line_error(toml_document(doc))


@st.composite
def mutated_examples(draw):
    """A valid example with one key of one section set to a random value (or a random key added)."""
    flow = draw(st.sampled_from(sf.EXAMPLE_FLOWS))
    tether = draw(st.sampled_from(sf.EXAMPLE_TETHERS))
    doc = tomllib.loads(sf.example_text(flow, tether))
    section = draw(st.sampled_from(list(KNOWN_KEYS)))
    key = draw(st.one_of(st.sampled_from(KNOWN_KEYS[section]), st.text(min_size=1, max_size=8)))
    value = draw(values)
    target = doc if section == "" else doc.setdefault(section, {})
    target[key] = value
    return doc, section, key


@FAST
@given(mutated_examples())
def test_mutated_examples_fail_naming_the_section_and_key(case):
    doc, section, key = case
    out = accepts_or_one_line_error(toml_document(doc))
    if isinstance(out, str) and "not valid TOML" not in out:
        if section == "":
            assert key in out or repr(key)[:20] in out, out  # odd keys are quoted (and shortened) in messages
        else:
            # the message names the section; for a known key of a section without cross-key rules, the key itself
            assert f"{section}." in out, out
            if key in KNOWN_KEYS[section] and section in ("fluid", "cell", "forces", "numerics"):
                assert f"{section}.{key}" in out, out


@FAST
@given(st.sampled_from(sf.EXAMPLE_FLOWS), st.sampled_from(sf.EXAMPLE_TETHERS), st.floats(0, 1))
def test_truncated_files(flow, tether, frac):
    text = sf.example_text(flow, tether)
    accepts_or_one_line_error(text[: int(frac * len(text))])


@FAST
@given(st.integers(0, len(EXAMPLE) - 1), st.sampled_from(["insert", "delete", "replace"]),
       st.one_of(st.sampled_from(list('=[]"#\n{}., \\\'')), st.characters()))
def test_character_mutations(pos, op, ch):
    if op == "insert":
        text = EXAMPLE[:pos] + ch + EXAMPLE[pos:]
    elif op == "delete":
        text = EXAMPLE[:pos] + EXAMPLE[pos + 1:]
    else:
        text = EXAMPLE[:pos] + ch + EXAMPLE[pos + 1:]
    accepts_or_one_line_error(text)


@settings(max_examples=300, deadline=2000)
@given(st.one_of(unit_strings, garbage, st.text(max_size=30)),
       st.sampled_from(["length", "time", "rate", "stiffness", "force", "density", "viscosity", "energy",
                        "velocity", "temperature", "acceleration"]))
def test_random_unit_strings_give_a_finite_float_or_a_one_line_error(s, kind):
    try:
        v = sf.quantity("cell.radius", s, kind)
    except ParameterError as e:
        assert_one_line(str(e))
        assert str(e).startswith("cell.radius = ")
    else:
        assert isinstance(v, float) and math.isfinite(v)


# ---------------------------------------------------------------------------------------------------------------
# time-dependent shear: forces follow S(t)
# ---------------------------------------------------------------------------------------------------------------

LOW, HIGH = 230.0, 2300.0


def flow_case(flow_block: str, variant: str = "full") -> tf.Trajectory:
    text = f"""
variant = "{variant}"
[cell]
radius = "1.5 um"
[tether]
length = "3 um"
[flow]
{flow_block}
"""
    return tf.simulate(sf.loads(text).scenario)


STEP = 'profile = "step"\nbefore = "230 1/s"\nafter = "2300 1/s"\nat = "2 ms"'
BURST = 'profile = "burst"\nbase = "230 1/s"\npeak = "2300 1/s"\nstart = "2 ms"\nduration = "0.4 ms"\nrise = "0.02 ms"'
#: Constant S = 230 1/s stepped with the dt of S = 2300 1/s (the engine takes dt from the largest rate).
CONST_LOW = 'times = ["0 s"]\nrates = ["230 1/s"]\nshear_rate = "2300 1/s"'
CONST_HIGH = 'shear_rate = "2300 1/s"'


def angle(traj):
    return np.arctan2(traj["x"], traj["y"])


def tension_at_angle(ref, theta):
    """The tension of a constant-S run at the same tether angle (its angle grows monotonically)."""
    th = angle(ref)
    assert np.all(np.diff(th) > 0)
    return np.interp(theta, th, ref.tension)


@pytest.mark.parametrize("profile", [STEP, BURST])
def test_before_the_change_the_run_is_the_constant_run_bit_for_bit(profile):
    """Same dt, same S until t = 2 ms: every sample before the change is identical (not merely close)."""
    run, low = flow_case(profile), flow_case(CONST_LOW)
    n = int(np.searchsorted(run.t, 2e-3))
    assert n > 1000
    assert np.array_equal(run.t[:n], low.t[:n])
    for name in ("tension", "x", "y", "drag_x", "basset_x", "lift_y"):
        assert np.array_equal(run[name][:n], low[name][:n]), name
    # ... and after the change they part: the rate went up tenfold
    i = int(np.searchsorted(run.t, 2.2e-3))
    assert run.tension[i] > 3 * low.tension_at(run.t[i])


@pytest.mark.parametrize("profile, pieces", [
    (STEP, [(2.0e-3, 9.9, "high")]),
    (BURST, [(2.02e-3, 2.42e-3, "high"), (2.44e-3, 9.9, "low")]),
])
def test_on_each_constant_piece_the_tension_is_the_constant_runs_at_the_same_angle(profile, pieces):
    """Without the history force the tether is quasi-static: T depends on the angle and the current S only.

    So 0.05/S after each change of S the tension equals the constant-S run's tension at the same tether angle, to
    1e-4 (the inertial relaxation takes ~1e-7 s). Were S(t) ignored or misapplied, the ratio would be 10 or 0.1.
    """
    run = flow_case(profile, "no_basset")
    refs = {"low": flow_case(CONST_LOW, "no_basset"), "high": flow_case(CONST_HIGH, "no_basset")}
    theta = angle(run)
    checked = 0
    for t0, t1, which in pieces:
        s = HIGH if which == "high" else LOW
        sel = (run.t > t0 + 0.05 / s) & (run.t < t1)
        assert sel.sum() > 50
        ref = refs[which]
        inside = sel & (theta < angle(ref)[-1])
        expected = tension_at_angle(ref, theta[inside])
        np.testing.assert_allclose(run.tension[inside], expected, rtol=1e-4)
        other = refs["low" if which == "high" else "high"]
        ratio = run.tension[inside] / tension_at_angle(other, theta[inside])
        assert np.all((ratio > 5) | (ratio < 0.2))  # the test can tell the two rates apart
        checked += inside.sum()
    assert checked > 100


def test_the_history_force_remembers_a_burst_and_forgets_it_slowly():
    """With the Basset force on, the tension after a burst relaxes to the constant-S value at the same angle
    like the history kernel, slowly (~t^-1/2) and monotonically: a few per cent after the burst, under 1.5 %
    5 ms later. A history integral that ignored S(t) would show no excess; one that never forgot would not decay."""
    run, low = flow_case(BURST), flow_case(CONST_LOW)
    theta = angle(run)
    times = np.array([2.6e-3, 3e-3, 4e-3, 6e-3, 8e-3])
    idx = np.searchsorted(run.t, times)
    excess = run.tension[idx] / tension_at_angle(low, theta[idx]) - 1
    assert excess[0] > 0.03
    assert np.all(np.diff(excess) < 0) and np.all(excess > 0)
    assert excess[-1] < 0.015


def test_tether_keys_come_from_the_tethers_themselves():
    """scenario_file reads each tether kind's own KEYS (tethers.REGISTRY): a new key on a tether class is a file
    key with no other change; e.g. the helix's series spring."""
    from tetherflow.scenario_file import TETHER_KEYS, loads
    from tetherflow.tethers import REGISTRY

    assert set(TETHER_KEYS) == set(REGISTRY)
    for kind, cls in REGISTRY.items():
        assert TETHER_KEYS[kind] == {k.toml: (k.field, k.kind) for k in cls.KEYS}
    sp = loads('[cell]\nradius = "1 um"\n[flow]\nshear_rate = "100 1/s"\n[tether]\nkind = "helix"\n'
               'length = "2 um"\nseries_stiffness = "2000 pN/um"\n')
    assert sp.scenario.tether.series_stiffness_n_per_m == pytest.approx(2e-3, rel=1e-12)


def test_numerics_of_the_new_engine_from_the_file():
    """numerics.scheme / adaptive / atol_position / atol_tension / dt reach Numerics in SI; bad values are one-line
    errors naming the key."""
    from tetherflow.scenario_file import loads

    head = '[cell]\nradius = "1 um"\n[flow]\nshear_rate = "100 1/s"\n[tether]\nlength = "2 um"\n[numerics]\n'
    n = loads(head + 'scheme = "euler"\nadaptive = true\natol_position = "1 nm"\natol_tension = "0.1 pN"\n'
              ).scenario.numerics
    assert (n.scheme, n.adaptive) == ("euler", True)
    assert n.atol_position_m == pytest.approx(1e-9) and n.atol_tension_n == pytest.approx(1e-13)
    assert loads(head + 'dt = "2 us"\n').scenario.numerics.dt_s == pytest.approx(2e-6)
    for bad, key in (('scheme = "rk4"', "numerics.scheme"), ('adaptive = "yes"', "numerics.adaptive"),
                     ('dt = "2 m"', "numerics.dt")):
        with pytest.raises(ParameterError, match=key.replace(".", r"\.")):
            loads(head + bad + "\n")


def test_a_bond_on_a_free_sphere_is_refused():
    from tetherflow.scenario_file import loads

    with pytest.raises(ParameterError, match='tether.kind = "free" holds nothing'):
        loads('[cell]\nradius = "1 um"\n[flow]\nshear_rate = "100 1/s"\n[tether]\nkind = "free"\nlength = "2 um"\n'
              '[bond]\npreset = "papg_galabiose"\n')
