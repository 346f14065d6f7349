"""One set of names across Rust and Python (docs/names.md): the new spellings, the
deprecated ones still working with a DeprecationWarning naming the new one, and the one
convention each of effective masses, ellipsoids and results follows."""

from __future__ import annotations

import collections.abc
import json
import pickle
import warnings
from typing import Any, cast

import numpy as np
import pytest

import opspace
import opspace.plot
import opspace.types
from conftest import ROBOTS, nine
from opspace import _native


# Gravity: `gravity_forces` is g(q), `gravity_vector` the field; bare `gravity` is deprecated.


def test_gravity_forces_and_the_deprecated_gravity() -> None:
    m = nine()
    q = m.mid_range()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        g = m.gravity_forces(q)
        gs = m.gravity_forces_batch(np.array([q, q]))
        np.testing.assert_array_equal(m.gravity_vector, [0.0, 0.0, -9.81])
    assert g.shape == (m.nv,) and np.any(g != 0.0)
    np.testing.assert_array_equal(gs, [g, g])
    with pytest.warns(DeprecationWarning, match=r"Model\.gravity_forces\(q\)"):
        old = m.gravity(q)
    np.testing.assert_array_equal(old, g)
    with pytest.warns(DeprecationWarning, match="gravity_forces_batch"):
        old_batch = m.gravity_batch(np.array([q, q]))
    np.testing.assert_array_equal(old_batch, gs)
    # The `g` of the operational-space results is the same g(q).
    np.testing.assert_allclose(m.operational_space(q, np.zeros(m.nv), "tool").g, g, rtol=1e-12)


# Regularization: `regularization=` forms Λ near singularities; `damping=` is deprecated.


def test_controller_regularization_and_the_deprecated_damping() -> None:
    m = nine()
    q, v = m.mid_range(), np.zeros(m.nv)
    goal = m.frame_pose(q, "tool")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        new = opspace.Controller(m, "tool", regularization=("damped", 1e-3))
        tau_new = new.step(q, v, goal[:3, 3] + 0.01, goal[:3, :3])
        opspace.Controller(m, "tool", regularization=("truncated", 1e-9)).step(q, v, goal[:3, 3], goal[:3, :3])
        opspace.Controller(m, "tool", regularization=None).step(q, v, goal[:3, 3], goal[:3, :3])
    with pytest.warns(DeprecationWarning, match=r"regularization=\('damped', δ\)"):
        old = opspace.Controller(m, "tool", damping=1e-3)
    np.testing.assert_array_equal(old.step(q, v, goal[:3, 3] + 0.01, goal[:3, :3]), tau_new)
    with pytest.raises(opspace.OptionError, match="not both"):
        opspace.Controller(m, "tool", regularization=("damped", 1e-3), damping=1e-3)
    with pytest.raises(opspace.OptionError):
        opspace.Controller(m, "tool", regularization=("damped", -1.0))
    with pytest.raises(opspace.OptionError), warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        opspace.Controller(m, "tool", damping=float("nan"))
    # `damping=` is keyword-only: the seventh positional argument is the regularization.
    with pytest.raises(opspace.OptionError, match="regularization"):
        opspace.Controller(m, "tool", False, None, (20.0, 20.0), "consistent", cast(Any, 1e-3))


def test_controller_regularization_pickles_and_old_pickles_still_load() -> None:
    m = nine()
    q, v = m.mid_range(), np.zeros(m.nv)
    goal = m.frame_pose(q, "tool")
    regs: list[opspace.types.Regularization | None] = [("damped", 1e-3), ("truncated", 1e-6), None]
    for reg in regs:
        ctl = opspace.Controller(m, "tool", regularization=reg)
        ctl.add_damping(5.0)
        back = pickle.loads(pickle.dumps(ctl))
        np.testing.assert_array_equal(
            back.step(q, v, goal[:3, 3] + 0.01, goal[:3, :3]), ctl.step(q, v, goal[:3, 3] + 0.01, goal[:3, :3])
        )
    # A pickle of the release before `regularization=` held the damping δ as a number.
    ref = opspace.Controller(m, "tool", regularization=("damped", 1e-3))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        old = _native._controller(m, ("tool", False, None, (20.0, 20.0), "consistent", 1e-3), [])
    np.testing.assert_array_equal(
        old.step(q, v, goal[:3, 3], goal[:3, :3]), ref.step(q, v, goal[:3, 3], goal[:3, :3])
    )


# Joints by name: every API that takes joints takes their names, or velocity indices.


def test_joint_arguments_take_names_or_indices() -> None:
    m = nine()
    q = m.mid_range() + 0.2
    v = np.zeros(m.nv)
    goal = m.frame_pose(m.mid_range(), "tool")
    names = [f"mini_joint{k}" for k in range(1, 7)]
    indices = [m.idx_v(n) for n in names]
    mixed: list[int | str] = [n if k % 2 else i for k, (n, i) in enumerate(zip(names, indices))]
    taus, diags = [], []
    for joints in (names, indices, mixed):
        ctl = opspace.Controller(m, "tool")
        ctl.add_dextrous(joints, 50.0)
        ctl.monitor_joints(joints)
        taus.append(ctl.step(q, v, goal[:3, 3], goal[:3, :3]))
        diags.append(ctl.diagnostics.max_mid_range_distance)
        # and they pickle as velocity indices
        back = pickle.loads(pickle.dumps(ctl))
        np.testing.assert_array_equal(back.step(q, v, goal[:3, 3], goal[:3, :3]), taus[-1])
    np.testing.assert_array_equal(taus[0], taus[1])
    np.testing.assert_array_equal(taus[0], taus[2])
    assert diags[0] == diags[1] == diags[2] > 0
    ctl = opspace.Controller(m, "tool")
    with pytest.raises(opspace.UnknownNameError):
        ctl.add_dextrous(["no_such_joint"], 1.0)
    with pytest.raises(opspace.UnknownNameError):
        ctl.monitor_joints(["no_such_joint"])
    with pytest.raises(opspace.ArgumentTypeError):
        ctl.monitor_joints(cast(Any, "mini_joint1"))
    with pytest.raises(opspace.ArgumentTypeError):
        ctl.add_dextrous(cast(Any, [1.5]), 1.0)


# `v` for velocities: `Testbed.qd` and a run's "qd" are deprecated.


def test_testbed_v_and_the_deprecated_qd() -> None:
    m = nine()
    tb = opspace.Testbed(m, dt=1e-3)
    tb.set_state(m.mid_range(), np.linspace(-0.1, 0.1, m.nv))
    tb.step(m.gravity_forces(tb.q))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        v = tb.v
    with pytest.warns(DeprecationWarning, match=r"Testbed\.v"):
        qd = tb.qd
    np.testing.assert_array_equal(qd, v)


def test_scenario_runs_hold_v_and_the_deprecated_qd() -> None:
    m = nine()
    r = opspace.scenario_dynamic_consistency(m, "tool", duration=0.05, amplitude=1.0)
    assert isinstance(r, opspace.types.Scenario) and r.name == r["name"]
    for label, run in r.runs.items():
        assert isinstance(run, opspace.types.Run), label
        assert "qd" not in run and run.v.shape == (len(run.t), m.nv)
        np.testing.assert_array_equal(run["v"], run.v)
        with pytest.warns(DeprecationWarning, match="'v'"):
            old = run["qd"]
        np.testing.assert_array_equal(old, run.v)
        with pytest.warns(DeprecationWarning):
            np.testing.assert_array_equal(run.qd, run.v)
        with pytest.warns(DeprecationWarning):
            np.testing.assert_array_equal(run.get("qd"), run.v)
    back = pickle.loads(pickle.dumps(r))
    assert type(back) is opspace.types.Scenario and type(back.runs["undisturbed"]) is opspace.types.Run
    np.testing.assert_array_equal(back.runs["undisturbed"].v, r.runs["undisturbed"].v)


# Effective masses: (moving, pushed), whole before mini, everywhere.


def test_effective_masses_are_moving_then_pushed_everywhere() -> None:
    m = nine()
    q = m.mid_range()
    u = np.array([1.0, 0.0, 0.0])
    moving, pushed = m.effective_mass(q, "tool", u)
    lam = m.task_inertia(q, "tool", position_only=True)
    assert moving == pytest.approx(u @ lam @ u, rel=1e-12)
    assert pushed == pytest.approx(1.0 / (u @ np.linalg.solve(lam, u)), rel=1e-12)
    mm = opspace.MacroMini(m, "tool", "mini_joint1")
    mm.analyze(q)
    whole_moving, whole_pushed, mini_moving, mini_pushed = mm.effective_masses(u)
    assert whole_pushed == pytest.approx(pushed, rel=1e-9) and whole_moving >= moving - 1e-12
    assert mini_moving >= mini_pushed - 1e-12
    b = mm.analyze_batch(q[None, :], directions=u[None, :])
    np.testing.assert_allclose(b.effective_masses[0, 0], [whole_moving, whole_pushed, mini_moving, mini_pushed], rtol=1e-12)
    pytest.importorskip("pyarrow")
    study = pytest.importorskip("opspace.study")
    t = study.run(m, "tool", "mini_joint1", configurations=q[None, :], directions={"x": [1, 0, 0]})
    cols = [c for c in t.column_names if c.startswith("mass_")]
    assert cols == ["mass_whole_moving_x", "mass_whole_pushed_x", "mass_mini_moving_x", "mass_mini_pushed_x"]
    np.testing.assert_allclose([t[c][0].as_py() for c in cols], b.effective_masses[0, 0], rtol=1e-12)


# Ellipsoids: semi-axes scale · λᵢ (kg at scale 1), in plot and viz alike.


def test_one_ellipsoid_convention_in_plot_and_viz() -> None:
    lam = np.diag([4.0, 1.0, 0.25])
    x, y, z = opspace.plot.ellipsoid_points(lam, n=9)
    assert np.isclose(np.max(x), 4.0) and np.isclose(np.max(y), 1.0) and np.isclose(np.max(z), 0.25)
    m = nine()
    q = m.mid_range()
    values, axes = m.inertia_ellipsoid(q, "tool")
    block = m.task_inertia(q, "tool")[:3, :3]
    half, rot = opspace.plot.ellipsoid_axes(block)
    np.testing.assert_allclose(half, values, rtol=1e-10)
    np.testing.assert_allclose(np.abs(rot.T @ axes), np.eye(3), atol=1e-8)
    assert np.linalg.det(rot) == pytest.approx(1.0)
    pytest.importorskip("rerun")
    viz = pytest.importorskip("opspace.viz")
    viz_half, quat = viz.ellipsoid(block, 0.5)
    np.testing.assert_allclose(viz_half, 0.5 * values, rtol=1e-10)
    assert len(quat) == 4


# Results: attribute and mapping access alike, typed; a missing key is a ResultKeyError.


def check_result(r: Any, keys: list[str]) -> None:
    as_object: object = r
    assert isinstance(as_object, collections.abc.Mapping), type(r)
    assert list(r.keys())[: len(keys)] == keys or set(keys) <= set(r.keys()), (list(r.keys()), keys)
    for k in keys:
        a, b = getattr(r, k), r[k]
        if isinstance(a, np.ndarray):
            np.testing.assert_array_equal(a, b)
        else:
            assert a == b or (a is None and b is None), k
    assert set(dict(r)) == set(r.keys()) and len(r) == len(list(r))
    assert r.get("no_such_key", 7) == 7 and "no_such_key" not in r
    assert set(r.to_dict()) == set(r.keys())
    with pytest.raises(opspace.ResultKeyError):
        r["no_such_key"]
    with pytest.raises(AttributeError):
        r.no_such_key


def test_every_result_has_attribute_and_mapping_access() -> None:
    m = nine()
    q, v = m.mid_range(), np.zeros(m.nv)
    qs = m.random_configuration(3, 4)
    check_result(m.operational_space(q, v, "tool"), ["A", "J", "Lambda", "Jbar", "NT", "b", "g", "jdot_qdot", "mu", "p"])
    os_batch = m.operational_space_batch(qs, np.zeros((4, m.nv)), "tool")
    assert isinstance(os_batch, opspace.types.OperationalSpace)
    check_result(os_batch, ["A", "J", "Lambda", "Jbar", "NT", "b", "g", "jdot_qdot", "mu", "p"])
    mm = opspace.MacroMini(m, "tool", "mini_joint1")
    r = mm.analyze(q)
    check_result(r, ["lambda_o", "lambda_m", "lambda_m_world", "omega", "v_shift", "a_bar_c", "lambda_bar_c",
                     "lambda_bar_c_norm", "eig_o", "eig_m", "ratios", "lower_bounds", "eq5_residual",
                     "a22_residual", "eq1_residual"])
    assert dict(**r)["ratios"] is not None
    back = pickle.loads(pickle.dumps(r))
    np.testing.assert_array_equal(back["ratios"], r.ratios)
    b = mm.analyze_batch(qs, directions=[[1.0, 0.0, 0.0]])
    assert isinstance(b, opspace.types.MacroMiniBatch) and isinstance(b, dict)
    check_result(b, ["ratios", "lower_bounds", "eig_o", "eig_m", "eq5_residual", "lambda_bar_c_norm", "singular",
                     "effective_masses"])
    stats = mm.sample_theorem1(20, seed=3)
    assert isinstance(stats, opspace.types.Theorem1Statistics)
    check_result(stats, ["samples", "analyzed", "singular", "min_ratio", "max_ratio", "min_margin",
                         "max_eq5_residual", "ratio_stats"])
    assert isinstance(stats.ratio_stats[0], opspace.types.RatioStatistics)
    check_result(stats.ratio_stats[0], ["k", "min", "median", "max", "share_bound_tight"])
    json.dumps(stats)  # still plain JSON
    st = opspace.stacked_macro_mini(m, q, ["tool"], "mini_joint1")
    assert isinstance(st, opspace.types.StackedMacroMini)
    check_result(st, ["lambda_o", "lambda_m", "lambda_m_world", "omega", "lambda_bar_c", "eig_o", "eig_m", "ratios",
                      "lower_bounds", "lambda_bar_c_norm", "eq5_residual", "a22_residual"])
    ctl = opspace.Controller(m, "tool")
    ctl.monitor_joints(["mini_joint1"])
    pose = m.frame_pose(q, "tool")
    ctl.step(q, v, pose[:3, 3], pose[:3, :3])
    assert isinstance(ctl.diagnostics, opspace.types.Diagnostics)
    check_result(ctl.diagnostics, ["position_error", "orientation_error", "lambda_rcond", "max_mid_range_distance",
                                   "mean_mid_range_distance"])
    li = m.link_inertias
    first = next(iter(li.values()))
    assert isinstance(first, opspace.types.LinkInertia)
    check_result(first, ["mass", "com", "inertia"])
    check_result(m.body_inertias()[0], ["mass", "com", "inertia"])
    for res in (b, stats, st, first):
        back2 = pickle.loads(pickle.dumps(res))
        assert type(back2) is type(res) and set(back2) == set(res)


def test_results_keep_working_as_dicts() -> None:
    m = nine()
    mm = opspace.MacroMini(m, "tool", "mini_joint1")
    b = mm.analyze_batch(m.random_configuration(1, 3))
    assert "effective_masses" not in b  # only with directions
    with pytest.raises(opspace.ResultKeyError, match="effective_masses"):
        b["effective_masses"]
    with pytest.raises(KeyError):  # and a KeyError, as a dict's
        b["effective_masses"]
    plain = {**b}
    assert type(plain) is dict and plain.keys() == b.keys()
    b2 = opspace.types.MacroMiniBatch(b)
    assert b2 == b and b2.ratios is b.ratios
    assert "MacroMiniBatch(" in repr(b)


def test_payload_names_and_the_deprecated_payloads() -> None:
    held = nine().with_payload("tool", 0.5, name="box")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert held.payload_names == ["box"]
    with pytest.warns(DeprecationWarning, match="payload_names"):
        assert held.payloads == ["box"]


def test_the_names_table_covers_the_public_api() -> None:
    """docs/names.md names every public class, function and attribute of the package,
    and every deprecated spelling."""
    import re

    from conftest import ROOT

    text = (ROOT / "docs" / "names.md").read_text()
    missing = []
    for name in opspace.__all__:
        obj = getattr(opspace, name)
        if name != "types" and not re.search(r"\b" + re.escape(name) + r"\b", text):
            missing.append(name)
        if isinstance(obj, type) and not issubclass(obj, BaseException):
            missing += [f"{name}.{a}" for a in dir(obj) if not a.startswith("_") and not re.search(rf"\b{a}\b", text)]
    assert not missing, missing
    deprecated = text[text.index("## Deprecated spellings"):]
    for old in ["Model.gravity(q)", "Model.gravity_batch", "Model::gravity()", "damping=δ", "Testbed.qd", '"qd"',
                "Model.payloads", "joint_index"]:
        assert old in deprecated, old
