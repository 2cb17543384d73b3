"""The seeded random numbers of the compiled engines: splitmix64 (Steele, Lea & Flood 2014, "Fast splittable
pseudorandom number generators", OOPSLA '14), a counter-based generator whose state is a one-element uint64 array,
with the uniform, exponential and Poisson variates drawn from it and the per-tile seeds of the many-bond wall.

One implementation, on the lowest floor, shared by the many-bond engine (:mod:`tetherflow.adhesion.kinetics`), the
thermal motion of both engines (:mod:`tetherflow.brownian`, :mod:`tetherflow.engine.thermal`,
:mod:`tetherflow.adhesion.thermal`) and their tests. Tested by the generator's known outputs and the variates'
moments (tests/test_adhesion_kinetics.py, tests/test_brownian.py).
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import jit

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_S30 = np.uint64(30)
_S27 = np.uint64(27)
_S31 = np.uint64(31)
_S11 = np.uint64(11)
_INV53 = 1.0 / 9007199254740992.0


@jit
def mix64(z):
    """The splitmix64 finaliser (a bijective avalanche of a uint64)."""
    z = (z ^ (z >> _S30)) * _M1
    z = (z ^ (z >> _S27)) * _M2
    return z ^ (z >> _S31)


@jit
def rng_uniform(state):
    """A uniform double in [0, 1) from the generator ``state`` (a one-element uint64 array), advancing it."""
    state[0] += _GOLDEN
    return float(mix64(state[0]) >> _S11) * _INV53


@jit
def rng_exponential(state):
    """An Exp(1) variate (inversion: -log(1 - u))."""
    return -math.log1p(-rng_uniform(state))


@jit
def tile_state(seed, ix, iz, out):
    """Seed ``out`` (a one-element uint64 array) for the ligands of wall tile (ix, iz): a hash of the run's seed and
    the tile, so a tile holds the same ligands whenever and in whatever order it is visited."""
    a = np.uint64(ix + (1 << 40))
    b = np.uint64(iz + (1 << 40))
    out[0] = mix64(seed ^ mix64(a * _M1 + mix64(b)))


@jit
def rng_poisson(state, mean):
    """A Poisson(mean) variate by inversion (mean <= ~500, the tiles' means are ~24)."""
    u = rng_uniform(state)
    p = math.exp(-mean)
    k = 0
    cdf = p
    while u > cdf and k < 100000:
        k += 1
        p *= mean / k
        cdf += p
        if p < 1e-300 and k > mean:
            break
    return k
