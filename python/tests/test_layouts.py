"""Every entry point on every joint kind: a continuous-joint arm (the Kinova: nq 9, nv 6),
the same arm on a free-flyer (nq 16, nv 12), a planar-base mobile manipulator (the mobile
Panda: nq 12, nv 11) and TIAGo on a planar base. Each array has the documented width (nq
for configurations, nv for velocities, accelerations and torques), and each scalar of a
summary is recomputed from the raw arrays."""

from __future__ import annotations

import pathlib
import pickle
import subprocess

import numpy as np
import pytest

import opspace
from conftest import ROBOTS, ROOT

CASES = {
    # name: (loader, frame, first mini joint)
    "continuous": (lambda: opspace.Model.from_urdf(ROBOTS / "kinova.urdf"), "j2s6s200_end_effector", "j2s6s200_joint_1"),
    "floating": (
        lambda: opspace.Model.from_urdf(ROBOTS / "kinova.urdf", floating_base=True),
        "j2s6s200_end_effector",
        "j2s6s200_joint_1",
    ),
    "planar": (lambda: opspace.Model.from_urdf(ROBOTS / "mobile_panda.urdf"), "tool", "panda_joint1"),
}


@pytest.fixture(params=list(CASES))
def case(request):
    load, frame, split = CASES[request.param]
    m = load()
    assert m.nq > m.nv, request.param  # every case has nq ≠ nv
    return request.param, m, frame, split


def test_layout_is_consistent(case) -> None:
    """`joints` tiles q and v exactly; the velocity and configuration names have nv and nq
    entries; `idx_q`/`idx_v` agree with `joints`."""
    _, m, _, _ = case
    iq = iv = 0
    for j in m.joints:
        assert (j.idx_q, j.idx_v) == (iq, iv), j
        assert m.idx_q(j.name) == j.idx_q and m.idx_v(j.name) == j.idx_v
        assert m.joint_names[m.joint_id(j.name)] == j.name
        iq, iv = iq + j.nq, iv + j.nv
    assert (iq, iv) == (m.nq, m.nv)
    assert len(m.velocity_names) == m.nv and len(set(m.velocity_names)) == m.nv
    assert len(m.configuration_names) == m.nq and len(set(m.configuration_names)) == m.nq
    for arr in (m.lower_limits, m.upper_limits, m.velocity_limits, m.effort_limits, m.armature):
        assert np.shape(arr) == (m.nv,)
    with pytest.warns(DeprecationWarning):
        assert m.joint_index(m.joint_names[-1]) == m.idx_v(m.joint_names[-1])


def test_single_calls_and_batches_have_the_documented_widths(case) -> None:
    _, m, frame, _ = case
    nq, nv = m.nq, m.nv
    q = m.random_configuration(3)
    v = np.linspace(-1, 1, nv)
    assert q.shape == (nq,) and m.neutral().shape == (nq,) and m.mid_range().shape == (nq,)
    assert m.integrate(q, v, 0.1).shape == (nq,) and m.difference(q, m.neutral()).shape == (nv,)
    assert m.mass_matrix(q).shape == (nv, nv)
    for f in (m.gravity_forces(q), m.rnea(q, v, v), m.aba(q, v, v), m.nonlinear_effects(q, v)):
        assert f.shape == (nv,)
    assert m.jacobian(q, frame).shape == (6, nv)
    os_ = m.operational_space(q, v, frame)
    assert os_["A"].shape == (nv, nv) and os_["J"].shape == (6, nv) and os_["Jbar"].shape == (nv, 6)
    assert os_["NT"].shape == (nv, nv) and os_["b"].shape == (nv,) and os_["g"].shape == (nv,)
    qs = m.random_configuration(5, 4)
    vs = np.tile(v, (4, 1))
    assert qs.shape == (4, nq)
    assert m.mass_matrix_batch(qs).shape == (4, nv, nv)
    assert m.rnea_batch(qs, vs, vs).shape == (4, nv)
    assert m.aba_batch(qs, vs, vs).shape == (4, nv)
    assert m.jacobian_batch(qs, frame).shape == (4, 6, nv)
    # Every configuration coordinate's name gives its own index in q.
    assert [m.idx_q(c) for c in m.configuration_names] == list(range(nq))
    assert m.task_inertia_batch(qs, frame).shape == (4, 6, 6)
    assert m.operational_space_batch(qs, vs, frame)["NT"].shape == (4, nv, nv)
    # Each batch row is the single call.
    np.testing.assert_allclose(m.mass_matrix_batch(qs)[2], m.mass_matrix(qs[2]), rtol=0, atol=1e-12)
    # Lengths are checked: a configuration of nv entries is refused, not misread.
    with pytest.raises(opspace.DimensionError):
        m.mass_matrix(np.zeros(nv))
    with pytest.raises(opspace.DimensionError):
        m.rnea(q, np.zeros(nq), np.zeros(nv))


def test_controller_macro_mini_and_testbed_widths(case) -> None:
    name, m, frame, split = case
    nq, nv = m.nq, m.nv
    q = m.random_configuration(11)
    ctl = opspace.Controller(m, frame)
    ctl.add_posture(m.neutral(), 1.0)
    ctl.add_damping(1.0)
    T = m.frame_pose(q, frame)
    tau = ctl.step(q, np.zeros(nv), T[:3, 3], T[:3, :3])
    assert tau.shape == (nv,) and np.all(np.isfinite(tau))
    # On the fixed Kinova the macro is joint 1 and the five-joint mini takes a position task.
    pos = name == "continuous"
    mm = opspace.MacroMini(m, frame, "j2s6s200_joint_2" if pos else split, position_only=pos,
                           regularization=("damped", 1e-4))
    dim = 3 if pos else 6
    r = mm.analyze(q)
    assert r.lambda_o.shape == (dim, dim) and mm.n_macro + mm.n_mini == nv
    assert r.a_bar_c.shape == (nv, nv)
    batch = mm.analyze_batch(m.random_configuration(2, 3), on_singular="nan")
    assert batch["ratios"].shape == (3, dim) and batch["singular"].shape == (3,)
    tb = opspace.Testbed(m, dt=1e-3)
    tb.set_state(q, np.zeros(nv))
    tb.step(m.gravity_forces(q))
    assert tb.q.shape == (nq,) and tb.v.shape == (nv,)
    back = pickle.loads(pickle.dumps(tb))
    np.testing.assert_allclose(back.q, tb.q, rtol=0, atol=1e-14)
    np.testing.assert_allclose(back.v, tb.v, rtol=0, atol=1e-14)
    assert back.time == tb.time > 0
    # The restored testbed continues as the original does.
    tb.step(np.zeros(nv))
    back.step(np.zeros(nv))
    np.testing.assert_allclose(back.q, tb.q, atol=1e-12)


def test_scenario_runs_have_nq_and_nv_columns_and_their_summaries_recompute(case) -> None:
    name, m, frame, split = case
    if name == "continuous":
        # The Kinova's mid-range is a singular pose; TIAGo's wheels are continuous too.
        m, frame = opspace.Model.from_urdf(ROBOTS / "tiago.urdf"), "arm_tool_link"
        assert m.nq > m.nv
    nq, nv = m.nq, m.nv
    res = opspace.scenario_dynamic_consistency(m, frame, duration=0.05)
    for label, run in res["runs"].items():
        steps = run["t"].shape[0]
        assert run["q"].shape == (steps, nq), label
        assert run["v"].shape == (steps, nv) and run["tau"].shape == (steps, nv), label
        assert run["ee_position"].shape == (steps, 3)
    if name != "planar":
        return  # the Kinova's continuous joints have no mid-range to coordinate
    res = opspace.scenario_dextrous_coordination(m, frame, split, [0.1, 0.0, 0.0], duration=0.3)
    start = m.idx_v(split)
    mini = range(start, nv)
    lo, hi = m.lower_limits[start:], m.upper_limits[start:]
    for label, run in res["runs"].items():
        assert run["q"].shape[1] == nq and run["v"].shape[1] == nv
        x = m.joint_positions(run["q"][-1])[list(mini)]
        mean = float(np.mean(np.abs(x - 0.5 * (lo + hi)) / (0.5 * (hi - lo))))
        summary = res["summary"][label]
        assert summary["final_mean_mid_range_distance"] == pytest.approx(mean, rel=1e-9), label
        assert summary["final_mean_mid_range_distance"] <= summary["max_mid_range_distance"] + 1e-12


def test_cli_csv_has_as_many_columns_in_its_header_as_in_its_rows(tmp_path: pathlib.Path) -> None:
    """`opspace simulate dextrous` on the planar-base mobile Panda: the CSV's header and
    rows have the same width, q has nq columns and qd, tau nv; `viz.read_run` reads the
    tool's path as the run recorded it."""
    from conftest import opspace_exe

    exe = opspace_exe()
    out = tmp_path / "run"
    subprocess.run(
        [str(exe), "simulate", "dextrous", "--robot", str(ROBOTS / "mobile_panda.urdf"), "--frame", "tool",
         "--split", "panda_joint1", "--duration", "0.2", "--out", str(out)],
        check=True, capture_output=True, text=True, env={"OPSPACE_PYTHON": "/nonexistent", "PATH": "/usr/bin:/bin"},
    )
    m = opspace.Model.from_urdf(ROBOTS / "mobile_panda.urdf")
    csvs = sorted(out.glob("dextrous_coordination_*.csv"))
    assert csvs
    for csv in csvs:
        lines = csv.read_text().splitlines()
        head = lines[0].split(",")
        assert all(len(line.split(",")) == len(head) for line in lines[1:]), csv
        assert sum(h.startswith("q") and h[1:].isdigit() for h in head) == m.nq
        assert sum(h.startswith("qd") for h in head) == m.nv
        assert sum(h.startswith("tau") for h in head) == m.nv
        from opspace.viz import read_run

        run = read_run(csv, m.nq)
        q_last = run["q"][-1]
        T = m.frame_pose(q_last, "tool")
        np.testing.assert_allclose(run["ee_position"][-1], T[:3, 3], atol=1e-6)
        with pytest.raises(opspace.OptionError):
            read_run(csv, m.nv)  # another robot's width is refused
