"""Spherical (ball) joints against Pinocchio (`pin`): pybullet's humanoid
(`tests/fixtures/pybullet_humanoid/humanoid.urdf`, eight `type="spherical"` joints) and
random trees with ball joints. Pinocchio's URDF parser does not read `spherical`, so
its model is built here joint by joint (`JointModelSpherical`,
`JointModelRevoluteUnaligned`, ...) from the URDF text itself (`xml.etree`), not from
opspace's output. `q = [qx, qy, qz, qw]` and `v = ω` (child frame) pass unchanged.

Compared at random states, to 1e-12 relative (`max |a − b| / max(1, max |b|)`): the
pose of every frame, frame Jacobians (three references), `crba`, `rnea`,
`nonLinearEffects`, the gravity torques, `aba`, `integrate`, `difference`, the
centroidal momentum matrix and its bias, `J̇q̇`; and Λ of a humanoid hand against
`(J M⁻¹ Jᵀ)⁻¹` from Pinocchio's `M` and `J`. Then the hostile inputs.
"""

from __future__ import annotations

import math
import pathlib
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest

import opspace
from conftest import ROOT, random_q

HUMANOID = ROOT / "tests" / "fixtures" / "pybullet_humanoid" / "humanoid.urdf"
TOL = 1e-12


def rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / max(1.0, float(np.max(np.abs(b)))))


def _floats(s: str | None, default: list[float]) -> np.ndarray:
    return np.array([float(x) for x in s.split()]) if s else np.array(default)


def _origin(el: ET.Element | None) -> pin.SE3:
    """A URDF `<origin xyz rpy>` (R = Rz(y) Ry(p) Rx(r))."""
    if el is None:
        return pin.SE3.Identity()
    xyz = _floats(el.get("xyz"), [0.0, 0.0, 0.0])
    rpy = _floats(el.get("rpy"), [0.0, 0.0, 0.0])
    return pin.SE3(pin.rpy.rpyToMatrix(*rpy), xyz)


def _z_to(axis: np.ndarray) -> np.ndarray:
    """A rotation taking z to the unit vector `axis`."""
    z = np.array([0.0, 0.0, 1.0])
    c = float(z @ axis)
    if c < 0.0:
        # A half turn about x first (z → −z), then z to −axis.
        return _z_to(-axis) @ np.diag([1.0, -1.0, -1.0])
    w = np.cross(z, axis)
    wx = pin.skew(w)
    return np.eye(3) + wx + wx @ wx / (1.0 + c)


def _get(el: ET.Element, attr: str, path: str | None = None) -> str:
    """Attribute `attr` of `el` (or of its child at `path`), which must be there."""
    node = el.find(path) if path else el
    assert node is not None and node.get(attr) is not None, (el.get("name"), path, attr)
    return str(node.get(attr))


def pinocchio_from_urdf_text(text: str) -> pin.Model:
    """A `pin.Model` built by hand from URDF text: joints in depth-first pre-order from
    the root link, each link's children by joint name (Pinocchio's URDF order); a fixed
    joint's child merged into its parent's joint with its placement; one BODY frame per
    link, named as the link."""
    robot = ET.fromstring(text.replace("\0", ""))
    links = {_get(l, "name"): l for l in robot.findall("link")}
    joints = robot.findall("joint")
    children: dict[str, list[ET.Element]] = {}
    has_parent = set()
    for j in joints:
        children.setdefault(_get(j, "link", "parent"), []).append(j)
        has_parent.add(_get(j, "link", "child"))
    (root,) = [n for n in links if n not in has_parent]
    pm = pin.Model()
    pm.name = robot.get("name")

    def inertia(link: ET.Element) -> pin.Inertia | None:
        el = link.find("inertial")
        if el is None:
            return None
        o = _origin(el.find("origin"))
        c = [float(_get(el, k, "inertia")) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")]
        tensor = np.array([[c[0], c[1], c[2]], [c[1], c[3], c[4]], [c[2], c[4], c[5]]])
        mass = float(_get(el, "value", "mass"))
        return pin.Inertia(mass, o.translation, o.rotation @ tensor @ o.rotation.T)

    def add_link(name: str, joint_id: int, placement: pin.SE3, parent_frame: int) -> None:
        frame = pm.addFrame(pin.Frame(name, joint_id, parent_frame, placement, pin.FrameType.BODY))
        y = inertia(links[name])
        if y is not None and joint_id > 0:
            pm.appendBodyToJoint(joint_id, y, placement)
        for j in sorted(children.get(name, []), key=lambda j: _get(j, "name")):
            kind = _get(j, "type")
            o = _origin(j.find("origin"))
            child = _get(j, "link", "child")
            if kind == "fixed":
                add_link(child, joint_id, placement * o, frame)
                continue
            axis_el = j.find("axis")
            axis = _floats(axis_el.get("xyz") if axis_el is not None else None, [1.0, 0.0, 0.0])
            axis = axis / np.linalg.norm(axis)
            # Pinocchio's unbounded revolute joint turns about z only (its unaligned
            # variant takes no axis from Python): the joint frame is turned z → axis and
            # the child link placed back by the inverse turn.
            align = pin.SE3(_z_to(axis), np.zeros(3)) if kind == "continuous" else pin.SE3.Identity()
            jm = {
                "spherical": lambda: pin.JointModelSpherical(),
                "revolute": lambda: pin.JointModelRevoluteUnaligned(axis),
                "continuous": lambda: pin.JointModelRUBZ(),
                "prismatic": lambda: pin.JointModelPrismaticUnaligned(axis),
            }[kind]()
            jid = pm.addJoint(joint_id, jm, placement * o * align, _get(j, "name"))
            add_link(child, jid, align.inverse(), frame)

    add_link(root, 0, pin.SE3.Identity(), 0)
    return pm


def random_ball_tree_urdf(n: int, rng: np.random.Generator) -> str:
    """A random tree of `n` moving joints (about a third of them spherical, the others
    revolute, continuous or prismatic about random axes) with fixed links among them,
    random placements and physically valid inertias (a box's principal moments, rotated)."""
    links = ["base"]
    out = ['<robot name="random_ball_tree">', '<link name="base"/>']
    count = fixed = 0

    def vec(scale: float) -> str:
        return " ".join(f"{x:.17g}" for x in rng.uniform(-scale, scale, 3))

    while count < n:
        parent = links[int(rng.integers(len(links)))]
        is_fixed = rng.random() < 0.2
        if is_fixed:
            fixed += 1
            name = f"fixed{fixed}"
        else:
            count += 1
            name = f"link{count}"
        mass = rng.uniform(0.2, 3.0)
        a, b, c = rng.uniform(0.02, 0.3, 3)
        ixx, iyy, izz = (mass / 12 * (b * b + c * c), mass / 12 * (a * a + c * c), mass / 12 * (a * a + b * b))
        out.append(
            f'<link name="{name}"><inertial><origin xyz="{vec(0.2)}" rpy="{vec(3.0)}"/>'
            f'<mass value="{mass:.17g}"/><inertia ixx="{ixx:.17g}" ixy="0" ixz="0" iyy="{iyy:.17g}" iyz="0" izz="{izz:.17g}"/>'
            "</inertial></link>"
        )
        kind = "fixed" if is_fixed else ["spherical", "spherical", "revolute", "continuous", "prismatic"][int(rng.integers(5))]
        extra = ""
        if kind in ("revolute", "continuous", "prismatic"):
            extra += f'<axis xyz="{vec(1.0)}"/>'
        if kind == "continuous":
            extra += '<limit effort="10" velocity="5"/>'
        if kind == "revolute":
            extra += '<limit lower="-2.5" upper="2.5" effort="10" velocity="5"/>'
        if kind == "prismatic":
            extra += '<limit lower="-0.5" upper="0.5" effort="10" velocity="5"/>'
        out.append(
            f'<joint name="j_{name}" type="{kind}"><parent link="{parent}"/><child link="{name}"/>'
            f'<origin xyz="{vec(0.4)}" rpy="{vec(3.0)}"/>{extra}</joint>'
        )
        links.append(name)
    out.append("</robot>")
    return "\n".join(out)


def models():
    text = HUMANOID.read_text()
    yield "humanoid", opspace.Model.from_urdf(HUMANOID), pinocchio_from_urdf_text(text)
    rng = np.random.default_rng(5)
    for n in (6, 15):
        text = random_ball_tree_urdf(n, rng)
        yield f"random_ball_tree_{n}", opspace.Model.from_urdf_string(text), pinocchio_from_urdf_text(text)


CASES = list(models())


def test_the_models_have_ball_joints_among_others() -> None:
    for name, ours, pm in CASES:
        kinds = {j.kind for j in ours.joints}
        assert "spherical" in kinds and len(kinds) > 1, (name, kinds)
        balls = [j for j in ours.joints if j.kind == "spherical"]
        assert all((j.nq, j.nv) == (4, 3) for j in balls)
        assert ours.joint_names == list(pm.names)[1:], name
        assert (ours.nq, ours.nv) == (pm.nq, pm.nv), name
        # The same coordinates: Pinocchio's idx_q and idx_v of every joint.
        for j, pj in zip(ours.joints, list(pm.joints)[1:]):
            assert (j.idx_q, j.nq, j.idx_v, j.nv) == (pj.idx_q, pj.nq, pj.idx_v, pj.nv), (name, j.name)
    humanoid = CASES[0][1]
    assert sum(j.kind == "spherical" for j in humanoid.joints) == 8
    assert humanoid.velocity_names[:3] == ["chest.wx", "chest.wy", "chest.wz"]
    assert humanoid.configuration_names[:4] == ["chest.qx", "chest.qy", "chest.qz", "chest.qw"]


@pytest.mark.parametrize("name,ours,pm", CASES, ids=[c[0] for c in CASES])
def test_every_algorithm_matches_pinocchio(name: str, ours, pm, rng) -> None:
    pd = pm.createData()
    assert np.allclose(ours.gravity_vector, pm.gravity.linear, rtol=0, atol=0)
    frames = [f for f in ours.frame_names if pm.existFrame(f)]
    assert len(frames) == len(ours.frame_names), set(ours.frame_names) - set(frames)
    worst: dict[str, float] = {}

    def record(key: str, a, b) -> None:
        worst[key] = max(worst.get(key, 0.0), rel(a, b))

    refs = {"world_aligned": pin.LOCAL_WORLD_ALIGNED, "local": pin.LOCAL, "world": pin.WORLD}
    for _ in range(10):
        q = random_q(ours, rng)
        v, a = rng.normal(size=ours.nv), rng.normal(size=ours.nv)
        tau = 5 * rng.normal(size=ours.nv)
        pin.framesForwardKinematics(pm, pd, q)
        for f in frames:
            record("frame poses", ours.frame_pose(q, f), pd.oMf[pm.getFrameId(f)].homogeneous)
        pin.computeJointJacobians(pm, pd, q)
        for f in frames:
            fid = pm.getFrameId(f)
            for r, pr in refs.items():
                record("frame Jacobians", ours.jacobian(q, f, reference=r), pin.getFrameJacobian(pm, pd, fid, pr))
        M = pin.crba(pm, pd, q)
        M = np.triu(M) + np.triu(M, 1).T
        record("crba", ours.mass_matrix(q), M)
        record("rnea", ours.rnea(q, v, a), pin.rnea(pm, pd, q, v, a))
        record("nonLinearEffects", ours.nonlinear_effects(q, v), pin.nonLinearEffects(pm, pd, q, v))
        record("gravity", ours.gravity_forces(q), pin.computeGeneralizedGravity(pm, pd, q))
        record("aba", ours.aba(q, v, tau), pin.aba(pm, pd, q, v, tau))
        for dt in (0.3, 1.0):
            q2 = pin.integrate(pm, q, dt * v)
            record("integrate", ours.integrate(q, v, dt), q2)
            record("difference", ours.difference(q, q2), pin.difference(pm, q, q2))
        q3 = random_q(ours, rng)
        record("difference", ours.difference(q, q3), pin.difference(pm, q, q3))
        record("centroidal momentum matrix", ours.centroidal_momentum_matrix(q), pin.ccrba(pm, pd, q, v))
        pin.computeCentroidalMomentumTimeVariation(pm, pd, q, v, np.zeros(pm.nv))
        record("centroidal momentum bias", ours.centroidal_momentum_bias(q, v), pd.dhg.vector)
        pin.forwardKinematics(pm, pd, q, v, np.zeros(pm.nv))
        pin.updateFramePlacements(pm, pd)
        for f in frames[-3:]:
            acc = pin.getFrameClassicalAcceleration(pm, pd, pm.getFrameId(f), pin.LOCAL_WORLD_ALIGNED)
            record("jdot_qdot", ours.jdot_qdot(q, v, f), acc.vector)
    print(name, {k: f"{x:.1e}" for k, x in worst.items()})
    for k, w in worst.items():
        assert w < TOL, f"{name}: {k} differs from Pinocchio by {w:.2e}"


def test_task_inertia_of_a_humanoid_hand_is_the_dense_formula(rng) -> None:
    """Λ = (J M⁻¹ Jᵀ)⁻¹ of the left wrist (the chest and shoulder balls and the elbow: 7
    DoF), its position alone, and both wrists' positions stacked (the chest shared: 6
    rows on 11 DoF), against Pinocchio's `M` and frame Jacobians."""
    _, ours, pm = CASES[0]
    pd = pm.createData()
    worst = {"Lambda": 0.0, "Lambda both hands": 0.0, "Lambda position": 0.0}
    for _ in range(10):
        q = random_q(ours, rng)
        M = pin.crba(pm, pd, q)
        M = np.triu(M) + np.triu(M, 1).T
        pin.computeJointJacobians(pm, pd, q)
        pin.updateFramePlacements(pm, pd)
        J = {f: pin.getFrameJacobian(pm, pd, pm.getFrameId(f), pin.LOCAL_WORLD_ALIGNED) for f in ("left_wrist", "right_wrist")}

        def dense(jac: np.ndarray) -> np.ndarray:
            return np.linalg.inv(jac @ np.linalg.solve(M, jac.T))

        worst["Lambda"] = max(worst["Lambda"], rel(ours.task_inertia(q, "left_wrist"), dense(J["left_wrist"])))
        both = np.vstack([J["left_wrist"][:3], J["right_wrist"][:3]])
        stacked = ours.task_inertia(q, ["left_wrist", "right_wrist"], position_only=True)
        worst["Lambda both hands"] = max(worst["Lambda both hands"], rel(stacked, dense(both)))
        worst["Lambda position"] = max(
            worst["Lambda position"],
            rel(ours.task_inertia(q, "left_wrist", position_only=True), dense(J["left_wrist"][:3])),
        )
    print({k: f"{x:.1e}" for k, x in worst.items()})
    for k, w in worst.items():
        assert w < TOL, f"{k} differs from the dense formula by {w:.2e}"


def test_batch_entry_points_are_the_single_calls_on_ball_joints(rng) -> None:
    """The batch calls (spread over threads) give the one-at-a-time numbers on the
    humanoid, and a row with a bad quaternion is an error naming the row and the joint."""
    m = CASES[0][1]
    qs = m.random_configuration(int(rng.integers(0, 2**63)), count=16)
    vs, taus = rng.normal(size=(16, m.nv)), rng.normal(size=(16, m.nv))
    A, tau = m.mass_matrix_batch(qs), m.rnea_batch(qs, vs, taus)
    qdd, Ag = m.aba_batch(qs, vs, taus), m.centroidal_momentum_matrix_batch(qs)
    poses = m.frame_pose_batch(qs, "left_wrist")
    for i in (0, 7, 15):
        one = m.mass_matrix(qs[i])  # four rows side by side: to rounding
        assert np.abs(A[i] - one).max() <= 1e-13 * np.abs(one).max()
        t = m.rnea(qs[i], vs[i], taus[i])
        assert np.abs(tau[i] - t).max() <= 1e-13 * max(np.abs(t).max(), 1.0)
        want, a = m.aba(qs[i], vs[i], taus[i]), m.mass_matrix(qs[i])
        bound = 1e-13 * np.abs(a).max() * max(np.abs(want).max(), 1.0)
        assert np.abs(a @ (qdd[i] - want)).max() <= bound
        assert np.array_equal(Ag[i], m.centroidal_momentum_matrix(qs[i]))
        assert np.array_equal(poses[i], m.frame_pose(qs[i], "left_wrist"))
    bad = qs.copy()
    chest = m.joints[m.joint_id("chest")]
    bad[5, chest.idx_q : chest.idx_q + 4] = 0.0
    with pytest.raises(opspace.Error, match=r"row 5: .*'chest'.*spherical joint's quaternion"):
        m.mass_matrix_batch(bad)


def test_hostile_ball_joint_inputs_raise_naming_the_joint() -> None:
    m = opspace.Model.from_urdf(HUMANOID)
    chest = m.joints[m.joint_id("chest")]
    q = m.random_configuration(3)
    near = q.copy()
    near[chest.idx_q : chest.idx_q + 4] *= 1 + 5e-4
    # Within 1e-3 of unit norm the quaternion is normalized.
    assert rel(m.frame_pose(near, "neck"), m.frame_pose(q, "neck")) < 1e-14
    for scale in (1.01, 0.5, 0.0):
        bad = q.copy()
        bad[chest.idx_q : chest.idx_q + 4] *= scale
        for call in (
            lambda: m.mass_matrix(bad),
            lambda: m.aba(bad, np.zeros(m.nv), np.zeros(m.nv)),
            lambda: m.integrate(bad, np.zeros(m.nv)),
            lambda: m.difference(q, bad),
            lambda: m.frame_pose(bad, "neck"),
        ):
            with pytest.raises(opspace.Error, match=r"'chest'.*spherical joint's quaternion"):
                call()
    bad = q.copy()
    bad[chest.idx_q + 2] = math.nan
    with pytest.raises(opspace.DimensionError, match=f"non-finite entry .* index {chest.idx_q + 2}"):
        m.mass_matrix(bad)
    assert m.configuration_names[chest.idx_q + 2] == "chest.qz"
    # One angle per axis where the quaternion belongs: the length is refused.
    with pytest.raises(opspace.DimensionError):
        m.mass_matrix(np.zeros(m.nv))
    with pytest.raises(opspace.DimensionError):
        m.integrate(q, np.zeros(m.nq))
    positions = np.zeros(m.nv)
    positions[chest.idx_v + 1] = 0.2
    with pytest.raises(opspace.Error, match=r"chest\.wy.*spherical"):
        m.configuration_from_positions(positions)
    assert np.all(np.isnan(m.joint_positions(q)[chest.idx_v : chest.idx_v + 3]))
    # A ball joint cannot be locked at a scalar value.
    with pytest.raises(opspace.Error, match=r"'neck'.*spherical.*locked"):
        opspace.Model.from_urdf(HUMANOID, locked_joints=["neck"])


def test_a_urdf_spherical_joint_loads_with_its_coordinates() -> None:
    m = opspace.Model.from_urdf_string(
        "<robot name='r'><link name='a'/><link name='b'><inertial><mass value='1'/>"
        "<inertia ixx='0.1' ixy='0' ixz='0' iyy='0.1' iyz='0' izz='0.1'/></inertial></link>"
        "<joint name='ball' type='spherical'><parent link='a'/><child link='b'/></joint></robot>"
    )
    assert (m.nq, m.nv) == (4, 3) and m.joints[0].kind == "spherical"
    assert np.array_equal(m.neutral(), [0.0, 0.0, 0.0, 1.0])
    assert m.velocity_names == ["ball.wx", "ball.wy", "ball.wz"]


def test_pathlib_fixture_is_verbatim_but_the_nul() -> None:
    """The fixture is pybullet_data's file with its trailing NUL byte removed."""
    data = pathlib.Path(HUMANOID).read_bytes()
    assert b"\0" not in data and data.rstrip().endswith(b"</robot>")
    assert (HUMANOID.parent / "LICENSE.txt").read_text().count("zlib") >= 1
