"""tetherflow: forces on, and bond survival of, a cell tethered to a wall in near-wall shear flow.

Implements Zakrisson, Wiklund, Axner & Andersson (2015), "Tethered cells in fluid flows - Beyond the Stokes' drag
force approach", Phys. Biol., with the corrections of docs/physics.md.

>>> import tetherflow as tf
>>> sc = tf.presets.scenario("zakrisson2015", radius="1 um", length="2 um", shear_rate="100 1/s")
>>> traj = tf.simulate(sc)
"""

import os as _os
import signal as _signal
import sys as _sys

if _sys.argv and _os.path.basename(_sys.argv[0]) == "tetherflow":  # the command line: see tetherflow.cli.main

    def _interrupted_while_starting(signum, frame):  # Ctrl-C while the libraries load: one line, exit 130
        _os.write(2, b"error: interrupted\n")
        _os._exit(130)

    _signal.signal(_signal.SIGINT, _interrupted_while_starting)

from . import bonds, constants, flows, presets, scenario_file  # noqa: E402
from ._version import __version__  # noqa: E402
from .channel import Capillary, ParallelPlate  # noqa: E402
from .engine import simulate  # noqa: E402
from .result import Trajectory  # noqa: E402
from .run import Run, run_file  # noqa: E402
from .scenario import VARIANTS, Cell, ChamberFlow, Flow, Fluid, ForceModel, Numerics, Scenario  # noqa: E402
from .sweep import sweep  # noqa: E402
from .tethers import Free, HelixPilus, Hookean, Stiff  # noqa: E402
from .validation import ParameterError  # noqa: E402

__all__ = [
    "VARIANTS",
    "Capillary",
    "ChamberFlow",
    "Cell",
    "Flow",
    "Fluid",
    "ForceModel",
    "Free",
    "HelixPilus",
    "Hookean",
    "Numerics",
    "ParallelPlate",
    "ParameterError",
    "Run",
    "Scenario",
    "Stiff",
    "Trajectory",
    "__version__",
    "bonds",
    "constants",
    "flows",
    "scenario_file",
    "presets",
    "run_file",
    "simulate",
    "sweep",
]
