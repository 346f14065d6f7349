"""Models, macro/mini analyses, controllers and results pickle, copy and travel to
process pools (multiprocessing with fork and spawn, concurrent.futures): a model's
pickle carries its URDF text and options, so no file is needed where it lands."""

from __future__ import annotations

import concurrent.futures
import copy
import multiprocessing
import pickle

import numpy as np
import pytest

import opspace
from conftest import ROBOTS, nine


def test_model_round_trips_with_its_options() -> None:
    m = opspace.Model.from_urdf(
        ROBOTS / "panda.urdf", locked_joints={"panda_finger_joint1": 0.01, "panda_finger_joint2": 0.0}
    )
    back = pickle.loads(pickle.dumps(m))
    assert back.dof == m.dof == 7 and back.joint_names == m.joint_names
    q = m.random_configuration(seed=3)
    assert np.array_equal(back.mass_matrix(q), m.mass_matrix(q))
    assert np.array_equal(back.frame_pose(q, "panda_hand"), m.frame_pose(q, "panda_hand"))
    f = opspace.Model.from_urdf(ROBOTS / "ur5.urdf", floating_base=True)
    assert pickle.loads(pickle.dumps(f)).dof == f.dof == 12
    for c in (copy.copy(m), copy.deepcopy(m)):
        assert np.array_equal(c.mass_matrix(q), m.mass_matrix(q))


def test_macro_mini_controller_and_results_round_trip() -> None:
    m = nine()
    q = m.random_configuration(seed=5)
    mm = opspace.MacroMini(m, "tool", "mini_joint1", offset=[0.01, 0.0, 0.02])
    r = mm.analyze(q)
    mm2 = pickle.loads(pickle.dumps(mm))
    r2 = mm2.analyze(q)
    assert np.array_equal(r.lambda_o, r2.lambda_o) and r.eq5_residual == r2.eq5_residual
    r3 = pickle.loads(pickle.dumps(r))
    assert np.array_equal(r3.ratios, r.ratios) and r3.a22_residual == r.a22_residual
    ctl = opspace.Controller(m, "tool", gains=(12.0, 9.0), regularization=("damped", 1e-3))
    ctl.add_dextrous(list(range(3, 9)), 50.0, mass_weighted=True)
    ctl.add_joint_limits(0.1, 0.2)
    ctl.add_damping(10.0)
    ctl.add_posture(m.mid_range(), 2.0)
    ctl.monitor_joints([3, 4])
    ctl2 = pickle.loads(pickle.dumps(ctl))
    pose = m.frame_pose(q, "tool")
    v = np.full(9, 0.1)
    target = (pose[:3, 3] + [0.01, 0.0, 0.0], pose[:3, :3])
    assert np.array_equal(ctl.step(q, v, *target), ctl2.step(q, v, *target))
    assert ctl.diagnostics == ctl2.diagnostics


def _ratios(args: tuple[opspace.MacroMini, int]) -> float:
    mm, seed = args  # the analysis arrived by pickle, with its model
    ratio = mm.sample_theorem1(20, seed=seed)["max_ratio"]
    assert ratio is not None
    return ratio


def _mass_matrix(args: tuple[opspace.Model, np.ndarray]) -> np.ndarray:
    m, q = args
    return m.mass_matrix(q)


@pytest.mark.parametrize("method", ["fork", "spawn"])
def test_multiprocessing_pool_carries_models(method: str) -> None:
    if method not in multiprocessing.get_all_start_methods():  # pragma: no cover
        pytest.skip(f"no {method} here")
    m = nine()
    qs = [m.random_configuration(seed=s) for s in range(6)]
    ctx = multiprocessing.get_context(method)
    m.mass_matrix_batch(np.array(qs))  # a batch call in the parent first (fork safety)
    with ctx.Pool(2) as pool:
        out = pool.map(_mass_matrix, [(m, q) for q in qs])
    for a, q in zip(out, qs):
        assert np.array_equal(a, m.mass_matrix(q))


def test_process_pool_executor_carries_analyses() -> None:
    m = nine()
    mm = opspace.MacroMini(m, "tool", "mini_joint1")
    ctx = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(2, mp_context=ctx) as ex:
        remote = list(ex.map(_ratios, [(mm, s) for s in (1, 2, 3)]))
    local = [mm.sample_theorem1(20, seed=s)["max_ratio"] for s in (1, 2, 3)]
    assert remote == local
