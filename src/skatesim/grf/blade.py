"""Skate geometry of Zhu et al. (eqs. 6–8), rebuilt in the project frame.

The extracted text of eq. 7 is garbled (signs and layout, see DESIGN.md), so
the matrix is built here from the geometry of Fig. 13 instead of retyped:

* heading ``psi`` (project steer convention: blade direction in the
  horizontal plane from +x, counter-clockwise positive) gives the blade's
  forward unit vector ``e_f = (cos psi, sin psi, 0)``;
* the skate's *medial* horizontal unit ``e_m`` is ``e_f`` turned by −90°
  for the left skate and +90° for the right one (toward the midline);
* lean ``alpha`` (positive medial, 0 upright) tilts the skate's local up
  axis toward ``e_m``: ``e_n = cos(alpha) e_z + sin(alpha) e_m``;
* the local lateral axis, perpendicular to the blade plane, points medially:
  ``e_l = cos(alpha) e_m − sin(alpha) e_z``.

``F_N`` acts along ``e_n`` and ``F_L`` along ``e_l``, both as forces *on
the skater*. This is the reading of Fig. 13 ("F_N positive in the vertical
direction, F_L positive when the lean angle is positive": the lateral force
points to the side the skate leans to) that makes Table 4's mostly positive
lateral push-off force push the body away from the skate. Ice friction
(eq. 8) is ``−mu F_N e_f`` for a skate gliding forward.
"""

from __future__ import annotations

import numpy as np

__all__ = ["SIDES", "FORCE_COLUMNS", "skate_axes", "blade_matrix"]

SIDES = ("l", "r")
#: Order of the four force components (eq. 6): normal and lateral, left then right.
FORCE_COLUMNS = ("skate_l_normal", "skate_l_lateral", "skate_r_normal", "skate_r_lateral")


def skate_axes(steer, lean, side: str):
    """Unit vectors of one skate in the project frame.

    Parameters
    ----------
    steer, lean : array_like, shape (N,)
        Blade heading ``psi`` (rad, from +x, counter-clockwise) and lean
        ``alpha`` (rad, positive toward the midline).
    side : {"l", "r"}

    Returns
    -------
    e_f, e_n, e_l : ndarray, shape (N, 3)
        Blade forward, skate-normal (local up) and skate-lateral (medial)
        unit vectors.
    """
    if side not in SIDES:
        raise ValueError(f"side must be 'l' or 'r', got {side!r}")
    psi = np.asarray(steer, float)
    a = np.asarray(lean, float)
    c, s = np.cos(psi), np.sin(psi)
    zero = np.zeros_like(psi)
    sign = 1.0 if side == "l" else -1.0
    e_f = np.stack([c, s, zero], axis=-1)
    e_m = sign * np.stack([s, -c, zero], axis=-1)
    e_z = np.stack([zero, zero, np.ones_like(psi)], axis=-1)
    ca, sa = np.cos(a)[..., None], np.sin(a)[..., None]
    return e_f, ca * e_z + sa * e_m, ca * e_m - sa * e_z


def blade_matrix(steer_l, lean_l, steer_r, lean_r, mu: float) -> np.ndarray:
    """``A = T_blade − T_ice`` of eq. 13: ice force on the skater per unit force component.

    Parameters
    ----------
    steer_l, lean_l, steer_r, lean_r : array_like, shape (N,)
        Blade headings and leans (rad, project conventions).
    mu : float
        Ice friction coefficient (-).

    Returns
    -------
    ndarray, shape (N, 3, 4)
        Columns in :data:`FORCE_COLUMNS` order; ``A @ F`` is the total ice
        force on the skater (N, project frame) for forces ``F`` (N).
    """
    cols = []
    for steer, lean, side in ((steer_l, lean_l, "l"), (steer_r, lean_r, "r")):
        e_f, e_n, e_l = skate_axes(steer, lean, side)
        cols += [e_n - mu * e_f, e_l]
    return np.stack(cols, axis=-1)
