"""Flow chambers: the wall shear rate S from a pump's volumetric flow rate Q and the channel's shape.

Users of a flow chamber know Q and the channel, not S. Two shapes, each a frozen dataclass (SI inside):

- :class:`ParallelPlate`, a rectangular duct of height h (the short side, between the plates) and width w: fully
  developed laminar (Poiseuille) flow has the series solution of Cornish (1928), Proc. R. Soc. A 120, 691 (also
  Shah & London 1978, *Laminar Flow Forced Convection in Ducts*, and White, *Viscous Fluid Flow*) [lit; the
  series is re-derived here from the Poisson problem and checked by tests/test_channel.py against Shah & London's
  f Re values and an independent finite-difference solution]. With G = -dp/dx and odd n,

      u(y, z) = G/(2 eta) y (h - y) - 4 G h^2/(eta pi^3) sum 1/n^3 cosh(n pi z/h)/cosh(n pi w/(2h)) sin(n pi y/h)
      Q = G h^3 w/(12 eta) [1 - (192 h/(pi^5 w)) sum tanh(n pi w/(2h))/n^5]
      S = du/dy (y = 0, z = 0) = G h/(2 eta) [1 - (8/pi^2) sum sech(n pi w/(2h))/n^2]

  so S = 6 Q/(w h^2) * [1 - (8/pi^2) sum sech/n^2] / [1 - (192 h/(pi^5 w)) sum tanh/n^5] on the mid-line of the
  wide wall (:func:`plate_wall_shear_rate`); for w >> h this is the textbook 6 Q/(w h^2) (1 + 0.630 h/w + ...).
  The cell is assumed near the mid-line, away from the side walls.
- :class:`Capillary`, a circular tube of radius R: Hagen-Poiseuille, S = 4 Q/(pi R^3)
  (:func:`capillary_wall_shear_rate`).

The model's flow is linear shear near a flat wall (physics.md §1). Near the wall of either channel the velocity is
u = S y (1 - y/H) with H = h (plate) or H = 2R (capillary: u = S y (1 - y/(2R))), so the relative departure from
linear shear at height y is y/H. :func:`check_fits` refuses a cell and tether whose top (start distance R0 + r)
reaches above :data:`~tetherflow.constants.CHANNEL_FIT_FRACTION` of H; :func:`channel_reynolds` is the channel's
Reynolds number rho U D_h / eta (D_h the hydraulic diameter), warned about above
:data:`~tetherflow.constants.CHANNEL_REYNOLDS_LAMINAR`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from . import constants as C
from .units import as_si, friendly_keywords
from .validation import ParameterError, check_real

__all__ = ["CHANNEL_SHAPES", "Capillary", "Channel", "ParallelPlate", "capillary_wall_shear_rate",
           "channel_from_dict", "channel_reynolds", "check_fits", "plate_flow_factor", "plate_wall_shear_rate"]

#: Odd terms n = 1, 3, ... kept in the duct series (sech(n pi w/2h) < 1e-16 beyond n ~ 25 h/w; the tanh/n^5 tail
#: of 200 terms is < 1e-11).
_N_TERMS = 400


def _odd(n_terms: int = _N_TERMS) -> np.ndarray:
    return 2.0 * np.arange(n_terms) + 1.0


def plate_flow_factor(height_m: float, width_m: float) -> float:
    """Q / (G h^3 w/(12 eta)) of a rectangular duct: 1 - (192 h/(pi^5 w)) sum_{n odd} tanh(n pi w/(2h))/n^5
    (Cornish 1928; Shah & London 1978). Tends to 1 for w >> h; 0.421731 for a square duct."""
    n = _odd()
    return float(1.0 - 192.0 * height_m / (math.pi**5 * width_m) * np.sum(np.tanh(n * math.pi * width_m /
                                                                                  (2.0 * height_m)) / n**5))


def _shear_factor(height_m: float, width_m: float) -> float:
    """S / (G h/(2 eta)) on the mid-line of the wide wall: 1 - (8/pi^2) sum_{n odd} sech(n pi w/(2h))/n^2."""
    n = _odd()
    arg = n * math.pi * width_m / (2.0 * height_m)
    sech = np.where(arg < 700.0, 1.0 / np.cosh(np.minimum(arg, 700.0)), 0.0)
    return float(1.0 - 8.0 / math.pi**2 * np.sum(sech / n**2))


def plate_wall_shear_rate(flow_rate_m3_s: float, height_m: float, width_m: float) -> float:
    """Wall shear rate (1/s) on the mid-line of the wide wall of a rectangular duct at flow rate Q (m^3/s).

    6 Q/(w h^2) times the finite-width correction of the duct series (Cornish 1928; Shah & London 1978; see the
    module doc); h is the plates' separation and w the width, w >= h.
    """
    return 6.0 * flow_rate_m3_s / (width_m * height_m**2) * _shear_factor(height_m, width_m) / plate_flow_factor(
        height_m, width_m)


def capillary_wall_shear_rate(flow_rate_m3_s: float, radius_m: float) -> float:
    """Wall shear rate (1/s) of Hagen-Poiseuille flow in a tube of radius R (m): 4 Q/(pi R^3)."""
    return 4.0 * flow_rate_m3_s / (math.pi * radius_m**3)


@dataclass(frozen=True)
class Channel:
    """Base class of a flow chamber's cross-section."""

    shape: ClassVar[str] = "channel"

    def wall_shear_rate_1_s(self, flow_rate_m3_s: float) -> float:
        raise NotImplementedError

    @property
    def area_m2(self) -> float:
        raise NotImplementedError

    @property
    def hydraulic_diameter_m(self) -> float:
        raise NotImplementedError

    @property
    def depth_m(self) -> float:
        """H of u = S y (1 - y/H) near the wall: the plates' separation, or the tube's diameter."""
        raise NotImplementedError

    def to_dict(self) -> dict:
        return {"shape": self.shape, **{k: getattr(self, k) for k in self.__dataclass_fields__}}


@friendly_keywords({"height": ("height_m", "length"), "width": ("width_m", "length")}, "flow.channel.")
@dataclass(frozen=True)
class ParallelPlate(Channel):
    """A parallel-plate flow chamber: a rectangular duct of height ``height_m`` (between the plates) and width
    ``width_m`` (m), width >= height; the cell sits on the mid-line of a wide wall (module doc)."""

    height_m: float
    width_m: float

    shape: ClassVar[str] = "parallel_plate"

    def __post_init__(self):
        lo, hi = C.CHANNEL_SIZE_RANGE_M
        for name in ("height_m", "width_m"):
            v = check_real(f"flow.channel.{name}", as_si(f"flow.channel.{name}", getattr(self, name), "length"),
                           ge=lo, le=hi, unit="m")
            object.__setattr__(self, name, v)
        if self.width_m < self.height_m:
            raise ParameterError(f"flow.channel.width_m = {self.width_m:g} m is out of range: must be >= "
                                 f"flow.channel.height_m = {self.height_m:g} m (the height is the plates' gap)")

    def wall_shear_rate_1_s(self, flow_rate_m3_s: float) -> float:
        return plate_wall_shear_rate(flow_rate_m3_s, self.height_m, self.width_m)

    @property
    def area_m2(self) -> float:
        return self.height_m * self.width_m

    @property
    def hydraulic_diameter_m(self) -> float:
        return 2.0 * self.height_m * self.width_m / (self.height_m + self.width_m)

    @property
    def depth_m(self) -> float:
        return self.height_m


@friendly_keywords({"radius": ("radius_m", "length")}, "flow.channel.")
@dataclass(frozen=True)
class Capillary(Channel):
    """A circular capillary (tube) of radius ``radius_m`` (m): Hagen-Poiseuille flow."""

    radius_m: float

    shape: ClassVar[str] = "capillary"

    def __post_init__(self):
        lo, hi = C.CHANNEL_SIZE_RANGE_M
        object.__setattr__(self, "radius_m", check_real(
            "flow.channel.radius_m", as_si("flow.channel.radius_m", self.radius_m, "length"), ge=lo / 2,
            le=hi / 2, unit="m"))

    def wall_shear_rate_1_s(self, flow_rate_m3_s: float) -> float:
        return capillary_wall_shear_rate(flow_rate_m3_s, self.radius_m)

    @property
    def area_m2(self) -> float:
        return math.pi * self.radius_m**2

    @property
    def hydraulic_diameter_m(self) -> float:
        return 2.0 * self.radius_m

    @property
    def depth_m(self) -> float:
        return 2.0 * self.radius_m


#: The channel shapes, by their name in scenario files and records.
CHANNEL_SHAPES = {cls.shape: cls for cls in (ParallelPlate, Capillary)}


def channel_from_dict(d: dict) -> Channel:
    """Inverse of :meth:`Channel.to_dict`."""
    d = dict(d)
    shape = d.pop("shape", None)
    if shape not in CHANNEL_SHAPES:
        raise ParameterError(f"flow.channel.shape = {shape!r} is not one of: {', '.join(CHANNEL_SHAPES)}")
    return CHANNEL_SHAPES[shape](**d)


def channel_reynolds(channel: Channel, flow_rate_m3_s: float, density_kg_m3: float, viscosity_pa_s: float) -> float:
    """The channel's Reynolds number rho U D_h / eta, U = Q / area the mean speed, D_h the hydraulic diameter
    (4 area / perimeter: 2 w h/(w + h) for the duct, 2 R for the tube)."""
    speed = flow_rate_m3_s / channel.area_m2
    return density_kg_m3 * speed * channel.hydraulic_diameter_m / viscosity_pa_s


def check_fits(channel: Channel, top_m: float, what: str) -> None:
    """Refuse a cell and tether whose top ``top_m`` (m above the wall) is more than
    :data:`~tetherflow.constants.CHANNEL_FIT_FRACTION` of the channel's depth H: there the flow departs from
    linear shear by more than that fraction (u = S y (1 - y/H), module doc). ``what`` names the inputs."""
    limit = C.CHANNEL_FIT_FRACTION * channel.depth_m
    if not top_m <= limit:
        depth = "height" if channel.shape == "parallel_plate" else "diameter"
        raise ParameterError(
            f"{what} = {top_m:g} m does not fit well inside the channel: it must be <= {C.CHANNEL_FIT_FRACTION:g} "
            f"x the channel's {depth} ({channel.depth_m:g} m), i.e. <= {limit:g} m, for the near-wall linear shear "
            "of the model to hold")
