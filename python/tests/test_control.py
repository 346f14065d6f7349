"""The controller and the rapier testbed through Python."""

from __future__ import annotations

import numpy as np
import pytest

import opspace
from conftest import ROBOTS, nine


def test_controller_tracks_in_the_testbed() -> None:
    m = nine()
    ctl = opspace.Controller(m, "tool", gains=(15.0, 15.0), regularization=("damped", 1e-3))
    mini = list(range(m.idx_v("mini_joint1"), m.dof))
    ctl.add_dextrous(mini, 100.0)
    ctl.add_damping(10.0)
    ctl.monitor_joints(mini)
    q0 = m.mid_range()
    pose = m.frame_pose(q0, "tool")
    tb = opspace.Testbed(m, dt=1e-3, limits=True)
    tb.set_state(q0, np.zeros(m.dof))
    goal = pose[:3, 3] + np.array([0.05, 0.02, -0.03])
    for _ in range(1500):
        tau = ctl.step(tb.q, tb.v, goal, pose[:3, :3])
        tb.step(tau)
    d = ctl.diagnostics
    assert d["position_error"] < 1e-3, d
    assert d["max_mid_range_distance"] < 1.0
    assert abs(tb.time - 1.5) < 1e-9


def test_controller_rejects_bad_targets() -> None:
    m = nine()
    ctl = opspace.Controller(m, "tool")
    q = m.mid_range()
    with pytest.raises(opspace.DimensionError, match=r"rotation.*\(3, 3\)"):
        ctl.step(q, np.zeros(9), [0, 0, 1], np.eye(2))
    with pytest.raises(opspace.DimensionError, match="non-finite"):
        ctl.step(q, np.zeros(9), [0, np.nan, 1], np.eye(3))
    with pytest.raises(ValueError, match="projector"):
        opspace.Controller(m, "tool", projector="other")  # type: ignore[arg-type]


def test_scenarios_return_summaries_and_time_series() -> None:
    m = nine()
    r = opspace.scenario_effective_mass(m, "tool", "mini_joint1", m.mid_range())
    s = r["summary"]["x"]
    assert abs(s["measured_kg"] - s["predicted_whole_kg"]) < 1e-3 * s["predicted_whole_kg"]
    assert s["macro_with_rigid_mini_kg"] > 10 * s["measured_kg"]
    d = opspace.scenario_dynamic_consistency(m, "tool", duration=0.5, amplitude=2.0)
    runs = d["runs"]
    assert set(runs) == {"undisturbed", "null_space_consistent", "null_space_pseudoinverse"}
    assert runs["undisturbed"]["q"].shape == (500, 9) and runs["undisturbed"]["ee_position"].shape == (500, 3)
    assert d["summary"]["deviation_consistent_m"] < 0.1 * d["summary"]["deviation_pseudoinverse_m"]


def test_prismatic_sweep_and_ellipsoid() -> None:
    cart = opspace.Model.from_urdf(ROBOTS / "cartesian_macro_mini.urdf")
    r = opspace.scenario_prismatic_sweep(cart, "tool", "mini_x_joint", [0.1, 10.0])
    factors = r["summary"]["factors"]
    assert [f["factor"] for f in factors] == [0.1, 10.0]
    for f in factors:
        assert abs(f["x"]["measured_kg"] - f["x"]["mini_alone_kg"]) < 1e-6
    m = nine()
    values, axes = m.inertia_ellipsoid(m.mid_range(), "tool")
    lam = m.task_inertia(m.mid_range(), "tool")[:3, :3]
    assert np.allclose(lam @ axes, axes * values, atol=1e-9)
    assert values[0] >= values[1] >= values[2] > 0
    d = opspace.scenario_dynamic_consistency(m, "tool", duration=0.1, amplitude=1.0)
    quat = d["runs"]["undisturbed"]["ee_orientation"]
    assert quat.shape == (100, 4) and np.allclose(np.linalg.norm(quat, axis=1), 1.0)


def test_priority_scenario_from_python() -> None:
    m = nine()
    r = opspace.scenario_priority(m, duration=0.5)
    h, f = r["summary"]["hierarchy"], r["summary"]["flat"]
    assert h["max_tool_position_error_m"] < 1e-3 < f["max_tool_position_error_m"]
    assert r["runs"]["hierarchy"]["q"].shape == (500, 9)


def test_mobile_manipulator_scenario_from_python() -> None:
    """The bundled mobile manipulator (a planar base: nq = 12, nv = 11): the tool's
    effective mass measured in rapier is the prediction, at most the arm's, and a geared
    macro makes the locked-arm base heavier, not the tool."""
    model = opspace.Model.from_urdf(ROBOTS / "mobile_panda.urdf")
    assert (model.nq, model.nv) == (12, 11)
    s = opspace.scenario_mobile(model, macro_armature=50.0)["summary"]
    assert s["macro_armature"] == 50.0
    for run in ("plain", "geared"):
        for axis in "xyz":
            e = s[run]["effective_mass"][axis]
            assert abs(e["measured_kg"] - e["predicted_whole_kg"]) < 1e-6 * e["predicted_whole_kg"]
            assert e["predicted_whole_kg"] <= e["mini_alone_kg"] * (1 + 1e-9)
    gx, px = s["geared"]["effective_mass"]["x"], s["plain"]["effective_mass"]["x"]
    assert gx["macro_with_rigid_mini_kg"] > px["macro_with_rigid_mini_kg"] + 25.0
    assert abs(gx["predicted_whole_kg"] - px["predicted_whole_kg"]) < 0.01 * px["predicted_whole_kg"]
    with pytest.raises(ValueError, match="'q'"):
        opspace.scenario_mobile(model, q=np.zeros(model.nv))


def test_testbed_simulates_a_free_flyer() -> None:
    """Testbed takes q of length nq and v of length nv: one step from rest of the Panda on
    a free-flyer equals ABA."""
    model = opspace.Model.from_urdf(ROBOTS / "panda.urdf", floating_base=True)
    q = model.integrate(model.neutral(), 0.3 * np.sin(np.arange(model.nv)))
    tb = opspace.Testbed(model, dt=1e-5)
    tb.set_state(q, np.zeros(model.nv))
    assert tb.q.shape == (model.nq,) and tb.v.shape == (model.nv,)
    tau = 0.1 * np.cos(np.arange(model.nv))
    qdd = model.aba(q, np.zeros(model.nv), tau)
    tb.step(tau)
    assert np.max(np.abs(tb.v / 1e-5 - qdd)) < 1e-8 * np.max(np.abs(qdd))
    with pytest.raises(ValueError, match="'q'"):
        tb.set_state(np.zeros(model.nv), np.zeros(model.nv))


def test_stacked_macro_mini_from_python() -> None:
    """Both hands of Talos on a floating trunk (legs, head and grippers locked): Eq. 5 and
    Theorem 1 for the stacked task (m = 12); one frame equals MacroMini."""
    full = opspace.Model.from_urdf(ROBOTS / "talos.urdf")
    lock = [j for j in full.joint_names if not j.startswith(("arm_", "torso_"))]
    model = opspace.Model.from_urdf(ROBOTS / "talos.urdf", floating_base=True, locked_joints=lock)
    hands = ["gripper_left_base_link", "gripper_right_base_link"]
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = model.integrate(model.mid_range(), rng.normal(size=model.nv))
        r = opspace.stacked_macro_mini(model, q, hands, "torso_1_joint")
        assert r["lambda_o"].shape == (12, 12) and r["eq5_residual"] < 1e-9
        assert np.all(r["ratios"] <= 1 + 1e-9) and np.all(r["ratios"] >= r["lower_bounds"] - 1e-9)
    m9 = nine()
    q = m9.mid_range()
    one = opspace.MacroMini(m9, "tool", "mini_joint1").analyze(q)
    st = opspace.stacked_macro_mini(m9, q, ["tool"], "mini_joint1")
    np.testing.assert_allclose(st["ratios"], one.ratios, rtol=1e-9)
    with pytest.raises(opspace.AssumptionError, match="m = 12"):
        opspace.stacked_macro_mini(m9, q, ["tool", "tool"], "mini_joint1")
