"""The whole library from Python: derived models (gravity, subtree, edited inertias),
solves and energies, limits, Λ's regularizations, every batch call against the single
calls, the controller's settings between steps, and the help text."""

from __future__ import annotations

import copy
import pickle
import pydoc
import subprocess
import sys
import xml.etree.ElementTree as ET
from typing import Any, Literal

import numpy as np
import pytest

import opspace
from conftest import ROBOTS, ROOT, nine, random_q


def test_subtree_is_the_mini_alone(rng) -> None:
    m = nine()
    mini = m.subtree("mini_joint1")
    assert mini.dof == 6 and mini.joint_names == m.joint_names[3:]
    q = random_q(m, rng)
    # Eq. 3: A₂₂ = A_m(q_m).
    np.testing.assert_allclose(m.mass_matrix(q)[3:, 3:], mini.mass_matrix(q[3:]), rtol=0, atol=1e-13)
    assert pickle.loads(pickle.dumps(mini)).joint_names == mini.joint_names
    with pytest.raises(opspace.UnknownNameError, match="unknown joint 'nope'"):
        m.subtree("nope")
    # A sub-model keeps no description: editing it says what to do instead.
    with pytest.raises(opspace.Error, match="derived"):
        mini.with_link_inertia("mini_link1", 1.0)


def test_with_gravity_and_energies(rng) -> None:
    m = nine()
    q, v = random_q(m, rng), rng.normal(size=m.dof)
    zero_g = m.with_gravity([0.0, 0.0, 0.0])
    assert np.all(zero_g.gravity_forces(q) == 0.0) and np.any(m.gravity_forces(q) != 0.0)
    np.testing.assert_array_equal(zero_g.mass_matrix(q), m.mass_matrix(q))
    np.testing.assert_array_equal(m.gravity_vector, [0.0, 0.0, -9.81])
    moon = pickle.loads(pickle.dumps(m.with_gravity([0, 0, -1.62])))
    np.testing.assert_allclose(moon.gravity_forces(q), m.gravity_forces(q) * 1.62 / 9.81, rtol=1e-12, atol=1e-14)
    # ½ vᵀ A v, body by body.
    t = m.kinetic_energy(q, v)
    assert t == pytest.approx(0.5 * v @ m.mass_matrix(q) @ v, rel=1e-12)
    # ∂U/∂q = g(q), by central differences.
    h = 1e-6
    grad = np.array(
        [(m.potential_energy(q + h * e) - m.potential_energy(q - h * e)) / (2 * h) for e in np.eye(m.dof)]
    )
    np.testing.assert_allclose(grad, m.gravity_forces(q), rtol=0, atol=1e-6 * max(1.0, np.abs(m.gravity_forces(q)).max()))


def test_solve_and_inverse(rng) -> None:
    m = opspace.Model.from_urdf(ROBOTS / "talos.urdf")
    q = random_q(m, rng)
    a = m.mass_matrix(q)
    x = rng.normal(size=m.dof)
    np.testing.assert_allclose(a @ m.solve(q, x), x, rtol=0, atol=1e-9)
    xs = rng.normal(size=(m.dof, 3))
    y = m.solve(q, xs)
    assert y.shape == (m.dof, 3)
    np.testing.assert_allclose(a @ y, xs, rtol=0, atol=1e-9)
    np.testing.assert_allclose(m.mass_matrix_inverse(q) @ a, np.eye(m.dof), rtol=0, atol=1e-9)
    with pytest.raises(opspace.DimensionError, match="'x'"):
        m.solve(q, np.ones(3))


def urdf_limits(name: str) -> tuple[list[float], list[float]]:
    """Velocity and effort limits read from the URDF, in the model's joint order."""
    root = ET.parse(ROBOTS / f"{name}.urdf").getroot()
    by_name: dict[Any, Any] = {j.get("name"): j.find("limit") for j in root.iter("joint")}
    m = opspace.Model.from_urdf(ROBOTS / f"{name}.urdf")
    vel, eff = [], []
    for j in m.joint_names:
        lim = by_name[j]
        vel.append(float(lim.get("velocity")) if lim is not None and lim.get("velocity") else np.inf)
        eff.append(float(lim.get("effort")) if lim is not None and lim.get("effort") else np.inf)
    return vel, eff


def test_velocity_and_effort_limits() -> None:
    m = opspace.Model.from_urdf(ROBOTS / "panda.urdf")
    vel, eff = urdf_limits("panda")
    np.testing.assert_array_equal(m.velocity_limits, vel)
    np.testing.assert_array_equal(m.effort_limits, eff)
    assert m.velocity_limits[0] == 2.175 and m.effort_limits[0] == 87.0


def test_link_inertias_and_editing_them(rng) -> None:
    path = ROBOTS / "spatial_9dof.urdf"
    m = opspace.Model.from_urdf(path)
    root = ET.parse(path).getroot()
    links: dict[Any, Any] = {li.get("name"): li for li in root.iter("link")}
    inert = m.link_inertias
    for name, li in inert.items():
        mass = float(links[name].find("inertial/mass").get("value"))
        assert li["mass"] == mass and li["com"].shape == (3,) and li["inertia"].shape == (3, 3)
    # The edited model equals the one loaded from the edited URDF text.
    link = "mini_link3"
    node: Any = links[link].find("inertial")
    node.find("mass").set("value", "0.75")
    node.find("origin").set("xyz", "0.01 0.02 0.03")
    i = node.find("inertia")
    for k, val in {"ixx": "0.002", "iyy": "0.003", "izz": "0.004", "ixy": "0.0001", "ixz": "0", "iyz": "0"}.items():
        i.set(k, val)
    text_edited = opspace.Model.from_urdf_string(ET.tostring(root, encoding="unicode"))
    inertia = [[0.002, 0.0001, 0.0], [0.0001, 0.003, 0.0], [0.0, 0.0, 0.004]]
    edited = m.with_link_inertia(link, 0.75, [0.01, 0.02, 0.03], inertia)
    q = random_q(m, rng)
    np.testing.assert_allclose(edited.mass_matrix(q), text_edited.mass_matrix(q), rtol=0, atol=1e-14)
    assert not np.allclose(edited.mass_matrix(q), m.mass_matrix(q))
    assert edited.link_inertias[link]["mass"] == 0.75
    np.testing.assert_array_equal(edited.link_inertias[link]["inertia"], inertia)
    # Pickled with its edits (and gravity after them).
    chained = edited.with_gravity([0.0, 0.0, -3.0])
    back = pickle.loads(pickle.dumps(chained))
    np.testing.assert_array_equal(back.mass_matrix(q), edited.mass_matrix(q))
    np.testing.assert_array_equal(back.gravity_forces(q), chained.gravity_forces(q))
    # Massless, and bad values named.
    assert link not in m.with_link_inertia(link, 0.0).link_inertias
    with pytest.raises(opspace.UrdfError, match=link):
        m.with_link_inertia(link, -1.0, [0, 0, 0], np.eye(3))
    with pytest.raises(opspace.UnknownNameError, match="unknown link 'nope'"):
        m.with_link_inertia("nope", 1.0, [0, 0, 0], np.eye(3))
    # Bodies: one per joint, their masses summing to the moving mass.
    bodies = m.body_inertias()
    assert len(bodies) == m.dof
    moving = sum(li["mass"] for name, li in inert.items() if name not in ("world", "base_link"))
    assert sum(b["mass"] for b in bodies) == pytest.approx(moving, rel=1e-12)


def test_inertia_policy() -> None:
    bad = """<robot name="r"><link name="a"/>
      <link name="b"><inertial><mass value="1"/>
        <inertia ixx="1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
      <joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
        <limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"""
    warned = opspace.Model.from_urdf_string(bad)
    assert any("'b'" in w for w in warned.warnings)
    with pytest.raises(opspace.UrdfError, match="'b'"):
        opspace.Model.from_urdf_string(bad, inertia="refuse")
    with pytest.raises(ValueError, match="inertia must be"):
        opspace.Model.from_urdf_string(bad, inertia="maybe")  # type: ignore[arg-type]
    # The policy travels with a pickle, and applies to edited inertias.
    strict = opspace.Model.from_urdf_string(bad.replace('ixx="1"', 'ixx="0.1"'), inertia="refuse")
    with pytest.raises(opspace.UrdfError, match="'b'"):
        pickle.loads(pickle.dumps(strict)).with_link_inertia("b", 1.0, [0, 0, 0], np.diag([1.0, 0.1, 0.1]))
    assert pickle.loads(pickle.dumps(warned)).warnings == warned.warnings


def test_regularizations_of_lambda() -> None:
    ur5 = opspace.Model.from_urdf(ROBOTS / "ur5.urdf")
    q = np.array([0.3, -1.0, 0.0, 0.4, 0.0, 0.2])  # wrist singular
    with pytest.raises(opspace.SingularError, match="regularization="):
        ur5.task_inertia(q, "tool0")
    a, j = ur5.mass_matrix(q), ur5.jacobian(q, "tool0")
    linv = j @ np.linalg.solve(a, j.T)
    delta = 1e-2
    damped = ur5.task_inertia(q, "tool0", regularization=("damped", delta))
    np.testing.assert_allclose(damped, np.linalg.inv(linv + delta**2 * np.eye(6)), rtol=1e-9)
    trunc = ur5.task_inertia(q, "tool0", regularization=("truncated", 1e-9))
    w, vecs = np.linalg.eigh(linv)
    keep = w > 1e-9 * w.max()
    expect = (vecs[:, keep] / w[keep]) @ vecs[:, keep].T
    np.testing.assert_allclose(trunc, expect, rtol=1e-7, atol=1e-9 * np.abs(expect).max())
    assert np.linalg.matrix_rank(trunc, tol=1e-9 * np.abs(trunc).max()) < 6
    os = ur5.operational_space(q, np.zeros(6), "tool0", regularization=("damped", delta))
    np.testing.assert_allclose(os["Lambda"], damped, rtol=1e-12)
    # The cached task forgets the regularization of an earlier call.
    with pytest.raises(opspace.SingularError):
        ur5.task_inertia(q, "tool0")
    for bad in [("damped", -1.0), ("truncated", 2.0), ("lasso", 1.0), "damped"]:
        with pytest.raises(ValueError, match="regularization|delta|rel_tol"):
            ur5.task_inertia(q, "tool0", regularization=bad)  # type: ignore[arg-type]


def test_every_batch_equals_the_single_calls(rng) -> None:
    m = opspace.Model.from_urdf(ROBOTS / "panda.urdf", locked_joints=["panda_finger_joint1", "panda_finger_joint2"])
    n, rows = m.dof, 70
    qs = np.array([random_q(m, rng) for _ in range(rows)])
    vs, accs = rng.normal(size=(rows, n)), rng.normal(size=(rows, n))
    frame, off = "panda_hand", [0.0, 0.0, 0.1]
    checks = {
        "mass_matrix": (m.mass_matrix_batch(qs), [m.mass_matrix(q) for q in qs]),
        "gravity": (m.gravity_forces_batch(qs), [m.gravity_forces(q) for q in qs]),
        "rnea": (m.rnea_batch(qs, vs, accs), [m.rnea(q, v, a) for q, v, a in zip(qs, vs, accs)]),
        "aba": (m.aba_batch(qs, vs, accs), [m.aba(q, v, t) for q, v, t in zip(qs, vs, accs)]),
        "frame_pose": (m.frame_pose_batch(qs, frame), [m.frame_pose(q, frame) for q in qs]),
        "jacobian": (
            m.jacobian_batch(qs, frame, offset=off, reference="local"),
            [m.jacobian(q, frame, offset=off, reference="local") for q in qs],
        ),
        "task_inertia": (
            m.task_inertia_batch(qs, frame, position_only=True, offset=off),
            [m.task_inertia(q, frame, position_only=True, offset=off) for q in qs],
        ),
    }
    for name, (batch, singles) in checks.items():
        if name == "aba":
            # Four rows side by side, to rounding in the equation of motion: the torque
            # of the difference against |A| |q̈| (forward dynamics amplifies rounding by
            # A's condition number).
            want = np.stack(singles)
            for q, got, w in zip(qs, batch, want):
                a = m.mass_matrix(q)
                bound = 1e-13 * np.abs(a).max() * max(np.abs(w).max(), 1.0)
                assert np.abs(a @ (got - w)).max() <= bound, name
        elif name == "task_inertia":
            # Four rows side by side: to rounding, magnified by Λ's condition number.
            for got, w in zip(batch, singles):
                bound = 1e-13 * np.linalg.cond(w) * np.abs(w).max()
                assert np.abs(got - w).max() <= bound, name
        elif name in ("mass_matrix", "rnea", "jacobian"):
            # Four rows side by side (fused multiply-adds in other places): to rounding.
            want = np.stack(singles)
            axes = tuple(range(1, want.ndim))
            scale = np.maximum(np.abs(want).max(axis=axes, keepdims=True), 1.0)
            assert np.all(np.abs(batch - want) <= 1e-13 * scale), name
        else:
            np.testing.assert_array_equal(batch, np.stack(singles), err_msg=name)
    osb: dict[str, Any] = dict(m.operational_space_batch(qs, vs, frame, offset=off))
    single: list[dict[str, Any]] = [dict(m.operational_space(q, v, frame, offset=off)) for q, v in zip(qs, vs)]
    assert set(osb) == set(single[0])
    for key in osb:
        np.testing.assert_array_equal(osb[key], np.stack([s[key] for s in single]), err_msg=key)
    # out=: written in place and returned; the wrong shape or dtype is refused.
    out = np.empty((rows, n, n))
    assert m.mass_matrix_batch(qs, out=out) is out
    np.testing.assert_array_equal(out, checks["mass_matrix"][0])
    with pytest.raises(opspace.DimensionError, match="'out' must have shape"):
        m.gravity_forces_batch(qs, out=np.empty((rows, n + 1)))
    with pytest.raises(opspace.ArgumentTypeError, match="'out' must be a float64 NumPy array .* got an array of float32"):
        m.gravity_forces_batch(qs, out=np.empty((rows, n), dtype=np.float32))
    with pytest.raises(opspace.DimensionError, match="'out'"):
        m.gravity_forces_batch(qs, out=np.empty((n, rows)).T)
    ro = np.empty((rows, n))
    ro.flags.writeable = False
    with pytest.raises(opspace.DimensionError, match="'out'"):
        m.gravity_forces_batch(qs, out=ro)
    with pytest.raises(opspace.DimensionError, match="qs has 70 rows but vs has 3"):
        m.rnea_batch(qs, vs[:3], accs)
    # Empty batches.
    assert m.jacobian_batch(np.zeros((0, n)), frame).shape == (0, 6, n)


def test_batch_errors_name_the_row() -> None:
    ur5 = opspace.Model.from_urdf(ROBOTS / "ur5.urdf")
    qs = np.tile([0.3, -1.0, 0.5, 0.4, 0.7, 0.2], (200, 1))
    qs[137] = [0.3, -1.0, 0.0, 0.4, 0.0, 0.2]  # singular
    with pytest.raises(opspace.SingularError, match="row 137"):
        ur5.task_inertia_batch(qs, "tool0")
    # The damped Λ is defined at every row.
    assert np.isfinite(ur5.task_inertia_batch(qs, "tool0", regularization=("damped", 1e-3))).all()
    qs[11, 2] = np.nan
    with pytest.raises(opspace.DimensionError, match="row 11"):
        ur5.gravity_forces_batch(qs)


def test_macro_mini_assumptions_raise_assumption_error() -> None:
    ur5 = opspace.Model.from_urdf(ROBOTS / "ur5.urdf")
    with pytest.raises(opspace.AssumptionError, match="n_m = 5 .* m = 6"):
        opspace.MacroMini(ur5, "tool0", "shoulder_lift_joint")
    assert issubclass(opspace.AssumptionError, ValueError)


def test_moving_and_pushed_effective_masses_of_the_two_tasks(rng) -> None:
    m = nine()
    mm = opspace.MacroMini(m, "tool", "mini_joint1")
    for _ in range(5):
        q = random_q(m, rng)
        mm.analyze(q)
        u = rng.normal(size=3)
        u /= np.linalg.norm(u)
        moving_pose, pushed_pose, _, _ = mm.effective_masses(u)
        moving_pos, pushed_pos = m.effective_mass(q, "tool", u)
        # Λ⁻¹'s translational block is the same for both tasks; holding the orientation
        # (the pose task) can only add to the mass felt moving.
        assert pushed_pose == pytest.approx(pushed_pos, rel=1e-9)
        assert moving_pose >= moving_pos * (1 - 1e-12)
        assert moving_pos >= pushed_pos * (1 - 1e-12)


def test_controller_settings_between_steps_and_their_pickle() -> None:
    m = nine()
    q, v = m.mid_range() + 0.1, np.zeros(9)
    ctl = opspace.Controller(m, "tool")
    ctl.add_posture(m.mid_range(), 2.0)
    ctl.add_damping(1.0)
    pose = m.frame_pose(q, "tool")
    target = pose[:3, 3] + [0.05, 0.0, 0.0]
    t0 = ctl.step(q, v, target, pose[:3, :3])
    ctl.set_gains(40.0, 40.0)
    t1 = ctl.step(q, v, target, pose[:3, :3])
    assert np.linalg.norm(t1 - t0) > 1e-3
    ctl.set_objective_gain(0, 5.0)
    ctl.set_regularization(("damped", 1e-4))
    size = len(pickle.dumps(ctl))
    for k in range(50):
        ctl.set_posture_reference(0, m.mid_range() + 0.001 * k)
        ctl.set_gains(30.0 + k, 30.0)
    # Settings replace earlier ones: the pickle does not grow with retuning.
    assert len(pickle.dumps(ctl)) <= size + 200
    back = pickle.loads(pickle.dumps(ctl))
    twin = copy.deepcopy(ctl)
    ours = ctl.step(q, v, target, pose[:3, :3])
    np.testing.assert_array_equal(back.step(q, v, target, pose[:3, :3]), ours)
    np.testing.assert_array_equal(twin.step(q, v, target, pose[:3, :3]), ours)
    with pytest.raises(opspace.Error, match="no objective #7"):
        ctl.set_objective_gain(7, 1.0)
    with pytest.raises(opspace.Error, match="not a posture"):
        ctl.set_posture_reference(1, q)
    with pytest.raises(opspace.Error, match="kp_position"):
        ctl.set_gains(float("nan"), 1.0)
    with pytest.raises(ValueError, match="delta"):
        ctl.set_regularization(("damped", 0.0))


def test_help_shows_docs_and_units() -> None:
    text = pydoc.plain(pydoc.render_doc(opspace.Controller))
    for needle in ["rad/s", "N·m", "K_p = ω²", "set_gains", "natural frequencies"]:
        assert needle in text, needle
    assert "A(q)⁻¹ x" in (opspace.Model.solve.__doc__ or "")
    # The stub's docstrings are the module's (IDEs read the stub).
    r = subprocess.run([sys.executable, str(ROOT / "tools" / "stub_docs.py"), "--check"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


def test_effective_masses_before_analyze_raise() -> None:
    mm = opspace.MacroMini(nine(), "tool", "mini_joint1")
    with pytest.raises(opspace.Error, match="analyze first"):
        mm.effective_masses([1.0, 0.0, 0.0])


def test_armature_from_python() -> None:
    m = nine()
    q = m.mid_range()
    arm = np.array([1e5, 1e5, 1e5, 0, 0, 0, 0, 0, 0], dtype=float)
    geared = m.with_armature(arm)
    np.testing.assert_array_equal(geared.mass_matrix(q) - m.mass_matrix(q), np.diag(arm))
    # The tool does not feel the macro's armature beyond the mini's inertia.
    r0 = opspace.MacroMini(m, "tool", "mini_joint1").analyze(q)
    r1 = opspace.MacroMini(geared, "tool", "mini_joint1").analyze(q)
    assert np.all(r1.ratios >= r0.ratios - 1e-12) and np.all(r1.ratios <= 1 + 1e-9)
    assert r1.ratios.min() > 0.999
    # The testbed carries it: one step from rest matches ABA.
    tb = opspace.Testbed(geared, dt=1e-3)
    tb.set_state(q, np.zeros(9))
    tau = geared.gravity_forces(q) + np.linspace(-1, 1, 9)
    qdd = geared.aba(q, np.zeros(9), tau)
    tb.step(tau)
    np.testing.assert_allclose(tb.v / 1e-3, qdd, rtol=0, atol=1e-9 * np.abs(qdd).max())
    with pytest.raises(opspace.UrdfError, match="armature -1"):
        m.with_armature(-np.ones(9))
    with pytest.raises(opspace.DimensionError, match="'values'"):
        m.with_armature(np.ones(3))


def test_payload_attach_and_detach(rng) -> None:
    m = opspace.Model.from_urdf(ROBOTS / "panda.urdf", locked_joints=["panda_finger_joint1", "panda_finger_joint2"])
    off = [0.0, 0.0, 0.1]
    held = m.with_payload("panda_hand", 2.0, off, name="box")
    assert held.payload_names == ["box"] and "box" in held.frame_names
    for _ in range(5):
        q = random_q(m, rng)
        # A point mass at the operational point adds its mass to the position task's Λ.
        gain = held.task_inertia(q, "panda_hand", position_only=True, offset=off) - m.task_inertia(
            q, "panda_hand", position_only=True, offset=off
        )
        np.testing.assert_allclose(gain, 2.0 * np.eye(3), rtol=0, atol=1e-8 * max(1.0, np.abs(gain).max()))
    q = random_q(m, rng)
    back = pickle.loads(pickle.dumps(held)).without_payload("box")
    np.testing.assert_allclose(back.mass_matrix(q), m.mass_matrix(q), rtol=0, atol=1e-15)
    assert back.payload_names == []
    # A full rigid body, and the errors.
    tool = m.with_payload("panda_hand", 0.8, [0.0, 0.0, 0.05], np.diag([1e-3, 1e-3, 5e-4]), name="tool")
    assert tool.link_inertias["tool"]["mass"] == 0.8
    with pytest.raises(opspace.UnknownNameError, match="unknown payload 'box'"):
        tool.without_payload("box")
    with pytest.raises(opspace.UrdfError, match="nowhere"):
        m.with_payload("nowhere", 1.0)


def test_stacked_tasks_from_python(rng) -> None:
    talos = opspace.Model.from_urdf(ROBOTS / "talos.urdf")
    hands = ["gripper_left_base_link", "gripper_right_base_link"]
    q = random_q(talos, rng)
    lam = talos.task_inertia(q, hands)
    assert lam.shape == (12, 12)
    a = talos.mass_matrix(q)
    j = np.vstack([talos.jacobian(q, f) for f in hands])
    np.testing.assert_allclose(lam, np.linalg.inv(j @ np.linalg.solve(a, j.T)), rtol=1e-7, atol=1e-9)
    # One hand alone is not the diagonal block of the pair: the hands are coupled.
    assert np.abs(lam[:6, :6] - talos.task_inertia(q, hands[0])).max() > 1e-6
    d = talos.operational_space(q, np.zeros(talos.dof), hands, position_only=True, offset=[[0, 0, 0.1], [0, 0, 0.1]])
    assert d["Lambda"].shape == (6, 6) and d["Jbar"].shape == (talos.dof, 6)
    with pytest.raises(opspace.DimensionError, match="one offset per frame"):
        talos.task_inertia(q, hands, offset=[[0, 0, 0]])
    with pytest.raises(opspace.SingularError, match="stacked"):
        talos.task_inertia(q, [hands[0], hands[0]])
    assert np.isfinite(talos.task_inertia(q, [hands[0], hands[0]], regularization=("truncated", 1e-9))).all()
    # The two routes to Λ of a stack give the same matrix; a single frame with a route is
    # a stack of one; an unknown route is refused.
    limbs = [*hands, "leg_left_6_link", "leg_right_6_link"]
    forced: list[Literal["sparse", "propagators"]] = ["sparse", "propagators"]
    auto = talos.task_inertia(q, limbs, route="auto")
    for r in forced:
        np.testing.assert_allclose(talos.task_inertia(q, limbs, route=r), auto, rtol=1e-9, atol=1e-9 * np.abs(auto).max())
    one = talos.task_inertia(q, hands[0], offset=[0, 0, 0.1])
    for r in forced:
        np.testing.assert_allclose(talos.task_inertia(q, hands[0], offset=[0, 0, 0.1], route=r), one, rtol=1e-9, atol=1e-9)
    with pytest.raises(ValueError, match="route must be"):
        talos.task_inertia(q, limbs, route="dense")  # type: ignore[arg-type]


def test_priority_controller_from_python() -> None:
    m = nine()
    q, v = m.mid_range() + 0.05, np.zeros(9)
    ctl = opspace.PriorityController(m, [["tool"], ["mini_link3"]], position_only=[False, True], gains=[(15, 15), (8, 8)])
    ctl.add_damping(5.0)
    assert ctl.levels == 2
    pose = m.frame_pose(q, "tool")
    link = m.frame_pose(q, "mini_link3")
    targets = ([pose[:3, 3] + [0.02, 0, 0], link[:3, 3] + [0.1, 0.1, -0.1]], [pose[:3, :3], np.eye(3)])
    tau = ctl.step(q, v, *targets)
    # Level 1 gets its commanded acceleration; level 2's torques do not disturb it.
    only = opspace.PriorityController(m, [["tool"]], gains=(15, 15))
    tau1 = only.step(q, v, targets[0][:1], targets[1][:1])
    j1 = m.jacobian(q, "tool", offset=None)
    leak = j1 @ m.solve(q, tau - tau1)
    assert np.abs(leak).max() < 1e-9 * max(1.0, np.abs(j1 @ m.solve(q, tau)).max())
    assert ctl.prioritized_jacobian(1).shape == (3, 9)
    back = pickle.loads(pickle.dumps(ctl))
    np.testing.assert_array_equal(back.step(q, v, *targets), tau)
    with pytest.raises(opspace.DimensionError, match="'targets'"):
        ctl.step(q, v, targets[0][:1], targets[1][:1])
    with pytest.raises(opspace.DimensionError, match="gains"):
        opspace.PriorityController(m, [["tool"], ["mini_link3"]], gains=[(1, 1)])


def test_new_entry_points_refuse_hostile_input() -> None:
    m = nine()
    q = m.mid_range()
    nan_q = q.copy()
    nan_q[1] = np.nan
    with pytest.raises(opspace.UrdfError, match="'box'"):
        m.with_payload("tool", float("nan"), name="box")
    with pytest.raises(opspace.DimensionError, match="'com'"):
        m.with_payload("tool", 1.0, [0.0, 0.0])
    with pytest.raises(opspace.DimensionError, match="'com' has a non-finite"):
        m.with_link_inertia("mini_link2", 1.0, [np.inf, 0, 0], np.eye(3))
    with pytest.raises(opspace.UrdfError, match="mini_link2"):
        m.with_link_inertia("mini_link2", 1e12, [0, 0, 0], np.eye(3))
    with pytest.raises(ValueError, match="delta"):
        m.task_inertia(q, "tool", regularization=("damped", float("nan")))
    with pytest.raises(opspace.UnknownNameError, match="nowhere"):
        m.task_inertia(q, ["tool", "nowhere"])
    with pytest.raises(opspace.DimensionError, match="at least one frame"):
        m.task_inertia(q, [])
    with pytest.raises(opspace.DimensionError, match="'q'"):
        m.task_inertia(nan_q, ["tool"])
    with pytest.raises(opspace.UnknownNameError, match="nowhere"):
        opspace.PriorityController(m, [["nowhere"]])
    ctl = opspace.PriorityController(m, [["tool"]])
    pose = m.frame_pose(q, "tool")
    with pytest.raises(opspace.DimensionError, match=r"'rotations\[0\]'"):
        ctl.step(q, np.zeros(9), [pose[:3, 3]], [np.eye(2)])
    with pytest.raises(opspace.DimensionError, match=r"'positions\[0\]'"):
        ctl.step(q, np.zeros(9), [[np.nan, 0, 0]], [pose[:3, :3]])
    with pytest.raises(opspace.Error, match="rotation"):
        ctl.step(q, np.zeros(9), [pose[:3, 3]], [2 * np.eye(3)])
    # An `out=` that is also the input: the input is read first, so the answer is right.
    qs = np.tile(q, (5, 1))
    expect = m.gravity_forces_batch(qs)
    assert m.gravity_forces_batch(qs, out=qs) is qs
    np.testing.assert_array_equal(qs, expect)
