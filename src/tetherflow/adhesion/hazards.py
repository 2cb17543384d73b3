"""The formation hazards of the many-bond loop: the formation rate of a free receptor site (its ligands within
reach, and the one drawn for a new bond), the pieces its path in a step is cut into, and the formation hazard
integrated in closed form along that path. The bonds' exit hazards are :mod:`tetherflow.bonds.kernels`' (through
:mod:`tetherflow.adhesion.kinetics`).

Kinetics over the accepted path: every bond's exact hazard for its force linear over the step, every free
near-wall receptor's formation hazard integrated along its path (:func:`site_hazard`), each against its own Exp(1)
threshold. A crossing inside the step cuts the step at the crossing time (located exactly for bonds, by bisection
on the partial integral for formation) and the step is redone to there, so each event happens at its own time with
the mechanics up to it; then the event fires in :func:`tetherflow.adhesion.loop.run_chunk` (a rupture, a switch of
state, a formation to a ligand drawn with probability proportional to its rate, :func:`receptor_rate`).
"""

from __future__ import annotations

import math

from .._jit import jit
from .geometry import ensure_tile, floor_div, site_position
from .kinetics import formation_segment, log_formation_factor
from .layout import (
    I_LIGANDS,
    I_LINKER,
    I_PER,
    P_DENS,
    P_FTOL,
    P_KBT,
    P_KON,
    P_LK,
    P_LL,
    P_LMIN,
    P_LOGKOFF0,
    P_REACH,
    P_TSIDE,
    P_WIN,
)


@jit
def receptor_rate(i, x, y, th, P, I, rho, phi, rz, ulogk0, ua, ub, seed, tag, cnt, lig, lbound, bi, nb, tflags,
                  tmp, pick, u_pick):
    """Formation rate (1/s) of free site i at configuration (x, y, theta): the sum of k_on(l) over the free ligands
    within reach (continuum: the wall point straight below). With ``pick`` also returns the ligand drawn with
    probability proportional to its rate (u_pick uniform): (rate, tile x, tile z, index, ligand x, ligand z)."""
    px, py, pz, rx, ry = site_position(x, y, th, rho[i], phi[i], rz[i])
    reach = P[P_REACH]
    lmin = P[P_LMIN]
    if py > reach or py <= 0.0:
        return 0.0, 0, 0, -1, 0.0, 0.0
    kon = P[P_KON]
    kind = I[I_LINKER]
    k = P[P_LK]
    rest = P[P_LL]
    kbt = P[P_KBT]
    lk0 = P[P_LOGKOFF0]
    nrm = math.sqrt(rx * rx + ry * ry + pz * pz)
    if I[I_LIGANDS] == 2:  # continuum
        if nrm > 0.0 and ry > 0.0:
            return 0.0, 0, 0, -1, 0.0, 0.0
        r = kon * math.exp(log_formation_factor(py, kind, k, rest, lmin, kbt, ulogk0, ua, ub, lk0))
        return r, -(1 << 62), -(1 << 62), -1, px, pz
    lat = math.sqrt(max(reach * reach - py * py, 0.0))
    side = P[P_TSIDE]
    ix0 = floor_div(px - lat, side)
    ix1 = floor_div(px + lat, side)
    iz0 = floor_div(pz - lat, side)
    iz1 = floor_div(pz + lat, side)
    total = 0.0
    for ix in range(ix0, ix1 + 1):
        for iz in range(iz0, iz1 + 1):
            sx, sz = ensure_tile(ix, iz, seed, P[P_DENS], side, I[I_LIGANDS], I[I_PER], tag, cnt, lig, lbound, bi,
                                 nb, tflags, tmp)
            for j in range(cnt[sx, sz]):
                if lbound[sx, sz, j] != 0:
                    continue
                dx = px - lig[sx, sz, j, 0]
                dz = pz - lig[sx, sz, j, 1]
                ell = math.sqrt(dx * dx + py * py + dz * dz)
                if ell > reach or ell < lmin:
                    continue
                if nrm > 0.0 and -dx * rx - py * ry - dz * pz < 0.0:
                    continue  # the ligand must lie outside the cell, seen from the site: (g - p) . rel >= 0
                total += kon * math.exp(log_formation_factor(ell, kind, k, rest, lmin, kbt, ulogk0, ua, ub, lk0))
    if not pick or total <= 0.0:
        return total, 0, 0, -1, 0.0, 0.0
    target = u_pick * total
    acc = 0.0
    for ix in range(ix0, ix1 + 1):
        for iz in range(iz0, iz1 + 1):
            sx, sz = ensure_tile(ix, iz, seed, P[P_DENS], side, I[I_LIGANDS], I[I_PER], tag, cnt, lig, lbound, bi,
                                 nb, tflags, tmp)
            for j in range(cnt[sx, sz]):
                if lbound[sx, sz, j] != 0:
                    continue
                dx = px - lig[sx, sz, j, 0]
                dz = pz - lig[sx, sz, j, 1]
                ell = math.sqrt(dx * dx + py * py + dz * dz)
                if ell > reach or ell < lmin:
                    continue
                if nrm > 0.0 and -dx * rx - py * ry - dz * pz < 0.0:
                    continue
                acc += kon * math.exp(log_formation_factor(ell, kind, k, rest, lmin, kbt, ulogk0, ua, ub, lk0))
                if acc >= target:
                    return total, ix, iz, j, lig[sx, sz, j, 0], lig[sx, sz, j, 1]
    return total, 0, 0, -1, 0.0, 0.0


@jit
def site_subdivisions(i, x0, y0, t0, dx, dy, dth, P, I, rho, phi):
    """Pieces of a step over which the base-ligand distance of free site i, along its path in the step (the
    configuration linear in time from (x0, y0, t0) to (x0 + dx, y0 + dy, t0 + dth): the site moves on an arc), is
    within P_FTOL window widths of its linear interpolation between the pieces' ends: the interpolation error of a
    function f over a piece of length ds is at most max|f''| ds^2 / 8, and in the step's time fraction s,
    |l''| <= rho dth^2 for the height above the wall (the continuum's distance) and |l''| <= |p'|^2 / l + |p''| for the
    distance to a ligand (|p''| <= rho dth^2, |p'| at most its larger end value plus rho dth^2; l >= the window's
    lower end). At least 1."""
    r = rho[i]
    a0 = phi[i] - t0
    a1 = a0 - dth
    acc = r * dth * dth
    if I[I_LIGANDS] == 2:
        bound = acc
    else:
        vx0 = dx - r * math.cos(a0) * dth
        vy0 = dy - r * math.sin(a0) * dth
        vx1 = dx - r * math.cos(a1) * dth
        vy1 = dy - r * math.sin(a1) * dth
        v = math.sqrt(max(vx0 * vx0 + vy0 * vy0, vx1 * vx1 + vy1 * vy1)) + acc
        lref = max(P[P_LMIN], 0.5 * P[P_LL], P[P_WIN])
        bound = v * v / lref + acc
    tol = 8.0 * P[P_FTOL] * P[P_WIN]
    n = math.ceil(math.sqrt(bound / tol)) if bound > 0.0 else 1
    return max(int(min(n, 1e9)), 1)


@jit
def site_hazard(i, x0, y0, t0, dx, dy, dth, u, nsub, P, I, rho, phi, rz, ulogk0, ua, ub, seed, tag, cnt, lig,
                lbound, bi, nb, tflags, tmp, nodes):
    """Integrated formation hazard / k_on0 of free site i over the fraction [0, u] of a step, in units of the step
    (multiply by h k_on0): the path of the step (:func:`site_subdivisions`) cut into nsub equal pieces, the
    base-ligand distance of every free ligand linear over each piece, and over each piece the exact integral of the
    rate (:func:`~tetherflow.adhesion.kinetics.formation_segment`: erf differences). The line over a piece is its
    chord shifted by 2/3 of the distance's departure from the chord at the piece's middle (the mean departure of a
    parabola through the three points), which removes the first-order error of the chord in the hazard. The rate's
    cut-offs of :func:`receptor_rate` (the site's half of the cell facing the wall, the ligand outside the cell seen
    from the site) are taken at each piece's middle. ``nodes`` is a work array of at least nsub + 2 rows."""
    reach = P[P_REACH]
    lmin = P[P_LMIN]
    kind = I[I_LINKER]
    k = P[P_LK]
    rest = P[P_LL]
    kbt = P[P_KBT]
    lk0 = P[P_LOGKOFF0]
    pz = rz[i]
    nsub = min(nsub, nodes.shape[0] - 2)
    nn = 0
    ymin = math.inf
    xlo = math.inf
    xhi = -math.inf
    for q in range(nsub + 1):
        sq = q / nsub
        last = sq >= u
        if last:
            sq = u
        px, py, _, rx, ry = site_position(x0 + sq * dx, y0 + sq * dy, t0 + sq * dth, rho[i], phi[i], pz)
        nodes[nn, 0] = sq
        nodes[nn, 1] = px
        nodes[nn, 2] = py
        nodes[nn, 3] = rx
        nodes[nn, 4] = ry
        if nn > 0:  # the middle of the piece that ends here
            sm = 0.5 * (nodes[nn - 1, 0] + sq)
            pxm, pym, _, _, _ = site_position(x0 + sm * dx, y0 + sm * dy, t0 + sm * dth, rho[i], phi[i], pz)
            nodes[nn - 1, 7] = pxm
            nodes[nn - 1, 8] = pym
            ymin = min(ymin, pym)
        nn += 1
        ymin = min(ymin, py)
        xlo = min(xlo, px)
        xhi = max(xhi, px)
        if last:
            break
    if ymin > reach + P[P_WIN] or nn < 2:
        return 0.0
    total = 0.0
    if I[I_LIGANDS] == 2:  # continuum: the wall point straight below
        for q in range(nn - 1):
            ds = nodes[q + 1, 0] - nodes[q, 0]
            if ds <= 0.0:
                continue
            rym = 0.5 * (nodes[q, 4] + nodes[q + 1, 4])
            if rym > 0.0:
                continue
            ya = nodes[q, 2]
            yb = nodes[q + 1, 2]
            ym = nodes[q, 8]
            if min(ya, yb, ym) > reach or max(ya, yb) <= 0.0:
                continue
            cor = (ym - 0.5 * (ya + yb)) * (2.0 / 3.0)
            total += ds * formation_segment(ya - rest + cor, yb - rest + cor, kind, k, rest, lmin, kbt, ulogk0, ua,
                                            ub, lk0)
        return total
    nrm = math.sqrt(nodes[0, 3] ** 2 + nodes[0, 4] ** 2 + pz * pz)
    lat = math.sqrt(max(reach * reach - max(ymin - P[P_WIN], 0.0) ** 2, 0.0)) if ymin < reach else P[P_WIN]
    side = P[P_TSIDE]
    ix0 = floor_div(xlo - lat, side)
    ix1 = floor_div(xhi + lat, side)
    iz0 = floor_div(pz - lat, side)
    iz1 = floor_div(pz + lat, side)
    for ix in range(ix0, ix1 + 1):
        for iz in range(iz0, iz1 + 1):
            sx, sz = ensure_tile(ix, iz, seed, P[P_DENS], side, I[I_LIGANDS], I[I_PER], tag, cnt, lig, lbound, bi,
                                 nb, tflags, tmp)
            for j in range(cnt[sx, sz]):
                if lbound[sx, sz, j] != 0:
                    continue
                gx = lig[sx, sz, j, 0]
                dz = pz - lig[sx, sz, j, 1]
                if abs(dz) > reach:
                    continue
                lmn = math.inf
                lmx = 0.0
                for q in range(nn):
                    ddx = nodes[q, 1] - gx
                    ell = math.sqrt(ddx * ddx + nodes[q, 2] ** 2 + dz * dz)
                    nodes[q, 5] = ell
                    nodes[q, 6] = -ddx * nodes[q, 3] - nodes[q, 2] * nodes[q, 4] - dz * pz
                    lmn = min(lmn, ell)
                    lmx = max(lmx, ell)
                    if q < nn - 1:
                        ddm = nodes[q, 7] - gx
                        ellm = math.sqrt(ddm * ddm + nodes[q, 8] ** 2 + dz * dz)
                        nodes[q, 9] = ellm
                        lmn = min(lmn, ellm)
                if lmn > reach or lmx < lmin:
                    continue
                for q in range(nn - 1):
                    ds = nodes[q + 1, 0] - nodes[q, 0]
                    if ds <= 0.0:
                        continue
                    la = nodes[q, 5]
                    lb = nodes[q + 1, 5]
                    lm = nodes[q, 9]
                    if min(la, lb, lm) > reach or max(la, lb) < lmin:
                        continue
                    if nrm > 0.0 and nodes[q, 6] + nodes[q + 1, 6] < 0.0:
                        continue  # the ligand must lie outside the cell, seen from the site
                    cor = (lm - 0.5 * (la + lb)) * (2.0 / 3.0)
                    total += ds * formation_segment(la - rest + cor, lb - rest + cor, kind, k, rest, lmin, kbt,
                                                    ulogk0, ua, ub, lk0)
    return total
