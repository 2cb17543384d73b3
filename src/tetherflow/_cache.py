"""Where the compiled kernels are kept, and the compile note, without importing numba (see :mod:`._jit`).

The cache lives in a folder named by a hash of the whole package's sources and the numba version (read from the
installed distribution's metadata, so that this module stays light): ``$NUMBA_CACHE_DIR/tetherflow-<hash>`` if that
variable is set, else ``$XDG_CACHE_HOME/tetherflow/numba-<hash>`` (``~/.cache`` by default).

:func:`note_if_cold` lets a command say that it is about to compile *before* it loads the engine (a few seconds on
a busy machine): when that folder holds no compiled code yet, the compile note of :mod:`._jit` is logged at once
(logger ``tetherflow.jit``), and not again when numba then starts compiling.
"""

from __future__ import annotations

import functools
import hashlib
import logging
import os
import sys
from pathlib import Path

#: The logger of the compile note (the same as :data:`tetherflow._jit.log`).
log = logging.getLogger("tetherflow.jit")

#: The commands that simulate, and so compile the kernels on a first run: they say so before loading the engine.
SIMULATING_COMMANDS = ("table", "simulate", "figure", "run", "sweep", "fit", "warmup")

#: Whether :func:`note_if_cold` logged the note in this process (then :mod:`._jit` does not log it again).
_EARLY = [False]


def numba_version() -> str:
    """The installed numba's version, without importing numba."""
    from importlib import metadata

    try:
        return metadata.version("numba")
    except metadata.PackageNotFoundError:  # pragma: no cover - numba without its metadata
        import numba

        return numba.__version__


@functools.lru_cache(maxsize=1)
def cache_dir() -> str:
    """The folder of this package's compiled-code cache (see the module docstring)."""
    h = hashlib.sha256(numba_version().encode())
    root = Path(__file__).resolve().parent
    for p in sorted(root.rglob("*.py")):
        h.update(str(p.relative_to(root)).encode())
        h.update(p.read_bytes())
    tag = h.hexdigest()[:16]
    user = os.environ.get("NUMBA_CACHE_DIR")
    if user:
        return str(Path(user) / f"tetherflow-{tag}")
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return str(base / "tetherflow" / f"numba-{tag}")


#: What a first run compiles costs, s of CPU on a 2-core machine (the first ``tetherflow table 1`` with a fresh cache:
#: the loop of its case and the kernels it reaches, benchmarks/cli.py --fresh); a case of another kind (tether, bond,
#: history, step control) later compiles its own loop, a few seconds.
FIRST_COMPILE_S = 15


def compile_note() -> str:
    """The message logged when compiling starts: what happens, for how long, where the result is kept."""
    where = cache_dir()
    home = str(Path.home())
    if where.startswith(home + os.sep):
        where = "~" + where[len(home):]
    return (f"compiling tetherflow's numba kernels for this kind of run, once: ~{FIRST_COMPILE_S:g} s (a run of "
            f"another kind compiles its own part later, a few seconds); the compiled code is then cached in {where} "
            f"and later runs start in about a second (tetherflow warmup compiles every kernel at once)")


def note_wanted() -> bool:
    return os.environ.get("TETHERFLOW_COMPILE_NOTE", "1") not in ("0", "false", "False", "no")


def is_cold() -> bool:
    """Whether the cache folder holds no compiled kernel yet (a first run after an install or an upgrade)."""
    folder = Path(cache_dir())
    return not folder.is_dir() or next(folder.rglob("*.nbi"), None) is None


def note_if_cold() -> bool:
    """Log the compile note now if nothing is compiled yet (once per process); True if it was logged."""
    if os.environ.get("TETHERFLOW_DISABLE_JIT", "0") not in ("", "0", "false", "False") or _EARLY[0]:
        return False
    jit_module = sys.modules.get(__package__ + "._jit")
    if jit_module is not None and jit_module._STATE["noted"]:
        return False
    if not is_cold():
        return False
    _EARLY[0] = True
    if jit_module is not None:
        jit_module._STATE["noted"] = True
    if note_wanted():
        log.warning(compile_note())
    return True
