"""Many-bond adhesive dynamics: a cell that translates and rotates near the wall, held by stochastic bonds.

A sphere near a plane wall in shear, free to translate (x, y) and rotate (about the spanwise axis), with the full
translation-rotation resistance of :mod:`tetherflow.hydro.resistance` and Brenner's normal drag, receptors on the
cell and ligands on the wall, bonds that form and break by exact event-driven kinetics (any bond of
:mod:`tetherflow.bonds`, formation in detailed balance), a short-range repulsion, and tetherflow's lift, Basset
force, added mass, inertia and time-dependent shear as switches (Hammer & Apte 1992; Chang, Tees & Hammer 2000).

>>> import tetherflow as tf
>>> from tetherflow import adhesion as ad
>>> sc = ad.psgl1_eselectin_scenario(shear_rate="100 1/s")
>>> res = ad.simulate_adhesion(sc, ad.psgl1_eselectin_spec(), seed=1)
>>> res.summary()["outcome"]

User guide: docs/adhesion.md.
"""

from .diagram import state_diagram
from .engine import run_adhesion, simulate_adhesion
from .file import ADHESION_KEYS, parse_adhesion
from .hydro import free_motion, free_velocity
from .linker import formation_rate, linker_numbers
from .outcomes import OUTCOMES, SUMMARY_QUANTITIES, classify, summarize
from .presets import psgl1_eselectin_scenario, psgl1_eselectin_spec, single_tether_case, type1_pili_spec
from .result import AdhesionResult
from .spec import (
    AdhesionCase,
    AdhesionNumerics,
    AdhesionSpec,
    Kinetics,
    Ligands,
    Linker,
    Outcomes,
    Receptors,
    Repulsion,
    Start,
)

__all__ = [
    "ADHESION_KEYS",
    "OUTCOMES",
    "SUMMARY_QUANTITIES",
    "AdhesionCase",
    "AdhesionNumerics",
    "AdhesionResult",
    "AdhesionSpec",
    "Kinetics",
    "Ligands",
    "Linker",
    "Outcomes",
    "Receptors",
    "Repulsion",
    "Start",
    "classify",
    "formation_rate",
    "free_motion",
    "free_velocity",
    "linker_numbers",
    "parse_adhesion",
    "plot_adhesion",
    "plot_state_diagram",
    "psgl1_eselectin_scenario",
    "psgl1_eselectin_spec",
    "run_adhesion",
    "simulate_adhesion",
    "single_tether_case",
    "state_diagram",
    "summarize",
    "type1_pili_spec",
]


def plot_adhesion(result, path=None, **kwargs):
    """Draw (and with ``path`` write) the trajectory, rotation, bond count and state of a run
    (:func:`tetherflow.adhesion.plotting.plot_adhesion`)."""
    from .plotting import plot_adhesion as _plot

    return _plot(result, path, **kwargs)


def plot_state_diagram(ds, path=None, **kwargs):
    """Draw (and with ``path`` write) the outcome classes of a many-bond sweep or :func:`state_diagram` as a
    categorical map over two axes (:func:`tetherflow.adhesion.plotting.plot_state_diagram`)."""
    from .plotting import plot_state_diagram as _plot

    return _plot(ds, path, **kwargs)
