"""Types of the values the API takes and returns: the mode strings as ``Literal``s and the
results (all arrays float64; shapes in the comments, ``n`` the model's DoF, ``m`` the
task dimension, ``N`` the rows of a batch).

Every result reads both ways, by attribute and by key: ``r.ratios`` is ``r["ratios"]``.
The results here are ``Result`` classes — ``dict`` subclasses, so ``dict(r)``, ``**r``,
``r.keys()``, ``json.dumps`` and pickling work as on a plain dict; the native
``OperationalSpaceResult`` and ``MacroMiniResult`` are read-only mappings with the same
two kinds of access. A missing key raises :class:`opspace.ResultKeyError` (an
``opspace.Error`` and a ``KeyError``)."""

from __future__ import annotations

import warnings
from typing import Any, ClassVar, Dict, Literal, Mapping, Optional

import numpy as np
import numpy.typing as npt

from ._native import ResultKeyError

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
#: Where an MJCF file's ``<include>``s may be: inside its folder (after symlinks),
#: anywhere, or nowhere.
Includes = Literal["model_folder", "anywhere", "refuse"]
#: How Λ is formed near a singularity: ``("damped", δ)`` gives Λ = (Λ⁻¹ + δ²I)⁻¹
#: (δ² in units of Λ⁻¹: 1/kg on linear rows), ``("truncated", rel_tol)`` gives zero
#: inertia to the directions whose Λ⁻¹ eigenvalue is below rel_tol·max,
#: ``("selective", threshold)`` damps only those below threshold·max (their Λ
#: eigenvalue (2τ − σ)/τ², bounded by 2/τ; the others exact). ``None`` (the default where
#: it is accepted) raises SingularError instead.
Regularization = tuple[Literal["damped", "truncated", "selective"], float]
#: What a batch does with a singular row: raise a SingularError naming it, or fill the
#: row with NaN (and mark it, where the result has a ``singular`` column).
OnSingular = Literal["raise", "nan"]


class Result(Dict[str, Any]):
    """A result: a ``dict`` whose keys are also attributes (``r.key`` is ``r["key"]``).

    A key renamed since an earlier release still reads, under its old spelling, with a
    ``DeprecationWarning`` naming the new one (``_renamed``)."""

    __slots__ = ()
    #: Deprecated keys, each to the key that replaced it.
    _renamed: ClassVar[Mapping[str, str]] = {}

    def _old(self, key: object, stacklevel: int) -> Any:
        new = self._renamed.get(key) if isinstance(key, str) else None
        if new is None or not dict.__contains__(self, new):
            raise ResultKeyError(f"{type(self).__name__} has no key {key!r} (keys: {', '.join(map(str, self))})")
        warnings.warn(
            f"{type(self).__name__} key {key!r} is deprecated: use {new!r} (r[{new!r}] or r.{new})",
            DeprecationWarning,
            stacklevel=stacklevel + 1,
        )
        return dict.__getitem__(self, new)

    def __missing__(self, key: object) -> Any:
        return self._old(key, 2)

    def __getattr__(self, name: str) -> Any:
        if name.startswith("__"):
            raise AttributeError(name)
        if dict.__contains__(self, name):
            return dict.__getitem__(self, name)
        if name in self._renamed:
            return self._old(name, 2)
        raise AttributeError(f"{type(self).__name__!r} has no attribute or key {name!r} (keys: {', '.join(map(str, self))})")

    def get(self, key: str, default: Any = None) -> Any:  # type: ignore[override]
        """The value of ``key`` (or of a deprecated spelling of it), or ``default``."""
        if dict.__contains__(self, key):
            return dict.__getitem__(self, key)
        if key in self._renamed and dict.__contains__(self, self._renamed[key]):
            return self._old(key, 2)
        return default

    def to_dict(self) -> dict[str, Any]:
        """A plain ``dict`` of the same values (as ``OperationalSpaceResult.to_dict``)."""
        return dict(self)

    def __repr__(self) -> str:
        return f"{type(self).__name__}({dict.__repr__(self)})"


class LinkInertia(Result):
    """Mass properties of a link or body (``Model.link_inertias``, ``body_inertias``)."""

    __slots__ = ()
    mass: float  # kg
    com: F64  # (3,) centre of mass, m, in the link (or body) frame
    inertia: F64  # (3, 3) kg·m², about the centre of mass, link (or body) axes


class OperationalSpace(Result):
    """``Model.operational_space_batch``: the keys of ``OperationalSpaceResult``, each
    array with a leading N axis."""

    __slots__ = ()
    A: F64  # (N, n, n) joint-space kinetic energy matrix
    J: F64  # (N, m, n) task Jacobian rows of J_O
    Lambda: F64  # (N, m, m) Λ = (J A⁻¹ Jᵀ)⁻¹
    Jbar: F64  # (N, n, m) J̄ = A⁻¹ Jᵀ Λ
    NT: F64  # (N, n, n) Nᵀ = I − Jᵀ J̄ᵀ
    b: F64  # (N, n) Coriolis and centrifugal torques
    g: F64  # (N, n) gravity forces (gravity_forces)
    jdot_qdot: F64  # (N, m) J̇ v
    mu: F64  # (N, m) μ = J̄ᵀ b − Λ J̇ v
    p: F64  # (N, m) p = J̄ᵀ g


class Diagnostics(Result):
    """``Controller.diagnostics`` after a step (empty before the first)."""

    __slots__ = ()
    position_error: float  # m
    orientation_error: float  # rad
    lambda_rcond: float  # reciprocal condition estimate of Λ⁻¹
    max_mid_range_distance: float  # of the monitored joints; 1 = at a limit
    mean_mid_range_distance: float


class RatioStatistics(Result):
    """One direction k of ``MacroMini.sample_theorem1``."""

    __slots__ = ()
    k: int
    min: Optional[float]
    median: Optional[float]
    max: Optional[float]
    share_bound_tight: float  # share of samples within 1 % of Theorem 1's lower bound


class Theorem1Statistics(Result):
    """``MacroMini.sample_theorem1``: Theorem 1 over random configurations."""

    __slots__ = ()
    samples: int
    analyzed: int
    singular: int
    min_ratio: Optional[float]
    max_ratio: Optional[float]
    min_margin: Optional[float]  # smallest ratio − lower bound (≥ 0)
    max_eq5_residual: Optional[float]
    ratio_stats: list[RatioStatistics]


class MacroMiniBatch(Result):
    """``MacroMini.analyze_batch``: one row per configuration (``effective_masses`` only
    with ``directions``)."""

    __slots__ = ()
    ratios: F64  # (N, m) λᵢ(Λ_O) / λᵢ(Λ_m), Theorem 1
    lower_bounds: F64  # (N, m) Theorem 1's lower bounds of the ratios
    eig_o: F64  # (N, m) eigenvalues of Λ_O, largest first
    eig_m: F64  # (N, m) eigenvalues of Λ_m (world axes), largest first
    eq5_residual: F64  # (N,) relative residual of Eq. 5
    lambda_bar_c_norm: F64  # (N,) ‖Λ̄_C‖
    a22_residual: F64  # (N,) relative residual of Eq. 3 (A₂₂ against A_m)
    singular: npt.NDArray[np.bool_]  # (N,) True where the row was singular (on_singular="nan")
    effective_masses: F64  # (N, D, 4) whole moving, whole pushed, mini moving, mini pushed (kg)


class StackedMacroMini(Result):
    """``stacked_macro_mini``: the macro/mini analysis of several stacked tasks
    (m = Σ mᵢ)."""

    __slots__ = ()
    lambda_o: F64  # (m, m) Λ_O of the whole system
    lambda_m: F64  # (m, m) Λ_m of the mini alone, in its base's axes
    lambda_m_world: F64  # (m, m) Λ_m in world axes
    omega: F64  # (m, m) the rotation Ω of the mini's base, block-diagonal
    lambda_bar_c: F64  # (m, m) Λ̄_C = Λ_O⁻¹ − Ω Λ_m⁻¹ Ωᵀ (world), Eq. 5–7
    eig_o: F64  # (m,) eigenvalues of Λ_O, largest first
    eig_m: F64  # (m,)
    ratios: F64  # (m,) Theorem 1
    lower_bounds: F64  # (m,)
    lambda_bar_c_norm: float
    eq5_residual: float
    a22_residual: float


class Run(Result):
    """One run of a testbed scenario: its time series, one row per step. ``"qd"`` is the
    deprecated spelling of ``"v"``."""

    __slots__ = ()
    _renamed: ClassVar[Mapping[str, str]] = {"qd": "v"}
    t: F64  # (T,) s
    q: F64  # (T, nq)
    v: F64  # (T, nv) joint velocities
    tau: F64  # (T, nv) joint torques
    ee_position: F64  # (T, 3) m, world
    ee_orientation: F64  # (T, 4) unit quaternions [w, x, y, z]
    ee_velocity: F64  # (T, 6) [v; ω], world axes
    task_error: F64  # (T,) m
    mid_range: F64  # (T,) the monitored joints' distance to mid-range (1 = at a limit)


class Scenario(Result):
    """A testbed scenario's result: its typed summary as nested dicts (the fields of the
    CLI's ``*_summary.json``) and each run's time series (a :class:`Run`)."""

    __slots__ = ()
    name: str
    summary: dict[str, Any]
    runs: dict[str, Run]


class VisualGeom(Result):
    """One geom of an MJCF file as the viewer draws it (``opspace.mjcf_visual_geoms``)."""

    __slots__ = ()
    name: Optional[str]
    frame: str  # the body's frame in the model ("world" for the world's geoms)
    kind: str  # plane, sphere, capsule, ellipsoid, cylinder, box, mesh, hfield or sdf
    size: F64  # (3,) MJCF's size of the kind, a fromto's half-length folded in
    rot: F64  # (3, 3) orientation in the frame
    pos: F64  # (3,) m, position in the frame
    mesh: Optional[str]  # the mesh asset's name (mesh geoms)
    file: Optional[str]  # its file (meshdir under the model's folder), None if unavailable
    unavailable: Optional[str]  # why file is None
    scale: Optional[F64]  # (3,) the mesh asset's scale, applied to the file's coordinates
    rgba: F64  # (4,) the geom's colour, or its material's
    group: int  # MuJoCo's viewer shows groups 0, 1 and 2
    collides: bool  # contype or conaffinity is not 0
