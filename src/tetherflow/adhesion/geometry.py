"""Where the molecules are: receptor sites on the rotating sphere, ligands on the wall (tiles made on demand), and
the candidate search that finds, each step, the few receptor-ligand pairs close enough to bind.

Body frame and rotation. A site has body-frame coordinates (b_x, b_y, b_z) (m, y up at angle 0). The sphere turns
about the spanwise axis z by the angle theta, positive in the rolling sense (:mod:`tetherflow.hydro.resistance`:
its bottom moves upstream); with b_x = rho sin(phi), b_y = -rho cos(phi) the site is at

    p = (x + rho sin(phi - theta), y - rho cos(phi - theta), b_z),

so phi - theta is its angle from the lowest point, and the sites near the wall are those with phi - theta near 0.
Sites are kept sorted by phi, and the near-wall ones are found by two binary searches on a window of half-width
arccos((y - reach) / rho_max) about theta (a cell list in the angle). Sites that can never come within reach of
the wall (a - rho > reach; rho = sqrt(b_x^2 + b_y^2)) are dropped once, at the start.

Wall tiles. The wall (y = 0, coordinates x and z) is cut into square tiles of side T chosen so that a tile holds
TILE_MEAN_LIGANDS on average; the ligands of tile (i, k) are generated when first needed, from a hash of the run's
seed and (i, k) (:func:`tetherflow.adhesion.kinetics.tile_state`), so the wall is the same whatever the path of
the cell, and only the tiles near it are ever made. A direct-mapped cache of TILE_SLOTS^2 tiles holds them; a
ligand's bound flag lives there (re-marked from the bond list if a tile is ever made again).
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import jit
from ..validation import ParameterError
from . import defaults as D
from .kinetics import rng_poisson, rng_uniform, tile_state

#: Ligand placement codes (spec.LIGAND_PLACEMENTS order).
LIG_RANDOM = 0
LIG_LATTICE = 1
LIG_CONTINUUM = 2

#: The tag of an empty cache slot, and the "tile" of a ligand placed by hand (a start bond) or on a continuum.
NO_TILE = -(1 << 62)

GOLDEN_ANGLE = math.pi * (3.0 - math.sqrt(5.0))


def receptor_positions(receptors, radius_m: float, rng: np.random.Generator) -> np.ndarray:
    """Body-frame coordinates (count, 3) of the receptor sites (m).

    ``random``: uniform on the sphere of radius a (normal vectors, normalised: Muller 1959); ``fibonacci``: the
    Fibonacci lattice, z_k = 1 - (2k + 1)/n, azimuth k times the golden angle (Gonzalez 2010, Math. Geosci. 42, 49);
    ``centre``: all at the centre; ``explicit``: as given (each within the sphere, else ParameterError).
    """
    n = receptors.count
    if n == 0:
        return np.zeros((0, 3))
    if receptors.placement == "random":
        v = rng.standard_normal((n, 3))
        return radius_m * v / np.linalg.norm(v, axis=1, keepdims=True)
    if receptors.placement == "fibonacci":
        k = np.arange(n)
        yk = 1.0 - (2.0 * k + 1.0) / n
        rk = np.sqrt(np.maximum(0.0, 1.0 - yk * yk))
        az = k * GOLDEN_ANGLE
        return radius_m * np.column_stack([rk * np.cos(az), yk, rk * np.sin(az)])
    if receptors.placement == "centre":
        return np.zeros((n, 3))
    p = np.asarray(receptors.positions_m, dtype=float)
    r = np.linalg.norm(p, axis=1)
    if np.any(r > radius_m * (1 + 1e-9)):
        i = int(np.argmax(r))
        raise ParameterError(f"receptors.positions_m[{i}] is {r[i]:g} m from the centre: must be <= the radius "
                             f"{radius_m:g} m")
    return p


def receptor_arrays(pos: np.ndarray, radius_m: float, reach_m: float, keep=()):
    """(index, rho, phi, z) of the sites that can reach the wall (a - rho <= reach) and those listed in ``keep``
    (e.g. holding a bond at the start), sorted by phi in [0, 2 pi). ``index`` maps them back to rows of ``pos``."""
    bx, by, bz = pos[:, 0], pos[:, 1], pos[:, 2]
    rho = np.hypot(bx, by)
    phi = np.mod(np.arctan2(bx, -by), 2 * np.pi)
    mask = radius_m - rho <= reach_m * (1 + 1e-12) + 1e-18
    mask[np.asarray(list(keep), dtype=np.int64)] = True
    keep = np.nonzero(mask)[0]
    order = keep[np.argsort(phi[keep], kind="stable")]
    return (np.ascontiguousarray(order, dtype=np.int64), np.ascontiguousarray(rho[order]),
            np.ascontiguousarray(phi[order]), np.ascontiguousarray(bz[order]))


def tile_layout(density_1_m2: float, placement: int, extent_m: float):
    """(side T in m, ligands per tile cap, slots per direction, lattice points per tile side) of the wall tiles.

    Poisson: T = sqrt(TILE_MEAN_LIGANDS / density); the cap mean + 8 sqrt(mean) + 16 (exceeded with probability
    < 1e-12 per tile; a run that meets a fuller tile is marked invalid). Lattice: T a whole number of lattice
    spacings. Slots: enough that the cache spans 8 times ``extent_m`` (the reach of the contact zone), at least
    TILE_SLOTS and at most 256.
    """
    if placement == LIG_CONTINUUM or density_1_m2 <= 0:
        return 1.0, 1, 1, 1
    side = math.sqrt(D.TILE_MEAN_LIGANDS / density_1_m2)
    per = 1
    if placement == LIG_LATTICE:
        spacing = 1.0 / math.sqrt(density_1_m2)
        per = max(1, int(round(side / spacing)))
        side = per * spacing
        cap = per * per
    else:
        mean = density_1_m2 * side * side
        cap = int(math.ceil(mean + 8.0 * math.sqrt(mean) + 16.0))
    slots = int(min(256, max(D.TILE_SLOTS, math.ceil(8.0 * extent_m / side))))
    return side, cap, slots, per


@jit
def floor_div(x, side):
    """The tile index of coordinate x (m): floor(x / side) as an int."""
    return int(math.floor(x / side))


@jit
def ensure_tile(ix, iz, seed, density, side, placement, per, tag, cnt, lig, lbound, bi, nb, flags, tmp):
    """The cache slot (sx, sz) holding wall tile (ix, iz), making the tile there if it is not: Poisson count and
    uniform positions from the tile's own hash stream, or the lattice points; bound flags re-marked from the bond
    list (rows 0..nb-1 of ``bi``: receptor, tile x, tile z, ligand index). ``flags[0]`` is set to 1 if a Poisson
    tile had more ligands than the cache holds (the run is then invalid).
    """
    ns = tag.shape[0]
    sx = ix % ns
    sz = iz % ns
    if tag[sx, sz, 0] == ix and tag[sx, sz, 1] == iz:
        return sx, sz
    cap = lig.shape[2]
    tag[sx, sz, 0] = ix
    tag[sx, sz, 1] = iz
    if placement == 1:  # lattice
        spacing = side / per
        n = 0
        for i in range(per):
            for k in range(per):
                lig[sx, sz, n, 0] = (ix * per + i + 0.5) * spacing
                lig[sx, sz, n, 1] = (iz * per + k + 0.5) * spacing
                n += 1
    else:
        tile_state(seed, ix, iz, tmp)
        n = rng_poisson(tmp, density * side * side)
        if n > cap:
            flags[0] = 1
            n = cap
        x0 = ix * side
        z0 = iz * side
        for j in range(n):
            lig[sx, sz, j, 0] = x0 + side * rng_uniform(tmp)
            lig[sx, sz, j, 1] = z0 + side * rng_uniform(tmp)
    cnt[sx, sz] = n
    for j in range(n):
        lbound[sx, sz, j] = 0
    for s in range(nb):
        if bi[s, 1] == ix and bi[s, 2] == iz and bi[s, 3] >= 0:
            lbound[sx, sz, bi[s, 3]] = 1
    return sx, sz


@jit
def candidate_window(theta, y, reach, rho_max, phi, out):
    """Indices (into the phi-sorted arrays) of the sites whose angle from the lowest point is within
    arccos((y - reach) / rho_max): written to ``out``, returns their number."""
    n = phi.shape[0]
    if n == 0:
        return 0
    c = (y - reach) / rho_max if rho_max > 0.0 else -1.0
    if rho_max <= 0.0:  # every site at the centre: all are candidates
        for i in range(n):
            out[i] = i
        return n
    if c <= -1.0:
        half = math.pi
    elif c >= 1.0:
        return 0
    else:
        half = math.acos(c)
    if half >= math.pi:
        for i in range(n):
            out[i] = i
        return n
    two_pi = 2.0 * math.pi
    lo = (theta - half) % two_pi
    hi = (theta + half) % two_pi
    m = 0
    if lo <= hi:
        i = np.searchsorted(phi, lo)
        while i < n and phi[i] <= hi:
            out[m] = i
            m += 1
            i += 1
    else:
        i = np.searchsorted(phi, lo)
        while i < n:
            out[m] = i
            m += 1
            i += 1
        i = 0
        while i < n and phi[i] <= hi:
            out[m] = i
            m += 1
            i += 1
    return m


@jit
def site_position(x, y, th, rho, phi, z):
    """(p_x, p_y, p_z, rel_x, rel_y) of a site (geometry module docstring)."""
    ang = phi - th
    rx = rho * math.sin(ang)
    ry = -rho * math.cos(ang)
    return x + rx, y + ry, z, rx, ry
