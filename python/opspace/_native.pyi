"""Type stubs of the native module (kept by hand, checked by mypy.stubtest)."""

from os import PathLike
from typing import Any, Iterator, Literal, Mapping, Sequence, Union

import numpy as np
import numpy.typing as npt
from typing import final

from opspace.types import (
    Diagnostics,
    Includes,
    InertiaPolicy,
    LinkInertia,
    MacroMiniBatch,
    Mimic,
    OnSingular,
    OperationalSpace,
    Projector,
    Reference,
    Regularization,
    Scenario,
    StackedMacroMini,
    Theorem1Statistics,
    VisualGeom,
)

_ArrayLike = npt.ArrayLike
_F64 = npt.NDArray[np.float64]

__all__ = [
    "Controller",
    "WholeBodyController",
    "contact_macro_mini",
    "scenario_standing",
    "PriorityController",
    "Testbed",
    "scenario_dextrous_coordination",
    "scenario_dynamic_consistency",
    "scenario_effective_mass",
    "scenario_prismatic_sweep",
    "scenario_limits",
    "solve_qp",
    "scenario_priority",
    "scenario_mobile",
    "stacked_macro_mini",
    "mjcf_visual_geoms",
    "vector_kernels",
    "ArgumentTypeError",
    "AssumptionError",
    "DimensionError",
    "Error",
    "Joint",
    "MacroMini",
    "MacroMiniResult",
    "Model",
    "ModelWarning",
    "OperationalSpaceResult",
    "OptionError",
    "ResultKeyError",
    "InfeasibleError",
    "SingularError",
    "UnknownNameError",
    "UrdfError",
    "_controller",
    "_internal_panic_for_tests",
    "_macro_mini_result",
    "_model_from_recipe",
    "_operational_space_result",
    "_priority_controller",
    "_testbed_from_state",
]

class Error(Exception):
    """Base class of every opspace error."""
class UrdfError(Error):
    """A model description problem (URDF or MJCF); the message names the element."""
class InfeasibleError(Error):
    """The limits a controller keeps cannot all be met at this state; the message names the limit (Controller.fallback gives a torque to send instead)."""

class SingularError(Error):
    """A singular mass matrix or operational-space task."""
class ModelWarning(UserWarning):
    """A problem found while loading a model that did not prevent it (Model.warnings lists them)."""
class DimensionError(Error, ValueError):
    """A wrong shape or length, or a NaN/inf input."""
class UnknownNameError(Error, LookupError):
    """A frame, joint or link name that the model does not have."""
class OptionError(Error, ValueError):
    """An option or argument value outside its allowed set or range (a bad gain, regularization, policy name or recipe)."""
class ResultKeyError(Error, KeyError):
    """A key that a result mapping does not have."""
class ArgumentTypeError(Error, TypeError):
    """An argument of the wrong type (a number where a name is expected, ...)."""
class AssumptionError(Error, ValueError):
    """The model or task does not meet an analysis's assumptions (the macro/mini analysis: n_M >= 1, n_m >= m, a serial macro/mini chain carrying the point)."""

@final
class Joint:
    """A moving joint of a model: its name, kind, its coordinates' place in `q` and `v`,
    and its limits.
    """
    @property
    def name(self) -> str:
        """Joint name."""
    @property
    def kind(self) -> Literal["revolute", "continuous", "prismatic", "floating", "planar", "spherical"]:
        """"revolute", "continuous", "prismatic", "floating", "planar" or "spherical"."""
    @property
    def idx_q(self) -> int:
        """Index of the joint's first configuration coordinate in `q`."""
    @property
    def nq(self) -> int:
        """Number of configuration coordinates (1; 2 continuous; 4 planar or spherical; 7
        floating).
        """
    @property
    def idx_v(self) -> int:
        """Index of the joint's first velocity coordinate in `v`."""
    @property
    def nv(self) -> int:
        """Number of velocity coordinates (1; 3 planar or spherical; 6 floating)."""
    @property
    def lower(self) -> float:
        """Lower position limit (-inf where unbounded)."""
    @property
    def upper(self) -> float:
        """Upper position limit (+inf where unbounded)."""
    @property
    def velocity_limit(self) -> float | None:
        """Velocity limit, or None where the URDF gives none."""
    @property
    def effort_limit(self) -> float | None:
        """Effort limit, or None where the URDF gives none."""
    @property
    def parent_link(self) -> str:
        """Parent link."""
    @property
    def child_link(self) -> str:
        """Child link."""
    @property
    def damping(self) -> float:
        """Viscous damping coefficient (the URDF's `<dynamics damping>`, 0 when absent)."""
    @property
    def friction(self) -> float:
        """Dry friction (the URDF's `<dynamics friction>`, 0 when absent)."""

@final
class Model:
    """A robot model (immutable description plus its workspace).

    >>> import opspace
    >>> m = opspace.Model.from_urdf("robots/spatial_9dof.urdf")
    >>> m.dof
    9
    """
    @staticmethod
    def from_urdf(
        path: Union[str, PathLike[str]],
        locked_joints: Union[Sequence[str], Mapping[str, float], None] = None,
        mimic: Mimic = "independent",
        floating_base: bool = False,
        inertia: InertiaPolicy = "warn",
        planar_base: bool = False,
        keep_joints: Sequence[str] | None = None,
    ) -> Model:
        """Loads a URDF file. `locked_joints`: joint names or glob patterns (`*`, `?`,
        `[abc]`; held at 0), or a mapping name or pattern → value, of the joints held
        fixed (a pattern matching no moving joint is an error naming it); `keep_joints`:
        names or patterns of the only joints that move, every other revolute, continuous
        and prismatic joint held at its `locked_joints` value, else at 0 (the limit nearest
        to 0 when 0 is outside its limits; floating and planar joints keep moving);
        `mimic`: "independent" (default), "lock" or "refuse"; `floating_base`: carry the
        root link on a free-flyer `root_joint` (q = [x, y, z, qx, qy, qz, qw, …],
        v = [v; ω, …] in the root's frame, as Pinocchio's) instead of fixing it;
        `planar_base`: carry it on a planar `root_joint` in the world's xy plane
        (q = [x, y, cos θ, sin θ, …], v = [vx, vy, ω, …] in the root's frame, as
        Pinocchio's `JointModelPlanar`), not with `floating_base`; `inertia`: "warn"
        (default: accept inertias that break the triangle inequality or have a negative
        principal moment, with a warning) or "refuse".
        """
    @staticmethod
    def from_urdf_string(
        text: str,
        locked_joints: Union[Sequence[str], Mapping[str, float], None] = None,
        mimic: Mimic = "independent",
        floating_base: bool = False,
        inertia: InertiaPolicy = "warn",
        planar_base: bool = False,
        keep_joints: Sequence[str] | None = None,
    ) -> Model:
        """Loads a URDF from its text (same options as `from_urdf`)."""
    @staticmethod
    def from_mjcf(
        path: Union[str, PathLike[str]],
        locked_joints: Union[Sequence[str], Mapping[str, float], None] = None,
        floating_base: bool = False,
        inertia: InertiaPolicy = "warn",
        planar_base: bool = False,
        keep_joints: Sequence[str] | None = None,
        includes: Includes = "model_folder",
    ) -> Model:
        """Loads an MJCF (MuJoCo XML) file: bodies, joints (hinge, slide, ball, free),
        inertias, default classes, includes, actuator effort limits, sites as frames and
        keyframes as named configurations (docs/models.md lists what is read and how
        MuJoCo's `qpos`/`qvel` map onto `q`/`v`). `includes`: "model_folder" (default:
        included files must lie inside the file's folder, after symlinks), "anywhere" or
        "refuse". `locked_joints`, `keep_joints`, `floating_base`, `planar_base` and
        `inertia` as for `from_urdf`.
        """
    @staticmethod
    def from_mjcf_string(
        text: str,
        folder: Union[str, PathLike[str], None] = None,
        locked_joints: Union[Sequence[str], Mapping[str, float], None] = None,
        floating_base: bool = False,
        inertia: InertiaPolicy = "warn",
        planar_base: bool = False,
        keep_joints: Sequence[str] | None = None,
    ) -> Model:
        """Loads MJCF from its text; `folder`: where its includes and relative mesh files
        resolve (without one, includes are refused). Other options as `from_mjcf`.
        """
    def named_configuration(self, name: str) -> _F64:
        """The named configuration `name` (nq): an MJCF keyframe, or MJCF's "qpos0"."""
    @property
    def named_configuration_names(self) -> list[str]:
        """The names of the named configurations."""
    @property
    def nq(self) -> int:
        """Number of configuration coordinates (the length of `q`: 7 per floating joint, 4
        per planar or spherical joint, 2 per continuous joint, 1 per revolute or prismatic
        joint).
        """
    @property
    def nv(self) -> int:
        """Number of velocity coordinates (the length of `v`, `a`, `tau`; = `dof`)."""
    @property
    def dof(self) -> int:
        """Number of degrees of freedom (velocity coordinates)."""
    @property
    def name(self) -> str:
        """Robot name."""
    @property
    def joints(self) -> list[Joint]:
        """The moving joints in tree order (Pinocchio's `model.joints[1:]`, `names[1:]`):
        each with its name, kind, place in `q` and `v` (`idx_q`, `nq`, `idx_v`, `nv`) and
        limits.
        """
    @property
    def joint_names(self) -> list[str]:
        """Joint names in tree order (one per joint; a floating joint is one name)."""
    @property
    def velocity_names(self) -> list[str]:
        """The names of the `nv` velocity coordinates, the order of `v`, `a`, `tau` and of
        the columns of `A` and `J`: a one-axis joint's name, `{joint}.vx` … `{joint}.wz`
        for a floating joint's axes (`.vx`, `.vy`, `.wz` for a planar one's, `.wx`, `.wy`,
        `.wz` for a spherical one's).
        """
    @property
    def configuration_names(self) -> list[str]:
        """The names of the `nq` configuration coordinates, the order of `q`: a revolute or
        prismatic joint's name, `{joint}.cos` and `{joint}.sin` for a continuous joint,
        `{joint}.x`, `.y`, `.z`, `.qx`, `.qy`, `.qz`, `.qw` for a floating one,
        `{joint}.x`, `.y`, `.cos`, `.sin` for a planar one and `{joint}.qx`, `.qy`, `.qz`,
        `.qw` for a spherical one.
        """
    @property
    def damping(self) -> _F64:
        """The viscous damping coefficient of each velocity coordinate (nv; N·m·s/rad or
        N·s/m, the URDF's `<dynamics damping>`, 0 where none is given). Description only:
        the mass matrix, RNEA, ABA and `g` are rigid-body and ignore it; a `Testbed` with
        `joint_dynamics=True` applies it.
        """
    @property
    def friction(self) -> _F64:
        """The dry (Coulomb) friction of each velocity coordinate (nv; N·m or N, the URDF's
        `<dynamics friction>`, 0 where none is given), ignored by the rigid-body
        algorithms as `damping` is.
        """
    @property
    def missing_effort_limits(self) -> list[str]:
        """The one-axis joints without an effort limit."""
    @property
    def frame_names(self) -> list[str]:
        """Frame (link) names."""
    @property
    def lower_limits(self) -> _F64:
        """Lower position limits, one per velocity coordinate (nv; -inf for continuous
        joints and the axes of floating, planar and spherical joints).
        """
    @property
    def upper_limits(self) -> _F64:
        """Upper position limits, one per velocity coordinate (nv; +inf where unbounded)."""
    @property
    def velocity_limits(self) -> _F64:
        """Velocity limits, one per velocity coordinate (nv; rad/s or m/s; +inf where the
        URDF gives none).
        """
    @property
    def effort_limits(self) -> _F64:
        """Effort limits, one per velocity coordinate (nv; N·m or N; +inf where the URDF
        gives none: `missing_effort_limits` names those joints).
        """
    @property
    def gravity_vector(self) -> _F64:
        """The gravity vector: gravity's acceleration in the world frame (m/s²), as Rust's
        `Model::gravity_vector` (`with_gravity` makes a model with another one; the joint
        torques it causes are `gravity_forces(q)`).
        """
    @property
    def link_inertias(self) -> dict[str, LinkInertia]:
        """The URDF links' mass properties as described (before fixed links are merged):
        `{link: {"mass", "com", "inertia"}}`, massless links omitted; `com` in the link
        frame, `inertia` about the centre of mass in link axes.
        """
    def body_inertias(self) -> list[LinkInertia]:
        """The moving bodies' mass properties, one per joint in coordinate order (each the
        links welded to that joint's child, merged): a list of `{"mass", "com",
        "inertia"}` in the body frame (its z axis along the joint axis).
        """
    def with_payload(
        self,
        frame: str,
        mass: float,
        com: _ArrayLike | None = None,
        inertia: _ArrayLike | None = None,
        name: str = "payload",
    ) -> Model:
        """A new model holding a payload (a grasped object, a tool) rigidly at link `frame`:
        `mass` (kg), `com` (m) and `inertia` (3×3, kg·m², about the centre of mass) in
        `frame`'s axes and origin; no `com`/`inertia`: a point mass at the frame's origin.
        It becomes a frame named `name` and merges into the body carrying `frame`. For a
        point mass m at the operational point, the position task's Λ grows by exactly
        m·I₃. Rebuilt from the description (not for a real-time loop).
        """
    def without_payload(self, name: str = "payload") -> Model:
        """A new model with payload `name` detached (the model it was attached to)."""
    @property
    def payload_names(self) -> list[str]:
        """The names of the attached payloads, in the order they were attached (Rust
        `Model::payload_names`).
        """
    @property
    def payloads(self) -> list[str]:
        """Deprecated: the names of the attached payloads, `payload_names`."""
    @property
    def armature(self) -> _F64:
        """The armature of each joint (reflected rotor inertia: kg·m², kg for prismatic
        joints), in coordinate order.
        """
    def with_armature(self, values: _ArrayLike) -> Model:
        """A new model with armature `values` (one per joint, coordinate order): the
        reflected inertia `I_rotor · ratio²` of each actuator, added to the diagonal of
        `A(q)`, to RNEA's `τ` and to ABA exactly as Pinocchio's `model.armature`. For a
        macro/mini system the tool does not feel the macro's armature beyond the mini's
        inertia (Theorem 1 bounds it).
        """
    def with_gravity(self, g: _ArrayLike) -> Model:
        """A new model with gravity `g` (m/s², world frame): e.g. `[0, 0, 0]` to study the
        inertial terms alone.
        """
    def subtree(self, joint: str) -> Model:
        """The sub-robot from joint `joint` on, its base (the joint's parent link) held
        fixed and taken as the world frame: for a macro/mini system, the mini alone
        (paper Eq. 3, `A₂₂ = A_m`). Its joints keep their names and order.
        """
    def with_link_inertia(
        self, link: str, mass: float, com: _ArrayLike | None = None, inertia: _ArrayLike | None = None
    ) -> Model:
        """A new model with the mass properties of URDF link `link` replaced: `mass` (kg),
        `com` (m, link frame) and `inertia` (3×3, kg·m², about the centre of mass in the
        link frame); `mass=0` with no `com`/`inertia` makes it massless. Checked like a
        URDF inertia. A sub-model (`subtree`) keeps no description to rebuild from: edit
        the whole model first, then take the subtree.
        """
    @property
    def moving_mass(self) -> float:
        """Problems found while loading that did not prevent it (each also issued as an
        `opspace.ModelWarning` by `from_urdf` and `from_urdf_string`).
        The mass of the moving bodies (kg): what the centre of mass is of (links fixed to
        a fixed base left out).
        """
    @property
    def warnings(self) -> list[str]:
        """The load warnings, each issued as an `opspace.ModelWarning` when the model was
        made: the model's own, then a mass matrix singular at every configuration tried
        (a massless body on a floating base), if it is.
        """
    def neutral(self) -> _F64:
        """The zero configuration whatever the limits (Pinocchio's `neutral`)."""
    def mid_range(self) -> _F64:
        """Mid-range configuration (0 for unbounded joints)."""
    def integrate(self, q: _ArrayLike, v: _ArrayLike, dt: float = 1.0) -> _F64:
        """`q ⊕ v·dt` (Pinocchio's `integrate(model, q, v·dt)`)."""
    def difference(self, q0: _ArrayLike, q1: _ArrayLike) -> _F64:
        """`q1 ⊖ q0`: the `v` with `q0 ⊕ v = q1` (shortest rotation for continuous joints)."""
    def random_configuration(self, seed: int, count: int | None = None) -> _F64:
        """A configuration drawn uniformly within the position limits (joints without limits,
        or with a range of 1000 or more, in [-π, π); a floating or planar joint's position
        coordinates in [-1, 1], orientations uniform), from a generator seeded by `seed`:
        the same seed gives the same configuration, here and in Rust
        (`Model::random_configuration` with `SmallRng::seed_from_u64(seed)`).

        With `count`, `count` configurations drawn in turn from that one generator, as an
        array (count, nq) (row 0 is the configuration without `count`).
        """
    def __copy__(self) -> Model: ...
    def __deepcopy__(self, memo: Any) -> Model: ...
    def joint_index(self, name: str) -> int:
        """Deprecated: the velocity index of a joint, `idx_v(name)`."""
    def idx_v(self, name: str) -> int:
        """The index in `v` (`idx_v`) of joint `name`'s first velocity coordinate, or of
        the velocity coordinate `name` (`"root_joint.wz"`).
        """
    def idx_q(self, name: str) -> int:
        """The index in `q` (`idx_q`) of joint `name`'s first configuration coordinate, or of
        the configuration coordinate `name` (one of `configuration_names`:
        `"root_joint.qw"`).
        """
    def joint_id(self, name: str) -> int:
        """The index of joint `name` in `joints` (Pinocchio's `getJointId` minus one)."""
    def configuration_from_positions(self, positions: _ArrayLike) -> _F64:
        """The configuration whose one-axis joints are at `positions` (nv entries: one angle
        or displacement per velocity coordinate; 0 on the axes of floating, planar and
        spherical joints, which are left at their neutral), continuous joints written as
        `(cos θ, sin θ)` — what a one-angle-per-joint vector (a joint-state message)
        becomes.
        """
    def joint_positions(self, q: _ArrayLike) -> _F64:
        """The angle or displacement of each one-axis velocity coordinate at `q` (nv; a
        continuous joint's `atan2(sin, cos)`; NaN on the axes of floating, planar and
        spherical joints, which have none): the inverse of `configuration_from_positions`.
        """
    def frame_pose(self, q: _ArrayLike, frame: str) -> _F64:
        """(4, 4) homogeneous pose of `frame` in the world frame at `q` (a fixed base's root
        link frame; for a floating or planar base, the fixed `floating_base_origin` it
        moves from).
        """
    def jacobian(
        self, q: _ArrayLike, frame: str, offset: _ArrayLike | None = None, reference: Reference = "world_aligned"
    ) -> _F64:
        """(6, dof) Jacobian `[v; ω]` of the point at `offset` (frame axes) from `frame`;
        `reference`: "world_aligned" (the basic Jacobian J_O, default), "local", "world".
        """
    def jdot_qdot(self, q: _ArrayLike, v: _ArrayLike, frame: str, offset: _ArrayLike | None = None) -> _F64:
        """(6,) `J̇ q̇` of the point, world axes: its classical acceleration at q̈ = 0."""
    def mass_matrix(self, q: _ArrayLike) -> _F64:
        """(dof, dof) joint-space kinetic energy matrix A(q) (CRBA)."""
    def rnea(self, q: _ArrayLike, v: _ArrayLike, a: _ArrayLike) -> _F64:
        """Inverse dynamics τ = A q̈ + b + g (RNEA)."""
    def gravity_forces(self, q: _ArrayLike) -> _F64:
        """Gravity forces g(q): the joint torques (N·m, N on prismatic joints) that hold the
        robot against gravity at `q` (Rust `gravity_forces`; the gravity vector itself is
        `gravity_vector`).
        """
    def gravity(self, q: _ArrayLike) -> _F64:
        """Deprecated: the gravity forces g(q), `gravity_forces(q)`."""
    def nonlinear_effects(self, q: _ArrayLike, v: _ArrayLike) -> _F64:
        """b(q, q̇) + g(q)."""
    def bias_forces(self, q: _ArrayLike, v: _ArrayLike) -> _F64:
        """Coriolis and centrifugal forces b(q, q̇)."""
    def aba(self, q: _ArrayLike, v: _ArrayLike, tau: _ArrayLike) -> _F64:
        """Forward dynamics q̈ = A⁻¹(τ − b − g) (ABA)."""
    def solve(self, q: _ArrayLike, x: _ArrayLike) -> _F64:
        """`A(q)⁻¹ x` through the tree-sparse factor of `A` (no inverse formed): `x` of shape
        (dof,) or (dof, k), the result the same shape.
        """
    def mass_matrix_inverse(self, q: _ArrayLike) -> _F64:
        """The explicit inverse `A(q)⁻¹` (dof, dof); prefer `solve` for products."""
    def kinetic_energy(self, q: _ArrayLike, v: _ArrayLike) -> float:
        """Kinetic energy (J) at `(q, v)`, summed body by body (equal to `½ vᵀ A(q) v`)."""
    def potential_energy(self, q: _ArrayLike) -> float:
        """Potential energy (J) in the model's gravity field, `−Σ mₖ gᵀ p_cₖ` (zero at the
        world origin), whose gradient is `gravity_forces(q)`.
        """
    def center_of_mass(self, q: _ArrayLike) -> _F64:
        """(3,) centre of mass of the moving bodies at `q`, world frame (links fixed to a
        fixed base left out, as Pinocchio's `centerOfMass`).
        """
    def com_jacobian(self, q: _ArrayLike) -> _F64:
        """(3, dof) Jacobian of the centre of mass, `ċ = J_c v`, world axes."""
    def centroidal_momentum_matrix(self, q: _ArrayLike) -> _F64:
        """(6, dof) centroidal momentum matrix A_g(q), `h_g = A_g v`: linear momentum rows
        first, then the angular momentum about the centre of mass, world axes
        (Pinocchio's `ccrba`).
        """
    def centroidal_momentum(self, q: _ArrayLike, v: _ArrayLike) -> _F64:
        """(6,) centroidal momentum `h_g = A_g(q) v = [p; L_c]`: linear momentum, angular
        momentum about the centre of mass, world axes.
        """
    def centroidal_momentum_bias(self, q: _ArrayLike, v: _ArrayLike) -> _F64:
        """(6,) `Ȧ_g v`: the rate of the centroidal momentum at q̈ = 0 without gravity, so
        that `ḣ_g = A_g q̈ + Ȧ_g v` (Pinocchio's `computeCentroidalMomentumTimeVariation`
        at zero acceleration).
        """
    def com_jdot_qdot(self, q: _ArrayLike, v: _ArrayLike) -> _F64:
        """(3,) `J̇_c v` of the centre of mass, world axes: its acceleration at q̈ = 0
        without gravity (Rust `com_bias_acceleration`).
        """
    def task_inertia(
        self,
        q: _ArrayLike,
        frame: str | Sequence[str],
        position_only: bool = False,
        offset: _ArrayLike | None = None,
        regularization: Regularization | None = None,
        route: Literal["auto", "sparse", "propagators"] = "auto",
    ) -> _F64:
        """Λ = (J A⁻¹ Jᵀ)⁻¹ at `frame` (kg on linear rows, kg·m² on angular rows): (6, 6),
        or (3, 3) with position_only=True. `offset`: the point in `frame`'s axes (m).
        A list of frames stacks their tasks into one (m = Σ mᵢ: both hands of a humanoid
        give (12, 12), coupled), with `offset` None or one per frame.
        `regularization`: None (a singular task raises SingularError), ("damped", δ):
        Λ = (Λ⁻¹ + δ²I)⁻¹, ("selective", threshold): only the directions whose Λ⁻¹
        eigenvalue is below threshold·max are damped (bounded, the others exact), or
        ("truncated", rel_tol): directions whose Λ⁻¹ eigenvalue is
        below rel_tol·max get zero inertia.
        `route` (a stack): "auto" (the default: the cheaper of the two by operation count),
        "sparse" (the tree-sparse factor of A) or "propagators" (extended force
        propagators, no A formed); a single frame given with a route other than "auto" is
        taken as a stack of one.
        """
    def operational_space(
        self,
        q: _ArrayLike,
        v: _ArrayLike,
        frame: str | Sequence[str],
        position_only: bool = False,
        offset: _ArrayLike | None = None,
        regularization: Regularization | None = None,
    ) -> OperationalSpaceResult:
        """Every operational-space quantity at `frame` in one call: a dict of arrays
        `A, J, Lambda, Jbar, NT, b, g, jdot_qdot, mu, p` (paper Eq. 6–12: `Λ`, the
        dynamically consistent inverse `J̄ = A⁻¹JᵀΛ`, `Nᵀ = I − JᵀJ̄ᵀ`, `μ = J̄ᵀb − ΛJ̇q̇`,
        `p = J̄ᵀg`). `regularization` as in `task_inertia`; a list of frames stacks their
        tasks (rows in the order of the frames).
        """
    def effective_mass(
        self, q: _ArrayLike, frame: str, direction: _ArrayLike, offset: _ArrayLike | None = None
    ) -> tuple[float, float]:
        """Effective masses (kg) at the point along `direction` (world axes, translational;
        any nonzero length: it is normalized, only its direction counts; a zero direction
        is a DimensionError naming `direction`): `(moving, pushed)` = `(uᵀΛu, 1/(uᵀΛ⁻¹u))`,
        `u` the unit direction, of the position task (m = 3): the mass felt moving the
        point along `u` with its orientation free, and the mass a push along `u` meets.
        `MacroMini.effective_masses` uses the pose task (m = 6), whose moving mass holds
        the orientation too and so is at least this one; the pushed masses are equal
        (Λ⁻¹'s translational block is the same for both tasks).
        """
    def inertia_ellipsoid(
        self, q: _ArrayLike, frame: str, rotational: bool = False, offset: _ArrayLike | None = None
    ) -> tuple[_F64, _F64]:
        """Principal values (largest first) and axes (columns) of the translational or
        rotational block of Λ at `frame` (pose task): `(values (3,), axes (3, 3))`.
        """
    def mass_matrix_batch(self, qs: _ArrayLike, out: _F64 | None = None) -> _F64:
        """A(q) for each row of `qs` (N, nq) → (N, nv, nv). Four rows are computed side by
        side: each is the single call's to rounding (≤ 1e-13 relative), not bit for bit.
        """
    def gravity_batch(self, qs: _ArrayLike, out: _F64 | None = None) -> _F64:
        """Deprecated: `gravity_forces_batch(qs, out)`."""
    def gravity_forces_batch(self, qs: _ArrayLike, out: _F64 | None = None) -> _F64:
        """The gravity forces g(q) of `gravity_forces` for each row of `qs` (N, nq) → (N, nv)."""
    def rnea_batch(self, qs: _ArrayLike, vs: _ArrayLike, accs: _ArrayLike, out: _F64 | None = None) -> _F64:
        """Inverse dynamics τ = A q̈ + b + g for each row of `qs` (N, nq), `vs`, `accs`
        (N, nv) → (N, nv). Four rows are computed side by side: each is the single call's
        to rounding, not bit for bit.
        """
    def aba_batch(self, qs: _ArrayLike, vs: _ArrayLike, taus: _ArrayLike, out: _F64 | None = None) -> _F64:
        """Forward dynamics q̈ = A⁻¹(τ − b − g) (ABA) for each row of `qs`, `vs`, `taus`
        (N, nq; N, nv; N, nv) → (N, nv).
        Four rows are computed side by side: each is the single call's to rounding in the
        equation of motion, not bit for bit.
        """
    def frame_pose_batch(self, qs: _ArrayLike, frame: str, out: _F64 | None = None) -> _F64:
        """The (4, 4) pose of `frame` for each row of `qs` (N, nq) → (N, 4, 4)."""
    def jacobian_batch(
        self,
        qs: _ArrayLike,
        frame: str,
        offset: _ArrayLike | None = None,
        reference: Reference = "world_aligned",
        out: _F64 | None = None,
    ) -> _F64:
        """The (6, dof) Jacobian of `Model.jacobian` for each row of `qs` → (N, 6, dof)."""
    def center_of_mass_batch(self, qs: _ArrayLike, out: _F64 | None = None) -> _F64:
        """The (3,) centre of mass of `Model.center_of_mass` for each row of `qs` (N, nq) →
        (N, 3).
        """
    def com_jacobian_batch(self, qs: _ArrayLike, out: _F64 | None = None) -> _F64:
        """The (3, dof) Jacobian of `Model.com_jacobian` for each row of `qs` → (N, 3, dof)."""
    def centroidal_momentum_matrix_batch(self, qs: _ArrayLike, out: _F64 | None = None) -> _F64:
        """The (6, dof) A_g of `Model.centroidal_momentum_matrix` for each row of `qs` →
        (N, 6, dof).
        """
    def task_inertia_batch(
        self,
        qs: _ArrayLike,
        frame: str,
        position_only: bool = False,
        offset: _ArrayLike | None = None,
        regularization: Regularization | None = None,
        out: _F64 | None = None,
        on_singular: OnSingular = "raise",
    ) -> _F64:
        """Λ of `Model.task_inertia` (one frame) for each row of `qs` → (N, m, m). Four rows
        are computed side by side: each is the single call's to rounding magnified by the
        condition numbers of Λ and of A, not bit for bit (the truncated and selective
        regularizations, and rows near the singular bound, are the single call's exactly).
        `on_singular`: "raise" (default) names a singular row in a SingularError (the lowest, with
        any number of workers); "nan" fills a
        singular row's Λ with NaN and goes on (as `MacroMini.analyze_batch`).
        """
    def operational_space_batch(
        self,
        qs: _ArrayLike,
        vs: _ArrayLike,
        frame: str,
        position_only: bool = False,
        offset: _ArrayLike | None = None,
        regularization: Regularization | None = None,
    ) -> OperationalSpace:
        """The `operational_space` dict for each row of `qs` (N, nq), `vs` (N, nv): the same keys,
        each array with a leading N axis.
        """

@final
class OperationalSpaceResult:
    """The operational-space quantities at one state (paper Eq. 6–12): `A, J, Lambda, Jbar,
    NT, b, g, jdot_qdot, mu, p`, as `r["Lambda"]` or `r.Lambda`. A read-only mapping
    (`dict(r)`, `r.keys()`, `**r` work); each access returns a new array (copy it once
    if you read a quantity in a loop). Pickles.
    """
    def __getitem__(self, key: str, /) -> _F64: ...
    def __len__(self) -> int: ...
    def __contains__(self, key: object, /) -> bool: ...
    def __iter__(self) -> Iterator[str]: ...
    def keys(self) -> list[str]:
        """The keys, in order."""
    def values(self) -> list[_F64]:
        """The arrays, in key order."""
    def items(self) -> list[tuple[str, _F64]]:
        """`(key, array)` pairs, in key order."""
    def get(self, key: str, default: Any = None) -> Any:
        """The array of `key`, or `default` when there is no such key."""
    def to_dict(self) -> dict[str, _F64]:
        """A plain dict of new arrays."""
    @property
    def A(self) -> _F64:
        """Joint-space kinetic energy matrix (n, n)."""
    @property
    def J(self) -> _F64:
        """Task Jacobian (m, n)."""
    @property
    def Lambda(self) -> _F64:
        """Λ = (J A⁻¹ Jᵀ)⁻¹ (m, m)."""
    @property
    def Jbar(self) -> _F64:
        """J̄ = A⁻¹ Jᵀ Λ (n, m)."""
    @property
    def NT(self) -> _F64:
        """Nᵀ = I − Jᵀ J̄ᵀ (n, n)."""
    @property
    def b(self) -> _F64:
        """Coriolis and centrifugal torques (n,)."""
    @property
    def g(self) -> _F64:
        """Gravity torques (n,)."""
    @property
    def jdot_qdot(self) -> _F64:
        """J̇q̇ (m,)."""
    @property
    def mu(self) -> _F64:
        """μ = J̄ᵀ b − Λ J̇q̇ (m,)."""
    @property
    def p(self) -> _F64:
        """p = J̄ᵀ g (m,)."""
    def __reduce__(self) -> tuple[Any, ...]: ...

def _operational_space_result(n: int, m: int, buf: Sequence[float]) -> OperationalSpaceResult:
    """Rebuilds an `OperationalSpaceResult` from its pickle."""

@final
class MacroMiniResult:
    """The result of `MacroMini.analyze` (eigenvalues sorted largest first): each quantity as
    an attribute or a key (`r.ratios` or `r["ratios"]`); a read-only mapping (`dict(r)`,
    `r.keys()`, `**r` work). Pickles.
    """
    def __getitem__(self, key: str, /) -> Any: ...
    def __len__(self) -> int: ...
    def __repr__(self) -> str: ...
    def __contains__(self, key: object, /) -> bool: ...
    def __iter__(self) -> Iterator[str]: ...
    def keys(self) -> list[str]:
        """The keys, in order."""
    def values(self) -> list[Any]:
        """The values, in key order."""
    def items(self) -> list[tuple[str, Any]]:
        """`(key, value)` pairs, in key order."""
    def get(self, key: str, default: Any = None) -> Any:
        """The value of `key`, or `default` when there is no such key."""
    def to_dict(self) -> dict[str, Any]:
        """A plain dict of the values."""
    @property
    def lambda_o(self) -> _F64:
        """Λ_O of the whole (m×m)."""
    @property
    def lambda_m(self) -> _F64:
        """Λ_m(O) of the mini alone, in its base axes."""
    @property
    def lambda_m_world(self) -> _F64:
        """Ω Λ_m(O) Ωᵀ (world axes)."""
    @property
    def omega(self) -> _F64:
        """Ω (m×m)."""
    @property
    def v_shift(self) -> _F64:
        """V (6×6)."""
    @property
    def a_bar_c(self) -> _F64:
        """Ā_C (n×n)."""
    @property
    def lambda_bar_c(self) -> _F64:
        """Λ̄_C (m×m)."""
    @property
    def lambda_bar_c_norm(self) -> float:
        """‖Λ̄_C‖."""
    @property
    def eig_o(self) -> _F64:
        """λ_k(Λ_O)."""
    @property
    def eig_m(self) -> _F64:
        """λ_k(Λ_m(O))."""
    @property
    def ratios(self) -> _F64:
        """λ_k(Λ_O)/λ_k(Λ_m(O))."""
    @property
    def lower_bounds(self) -> _F64:
        """Theorem 1's lower bounds."""
    @property
    def eq5_residual(self) -> float:
        """Eq. 5 residual."""
    @property
    def a22_residual(self) -> float:
        """‖A₂₂ − A_m‖/‖A_m‖."""
    @property
    def eq1_residual(self) -> float:
        """Eq. 1 residual."""

@final
class MacroMini:
    """The macro/mini analysis of the paper's §3.

    >>> mm = opspace.MacroMini(model, frame="tool", split="mini_joint1")
    >>> r = mm.analyze(model.mid_range())
    >>> bool((r.ratios <= 1 + 1e-9).all())
    True
    """
    def __new__(
        cls,
        model: Model,
        frame: str,
        split: str,
        position_only: bool = False,
        offset: _ArrayLike | None = None,
        regularization: Regularization | None = None,
    ) -> MacroMini: ...
    def __repr__(self) -> str: ...
    @property
    def n_macro(self) -> int:
        """n_M."""
    @property
    def n_mini(self) -> int:
        """n_m."""
    def analyze(self, q: _ArrayLike) -> MacroMiniResult:
        """Every quantity of §3 at `q`."""
    def analyze_batch(
        self, qs: _ArrayLike, directions: _ArrayLike | None = None, on_singular: OnSingular = "raise"
    ) -> MacroMiniBatch:
        """The analysis of every row of `qs` (N, nq) at once, in parallel with the GIL
        released, four rows side by side (each row what `analyze` gives to rounding
        magnified by the conditions of A and of the two Λ, not bit for bit): a dict of
        arrays `ratios`, `lower_bounds`, `eig_o`, `eig_m` (N, m), `eq5_residual`,
        `lambda_bar_c_norm`, `a22_residual`, `singular` (N,) and, with `directions` (D, 3)
        world directions (nonzero, any length),
        `effective_masses` (N, D, 4): whole moving, whole pushed, mini moving, mini pushed
        (kg). `on_singular="raise"` names a singular row in a SingularError (the lowest,
        with any number of workers);
        `"nan"` fills its row with NaN and marks it in `singular`.
        """
    def effective_masses(self, direction: _ArrayLike) -> tuple[float, float, float, float]:
        """After `analyze`: `(whole_moving, whole_pushed, mini_moving, mini_pushed)` effective
        masses along the world direction.
        """
    def sample_theorem1(self, samples: int, seed: int = 1) -> Theorem1Statistics:
        """Theorem 1 over `samples` random configurations within the limits (seeded): a
        dict with `samples, analyzed, singular, min_ratio, max_ratio, min_margin,
        max_eq5_residual` and `ratio_stats` (per direction `k`: `min, median, max,
        share_bound_tight`). The same numbers as `opspace inertia --samples`.
        """

@final
class Controller:
    """The operational-space controller with dextrous dynamic coordination (paper §4):
    Γ = Jᵀ(Λ F* + μ + p) + Nᵀ Γ₀, with F* = ẍ_d + K_v (ẋ_d − ẋ) + K_p e.

    Units (SI): positions in m, rotations as 3×3 matrices, velocities [v (m/s); ω
    (rad/s)] and accelerations [m/s²; rad/s²] in world axes; the orientation error e is
    the rotation vector of R_d Rᵀ (rad). `gains` are natural frequencies ω (rad/s) of
    the decoupled unit-mass error dynamics, critically damped: K_p = ω² (1/s²),
    K_v = 2ω (1/s). The torques Γ are in N·m (N for prismatic joints). Null-space
    objective gains, for revolute joints (m for rad on prismatic ones): `add_dextrous`
    k_d of V = k_d Σ(qᵢ − midᵢ)² and `add_posture` k_p of V = ½k_p|q − q_ref|² in
    N·m/rad² (1/s² when mass_weighted), `add_damping` k_v of Γ = −k_v q̇ in N·m·s/rad
    (1/s when mass_weighted), `add_joint_limits` η of V = ½η(1/ρ − 1/ρ₀)² in N·m·rad²
    with `influence` ρ₀ in rad. Every setting can be changed between steps (`set_gains`,
    `set_objective_gain`, `set_posture_reference`, `set_regularization`).

    `limits=True` keeps the effort, velocity and position limits through a hierarchical
    QP (`active_constraints`, `level_residuals`, `fallback`; see `__init__`), and
    `gravity="full"` compensates gravity along the self-motions too. `gains` default
    (20, 20) rad/s.

    >>> ctl = opspace.Controller(model, "tool", gains=(15.0, 15.0))
    >>> ctl.add_dextrous(list(range(3, 9)), 100.0)
    >>> tau = ctl.step(q, v, position, rotation)
    """
    def __new__(
        cls,
        model: Model,
        frame: str,
        position_only: bool = False,
        offset: _ArrayLike | None = None,
        gains: tuple[float, float] = ...,
        projector: Projector = "consistent",
        regularization: Regularization | None = None,
        *,
        damping: float | None = None,
        limits: bool = False,
        limits_dt: float | None = None,
        braking: float | None = None,
        limits_margin: float | None = None,
        effort_limits: Mapping[str, float] | None = None,
        gravity: Literal["task", "full"] = "task",
    ) -> Controller: ...
    @property
    def active_constraints(self) -> list[tuple[str, str, str]]:
        """The limits the last step's torque touches, as `(kind, joint, side)`: kind
        "effort", "velocity" or "position", the joint's name, side "upper" or "lower"
        (empty without limits).
        """
    @property
    def level_residuals(self) -> tuple[float, float] | None:
        """The last step's residual of each QP level, `(‖J q̈ + J̇q̇ − F*‖, ‖q̈ − q̈₀‖_A)`:
        0 for level 1 when the task is met; None without limits.
        """
    @property
    def limits(self) -> bool:
        """`True` when the controller keeps the limits (`limits=True`)."""
    def fallback(self, q: _ArrayLike, v: _ArrayLike, kv: float = 1.0) -> _F64:
        """The fallback torque when a step cannot be computed (an InfeasibleError, a
        SingularError): gravity compensation plus joint damping, g(q) − kv q̇, clamped to
        the effort limits.
        """
    def add_dextrous(self, joints: Sequence[int | str], gain: float, mass_weighted: bool = False) -> None:
        """Adds the dextrous potential of Eq. 14 over `joints`: joint names, or velocity
        indices (`idx_v`); each a bounded one-axis joint.
        """
    def add_joint_limits(self, gain: float, influence: float) -> None:
        """Adds joint-limit avoidance (acting within `influence` of a limit)."""
    def add_damping(self, gain: float, mass_weighted: bool = True) -> None:
        """Adds joint damping −k q̇ (−k A q̇ when mass_weighted)."""
    def add_posture(self, reference: _ArrayLike, gain: float) -> None:
        """Adds attraction to a posture: `reference` is a configuration (length `nq`);
        only one-axis joints are attracted (a continuous joint along the shortest angle).
        """
    def monitor_joints(self, joints: Sequence[int | str]) -> None:
        """Joints whose distance to mid-range the diagnostics report: joint names, or
        velocity indices (`idx_v`); each a bounded one-axis joint.
        """
    def set_gains(self, position: float, orientation: float) -> None:
        """Changes the task gains between steps: natural frequencies (rad/s) of the position
        and orientation errors, critically damped (K_p = ω², K_v = 2ω). No allocation on
        the Rust side.
        """
    def set_objective_gain(self, index: int, gain: float) -> None:
        """Changes the gain of null-space objective `index` (in the order they were added)."""
    def set_posture_reference(self, index: int, reference: _ArrayLike) -> None:
        """Changes the reference configuration (length `nq`) of posture objective `index`."""
    def set_regularization(self, regularization: Regularization | None = None) -> None:
        """Changes how Λ is formed near singularities: None, ("damped", δ) or
        ("truncated", rel_tol), as `Model.task_inertia`'s `regularization`.
        """
    def step(
        self,
        q: _ArrayLike,
        v: _ArrayLike,
        position: _ArrayLike,
        rotation: _ArrayLike,
        velocity: _ArrayLike | None = None,
        acceleration: _ArrayLike | None = None,
        extra: _ArrayLike | None = None,
    ) -> _F64:
        """One control step: the joint torques Γ toward the target pose (and twist,
        acceleration `[v; ω]`, world axes); `extra` is added to Γ₀ before projection.
        """
    @property
    def diagnostics(self) -> Diagnostics:
        """Diagnostics of the last step (a `types.Diagnostics`: `d.position_error` or
        `d["position_error"]`).
        """

@final
class WholeBodyController:
    """The whole-body controller of a standing robot: one QP per step over the joint
    accelerations q̈ and the contact forces f,

      minimize Σ w_k ‖J_k q̈ + J̇_k q̇ − a*_k‖² + ε_q‖q̈‖² + ε_f‖f‖²
      subject to A q̈ + b + g = Sᵀτ + Σ J_cᵀ f (rows of the unactuated coordinates),
      J_c q̈ + J̇_c q̇ = −k_c J_c q̇ for every active contact (k_c = 0 unless
      `set_contact_damping`), a point's force in its friction pyramid (4 faces inscribed
      in Coulomb's cone), a surface's wrench in the rectangle's contact wrench cone, the
      effort limits on τ and the velocity and position limits as acceleration bounds.

    `WholeBodyController(model, *, unactuated=None, actuated=None, effort_limits=None,
    limits_dt=None)`: `unactuated` / `actuated` change the default actuation (every
    coordinate but a free-flyer's) by joint or velocity-coordinate name (a name in
    both is refused); `effort_limits` overrides the model's by coordinate name;
    `limits_dt` (s, default 1e-3) is the control period the velocity and position
    bounds look ahead.

    `step(q, v)` returns the torque Sᵀτ (nv entries; exactly 0 on the unactuated
    coordinates). Tasks of priority 0 are solved first, priority 1 after, keeping them;
    frame and centre-of-mass tasks need a target before the first step. Contacts are
    declared with `add_point_contact` / `add_surface_contact` and switched off and on
    between steps with `set_contact_active` (a foot lifted) without reallocating. After
    a failed step the accelerations, wrenches and task errors are NaN. Units SI; forces
    and wrenches `[f; τ]` in world axes at the contact point. Not picklable (rebuild it
    from its model and settings).

    >>> w = opspace.WholeBodyController(model)
    >>> w.add_surface_contact("left", "left_sole_link", 0.1, 0.06, friction=0.8)
    >>> w.add_com_task("com", kp=100.0, kv=20.0)
    >>> tau = w.step(q, v)
    """
    def __new__(
        cls,
        model: Model,
        *,
        unactuated: Sequence[str] | None = None,
        actuated: Sequence[str] | None = None,
        effort_limits: Mapping[str, float] | None = None,
        limits_dt: float | None = None,
    ) -> WholeBodyController: ...
    @property
    def actuated(self) -> list[str]:
        """The velocity coordinates with a motor, by name."""
    def selection_matrix(self) -> _F64:
        """The selection matrix S (n_a × nv): τ = S Γ."""
    def add_point_contact(
        self,
        name: str,
        frame: str,
        friction: float = 0.8,
        offset: _ArrayLike | None = None,
        normal: _ArrayLike | None = None,
        min_normal_force: float = 0.0,
        max_normal_force: float = ...,
    ) -> None:
        """Declares a point contact on `frame` (at `offset` in it) against a surface of world
        normal `normal` (default +z), friction μ, normal force within
        [min_normal_force, max_normal_force] N.
        """
    def add_surface_contact(
        self,
        name: str,
        frame: str,
        half_length: float,
        half_width: float,
        friction: float = 0.8,
        offset: _ArrayLike | None = None,
        min_normal_force: float = 0.0,
        max_normal_force: float = ...,
    ) -> None:
        """Declares a surface contact: the rectangle 2·half_length × 2·half_width in
        `frame`'s x–y plane centred at `offset`, normal the frame's z axis (a sole), its
        force a wrench in the rectangle's contact wrench cone (centre of pressure inside).
        """
    def remove_contact(self, name: str) -> None:
        """Removes a declared contact."""
    def set_contact_active(self, name: str, active: bool) -> None:
        """Switches a declared contact off (a foot lifted: its forces are 0) or on again."""
    @property
    def contacts(self) -> dict[str, bool]:
        """The declared contacts: name → whether active."""
    def add_frame_task(
        self,
        name: str,
        frame: str,
        position_only: bool = False,
        offset: _ArrayLike | None = None,
        gains: tuple[float, float] = ...,
        weight: float = 1.0,
        priority: int = 0,
    ) -> None:
        """Adds a task on `frame`'s pose (or position only), PD `gains` (natural
        frequencies ω of position and orientation, critically damped: K_p = ω²,
        K_v = 2ω), `weight` in (0, 1e8], `priority` 0 or 1.
        """
    def set_frame_target(
        self,
        name: str,
        position: _ArrayLike,
        rotation: _ArrayLike | None = None,
        velocity: _ArrayLike | None = None,
        acceleration: _ArrayLike | None = None,
    ) -> None:
        """Sets a frame task's target pose (rotation default identity), twist and
        acceleration ([v; ω], world axes).
        """
    def add_com_task(
        self, name: str, kp: float = 100.0, kv: float = 20.0, weight: float = 1.0, priority: int = 0
    ) -> None:
        """Adds a centre-of-mass task with PD gains K_p (1/s²), K_v (1/s)."""
    def set_com_target(
        self,
        name: str,
        position: _ArrayLike,
        velocity: _ArrayLike | None = None,
        acceleration: _ArrayLike | None = None,
    ) -> None:
        """Sets a centre-of-mass task's target position (and velocity, acceleration)."""
    def add_angular_momentum_task(
        self, name: str, kv: float = 10.0, weight: float = 1.0, priority: int = 0
    ) -> None:
        """Adds a centroidal angular-momentum task: its rate is asked to be K_v (k_d − k)."""
    def add_posture_task(
        self,
        name: str,
        reference: _ArrayLike,
        kp: float = 10.0,
        kv: float = 6.0,
        weight: float = 1e-3,
        priority: int = 0,
    ) -> None:
        """Adds a posture task on every actuated one-axis joint toward the configuration
        `reference` (nq entries), PD gains K_p, K_v.
        """
    def set_posture_reference(self, name: str, reference: _ArrayLike) -> None:
        """Sets a posture task's reference configuration (nq entries)."""
    def set_task_weight(self, name: str, weight: float) -> None:
        """Sets a task's weight."""
    def set_task_gains(self, name: str, kp: float, kv: float) -> None:
        """Sets a task's PD gains as K_p (1/s²) and K_v (1/s) themselves (a frame task's
        position and orientation alike; `add_frame_task`'s `gains` are natural
        frequencies ω, K_p = ω², K_v = 2ω).
        """
    def set_contact_damping(self, kc: float) -> None:
        """Sets K_c ≥ 0 (1/s): active contacts are asked J_c q̈ + J̇_c q̇ = −K_c J_c q̇
        (default 0).
        """
    def set_angular_momentum_target(self, name: str, k: _ArrayLike) -> None:
        """Sets an angular-momentum task's desired centroidal angular momentum (kg·m²/s,
        world axes; default 0).
        """
    def remove_task(self, name: str) -> None:
        """Removes a task."""
    @property
    def tasks(self) -> list[str]:
        """The tasks' names, in the order they were added."""
    def set_regularization(self, acceleration: float, force: float) -> None:
        """Sets the regularization ε_q (on ‖q̈‖², default 1e-6) and ε_f (on ‖f‖², N⁻²,
        default 1e-8), each in [1e-12, 1]. ε_f biases the centre of mass's acceleration
        by about −ε_f M² g / w_com.
        """
    def step(self, q: _ArrayLike, v: _ArrayLike) -> _F64:
        """One control step at (q, v): the torque Sᵀτ (nv entries, 0 on unactuated
        coordinates).
        """
    @property
    def acceleration(self) -> _F64:
        """The last step's joint accelerations q̈ (nv)."""
    def contact_forces(self) -> dict[str, _F64]:
        """The last step's contact wrenches: name → [f; τ] (6,) at the contact point, world
        axes (zeros when inactive).
        """
    def center_of_pressure(self, name: str) -> tuple[float, float] | None:
        """The last step's centre of pressure of a surface contact, (x, y) in its frame
        relative to its centre; None for a point contact or without normal force.
        """
    def task_error(self, name: str) -> float:
        """The last step's error norm of a task (m, rad, kg·m²/s; NaN before a step)."""

@final
class PriorityController:
    """Tasks in a strict priority hierarchy (Khatib; Sentis & Khatib): `levels` lists, from
    the highest priority down, the frames of each level (stacked at equal priority).
    Level k acts in the dynamically consistent null space of the levels above: its
    torques cause no acceleration of their coordinates, and it gets its own commanded
    acceleration in the directions they leave free (a blocked direction gets no force).
    The null-space objectives (`add_damping`, `add_posture`) act below every level.

    `position_only`: one flag for all, or one per level; `gains`: natural frequencies
    (rad/s) of position and orientation, critically damped (K_p = ω², K_v = 2ω), one
    pair for all or one per level. `step` takes one target position (m, world) and
    rotation (3×3) per frame, levels in order, and returns Γ (N·m).

    >>> ctl = opspace.PriorityController(model, [["tool"], ["mini_link3"]], position_only=[False, True])
    >>> tau = ctl.step(q, v, [p_tool, p_link], [R_tool, np.eye(3)])
    """
    def __new__(
        cls,
        model: Model,
        levels: Sequence[Sequence[str]],
        position_only: bool | Sequence[bool] | None = None,
        gains: tuple[float, float] | Sequence[tuple[float, float]] | None = None,
    ) -> PriorityController: ...
    def add_damping(self, gain: float, mass_weighted: bool = True) -> None:
        """Adds joint damping −k q̇ (−k A q̇ when mass_weighted) below every level."""
    def add_posture(self, reference: _ArrayLike, gain: float) -> None:
        """Adds attraction to a posture (`reference` a configuration of length `nq`; k_p in
        N·m/rad²) below every level.
        """
    def set_lower_regularization(self, regularization: Regularization) -> None:
        """How the lower levels' Λ is formed: ("truncated", rel_tol) (the default, 1e-9:
        blocked directions get no force) or ("damped", δ).
        """
    def set_gains(self, level: int, position: float, orientation: float) -> None:
        """Changes the gains of level `level` between steps (natural frequencies, rad/s)."""
    @property
    def levels(self) -> int:
        """Number of levels."""
    def errors(self, level: int) -> tuple[float, float]:
        """Largest position (m) and orientation (rad) error of level `level`'s frames at the
        last step.
        """
    def prioritized_jacobian(self, level: int) -> _F64:
        """`J_{k|<k}` of the last step: level k's Jacobian restricted to what the levels
        above leave free.
        """
    def step(
        self, q: _ArrayLike, v: _ArrayLike, positions: Sequence[_ArrayLike], rotations: Sequence[_ArrayLike]
    ) -> _F64:
        """One step: one target `positions[i]` (m, world) and `rotations[i]` (3×3) per frame,
        levels in order (the rotation is ignored by position-only levels); returns Γ.
        """

@final
class Testbed:
    """The rapier testbed: the same model simulated under joint torques."""
    def __new__(
        cls,
        model: Model,
        dt: float = 1e-3,
        limits: bool = False,
        ground: bool = False,
        ground_height: float = 0.0,
        friction: float = 0.8,
        restitution: float = 0.0,
        contact_links: list[str] | None = None,
        self_collisions: bool = False,
        mesh_dirs: list[str | PathLike[str]] | None = None,
        shapes: Sequence[tuple[str, str, Sequence[float], Sequence[float] | None]] | None = None,
        joint_dynamics: bool = False,
    ) -> Testbed: ...
    def contact_forces(self) -> list[dict[str, Any]]:
        """The contact force on each colliding link as of the last step: a list of dicts
        `link`, `frame` (index), `force` (world, N), `normal_force` (N),
        `tangential_force` (world, N), `center_of_pressure` (world, m), `torque` (about
        the centre of pressure, N·m), `points`; empty without a ground.
        """
    def frame_pose(self, frame: str) -> _F64:
        """(4, 4) homogeneous world pose of frame (link) `frame` at the current state."""
    @property
    def contact_warnings(self) -> list[str]:
        """What the collision shapes could not be made of (a mesh not found or not read),
        one sentence each naming the link (also issued as `ModelWarning`s).
        """
    def set_state(self, q: _ArrayLike, v: _ArrayLike) -> None:
        """Sets joint positions (length `nq`) and velocities (length `nv`; child-frame
        twists for free-flyer and planar joints, angular velocities for spherical ones, as
        everywhere).
        """
    def step(self, tau: _ArrayLike) -> None:
        """One step under joint torques (length `nv`)."""
    @property
    def q(self) -> _F64:
        """Joint positions (length `nq`)."""
    @property
    def v(self) -> _F64:
        """Joint velocities (length `nv`)."""
    @property
    def qd(self) -> _F64:
        """Deprecated: the joint velocities `v` (the old spelling)."""
    @property
    def time(self) -> float:
        """Simulated time."""
    @property
    def dt(self) -> float:
        """The time step."""
    def __reduce__(self) -> tuple[Any, ...]: ...

def _testbed_from_state(
    model: Model,
    dt: float,
    limits: bool,
    q: _ArrayLike,
    v: _ArrayLike,
    time: float,
    contacts: tuple[bool, float, float, float, list[str] | None, bool, list[str | PathLike[str]]] | None = None,
    shapes: Sequence[tuple[str, str, Sequence[float], Sequence[float] | None]] | None = None,
    joint_dynamics: bool = False,
) -> Testbed:
    """A testbed from its pickle: the model, the options and the state."""

def scenario_dynamic_consistency(
    model: Model, frame: str, duration: float = 2.0, amplitude: float = 2.0, dt: float = 1e-3
) -> Scenario:
    """Testbed scenario 1: null-space torques through Nᵀ against I − JᵀJ⁺ᵀ while the end
    effector follows a circle (see `opspace::sim::scenarios::dynamic_consistency`).
    """
def scenario_dextrous_coordination(
    model: Model, frame: str, first_mini_joint: str, displacement: _ArrayLike, duration: float = 3.0, k_d: float = 100.0
) -> Scenario:
    """Testbed scenario 2: dextrous coordination along a line, with and without V_dextrous."""
def scenario_effective_mass(model: Model, frame: str, first_mini_joint: str, q: _ArrayLike) -> Scenario:
    """Testbed scenario 3: effective mass measured by pushing, against the predictions."""
def scenario_prismatic_sweep(
    model: Model, frame: str, first_mini_joint: str, factors: Sequence[float], macro_prefix: str = "macro_"
) -> Scenario:
    """Testbed scenario 4: the six-prismatic structure with its macro links' masses and
    inertias (links named `macro_prefix…`) scaled by each factor: measured effective
    masses against the mini's.
    """
def scenario_mobile(
    model: Model,
    frame: str = "tool",
    first_mini_joint: str = "panda_joint1",
    q: _ArrayLike | None = None,
    macro_armature: float = 100.0,
) -> Scenario:
    """Testbed scenario 6: a mobile manipulator (`robots/mobile_panda.urdf`: a planar base,
    a lifting torso, the Panda). The tool's effective mass measured by pushing in rapier
    against the arm alone and the base pushed with the arm locked, without and with
    `macro_armature` (kg, kg·m²) on every macro axis; Theorem 1's ratios of the pose task.
    `q` of length `nq` (default: the mid-range configuration).
    """
def stacked_macro_mini(
    model: Model,
    q: _ArrayLike,
    frames: Sequence[str],
    split: str,
    position_only: bool = False,
    regularization: Regularization | None = None,
) -> StackedMacroMini:
    """The macro/mini analysis of several operational points at once (the tasks stacked:
    `m = Σ mᵢ`, each a pose, or a position with `position_only`) under one split whose
    mini carries every frame: a dict with `lambda_o`, `lambda_m` (mini base axes),
    `lambda_m_world`, `omega`, `lambda_bar_c`, `eig_o`, `eig_m`, `ratios`,
    `lower_bounds` (Theorem 1, largest eigenvalue first), `lambda_bar_c_norm`,
    `eq5_residual`, `a22_residual`. `q` has length `nq`. `regularization`: of both
    Λ_O and Λ_m, None or `("damped", δ)`, as `MacroMini`'s.
    """
def solve_qp(
    hessian: _ArrayLike,
    linear: _ArrayLike,
    inequalities: tuple[_ArrayLike, _ArrayLike] | None = None,
    equalities: tuple[_ArrayLike, _ArrayLike] | None = None,
) -> tuple[_F64, list[int]]:
    """Minimizes ½ xᵀHx + cᵀx subject to E x = e and C x ≥ d, with H symmetric positive
    definite (its lower triangle is read): the dual active-set method of Goldfarb and
    Idnani, as the controller's limits solve it. `equalities` and `inequalities` are
    pairs `(E, e)`, `(C, d)` (or None). Returns `(x, active)`: the minimizer and the
    indices of the inequality rows active at it. An infeasible problem raises
    InfeasibleError naming the inequality row that cannot be met; an H that is not
    positive definite, SingularError.
    """
def mjcf_visual_geoms(
    path: Union[str, PathLike[str]], includes: Literal["model_folder", "anywhere", "refuse"] = "model_folder"
) -> list[VisualGeom]:
    """Every geom of every body of the MJCF file at `path`, in the document's order, each a
    `VisualGeom`: `name` (or None), `frame` (the body's frame name in the model loaded
    from the file, "world" for the world's geoms), `kind` ("plane", "sphere", "capsule",
    "ellipsoid", "cylinder", "box", "mesh", "hfield", "sdf"), `size` (MJCF's, a
    `fromto`'s half-length folded in), `rot` and `pos` (the pose in the frame, the
    `<frame>`s around the geom composed), for a mesh `mesh` (the asset's name), `file`
    (the compiler's `meshdir` under the file's folder and the asset's file, or None with
    the reason in `unavailable`) and `scale`, `rgba` (the geom's, or its material's as
    MuJoCo chooses), `group` and `collides` (contype or conaffinity not 0). `includes`
    as for `Model.from_mjcf`.
    """
def vector_kernels() -> bool:
    """`True` when this process runs the vector kernels (the single calls' AVX2 sweeps and
    the batches' four configurations side by side): an x86-64 CPU with AVX2 and FMA, and
    `OPSPACE_SIMD` not `0` when opspace was imported. Results agree with the scalar code
    to rounding either way.
    """
def contact_macro_mini(
    model: Model,
    q: _ArrayLike,
    frame: str,
    first_mini_joint: str,
    contacts: Sequence[tuple[str, str]],
    position_only: bool = False,
    offset: _ArrayLike | None = None,
) -> dict[str, Any]:
    """The macro/mini analysis with contacts held (a standing robot's hand, its feet on the
    ground): `Λ_c = (J A_c⁻¹ Jᵀ)⁻¹` with `A_c⁻¹ = A⁻¹ − A⁻¹J_cᵀ(J_c A⁻¹ J_cᵀ)⁻¹J_c A⁻¹`,
    the mini's `Λ_m` (the subtree of `first_mini_joint`), `Λ̄_C = J(A_c⁻¹ −
    diag(0, A₂₂⁻¹))Jᵀ` and Theorem 1's ratios and lower bounds. `contacts`: (frame,
    "point" | "surface") pairs, held by 3 or 6 rows. Returns a dict: `lambda_c`,
    `lambda_o` (without contacts), `lambda_m`, `lambda_bar_c`, `a_c_inv`, `eig_c`,
    `eig_m`, `ratios`, `lower_bounds`, `lambda_bar_c_norm`, `eq5_residual`.
    """

def scenario_standing(
    model: Model, stance: str = "talos", duration: float | None = None
) -> Scenario:
    """Testbed scenario 8: a floating robot standing on the rapier ground under the
    whole-body controller (`WholeBodyController`) for `duration` s (default the preset's;
    the motion goes out and back once over the run, so a shorter run is a faster one).
    `stance` names the preset: "talos" (both feet, the left hand reaching 20 cm forward
    and back over 10 s; load Talos with `floating_base=True` and its grippers locked,
    `locked_joints` of every `gripper_*` joint), "solo" (Solo-12 on four point feet
    shifting its trunk 5 cm sideways over 4 s, `floating_base=True`) or "mobile" (the
    mobile Panda reaching on its actuated planar base). The summary gives the tracking
    error, the foot slip and sinking, the centre of mass's margin in the support polygon,
    the friction the testbed measured relative to μ, the peak |τ|/τ_max and the largest
    torque on an unactuated coordinate.
    """

def scenario_limits(
    model: Model,
    frame: str = "tool",
    first_mini_joint: str | None = None,
    step: tuple[float, float, float] = ...,
    omega: float = 40.0,
    duration: float = 2.0,
    dt: float = 1e-3,
    margin: float = 0.005,
) -> Scenario:
    """Testbed scenario 7: an aggressive step of `frame` by `step` (m, world axes) at
    natural frequency `omega` (rad/s), in rapier with the joint limits not enforced: the
    paper's law with its torques clipped to the effort limits ("clipped") against the
    controller's QP within the effort, velocity and position limits ("qp", with the
    limits tightened by `margin` for rapier); both with a mass-weighted posture (10) and
    damping (5) objective and Λ damped (δ = 1e-3). The summary counts the steps beyond
    each limit and, with `first_mini_joint` (default: "mini_joint1" when the model has
    it, else none), the macro's and the mini's mean |τ|/τ_max.
    """
def scenario_priority(
    model: Model, frame: str = "tool", secondary: str = "mini_link3", duration: float = 2.0, dt: float = 1e-3
) -> Scenario:
    """Testbed scenario 5: a task hierarchy (the tool's pose, then `secondary`'s pose,
    unreachable with the tool held) against the same two tasks at equal priority.
    """
def _internal_panic_for_tests() -> None:
    """A deliberate panic inside an entry point, for the test that no panic reaches Python
    as `PanicException`.
    """
def _macro_mini_result(state: Mapping[str, Any]) -> MacroMiniResult:
    """A `MacroMiniResult` from the fields its pickle holds."""
def _controller(model: Model, args: tuple[Any, ...], steps: Sequence[tuple[str, Sequence[int], Sequence[float], bool]]) -> Controller:
    """A `Controller` from what its pickle holds: the constructor's arguments and the
    configuring calls, replayed in order.
    """
def _model_from_recipe(
    text: str,
    locked: Mapping[str, float],
    mimic: str,
    base: str | bool,
    inertia: str,
    edits: Sequence[tuple[Any, ...]],
    keep: Sequence[str] | None = None,
    format: str = "urdf",
    folder: str | None = None,
    links: Sequence[tuple[str, tuple[float, Sequence[float], Sequence[float]] | None]] | None = None,
) -> Model:
    """A model from its pickle: the model text, the options, the edits and the format.
    `base` is `"fixed"`, `"floating"` or `"planar"` (a pickle made before the planar
    base has `floating_base`'s bool there, and no `keep`).
    """
def _priority_controller(
    model: Model,
    levels: Sequence[Sequence[str]],
    position_only: Sequence[bool],
    gains: Sequence[tuple[float, float]],
    lower: tuple[str, float] | None,
    objectives: Sequence[tuple[str, Sequence[float], bool]],
) -> PriorityController:
    """A `PriorityController` from its pickle."""
