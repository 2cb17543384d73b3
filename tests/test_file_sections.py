"""The one typed reader of TOML values and the registry of a scenario file's sections (issue 20 item 5).

Every file reader (scenario, [adhesion], sweep, fit) reads its values with tetherflow.toml_values; the scenario
reader finds [adhesion] (and any section registered from outside) through tetherflow.files.sections and never
imports the adhesion package itself.
"""

from __future__ import annotations

import ast
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

from tetherflow import scenario_file as sf
from tetherflow import toml_values as V
from tetherflow.files import sections
from tetherflow.validation import ParameterError

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src" / "tetherflow"
READERS = ("files/scenario.py", "files/core.py", "files/fitbond.py", "adhesion/file.py", "sweep/file.py",
           "inference/fitfile.py", "scenario_file.py")


# -- the typed values --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("call, message", [
    (lambda: V.quantity("cell.radius", 1.5, "length"),
     "cell.radius = 1.5 has no unit: write it as a string with a length unit, e.g. '1.5 um'"),
    (lambda: V.quantity("adhesion.start.gap", 1.5, "length", example=False),
     "adhesion.start.gap = 1.5 has no unit: write it as a string with a length unit"),
    (lambda: V.quantity("cell.radius", True, "length"),
     "cell.radius = True is not a quantity: write it as a string with a length unit, e.g. '1.5 um'"),
    (lambda: V.integer("numerics.max_steps", 2.5, ge=1),
     "numerics.max_steps = 2.5 is not an integer: must be >= 1"),
    (lambda: V.integer("adhesion.receptors.count", 4.0, whole_floats=False),
     "adhesion.receptors.count = 4.0 is not an integer"),
    (lambda: V.number("numerics.rtol", 10**400), None),
    (lambda: V.choice("numerics.history", "fast", ("exp", "l1")), "numerics.history = 'fast' is not one of: exp, l1"),
    (lambda: V.boolean("forces.lift", 1), "forces.lift = 1 is not one of: true, false"),
    (lambda: V.check_keys({"radiuss": "1 um"}, ("radius", "density"), "cell."),
     "cell.radiuss is not a known key: allowed in [cell] are radius, density (did you mean radius?)"),
    (lambda: V.check_keys({"a b": 1}, ("radius",), "cell."),
     "cell.'a b' is not a known key: allowed in [cell] are radius"),
    (lambda: V.check_keys({"a b": 1}, ("count",), "adhesion.receptors.", quote=False),
     "adhesion.receptors.a b is not a known key: allowed in [adhesion.receptors] are count"),
    (lambda: V.extra_quantity("adhesion.ligands.density", 3, "area_density"),
     "adhesion.ligands.density = 3 has no unit: write it with a unit, e.g. '3 1/um^2'"),
])
def test_typed_values_refuse_with_one_line_naming_the_key(call, message):
    with pytest.raises(ParameterError) as e:
        call()
    text = str(e.value)
    assert "\n" not in text
    if message is None:  # an integer too large for a float: out of range, not an OverflowError
        assert text.startswith("numerics.rtol = 1000") and text.endswith("is out of range")
    else:
        assert text == message


def test_typed_values_convert_to_si():
    assert V.quantity("cell.radius", "1.5 um", "length") == pytest.approx(1.5e-6, rel=1e-15)
    assert V.quantity("cell.radius", 0, "length") == 0.0  # zero needs no unit
    assert V.extra_quantity("adhesion.ligands.density", "750 1/um^2", "area_density") == pytest.approx(7.5e14,
                                                                                                       rel=1e-12)
    assert V.integer("numerics.steps_per_shear_time", 400.0, ge=4) == 400  # a whole float is an integer here
    assert math.isnan(V.number("adhesion.start.angle", float("nan"), checked=False))  # the spec checks it
    with pytest.raises(ParameterError, match="is not finite"):
        V.number("numerics.rtol", float("nan"))


def test_the_bond_table_reads_kind_and_keys_from_the_registry():
    bond, preset, changed = V.bond_table({"kind": "bell", "k0": "8e-4 1/s", "x_b": "0.7 nm"})
    assert (bond.kind, preset, changed) == ("bell", None, ("k0", "x_b"))
    assert bond.k0_1_s == pytest.approx(8e-4, rel=1e-15) and bond.x_b_m == pytest.approx(7e-10, rel=1e-15)
    assert V.bond_table({}) == (None, None, ())
    with pytest.raises(ParameterError, match=r"^bond.x_bb is not a known key: allowed in \[bond\] for a bell bond "
                                             r"are kind, name, .*\(did you mean x_b\?\)$"):
        V.bond_table({"kind": "bell", "k0": "8e-4 1/s", "x_bb": "0.7 nm"})


def test_the_file_readers_read_values_only_through_toml_values():
    """No file reader converts units, suggests keys or decodes TOML files itself (one typed reader)."""
    for rel in READERS:
        tree = ast.parse((SRC / rel).read_text(encoding="utf-8"))
        called = {n.func.id if isinstance(n.func, ast.Name) else getattr(n.func, "attr", "")
                  for n in ast.walk(tree) if isinstance(n, ast.Call)}
        assert not called & {"to_si", "get_close_matches", "quick_si", "read_input"}, (rel, called)


# -- the registry of sections ------------------------------------------------------------------------------------


def test_the_scenario_reader_does_not_import_the_adhesion_package():
    code = ("import sys; import tetherflow.scenario_file as sf; sf.loads(sf.example_text()); "
            "print('tetherflow.adhesion' in sys.modules); "
            f"s = sf.load({str(ROOT / 'examples' / 'rolling.toml')!r}); "
            "print(s.adhesion is not None and 'tetherflow.adhesion.file' in sys.modules, [n for n, _ in s.sections])")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         env={**os.environ, "PYTHONPATH": str(ROOT / "src")}).stdout.split("\n")
    assert out[:2] == ["False", "True ['adhesion']"], out


@pytest.fixture
def toy():
    """A section [toy] registered from outside the package (as a plug-in would)."""

    def parse(t, where):
        V.check_keys(t, ("gain",), f"{where}.")
        return {"gain": V.number(f"{where}.gain", V.required(t, "gain", f"{where}.", "2"), gt=0)}

    s = sections.register_section(sections.Section("toy", parse=parse, replaces=(("bond", "toy.gain"),),
                                                   why="the toy does not use it"))
    yield s
    sections._REGISTRY.pop("toy", None)


def test_a_section_registered_outside_the_package_is_read_from_a_scenario_file(toy):
    base = sf.example_text(bond=None)
    got = sf.loads(base + "\n[toy]\ngain = 3\n")
    assert got.sections == (("toy", {"gain": 3.0}),) and got.adhesion is None
    assert got.scenario == sf.loads(base).scenario
    with pytest.raises(ParameterError, match=r"^toy.gain = -1 is out of range: must be > 0$"):
        sf.loads(base + "\n[toy]\ngain = -1\n")
    with pytest.raises(ParameterError, match=r"^toy.gian is not a known key: allowed in \[toy\] are gain "
                                             r"\(did you mean gain\?\)$"):
        sf.loads(base + "\n[toy]\ngian = 3\n")
    with pytest.raises(ParameterError, match=r"^bond: a \[bond\] table does not go with \[toy\] \(the toy does not "
                                             r"use it\): give toy.gain instead$"):
        sf.loads(sf.example_text() + "\n[toy]\ngain = 3\n")
    with pytest.raises(ParameterError, match=r"allowed at the top level are preset, variant, description, gravity, "
                                             r"fluid, cell, flow, tether, bond, forces, numerics, adhesion, toy"):
        sf.loads(base + "\n[toyy]\ngain = 3\n")
    sections._REGISTRY.pop("toy")
    with pytest.raises(ParameterError, match=r"^toy is not a known key"):
        sf.loads(base + "\n[toy]\ngain = 3\n")


def test_a_section_that_replaces_the_tether_must_say_what_stands_in_for_it():
    with pytest.raises(TypeError, match=r"section \[x\] replaces \[tether\]: it needs a stand_in"):
        sections.Section("x", parse=lambda t, where: t, replaces=(("tether", "x.y"),))
