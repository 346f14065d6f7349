"""The Python API: agreement with the Rust side's fixtures, the paper's claims through
the bindings, batch calls, and the exceptions of bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest

import opspace
from conftest import ROBOTS, ROOT, nine, random_q


def test_basic_names_and_shapes() -> None:
    m = nine()
    assert m.dof == 9 and len(m.joint_names) == 9 and "tool" in m.frame_names
    q = m.mid_range()
    assert m.frame_pose(q, "tool").shape == (4, 4)
    assert m.jacobian(q, "tool").shape == (6, 9)
    assert m.jacobian(q, "tool", reference="local").shape == (6, 9)
    assert m.mass_matrix(q).shape == (9, 9)
    assert m.task_inertia(q, "tool").shape == (6, 6)
    assert m.task_inertia(q, "tool", position_only=True).shape == (3, 3)
    assert np.all(m.lower_limits < m.upper_limits)
    # Sequences and other float dtypes are accepted.
    assert np.allclose(m.mass_matrix(list(q)), m.mass_matrix(q.astype(np.float32).astype(np.float64)))


def test_same_numbers_as_the_rust_side() -> None:
    """The fixture the Rust tests compare with (tests/fixtures/pinocchio) is met here too."""
    fx = json.loads((ROOT / "tests/fixtures/pinocchio/ur5.json").read_text())
    m = opspace.Model.from_urdf(ROBOTS / "ur5.urdf")
    perm = [m.idx_v(n) for n in fx["joint_names"]]
    for s in fx["samples"][:5]:
        q = np.zeros(m.dof)
        q[perm] = s["q"]
        A = np.zeros((m.dof, m.dof))
        A[np.ix_(perm, perm)] = np.array(s["mass_matrix"])
        assert np.max(np.abs(m.mass_matrix(q) - A)) < 1e-12


def test_dynamics_identities(rng) -> None:
    m = nine()
    for _ in range(5):
        q, v, tau = random_q(m, rng), rng.normal(size=9), rng.normal(size=9)
        A = m.mass_matrix(q)
        qdd = m.aba(q, v, tau)
        assert np.allclose(A @ qdd + m.nonlinear_effects(q, v), tau, atol=1e-9)
        assert np.allclose(m.bias_forces(q, v) + m.gravity_forces(q), m.nonlinear_effects(q, v))
        assert np.allclose(m.rnea(q, v, qdd), tau, atol=1e-9)


def test_operational_space_set(rng) -> None:
    m = nine()
    q, v = m.mid_range(), rng.normal(size=9) * 0.3
    d = m.operational_space(q, v, "tool")
    A, J, L, Jb, NT = d["A"], d["J"], d["Lambda"], d["Jbar"], d["NT"]
    assert np.allclose(L, np.linalg.inv(J @ np.linalg.solve(A, J.T)))
    assert np.allclose(J @ Jb, np.eye(6), atol=1e-9)
    assert np.max(np.abs(J @ np.linalg.solve(A, NT))) < 1e-9  # Eq. 12
    assert np.allclose(d["p"], Jb.T @ d["g"])
    assert np.allclose(d["mu"], Jb.T @ d["b"] - L @ d["jdot_qdot"])
    moving, pushed = m.effective_mass(q, "tool", [1.0, 0.0, 0.0])
    assert 0 < pushed <= moving


def test_operational_space_result_is_a_mapping_with_attributes(rng) -> None:
    """The set is a read-only mapping (arrays made on access, a new array each time),
    with the same arrays as attributes, as a dict and after pickling."""
    import collections.abc
    import pickle

    m = nine()
    q, v = m.mid_range(), rng.normal(size=9) * 0.3
    r = m.operational_space(q, v, "tool")
    keys = ["A", "J", "Lambda", "Jbar", "NT", "b", "g", "jdot_qdot", "mu", "p"]
    assert isinstance(r, collections.abc.Mapping) and list(r) == keys == r.keys() and len(r) == 10
    assert "Lambda" in r and "nope" not in r and 3 not in r
    shapes = {"A": (9, 9), "J": (6, 9), "Lambda": (6, 6), "Jbar": (9, 6), "NT": (9, 9), "b": (9,), "g": (9,)}
    d = dict(r)
    back = pickle.loads(pickle.dumps(r))
    for k in keys:
        assert np.array_equal(getattr(r, k), r[k]) and np.array_equal(d[k], r[k])
        assert np.array_equal(back[k], r[k]) and np.array_equal(r.to_dict()[k], r[k])
        assert r[k] is not r[k]  # a new array each access
        if k in shapes:
            assert r[k].shape == shapes[k], k
    assert [k for k, _ in r.items()] == keys and len(r.values()) == 10
    assert r.get("nope") is None and r.get("nope", 5) == 5
    with pytest.raises(KeyError, match="nope"):
        r["nope"]
    # Writing into an array does not change the result.
    a = r["A"]
    a[:] = 0
    assert np.array_equal(r["A"], d["A"])
    with pytest.raises(ValueError, match="numbers"):
        opspace._native._operational_space_result(9, 6, [0.0] * 3)
    # Sizes whose product wraps around are refused too, not read past the buffer.
    with pytest.raises(ValueError, match="numbers"):
        opspace._native._operational_space_result(2**32, 0, [])
    # The stacked set is the same kind of object.
    s = m.operational_space(q, v, ["tool", "mini_link3"], position_only=True)
    assert s["Lambda"].shape == (6, 6) and s.J.shape == (6, 9)


def test_macro_mini_theorem_1(rng) -> None:
    m = nine()
    mm = opspace.MacroMini(m, frame="tool", split="mini_joint1")
    assert (mm.n_macro, mm.n_mini) == (3, 6)
    for _ in range(5):
        r = mm.analyze(random_q(m, rng))
        assert np.all(r.ratios <= 1 + 1e-9) and np.all(r.ratios >= r.lower_bounds * (1 - 1e-9))
        assert r.eq5_residual < 1e-9 and r.a22_residual < 1e-12
        assert list(r.eig_o) == sorted(r.eig_o, reverse=True)
    whole_moving, whole_pushed, mini_moving, mini_pushed = mm.effective_masses([0, 0, 1])
    assert whole_pushed <= mini_pushed * (1 + 1e-9)
    cart = opspace.Model.from_urdf(ROBOTS / "cartesian_macro_mini.urdf")
    r = opspace.MacroMini(cart, "tool", "mini_x_joint", position_only=True).analyze(cart.mid_range())
    assert np.allclose(r.lambda_o, r.lambda_m, rtol=1e-12)  # Corollary 2


def test_batch_equals_one_at_a_time(rng) -> None:
    m = opspace.Model.from_urdf(ROBOTS / "panda.urdf", locked_joints=["panda_finger_joint1", "panda_finger_joint2"])
    qs = np.array([random_q(m, rng) for _ in range(64)])
    vs = rng.normal(size=qs.shape)
    batch = m.mass_matrix_batch(qs)
    assert batch.shape == (64, 7, 7)
    for i in (0, 17, 63):
        single = m.mass_matrix(qs[i])
        # Four rows side by side: the single call's to rounding, not bit for bit.
        assert np.abs(batch[i] - single).max() <= 1e-13 * np.abs(single).max()
    ob = m.operational_space_batch(qs, vs, "panda_hand")
    assert ob["Lambda"].shape == (64, 6, 6) and ob["NT"].shape == (64, 7, 7)
    for i in (0, 31):
        one = m.operational_space(qs[i], vs[i], "panda_hand")
        for k in ("A", "J", "Lambda", "Jbar", "NT", "b", "g", "mu", "p"):
            assert np.array_equal(ob[k][i], one[k]), k


def test_bad_inputs_raise_the_documented_exceptions() -> None:
    m = nine()
    q = m.mid_range()
    with pytest.raises(opspace.DimensionError, match="length 3, expected 9"):
        m.mass_matrix([0.0, 0.0, 0.0])
    with pytest.raises(ValueError):  # DimensionError is a ValueError
        m.mass_matrix(np.zeros((3, 3)))
    bad = q.copy()
    bad[4] = np.nan
    with pytest.raises(opspace.DimensionError, match="non-finite entry .* index 4"):
        m.gravity_forces(bad)
    with pytest.raises(opspace.UnknownNameError, match="unknown frame 'nope'"):
        m.jacobian(q, "nope")
    with pytest.raises(opspace.DimensionError, match=r"shape \(N, 9\)"):
        m.mass_matrix_batch(np.zeros((4, 8)))
    with pytest.raises(opspace.UrdfError, match="malformed URDF"):
        opspace.Model.from_urdf_string("<robot name='r'><link name='a'></robot>")
    with pytest.raises(opspace.AssumptionError, match="n_M"):
        opspace.MacroMini(m, "tool", "macro_waist")
    ur5 = opspace.Model.from_urdf(ROBOTS / "ur5.urdf")
    with pytest.raises(opspace.SingularError, match="tool0"):
        ur5.task_inertia([0.3, -1.0, 0.0, 0.4, 0.0, 0.2], "tool0")
    assert issubclass(opspace.SingularError, opspace.Error)


def test_floating_base_keeps_the_root_inertia() -> None:
    fixed = opspace.Model.from_urdf(ROBOTS / "ur5.urdf")
    m = opspace.Model.from_urdf(ROBOTS / "ur5.urdf", floating_base=True)
    assert m.dof == fixed.dof + 6 and m.nq == fixed.nq + 7 and m.velocity_names[0] == "root_joint.vx" and m.joint_names[0] == "root_joint"
    A = m.mass_matrix(m.neutral())
    assert np.allclose(np.diag(A)[:3], A[0, 0]) and A[0, 0] > 0


def test_macro_mini_state_and_sampled_statistics() -> None:
    m = nine()
    mm = opspace.MacroMini(m, "tool", "mini_joint1")
    with pytest.raises(opspace.Error, match="analyze"):
        mm.effective_masses([1, 0, 0])
    s = mm.sample_theorem1(40, seed=2)
    assert s["samples"] == 40 and s["analyzed"] + s["singular"] == 40
    assert len(s["ratio_stats"]) == 6
    assert s["max_ratio"] is not None and s["min_margin"] is not None
    assert s["max_ratio"] <= 1 + 1e-9 and s["min_margin"] >= -1e-9
    assert s == mm.sample_theorem1(40, seed=2)  # seeded
    with pytest.raises(opspace.Error, match="must be in 1..="):
        mm.sample_theorem1(0)


def test_objects_share_the_model_and_single_calls_run_beside_a_batch() -> None:
    """A batch call on one thread (GIL released) never locks the model against single
    calls from another: the model is immutable and shared, each call has its own
    workspace."""
    import threading

    m = nine()
    q = m.mid_range()
    qs = np.tile(q, (4000, 1))
    errors: list[BaseException] = []
    done = threading.Event()

    def batches() -> None:
        try:
            while not done.is_set():
                m.mass_matrix_batch(qs)
        except BaseException as e:  # pragma: no cover - a failure is reported below
            errors.append(e)

    t = threading.Thread(target=batches)
    t.start()
    try:
        a = m.mass_matrix(q)
        for _ in range(2000):
            assert np.array_equal(m.mass_matrix(q), a)
            m.task_inertia(q, "tool")
    finally:
        done.set()
        t.join()
    assert not errors, errors
    # Objects made from a model keep working after the Python model is gone.
    mm = opspace.MacroMini(m, "tool", "mini_joint1")
    ctl = opspace.Controller(m, "tool")
    del m
    assert mm.analyze(q).ratios.shape == (6,)
    pose = np.eye(3)
    assert ctl.step(q, np.zeros(9), [0.5, 0.0, 0.5], pose).shape == (9,)


def test_batch_calls_survive_fork_and_zero_dof_models() -> None:
    """A child started by fork after a batch call in the parent runs its own batch calls
    (the pool is made per process), and a model without joints gives empty batches."""
    import os
    import signal
    import sys

    m = nine()
    qs = np.tile(m.mid_range(), (2000, 1))
    a = m.mass_matrix_batch(qs)
    if not hasattr(os, "fork"):  # pragma: no cover - not on this platform
        return
    pid = os.fork()
    if pid == 0:  # the child: a batch, then leave without running the parent's cleanup
        try:
            ok = np.array_equal(m.mass_matrix_batch(qs), a)
            os._exit(0 if ok else 3)
        except BaseException:
            os._exit(4)
    deadline = 60.0
    import time

    t0 = time.monotonic()
    while True:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            break
        if time.monotonic() - t0 > deadline:
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
            raise AssertionError("the forked child hangs in its batch call")
        time.sleep(0.02)
    assert os.WIFEXITED(status) and os.WEXITSTATUS(status) == 0, status
    sys.stdout.flush()
    fixed = opspace.Model.from_urdf_string("<robot name='r'><link name='base'/></robot>")
    assert fixed.dof == 0
    assert fixed.mass_matrix_batch(np.zeros((5, 0))).shape == (5, 0, 0)


def test_bad_options_are_refused_with_clear_errors() -> None:
    m = nine()
    q = m.mid_range()
    for dt in (float("nan"), float("inf"), 0.0, -1e-3):
        with pytest.raises(ValueError, match="time step"):
            opspace.Testbed(m, dt=dt)
    with pytest.raises(ValueError, match="gains"):
        opspace.Controller(m, "tool", gains=(float("nan"), 10.0))
    ctl = opspace.Controller(m, "tool")
    pose = m.frame_pose(q, "tool")
    for bad in (2 * pose[:3, :3], np.ones((3, 3))):
        with pytest.raises(opspace.Error, match="not a rotation"):
            ctl.step(q, np.zeros(9), pose[:3, 3], bad)
    with pytest.raises(ValueError, match="duration"):
        opspace.scenario_dynamic_consistency(m, "tool", duration=-1.0)
    with pytest.raises(opspace.UrdfError, match="locked at"):
        opspace.Model.from_urdf(ROBOTS / "spatial_9dof.urdf", locked_joints={"mini_joint1": float("nan")})
    with pytest.raises(opspace.UrdfError, match="nested more than 64"):
        opspace.Model.from_urdf_string("<robot name='r'><link name='a'>" + "<x>" * 20000)


def test_singular_error_suggests_the_python_remedy() -> None:
    # One joint cannot carry a six-dimensional task: Λ⁻¹ has rank 1.
    m = opspace.Model.from_urdf_string(
        "<robot name='r'><link name='base'/><link name='l1'><inertial><origin xyz='0.5 0 0'/>"
        "<mass value='1'/><inertia ixx='0.1' ixy='0' ixz='0' iyy='0.1' iyz='0' izz='0.1'/></inertial></link>"
        "<joint name='j1' type='continuous'><parent link='base'/><child link='l1'/><axis xyz='0 0 1'/></joint></robot>"
    )
    with pytest.raises(opspace.SingularError) as e:
        m.task_inertia([np.cos(0.3), np.sin(0.3)], "l1")
    msg = str(e.value)
    assert "regularization=('damped'" in msg and "damping=" not in msg and "Regularization" not in msg, msg


def test_batch_errors_name_the_row() -> None:
    m = nine()
    qs = np.tile(m.mid_range(), (500, 1))
    qs[317, 2] = 1e12  # finite, but beyond the accepted range
    # Named by the batch's argument, row and column (not the single call's 'q').
    with pytest.raises(opspace.DimensionError, match=r"'qs' has an entry beyond .* row 317, column 2"):
        m.mass_matrix_batch(qs)
    with pytest.raises(opspace.DimensionError, match=r"'qs' .* row 317, column 2"):
        m.operational_space_batch(qs, np.zeros_like(qs), "tool")
    qs[317, 2] = np.nan
    with pytest.raises(opspace.DimensionError, match=r"row 317, column 2"):
        m.mass_matrix_batch(qs)


def test_a_panic_never_reaches_python_as_panic_exception() -> None:
    """Every entry point runs under a guard: a Rust panic (a bug) becomes opspace.Error,
    which `except Exception` catches, not pyo3's PanicException (a BaseException)."""
    from opspace import _native

    with pytest.raises(opspace.Error, match="internal error in opspace.*deliberate"):
        _native._internal_panic_for_tests()


def test_macro_mini_analyze_batch_is_the_single_analysis_row_by_row(rng) -> None:
    """analyze_batch gives, row by row, what analyze and effective_masses give (to
    rounding magnified by the conditions of the two Λ: four rows are computed side by
    side), names a singular row or marks it, and refuses bad directions."""
    m = nine()
    mm = opspace.MacroMini(m, frame="tool", split="mini_joint1")
    qs = np.array([random_q(m, rng) for _ in range(40)])
    dirs = np.array([[1.0, 0, 0], [0, 2.0, 0], [0.3, -0.2, 0.9]])
    r = mm.analyze_batch(qs, directions=dirs)
    assert r["ratios"].shape == (40, 6) and r["effective_masses"].shape == (40, 3, 4)
    assert not r["singular"].any()
    for i in range(0, 40, 7):
        one = mm.analyze(qs[i])
        ko, km = one.eig_o[0] / one.eig_o[-1], one.eig_m[0] / one.eig_m[-1]
        tol = 1e-13 * (ko + km)
        np.testing.assert_allclose(r["ratios"][i], one.ratios, rtol=tol, atol=0)
        np.testing.assert_allclose(r["lower_bounds"][i], one.lower_bounds, rtol=tol, atol=0)
        np.testing.assert_allclose(r["eig_o"][i], one.eig_o, rtol=0, atol=1e-13 * ko * one.eig_o[0])
        np.testing.assert_allclose(r["eig_m"][i], one.eig_m, rtol=0, atol=1e-13 * km * one.eig_m[0])
        assert r["eq5_residual"][i] < 1e-10 and one.eq5_residual < 1e-10  # rounding (≤ 3.8e-11 over 2·10⁶ rows)
        assert r["a22_residual"][i] < 1e-13 and one.a22_residual < 1e-13
        for k, u in enumerate(dirs):
            # The direction as given, of any length.
            np.testing.assert_allclose(r["effective_masses"][i, k], mm.effective_masses(u), rtol=tol, atol=0)
    assert np.all(r["ratios"] <= 1 + 1e-9) and np.all(r["ratios"] >= r["lower_bounds"] - 1e-9)
    with pytest.raises(ValueError, match="row 1 is the zero vector"):
        mm.analyze_batch(qs[:2], directions=[[1, 0, 0], [0, 0, 0]])
    with pytest.raises(ValueError, match="on_singular"):
        mm.analyze_batch(qs[:2], on_singular="ignore")  # type: ignore[arg-type]
    bad = qs[:3].copy()
    bad[1, 0] = np.nan
    with pytest.raises(ValueError, match="row 1"):
        mm.analyze_batch(bad)
    # A singular row (the mini's wrist pitch at 0: its two roll axes aligned): raised
    # with its row, or NaN and marked.
    wrist = m.joint_names.index("mini_joint5")
    qz = qs[:3].copy()
    qz[1, wrist] = 0.0
    with pytest.raises(opspace.SingularError):
        mm.analyze(qz[1])
    with pytest.raises(opspace.SingularError, match="row 1"):
        mm.analyze_batch(qz)
    r = mm.analyze_batch(qz, on_singular="nan")
    assert list(r["singular"]) == [False, True, False] and np.isnan(r["ratios"][1]).all()
    np.testing.assert_allclose(r["ratios"][2], mm.analyze(qz[2]).ratios, rtol=1e-9)


def test_build_id_and_vector_kernels() -> None:
    """`build_id` names the loaded extension's bytes; `vector_kernels` says whether the
    AVX2 kernels run, and `OPSPACE_SIMD=0` turns them off in a fresh interpreter."""
    import hashlib
    import os
    import subprocess
    import sys

    from opspace import _native

    bid = opspace.build_id()
    assert len(bid) == 16 and int(bid, 16) >= 0
    with open(_native.__file__, "rb") as f:
        assert hashlib.sha256(f.read()).hexdigest().startswith(bid)
    assert isinstance(opspace.vector_kernels(), bool)
    code = "import opspace; print(opspace.vector_kernels(), opspace.build_id())"
    env = dict(os.environ, OPSPACE_SIMD="0")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", bid]
