"""Skate-force estimation for the point-mass model of Zhu et al..

One concept per module: skate geometry (:mod:`.blade`), force curves per
stroke (:mod:`.curves`), air drag (:mod:`.drag`), the exact bounded
least-squares solve (:mod:`.boxlsq`), the point-mass kinetics
(:mod:`.kinetics`) and the genetic algorithm (:mod:`.ga`). The model that
puts them together is :mod:`skatesim.models.point_mass_grf`.
"""

from .blade import FORCE_COLUMNS, blade_matrix, skate_axes
from .boxlsq import BoxLSQ, box_lsq
from .drag import QuadraticDrag
from .ga import GASettings, minimize

__all__ = ["FORCE_COLUMNS", "blade_matrix", "skate_axes", "BoxLSQ", "box_lsq", "QuadraticDrag",
           "GASettings", "minimize"]
