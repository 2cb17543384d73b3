"""``tetherflow fit``: fit bond (and tether) parameters to a data file (physics.md §10).

Like ``tetherflow run``: the whole input is validated before any work; errors go through the one path of
:mod:`._common` (bad input one line ``error: ...`` with exit code 2, a file that cannot be read or written 1,
Ctrl-C 130, ``tetherflow --debug`` shows the traceback); nothing is written unless everything succeeded (the TOML,
the samples and the plot are written at the end, and removed together if one of them fails). The fitting code
(:mod:`tetherflow.inference`) is imported when the command runs.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import typer

from .._io import check_output
from .._util import json_text
from ..inference import constants as C
from ..validation import ParameterError
from ._app import app
from ._common import EXIT_IO, command, fail, progress_wanted


def _split(values) -> list[str]:
    """Repeated options and comma-separated lists: ``--free bond.k0,bond.x_b --free tether.stiffness``."""
    out = []
    for v in values or ():
        out += [x for x in (s.strip() for s in str(v).replace(",", " ").split()) if x]
    return out


@command(app, "fit")
def fit(
    data: Path = typer.Argument(..., metavar="DATA.csv", help="Data file: tidy CSV, one observation a row, units "
                                "in the header in brackets (e.g. 'force [pN],lifetime [s],censored')."),
    data_kind: str = typer.Option(None, "--data", help="Kind of data: lifetimes, ramp or detachment (one row per "
                                  "event or cell), or the summaries papers print: lifetime_means, off_rates, "
                                  "survival_curve, ramp_means (default: told from the file's header when its "
                                  "columns fit one kind)."),
    model: str = typer.Option("bell", "--model", help="Bond model: bell, catch_slip, dembo, markov (structure from "
                              "--scenario's [bond]) or a bond preset (tetherflow presets)."),
    compare: list[str] = typer.Option(None, "--compare", help="Also fit these models and compare (AIC, BIC; Bell "
                                      "vs catch_slip with a bootstrap likelihood-ratio test). Repeat the option or "
                                      "separate by commas."),
    scenario: Path = typer.Option(None, "--scenario", help="Scenario file (cell, fluid, tether, flow profile) for "
                                  "detachment data; its shear rate is replaced by each row's. Its [bond] gives "
                                  "start values."),
    free: list[str] = typer.Option(None, "--free", help="Scenario-file keys to fit (default every parameter of the "
                                   "bond model), e.g. bond.k0 bond.x_b tether.stiffness. Repeat or use commas."),
    temperature: str = typer.Option(None, "--temperature", help="Temperature, e.g. \"298.15 K\" (default: the "
                                    "scenario bond's k_BT, else 4.11 pN nm)."),
    bayes: bool = typer.Option(False, "--bayes", metavar="", help="Also sample the posterior with emcee (log-uniform "
                               "priors within the bounds); samples saved beside the TOML as <name>.samples.csv."),
    output: Path = typer.Option(None, "-o", "--output", help="Fit file to write (TOML with a [bond] section usable "
                                "in scenario files as [bond] file = \"fit.toml\")."),
    plot: Path = typer.Option(None, "--plot", help="PNG of the data with the fit and its 95 % band."),
    as_json: bool = typer.Option(False, "--json", metavar="", help="Print exactly one JSON object (values in SI)."),
    seed: int = typer.Option(0, "--seed", help="Seed of the multi-start design, bootstrap and sampler."),
    n_boot: int = typer.Option(C.N_BOOT_DEFAULT, "--n-boot", help="Bootstrap replicates of the likelihood-ratio "
                               "test."),
    radius_spread: float = typer.Option(0.0, "--radius-spread", help="Polydisperse cells (detachment): sd of ln r "
                                        "of a lognormal radius around the scenario's (Gauss-Hermite in ln r)."),
    jobs: int = typer.Option(C.N_JOBS_DEFAULT, "--jobs", help="Processes for re-simulating tension histories when "
                             "mechanical parameters are free."),
    n_unknown: str = typer.Option(None, "--n-unknown", help="For lifetime_means and off_rates whose n is not "
                                  "reported (no n or sem column): 'common' fits one n common to all rows from the "
                                  "scatter of the values about the model, reported as a nuisance parameter with its "
                                  "interval; the other intervals then include that scatter. Without it such rows "
                                  "are refused."),
):
    """Fit bond (and tether) parameters to data by maximum likelihood, with 95 % profile-likelihood intervals.

    Parameters that the data cannot determine are reported as not identifiable. With --compare, AIC, BIC and
    (Bell against catch_slip) a bootstrap likelihood-ratio test say whether the data support catch behaviour.

    Example: tetherflow fit lifetimes.csv --data lifetimes --model catch_slip --compare bell -o fit.toml --plot fit.png
    """
    from ..inference.api import fit_prepared, prepare
    from ..inference.data import DATA_KINDS

    if data_kind is not None and data_kind not in DATA_KINDS:
        raise ParameterError(f"--data {data_kind!r} is not one of: {', '.join(DATA_KINDS)}")
    if output is not None:
        check_output(Path(output), ".toml", "--output")
    if plot is not None:
        check_output(Path(plot), ".png", "--plot")
    samples_path = None
    if bayes and output is not None:
        samples_path = Path(output).with_suffix(".samples.csv")
        check_output(samples_path, ".csv", "the samples file beside --output")
    spec = prepare(data, model, kind=data_kind, compare=_split(compare), scenario=scenario,
                   free=_split(free) if free else None, temperature=temperature, radius_spread=radius_spread,
                   n_jobs=jobs, n_boot=n_boot, seed=seed, n_unknown=n_unknown, bayes=bayes)
    res = fit_prepared(spec, bayes=bayes, progress=progress_wanted() and not as_json)
    written = []
    try:
        if samples_path is not None:
            written.append(res.write_samples(samples_path))
            res.bayes["samples_file"] = str(samples_path)
            res.bayes["samples_sha256"] = hashlib.sha256(Path(written[-1]).read_bytes()).hexdigest()
        if output is not None:
            written.append(res.write_toml(output, data_path=data))
        if plot is not None:
            written.append(res.plot(plot))
    except BaseException as e:  # all outputs or none
        for p in written:
            Path(p).unlink(missing_ok=True)
        if isinstance(e, OSError):
            fail(f"cannot write output: {e.strerror or e}", EXIT_IO)
        raise  # (a ParameterError or Ctrl-C: the one path of errors_to_exit_codes)
    if as_json:
        d = res.to_json()
        d["files"] = [str(p) for p in written]
        typer.echo(json_text(d))
        return
    for line in res.summary_lines():
        typer.echo(line)
    for p in written:
        typer.echo(f"wrote {p}")
