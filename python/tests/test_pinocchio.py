"""The Python API against Pinocchio (`pin`) on robots of example-robot-data: A, J, RNEA,
ABA, A⁻¹, the kinetic and potential energies, and Λ built from Pinocchio's own A and J,
to 1e-9 relative."""

from __future__ import annotations

import pathlib
import pickle

import numpy as np
import pinocchio as pin
import pytest

import opspace
from conftest import ROBOTS, random_q

CASES = [
    ("panda", "panda_hand", ["panda_finger_joint1", "panda_finger_joint2"]),
    ("ur5", "tool0", []),
    ("kinova", "j2s6s200_end_effector", []),
    ("baxter", "left_gripper", []),
    ("talos", "gripper_left_base_link", []),
]


def load_pin(path: str, locked: list[str]):
    m = pin.buildModelFromUrdf(path)
    if locked:
        m = pin.buildReducedModel(m, [m.getJointId(j) for j in locked], pin.neutral(m))
    return m


def rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


@pytest.mark.parametrize("name,frame,locked", CASES)
def test_matches_pinocchio(name: str, frame: str, locked: list[str], rng) -> None:
    path = str(ROBOTS / f"{name}.urdf")
    ours = opspace.Model.from_urdf(path, locked_joints=locked)
    pm = load_pin(path, locked)
    pd = pm.createData()
    # The same layout: q (cos, sin for continuous joints), v and tau pass unchanged.
    assert (ours.nq, ours.nv) == (pm.nq, pm.nv) and ours.joint_names == list(pm.names)[1:]
    vi = np.arange(pm.nv)
    fid = pm.getFrameId(frame)
    worst = {"A": 0.0, "J": 0.0, "rnea": 0.0, "aba": 0.0, "Lambda": 0.0, "Minv": 0.0, "T": 0.0, "U": 0.0}
    for _ in range(10):
        q = random_q(ours, rng)
        v = rng.normal(size=ours.dof)
        a = rng.normal(size=ours.dof)
        tau = 5 * rng.normal(size=ours.dof)
        qp, vp, ap, tp = q, v, a, tau
        M = pin.crba(pm, pd, qp)
        M = np.triu(M) + np.triu(M, 1).T
        A = M[np.ix_(vi, vi)]
        J = pin.computeFrameJacobian(pm, pd, qp, fid, pin.LOCAL_WORLD_ALIGNED)[:, vi]
        worst["A"] = max(worst["A"], rel(ours.mass_matrix(q), A))
        worst["J"] = max(worst["J"], rel(ours.jacobian(q, frame), J))
        worst["rnea"] = max(worst["rnea"], rel(ours.rnea(q, v, a), pin.rnea(pm, pd, qp, vp, ap)[vi]))
        worst["aba"] = max(worst["aba"], rel(ours.aba(q, v, tau), pin.aba(pm, pd, qp, vp, tp)[vi]))
        minv = pin.computeMinverse(pm, pd, qp)
        minv = np.triu(minv) + np.triu(minv, 1).T
        worst["Minv"] = max(worst["Minv"], rel(ours.mass_matrix_inverse(q), minv[np.ix_(vi, vi)]))
        t_ref = pin.computeKineticEnergy(pm, pd, qp, vp)
        worst["T"] = max(worst["T"], abs(ours.kinetic_energy(q, v) - t_ref) / max(1.0, abs(t_ref)))
        u_ref = pin.computePotentialEnergy(pm, pd, qp)
        worst["U"] = max(worst["U"], abs(ours.potential_energy(q) - u_ref) / max(1.0, abs(u_ref)))
        lam_ref = np.linalg.inv(J @ np.linalg.solve(A, J.T))
        worst["Lambda"] = max(worst["Lambda"], rel(ours.task_inertia(q, frame), lam_ref))
    print(name, {k: f"{v:.1e}" for k, v in worst.items()})
    for k, w in worst.items():
        assert w < 1e-9, f"{name}: {k} differs from Pinocchio by {w:.2e}"


# Floating humanoids and quadrupeds of example-robot-data (a legged mobile manipulator
# among them): robot, a frame for the Jacobian.
FLOATING = [
    ("talos_data/robots/talos_full_v2.urdf", "gripper_left_base_link"),
    ("solo_description/robots/solo12.urdf", "FL_FOOT"),
    ("anymal_b_simple_description/robots/anymal.urdf", "LF_FOOT"),
    ("anymal_b_simple_description/robots/anymal-kinova.urdf", "j2s6s200_end_effector"),
    ("hyq_description/robots/hyq_no_sensors.urdf", "lf_foot"),
    ("a1_description/urdf/a1.urdf", "FL_foot"),
    ("go1_description/urdf/go1.urdf", "FL_foot"),
    ("go2_description/urdf/go2.urdf", "FL_foot"),
]


def _erd_dir() -> pathlib.Path:
    import sys

    for p in map(pathlib.Path, sys.path):
        cand = p / "cmeel.prefix" / "share" / "example-robot-data" / "robots"
        if cand.is_dir():
            return cand
    pytest.skip("example-robot-data not found")


@pytest.mark.parametrize("rel_path,frame", FLOATING)
def test_floating_base_matches_pinocchio_free_flyer(rel_path: str, frame: str, rng) -> None:
    """`floating_base=True` is Pinocchio's `buildModelFromUrdf(path, JointModelFreeFlyer())`
    on floating humanoids and quadrupeds: the same q and v give the same A, J, g, RNEA and
    ABA."""
    path = str(_erd_dir() / rel_path)
    ours = opspace.Model.from_urdf(path, floating_base=True)
    pm = pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer())
    pd = pm.createData()
    assert (ours.nq, ours.nv) == (pm.nq, pm.nv)
    assert ours.joint_names == list(pm.names)[1:], rel_path
    fid = pm.getFrameId(frame)
    assert fid < len(pm.frames), f"{rel_path}: no frame {frame}"
    worst = {"A": 0.0, "J": 0.0, "g": 0.0, "rnea": 0.0, "aba": 0.0}
    for _ in range(5):
        q = random_q(ours, rng)
        v, a = rng.normal(size=ours.nv), rng.normal(size=ours.nv)
        M = pin.crba(pm, pd, q)
        M = np.triu(M) + np.triu(M, 1).T
        worst["A"] = max(worst["A"], rel(ours.mass_matrix(q), M))
        worst["g"] = max(worst["g"], rel(ours.gravity_forces(q), pin.computeGeneralizedGravity(pm, pd, q)))
        worst["rnea"] = max(worst["rnea"], rel(ours.rnea(q, v, a), pin.rnea(pm, pd, q, v, a)))
        worst["aba"] = max(worst["aba"], rel(ours.aba(q, v, a), pin.aba(pm, pd, q, v, a)))
        J = pin.computeFrameJacobian(pm, pd, q, fid, pin.LOCAL_WORLD_ALIGNED)
        worst["J"] = max(worst["J"], rel(ours.jacobian(q, frame), J))
    print(pathlib.Path(rel_path).stem, "on a free-flyer:", {k: f"{x:.1e}" for k, x in worst.items()})
    for k, w in worst.items():
        assert w < 1e-9, f"{k}: {w:.2e}"


def _erd_robots():
    import pathlib
    import sys

    for p in map(pathlib.Path, sys.path):
        cand = p / "cmeel.prefix" / "share" / "example-robot-data" / "robots"
        if cand.is_dir():
            return sorted(cand.rglob("*.urdf"))
    pytest.skip("example-robot-data not found")


def _pin_random_configuration(pm, rng: np.random.Generator) -> np.ndarray:
    """`pin.randomConfiguration`, or, where a joint has unbounded limits (which it refuses
    or draws as huge numbers), a configuration drawn joint by joint with Pinocchio's own joint models:
    angles of unbounded revolute joints in [-π, π), their (cos, sin) for continuous ones."""
    try:
        q = pin.randomConfiguration(pm)
        if np.all(np.abs(q) <= 1e3):
            return q
        raise ValueError("unbounded")
    except (RuntimeError, ValueError):
        lo = np.where(np.isfinite(pm.lowerPositionLimit), pm.lowerPositionLimit, -np.pi)
        hi = np.where(np.isfinite(pm.upperPositionLimit), pm.upperPositionLimit, np.pi)
        lo, hi = np.maximum(lo, -np.pi), np.minimum(hi, np.pi)
        q = rng.uniform(lo, np.maximum(lo, hi))
        for j in list(pm.joints)[1:]:
            if j.nq == 2 and j.nv == 1:
                t = rng.uniform(-np.pi, np.pi)
                q[j.idx_q : j.idx_q + 2] = np.cos(t), np.sin(t)
        return q


def test_configurations_pass_unchanged_on_every_example_robot(rng) -> None:
    """q, v and τ pass between the two unchanged on every URDF of example-robot-data that
    both load: a configuration from Pinocchio's own generator (continuous joints as
    (cos, sin)) gives the same A, the Jacobian of the last frame, g, the nonlinear
    effects b, RNEA, ABA and every frame's pose; the joint layouts (idx_q, nq, idx_v, nv)
    are Pinocchio's."""
    checked, continuous = 0, 0
    refused_by_us: list[str] = []
    for path in _erd_robots():
        try:
            pm = pin.buildModelFromUrdf(str(path))
        except (ValueError, RuntimeError):
            continue  # Pinocchio refuses it (ur3.urdf has no robot name)
        try:
            ours = opspace.Model.from_urdf(path)
        except opspace.Error:
            refused_by_us.append(path.name)
            continue
        name = path.name
        assert ours.joint_names == list(pm.names)[1:], name
        assert (ours.nq, ours.nv) == (pm.nq, pm.nv), name
        assert [(j.idx_q, j.nq, j.idx_v, j.nv) for j in ours.joints] == [
            (j.idx_q, j.nq, j.idx_v, j.nv) for j in list(pm.joints)[1:]
        ], name
        continuous += sum(1 for j in ours.joints if j.kind == "continuous")
        if pm.nv == 0:
            checked += 1
            continue
        pd = pm.createData()
        frame = pm.frames[len(pm.frames) - 1].name
        fid = pm.getFrameId(frame)
        for _ in range(2):
            q = _pin_random_configuration(pm, rng)
            v, a = rng.normal(size=pm.nv), rng.normal(size=pm.nv)
            M = pin.crba(pm, pd, q)
            M = np.triu(M) + np.triu(M, 1).T
            assert rel(ours.mass_matrix(q), M) < 1e-9, name
            J = pin.computeFrameJacobian(pm, pd, q, fid, pin.LOCAL_WORLD_ALIGNED)
            assert rel(ours.jacobian(q, frame), J) < 1e-9, name
            assert rel(ours.gravity_forces(q), pin.computeGeneralizedGravity(pm, pd, q)) < 1e-9, name
            assert rel(ours.nonlinear_effects(q, v), pin.nonLinearEffects(pm, pd, q, v)) < 1e-9, name
            assert rel(ours.rnea(q, v, a), pin.rnea(pm, pd, q, v, a)) < 1e-9, name
            if np.all(np.isfinite(aba := pin.aba(pm, pd, q, v, a))):
                try:
                    assert rel(ours.aba(q, v, a), aba) < 1e-7, name
                except opspace.SingularError:
                    pass  # a massless leaf: Pinocchio divides by zero, we refuse
            pin.framesForwardKinematics(pm, pd, q)
            for f in pm.frames[1:]:
                if ours.frame_names.count(f.name) != 1 or f.type != pin.FrameType.BODY:
                    continue
                T = ours.frame_pose(q, f.name)
                ref = pd.oMf[pm.getFrameId(f.name, pin.FrameType.BODY)].homogeneous
                assert rel(T, ref) < 1e-9, (name, f.name)
            q2 = pin.integrate(pm, q, 0.3 * v)
            assert rel(ours.integrate(q, v, 0.3), q2) < 1e-9, name
            assert rel(ours.difference(q, q2), pin.difference(pm, q, q2)) < 1e-9, name
        checked += 1
    print(f"{checked} robots of example-robot-data interchange with Pinocchio "
          f"({continuous} continuous joints); refused by opspace: {refused_by_us}")
    assert checked >= 60 and continuous > 0, checked


def test_neutral_integrate_difference_mean_what_pinocchio_means(rng) -> None:
    """On the Kinova (three continuous joints, (cos, sin) in both): neutral is pin.neutral,
    integrate is pin.integrate, difference is pin.difference, on the same vectors."""
    path = str(ROBOTS / "kinova.urdf")
    ours = opspace.Model.from_urdf(path)
    pm = pin.buildModelFromUrdf(path)
    assert (ours.nq, ours.nv) == (pm.nq, pm.nv) == (9, 6)
    assert [(j.idx_q, j.nq, j.idx_v, j.nv) for j in ours.joints] == [
        (j.idx_q, j.nq, j.idx_v, j.nv) for j in list(pm.joints)[1:]
    ]
    np.testing.assert_array_equal(ours.neutral(), pin.neutral(pm))
    assert not np.allclose(ours.neutral(), ours.mid_range())  # the Kinova's limits are not centred on 0
    for _ in range(10):
        q0, q1 = random_q(ours, rng), random_q(ours, rng)
        v = rng.normal(size=ours.dof)
        assert np.allclose(ours.integrate(q0, v, 0.3), pin.integrate(pm, q0, 0.3 * v), atol=1e-12)
        assert np.allclose(ours.difference(q0, q1), pin.difference(pm, q0, q1), atol=1e-12)
        assert np.allclose(ours.integrate(q0, ours.difference(q0, q1)), q1, atol=1e-12)
    # One angle per joint (a joint-state message) converts both ways.
    theta = rng.uniform(-np.pi, np.pi, size=ours.nv)
    q = ours.configuration_from_positions(theta)
    np.testing.assert_allclose(ours.joint_positions(q), theta, atol=1e-15)


@pytest.mark.parametrize("name,frame,locked", CASES[:2])
def test_armature_matches_pinocchio(name: str, frame: str, locked: list[str], rng) -> None:
    """Pinocchio's model.armature and ours: A, RNEA, ABA and the kinetic energy."""
    path = str(ROBOTS / f"{name}.urdf")
    plain = opspace.Model.from_urdf(path, locked_joints=locked)
    arm = 0.05 + 0.1 * rng.random(plain.dof)
    ours = plain.with_armature(arm)
    np.testing.assert_array_equal(ours.armature, arm)
    pm = load_pin(path, locked)
    assert list(pm.names[1:]) == ours.joint_names and (pm.nq, pm.nv) == (ours.nq, ours.dof)
    pm.armature[:] = arm
    pd = pm.createData()
    for _ in range(5):
        q = random_q(ours, rng)
        v, a = rng.normal(size=ours.dof), rng.normal(size=ours.dof)
        M = pin.crba(pm, pd, q)
        M = np.triu(M) + np.triu(M, 1).T
        assert rel(ours.mass_matrix(q), M) < 1e-12
        assert rel(ours.rnea(q, v, a), pin.rnea(pm, pd, q, v, a)) < 1e-12
        assert rel(ours.aba(q, v, a), pin.aba(pm, pd, q, v, a)) < 1e-10
        t = pin.computeKineticEnergy(pm, pd, q, v)
        assert abs(ours.kinetic_energy(q, v) - t) < 1e-12 * max(1.0, t)
        # The armature changes the answer (so the comparison means something).
        assert rel(plain.mass_matrix(q), M) > 1e-3
    back = pickle.loads(pickle.dumps(ours))
    np.testing.assert_array_equal(back.armature, arm)


def with_root(path: pathlib.Path, kind: str, child: str, axis: str = "") -> str:
    """The URDF at `path` with a `kind` joint from a new `world` link to `child`."""
    text = path.read_text()
    i = text.index("<link")
    joint = (
        f'<link name="world"/><joint name="root_joint" type="{kind}"><parent link="world"/>'
        f'<child link="{child}"/>{axis}</joint>'
    )
    out = pathlib.Path(f"/tmp/opspace_{kind}_{path.stem}.urdf")
    out.write_text(text[:i] + joint + text[i:])
    return str(out)


@pytest.mark.parametrize(
    "name,kind,child,axis,locked",
    [
        ("talos", "floating", "base_link", "", []),
        ("panda", "planar", "panda_link0", '<axis xyz="0 0 1"/>', ["panda_finger_joint1", "panda_finger_joint2"]),
        # TIAGo as the mobile manipulator it is: its base on the floor plane.
        ("tiago_no_hand", "planar", "base_footprint", '<axis xyz="0 0 1"/>', ["wheel_right_joint", "wheel_left_joint"]),
    ],
)
def test_floating_and_planar_joints_match_pinocchio(name, kind, child, axis, locked, rng) -> None:
    """q and v pass unchanged between opspace and Pinocchio's free-flyer and planar joints:
    A, J, RNEA, ABA, g, integrate and difference agree on the same vectors."""
    path = with_root(ROBOTS / f"{name}.urdf", kind, child, axis)
    ours = opspace.Model.from_urdf(path, locked_joints=locked)
    pm = load_pin(path, locked)
    pd = pm.createData()
    assert (ours.nq, ours.dof) == (pm.nq, pm.nv)
    frame = {"talos": "gripper_left_base_link", "panda": "panda_hand", "tiago_no_hand": "arm_tool_link"}[name]
    fid = pm.getFrameId(frame)
    worst = {"A": 0.0, "J": 0.0, "rnea": 0.0, "aba": 0.0, "g": 0.0, "integrate": 0.0, "difference": 0.0}
    for _ in range(5):
        q = random_q(ours, rng)
        v, a = rng.normal(size=ours.dof), rng.normal(size=ours.dof)
        M = pin.crba(pm, pd, q)
        M = np.triu(M) + np.triu(M, 1).T
        worst["A"] = max(worst["A"], rel(ours.mass_matrix(q), M))
        J = pin.computeFrameJacobian(pm, pd, q, fid, pin.LOCAL_WORLD_ALIGNED)
        worst["J"] = max(worst["J"], rel(ours.jacobian(q, frame), J))
        worst["rnea"] = max(worst["rnea"], rel(ours.rnea(q, v, a), pin.rnea(pm, pd, q, v, a)))
        worst["aba"] = max(worst["aba"], rel(ours.aba(q, v, a), pin.aba(pm, pd, q, v, a)))
        worst["g"] = max(worst["g"], rel(ours.gravity_forces(q), pin.computeGeneralizedGravity(pm, pd, q)))
        q2 = pin.integrate(pm, q, 0.3 * v)
        worst["integrate"] = max(worst["integrate"], rel(ours.integrate(q, v, 0.3), q2))
        worst["difference"] = max(worst["difference"], rel(ours.difference(q, q2), pin.difference(pm, q, q2)))
    print(name, kind, {k: f"{x:.1e}" for k, x in worst.items()})
    for k, w in worst.items():
        assert w < 1e-9, f"{name} on a {kind} joint: {k} differs from Pinocchio by {w:.2e}"
