"""opspace: rigid-body dynamics and operational-space control, with the macro/mini
analysis of O. Khatib's *Reduced Effective Inertia in Macro-/Mini-Manipulator Systems*.

>>> import opspace
>>> model = opspace.Model.from_urdf("robots/spatial_9dof.urdf")
>>> model.mass_matrix(model.mid_range()).shape
(9, 9)

Arrays in are any float array-likes (converted once to contiguous float64); arrays out
are new float64 NumPy arrays (copies). ``q`` has ``model.nq`` entries
(``model.configuration_names``) and ``v``, ``a``, ``tau`` have ``model.nv``
(``model.velocity_names``), in Pinocchio's layouts: a continuous joint is
``(cos θ, sin θ)`` in ``q`` and one velocity, a floating joint 7 and 6, a planar one 4
and 3, a spherical one 4 (a quaternion ``qx, qy, qz, qw``) and 3. ``model.joints`` tells where each joint's coordinates are (``idx_q``, ``nq``,
``idx_v``, ``nv``), as Pinocchio's ``model.joints`` does; configurations, velocities and
torques pass between the two unchanged.
"""

from . import types
from ._native import (
    ArgumentTypeError,
    AssumptionError,
    Controller,
    DimensionError,
    Error,
    Joint,
    MacroMini,
    MacroMiniResult,
    Model,
    ModelWarning,
    OperationalSpaceResult,
    OptionError,
    PriorityController,
    ResultKeyError,
    InfeasibleError,
    SingularError,
    Testbed,
    UnknownNameError,
    UrdfError,
    WholeBodyController,
    contact_macro_mini,
    mjcf_visual_geoms,
    scenario_dextrous_coordination,
    scenario_dynamic_consistency,
    scenario_effective_mass,
    scenario_prismatic_sweep,
    scenario_limits,
    scenario_standing,
    solve_qp,
    scenario_priority,
    scenario_mobile,
    stacked_macro_mini,
    vector_kernels,
)

__all__ = [
    "ArgumentTypeError",
    "AssumptionError",
    "Controller",
    "DimensionError",
    "Error",
    "Joint",
    "MacroMini",
    "MacroMiniResult",
    "Model",
    "ModelWarning",
    "OperationalSpaceResult",
    "OptionError",
    "PriorityController",
    "ResultKeyError",
    "InfeasibleError",
    "SingularError",
    "Testbed",
    "UnknownNameError",
    "UrdfError",
    "WholeBodyController",
    "contact_macro_mini",
    "mjcf_visual_geoms",
    "scenario_dextrous_coordination",
    "scenario_dynamic_consistency",
    "scenario_effective_mass",
    "scenario_prismatic_sweep",
    "scenario_limits",
    "scenario_standing",
    "solve_qp",
    "scenario_priority",
    "scenario_mobile",
    "stacked_macro_mini",
    "types",
    "build_id",
    "vector_kernels",
]
__version__ = "0.1.0"


def build_id() -> str:
    """The first 16 hex digits of the SHA-256 of the compiled extension this process
    loaded: two installs with the same id run the same build. (Every build of a version
    has the same ``__version__``, so ``pip install`` of a new build over an old one of
    the same version keeps the old one unless told ``--force-reinstall``; this tells.)"""
    import hashlib

    from . import _native

    path = getattr(_native, "__file__", None)
    if path is None:  # pragma: no cover - an extension always has a file
        return "unknown"
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()[:16]


import collections.abc as _abc

# `Model.operational_space` and `MacroMini.analyze` return read-only mappings (the other
# results are `types.Result`s, dicts): every result is a `Mapping`.
_abc.Mapping.register(OperationalSpaceResult)
_abc.Mapping.register(MacroMiniResult)
