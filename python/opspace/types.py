"""Types of the values the API takes and returns: the mode strings as ``Literal``s and the
result dictionaries as ``TypedDict``s (all arrays float64; shapes in the comments, ``n``
the model's DoF, ``m`` the task dimension, ``N`` the rows of a batch)."""

from __future__ import annotations

from typing import Any, Literal, Optional, TypedDict

import numpy as np
import numpy.typing as npt

F64 = npt.NDArray[np.float64]

#: The frame of a Jacobian: ``world_aligned`` (the basic Jacobian J_O, [v; ω] in world
#: axes at the point; ``local_world_aligned`` is the same), ``local`` (the point frame's
#: axes) or ``world`` (the spatial twist at the world origin).
Reference = Literal["world_aligned", "local_world_aligned", "local", "world"]
#: What a URDF ``<mimic>`` joint becomes: its own coordinate, locked at its offset, or an
#: error.
Mimic = Literal["independent", "lock", "refuse"]
#: The null-space projector of the controller: ``consistent`` (Nᵀ = I − Jᵀ J̄ᵀ) or
#: ``pseudoinverse`` (I − Jᵀ J⁺ᵀ, for comparison).
Projector = Literal["consistent", "pseudoinverse"]
#: What the loader does with an inertia that breaks the triangle inequality or has a
#: negative principal moment: accept it with a warning, or refuse the model.
InertiaPolicy = Literal["warn", "refuse"]
#: How Λ is formed near a singularity: ``("damped", δ)`` gives Λ = (Λ⁻¹ + δ²I)⁻¹
#: (δ² in units of Λ⁻¹: 1/kg on linear rows), ``("truncated", rel_tol)`` gives zero
#: inertia to the directions whose Λ⁻¹ eigenvalue is below rel_tol·max. ``None`` (the
#: default where it is accepted) raises SingularError instead.
Regularization = tuple[Literal["damped", "truncated"], float]
#: What a batch does with a singular row: raise a SingularError naming it, or fill the
#: row with NaN (and mark it, where the result has a ``singular`` column).
OnSingular = Literal["raise", "nan"]


class LinkInertia(TypedDict):
    """Mass properties of a link or body (``Model.link_inertias``, ``body_inertias``)."""

    mass: float  # kg
    com: F64  # (3,) centre of mass, m, in the link (or body) frame
    inertia: F64  # (3, 3) kg·m², about the centre of mass, link (or body) axes


class OperationalSpace(TypedDict):
    """``Model.operational_space`` (and, with a leading N axis, the batch)."""

    A: F64  # (n, n) joint-space kinetic energy matrix
    J: F64  # (m, n) task Jacobian rows of J_O
    Lambda: F64  # (m, m) Λ = (J A⁻¹ Jᵀ)⁻¹
    Jbar: F64  # (n, m) J̄ = A⁻¹ Jᵀ Λ
    NT: F64  # (n, n) Nᵀ = I − Jᵀ J̄ᵀ
    b: F64  # (n,) Coriolis and centrifugal torques
    g: F64  # (n,) gravity torques
    jdot_qdot: F64  # (m,) J̇ q̇
    mu: F64  # (m,) μ = J̄ᵀ b − Λ J̇ q̇
    p: F64  # (m,) p = J̄ᵀ g


class Diagnostics(TypedDict):
    """``Controller.diagnostics`` after a step."""

    position_error: float  # m
    orientation_error: float  # rad
    lambda_rcond: float  # reciprocal condition estimate of Λ⁻¹
    max_mid_range_distance: float  # of the monitored joints; 1 = at a limit
    mean_mid_range_distance: float


class RatioStatistics(TypedDict):
    """One direction k of ``MacroMini.sample_theorem1``."""

    k: int
    min: Optional[float]
    median: Optional[float]
    max: Optional[float]
    share_bound_tight: float  # share of samples within 1 % of Theorem 1's lower bound


class Theorem1Statistics(TypedDict):
    """``MacroMini.sample_theorem1``: Theorem 1 over random configurations."""

    samples: int
    analyzed: int
    singular: int
    min_ratio: Optional[float]
    max_ratio: Optional[float]
    min_margin: Optional[float]  # smallest ratio − lower bound (≥ 0)
    max_eq5_residual: Optional[float]
    ratio_stats: list[RatioStatistics]


class MacroMiniBatch(TypedDict, total=False):
    """``MacroMini.analyze_batch``: one row per configuration (``effective_masses`` only
    with ``directions``)."""

    ratios: F64  # (N, m) λᵢ(Λ_O) / λᵢ(Λ_m), Theorem 1
    lower_bounds: F64  # (N, m) Theorem 1's lower bounds of the ratios
    eig_o: F64  # (N, m) eigenvalues of Λ_O, largest first
    eig_m: F64  # (N, m) eigenvalues of Λ_m (world axes), largest first
    eq5_residual: F64  # (N,) relative residual of Eq. 5
    lambda_bar_c_norm: F64  # (N,) ‖Λ̄_C‖
    singular: npt.NDArray[np.bool_]  # (N,) True where the row was singular (on_singular="nan")
    effective_masses: F64  # (N, D, 4) whole moving, whole pushed, mini moving, mini pushed (kg)


class StackedMacroMini(TypedDict):
    """``stacked_macro_mini``: the macro/mini analysis of several stacked tasks
    (m = Σ mᵢ)."""

    lambda_o: F64  # (m, m) Λ_O of the whole system
    lambda_m: F64  # (m, m) Λ_m of the mini alone, in its base's axes
    lambda_m_world: F64  # (m, m) Λ_m in world axes
    omega: F64  # (m, m) the rotation Ω of the mini's base, block-diagonal
    lambda_bar_c: F64  # (m, m) Λ̄_C = Λ_O − Λ_m (world), Eq. 6–7
    eig_o: F64  # (m,) eigenvalues of Λ_O, largest first
    eig_m: F64  # (m,)
    ratios: F64  # (m,) Theorem 1
    lower_bounds: F64  # (m,)
    lambda_bar_c_norm: float
    eq5_residual: float
    a22_residual: float


class Scenario(TypedDict):
    """A testbed scenario's result: its typed summary as nested dicts (the fields of the
    CLI's ``*_summary.json``) and each run's time series (``t``, ``q``, ``qd``, ``tau``,
    ``ee_position``, ``ee_orientation`` as unit quaternions [w, x, y, z], ``ee_velocity``
    [v; ω], ``task_error``, ``mid_range``)."""

    name: str
    summary: dict[str, Any]
    runs: dict[str, dict[str, F64]]
