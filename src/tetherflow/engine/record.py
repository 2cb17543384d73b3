"""One sample of a trajectory's output table (series in tetherflow._codes.COLUMNS), and the copy out of it."""

from __future__ import annotations

import math

from .._codes import (
    C_AX,
    C_AY,
    C_BY,
    C_DX,
    C_DY,
    C_EXT,
    C_H,
    C_HX,
    C_HY,
    C_IX,
    C_IY,
    C_LY,
    C_RE,
    C_SURV,
    C_T,
    C_TEN,
    C_VX,
    C_VY,
    C_X,
    C_Y,
)
from .._jit import jit


@jit
def record(out, i, t, x, y, vx, vy, drag_x, drag_y, f_lift, f_buoy, basset_x, basset_y, ax, ay, m_eff, m_add,
           tension, r, s, rho, eta, ext, surv):
    """Write sample ``i``, the column ``out[:, i]`` of the column-major (N_COLS, rows) ``out``: time, position,
    velocity, the force components (added mass -m_A a, inertia m_eff a), the tension, h = y/r, the particle
    Reynolds number rho |w| 2r / eta (w the slip at the centre), the extension and the bond's survival."""
    out[C_T, i] = t
    out[C_X, i] = x
    out[C_Y, i] = y
    out[C_VX, i] = vx
    out[C_VY, i] = vy
    out[C_DX, i] = drag_x
    out[C_DY, i] = drag_y
    out[C_LY, i] = f_lift
    out[C_BY, i] = f_buoy
    out[C_HX, i] = basset_x
    out[C_HY, i] = basset_y
    out[C_AX, i] = -m_add * ax
    out[C_AY, i] = -m_add * ay
    out[C_IX, i] = m_eff * ax
    out[C_IY, i] = m_eff * ay
    out[C_TEN, i] = tension
    out[C_H, i] = y / r
    wx = s * y - vx
    out[C_RE, i] = rho * math.sqrt(wx * wx + vy * vy) * 2.0 * r / eta
    out[C_EXT, i] = ext
    out[C_SURV, i] = surv


@jit
def copy_rows_finite(src, dst, n):
    """Copy the first ``dst.shape[1]`` samples of every series (row) of ``src`` into ``dst``; True when those of
    the first ``n`` series are all finite (one pass over the memory)."""
    acc = 0.0
    for c in range(src.shape[0]):
        if c < n:
            for i in range(dst.shape[1]):
                v = src[c, i]
                dst[c, i] = v
                acc += v * 0.0
        else:
            for i in range(dst.shape[1]):
                dst[c, i] = src[c, i]
    return acc == 0.0
