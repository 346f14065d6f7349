"""The 3-D view of MJCF models (opspace.viz with ``mjcf=``, ``opspace.mjcf_visual_geoms``):
each geom on its body's frame, in its shape, pose and colour, mesh files embedded from
the model's folder only — on a hand-written model, robosuite's TIAGo (meshes) and
dm_control's humanoid (primitives), read back from the recordings."""

from __future__ import annotations

import importlib.util
import pathlib
import warnings

import numpy as np
import pytest

import opspace
import opspace.viz as viz
from conftest import ROBOTS
from test_viz import read

STL = "solid ok\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid ok\n"


def package_file(package: str, rel: str) -> pathlib.Path:
    """A file of an installed package, found without importing it (robosuite is
    installed without its dependencies, which its import needs)."""
    spec = importlib.util.find_spec(package)
    if spec is None or not spec.submodule_search_locations:
        pytest.skip(f"{package} is not installed (importlib.util.find_spec finds no package '{package}')")
    path = pathlib.Path(list(spec.submodule_search_locations)[0]) / rel
    assert path.is_file(), f"{package} is installed but has no {rel}"
    return path


def record(tmp_path: pathlib.Path, model: opspace.Model, mjcf: pathlib.Path, **kw) -> tuple[int, dict]:
    out = tmp_path / f"{mjcf.stem}.rrd"
    rec = viz.recording(out)
    n = viz.log_robot(rec, model, model.neutral(), mjcf=mjcf, **kw)
    rec.flush()
    rec.disconnect()
    assert out.stat().st_size > 0
    return n, read(out)


def shapes(rows: dict) -> dict[str, dict]:
    """The shape entities of a recording: ``{path: {column: value}}`` (one row each)."""
    out: dict[str, dict] = {}
    for k, r in rows.items():
        if k.endswith("/shape"):
            merged: dict = {}
            for row in r:
                merged.update({c: v for c, v in row.items() if v is not None})
            out[k] = merged
    return out


def kinds(rows: dict) -> dict[str, int]:
    count: dict[str, int] = {}
    for cols in shapes(rows).values():
        for kind in ("Boxes3D", "Ellipsoids3D", "Capsules3D", "Cylinders3D", "Asset3D"):
            if any(c.startswith(kind + ":") for c in cols):
                count[kind] = count.get(kind, 0) + 1
    return count


def test_a_hand_written_model_draws_each_geom_in_its_frame_shape_and_colour(tmp_path) -> None:
    folder = tmp_path / "robot"
    (folder / "assets").mkdir(parents=True)
    (folder / "assets" / "part.stl").write_text(STL)
    (folder / "assets" / "soft.msh").write_bytes(b"\0" * 16)
    secret = tmp_path / "secret.stl"
    secret.write_text("solid SECRET-CONTENT\nendsolid\n")
    (folder / "assets" / "escape.stl").symlink_to(secret)
    mjcf = folder / "robot.xml"
    mjcf.write_text(
        """<mujoco model="v">
  <compiler meshdir="assets"/>
  <default>
    <default class="visual"><geom contype="0" conaffinity="0" group="1" material="red"/></default>
    <default class="collision"><geom group="3"/></default>
  </default>
  <asset>
    <material name="red" rgba="1 0 0 1"/>
    <mesh name="part" file="part.stl" scale="1 -1 2"/>
    <mesh name="soft" file="soft.msh"/>
    <mesh name="escape" file="escape.stl"/>
    <mesh name="gone" file="missing.stl"/>
  </asset>
  <worldbody>
    <geom name="floor" type="plane" size="0 0 1" rgba="0 1 0 1"/>
    <body name="arm" pos="0 0 1">
      <joint name="j" axis="0 1 0"/>
      <inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/>
      <geom name="link" class="visual" type="capsule" fromto="0 0 0 0 0 -0.4" size="0.05"/>
      <geom name="shell" class="visual" type="mesh" mesh="part" pos="0.1 0 0"/>
      <geom name="soft" class="visual" type="mesh" mesh="soft"/>
      <geom name="escape" class="visual" type="mesh" mesh="escape"/>
      <geom name="gone" class="visual" type="mesh" mesh="gone"/>
      <geom name="hull" type="cylinder" size="0.06 0.2" pos="0 0 -0.2"/>
      <geom name="hidden" class="collision" type="box" size="0.1 0.1 0.1"/>
      <frame pos="0 0 -0.4"><body name="hand"><geom name="palm" type="box" size="0.01 0.02 0.03"/></body></frame>
    </body>
  </worldbody>
</mujoco>"""
    )
    g = {x.name: x for x in opspace.mjcf_visual_geoms(mjcf)}
    assert len(g) == 9 and g["link"].frame == "arm" and g["floor"].frame == "world" and g["palm"].frame == "hand"
    assert g["gone"].file is None and "missing.stl" in str(g["gone"].unavailable)
    model = opspace.Model.from_mjcf(mjcf)
    with pytest.warns(UserWarning) as w:
        n, rows = record(tmp_path, model, mjcf)
    messages = [str(x.message) for x in w if "skipped" in str(x.message)]
    assert len(messages) == 3, messages
    for needle in ("escape.stl' skipped", "missing.stl' not found", ".msh format"):
        assert sum(needle in m for m in messages) == 1, (needle, messages)
    # Drawn: the floor, the capsule, the one mesh inside the folder and the palm — the
    # arm's cylinder collides on a body with visual geoms, the box is in group 3.
    assert n == 4
    s = shapes(rows)
    assert set(s) == {f"/robot/frames/{f}/shape" for f in ("world/visual_0", "arm/visual_0", "arm/visual_1", "hand/visual_0")}
    assert s["/robot/frames/world/visual_0/shape"]["Boxes3D:half_sizes"] == [pytest.approx([viz.PLANE_EXTENT] * 2 + [0.0])]
    caps = s["/robot/frames/arm/visual_0/shape"]
    assert caps["Capsules3D:lengths"] == [pytest.approx(0.4)] and caps["Capsules3D:radii"] == [pytest.approx(0.05)]
    assert caps["Capsules3D:translations"] == [pytest.approx([0, 0, -0.2])]
    red = 0xFF0000FF
    assert caps["Capsules3D:colors"] == [red]
    place = rows["/robot/frames/arm/visual_0"][0]
    np.testing.assert_allclose(place["Transform3D:translation"][0], [0, 0, -0.2], atol=1e-12)
    mesh = s["/robot/frames/arm/visual_1/shape"]
    assert mesh["Asset3D:albedo_factor"] == [red]
    np.testing.assert_allclose(np.reshape(mesh["Transform3D:mat3x3"][0], (3, 3)), np.diag([1, -1, 2]))
    np.testing.assert_allclose(rows["/robot/frames/arm/visual_1"][0]["Transform3D:translation"][0], [0.1, 0, 0])
    assert b"SECRET-CONTENT" not in (tmp_path / "robot.rrd").read_bytes()
    # collision=True: the cylinder and the group-3 box too; False: the arm's visual
    # geoms and the palm's box only if it does not collide (it does).
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert record(tmp_path, model, mjcf, collision=True)[0] == 6
        assert record(tmp_path, model, mjcf, collision=False)[0] == 2
        assert record(tmp_path, model, mjcf, groups=(0,))[0] == 3
    with pytest.raises(opspace.OptionError, match="includes"):
        opspace.mjcf_visual_geoms(mjcf, includes="everywhere")  # type: ignore[arg-type]
    bad = folder / "bad.xml"
    bad.write_text('<mujoco><worldbody><body name="b"><geom type="blob"/></body></worldbody></mujoco>')
    with pytest.raises(opspace.Error, match=r"<geom> .*'type' is 'blob'"):
        opspace.mjcf_visual_geoms(bad)
    with pytest.raises(opspace.OptionError, match="not both"):
        viz.log_robot(viz.recording(tmp_path / "x.rrd"), model, model.neutral(), urdf=mjcf, mjcf=mjcf)


def test_robosuite_tiago_every_visual_mesh_resolves_and_is_embedded(tmp_path) -> None:
    """robosuite's TIAGo: 55 geoms, the 46 mesh geoms' files all found; by default the
    29 visual-only geoms (group 1: 28 meshes and a box) are drawn, with collision=True
    the 26 colliding ones too."""
    mjcf = package_file("robosuite", "models/assets/robots/tiago/robot.xml")
    geoms = opspace.mjcf_visual_geoms(mjcf)
    model = opspace.Model.from_mjcf(mjcf)
    assert len(geoms) == 55 and {g.frame for g in geoms} <= set(model.frame_names)
    mesh_geoms = [g for g in geoms if g.kind == "mesh"]
    assert len(mesh_geoms) == 46 and all(g.file is not None and pathlib.Path(g.file).is_file() for g in mesh_geoms)
    visual = [g for g in geoms if not g.collides]
    assert len(visual) == 29 and all(g.group == 1 for g in visual)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        n, rows = record(tmp_path, model, mjcf)
    count = kinds(rows)
    print("TIAGo:", len(geoms), "geoms,", len(mesh_geoms), "meshes resolved,", n, "shapes logged:", count)
    assert n == 29 and count == {"Asset3D": 28, "Boxes3D": 1}
    package = mjcf.parent.resolve()
    assets = [s["Asset3D:media_type"] for s in shapes(rows).values() if "Asset3D:media_type" in s]
    assert len(assets) == 28 and all(t == ["model/stl"] for t in assets)
    n, rows = record(tmp_path, model, mjcf, collision=True)
    assert n == 55 and kinds(rows) == {"Asset3D": 46, "Boxes3D": 3, "Cylinders3D": 6}
    assert all(package in pathlib.Path(str(g.file)).resolve().parents for g in mesh_geoms)


def test_dm_control_humanoid_primitives_at_their_poses(tmp_path) -> None:
    """dm_control's humanoid: 20 geoms, all colliding (so all drawn): 16 capsules (most
    by fromto), 3 spheres and the floor, in the material colour of their class."""
    mjcf = package_file("dm_control", "suite/humanoid.xml")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # sites named like bodies
        model = opspace.Model.from_mjcf(mjcf)
    geoms = opspace.mjcf_visual_geoms(mjcf)
    assert len(geoms) == 20 and all(g.collides for g in geoms)
    n, rows = record(tmp_path, model, mjcf)
    count = kinds(rows)
    print("humanoid:", n, "shapes logged:", count)
    assert n == 20 and count == {"Capsules3D": 16, "Ellipsoids3D": 3, "Boxes3D": 1}
    # Each shape's placement is its geom's pose in the body frame; the colour of the
    # material "self" (0.7 0.5 0.3 1, from the included materials.xml).
    seen: dict[str, int] = {}
    for g in geoms:
        i = seen.get(g.frame, 0)
        seen[g.frame] = i + 1
        place = rows[f"/robot/frames/{g.frame}/visual_{i}"][0]
        np.testing.assert_allclose(place["Transform3D:translation"][0], g.pos, atol=1e-6)
        np.testing.assert_allclose(np.reshape(place["Transform3D:mat3x3"][0], (3, 3)).T, g.rot, atol=1e-6)
    torso = shapes(rows)["/robot/frames/torso/visual_0/shape"]
    assert torso["Capsules3D:colors"] == [(178 << 24) | (128 << 16) | (76 << 8) | 255]
    assert torso["Capsules3D:lengths"] == [pytest.approx(0.14)] and torso["Capsules3D:radii"] == [pytest.approx(0.07)]


def test_the_module_command_records_an_mjcf_robot(tmp_path) -> None:
    """`python -m opspace.viz ROBOT.xml` (what the CLI's --rerun runs) reads an MJCF file
    by its root element: the bundled Fetch, whose mesh files are not bundled (each
    skipped with a warning), draws its boxes: the four mocap markers and the two
    gripper fingers."""
    import subprocess
    import sys

    out = tmp_path / "fetch.rrd"
    r = subprocess.run([sys.executable, "-m", "opspace.viz", str(ROBOTS / "fetch" / "fetch.xml"), "--out", str(out)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert r.stderr.count("skipped") == 15
    rows = read(out)
    import rerun as rr

    frames = opspace.Model.from_mjcf(ROBOTS / "fetch" / "fetch.xml").frame_names
    assert {f"/robot/frames/{rr.escape_entity_path_part(f)}" for f in frames} <= set(rows)
    assert kinds(rows) == {"Boxes3D": 6}


ARM = """<mujoco model="arm">
  <default><joint range="-90 150" damping="0.1"/><geom type="capsule" size="0.04" rgba="0.2 0.4 0.8 1"/></default>
  <worldbody>
    <geom name="floor" type="plane" size="1 1 0.1"/>
    <body name="l1" pos="0 0 0.1"><joint name="j1" axis="0 0 1"/><geom fromto="0 0 0 0 0 0.3"/>
      <body name="l2" pos="0 0 0.3"><joint name="j2" axis="0 1 0"/><geom fromto="0 0 0 0.3 0 0"/>
        <body name="l3" pos="0.3 0 0"><joint name="j3" axis="0 1 0"/><geom fromto="0 0 0 0.25 0 0"/>
          <body name="l4" pos="0.25 0 0"><joint name="j4" axis="0 0 1"/><geom type="box" size="0.03 0.03 0.03"/>
            <body name="l5" pos="0.05 0 0"><joint name="j5" axis="1 0 0"/><geom type="sphere" size="0.03"/>
              <body name="l6" pos="0.05 0 0"><joint name="j6" axis="0 1 0"/><geom type="cylinder" size="0.02 0.03"/>
                <body name="l7" pos="0.05 0 0"><joint name="j7" axis="1 0 0"/><geom type="ellipsoid" size="0.02 0.03 0.04"/>
                  <site name="tip" pos="0.05 0 0"/>
    </body></body></body></body></body></body></body>
  </worldbody>
</mujoco>"""


def test_simulate_records_an_mjcf_robot_with_its_geoms(tmp_path) -> None:
    """`opspace simulate dextrous --robot ARM.xml --rerun FILE`: the recording holds the
    MJCF arm's eight geoms (the floor and seven primitives, in their shapes) beside its
    ellipsoids and both runs."""
    import os
    import subprocess
    import sys

    from conftest import ROOT, opspace_exe

    exe = opspace_exe()
    arm = tmp_path / "arm.xml"
    arm.write_text(ARM)
    f = tmp_path / "arm.rrd"
    r = subprocess.run([str(exe), "simulate", "dextrous", "--robot", str(arm), "--frame", "tip", "--split", "j2",
                        "--duration", "0.2", "--rerun", str(f), "--out", str(tmp_path / "sim")],
                       capture_output=True, text=True, env={**os.environ, "OPSPACE_PYTHON": sys.executable}, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    rows = read(f)
    assert kinds(rows) == {"Boxes3D": 2, "Capsules3D": 3, "Ellipsoids3D": 2, "Cylinders3D": 1}
    assert "/robot/inertia/whole" in rows
    assert len([p for p in rows if p.startswith("/runs/") and p.endswith("/tool_path")]) == 2
