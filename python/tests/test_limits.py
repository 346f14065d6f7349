"""The controller within the robot's limits (`Controller(..., limits=True)`): the paper's
law when nothing binds, every effort limit kept when the law would exceed it, the active
limits named, a refused state raised as InfeasibleError with a fallback to send, and the
rapier scenario."""

import pickle

import numpy as np
import pytest

import opspace
from conftest import ROBOTS, nine


def pose(m: opspace.Model, q: np.ndarray, frame: str) -> tuple[np.ndarray, np.ndarray]:
    """(rotation, position) of `frame` at `q`."""
    t = m.frame_pose(q, frame)
    return t[:3, :3], t[:3, 3]


def panda() -> opspace.Model:
    return opspace.Model.from_urdf(
        ROBOTS / "panda.urdf", locked_joints={"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0}
    )


def test_equals_the_law_when_nothing_binds() -> None:
    m = nine()
    q, v = m.mid_range(), np.full(m.nv, 0.01)
    law = opspace.Controller(m, "tool", gains=(10.0, 10.0))
    qp = opspace.Controller(m, "tool", gains=(10.0, 10.0), limits=True)
    for c in (law, qp):
        c.add_damping(2.0)
    rot, pos = pose(m, q, "tool")
    t_law = law.step(q, v, pos + [0.002, 0.0, 0.0], rot)
    t_qp = qp.step(q, v, pos + [0.002, 0.0, 0.0], rot)
    assert qp.active_constraints == []
    assert np.abs(t_qp - t_law).max() <= 1e-8 * np.abs(t_law).max()
    residuals = qp.level_residuals
    assert residuals is not None
    r1, r2 = residuals
    assert r1 < 1e-6 and r2 >= 0.0
    assert law.level_residuals is None and not law.limits and qp.limits


def test_a_large_step_stays_within_the_effort_limits_and_names_them() -> None:
    m = panda()
    q, v = m.mid_range(), np.zeros(m.nv)
    rot, pos = pose(m, q, "panda_hand")
    law = opspace.Controller(m, "panda_hand", gains=(40.0, 40.0))
    qp = opspace.Controller(m, "panda_hand", gains=(40.0, 40.0), limits=True)
    target = pos + [0.0, 0.4, 0.0]
    effort = m.effort_limits
    assert np.max(np.abs(law.step(q, v, target, rot)) / effort) > 5.0
    tau = qp.step(q, v, target, rot)
    assert np.all(np.abs(tau) <= effort)
    active = qp.active_constraints
    assert active and all(k in ("effort", "velocity", "position") for k, _, _ in active)
    assert all(j in m.joint_names for _, j, _ in active)
    # Pickles keep the limits.
    again = pickle.loads(pickle.dumps(qp))
    assert again.limits
    np.testing.assert_array_equal(again.step(q, v, target, rot), tau)


def test_effort_overrides_and_bad_options() -> None:
    m = panda()
    q, v = m.mid_range(), np.zeros(m.nv)
    rot, pos = pose(m, q, "panda_hand")
    c = opspace.Controller(m, "panda_hand", gains=(40.0, 40.0), limits=True, effort_limits={"panda_joint1": 1.0})
    tau = c.step(q, v, pos + [0.0, 0.4, 0.0], rot)
    assert abs(tau[0]) <= 1.0
    with pytest.raises(opspace.UnknownNameError):
        opspace.Controller(m, "panda_hand", limits=True, effort_limits={"nope": 1.0})
    with pytest.raises(opspace.OptionError, match="effort"):
        opspace.Controller(m, "panda_hand", limits=True, effort_limits={"panda_joint2": -1.0})
    with pytest.raises(opspace.OptionError, match="dt"):
        opspace.Controller(m, "panda_hand", limits=True, limits_dt=0.0)
    with pytest.raises(opspace.OptionError, match="gravity"):
        opspace.Controller(m, "panda_hand", gravity="half")  # type: ignore[arg-type]
    with pytest.raises(opspace.OptionError, match="limits"):
        opspace.Controller(m, "panda_hand", effort_limits={"panda_joint1": 1.0})


def test_an_infeasible_state_raises_and_the_fallback_is_bounded() -> None:
    m = panda()
    small = {name: 1e-3 for name in m.joint_names}
    c = opspace.Controller(m, "panda_hand", limits=True, effort_limits=small)
    q = m.mid_range()
    k = m.idx_v("panda_joint4")
    q[m.idx_q("panda_joint4")] = m.upper_limits[k] - 1e-4
    v = np.zeros(m.nv)
    v[k] = 2.0
    with pytest.raises(opspace.InfeasibleError, match="panda_joint"):
        c.step(q, v, [0.3, 0.0, 0.5], np.eye(3))
    assert isinstance(opspace.InfeasibleError("x"), opspace.Error)
    tau = c.fallback(q, v)
    assert tau.shape == (m.nv,) and np.all(np.abs(tau) <= 1e-3)


def test_full_gravity_compensation_holds_the_null_space() -> None:
    m = panda()
    q, v = m.mid_range() + 0.1, np.zeros(m.nv)
    rot, pos = pose(m, q, "panda_hand")
    task = opspace.Controller(m, "panda_hand").step(q, v, pos, rot)
    full = opspace.Controller(m, "panda_hand", gravity="full").step(q, v, pos, rot)
    # At rest on target Γ = p-part only, vs all of g(q).
    np.testing.assert_allclose(full, m.gravity_forces(q), atol=1e-9 * np.abs(full).max())
    assert np.abs(task - full).max() > 1e-3


def test_the_rapier_scenario_keeps_every_limit() -> None:
    r = opspace.scenario_limits(nine(), duration=1.5)
    qp, clipped = r["summary"]["qp"], r["summary"]["clipped"]
    assert qp["position_violations"] == 0 and qp["velocity_violations"] == 0
    assert qp["effort_violations"] == 0
    assert clipped["position_violations"] > 0
    assert clipped["peak_requested_effort_ratio"] > 1.0


def test_hostile_corners() -> None:
    m = panda()
    # The Λ regularization has no meaning for the QP: refused, not ignored.
    with pytest.raises(opspace.OptionError, match="no effect"):
        opspace.Controller(m, "panda_hand", limits=True, regularization=("damped", 0.1))
    # A joint of several coordinates is named by coordinate.
    talos = opspace.Model.from_urdf(ROBOTS / "talos.urdf", floating_base=True)
    with pytest.raises(opspace.OptionError, match="coordinates"):
        opspace.Controller(talos, "gripper_left_base_link", limits=True, effort_limits={"root_joint": 1e-3})
    # Nothing of an earlier step survives a failed one.
    c = opspace.Controller(m, "panda_hand", limits=True, effort_limits={n: 1e-3 for n in m.joint_names})
    assert c.level_residuals is None or all(np.isnan(c.level_residuals))
    q, v = m.mid_range(), np.zeros(m.nv)
    rot, pos = pose(m, q, "panda_hand")
    c.step(q, v, pos, rot)
    k = m.idx_v("panda_joint4")
    q[m.idx_q("panda_joint4")] = m.upper_limits[k] - 1e-4
    v[k] = 2.0
    with pytest.raises(opspace.InfeasibleError, match="panda_joint4"):
        c.step(q, v, pos, rot)
    assert c.active_constraints == []
    assert c.level_residuals is not None and all(np.isnan(c.level_residuals))
    with pytest.raises(opspace.OptionError, match="dt"):
        opspace.Controller(m, "panda_hand", limits=True, limits_dt=5e-324)


def test_solve_qp_at_any_scale_and_with_repeated_equalities() -> None:
    for s in (1e-20, 1.0, 1e200):
        x, active = opspace.solve_qp(np.eye(2), np.zeros(2), inequalities=([[s, 0.0]], [s]))
        np.testing.assert_allclose(x, [1.0, 0.0], atol=1e-12)
        assert active == [0]
    x, _ = opspace.solve_qp(np.eye(2), np.zeros(2), equalities=([[1.0, 0.0], [1.0, 0.0], [2.0, 0.0]], [1.0, 1.0, 2.0]))
    np.testing.assert_allclose(x, [1.0, 0.0], atol=1e-12)
    with pytest.raises(opspace.InfeasibleError, match="contradicts"):
        opspace.solve_qp(np.eye(2), np.zeros(2), equalities=([[1.0, 0.0], [1.0, 0.0]], [1.0, 2.0]))


def test_options_that_would_do_nothing_are_refused() -> None:
    m = panda()
    for kw in ({"limits_dt": 0.002}, {"braking": 0.4}, {"limits_margin": 0.01}):
        with pytest.raises(opspace.OptionError, match="limits=True"):
            opspace.Controller(m, "panda_hand", **kw)  # type: ignore[arg-type]
    with pytest.raises(opspace.OptionError, match="no effect"):
        opspace.Controller(m, "panda_hand", limits=True, damping=1e-3)
    c = opspace.Controller(m, "panda_hand", limits=True)
    with pytest.raises(opspace.OptionError, match="no effect"):
        c.set_regularization(("damped", 1e-3))
    for bad in (0.0, 1.0, float("nan"), -0.1, 1e-300):
        with pytest.raises(opspace.OptionError, match="threshold"):
            opspace.Controller(m, "panda_hand", regularization=("selective", bad))
    # Diagnostics of a failed step are NaN, not the previous step's.
    small = {name: 1e-3 for name in m.joint_names}
    c = opspace.Controller(m, "panda_hand", limits=True, effort_limits=small)
    q, v = m.mid_range(), np.zeros(m.nv)
    rot, pos = pose(m, q, "panda_hand")
    c.step(q, v, pos + [0.1, 0, 0], rot)
    k = m.idx_v("panda_joint4")
    q[m.idx_q("panda_joint4")] = m.upper_limits[k] - 1e-4
    v[k] = 2.0
    with pytest.raises(opspace.InfeasibleError):
        c.step(q, v, pos, rot)
    assert np.isnan(c.diagnostics.position_error)
