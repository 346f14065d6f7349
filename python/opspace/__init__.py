"""opspace: rigid-body dynamics and operational-space control, with the macro/mini
analysis of O. Khatib's *Reduced Effective Inertia in Macro-/Mini-Manipulator Systems*.

>>> import opspace
>>> model = opspace.Model.from_urdf("robots/spatial_9dof.urdf")
>>> model.mass_matrix(model.mid_range()).shape
(9, 9)

Arrays in are any float array-likes (converted once to contiguous float64); arrays out
are new float64 NumPy arrays (copies). ``q``, ``v``, ``a``, ``tau`` follow
``model.joint_names`` (one coordinate per one-axis joint, a continuous joint's angle
included); with floating or planar joints ``q`` has ``model.nq`` entries and ``v``,
``a``, ``tau`` have ``model.nv`` (Pinocchio's layouts).
"""

from . import types
from ._native import (
    AssumptionError,
    Controller,
    DimensionError,
    Error,
    MacroMini,
    MacroMiniResult,
    Model,
    OperationalSpaceResult,
    PriorityController,
    SingularError,
    Testbed,
    UnknownNameError,
    UrdfError,
    scenario_dextrous_coordination,
    scenario_dynamic_consistency,
    scenario_effective_mass,
    scenario_prismatic_sweep,
    scenario_priority,
    scenario_mobile,
    stacked_macro_mini,
)

__all__ = [
    "AssumptionError",
    "Controller",
    "DimensionError",
    "Error",
    "MacroMini",
    "MacroMiniResult",
    "Model",
    "OperationalSpaceResult",
    "PriorityController",
    "SingularError",
    "Testbed",
    "UnknownNameError",
    "UrdfError",
    "scenario_dextrous_coordination",
    "scenario_dynamic_consistency",
    "scenario_effective_mass",
    "scenario_prismatic_sweep",
    "scenario_priority",
    "scenario_mobile",
    "stacked_macro_mini",
    "types",
]
__version__ = "0.1.0"

import collections.abc as _abc

# `Model.operational_space` returns a read-only mapping whose arrays are made on access.
_abc.Mapping.register(OperationalSpaceResult)
