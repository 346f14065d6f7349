"""The whole-body controller of standing robots against Pinocchio's constrained dynamics:
the torque it returns, applied with the same contacts held, gives the accelerations and
contact forces it planned (`pin.forwardDynamics` with the contact Jacobians), on Talos
(two soles, surface contacts) and Solo-12 (four point contacts) on free-flyers."""

from __future__ import annotations

import pathlib

import numpy as np
import pytest

import opspace

pin = pytest.importorskip("pinocchio")

ROBOTS = pathlib.Path(__file__).resolve().parents[2] / "robots"


def standing_talos():
    m = opspace.Model.from_urdf(str(ROBOTS / "talos.urdf"), floating_base=True)
    q = m.neutral()
    for side in ("left", "right"):
        for j, x in ((3, -0.411354), (4, 0.859395), (5, -0.448041)):
            q[m.idx_q(f"leg_{side}_{j}_joint")] = x
    q[2] -= m.frame_pose(q, "left_sole_link")[2, 3]
    return m, q


def standing_solo():
    m = opspace.Model.from_urdf(str(ROBOTS / "solo12.urdf"), floating_base=True)
    q = m.neutral()
    for leg in ("FL", "FR", "HL", "HR"):
        s = 1.0 if leg.startswith("F") else -1.0
        q[m.idx_q(f"{leg}_HFE")] = 0.8 * s
        q[m.idx_q(f"{leg}_KFE")] = -1.6 * s
    q[2] -= m.frame_pose(q, "FL_FOOT")[2, 3]
    return m, q


def talos_controller(m, q):
    w = opspace.WholeBodyController(m)
    for side in ("left", "right"):
        w.add_surface_contact(side, f"{side}_sole_link", 0.1, 0.06, friction=0.8)
    w.add_com_task("com", kp=100.0, kv=20.0)
    w.set_com_target("com", m.center_of_mass(q) + [0.01, 0.005, -0.005])
    w.add_frame_task("hand", "gripper_left_base_link", position_only=True, gains=(10.0, 10.0), weight=0.1)
    w.set_frame_target("hand", m.frame_pose(q, "gripper_left_base_link")[:3, 3] + [0.1, 0.0, 0.0])
    w.add_posture_task("posture", q)
    return w, [(f"{s}_sole_link", 6) for s in ("left", "right")], ["left", "right"]


def solo_controller(m, q):
    w = opspace.WholeBodyController(m)
    legs = ["FL", "FR", "HL", "HR"]
    for leg in legs:
        w.add_point_contact(leg, f"{leg}_FOOT", friction=0.7)
    w.add_com_task("com", kp=100.0, kv=20.0)
    w.set_com_target("com", m.center_of_mass(q) + [0.02, 0.0, 0.01])
    w.add_angular_momentum_task("momentum", kv=10.0, weight=0.1)
    w.add_posture_task("posture", q)
    return w, [(f"{leg}_FOOT", 3) for leg in legs], legs


@pytest.mark.parametrize("which", ["talos", "solo"])
def test_the_planned_motion_is_pinocchios_constrained_dynamics(which, rng) -> None:
    m, q0 = standing_talos() if which == "talos" else standing_solo()
    w, frames, names = (talos_controller if which == "talos" else solo_controller)(m, q0)
    path = str(ROBOTS / ("talos.urdf" if which == "talos" else "solo12.urdf"))
    pm = pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer())
    pd = pm.createData()
    assert list(pm.names)[1:] == m.joint_names
    worst_a = worst_f = 0.0
    for trial in range(6):
        v = np.zeros(m.nv) if trial == 0 else rng.normal(scale=0.05, size=m.nv)
        q = q0.copy()
        tau = w.step(q, v)
        assert np.all(tau[:6] == 0.0), "the free-flyer gets no torque"
        qdd = w.acceleration
        # Pinocchio: A q̈ + h = τ + Jᵀλ, J q̈ + γ = 0, with J the contacts' Jacobians in
        # world axes at the contact points and γ their classical acceleration at q̈ = 0.
        pin.forwardKinematics(pm, pd, q, v, np.zeros(pm.nv))
        pin.computeJointJacobians(pm, pd, q)
        pin.updateFramePlacements(pm, pd)
        Js, gammas = [], []
        for frame, rows in frames:
            fid = pm.getFrameId(frame)
            J = pin.getFrameJacobian(pm, pd, fid, pin.LOCAL_WORLD_ALIGNED)[:rows]
            g = pin.getFrameClassicalAcceleration(pm, pd, fid, pin.LOCAL_WORLD_ALIGNED).vector[:rows]
            Js.append(J)
            gammas.append(g)
        J, gamma = np.vstack(Js), np.concatenate(gammas)
        ddq = pin.forwardDynamics(pm, pd, q, v, tau, J, gamma, 0.0)
        lam = pd.lambda_c.copy()
        worst_a = max(worst_a, np.abs(ddq - qdd).max() / max(1.0, np.abs(ddq).max()))
        forces = w.contact_forces()
        ours = np.concatenate([forces[n][: rows] for n, (_, rows) in zip(names, frames)])
        worst_f = max(worst_f, np.abs(lam - ours).max() / np.abs(lam).max())
        # Within the torque limits and the friction pyramids.
        assert np.all(np.abs(tau) <= m.effort_limits + 1e-9)
        for n in names:
            f = forces[n]
            assert f[2] >= -1e-9 and np.hypot(f[0], f[1]) <= 0.8 * f[2] + 1e-9
    print(which, f"q̈ {worst_a:.1e}, contact forces {worst_f:.1e}")
    assert worst_a < 1e-8 and worst_f < 1e-8


def test_the_controller_returns_zero_on_the_free_flyer() -> None:
    m, q = standing_talos()
    ctl = opspace.Controller(m, "gripper_left_base_link")
    pose = m.frame_pose(q, "gripper_left_base_link")
    tau = ctl.step(q, np.zeros(m.nv), pose[:3, 3] + [0.1, 0, 0], pose[:3, :3])
    assert np.all(tau[:6] == 0.0) and np.abs(tau[6:]).max() > 1e-3


def test_contacts_switch_and_hostile_arguments_are_refused() -> None:
    m, q = standing_talos()
    w, _, _ = talos_controller(m, q)
    assert w.contacts == {"left": True, "right": True}
    assert len(w.actuated) == m.nv - 6
    assert w.selection_matrix().shape == (m.nv - 6, m.nv)
    w.set_contact_active("right", False)
    w.step(q, np.zeros(m.nv))
    assert np.all(w.contact_forces()["right"] == 0.0)
    cop = w.center_of_pressure("left")
    assert cop is not None and abs(cop[0]) <= 0.1 + 1e-9 and abs(cop[1]) <= 0.06 + 1e-9
    with pytest.raises(opspace.UnknownNameError):
        w.set_contact_active("nose", True)
    with pytest.raises(opspace.UnknownNameError):
        w.add_point_contact("hand", "no_such_frame")
    with pytest.raises(opspace.Error, match="friction"):
        w.add_point_contact("hand", "gripper_left_base_link", friction=-1.0)
    with pytest.raises(opspace.Error, match="already"):
        w.add_surface_contact("left", "left_sole_link", 0.1, 0.06)
    with pytest.raises(opspace.Error, match="half_length"):
        w.add_surface_contact("pad", "left_sole_link", float("nan"), 0.06)
    with pytest.raises(opspace.Error, match="weight"):
        w.add_com_task("com2", weight=0.0)
    with pytest.raises(opspace.Error, match="priority"):
        w.add_com_task("com3", priority=2)
    with pytest.raises(opspace.DimensionError):
        w.step(q[:-1], np.zeros(m.nv))
    with pytest.raises(opspace.Error):
        w.step(q, np.full(m.nv, np.nan))
    with pytest.raises(opspace.UnknownNameError):
        opspace.WholeBodyController(m, unactuated=["no_such_joint"])


def test_the_macro_mini_analysis_with_the_feet_held_obeys_theorem_1(rng) -> None:
    m, q = standing_talos()
    feet = [("left_sole_link", "surface"), ("right_sole_link", "surface")]
    a = opspace.contact_macro_mini(m, q, "gripper_left_base_link", "arm_left_1_joint", feet)
    assert a["lambda_c"].shape == (6, 6) and a["a_c_inv"].shape == (m.nv, m.nv)
    assert np.all(a["ratios"] <= 1 + 1e-9) and np.all(a["ratios"] >= a["lower_bounds"] - 1e-9)
    assert a["eq5_residual"] < 1e-10
    # Against Pinocchio: A_c⁻¹ from the KKT matrix of its mass matrix and contact Jacobians.
    pm = pin.buildModelFromUrdf(str(ROBOTS / "talos.urdf"), pin.JointModelFreeFlyer())
    pd = pm.createData()
    M = pin.crba(pm, pd, q)
    M = np.triu(M) + np.triu(M, 1).T
    pin.computeJointJacobians(pm, pd, q)
    pin.updateFramePlacements(pm, pd)
    Jc = np.vstack([pin.getFrameJacobian(pm, pd, pm.getFrameId(f), pin.LOCAL_WORLD_ALIGNED) for f, _ in feet])
    kkt = np.block([[M, Jc.T], [Jc, np.zeros((12, 12))]])
    ac = np.linalg.inv(kkt)[: m.nv, : m.nv]
    J = pin.getFrameJacobian(pm, pd, pm.getFrameId("gripper_left_base_link"), pin.LOCAL_WORLD_ALIGNED)
    lc = np.linalg.inv(J @ ac @ J.T)
    assert np.abs(lc - a["lambda_c"]).max() < 1e-8 * np.abs(lc).max()
    # The feet held make the hand heavier: Λ_c − Λ_O ⪰ 0.
    assert np.linalg.eigvalsh(a["lambda_c"] - a["lambda_o"]).min() > -1e-9 * np.abs(lc).max()
    with pytest.raises(opspace.OptionError):
        opspace.contact_macro_mini(m, q, "gripper_left_base_link", "arm_left_1_joint", [("left_sole_link", "edge")])
    with pytest.raises(opspace.AssumptionError):
        opspace.contact_macro_mini(m, q, "gripper_left_base_link", "arm_left_1_joint", [("arm_left_7_link", "point")])


def test_solo_stands_in_the_testbed() -> None:
    m = opspace.Model.from_urdf(str(ROBOTS / "solo12.urdf"), floating_base=True)
    r = opspace.scenario_standing(m, stance="solo", duration=1.0)
    s = r.summary
    assert s["diverged_at_s"] is None and s["failed_steps"] == 0
    assert s["max_unactuated_torque"] == 0.0
    assert s["max_foot_slip_m"] < 1e-3 and s["min_com_support_margin_m"] > 0
    with pytest.raises(opspace.OptionError):
        opspace.scenario_standing(m, stance="tripod")


def test_what_a_hostile_user_tries_is_refused_clearly() -> None:
    import pickle

    m, q = standing_talos()
    v = np.zeros(m.nv)
    w = opspace.WholeBodyController(m)
    w.add_surface_contact("left", "left_sole_link", 0.1, 0.06)
    w.add_surface_contact("right", "right_sole_link", 0.1, 0.06)
    w.add_com_task("com")
    # A centre-of-mass (or frame) task needs a target before the first step.
    with pytest.raises(opspace.Error, match="'com' has no target"):
        w.step(q, v)
    assert np.all(np.isnan(w.acceleration)) and np.isnan(w.task_error("com"))
    w.set_com_target("com", m.center_of_mass(q))
    w.step(q, v)
    assert np.all(np.isfinite(w.acceleration)) and w.contact_forces()["left"][2] > 0
    # After a failed step nothing of the previous one is left.
    with pytest.raises(opspace.Error):
        w.step(q, np.full(m.nv, np.nan))
    assert np.all(np.isnan(w.acceleration)) and np.all(np.isnan(w.contact_forces()["left"]))
    with pytest.raises(opspace.OptionError, match="both"):
        opspace.WholeBodyController(m, unactuated=["torso_1_joint"], actuated=["torso_1_joint"])
    with pytest.raises(opspace.OptionError, match="no motor"):
        opspace.WholeBodyController(m, effort_limits={"root_joint.vx": 1.0})
    with pytest.raises(opspace.OptionError, match="ω"):
        w.add_frame_task("hand", "gripper_left_base_link", gains=(-1.0, 1.0))
    with pytest.raises(opspace.Error, match="name"):
        w.add_com_task("")
    with pytest.raises(opspace.Error, match="does not pickle"):
        pickle.dumps(w)
    # The fallback torque of the single-task controller leaves the free-flyer alone too.
    c = opspace.Controller(m, "gripper_left_base_link", limits=True)
    assert np.all(c.fallback(q, v)[:6] == 0.0)


def test_the_testbed_takes_sole_boxes_where_the_meshes_are_missing() -> None:
    m, q = standing_talos()
    soles = ["left_sole_link", "right_sole_link"]
    tb = opspace.Testbed(
        m,
        ground=True,
        contact_links=soles,
        shapes=[(s, "box", (0.2, 0.12, 0.01), (0, 0, -0.005)) for s in soles],
    )
    assert tb.contact_warnings == []  # only the colliding links' skipped meshes warn
    q = q.copy()
    q[2] += 0.01  # the boxes' bottom on the ground
    tb.set_state(q, np.zeros(m.nv))
    w = opspace.WholeBodyController(m)
    for s in soles:
        w.add_surface_contact(s, s, 0.1, 0.06, offset=[0, 0, -0.01])
    w.add_com_task("com")
    w.set_com_target("com", m.center_of_mass(q))
    w.add_posture_task("posture", q)
    for _ in range(200):
        tb.step(w.step(tb.q, tb.v))
    forces = tb.contact_forces()
    total = sum(f["normal_force"] for f in forces)
    assert {f["link"] for f in forces} == set(soles)
    assert abs(total - m.moving_mass * 9.81) < 0.02 * m.moving_mass * 9.81
    with pytest.raises(opspace.OptionError, match="kind"):
        opspace.Testbed(m, ground=True, shapes=[("left_sole_link", "cone", (1.0,), None)])
    with pytest.raises(opspace.DimensionError):
        opspace.Testbed(m, ground=True, shapes=[("left_sole_link", "box", (1.0,), None)])
