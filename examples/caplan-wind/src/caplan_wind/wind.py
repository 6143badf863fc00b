"""The ``wind`` neighbourhood: an obstacle spreads further downwind than upwind in one step.

Orientation (caplan's grid): x is the column, growing to the east; y is the row, growing to the
south, row 0 being the northern (top) edge. ``direction`` is the compass bearing the wind blows
*towards* - where it pushes a fire front - in degrees clockwise from north: 0 pushes north (-y),
90 east (+x), 180 south (+y), 270 west (-x). As a unit vector in (x, y): (sin d, -cos d).

Model: one step reaches every cell of the 3x3 ring around a burning cell (a front always creeps
one cell each way, as a plain Moore neighbourhood does), and further, an offset ``v`` is reached
when its length is at most ``1 + strength * max(0, cos a)``, ``a`` being the angle between ``v``
and the wind. So the reach is ``1 + strength`` cells straight downwind, falls off to 1 at right
angles to the wind and stays 1 upwind: the egg-shaped footprint of wind-driven fire fronts.
``strength = 0`` is the Moore neighbourhood of range 1.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
from caplan.plugin import NeighborhoodPlugin
from pydantic import BaseModel, ConfigDict, Field

__all__ = ["Wind", "WindParams", "wind_offsets"]

MAX_STRENGTH = 8.0
_SLACK = 1e-9  # so that offsets exactly on the boundary do not depend on rounding

IntArray = npt.NDArray[np.int64]


class WindParams(BaseModel):
    model_config = ConfigDict(
        extra="forbid",
        json_schema_extra={
            "examples": [
                {"direction": 90, "strength": 2},
                {"direction": 225, "strength": 0.5},
                {"direction": 0, "strength": 0},
            ]
        },
    )
    direction: float = Field(
        default=0.0,
        ge=0.0,
        lt=360.0,
        description="bearing the wind blows towards, degrees clockwise from north (90 = east)",
    )
    strength: float = Field(
        default=1.0,
        ge=0.0,
        le=MAX_STRENGTH,
        description="extra cells of reach straight downwind (0 = no wind)",
    )


def wind_offsets(direction: float, strength: float) -> IntArray:
    """The ``(n, 2)`` offsets ``(dx, dy)`` of one downwind-biased step, in a fixed order."""
    rad = math.radians(direction)
    wx, wy = math.sin(rad), -math.cos(rad)
    k = 1 + math.ceil(strength)
    dy, dx = np.mgrid[-k : k + 1, -k : k + 1]
    dx, dy = dx.ravel().astype(np.int64), dy.ravel().astype(np.int64)
    length = np.hypot(dx, dy)
    with np.errstate(invalid="ignore", divide="ignore"):
        along = np.where(length > 0, (dx * wx + dy * wy) / length, 0.0)
    reach = 1.0 + strength * np.maximum(along, 0.0)
    ring = np.maximum(np.abs(dx), np.abs(dy)) <= 1
    keep = (length > 0) & (ring | (length <= reach + _SLACK))
    return np.stack([dx[keep], dy[keep]], axis=1)


class Wind(NeighborhoodPlugin):
    name = "wind"
    description = "Spread biased downwind: reach 1 + strength towards `direction`, 1 elsewhere."
    Params = WindParams
    api_version = 1  # the caplan plugin API this was written against

    def offsets(self) -> IntArray:
        return wind_offsets(self.params.direction, self.params.strength)
