"""Host model of the planar actuator controller (thesis ch. 2, 7.2-7.5).

``geometry`` (every dimension a parameter) -> ``field`` (magpylib on a grid)
-> ``coupling`` (K, 6 x n, from filament bundles) -> ``allocation``
(pseudo-inverse, min-max LP) and ``tables`` (look-up-table commutation) ->
``dynamics`` (6-DOF closed loop); ``thermal`` and ``emf`` for coil limits;
``reference`` (an independent continuous-winding ``K``) to check it all.
"""

from .geometry import (BARE_PLATFORM, LEVITATED_PLATFORM, CoilArray, Filaments, Geometry,
                       MagnetArray, Platform, prototype)
from .field import FieldGrid, GridSpec
from .coupling import CouplingModel, condition_number, rotation, rotation_matrix
from .allocation import LITZ, SOLID, CoilElectrical, min_max, pseudo_inverse
from .tables import LookupTables, TableSpec, build_tables
from .thermal import ThermalNetwork
from .emf import back_emf
from .reference import REFERENCE_FILAMENTS, ReferenceField, reference_model
from .dynamics import Simulation, step_metrics

__all__ = [
    "BARE_PLATFORM", "LEVITATED_PLATFORM", "CoilArray", "Filaments", "Geometry", "MagnetArray",
    "Platform", "prototype", "FieldGrid", "GridSpec", "CouplingModel", "condition_number",
    "rotation", "rotation_matrix", "LITZ", "SOLID", "CoilElectrical", "min_max",
    "pseudo_inverse", "LookupTables", "TableSpec", "build_tables", "ThermalNetwork",
    "back_emf", "REFERENCE_FILAMENTS", "ReferenceField", "reference_model", "Simulation",
    "step_metrics",
]
