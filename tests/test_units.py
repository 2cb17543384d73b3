"""The one unit rule (tetherflow.units) across every public constructor: a string with units, a pint quantity, a
bare number under the SI-named field, and a bare number under the unit-less keyword refused in one line naming both
spellings; temperatures in K and degrees Celsius."""

from __future__ import annotations

import pint
import pytest

import tetherflow as tf
from tetherflow import scenario_file as sf
from tetherflow.bonds import BellBond, CatchSlipBond, DemboBond, MarkovBond, thermal_energy_j
from tetherflow.channel import Capillary, ParallelPlate
from tetherflow.constants import BOLTZMANN_J_K
from tetherflow.units import quantity_arg, to_si
from tetherflow.validation import ParameterError

UREG = pint.UnitRegistry()  # a registry of the user's own, not tetherflow's

#: (constructor, other arguments, friendly keyword, SI field, quantity string, the same in SI, pint quantity)
CASES = [
    (tf.Cell, {}, "radius", "radius_m", "1.5 um", 1.5e-6, 1.5 * UREG.um),
    (tf.Cell, {"radius_m": 1e-6}, "density", "density_kg_m3", "1.07 g/cm^3", 1070.0, 1.07 * UREG("g/cm^3")),
    (tf.Fluid, {}, "viscosity", "viscosity_pa_s", "0.7 mPa*s", 0.7e-3, 0.7 * UREG("mPa*s")),
    (tf.Fluid, {}, "density", "density_kg_m3", "1.01 g/mL", 1010.0, 1010 * UREG("kg/m^3")),
    (tf.Flow, {}, "shear_rate", "shear_rate_1_s", "2.3 kHz", 2300.0, 2300 / UREG.s),
    (tf.Stiff, {}, "length", "length_m", "3 um", 3e-6, 3 * UREG.um),
    (tf.Free, {}, "length", "length_m", "3000 nm", 3e-6, 3e-3 * UREG.mm),
    (tf.Hookean, {"length_m": 2e-6}, "stiffness", "stiffness_n_per_m", "200 pN/um", 200e-6, 0.2 * UREG("pN/nm")),
    (tf.HelixPilus, {"length_m": 2e-6}, "plateau_force", "plateau_force_n", "28 pN", 28e-12, 28 * UREG.pN),
    (tf.HelixPilus, {"length_m": 2e-6}, "corner_speed", "corner_speed_m_s", "5 nm/s", 5e-9, 5 * UREG("nm/s")),
    (tf.HelixPilus, {"length_m": 2e-6}, "max_extension", "max_extension_m", "7 um", 7e-6, 7 * UREG.um),
    (tf.HelixPilus, {"length_m": 2e-6}, "kbt", "kbt_j", "4.3 pN*nm", 4.3e-21, 4.3 * UREG("pN*nm")),
    (BellBond, {"x_b_m": 5e-10}, "k0", "k0_1_s", "0.01 1/s", 0.01, 0.01 / UREG.s),
    (BellBond, {"k0_1_s": 0.01}, "x_b", "x_b_m", "0.5 nm", 5e-10, 5 * UREG.angstrom),
    (CatchSlipBond, {"x_c_m": 1e-9, "k_s_1_s": 1.0, "x_s_m": 1e-10}, "k_c", "k_c_1_s", "10 1/s", 10.0, 10 * UREG.Hz),
    (DemboBond, {"k0_1_s": 1.0, "sigma_ts_n_per_m": 0.0}, "sigma", "sigma_n_per_m", "1 pN/nm", 1e-3,
     1 * UREG("pN/nm")),
    (ParallelPlate, {"width_m": 2e-3}, "height", "height_m", "100 um", 1e-4, 0.1 * UREG.mm),
    (Capillary, {}, "radius", "radius_m", "50 um", 5e-5, 50 * UREG.um),
]
IDS = [f"{c[0].__name__}.{c[2]}" for c in CASES]


@pytest.mark.parametrize("cls, other, key, field, text, si, q", CASES, ids=IDS)
def test_every_constructor_takes_strings_quantities_and_si_floats(cls, other, key, field, text, si, q):
    expected = cls(**other, **{field: si})
    assert getattr(expected, field) == si
    for built in (cls(**other, **{field: text}), cls(**other, **{field: q}), cls(**other, **{key: text}),
                  cls(**other, **{key: q})):
        assert getattr(built, field) == pytest.approx(si, rel=1e-12)
        assert isinstance(getattr(built, field), float)


@pytest.mark.parametrize("cls, other, key, field, text, si, q", CASES, ids=IDS)
def test_a_bare_number_under_a_unitless_keyword_is_refused_naming_both_spellings(cls, other, key, field, text,
                                                                                  si, q):
    with pytest.raises(ParameterError) as e:
        cls(**other, **{key: 1.5})
    msg = str(e.value)
    assert "\n" not in msg and "1.5 has no unit" in msg
    assert f"{key}='1.5 " in msg and f"{field}=1.5" in msg
    with pytest.raises(ParameterError, match="are both given: give one of them"):
        cls(**other, **{key: text, field: si})


@pytest.mark.parametrize("cls, other, key, field, text, si, q", CASES, ids=IDS)
def test_a_wrong_dimension_names_the_field(cls, other, key, field, text, si, q):
    with pytest.raises(ParameterError, match=f"{field} = '1 kg' has the wrong dimension"):
        cls(**other, **{field: "1 kg"})


def test_positional_quantities():
    assert BellBond("0.01 1/s", "0.5 nm") == BellBond(0.01, 5e-10)
    assert tf.Cell("1.5 um").radius_m == pytest.approx(1.5e-6, rel=1e-12)
    assert tf.HelixPilus("3 um").length_m == pytest.approx(3e-6, rel=1e-12)


def test_markov_bond_lists_of_quantities():
    a = MarkovBond(unbind_k0=["1 1/s", "0.1 1/s"], unbind_x=["0.2 nm", 0], switch_k0=[[0, "10 1/s"], ["1 1/s", 0]],
                   switch_x=[[0, "0.5 nm"], ["0.5 nm", 0]], switch_sign=[[1, 1], [-1, 1]])
    b = MarkovBond(unbind_k0_1_s=(1.0, 0.1), unbind_x_m=(2e-10, 0.0), switch_k0_1_s=((0, 10.0), (1.0, 0)),
                   switch_x_m=((0, 5e-10), (5e-10, 0)), switch_sign=((1, 1), (-1, 1)))
    assert a.unbind_k0_1_s == b.unbind_k0_1_s and a.switch_k0_1_s == b.switch_k0_1_s
    assert a.unbind_x_m == pytest.approx(b.unbind_x_m, rel=1e-12)
    with pytest.raises(ParameterError, match=r"unbind_k0\[1\] = 0.1 has no unit"):
        MarkovBond(unbind_k0=["1 1/s", 0.1], unbind_x=["0.2 nm", 0])


def test_numerics_lengths_and_times():
    n = tf.Numerics(max_time_s="20 ms", dt_s="1 us", stop_height_m="1.3 um", atol_tension_n="1 fN")
    assert (n.max_time_s, n.dt_s, n.stop_height_m, n.atol_tension_n) == pytest.approx((0.02, 1e-6, 1.3e-6, 1e-15))


def test_presets_scenario_one_rule():
    a = tf.presets.scenario(radius="1.5 um", length="3 um", shear_rate="2300 1/s", cell_density="1100 kg/m^3")
    b = tf.presets.scenario(radius_m=1.5e-6, length_m=3e-6, shear_rate_1_s=2300, cell_density_kg_m3=1100)
    c = tf.presets.scenario(radius=1.5 * UREG.um, length=3 * UREG.um, shear_rate=2300 / UREG.s,
                            cell_density=1.1 * UREG("g/cm^3"))
    assert a.cell.radius_m == pytest.approx(b.cell.radius_m, rel=1e-12) == pytest.approx(c.cell.radius_m)
    assert a.tether.length_m == pytest.approx(3e-6, rel=1e-12) and c.flow.shear_rate_1_s == pytest.approx(2300)
    assert a.cell.density_kg_m3 == pytest.approx(1100) and c.cell.density_kg_m3 == pytest.approx(1100)
    for kw, si in (("radius", "radius_m"), ("length", "length_m"), ("shear_rate", "shear_rate_1_s"),
                   ("cell_density", "cell_density_kg_m3")):
        with pytest.raises(ParameterError) as e:
            tf.presets.scenario(**{kw: 1.5})
        msg = str(e.value)
        assert msg.startswith(f"{kw} = 1.5 has no unit") and f"{kw}='1.5 " in msg and f"{si}=1.5" in msg
    with pytest.raises(ParameterError, match="radius and radius_m are both given"):
        tf.presets.scenario(radius="1 um", radius_m=1e-6)


@pytest.mark.parametrize("text, kelvin", [("37 degC", 310.15), ("37 °C", 310.15), ("37degC", 310.15),
                                          ("310 K", 310.0), ("-5 degC", 268.15), ("98.6 degF", 310.15)])
def test_temperatures_in_kelvin_and_celsius(text, kelvin):
    assert to_si("temperature", text, "temperature") == pytest.approx(kelvin, rel=1e-12)


def test_temperature_becomes_kbt_everywhere():
    kbt = BOLTZMANN_J_K * 310.15  # k_B exact (SI 2019)
    assert thermal_energy_j("37 degC") == pytest.approx(kbt, rel=1e-12)
    assert thermal_energy_j(UREG.Quantity(37, "degC")) == pytest.approx(kbt, rel=1e-12)
    assert BellBond(k0="1 1/s", x_b="0.5 nm", temperature="37 °C").kbt_j == pytest.approx(kbt, rel=1e-12)
    assert tf.HelixPilus(length="3 um", temperature="37 degC").kbt_j == pytest.approx(kbt, rel=1e-12)
    text = sf.example_text(tether="helix").replace('preset = "fimh_mannose"', 'preset = "fimh_mannose"\n'
                                                   'temperature = "37 degC"')
    text = text.replace('# kbt = "4.11 pN*nm"             # helix; or temperature = "298 K"',
                        'temperature = "37 °C"')
    spec = sf.loads(text)
    assert spec.bond.kbt_j == pytest.approx(kbt, rel=1e-12)
    assert spec.scenario.tether.kbt_j == pytest.approx(kbt, rel=1e-12)
    with pytest.raises(ParameterError, match="is out of range: must be > 0 K"):
        thermal_energy_j("-300 degC")


def test_quantity_arg_zero_and_non_numbers():
    assert quantity_arg("rise", 0, "time", "rise_s") == 0.0  # zero has no unit, as in scenario files
    with pytest.raises(ParameterError, match="radius = True is not a quantity"):
        quantity_arg("radius", True, "length", "radius_m")
    with pytest.raises(ParameterError, match="radius = .* is not a single quantity"):
        to_si("radius", UREG.Quantity([1.0, 2.0], "um"), "length")


def test_flow_profiles_take_quantities():
    from tetherflow import flows

    a = flows.burst("230 1/s", "2.3 kHz", start_s="2 ms", duration_s=0.5e-3 * UREG.s)
    b = flows.burst(230.0, 2300.0, start_s=2e-3, duration_s=0.5e-3)
    assert a.times_s == pytest.approx(b.times_s, rel=1e-12) and a.rates_1_s == pytest.approx(b.rates_1_s, rel=1e-12)
    c = flows.step("100 1/s", "1000 1/s", "1 ms", "0.1 ms")
    assert c == flows.step(100.0, 1000.0, 1e-3, 1e-4)
    with pytest.raises(ParameterError, match="flow.at_s = '1 m' has the wrong dimension"):
        flows.step(100.0, 1000.0, "1 m")
