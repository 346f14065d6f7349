"""MJCF models through the Python API: the bundled Fetch (gymnasium-robotics) loaded,
locked by pattern, pickled, its macro/mini analysis from Python and from the command
line; keyframes as named configurations; errors as `opspace.Error` subclasses. The
comparison with MuJoCo on every robot file of the model packages is test_mjcf.py."""
from __future__ import annotations

import json
import pickle
import subprocess
import warnings

import numpy as np
import pytest

import opspace
from conftest import ROBOTS, opspace_exe

FETCH = ROBOTS / "fetch" / "fetch.xml"
#: The head and the fingers are off the hand's chain: locked for the macro/mini analysis.
LOCKED = ["robot0:head_*", "robot0:*_gripper_finger_joint"]


def fetch() -> opspace.Model:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", opspace.ModelWarning)
        return opspace.Model.from_mjcf(FETCH, locked_joints=LOCKED)


def test_fetch_loads_in_mujocos_order_with_its_base_slides() -> None:
    m = fetch()
    assert m.nq == m.nv == 11
    names = list(m.joint_names)
    assert names[:4] == ["robot0:slide0", "robot0:slide1", "robot0:slide2", "robot0:torso_lift_joint"]
    assert names[-1] == "robot0:wrist_roll_joint"
    assert [j.kind for j in m.joints][:4] == ["prismatic"] * 4
    # The equality constraint is not modelled, and said so.
    assert any("equality" in w for w in m.warnings)
    assert "qpos0" in m.named_configuration_names


def test_fetch_macro_mini_theorem_1_from_python(rng: np.random.Generator) -> None:
    m = fetch()
    mm = opspace.MacroMini(m, frame="robot0:grip", split="robot0:shoulder_lift_joint")
    assert (mm.n_macro, mm.n_mini) == (5, 6)
    lo, hi = np.array(m.lower_limits), np.array(m.upper_limits)
    lo, hi = np.where(np.isfinite(lo), lo, -np.pi), np.where(np.isfinite(hi), hi, np.pi)
    checked = 0
    for _ in range(20):
        q = rng.uniform(lo, hi)
        try:
            r = mm.analyze(q)
        except opspace.SingularError:
            continue
        checked += 1
        assert np.all(r.ratios <= 1 + 1e-9) and np.all(r.ratios >= r.lower_bounds * (1 - 1e-9))
        assert r.eq5_residual < 1e-9
        # Λ_O against the dense formula from the model's A and J (each checked against
        # MuJoCo's mj_fullM and mj_jacSite in test_mjcf.py).
        A = m.mass_matrix(q)
        J = m.jacobian(q, "robot0:grip")
        lam = np.linalg.inv(J @ np.linalg.solve(A, J.T))
        assert np.linalg.norm(r.lambda_o - lam) <= 1e-8 * np.linalg.norm(lam)
    assert checked >= 15


def test_fetch_macro_mini_from_the_command_line() -> None:
    out = subprocess.run(
        [str(opspace_exe()), "inertia", str(FETCH), "--frame", "robot0:grip", "--split",
         "robot0:shoulder_lift_joint", "--lock", ",".join(f"{p}=0" for p in LOCKED),
         "--samples", "200", "--json"],
        check=True, capture_output=True, text=True,
    ).stdout
    v = json.loads(out)
    assert (v["n_macro"], v["n_mini"]) == (5, 6), v.keys()


def test_an_mjcf_model_pickles_without_its_files(tmp_path) -> None:
    m = fetch()
    blob = pickle.dumps(m)
    m2 = pickle.loads(blob)
    q = m.named_configuration("qpos0")
    assert np.array_equal(m2.mass_matrix(q), m.mass_matrix(q))
    assert list(m2.joint_names) == list(m.joint_names)


def test_keyframes_and_ball_joints_from_a_string() -> None:
    xml = """<mujoco><worldbody><body name="b" pos="0 0 1"><freejoint name="root"/>
      <geom size="0.1"/><body name="c"><joint name="s" type="ball"/><geom size="0.1" pos="0 0 -0.3"/>
      </body></body></worldbody>
      <keyframe><key name="tilted" qpos="0 0 1 1 0 0 0 0.9238795 0.3826834 0 0"/></keyframe></mujoco>"""
    m = opspace.Model.from_mjcf_string(xml)
    assert (m.nq, m.nv) == (11, 9)
    q = m.named_configuration("tilted")
    # MuJoCo's [w, x, y, z] become [x, y, z, w].
    assert np.allclose(q[7:], [0.3826834, 0, 0, 0.9238795], atol=1e-7)
    with pytest.raises(opspace.UnknownNameError):
        m.named_configuration("standing")


def test_bad_mjcf_raises_opspace_errors(tmp_path) -> None:
    for xml, needle in [
        ("<mujoco><worldbody><body><joint type='screw'/></body></worldbody></mujoco>", "screw"),
        ("<mujoco><include file='x.xml'/></mujoco>", "include"),
        ("<mujoco><worldbody><body pos='nan 0 0'/></worldbody></mujoco>", "pos"),
    ]:
        with pytest.raises(opspace.Error, match=needle):
            opspace.Model.from_mjcf_string(xml)
    (tmp_path / "a.xml").write_text("<mujoco><include file='a.xml'/></mujoco>")
    with pytest.raises(opspace.Error, match="includes itself"):
        opspace.Model.from_mjcf(tmp_path / "a.xml")
    with pytest.raises(opspace.OptionError):
        opspace.Model.from_mjcf(FETCH, includes="everywhere")  # type: ignore[arg-type]


FEATURES = ROBOTS.parent / "tests" / "fixtures" / "mjcf" / "features.xml"


def test_the_features_the_packages_lack_match_mujoco() -> None:
    """Ball joints off their body's origin, a hinge and a ball in one body, `ref`,
    `<frame>`, `eulerseq`, `xyaxes`/`zaxis`/`axisangle`, `fullinertia`, a shell geom, a
    free root and a keyframe (tests/fixtures/mjcf/features.xml) against MuJoCo: A, the
    bias forces, every site's Jacobian and pose, every body's pose; the keyframe's pose."""
    mujoco = pytest.importorskip("mujoco")
    import sys

    sys.path.insert(0, str(ROBOTS.parent / "tools"))
    import mjcf_compare

    mj = mujoco.MjModel.from_xml_path(str(FEATURES))
    ours = opspace.Model.from_mjcf(FEATURES)
    assert [j.kind for j in ours.joints] == ["floating", "revolute", "spherical", "prismatic", "revolute", "spherical"]
    worst = mjcf_compare.compare_mujoco(ours, mj, states=8, seed=3)
    assert max(worst.values()) <= 1e-12, worst
    # The keyframe, MuJoCo's qpos, is the named configuration "home".
    data = mujoco.MjData(mj)
    data.qpos[:] = mj.key_qpos[0]
    mujoco.mj_forward(mj, data)
    q = ours.named_configuration("home")
    for b in range(1, mj.nbody):
        name = mujoco.mj_id2name(mj, mujoco.mjtObj.mjOBJ_BODY, b)
        pose = ours.frame_pose(q, name)
        assert np.allclose(pose[:3, 3], data.xpos[b], atol=1e-6), name
        assert np.allclose(pose[:3, :3], data.xmat[b].reshape(3, 3), atol=1e-6), name


def test_a_study_runs_on_an_mjcf_robot(tmp_path) -> None:
    pytest.importorskip("pyarrow")
    from opspace.study import run_spec

    spec = tmp_path / "fetch.toml"
    spec.write_text(
        f'robot = "{FETCH}"\nframe = "robot0:grip"\nsplit = "robot0:shoulder_lift_joint"\n'
        f"samples = 50\nlocked_joints = {LOCKED!r}\n".replace("'", '"')
    )
    summary = run_spec(spec, tmp_path / "out")
    assert (tmp_path / "out" / "study.parquet").exists()
    assert summary


def test_a_pickle_of_an_mjcf_model_needs_none_of_its_files(tmp_path) -> None:
    """The pickle carries the document with its includes in place and the links' mass
    properties: it loads to the same model after the folder is moved and the mesh file
    changed."""
    import shutil

    folder = tmp_path / "model"
    folder.mkdir()
    # A tetrahedron (OBJ) as a moving body's only geom: its inertia comes from the file.
    (folder / "tet.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n")
    (folder / "part.xml").write_text(
        "<mujoco><worldbody><body name='b'><joint name='j' axis='0 1 0'/>"
        "<geom type='mesh' mesh='tet' pos='0.2 0 0'/></body></worldbody></mujoco>"
    )
    (folder / "main.xml").write_text("<mujoco><asset><mesh file='tet.obj'/></asset><include file='part.xml'/></mujoco>")
    m = opspace.Model.from_mjcf(folder / "main.xml")
    q = m.neutral()
    A = m.mass_matrix(q)
    assert A[0, 0] > 0
    blob = pickle.dumps(m)
    (folder / "tet.obj").write_text("v 0 0 0\nv 9 0 0\nv 0 9 0\nv 0 0 9\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n")
    shutil.move(str(folder), str(tmp_path / "moved"))
    m2 = pickle.loads(blob)
    assert np.array_equal(m2.mass_matrix(q), A)
    # An error names the file and line it is on, an included one too.
    (tmp_path / "moved" / "part.xml").write_text("<mujoco>\n<worldbody>\n<body><joint axis='0 0 0'/></body></worldbody></mujoco>")
    with pytest.raises(opspace.UrdfError, match=r"part\.xml:3"):
        opspace.Model.from_mjcf(tmp_path / "moved" / "main.xml")
