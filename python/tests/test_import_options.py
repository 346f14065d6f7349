"""The loading options of `Model.from_urdf`: `planar_base=True` against Pinocchio's
`buildModelFromUrdf(path, JointModelPlanar())`, `locked_joints` glob patterns and
`keep_joints` against Pinocchio's `buildReducedModel`, the URDF's `<dynamics>`
(`Model.damping`, `Model.friction`), and the testbed's `joint_dynamics=True`."""

from __future__ import annotations

import pathlib
import pickle
import sys

import numpy as np
import pinocchio as pin
import pytest

import opspace
from conftest import ROBOTS, random_q


def erd(rel_path: str) -> str:
    """A URDF of example-robot-data (the test requirements install it)."""
    for p in map(pathlib.Path, sys.path):
        cand = p / "cmeel.prefix" / "share" / "example-robot-data" / "robots" / rel_path
        if cand.is_file():
            return str(cand)
    pytest.skip("example-robot-data not found")


def rel(a, b) -> float:
    a, b = np.asarray(a), np.asarray(b)
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


def reduced(pm, locked: list[str]):
    """Pinocchio's model with `locked` held at its neutral configuration."""
    if not locked:
        return pm
    return pin.buildReducedModel(pm, [pm.getJointId(j) for j in locked], pin.neutral(pm))


def worst_differences(ours: opspace.Model, pm, rng, samples: int = 5) -> dict[str, float]:
    """The largest relative differences of every frame's pose (FK), A (CRBA), RNEA and
    ABA over `samples` random states, the same q, v, a passed to both."""
    pd = pm.createData()
    # Every link's frame (Pinocchio's universe stands for `floating_base_origin`).
    frames = [(f, pm.getFrameId(f)) for f in ours.frame_names if pm.existFrame(f)]
    assert len(frames) == len(ours.frame_names) - ("floating_base_origin" in ours.frame_names)
    worst = {"fk": 0.0, "crba": 0.0, "rnea": 0.0, "aba": 0.0}
    for _ in range(samples):
        q = random_q(ours, rng)
        v, a = rng.normal(size=ours.nv), rng.normal(size=ours.nv)
        pin.framesForwardKinematics(pm, pd, q)
        for name, fid in frames:
            worst["fk"] = max(worst["fk"], rel(ours.frame_pose(q, name), pd.oMf[fid].homogeneous))
        M = pin.crba(pm, pd, q)
        M = np.triu(M) + np.triu(M, 1).T
        worst["crba"] = max(worst["crba"], rel(ours.mass_matrix(q), M))
        worst["rnea"] = max(worst["rnea"], rel(ours.rnea(q, v, a), pin.rnea(pm, pd, q, v, a)))
        worst["aba"] = max(worst["aba"], rel(ours.aba(q, v, a), pin.aba(pm, pd, q, v, a)))
    return worst


@pytest.mark.parametrize(
    "path,pattern,locked",
    [
        (str(ROBOTS / "panda.urdf"), "panda_finger_joint?", ["panda_finger_joint1", "panda_finger_joint2"]),
        # TIAGo as the mobile manipulator it is, on its wheels' plane.
        ("tiago_description/robots/tiago.urdf", "wheel_*", ["wheel_right_joint", "wheel_left_joint"]),
    ],
)
def test_planar_base_matches_pinocchio_joint_model_planar(path: str, pattern: str, locked: list[str], rng) -> None:
    path = path if path.startswith("/") else erd(path)
    ours = opspace.Model.from_urdf(path, planar_base=True, locked_joints=[pattern])
    pm = reduced(pin.buildModelFromUrdf(path, pin.JointModelPlanar()), locked)
    assert (ours.nq, ours.nv) == (pm.nq, pm.nv)
    assert ours.joint_names == list(pm.names)[1:]
    assert ours.joints[0].kind == "planar" and ours.velocity_names[:3] == ["root_joint.vx", "root_joint.vy", "root_joint.wz"]
    worst = worst_differences(ours, pm, rng)
    print(pathlib.Path(path).stem, "on a planar base:", {k: f"{x:.1e}" for k, x in worst.items()})
    for k, w in worst.items():
        assert w <= 1e-12, f"{k}: {w:.2e}"
    back = pickle.loads(pickle.dumps(ours))
    assert back.joint_names == ours.joint_names and back.nq == ours.nq


def test_keep_joints_keeps_tiagos_arm_as_pinocchio_reduces_it(rng) -> None:
    path = erd("tiago_description/robots/tiago.urdf")
    ours = opspace.Model.from_urdf(path, keep_joints=["arm_[1-7]_joint"])
    assert ours.joint_names == [f"arm_{k}_joint" for k in range(1, 8)]
    full = pin.buildModelFromUrdf(path)
    others = [n for n in list(full.names)[1:] if not n.startswith("arm_")]
    assert len(others) == 41  # wheels, torso, head and the hand's joints
    worst = worst_differences(ours, reduced(full, others), rng)
    print("TIAGo keeping its arm:", {k: f"{x:.1e}" for k, x in worst.items()})
    for k, w in worst.items():
        assert w <= 1e-12, f"{k}: {w:.2e}"
    # With a mapping, locked_joints gives the values of the joints not kept.
    raised = opspace.Model.from_urdf(path, keep_joints=["arm_*"], locked_joints={"torso_lift_joint": 0.3})
    up = raised.frame_pose(raised.neutral(), "arm_1_link")[2, 3] - ours.frame_pose(ours.neutral(), "arm_1_link")[2, 3]
    assert up == pytest.approx(0.3, abs=1e-12)
    # A planar base keeps moving; the pickle keeps the kept joints.
    mobile = opspace.Model.from_urdf(path, keep_joints=["arm_*"], planar_base=True)
    assert mobile.nv == 3 + 7
    back = pickle.loads(pickle.dumps(mobile))
    assert back.joint_names == mobile.joint_names


def test_locked_joints_patterns_on_talos() -> None:
    path = erd("talos_data/robots/talos_full_v2.urdf")
    full = opspace.Model.from_urdf(path)
    grippers = [n for n in full.joint_names if n.startswith("gripper_")]
    assert len(grippers) == 14
    by_pattern = opspace.Model.from_urdf(path, locked_joints=["gripper_*"], floating_base=True)
    exact = opspace.Model.from_urdf(path, locked_joints=grippers, floating_base=True)
    assert by_pattern.joint_names == exact.joint_names and by_pattern.nv == full.nv - 14 + 6
    q = by_pattern.neutral()
    np.testing.assert_array_equal(by_pattern.mass_matrix(q), exact.mass_matrix(q))
    # A value given by a pattern applies to every joint it matches.
    bent = opspace.Model.from_urdf(path, locked_joints={"gripper_*": 0.0, "head_?_joint": 0.1})
    q = full.neutral()
    q[[full.idx_q("head_1_joint"), full.idx_q("head_2_joint")]] = 0.1
    np.testing.assert_allclose(bent.frame_pose(bent.neutral(), "head_2_link"), full.frame_pose(q, "head_2_link"), atol=1e-14)


def test_patterns_matching_nothing_and_contradictions_are_errors() -> None:
    path = erd("talos_data/robots/talos_full_v2.urdf")
    with pytest.raises(opspace.UnknownNameError, match=r"^locked_joints: pattern 'grippr_\*' matches no moving joint$"):
        opspace.Model.from_urdf(path, locked_joints=["grippr_*"])
    with pytest.raises(opspace.UnknownNameError, match=r"^keep_joints: pattern 'lgs_\*' matches no moving joint$"):
        opspace.Model.from_urdf(path, keep_joints=["leg_*", "lgs_*"])
    with pytest.raises(opspace.UnknownNameError, match="unknown joint 'nope'"):
        opspace.Model.from_urdf(path, locked_joints=["nope"])
    with pytest.raises(opspace.Error, match="'leg_left_1_joint': is both kept and locked"):
        opspace.Model.from_urdf(path, keep_joints=["leg_*"], locked_joints=["leg_left_*"])
    with pytest.raises(opspace.OptionError, match="floating_base and planar_base exclude each other"):
        opspace.Model.from_urdf(path, floating_base=True, planar_base=True)
    # A floating joint cannot be locked, matched by a pattern or not.
    text = pathlib.Path(ROBOTS / "spatial_9dof.urdf").read_text()
    i = text.index("<link")
    first = text[i:].split('"')[1]
    text = text[:i] + f'<link name="w"/><joint name="free" type="floating"><parent link="w"/><child link="{first}"/></joint>' + text[i:]
    with pytest.raises(opspace.Error, match="'free': a floating joint can be neither locked"):
        opspace.Model.from_urdf_string(text, locked_joints=["fr*"])
    # keep_joints skips it: it keeps moving.
    assert opspace.Model.from_urdf_string(text, keep_joints=["mini_*"]).joints[0].name == "free"


def test_urdf_dynamics_are_read_and_the_testbed_applies_them() -> None:
    path = erd("tiago_description/robots/tiago.urdf")
    m = opspace.Model.from_urdf(path, keep_joints=["arm_*", "torso_lift_joint"])
    assert m.damping.shape == m.friction.shape == (m.nv,)
    k = m.idx_v("torso_lift_joint")
    assert (m.damping[k], m.friction[k]) == (1000.0, 0.0)
    j = m.joints[m.joint_id("arm_1_joint")]
    assert (j.damping, j.friction) == (1.0, 1.0)
    np.testing.assert_array_equal(m.damping, [j.damping for j in m.joints])
    # The rigid-body algorithms ignore them: the same A, RNEA as without <dynamics>.
    bare = opspace.Model.from_urdf_string(pathlib.Path(path).read_text().replace("<dynamics", "<nodynamics"), keep_joints=["arm_*", "torso_lift_joint"])
    assert not bare.damping.any()
    q, v = m.mid_range(), np.full(m.nv, 0.3)
    np.testing.assert_array_equal(m.rnea(q, v, v), bare.rnea(q, v, v))
    # The testbed: damped and with friction only with joint_dynamics=True.
    free, damped = opspace.Testbed(m), opspace.Testbed(m, joint_dynamics=True)
    tau = m.gravity_forces(q)
    for tb in (free, damped):
        tb.set_state(q, v)
        for _ in range(20):
            tb.step(tau)
    # 20 ms: the free arm keeps its kinetic energy (1.131 J), the damped one loses
    # more than half of it (0.497 J).
    ke = {tb: m.kinetic_energy(tb.q, tb.v) for tb in (free, damped)}
    assert ke[damped] < 0.6 * ke[free]
    back = pickle.loads(pickle.dumps(damped))
    back.step(tau)
    damped.step(tau)
    np.testing.assert_array_equal(back.v, damped.v)


def test_a_pickle_made_before_the_planar_base_still_loads() -> None:
    text = (ROBOTS / "spatial_9dof.urdf").read_text()
    m = opspace._native._model_from_recipe(text, {}, "independent", True, "warn", [])
    assert m.joint_names[0] == "root_joint" and m.nv == 9 + 6
