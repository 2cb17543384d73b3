"""Sweep files (``tetherflow sweep FILE.toml``): a ``[base]`` scenario, ``[axes]`` and what to keep."""

from __future__ import annotations

from pathlib import Path

from .. import scenario_file
from ..toml_values import read_toml
from ..units import example_unit
from ..validation import ParameterError
from .axes import resolve_axis

# ---------------------------------------------------------------------------------------------------------------
# sweep files (TOML)
# ---------------------------------------------------------------------------------------------------------------

#: Top-level keys of a sweep file besides the [base] and [axes] tables.
SWEEP_FILE_KEYS = ("keep", "seed", "batch_size", "n_samples", "max_points", "max_result_bytes")


def _check_units_given(axes: dict):
    """In a file, a dimensional axis value must carry its unit (as in scenario files: 1.5 is never 1.5 m)."""
    for name, spec in axes.items():
        p = resolve_axis(name)
        if p.type != "float" or p.units in ("", "1"):
            continue
        vals = [spec.get(k) for k in ("start", "stop", "step") if k in spec] if isinstance(spec, dict) else spec
        if isinstance(vals, list):
            for v in vals:
                if isinstance(v, int | float) and not isinstance(v, bool) and v != 0:
                    unit = example_unit(p.kind) if p.kind else p.units
                    raise ParameterError(f"axes.{name}: {v!r} has no unit: write it as a string with a unit, e.g. "
                                         f"'{v!r} {unit}'")


def load_sweep_file(path) -> dict:
    """The keywords of :func:`sweep` (``base``, ``axes``, ``bond``, ``keep``, ``seed``, ...) from a TOML file.

    ``[base]`` is a scenario in the format of scenario files (:mod:`tetherflow.scenario_file`; its ``[base.bond]``
    is the sweep's bond), ``[axes]`` lists the axes in order, and the optional top-level keys are ``keep``,
    ``seed``, ``batch_size`` and ``n_samples``. Axis values with a dimension carry their units::

        keep = ["peak_tension", "survival_at_wall", "time_to_wall", "stop_reason"]

        [base]
        preset = "zakrisson2015"
        [base.cell]
        radius = "1.5 um"
        [base.flow]
        shear_rate = "1000 1/s"        # every point overrides it here, but the base must be a valid scenario
        [base.tether]
        kind = "stiff"
        length = "3 um"
        [base.bond]
        preset = "papg_galabiose"

        [axes]                           # one dimension each, in this order, named as in the result
        shear_rate = {start = "100 1/s", stop = "2500 1/s", num = 25}
        tether_kind = ["stiff", "helix"]
    """
    path = Path(path)
    where = f"sweep file {str(path)!r}"
    if not path.exists():
        raise ParameterError(f"{where} does not exist")
    d = read_toml(path, where, "a sweep file", byte=True)  # (a byte-order mark is accepted)
    kind = scenario_file.other_kind(d)
    if kind == "fit":
        raise ParameterError(f"{where} is a fit file (written by tetherflow fit), not a sweep file: use it from the "
                             f"sweep's [base.bond] table, file = \"{path.name}\"")
    if kind is None and isinstance(d, dict) and {"cell", "flow", "tether", "adhesion"} & set(d):
        raise ParameterError(f"{where} is a scenario file, not a sweep file: run it with tetherflow run {path} (a "
                             "sweep file puts a scenario under [base] and adds [axes])")
    extra = set(d) - {"base", "axes", *SWEEP_FILE_KEYS}
    if extra:
        raise ParameterError(f"sweep file: unknown key(s) {', '.join(sorted(map(str, extra)))}: use [base], [axes], "
                             f"{', '.join(SWEEP_FILE_KEYS)}")
    if not isinstance(d.get("base"), dict):
        raise ParameterError("sweep file: a [base] table (a scenario, as in scenario files) is needed")
    if not isinstance(d.get("axes"), dict) or not d["axes"]:
        raise ParameterError("sweep file: an [axes] table with at least one axis is needed")
    try:
        sf = scenario_file.parse(d["base"], source=f"{path.name} [base]")
    except ParameterError as e:
        raise ParameterError(f"[base] {e}") from None
    _check_units_given(d["axes"])
    names = {k: f"base.{v}" for k, v in scenario_file.file_keys().items()}  # messages name the file's keys
    kw = {"base": sf.scenario, "axes": d["axes"], "bond": sf.bond, "names": names}
    if sf.adhesion is not None:  # [base.adhesion]: a sweep of many-bond runs
        kw["adhesion"] = sf.adhesion
    if "keep" in d:
        keep = d["keep"]
        if not isinstance(keep, list):
            raise ParameterError(f"keep = {keep!r} is not a list of quantity names")
        kw["keep"] = tuple(keep)
    for k in ("seed", "batch_size", "n_samples", "max_points", "max_result_bytes"):
        if k in d:
            kw[k] = d[k]
    return kw

