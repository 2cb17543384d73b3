"""No tether: a free sphere, in Cartesian coordinates (e.g. settling from rest in still fluid, the closed form of
physics.md §7 that checks drag, added mass and the Basset force together). ``length_m`` sets the start height
(R0 above the anchor point, as for a tether); nothing holds the cell."""

from __future__ import annotations

from dataclasses import dataclass

from .._codes import G_A, G_B, KIND_FREE
from .._jit import jit
from ._polar import bdf_advance
from .base import Tether, tether_keywords


@tether_keywords
@dataclass(frozen=True)
class Free(Tether):
    """No tether: the sphere moves freely from the start height R0 = L + r (or L) above the anchor point."""

    kind = "free"
    CODE = KIND_FREE
    DOC = "no tether: a free sphere (settling, flow past it), started at the height a tether would give"
    TAG = "setting"
    EXTENSION = "0"


@jit
def free_step(tp, rest, m_eff, h, a0, a1, a2, gn, gm, gs, sn, cs, vn, vm, tn, f0x, f0y, mxx, mxy, myy, gout):
    """One step of a free sphere: (m a0/h I - M) v' = -m (a1 v_n + a2 v_{n-1})/h + F0, positions by the BDF
    rule. g = (x, y). Returns (vx, vy, 0, ax, ay, ok, jump)."""
    a11 = m_eff * a0 / h - mxx
    a22 = m_eff * a0 / h - myy
    vy = (-m_eff * (a1 * vn[1] + a2 * vm[1]) / h + f0y) / a22
    vx = (-m_eff * (a1 * vn[0] + a2 * vm[0]) / h + f0x + mxy * vy) / a11
    gout[G_A] = bdf_advance(a0, a1, a2, h, gn[G_A], gm[G_A], vx)
    gout[G_B] = bdf_advance(a0, a1, a2, h, gn[G_B], gm[G_B], vy)
    ax = (a0 * vx + a1 * vn[0] + a2 * vm[0]) / h
    ay = (a0 * vy + a1 * vn[1] + a2 * vm[1]) / h
    return vx, vy, 0.0, ax, ay, True, 0.0
