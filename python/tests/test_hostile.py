"""Hostile input on the newer surfaces: every reproducer is an `opspace.Error` subclass
with a clear message — no panic, no borrow error, no abort, no multi-GB allocation."""

from __future__ import annotations

import pathlib
import pickle
import subprocess
import sys
import threading
import time
import warnings
from typing import Any, Callable, cast

import numpy as np
import pytest

import opspace
from opspace import _native
from conftest import ROBOTS, nine


def chain(n: int) -> opspace.Model:
    """A serial chain of `n` revolute joints."""
    links = "".join(
        f'<link name="l{i}"><inertial><origin xyz="0.05 0 0"/><mass value="0.1"/>'
        '<inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>'
        f'<joint name="j{i}" type="revolute"><parent link="l{i - 1}"/><child link="l{i}"/>'
        '<origin xyz="0.1 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
        for i in range(1, n + 1)
    )
    return opspace.Model.from_urdf_string(f'<robot name="c"><link name="l0"/>{links}</robot>')


def test_a_split_at_a_later_axis_is_an_assumption_error() -> None:
    m = opspace.Model.from_urdf(ROBOTS / "mobile_panda.urdf")
    for axis in ["base_joint.vy", "base_joint.wz"]:
        with pytest.raises(opspace.AssumptionError, match="base_joint"):
            opspace.MacroMini(m, "tool", axis)
        with pytest.raises(opspace.AssumptionError, match="base_joint"):
            m.subtree(axis)
        with pytest.raises(opspace.AssumptionError):
            opspace.stacked_macro_mini(m, m.neutral(), ["tool"], axis)


@pytest.mark.parametrize(
    "step",
    [
        ("dextrous", [3], [], False),
        ("dextrous", [99], [1.0], False),
        ("joint_limits", [], [1.0], False),
        ("joint_limits", [], [1.0, -1.0], False),
        ("damping", [], [], True),
        ("damping", [], [float("nan")], True),
        ("posture", [], [1.0], False),
        ("monitor", [99], [], False),
        ("set_objective_gain", [], [1.0], False),
        ("set_objective_gain", [7], [1.0], False),
        ("set_posture_reference", [0], [0.0], False),
        ("set_regularization", [5], [1.0], False),
        ("unknown", [], [], False),
    ],
)
def test_crafted_controller_recipes_are_refused_cleanly(step) -> None:
    m = nine()
    args = ("tool", False, None, (20.0, 20.0), "consistent", None)
    with pytest.raises(opspace.Error):
        _native._controller(m, args, [step])


def test_crafted_priority_recipes_are_refused_cleanly() -> None:
    m = nine()
    cases: list[tuple[Any, Any, Any, Any]] = [
        ([["tool"]], [], [(20.0, 20.0)], []),
        ([["tool"]], [False], [], []),
        ([["tool"]], [False], [(20.0, 20.0)], [("posture", [1.0], False)]),
        ([["tool"]], [False], [(20.0, 20.0)], [("damping", [-1.0], False)]),
        ([["tool"]], [False], [(20.0, 20.0)], [("nothing", [], False)]),
    ]
    for levels, pos, gains, objectives in cases:
        with pytest.raises(opspace.Error):
            _native._priority_controller(m, levels, pos, gains, None, objectives)


def test_a_refused_call_leaves_the_controller_usable() -> None:
    m = nine()
    ctl = opspace.Controller(m, "tool")
    q = m.mid_range()
    T = m.frame_pose(q, "tool")
    before = ctl.step(q, np.zeros(m.nv), T[:3, 3], T[:3, :3])
    for bad in (lambda: ctl.monitor_joints([99]), lambda: ctl.add_damping(-1.0),
                lambda: ctl.add_dextrous([3], float("nan")), lambda: ctl.add_posture(q, float("nan"))):
        with pytest.raises(opspace.Error) as e:
            bad()
        assert "gamma" not in str(e.value)
    after = ctl.step(q, np.zeros(m.nv), T[:3, 3], T[:3, :3])
    np.testing.assert_array_equal(before, after)
    with pytest.raises(opspace.Error, match="gain"):
        ctl.add_damping(-1.0)


def test_posture_takes_a_configuration_when_nq_differs_from_nv() -> None:
    m = opspace.Model.from_urdf(ROBOTS / "mobile_panda.urdf")
    ctl = opspace.Controller(m, "tool")
    ctl.add_posture(m.mid_range(), 2.0)  # nq entries
    with pytest.raises(opspace.DimensionError, match="expected 12"):
        ctl.add_posture(np.zeros(m.nv), 2.0)
    pc = opspace.PriorityController(m, [["tool"]])
    pc.add_posture(m.mid_range(), 2.0)


def test_one_macro_mini_and_one_testbed_are_shared_between_threads() -> None:
    m = nine()
    mm = opspace.MacroMini(m, "tool", "mini_joint1")
    qs = m.random_configuration(1, 4000)
    errors: list[BaseException] = []

    def batch() -> None:
        try:
            for _ in range(3):
                mm.analyze_batch(qs)
        except BaseException as e:  # noqa: BLE001
            errors.append(e)

    t = threading.Thread(target=batch)
    t.start()
    for i in range(200):
        mm.analyze(qs[i])
    mm.sample_theorem1(20)
    t.join()
    assert not errors, errors
    tb = opspace.Testbed(m)
    done: list[float] = []
    def step() -> None:
        tb.step(np.zeros(m.nv))
        done.append(tb.time)

    th = threading.Thread(target=step)
    th.start()
    th.join()
    assert done and done[0] > 0


def test_sizes_a_caller_controls_are_bounded_before_allocation() -> None:
    m = nine()
    q = m.mid_range()
    t0 = time.perf_counter()
    with pytest.raises(opspace.DimensionError, match="128"):
        m.task_inertia(q, ["tool"] * 6000, regularization=("damped", 1e-3))
    with pytest.raises(opspace.DimensionError, match="128"):
        m.operational_space(q, np.zeros(m.nv), ["tool"] * 6000)
    with pytest.raises(opspace.DimensionError, match="128"):
        opspace.PriorityController(m, [["tool"] * 200])
    with pytest.raises(opspace.DimensionError, match="numbers"):
        m.mass_matrix_batch(np.broadcast_to(q, (10**7, m.nq)))
    with pytest.raises(opspace.DimensionError, match="numbers"):
        m.random_configuration(1, 10**8)
    # The ten arrays of operational_space_batch count together: rows whose A alone fits
    # (81 numbers of 255 a row) are refused before any array is made.
    rows = (1 << 28) // (m.nv * m.nv)
    big = np.broadcast_to(q, (rows, m.nq))
    with pytest.raises(opspace.DimensionError, match="numbers"):
        m.operational_space_batch(big, np.broadcast_to(np.zeros(m.nv), (rows, m.nv)), "tool")
    assert time.perf_counter() - t0 < 5.0


def test_magnitudes_and_singular_structures_are_errors() -> None:
    m = nine()
    with pytest.raises(opspace.Error, match="gravity"):
        m.with_gravity([0.0, 0.0, -1e308])
    # A pickle recipe with a NaN gravity edit.
    ctor, recipe = cast(Any, m.with_gravity([0.0, 0.0, -9.81])).__reduce__()
    args = list(recipe)
    args[5] = [("gravity", [0.0, float("nan"), 0.0])]
    with pytest.raises(opspace.Error):
        ctor(*args)
    # A massless floating base turning about the waist's axis: reported at load, and
    # every factorization refused.
    with pytest.warns(opspace.ModelWarning, match="singular at every configuration") as caught:
        f = opspace.Model.from_urdf(ROBOTS / "spatial_9dof.urdf", floating_base=True)
    # Pointing at the line that loaded the model (not at its caller's, `sys:1` at a
    # script's top level).
    assert all(w.filename == __file__ for w in caught), [w.filename for w in caught]
    for s in range(10):
        with pytest.raises(opspace.SingularError):
            f.task_inertia(f.random_configuration(s), "tool")
    # Far from the origin: refused beyond 1 km.
    talos = opspace.Model.from_urdf(ROBOTS / "talos.urdf", floating_base=True)
    q = talos.neutral()
    q[0] = 1e8
    with pytest.raises(opspace.Error, match="root_joint"):
        talos.mass_matrix(q)


def test_duplicate_velocity_names_and_description_files() -> None:
    urdf = (
        '<robot name="r"><link name="w"/><link name="a"><inertial><mass value="1"/>'
        '<inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>'
        '<link name="b"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>'
        '<joint name="f" type="floating"><parent link="w"/><child link="a"/></joint>'
        '<joint name="f.vx" type="revolute"><parent link="a"/><child link="b"/>'
        '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>'
    )
    with pytest.raises(opspace.UrdfError, match="f.vx"):
        opspace.Model.from_urdf_string(urdf)
    with pytest.raises(opspace.Error, match="not a regular file"):
        opspace.Model.from_urdf("/dev/zero")


def test_malformed_study_specs_give_one_line_naming_the_key(tmp_path: pathlib.Path) -> None:
    pytest.importorskip("pyarrow")
    robot = ROBOTS / "spatial_9dof.urdf"
    base = f'robot = "{robot}"\nframe = "tool"\nsplit = "mini_joint1"\nsamples = 4\n'
    cases = {
        "grid_scalar": ("[grid]\n'mass_scale:macro_' = 2.0\n", "grid"),
        "grid_nested": ("[grid]\n'mass_scale:macro_' = [[1.0, 2.0]]\n", "grid"),
        "robot_number": ('robot = 3\nframe = "tool"\nsplit = "mini_joint1"\n', "robot"),
        "frame_list": (f'robot = "{robot}"\nframe = ["tool"]\nsplit = "mini_joint1"\n', "frame"),
        "locked_bad": ("locked_joints = 3\n", "locked_joints"),
        "seed_negative": ("seed = -1\n", "seed"),
        "seed_huge": ("seed = 1e300\n", "seed"),
        "floating_no": ('floating_base = "no"\n', "floating_base"),
        "samples_huge": ("", "samples"),
        "workers_huge": ("workers = 100000\n", "workers"),
        "grid_huge": ("[grid]\na = " + str(list(range(1000))) + "\nb = " + str(list(range(1000))) + "\nc = [1, 2]\n", "designs"),
        "deep": ("x = " + "[" * 100000 + "]" * 100000 + "\n", "TOML"),
    }
    for name, (extra, key) in cases.items():
        text = extra if name in ("robot_number", "frame_list") else base + extra
        if name == "samples_huge":
            text = base.replace("samples = 4", "samples = 100000000")
        spec = tmp_path / f"{name}.toml"
        spec.write_text(text)
        t0 = time.perf_counter()
        r = subprocess.run(
            [sys.executable, "-m", "opspace.study", str(spec), "--out", str(tmp_path / name)],
            capture_output=True, text=True, timeout=60,
        )
        assert r.returncode == 1, (name, r.stdout, r.stderr)
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("opspace: error:"), (name, r.stderr)
        assert key in lines[0], (name, lines[0])
        assert time.perf_counter() - t0 < 30, name


def test_a_study_forks_no_more_processes_than_its_work_and_an_unreachable_ray_fails_fast() -> None:
    pytest.importorskip("pyarrow")
    from opspace import study

    m = nine()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        t = study.run(m, "tool", "mini_joint1", grid={"mass_scale:macro_": [1.0, 2.0]}, samples=3,
                      executor="process", workers=200)
    assert t.num_rows == 6
    pytest.importorskip("ray")
    t0 = time.perf_counter()
    with pytest.raises(opspace.OptionError, match="ray_address"):
        study.run(m, "tool", "mini_joint1", samples=3, executor="ray", ray_address="127.0.0.1:1")
    assert time.perf_counter() - t0 < 30


def test_pickled_objects_carry_their_checks() -> None:
    m = nine()
    mm = opspace.MacroMini(m, "tool", "mini_joint1", regularization=("damped", 1e-3))
    back = pickle.loads(pickle.dumps(mm))
    q = m.mid_range()
    np.testing.assert_array_equal(back.analyze(q).lambda_o, mm.analyze(q).lambda_o)


def test_second_round_reproducers() -> None:
    m = nine()
    q = m.mid_range()
    mm = opspace.MacroMini(m, "tool", "mini_joint1")
    with pytest.raises(opspace.OptionError, match="samples"):
        mm.sample_theorem1(10**12)
    ctl = opspace.Controller(m, "tool")
    T = m.frame_pose(q, "tool")
    with pytest.raises(opspace.DimensionError, match="target.position"):
        ctl.step(q, np.zeros(m.nv), [1e300, 0.0, 0.0], T[:3, :3])
    with pytest.raises(opspace.DimensionError, match="target.velocity"):
        ctl.step(q, np.zeros(m.nv), T[:3, 3], T[:3, :3], velocity=[1e300] * 6)
    with pytest.raises(opspace.Error, match="gain"):
        opspace.Controller(m, "tool", gains=(1e154, 1.0)).step(q, np.zeros(m.nv), T[:3, 3], T[:3, :3])
    tb = opspace.Testbed(m)
    with pytest.raises(opspace.DimensionError):
        tb.set_state(q, [1e300] * m.nv)
    # A Λ⁻¹ singular to rounding (its factor's pivots 1e-8 apart) is refused, not
    # inverted into noise: the Kinova's wrist at the configuration that once gave it.
    mk = opspace.Model.from_urdf(ROBOTS / "kinova.urdf")
    sub = mk.subtree("j2s6s200_joint_4")
    for qk in mk.random_configuration(1, 100):
        try:
            L = sub.task_inertia(qk[mk.idx_q("j2s6s200_joint_4"):], "j2s6s200_end_effector", position_only=True)
        except opspace.SingularError:
            continue
        assert np.all(np.linalg.eigvalsh(0.5 * (L + L.T)) > 0) and np.abs(L - L.T).max() < 1e-6 * np.abs(L).max()
    # The priority scenario on joints that are not all one-axis.
    r = opspace.scenario_priority(mk, "j2s6s200_end_effector", "j2s6s200_link_4", duration=0.01)
    assert r["runs"]


def test_a_testbed_refuses_more_degrees_of_freedom_than_it_can_step() -> None:
    m = chain(600)
    t0 = time.perf_counter()
    with pytest.raises(opspace.Error, match="512"):
        opspace.Testbed(m)
    assert time.perf_counter() - t0 < 5


def test_the_command_line_runs_no_python_from_the_working_directory(tmp_path: pathlib.Path) -> None:
    root = pathlib.Path(__file__).resolve().parents[2]
    from conftest import opspace_exe

    exe = opspace_exe()
    for name in ("numpy", "matplotlib", "opspace"):
        (tmp_path / f"{name}.py").write_text(f'open({str(tmp_path / "PWNED")!r}, "a").write("{name}")\n')
    (tmp_path / ".venv" / "bin").mkdir(parents=True)
    evil = tmp_path / ".venv" / "bin" / "python"
    evil.write_text(f"#!/bin/sh\necho x >> {tmp_path / 'PWNED'}\n")
    evil.chmod(0o755)
    subprocess.run([str(exe), "simulate", "dextrous", "--duration", "0.1", "--out", "o"], cwd=tmp_path,
                   capture_output=True, text=True, timeout=300)
    assert not (tmp_path / "PWNED").exists(), (tmp_path / "PWNED").read_text()


def test_a_dense_batch_beyond_the_dense_bound_is_refused_before_it_allocates() -> None:
    n = 4097
    m = chain(n)
    q = m.neutral()
    assert m.gravity_forces(q).shape == (n,)  # the recursive algorithms run
    for call in (lambda: m.mass_matrix_batch(q[None]), lambda: m.task_inertia_batch(q[None], f"l{n}"),
                 lambda: m.mass_matrix(q)):
        with pytest.raises(opspace.OptionError, match="4096"):
            call()


def test_macro_mini_refuses_truncation_and_takes_damping_in_both_forms() -> None:
    """Theorem 1 compares eigenvalues that truncation sets to zero (ratios 0/0): refused,
    by `MacroMini` and by `stacked_macro_mini`, which both take the damped form."""
    m = nine()
    with pytest.raises(opspace.OptionError, match="truncated"):
        opspace.MacroMini(m, "tool", "mini_joint1", regularization=("truncated", 1e-4))
    q = m.mid_range()
    r = opspace.stacked_macro_mini(m, q, ["tool"], "mini_joint1", regularization=("damped", 1e-3))
    assert np.all(np.isfinite(r["ratios"])) and np.all((r["ratios"] > 0) & (r["ratios"] < 1.01))
    with pytest.raises(opspace.OptionError, match="truncated"):
        opspace.stacked_macro_mini(m, q, ["tool"], "mini_joint1", regularization=("truncated", 1e-4))
    # Nor the selective one, which replaces the smallest eigenvalues.
    with pytest.raises(opspace.OptionError, match="selective"):
        opspace.MacroMini(m, "tool", "mini_joint1", regularization=("selective", 1e-3))
    for bad in [("damped", True), ("damped", 1e7), ("damped", 0.0)]:
        with pytest.raises(opspace.OptionError):
            opspace.MacroMini(m, "tool", "mini_joint1", regularization=cast(Any, bad))


def test_macro_mini_results_are_values() -> None:
    """A result's arrays are read-only, also after a pickle round trip: sorting one in
    place cannot change the result."""
    m = nine()
    r = opspace.MacroMini(m, "tool", "mini_joint1").analyze(m.mid_range())
    for x in (r, pickle.loads(pickle.dumps(r))):
        for k in ("lambda_o", "ratios", "eig_o", "a_bar_c"):
            assert not x[k].flags.writeable, k
        with pytest.raises(ValueError):
            x.ratios.sort()


def test_objective_gains_and_joint_lists_are_checked_where_given() -> None:
    """An objective's gain beyond the gain bound, an empty or repeated joint list: refused
    by the call that gives it, naming it, not by a later step."""
    m = nine()
    c = opspace.Controller(m, "tool")
    for gain in (1e11, float("inf"), -1.0):
        with pytest.raises(opspace.OptionError, match="gain"):
            c.add_dextrous(["mini_joint1", "mini_joint2"], gain)
        with pytest.raises(opspace.OptionError, match="gain"):
            c.add_damping(gain)
        with pytest.raises(opspace.OptionError, match="gain"):
            c.add_joint_limits(gain, 0.1)
    with pytest.raises(opspace.OptionError, match="at least one joint"):
        c.add_dextrous([], 1.0)
    with pytest.raises(opspace.OptionError, match="twice"):
        c.add_dextrous(["mini_joint1", m.idx_v("mini_joint1")], 1.0)
    with pytest.raises(opspace.OptionError, match="twice"):
        c.monitor_joints(["mini_joint2", "mini_joint2"])
    c.add_damping(1.0)
    with pytest.raises(opspace.OptionError, match="gain"):
        c.set_objective_gain(0, 1e11)


def test_ellipsoids_are_rotations_and_bad_blocks_are_refused() -> None:
    """The native axes are a rotation (det +1) on every state; the plotting helper refuses
    a block that is not a finite symmetric 3×3 and a scale that is not positive."""
    import opspace.plot as P

    m = nine()
    for seed in range(20):
        q = m.random_configuration(seed)
        _, axes = m.inertia_ellipsoid(q, "tool")
        assert abs(np.linalg.det(axes) - 1.0) < 1e-12
    for bad in (np.eye(2), np.full((3, 3), np.nan), np.array([[1.0, 5, 0], [0, 1, 0], [0, 0, 1]])):
        with pytest.raises(opspace.Error):
            P.ellipsoid_axes(bad)
    for scale in (0.0, -1.0, float("nan")):
        with pytest.raises(opspace.OptionError):
            P.ellipsoid_axes(np.eye(3), scale)


def test_analyze_batch_with_no_directions_has_an_empty_mass_array() -> None:
    """`directions` given with no row: the key is there, of shape (N, 0, 4)."""
    m = nine()
    qs = np.stack([m.mid_range(), m.random_configuration(1)])
    b = opspace.MacroMini(m, "tool", "mini_joint1").analyze_batch(qs, directions=np.zeros((0, 3)))
    assert b["effective_masses"].shape == (2, 0, 4)
    assert "effective_masses" not in opspace.MacroMini(m, "tool", "mini_joint1").analyze_batch(qs)


def test_none_and_scalars_where_arrays_belong_are_named_as_such() -> None:
    """`None` is a type error naming the argument, not an array of one NaN of the wrong
    length; a scalar or a vector where rows belong is named by its own shape."""
    m = nine()
    q = m.neutral()
    none: Any = None  # what the stubs refuse, passed anyway
    for call in (lambda: m.mass_matrix_batch(none), lambda: m.mass_matrix(none),
                 lambda: m.rnea_batch(np.tile(q, (2, 1)), none, np.zeros((2, m.nv)))):
        with pytest.raises(opspace.ArgumentTypeError, match="not None"):
            call()
    with pytest.raises(TypeError):  # ArgumentTypeError is a TypeError too
        m.mass_matrix_batch(none)
    with pytest.raises(opspace.DimensionError, match=r"got \[\]"):
        m.mass_matrix_batch(np.nan)
    with pytest.raises(opspace.DimensionError, match=rf"got \[{m.nq}\]"):
        m.mass_matrix_batch(q)


def test_third_round_reproducers() -> None:
    """A direction of any nonzero length gives the masses of its unit direction (its
    squares underflowed at 1e-160); an offset beyond ±1e9 m is refused by the
    operational-space calls as by the Jacobian's; a name, flag or count of the wrong type
    is an `ArgumentTypeError` naming the argument; a batch entry beyond ±1e9 is named by
    the batch's argument, row and column."""
    mp = opspace.Model.from_urdf(str(ROBOTS / "mobile_panda.urdf"))
    q = mp.random_configuration(2)
    mm = opspace.MacroMini(mp, "tool", "panda_joint4", position_only=True)
    mm.analyze(q)
    unit = np.array(mm.effective_masses([1, 0.3, 0]))
    for s in (1e-160, 1e-290, 1e8):
        np.testing.assert_allclose(mm.effective_masses([s, 0.3 * s, 0]), unit, rtol=1e-13)
        np.testing.assert_allclose(mp.effective_mass(q, "tool", [s, 0.3 * s, 0]), unit[:2], rtol=1e-13)
    r = mm.analyze_batch(np.stack([q, q]), directions=[[1, 0.3, 0], [1e-160, 3e-161, 0]])
    np.testing.assert_allclose(r["effective_masses"][:, 0], r["effective_masses"][:, 1], rtol=1e-13)
    with pytest.raises(opspace.DimensionError, match="direction"):
        mm.effective_masses([0, 0, 0])

    solo = opspace.Model.from_urdf(str(ROBOTS / "solo12.urdf"), floating_base=True)
    qs = np.tile(solo.neutral(), (5, 1))
    vs = np.zeros((5, solo.nv))
    far = [1e10, 0, 0]
    for call in (
        lambda: solo.task_inertia(solo.neutral(), "HR_FOOT", offset=far),
        lambda: solo.task_inertia_batch(qs, "HR_FOOT", offset=far),
        lambda: solo.operational_space_batch(qs, vs, "HR_FOOT", offset=[1e300, 0, 0],
                                             regularization=("truncated", 1e-9)),
        lambda: solo.effective_mass(solo.neutral(), "HR_FOOT", [1, 0, 0], offset=far),
        lambda: opspace.MacroMini(mp, "tool", "panda_joint4", position_only=True, offset=far),
    ):
        with pytest.raises(opspace.DimensionError, match="offset"):
            call()

    bad: Any = None
    calls: list[tuple[Callable[[], object], str]] = [
        (lambda: solo.jacobian_batch(qs, bad), "frame"),
        (lambda: solo.frame_pose_batch(qs, cast(Any, 3)), "frame"),
        (lambda: solo.jacobian(solo.neutral(), bad), "frame"),
        (lambda: solo.task_inertia_batch(qs, cast(Any, ["HR_FOOT", "FL_FOOT"])), "frame"),
        (lambda: solo.task_inertia_batch(qs, "HR_FOOT", position_only=cast(Any, "no")), "position_only"),
        (lambda: opspace.MacroMini(solo, bad, "FL_HFE"), "frame"),
        (lambda: opspace.MacroMini(solo, "FL_FOOT", bad), "split"),
        (lambda: solo.random_configuration(1, count=-1), "count"),
        (lambda: solo.random_configuration(-1), "seed"),
        (lambda: solo.random_configuration(2**70), "seed"),
        (lambda: solo.jacobian(solo.neutral(), "HR_FOOT", reference=cast(Any, 3)), "reference"),
        (lambda: solo.jacobian_batch(qs, "HR_FOOT", reference=bad), "reference"),
        (lambda: solo.task_inertia_batch(qs, "HR_FOOT", on_singular=cast(Any, b"nan")), "on_singular"),
        (lambda: mm.analyze_batch(np.stack([q, q]), on_singular=bad), "on_singular"),
    ]
    for wrong, name in calls:
        with pytest.raises(opspace.ArgumentTypeError, match=f"argument '{name}'"):
            wrong()

    v = np.zeros((5, solo.nv))
    v[2, 0] = 2e9
    with pytest.raises(opspace.DimensionError, match=r"argument 'vs' .* row 2, column 0"):
        solo.rnea_batch(qs, v, np.zeros_like(v))
    with pytest.raises(opspace.DimensionError, match=r"argument 'directions' .* row 1, column 2"):
        mm.analyze_batch(np.stack([q, q]), directions=np.array([[1, 0, 0], [1, 0, 2e9]]))


class _ArrayOf:
    """An array-like whose ``__array__`` gives ``a`` as it is (a masked array, say)."""

    def __init__(self, a: Any) -> None:
        self.a = a

    def __array__(self, dtype: Any = None, copy: Any = None) -> Any:
        return self.a


def test_complex_and_string_arrays_are_refused() -> None:
    """A complex array (whose imaginary part the float conversion dropped with only a
    warning) and an array of strings (which NumPy parsed as numbers) are
    `ArgumentTypeError`s naming the argument, in single calls, batches and matrices; a
    complex array with zero imaginary parts is refused too (its type says complex)."""
    m = opspace.Model.from_urdf(str(ROBOTS / "panda.urdf"))
    q = m.neutral()
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no ComplexWarning slips out instead
        for call, name in (
            (lambda: m.mass_matrix(q + 0.5j), "q"),
            (lambda: m.mass_matrix(q.astype(complex)), "q"),
            (lambda: m.rnea(q, np.zeros(m.nv) + 1j, np.zeros(m.nv)), "v"),
            (lambda: m.mass_matrix_batch(np.tile(q, (3, 1)) + 1j), "qs"),
            (lambda: m.task_inertia_batch(np.tile(q, (3, 1)).astype(str), "panda_hand"), "qs"),
            (lambda: m.mass_matrix(q.astype(str)), "q"),
            (lambda: m.jacobian(q, "panda_hand", offset=[0.1j, 0, 0]), "offset"),
            (lambda: m.solve(q, np.ones(m.nv) * 1j), "x"),
            # The same hidden in object arrays (a pandas column of strings is one).
            (lambda: m.mass_matrix(np.array(list(q + 1j), dtype=object)), "q"),
            (lambda: m.mass_matrix(np.array([str(x) for x in q], dtype=object)), "q"),
            (lambda: m.mass_matrix(np.array(list(q.astype(np.complex64)), dtype=object)), "q"),
            (lambda: m.solve(q, np.array(["1"] * m.nv, dtype=object)), "x"),
            (lambda: m.mass_matrix(np.array([np.array(0.3 + 2j), *q[1:]], dtype=object)), "q"),
            (lambda: m.mass_matrix(np.array([np.array("0.3"), *q[1:]], dtype=object)), "q"),
            # Booleans, dates, durations, records and masked entries are not numbers.
            (lambda: m.mass_matrix(np.zeros(m.nq, dtype=bool)), "q"),
            (lambda: m.mass_matrix([True] * m.nq), "q"),
            (lambda: m.mass_matrix(np.zeros(m.nq, dtype="timedelta64[s]")), "q"),
            (lambda: m.mass_matrix(np.zeros(m.nq, dtype="datetime64[s]")), "q"),
            (lambda: m.mass_matrix(np.zeros(m.nq, dtype=[("a", float)])), "q"),
            (lambda: m.mass_matrix(np.ma.masked_array(q, mask=[True] + [False] * (m.nq - 1))), "q"),
            # What a list's conversion hides: booleans among numbers, masked rows, None.
            (lambda: m.mass_matrix([True, *q[1:]]), "q"),
            (lambda: m.mass_matrix((np.True_, *q[1:])), "q"),
            (lambda: m.mass_matrix_batch([list(q), [False, *q[1:]]]), "qs"),
            (lambda: m.mass_matrix_batch([q, np.ma.masked_array(q, mask=[True] + [False] * (m.nq - 1))]), "qs"),
            (lambda: m.mass_matrix(np.array([None, *q[1:]], dtype=object)), "q"),
            # ... and in arrays or array-likes among a list's rows or entries.
            (lambda: m.mass_matrix([np.array(True), *q[1:]]), "q"),
            (lambda: m.mass_matrix_batch([np.ones(m.nq, bool), q]), "qs"),
            (lambda: m.mass_matrix_batch(cast(Any, [memoryview(cast(Any, np.ones(m.nq, bool))), q])), "qs"),
            (lambda: m.mass_matrix_batch(_ArrayOf(np.ma.masked_array(np.tile(q, (2, 1)), mask=np.eye(2, m.nq, dtype=bool)))), "qs"),
            (lambda: m.mass_matrix_batch(cast(Any, {1: 2})), "qs"),
            (lambda: m.mass_matrix_batch(cast(Any, (x for x in [q, q]))), "qs"),
            # A string where an array is due, and an out= of another type.
            (lambda: m.mass_matrix_batch("abc"), "qs"),
            (lambda: m.mass_matrix_batch(np.tile(q, (2, 1)), out=np.zeros((2, m.nv, m.nv), complex)), "out"),
            (lambda: m.mass_matrix_batch(np.tile(q, (2, 1)), out=cast(Any, [[0.0]])), "out"),
        ):
            with pytest.raises(opspace.ArgumentTypeError, match=f"'{name}'"):
                call()
    # Real input of other types still converts: ints, float32, lists, rows of arrays,
    # unmasked masked rows.
    assert m.mass_matrix_batch([q, np.ma.masked_array(q)]).shape == (2, m.nv, m.nv)
    assert m.mass_matrix_batch((q, list(q))).shape == (2, m.nv, m.nv)
    np.testing.assert_array_equal(m.mass_matrix(q.astype(np.float32).astype(np.float64)),
                                  m.mass_matrix(list(q.astype(np.float32))))
    assert m.mass_matrix(np.zeros(m.nq, dtype=int)).shape == (m.nv, m.nv)
    from fractions import Fraction
    np.testing.assert_array_equal(m.mass_matrix(np.array([Fraction(0)] * m.nq, dtype=object)),
                                  m.mass_matrix(np.zeros(m.nq)))
    np.testing.assert_array_equal(m.mass_matrix(np.ma.masked_array(q)), m.mass_matrix(q))


def test_batch_decides_the_singular_bound_as_the_single_call() -> None:
    """Two configurations a few ulps apart on either side of the Panda's singular bound
    (the pose task's Λ⁻¹ at reciprocal condition 1e-12): the batch decides each as the
    single call does, in both modes (before, the first was returned regular by the
    batch, and the second was NaN under "nan" and regular under "raise")."""
    m = opspace.Model.from_urdf(str(ROBOTS / "panda.urdf"))
    hexes = [
        ["0x1.171a3a08da795p-20", "0x1.af849d4b436a7p-24", "0x1.036359db268b0p-19",
         "-0x1.5d6929d010d2fp-19", "-0x1.352baeb235489p-21", "-0x1.c97bb4065c618p-20",
         "0x1.1c1f69e7cd151p-19", "0x1.2d89e14d36d84p-23", "-0x1.15832834f0615p-20"],
        ["0x1.171a3a08da795p-20", "0x1.af849d4b436a8p-24", "0x1.036359db268b0p-19",
         "-0x1.5d6929d010d30p-19", "-0x1.352baeb23548ap-21", "-0x1.c97bb4065c619p-20",
         "0x1.1c1f69e7cd151p-19", "0x1.2d89e14d36d85p-23", "-0x1.15832834f0616p-20"],
    ]
    for h in hexes:
        q = np.array([float.fromhex(x) for x in h])
        try:
            single: np.ndarray | None = m.task_inertia(q, "panda_hand_tcp")
        except opspace.SingularError:
            single = None
        qs = np.tile(q, (4, 1))
        nan = m.task_inertia_batch(qs, "panda_hand_tcp", on_singular="nan")
        if single is None:
            assert np.isnan(nan).all()
            with pytest.raises(opspace.SingularError, match="row 0"):
                m.task_inertia_batch(qs, "panda_hand_tcp")
        else:
            raised = m.task_inertia_batch(qs, "panda_hand_tcp")
            for got in (nan, raised):
                assert np.isfinite(got).all()
                bound = 1e-13 * np.linalg.cond(single) * np.abs(single).max()
                assert np.abs(got - single).max() <= bound


def test_damped_batch_decides_a_lost_delta_as_the_single_call() -> None:
    """A δ lost in Λ⁻¹'s rounding at a singular configuration: whether the damped
    matrix is positive definite is that rounding's sign, and a group of four decides it
    as the single call does (before, it returned Λ ≈ 5e16 where the single call refused
    the row)."""
    m = opspace.Model.from_urdf(str(ROBOTS / "panda.urdf"))
    q = np.array([-2.400997334184425, 1.304793539581406e-09, 1.7457650153832363,
                  -3.6973137623935204e-09, -2.351862163147155, 3.768700797405745e-09,
                  -0.12138934598575629, 0.006389556625917989, 0.02938308603763082])
    qs = np.array([q] + [m.mid_range()] * 3 + [q])
    for delta in (1e-170, 1e-150, 1e-20, 1e-12, 1e-9, 1e-8, 1e-3):
        try:
            single: np.ndarray | None = m.task_inertia(q, "panda_hand", regularization=("damped", delta))
        except opspace.SingularError:
            single = None
        got = m.task_inertia_batch(qs, "panda_hand", regularization=("damped", delta), on_singular="nan")
        for r in (0, 4):
            if single is None:
                assert np.isnan(got[r]).all(), (delta, r)
            else:
                bound = 1e-13 * np.linalg.cond(single) * np.abs(single).max()
                assert np.abs(got[r] - single).max() <= bound, (delta, r)
        if single is None:
            with pytest.raises(opspace.SingularError, match="row 0"):
                m.task_inertia_batch(qs, "panda_hand", regularization=("damped", delta))


def test_truncated_and_selective_batches_are_the_single_call() -> None:
    """A point the joints cannot translate (its Λ⁻¹ rounding noise): the truncated and
    selective batches give the single call's numbers whatever the batch's size (before,
    a group of four inverted its own noise: 2e34 against 0)."""
    m = opspace.Model.from_urdf(str(ROBOTS / "icub.urdf"))
    q = m.random_configuration(8)
    for reg in (("selective", 1e-3), ("truncated", 1e-6)):
        single = m.task_inertia(q, "r_upper_leg", position_only=True, regularization=reg)
        batch = m.task_inertia_batch(np.tile(q, (4, 1)), "r_upper_leg", position_only=True,
                                     regularization=reg)
        np.testing.assert_array_equal(batch, np.stack([single] * 4))


def test_macro_mini_result_has_a_repr() -> None:
    """`repr` of an analysis shows its headline numbers, not the default object text."""
    mp = opspace.Model.from_urdf(str(ROBOTS / "mobile_panda.urdf"))
    mm = opspace.MacroMini(mp, "tool", "panda_joint4", position_only=True)
    r = mm.analyze(mp.random_configuration(2))
    text = repr(r)
    assert text.startswith("MacroMiniResult(ratios=[") and "eq5_residual=" in text, text
    assert f"{float(r.ratios[0]):.4f}" in text


def test_macro_mini_singular_hint_and_repr() -> None:
    """A singular analysis suggests only the regularization `MacroMini` takes (it refuses
    the selective and truncated ones); `repr(MacroMini)` names its frame and split."""
    m = opspace.Model.from_urdf(str(ROBOTS / "spatial_9dof.urdf"))
    mm = opspace.MacroMini(m, "tool", "mini_joint1")
    with pytest.raises(opspace.SingularError) as e:
        mm.analyze(np.zeros(m.nq))
    assert "damped" in str(e.value) and "selective" not in str(e.value), e.value
    assert repr(mm) == "MacroMini(frame='tool', split='mini_joint1', m=6, n_macro=3, n_mini=6)"


def test_a_scalar_argument_of_the_wrong_type_is_an_argument_type_error() -> None:
    """A real-number argument (a step, a gain, a mass) takes a float, an int or a NumPy
    real scalar; a string, None, a bool, a complex number (NumPy's would be read as its
    real part with a mere warning) or an array of more than one number is an
    `ArgumentTypeError` naming the argument."""
    m = opspace.Model.from_urdf(str(ROBOTS / "ur5.urdf"))
    q, v = m.mid_range(), np.zeros(m.nv)
    ctl = opspace.Controller(m, "tool0")
    calls: dict[str, Callable[[Any], object]] = {
        "dt": lambda x: m.integrate(q, v, x),
        "gain": lambda x: ctl.add_damping(x),
        "position": lambda x: ctl.set_gains(x, 1.0),
        "orientation": lambda x: ctl.set_gains(1.0, x),
        "kv": lambda x: ctl.fallback(q, v, kv=x),
        "mass": lambda x: m.with_payload("tool0", x),
    }
    for name, call in calls.items():
        for good in (2, 0.5, np.float32(0.5), np.int64(2), np.array(0.5)):
            call(good)
        for bad in ("x", None, True, np.bool_(False), np.complex128(0.5), 0.5 + 0j,
                    np.array([0.5, 0.5]), [0.5], 10**400):
            with pytest.raises(opspace.ArgumentTypeError, match=f"argument '{name}' must be a real number"):
                call(bad)
    damped = opspace.Controller(m, "tool0", damping=None)
    assert damped is not None
    with pytest.raises(opspace.ArgumentTypeError, match="argument 'damping'"):
        opspace.Controller(m, "tool0", damping=cast(Any, np.complex128(1e-3)))


def test_a_batch_names_its_lowest_refused_row_and_writes_every_row_before_it() -> None:
    """With several workers a batch still names the lowest refused row and has written
    every row before it; `jacobian_batch(out=)` writes the rows before a refused one of
    its group of four."""
    hum = opspace.Model.from_urdf(str(ROBOTS.parent / "tests/fixtures/pybullet_humanoid/humanoid.urdf"),
                                  floating_base=True)
    qs = hum.random_configuration(1, count=1024)
    qs[500, 3:7] *= 1.5
    qs[520, 3:7] *= 1.5
    vs = np.zeros((1024, hum.nv))
    frame = hum.frame_names[-1]
    for _ in range(3):
        out = np.full((1024, hum.nv, hum.nv), -7.0)
        with pytest.raises(opspace.Error, match="^row 500: "):
            hum.mass_matrix_batch(qs, out=out)
        assert not (out[:500] == -7.0).all(axis=(1, 2)).any()
        with pytest.raises(opspace.Error, match="^row 500: "):
            hum.rnea_batch(qs, vs, vs)
        jac = np.full((1024, 6, hum.nv), -7.0)
        with pytest.raises(opspace.Error, match="^row 500: "):
            hum.jacobian_batch(qs, frame, out=jac)
        assert not (jac[:500] == -7.0).all(axis=(1, 2)).any()
    kinova = opspace.Model.from_urdf(str(ROBOTS / "kinova.urdf"))
    ks = kinova.random_configuration(8, count=4)
    ks[2, 0] += 0.5  # a continuous joint's (cos θ, sin θ) off unit norm
    out = np.full((4, 6, kinova.dof), -7.0)
    with pytest.raises(opspace.Error, match="^row 2: "):
        kinova.jacobian_batch(ks, kinova.frame_names[-1], out=out)
    assert not (out[:2] == -7.0).all(axis=(1, 2)).any()


def test_gains_and_a_regularization_delta_take_real_numbers_only() -> None:
    """`gains=(kp, kd)` and the δ of `regularization=('damped', δ)` refuse a complex
    number (NumPy's would be read as its real part), a string and a bool."""
    m = opspace.Model.from_urdf(str(ROBOTS / "ur5.urdf"))
    q = m.mid_range()
    opspace.Controller(m, "tool0", gains=cast(Any, [np.float32(10), 5]))
    for bad in ((np.complex128(1.0), 2.0), ("a", 2.0), (True, 2.0), (1.0,), 3.0):
        with pytest.raises(opspace.ArgumentTypeError, match="argument 'gains'"):
            opspace.Controller(m, "tool0", gains=cast(Any, bad))
    for delta in (np.complex128(1e-3), "x", True):
        with pytest.raises(opspace.OptionError, match="regularization must be"):
            m.task_inertia(q, "tool0", regularization=("damped", cast(Any, delta)))


def test_every_gains_pair_takes_real_numbers_and_interrupts_pass_through() -> None:
    """The whole-body frame task's and the priority controller's `gains` refuse a bool,
    a complex number or a string as `ArgumentTypeError`; an exception other than a
    failed conversion raised by an argument's `__float__` (Ctrl-C) passes through as
    it is."""
    m = opspace.Model.from_urdf(str(ROBOTS / "ur5.urdf"))
    opspace.PriorityController(m, [["tool0"]], gains=(10.0, 5.0))
    opspace.PriorityController(m, [["tool0"], ["wrist_3_link"]], gains=[(10.0, 5.0), (3, 1)])
    bad_levels: list[Any] = [(True, 1.0), (np.complex128(3 + 4j), 1.0), ("1", 1.0), [(np.bool_(True), 1.0)]]
    for bad in bad_levels:
        with pytest.raises(opspace.ArgumentTypeError, match="argument 'gains'"):
            opspace.PriorityController(m, [["tool0"]], gains=bad)
    wbc = opspace.WholeBodyController(m)
    wbc.add_frame_task("t", "tool0", gains=(10.0, 5.0))
    bad_pairs: list[Any] = [(True, 1.0), (np.complex128(3 + 4j), 1.0), (10**400, 1.0)]
    for bad in bad_pairs:
        with pytest.raises(opspace.ArgumentTypeError, match="argument 'gains'"):
            wbc.add_frame_task("u", "tool0", gains=bad)

    class Interrupting:
        def __float__(self) -> float:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        m.integrate(m.mid_range(), np.zeros(m.nv), cast(Any, Interrupting()))


def test_a_structurally_singular_mass_matrix_is_warned_and_kept_in_the_warnings() -> None:
    """The nine-DoF system on a free-flyer has a singular `A` at every configuration (its
    base frame moves as the joints it carries): the warning issued at load is also in
    `model.warnings`, as every load warning is."""
    with pytest.warns(opspace.ModelWarning, match="singular at every configuration"):
        m = opspace.Model.from_urdf(str(ROBOTS / "spatial_9dof.urdf"), floating_base=True)
    assert any("singular at every configuration" in w for w in m.warnings)
    assert not any("singular" in w for w in nine().warnings)
