"""Commands for scenario work: ``init`` writes a commented scenario file, ``run`` simulates one (netCDF,
optionally CSV), ``info`` summarises a result, ``plot`` draws it, ``presets`` lists the force presets, tethers and
bonds with their parameters and provenance tags. Bad input prints one line ``error: ...`` and exits with code 2,
before any work and without writing anything; an invalid result exits with code 3 (the file is written, so that
``info`` can show why).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import typer

from .._io import check_output, check_target
from ..bonds import BOND_PRESETS, bond_preset, bond_to_dict
from ..presets import DEFAULT_PRESET, FORCE_PRESETS, PRESET_DOCS
from ..result import ADHESION_TITLE, TRAJECTORY_TITLE, reading, result_title
from ..run import Run, run_file
from ..scenario import VARIANTS
from ..scenario_file import (
    BOND_COMMON_KEYS,
    BOND_KEYS,
    EXAMPLE_FLOWS,
    EXAMPLE_TETHERS,
    load,
    write_example,
)
from ..tethers import REGISTRY
from ..units import OUTPUT_UNITS
from ..validation import ParameterError, check_choice, check_int
from . import adhesion as adhesion_cli
from ._app import app
from ._common import (
    EXIT_INVALID,
    Phases,
    TimeBar,
    bond_description,
    command,
    display,
    duration,
    progress_wanted,
    to_json,
    write_pair,
)

# ---------------------------------------------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------------------------------------------


def _or(names) -> str:
    """``a, b or c``."""
    names = list(names)
    return ", ".join(names[:-1]) + " or " + names[-1] if len(names) > 1 else "".join(names)


def _case(sc) -> str:
    """One line describing a scenario in friendly units."""
    teth = sc.tether
    t = f"{teth.kind} tether L = {teth.length_m * 1e6:g} um (to the {teth.length_to})"
    if teth.kind == "hookean":
        t += f", k = {teth.stiffness_n_per_m * 1e6:g} pN/um"
    fl = sc.flow
    if getattr(fl, "channel", None) is not None:
        ch = fl.channel
        size = (f"{ch.height_m * 1e6:g} um x {ch.width_m * 1e3:g} mm parallel plate" if ch.shape == "parallel_plate"
                else f"capillary of radius {ch.radius_m * 1e6:g} um")
        s = (f"S = {fl.shear_rate_1_s:.4g} 1/s from Q = {fl.flow_rate_m3_s * 6e10:.4g} uL/min in a {size} "
             f"(channel Re {sc.channel_reynolds:.3g})")
    elif fl.is_constant:
        s = f"S = {fl.shear_rate_1_s:g} 1/s"
    else:
        s = (f"S(t) from a {len(fl.times_s)}-point table, {min(fl.rates_1_s):g}-{max(fl.rates_1_s):g} 1/s over "
             f"{duration(fl.times_s[-1])}")
    return (f"r = {sc.cell.radius_m * 1e6:g} um, {t}, {s}; fluid {sc.fluid.density_kg_m3:g} kg/m^3, "
            f"{sc.fluid.viscosity_pa_s * 1e3:g} mPa s")


def _summary_lines(run: Run) -> list[str]:
    traj = run.trajectory
    sc = traj.scenario
    sp = run.spec
    tp, fp = traj.peak()
    rows = []
    if sp.source or sp.description:
        rows.append(("scenario", ": ".join(x for x in (sp.source, sp.description) if x)))
    rows.append(("preset", f"{sc.preset}, variant {sp.variant}"))
    rows.append(("case", _case(sc)))
    if sc.forces.brownian:  # (brown1, issue 22: thermal motion; nothing is printed when it is off)
        from ..engine.thermal import thermal_summary

        rows.append(("thermal", thermal_summary(sc)))
    stop = sc.stop_height_m
    where = (f"at the wall (centre at {stop / sc.cell.radius_m:.4g} r = {stop * 1e6:.4g} um)"
             if traj.stop_reason == "wall" else f"({traj.stop_reason})")
    rows.append(("stopped", f"{where} after {duration(traj.end_time)}, {len(traj.t)} samples"))
    if traj.is_valid:
        rows.append(("status", "ok"))
        rows.append(("peak tension", f"{fp * 1e12:.4g} pN at {duration(tp)}"))
    else:
        rows.append(("status", "INVALID: the numbers of this run are not usable"))
        for r in traj.invalid:
            rows.append(("invalid", r))
    if run.bond is not None:
        b = run.bond
        how = (f"preset {sp.bond_preset}" if sp.bond_preset else f"fitted, from {sp.bond_file}" if sp.bond_file
               else "user-defined")
        if sp.bond_changes:
            how += f", changed: {', '.join(sp.bond_changes)}"
        rows.append(("bond", bond_description(b, how)))
        if traj.is_valid:
            band = run.band
            rows.append(("survival", f"{run.survival_at_end:.6g} at the end of the run"
                         + (f" ({band.text()})" if band is not None else "")))
            if band is not None:
                rows.append(("band", f"holds the uncertainty of the fitted {', '.join(band.free)} given the fit's "
                             f"data ({band.method_text}); leaves out {band.leaves_out}"))
                for n in band.notes:
                    rows.append(("band", n))
        if run.band_note:
            rows.append(("band", f"none: {run.band_note}"))
    else:
        rows.append(("bond", "none (add a [bond] section to compute the survival)"))
    for n in run.provenance_notes():
        rows.append(("note", n))
    if traj.warnings:
        for w in traj.warnings:
            rows.append(("warning", w))
    else:
        rows.append(("warnings", "none"))
    return [f"{k:<13} {v}" for k, v in rows]


# ---------------------------------------------------------------------------------------------------------------
# commands
# ---------------------------------------------------------------------------------------------------------------


@command(app, "init")
def init_command(
    path: Path = typer.Argument(Path("scenario.toml"), metavar="PATH", help="File to write (default "
                                "scenario.toml here)."),
    force: bool = typer.Option(False, "--force", metavar="", help="Overwrite the file if it exists."),
    flow: str = typer.Option("constant", "--flow", help="Which [flow] example is active: "
                             f"{_or(EXAMPLE_FLOWS)} (the others are left as comments)."),
    tether: str = typer.Option("stiff", "--tether", help="Tether kind of the example ([tether] kind): "
                               f"{_or(EXAMPLE_TETHERS)} (free: no tether, a free sphere)."),
    bond: str = typer.Option("fimh_mannose", "--bond", help="Bond preset of the example ([bond] preset): "
                             f"{_or(BOND_PRESETS)}, or none for no bond."),
    adhesion: bool = typer.Option(False, "--adhesion", metavar="", help="Write a many-bond example instead (a "
                                  "leukocyte rolling on E-selectin: an [adhesion] table)."),
):
    """Write a commented example scenario file (TOML) that `tetherflow run` accepts as it is.

    Example: tetherflow init case.toml --flow burst --tether helix
    """
    if not path.exists() or force:  # a folder that cannot take the file is refused before any work (exit 2)
        check_target(path, "path")
    if adhesion:  # many bonds: tetherflow.adhesion's example
        from ..adhesion.file import write_example as write_adhesion_example

        written = write_adhesion_example(path, force=force)
        typer.echo(f"wrote {written}; run it with: tetherflow run {written}")
        return
    check_choice("--flow", flow, EXAMPLE_FLOWS)
    check_choice("--tether", tether, EXAMPLE_TETHERS)
    check_choice("--bond", bond, tuple(BOND_PRESETS) + ("none",))
    written = write_example(path, force=force, flow=flow, tether=tether, bond=None if bond == "none" else bond)
    typer.echo(f"wrote {written}; run it with: tetherflow run {written}")


@command(app, "run")
def run_command(
    scenario: Path = typer.Argument(..., metavar="SCENARIO.toml", help="Scenario file (see tetherflow init)."),
    output: Path = typer.Option(None, "-o", "--output", help="netCDF file to write (default: <scenario name>.nc "
                                "in the current folder)."),
    csv: bool = typer.Option(False, "--csv", metavar="",
                             help="Also write the time series as CSV beside the netCDF file."),
    csv_units: str = typer.Option("si", "--csv-units", help="Units of the CSV columns: si (as in the netCDF "
                                  "file) or friendly (ms, µm, µm/s, pN)."),
    as_json: bool = typer.Option(False, "--json", metavar="", help="Print a JSON summary instead of text."),
    seed: int = typer.Option(None, "--seed", help="Seed of a many-bond run (a file with an [adhesion] table; "
                             "default 0, recorded in the result)."),
    band: bool = typer.Option(True, "--band/--no-band", help="With a bond from a fit file ([bond] file = "
                              "\"fit.toml\"): the 95 % band of the survival from the fit's profile likelihood or "
                              "posterior samples (the fit is rebuilt from its data file: a few seconds). "
                              "--no-band skips it."),
):
    """Simulate a scenario file; save the trajectory (and the bond's survival) as netCDF, optionally CSV.

    The whole file is validated before anything runs; a bad file writes nothing. When the file has a bond table,
    its survival along the tension (compression counts as 0) is carried along every step and stored as the
    variable `survival` and the attribute `survival_at_end`. An invalid result (the run failed numerically or left
    a model's range grossly) is written, reported in one line and exits with code 3.

    A bond from a fit file ([bond] file = "fit.toml", written by tetherflow fit) gets the 95 % band of its
    survival: from the fit's posterior samples when it has them (--bayes), else its profile likelihood, rebuilt
    from the data file the fit names (found where it was, or beside the fit file, and checked by its sha256). The
    band holds the fitted parameters' uncertainty only: not the parameters held fixed in the fit, nor the
    mechanics' own; a run without a fitted bond, or an invalid run, has none.

    A file with an [adhesion] table is a many-bond run (tetherflow.adhesion, docs/adhesion.md): its trajectory,
    bond events and bond table are written, with the outcome (rolling, firm adhesion, ...) and the seed.

    Example: tetherflow run case.toml -o case.nc --csv --csv-units friendly
    """
    check_choice("--csv-units", csv_units, OUTPUT_UNITS)
    spec = load(scenario)
    out = check_output(Path(output) if output is not None else Path(Path(scenario).stem + ".nc"), ".nc",
                       "--output")
    if spec.adhesion is not None:  # many bonds: tetherflow.adhesion
        return adhesion_cli.run(spec, out, csv, check_int("--seed", seed, ge=0) if seed is not None else None,
                                as_json, csv_units)
    if seed is not None:
        raise ParameterError(f"--seed = {seed}: a single-tether run is deterministic; --seed is for files with an "
                             "[adhesion] table")
    csv_path = check_output(out.with_suffix(".csv"), ".csv", "--csv") if csv else None
    fitted = band and spec.bond is not None and bool(spec.bond_file)
    why_no_band = ""
    if fitted:  # checked before any work: the files the band needs (their absence is a note, not an error)
        from ..inference.runband import band_problem, with_band

        why_no_band = band_problem(spec.bond_file)
    with TimeBar(progress_wanted() and not as_json) as tbar:  # by simulated time: long runs show how far they are
        run = run_file(spec, progress=tbar.callback if tbar.bar is not None else None)
    if fitted and why_no_band:
        run = dataclasses.replace(run, band_note=why_no_band)
    elif fitted:
        with Phases(["survival band"], progress_wanted() and not as_json) as bar:  # the fit is rebuilt: seconds
            run = with_band(run)
            bar.next()
    with Phases(["writing " + out.name], progress_wanted() and not as_json) as bar:
        written = write_pair(out, csv_path, run.to_netcdf, lambda p: run.to_csv(p, units=csv_units))
        bar.next()
    if as_json:
        typer.echo(to_json({**run.summary(), "files": written}))
    else:
        for line in _summary_lines(run):
            typer.echo(line)
        for p in written:
            typer.echo(f"wrote {p}")
    if not run.trajectory.is_valid:
        typer.echo(f"invalid: {'; '.join(run.trajectory.invalid)} (written to {out}; tetherflow info {out})",
                   err=True)
        raise typer.Exit(EXIT_INVALID)


@command(app, "info")
def info_command(
    result: Path = typer.Argument(..., metavar="RESULT.nc", help="netCDF file written by tetherflow run, "
                                  "tetherflow simulate or tetherflow sweep."),
    as_json: bool = typer.Option(False, "--json", metavar="", help="Print one JSON object (every parameter included)."),
):
    """Summarise a saved result: version, preset, stop reason, status, peak tension, survival, provenance,
    warnings; for a many-bond result: its outcome, velocities, bonds, pauses and seed; for a sweep: its axes,
    quantities, counts of ok/invalid/failed points and warnings, provenance.

    Example: tetherflow info case.nc --json
    """
    from ..sweep.view import is_sweep_result, open_sweep, sweep_info_lines, sweep_summary

    if is_sweep_result(result):  # (first: a zarr sweep is a folder)
        with reading(f"result = {str(result)!r}", "tetherflow sweep result"):
            summary = sweep_summary(open_sweep(result), result)
            lines = sweep_info_lines(summary)
        typer.echo(to_json(summary) if as_json else "\n".join(lines))
        return
    with reading(f"result = {str(result)!r}"):  # (a malformed file: one line, not a traceback)
        if adhesion_cli.info(result, as_json):  # a many-bond result
            return
        run = Run.from_netcdf(result)
        text = to_json({"file": str(result), **run.summary()}) if as_json else "\n".join(
            [f"{'result':<13} {result} (tetherflow {run.trajectory.version})"] + _summary_lines(run))
    typer.echo(text)


@command(app, "plot")
def plot_command(
    results: list[Path] = typer.Argument(..., metavar="RESULT.nc", help="netCDF file(s) written by tetherflow "
                                         "run (several: overlaid), or one written by tetherflow sweep."),
    output: Path = typer.Option(None, "-o", "--output", help="Image to write: .png, .pdf or .svg, by the extension "
                                "(default: <first result's name>.png in the current folder)."),
    bond: str = typer.Option(None, "--bond", help="Draw the survival of this bond preset along the tension "
                             "(default: the run's own bond, if it has one)."),
    panel: list[str] = typer.Option([], "--panel", help="Only this panel: tension, forces, path or survival "
                                    "(repeatable; default: all that apply)."),
    label: list[str] = typer.Option([], "--label", help="Legend label of each run when overlaying several, in "
                                    "order (repeatable; default: the file names)."),
    x: str = typer.Option(None, "--x", help="Sweep: the axis along the x axis (default: the first numeric axis)."),
    color: str = typer.Option(None, "--color", help="Sweep: the axis drawn as one line per value (default: the "
                              "next axis; two numeric axes give a heat map)."),
    quantity: str = typer.Option(None, "--quantity", help="Sweep: the quantity to draw (default: survival_at_wall "
                                 "if kept, else the first numeric one)."),
    title: str = typer.Option(None, "--title", help="Title of the figure (default: what was run, e.g. the version, "
                              "preset, shear rate and tether; --title '' for none)."),
):
    """Draw saved results: force components, tension (and S(t)), the cell's path and the bond's survival;
    several runs overlaid; or a sweep (a quantity against one axis, a line per value of another, or a heat map).

    A many-bond result (tetherflow run on a file with [adhesion]) is drawn as its path, rotation, bonds and gap; a
    sweep of many-bond runs as its state diagram (the outcome class over two axes).

    Example: tetherflow plot case.nc -o case.pdf --panel tension

    Also: tetherflow plot a.nc b.nc --label "type 1 pilus" --label stiff -o compare.svg --title "E. coli at 2300 1/s";
    tetherflow plot grid.nc --x shear_rate --color tether_kind --quantity survival_at_wall
    """
    from ..plotting import PANELS, check_figure_output, plot_run, plot_runs
    from ..sweep.view import is_sweep_result, open_sweep, plot_sweep

    first = Path(results[0])
    out, _ = check_figure_output(Path(output) if output is not None else Path(first.stem + ".png"), "--output")
    panels = tuple(panel) or None
    if panels is not None:
        for p in panels:
            check_choice("--panel", p, PANELS)
    if len(results) == 1 and not first.is_dir():  # a many-bond result or sweep (tetherflow.adhesion) draws itself
        given = {"--panel": panels, "--label": label or None, "--x": x, "--color": color, "--quantity": quantity}
        with reading(f"result = {str(first)!r}"):
            drawn = adhesion_cli.plot(first, out, bond, given, title=title)
        if drawn is not None:
            typer.echo(f"wrote {drawn}")
            return
    sweeps = [is_sweep_result(r) for r in results]
    if any(sweeps):
        if len(results) > 1:
            raise ParameterError(f"RESULT = {str(results[sweeps.index(True)])!r} is a sweep: plot one sweep at a "
                                 "time, and runs without it")
        for opt, v in (("--bond", bond), ("--panel", panels), ("--label", label or None)):
            if v is not None:
                raise ParameterError(f"{opt} is for run results: {str(first)!r} is a sweep (use --x, --color, "
                                     "--quantity)")
        ds = open_sweep(first)
        with Phases(["drawing " + out.name], progress_wanted()), reading(f"result = {str(first)!r}",
                                                                          "tetherflow sweep result"):
            written = plot_sweep(ds, out, x=x, color=color, quantity=quantity, source=first.name, title=title)
        typer.echo(f"wrote {written}")
        return
    for opt, v in (("--x", x), ("--color", color), ("--quantity", quantity)):
        if v is not None:
            raise ParameterError(f"{opt} = {v!r} is for sweep results: {str(first)!r} is a run (use --panel, --label)")
    if len(results) > 1:  # overlays are of single-tether runs only: say so before reading them all
        titles = [result_title(r) if Path(r).is_file() else None for r in results]
        many = [str(r) for r, t in zip(results, titles, strict=True) if t == ADHESION_TITLE]
        single = [(str(r), t) for r, t in zip(results, titles, strict=True) if t != ADHESION_TITLE]
        if many:
            if single:
                what = "a single-tether run" if single[0][1] == TRAJECTORY_TITLE else "not a many-bond result"
                why = f" and {single[0][0]!r} is {what}: they cannot be overlaid"
            else:
                why = ": many-bond results cannot be overlaid"
            raise ParameterError(f"RESULT = {many[0]!r} is a many-bond result{why} (plot overlays single-tether runs "
                                 f"only); plot it alone: tetherflow plot {many[0]}")
    if label and len(label) != len(results):
        raise ParameterError(f"--label given {len(label)} time(s) for {len(results)} result file(s): give one label "
                             "per file, in order, or none (the file names)")
    if len(results) > 1 and panels is not None and "forces" in panels:
        raise ParameterError("--panel = 'forces' draws one run's force components: give one result file, or "
                             "--panel tension, path or survival to overlay several")
    the_bond = bond_preset(check_choice("--bond", bond, tuple(BOND_PRESETS))) if bond is not None else None
    names = [Path(r).name for r in results]
    with Phases([f"reading {n}" for n in names] + ["drawing " + out.name], progress_wanted()) as bar:
        runs = []
        for r in results:
            runs.append(Run.from_netcdf(r))
            bar.next()
        if len(runs) == 1:
            written = plot_run(runs[0], out, bond=the_bond, panels=panels, title=title)
        else:
            written = plot_runs(runs, out, labels=list(label) or [Path(r).stem for r in results], bond=the_bond,
                                panels=panels, title=title)
        bar.next()
    typer.echo(f"wrote {written}")


@command(app, "presets")
def presets_command(
    as_json: bool = typer.Option(False, "--json", metavar="", help="Print one JSON object."),
):
    """List the force-model presets, tether kinds and bond presets with their parameters and provenance tags.

    Example: tetherflow presets --json
    """
    data = presets_data()
    if as_json:
        typer.echo(to_json(data))
        return
    typer.echo("Force-model presets (preset = \"...\" in a scenario file; --preset for table and figure):")
    for p in data["force_presets"]:
        star = " (default)" if p["default"] else ""
        typer.echo(f"  {p['name']}{star}: {p['doc']}")
        typer.echo("      " + ", ".join(f"{k} = {v}" for k, v in p["models"].items()))
    typer.echo(f"  variants (variant = \"...\"): {', '.join(data['variants'])}")
    typer.echo("")
    typer.echo("Tethers ([tether] kind = \"...\"; every kind takes length and length_to):")
    for t in data["tethers"]:
        typer.echo(f"  {t['kind']}: {t['doc']} [{t['provenance']}]")
        for k, v in t["keys"].items():
            shown = f'"{v["default"]}"' if v["default_si"] is not None else "(not set)"
            typer.echo(f"      {k} = {shown}  [{v['provenance']}]  {v['doc']}")
    typer.echo("")
    typer.echo("Bonds ([bond] preset = \"...\"; tags: [recalled] unconfirmed literature value, [synthetic] "
               "placeholder, not data, [fitted: <dataset>] fitted by tetherflow to a published data set of "
               "tetherflow.datasets):")
    for b in data["bonds"]:
        typer.echo(f"  {b['name']} ({b['kind']}) [{b['provenance']}]: {b['doc']}")
        typer.echo("      " + ", ".join(f"{k} = {v}" for k, v in b["keys"].items()))
        for line in b["source"]:
            typer.echo(f"      {line}")



# ---------------------------------------------------------------------------------------------------------------
# presets data
# ---------------------------------------------------------------------------------------------------------------

def presets_data() -> dict:
    """Everything ``tetherflow presets`` prints, JSON-ready."""
    from ..datasets.fitted import FittedPreset, source_lines

    out = {"force_presets": [], "variants": list(VARIANTS), "tethers": [], "bonds": []}
    for name, fm in FORCE_PRESETS.items():
        d = dataclasses.asdict(fm)
        out["force_presets"].append({
            "name": name, "default": name == DEFAULT_PRESET, "doc": PRESET_DOCS.get(name, ""),
            "models": {k: v for k, v in d.items() if isinstance(v, str)},
        })
    for kind, cls in REGISTRY.items():  # every tether kind describes its own keys (tethers/base.py Key)
        fields = {f.name: f.default for f in dataclasses.fields(cls)}
        entry = {"kind": kind, "doc": cls.DOC, "provenance": cls.TAG, "keys": {}}
        for key in cls.KEYS:
            if key.kind == "temperature":
                continue
            default = fields.get(key.field)
            shown = display(default, key.kind) if default is not None else None
            entry["keys"][key.toml] = {"field": key.field, "default": shown, "default_si": default,
                                       "provenance": key.tag, "doc": key.doc}
        out["tethers"].append(entry)
    for name, factory in BOND_PRESETS.items():
        bond = factory()
        d = bond_to_dict(bond)
        source = source_lines(name, factory)
        keys = {}
        for k, (fld, qkind) in {**BOND_KEYS[bond.kind], **BOND_COMMON_KEYS}.items():
            if qkind == "temperature":
                continue
            v = d[fld]
            keys[k] = v if isinstance(v, str) else display(v, qkind.split(":")[-1])
        doc = getattr(factory, "doc", None) or factory.__doc__ or ""
        doc = doc.strip().splitlines()[0] if doc.strip() else ""
        entry = {"name": name, "kind": bond.kind, "provenance": bond.provenance, "doc": doc, "keys": keys,
                 "parameters": d, "source": source}
        if isinstance(factory, FittedPreset):
            info = factory.info()
            entry["fitted"] = {k: info[k] for k in ("dataset", "citation", "digitized_by", "criterion",
                                                    "selected_model", "candidates", "assumptions", "dataset_sha256",
                                                    "test_fixture")}
            entry["fitted"]["parameters"] = info["fit"].get("parameters", {})
            entry["fitted"]["comparison"] = info["fit"].get("comparison", [])
        out["bonds"].append(entry)
    return out
