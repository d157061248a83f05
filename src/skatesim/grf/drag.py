"""Air-drag laws for the point-mass model (Zhu et al., eq. 9).

Eq. 9 cites van Ingen Schenau's (1982) regression of the drag on trunk and
knee angle, body mass, height and altitude, but prints no formula, and the
regression's coefficients are not available to this project (see
``shared/reference/README.md``). The law is therefore pluggable: any
callable mapping the skater's velocity (…, N, 3) to the drag force on the
skater (…, N, 3), in N. The default is :class:`QuadraticDrag`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

__all__ = ["QuadraticDrag"]


@dataclass(frozen=True)
class QuadraticDrag:
    """``F = −k |v_x| v_x e_x``: quadratic drag on the forward speed only.

    Zhu et al.'s assumption 3 neglects the air in the lateral and vertical
    directions; still air is assumed (no wind).

    Parameters
    ----------
    k : float
        Drag factor ``0.5 rho C_d A`` (N s²/m²). The default 0.160 is rider 1
        of Schwab et al. Table 1 (the Table's range is 0.112–0.299).
    """

    k: float = 0.160
    #: The force is along x and depends on v_x only (lets the integrator iterate on v_x alone).
    forward_only: ClassVar[bool] = True

    def __call__(self, v):
        v = np.asarray(v, float)
        out = np.zeros_like(v)
        out[..., 0] = self.forward(v[..., 0])
        return out

    def forward(self, vx):
        """Forward drag force (N) for forward speeds ``vx`` (m/s), any shape."""
        return -self.k * np.abs(vx) * vx

    def describe(self) -> str:
        return f"quadratic drag on the forward speed, F = -k |v_x| v_x, k = {self.k:g} N s^2/m^2"
