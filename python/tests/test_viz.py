"""The 3-D view (opspace.viz): recordings written with the Rerun SDK and read back —
entity paths, poses, ellipsoids and Theorem-1 scalars as computed."""

from __future__ import annotations

import pathlib
from typing import Any

import numpy as np
import pytest

import opspace
import opspace.viz as viz
from conftest import ROBOTS, nine


def read(path: pathlib.Path) -> dict[str, list[dict[str, Any]]]:
    """Every logged row of a recording: ``{entity: [{column: value}]}``."""
    from rerun.chunk import RrdReader

    rows: dict[str, list[dict[str, Any]]] = {}
    for ch in RrdReader(path).store().stream():
        rb = ch.to_record_batch()
        for i in range(rb.num_rows):
            rows.setdefault(ch.entity_path, []).append({n: rb.column(n)[i].as_py() for n in rb.schema.names})
    return rows


def test_robot_ellipsoids_and_ratios_read_back(tmp_path) -> None:
    m = nine()
    q = m.mid_range()
    path = tmp_path / "nine.rrd"
    rec = viz.recording(path)
    viz.log_robot(rec, m, q, urdf=ROBOTS / "spatial_9dof.urdf")
    logged = viz.log_macro_mini(rec, m, q, "tool", "mini_joint1")
    rec.flush()
    rec.disconnect()
    rows = read(path)
    assert {f"/robot/frames/{f}" for f in m.frame_names} <= set(rows)
    tool = rows["/robot/frames/tool"][-1]
    np.testing.assert_allclose(tool["Transform3D:translation"][0], m.frame_pose(q, "tool")[:3, 3], rtol=1e-6, atol=1e-7)
    # The ellipsoids: semi-axes = scale × the eigenvalues of the translational blocks.
    r = opspace.MacroMini(m, frame="tool", split="mini_joint1").analyze(q)
    for name, block in (("whole", r.lambda_o[:3, :3]), ("mini", r.lambda_m_world[:3, :3])):
        e = rows[f"/robot/inertia/{name}"][-1]
        half = np.array(e["Ellipsoids3D:half_sizes"][0])
        np.testing.assert_allclose(half, logged["scale"] * np.sort(np.linalg.eigvalsh(block))[::-1], rtol=1e-6)
        np.testing.assert_allclose(e["Ellipsoids3D:centers"][0], m.frame_pose(q, "tool")[:3, 3], rtol=1e-6, atol=1e-7)
        # The rotation maps the first axis onto the largest eigenvector.
        x, y, z, w = e["Ellipsoids3D:quaternions"][0]
        R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                      [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                      [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
        np.testing.assert_allclose(R.T @ block @ R, np.diag(half / logged["scale"]), atol=1e-5 * half.max() / logged["scale"])
    # The whole never exceeds the mini along an axis (Theorem 1 on the blocks).
    assert np.all(logged["whole"]["half_sizes"] <= logged["mini"]["half_sizes"] * (1 + 1e-9))
    assert max(logged["mini"]["half_sizes"]) == pytest.approx(0.1)
    for k in range(6):
        assert rows[f"/theorem1/ratio_{k + 1}"][-1]["Scalars:scalars"] == [pytest.approx(r.ratios[k])]
        assert rows[f"/theorem1/lower_bound_{k + 1}"][-1]["Scalars:scalars"] == [pytest.approx(r.lower_bounds[k])]


def test_primitive_shapes_and_a_run_over_time(tmp_path) -> None:
    urdf = tmp_path / "shapes.urdf"
    urdf.write_text(
        '<robot name="s"><link name="base"/>'
        '<link name="l1"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>'
        '<visual><origin xyz="0 0 0.1"/><geometry><box size="0.1 0.2 0.3"/></geometry></visual>'
        '<visual><geometry><cylinder radius="0.05" length="0.4"/></geometry></visual>'
        '<visual><geometry><sphere radius="0.07"/></geometry></visual>'
        '<visual><geometry><mesh filename="package://nowhere/x.stl"/></geometry></visual></link>'
        '<joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>'
        '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>'
    )
    m = opspace.Model.from_urdf(urdf)
    path = tmp_path / "shapes.rrd"
    rec = viz.recording(path)
    viz.log_robot(rec, m, [0.3], urdf=urdf)
    # A run: the frames and the tool path over time.
    m9 = nine()
    run = opspace.scenario_dynamic_consistency(m9, "tool", 0.1)["runs"]["undisturbed"]
    steps = viz.log_run(rec, m9, run, frame="tool", split="mini_joint1", every=25, prefix="nine")
    rec.flush()
    rec.disconnect()
    rows = read(path)
    assert rows["/robot/frames/l1/visual_0/shape"][0]["Boxes3D:half_sizes"] == [pytest.approx([0.05, 0.1, 0.15])]
    assert rows["/robot/frames/l1/visual_1/shape"][0]["Cylinders3D:radii"] == [pytest.approx(0.05)]
    assert rows["/robot/frames/l1/visual_2/shape"][0]["Ellipsoids3D:half_sizes"] == [pytest.approx([0.07] * 3)]
    assert "/robot/frames/l1/visual_3/shape" not in rows  # an unresolvable mesh is skipped
    assert steps == len(range(0, len(run["t"]), 25)) and len(rows["/nine/tool_path"]) == steps
    last = rows["/nine/tool_path"][-1]["LineStrips3D:strips"][0]
    np.testing.assert_allclose(last[-1], run["ee_position"][(steps - 1) * 25], rtol=1e-6)
    assert len(rows["/nine/inertia/whole"]) == steps
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(ValueError, match="scale"):
            viz.log_macro_mini(viz.recording(tmp_path / "y.rrd"), m9, m9.mid_range(), "tool", "mini_joint1", scale=bad)
    with pytest.raises(ValueError, match="every"):
        viz.log_run(viz.recording(tmp_path / "x.rrd"), m9, run, every=0)


def test_command_line_recordings(tmp_path) -> None:
    """`opspace simulate … --rerun FILE` and `opspace demo --rerun FILE` write recordings
    holding the robot, its ellipsoids and every run (via `python -m opspace.viz`)."""
    import os
    import subprocess
    import sys

    from conftest import ROOT, opspace_exe

    exe = opspace_exe()
    env = {**os.environ, "OPSPACE_PYTHON": sys.executable}
    f = tmp_path / "sim.rrd"
    r = subprocess.run([str(exe), "simulate", "dextrous", "--duration", "0.2", "--rerun", str(f), "--out", str(tmp_path / "sim")],
                       capture_output=True, text=True, env=env, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    rows = read(f)
    assert "/robot/inertia/whole" in rows and "/theorem1/ratio_1" in rows
    paths = [p for p in rows if p.startswith("/runs/") and p.endswith("/tool_path")]
    assert len(paths) == 2, paths  # with and without the dextrous potential
    # A bad module call is one line, no traceback.
    r = subprocess.run([sys.executable, "-m", "opspace.viz", str(tmp_path / "missing.urdf"), "--out", str(tmp_path / "x.rrd")],
                       capture_output=True, text=True)
    assert r.returncode == 1 and "missing.urdf" in r.stderr and "Traceback" not in r.stderr


def test_a_urdf_cannot_make_a_recording_embed_another_file(tmp_path) -> None:
    """Meshes resolve only inside the URDF's folder tree (or `mesh_paths`), to mesh files:
    `file:///etc/passwd`, a `..` path and a symlink out of the folder are skipped with a
    warning and never reach the recording; a mesh inside the folder is embedded."""
    secret = tmp_path / "outside" / "secret.stl"
    secret.parent.mkdir()
    secret.write_text("solid SECRET-CONTENT\nendsolid\n")
    folder = tmp_path / "robot"
    (folder / "meshes").mkdir(parents=True)
    (folder / "meshes" / "link.stl").write_text(
        "solid ok\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid ok\n"
    )
    (folder / "meshes" / "escape.stl").symlink_to(secret)
    meshes = ["file:///etc/passwd", "../outside/secret.stl", "meshes/escape.stl", "file:///etc/hostname.stl", "meshes/link.stl"]
    visuals = "".join(f'<visual><geometry><mesh filename="{f}"/></geometry></visual>' for f in meshes)
    urdf = folder / "evil.urdf"
    urdf.write_text(
        '<robot name="e"><link name="base"/>'
        f'<link name="l1"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>{visuals}</link>'
        '<joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>'
        '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>'
    )
    m = opspace.Model.from_urdf(urdf)
    path = tmp_path / "evil.rrd"
    rec = viz.recording(path)
    with pytest.warns(UserWarning, match="skipped") as w:
        viz.log_robot(rec, m, [0.3], urdf=urdf)
    assert len([x for x in w if "skipped" in str(x.message)]) == 4
    rec.flush()
    rec.disconnect()
    assert [it["path"] for it in viz._visuals(urdf)["l1"]] == [str((folder / "meshes" / "link.stl").resolve())]
    rows = read(path)
    assert "/robot/frames/l1/visual_0/shape" in rows  # the mesh inside the folder
    assert not any(k.startswith("/robot/frames/l1/visual_1") for k in rows)
    data = path.read_bytes()
    assert b"root:x:0:0" not in data and b"SECRET-CONTENT" not in data


def _erd(rel_path: str) -> pathlib.Path:
    import sys

    for p in map(pathlib.Path, sys.path):
        cand = p / "cmeel.prefix" / "share" / "example-robot-data" / "robots" / rel_path
        if cand.is_file():
            return cand
    pytest.skip("example-robot-data not found")


@pytest.mark.parametrize(
    "rel_path,meshes",
    [("talos_data/robots/talos_full_v2.urdf", 48), ("tiago_description/robots/tiago.urdf", 44)],
)
def test_example_robot_data_meshes_resolve_through_their_package(rel_path: str, meshes: int, tmp_path, monkeypatch) -> None:
    """Every `<visual>` mesh of Talos and TIAGo (`package://example-robot-data/…`, Talos's
    mostly `package:///…`) resolves by walking up from the URDF's folder to the
    `example-robot-data` package, with no `mesh_paths` and no `ROS_PACKAGE_PATH`, and
    each is recorded as an `Asset3D`."""
    import warnings
    import xml.etree.ElementTree as ET

    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
    urdf = _erd(rel_path)
    names = [m.get("filename", "") for link in ET.parse(urdf).getroot().iter("link") for v in link.findall("visual") for m in v.iter("mesh")]
    assert len(names) == meshes and all(n.startswith("package://") for n in names)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        visuals = viz._visuals(urdf)
    paths = [it["path"] for items in visuals.values() for it in items if it["kind"] == "mesh"]
    assert len(paths) == meshes
    package = urdf.parents[2].resolve()  # …/share/example-robot-data
    assert all(pathlib.Path(p).is_file() and package in pathlib.Path(p).parents for p in paths)
    m = opspace.Model.from_urdf(urdf)
    out = tmp_path / "robot.rrd"
    rec = viz.recording(out)
    viz.log_robot(rec, m, m.neutral(), urdf=urdf)
    rec.flush()
    rec.disconnect()
    rows = read(out)
    assets = [k for k, r in rows.items() if k.endswith("/shape") and any(c.startswith("Asset3D:") for c in r[0])]
    print(urdf.stem, f"{len(paths)} of {len(names)} meshes resolved, {len(assets)} Asset3D entities")
    assert len(assets) == meshes


def test_package_uris_resolve_on_ros_package_path_and_mesh_paths_only_inside_them(tmp_path, monkeypatch) -> None:
    """`package://NAME/rest` against `ROS_PACKAGE_PATH` (`D/NAME/rest`, or `D/rest` when
    `D/package.xml` names NAME) and `mesh_paths`; a `..` or a symlink out of the package
    folder, and a file without a mesh extension, are skipped with a warning."""
    stl = "solid ok\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid ok\n"
    ws = tmp_path / "ws"
    (ws / "my_robot" / "meshes").mkdir(parents=True)
    (ws / "my_robot" / "package.xml").write_text("<package><name>my_robot</name></package>")
    (ws / "my_robot" / "meshes" / "a.stl").write_text(stl)
    (ws / "my_robot" / "meshes" / "notes.txt").write_text("not a mesh")
    secret = tmp_path / "secret.stl"
    secret.write_text("solid SECRET\nendsolid\n")
    (ws / "my_robot" / "meshes" / "escape.stl").symlink_to(secret)
    # A package folder whose name is not its package's (D/rest through package.xml).
    (tmp_path / "other" / "renamed_dir").mkdir(parents=True)
    (tmp_path / "other" / "renamed_dir" / "package.xml").write_text("<package>\n  <name> renamed </name>\n</package>")
    (tmp_path / "other" / "renamed_dir" / "b.stl").write_text(stl)
    elsewhere = tmp_path / "robots"
    elsewhere.mkdir()
    urdf = elsewhere / "r.urdf"
    uris = [
        "package://my_robot/meshes/a.stl",
        "package://renamed/b.stl",
        "package://my_robot/meshes/escape.stl",
        "package://my_robot/../secret.stl",
        "package://my_robot/meshes/notes.txt",
    ]
    visuals = "".join(f'<visual><geometry><mesh filename="{u}"/></geometry></visual>' for u in uris)
    urdf.write_text(f'<robot name="r"><link name="base">{visuals}</link></robot>')
    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
    with pytest.warns(UserWarning, match="skipped") as w:
        assert viz._visuals(urdf) == {}
    assert len(w) == 5
    monkeypatch.setenv("ROS_PACKAGE_PATH", f"/nonexistent:{ws}:{tmp_path / 'other' / 'renamed_dir'}")
    with pytest.warns(UserWarning, match="skipped") as w:
        got = [it["path"] for it in viz._visuals(urdf)["base"]]
    assert got == [str((ws / "my_robot" / "meshes" / "a.stl").resolve()), str((tmp_path / "other" / "renamed_dir" / "b.stl").resolve())]
    assert sorted(str(x.message).split("'")[1] for x in w) == sorted(uris[2:])
    # mesh_paths: D/NAME/rest; the walk up finds a package beside the URDF's folder.
    monkeypatch.delenv("ROS_PACKAGE_PATH")
    with pytest.warns(UserWarning):
        assert [it["path"] for it in viz._visuals(urdf, mesh_paths=[ws])["base"]] == got[:1]
    inside = ws / "my_robot" / "urdf"
    inside.mkdir()
    (inside / "r.urdf").write_text(urdf.read_text())
    with pytest.warns(UserWarning):
        assert [it["path"] for it in viz._visuals(inside / "r.urdf")["base"]] == got[:1]
