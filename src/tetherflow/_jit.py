"""One switch for compiling the physics kernels with numba.

Every physics function that the stepping loop calls is written once, in scalar ``math`` style, and decorated with
:func:`jit`. The decorated object is callable from Python (tests, analysis) and from other compiled functions
(the engine), so the code that is tested is the code that runs. ``TETHERFLOW_DISABLE_JIT=1`` runs everything as
plain Python (slow, but handy in a debugger).

Compiled code is cached on disk so a second start does not recompile. numba keys a cached function on its own
source file only, so a kernel whose callees changed in another file would be loaded stale (after an upgrade, or
while editing). The cache therefore lives in a folder named by a hash of the whole package's sources and the numba
version (:func:`tetherflow._cache.cache_dir`): ``$NUMBA_CACHE_DIR/tetherflow-<hash>`` if that variable is set, else
``$XDG_CACHE_HOME/tetherflow/numba-<hash>`` (``~/.cache`` by default). Any change to the package starts a fresh
cache; old folders can be deleted freely. ``tetherflow warmup`` fills it ahead of the first real run.

A run compiles only what its case needs (the stepping loop is compiled per specialisation:
:mod:`tetherflow.engine.loop`), about :data:`tetherflow._cache.FIRST_COMPILE_S` s for a first run, so it is
announced: the moment numba starts compiling a tetherflow kernel (its compiled
code is missing from, or stale in, that cache), the logger ``tetherflow.jit`` emits one WARNING-level message per
process (shown on stderr by Python's last-resort handler, so in a script or a notebook too; the command line
shows it above its progress bar; ``logging.getLogger("tetherflow").setLevel(logging.ERROR)`` or
``TETHERFLOW_COMPILE_NOTE=0`` silences it), and :func:`compiling` is True while it lasts (the progress bars label
themselves "compiling" meanwhile, their clock ticking). The commands that simulate log the same note before they
even load the engine when the cache folder is empty (:func:`tetherflow._cache.note_if_cold`), so that a first run
says so within a second of starting.
"""

from __future__ import annotations

import logging
import os
import time

from . import _cache
from ._cache import cache_dir, compile_note, note_wanted

__all__ = ["DISABLE_JIT", "cache_dir", "compile_note", "compiled_count", "compiling", "jit", "log"]

DISABLE_JIT = os.environ.get("TETHERFLOW_DISABLE_JIT", "0") not in ("", "0", "false", "False")

#: The logger of the compile note (see the module docstring).
log = logging.getLogger("tetherflow.jit")

#: Compile state of this process: depth of nested tetherflow compilations, when the outermost started (time.time()),
#: whether the note was logged.
_STATE = {"depth": 0, "since": None, "noted": _cache._EARLY[0]}
#: How many tetherflow kernel specialisations numba compiled in this process (:func:`compiled_count`).
_COMPILED = [0]


def compiling() -> bool:
    """Whether numba is compiling a tetherflow kernel in this process right now."""
    return _STATE["depth"] > 0


def compiled_count() -> int:
    """How many tetherflow kernel specialisations numba has compiled in this process (cache misses)."""
    return _COMPILED[0]


def _on_compile_start(module: str):
    """A numba compilation started (numba's ``numba:compile`` event: after a cache miss, never on a cache hit)."""
    if not module.startswith("tetherflow"):
        return
    _COMPILED[0] += 1
    _STATE["depth"] += 1
    if _STATE["depth"] == 1:
        _STATE["since"] = time.time()
        if not _STATE["noted"]:
            _STATE["noted"] = True
            if note_wanted():
                log.warning(compile_note())


def _on_compile_end(module: str):
    if module.startswith("tetherflow") and _STATE["depth"] > 0:
        _STATE["depth"] -= 1
        if _STATE["depth"] == 0:
            _STATE["since"] = None


if DISABLE_JIT:  # pragma: no cover - exercised by hand

    def jit(func=None, **_kwargs):
        if func is None:
            return lambda f: f
        return func

else:
    import numba
    from numba.core import config as _numba_config
    from numba.core import event as _numba_event

    class _CompileListener(_numba_event.Listener):
        """Follows numba's compile events (numba.core.event, fired only when numba really compiles)."""

        @staticmethod
        def _module(event) -> str:
            disp = (event.data or {}).get("dispatcher")
            return str(getattr(getattr(disp, "py_func", None), "__module__", "") or "")

        def on_start(self, event):
            _on_compile_start(self._module(event))

        def on_end(self, event):
            _on_compile_end(self._module(event))

    _numba_event.register("numba:compile", _CompileListener())

    def _compile(func, opts):
        old = _numba_config.CACHE_DIR
        _numba_config.CACHE_DIR = cache_dir()  # read when the dispatcher's cache is created, i.e. now
        try:
            return numba.njit(**opts)(func)
        finally:
            _numba_config.CACHE_DIR = old

    def jit(func=None, **kwargs):
        """``numba.njit`` with ``cache=True``, ``error_model='numpy'`` (IEEE results, no exceptions on /0) and
        ``no_cfunc_wrapper=True`` (the C-callable wrapper serves only first-class function values, which no kernel
        uses; without it a kernel compiles ~20 % faster)."""
        opts = {"cache": True, "error_model": "numpy", "no_cfunc_wrapper": True}
        opts.update(kwargs)
        if func is None:
            return lambda f: _compile(f, opts)
        return _compile(func, opts)
