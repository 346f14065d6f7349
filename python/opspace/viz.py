"""A 3-D view on the Rerun SDK: the robot at a configuration, the inertia ellipsoids of
the whole and of the mini at the tool, Theorem 1's ratios, and scenario runs over time,
saved as ``.rrd`` recordings (open them with ``rerun FILE.rrd``).

>>> import opspace, opspace.viz
>>> model = opspace.Model.from_urdf("robots/spatial_9dof.urdf")
>>> rec = opspace.viz.recording("/tmp/nine.rrd")
>>> opspace.viz.log_robot(rec, model, model.mid_range(), urdf="robots/spatial_9dof.urdf")
>>> opspace.viz.log_macro_mini(rec, model, model.mid_range(), "tool", "mini_joint1")
>>> rec.flush()

Entities (``prefix`` = ``"robot"`` by default):

* ``robot/frames/FRAME`` — every frame's world pose (``Transform3D``; the name one
  part of the path, its ``/`` and ``:`` escaped as Rerun's paths escape them);
* ``robot/frames/LINK/visual_I`` — the URDF's primitive visual geometry (boxes,
  cylinders, spheres) in the link frame; mesh files (STL, OBJ, DAE, glTF, PLY) are
  logged as ``Asset3D`` when the path resolves (:mod:`opspace._meshes`): relative paths
  inside the URDF's folder, ``package://NAME/rest`` against ``mesh_paths``, the
  ``ROS_PACKAGE_PATH`` folders and the packages found walking up from the URDF's folder
  (a folder ``NAME``, or one whose ``package.xml`` names ``NAME``), each only inside the
  folder it was found through, after symlinks; any other file is skipped with a
  warning, so a URDF cannot make a recording embed another file;
* ``robot/frames/BODY/visual_I`` — an MJCF model's geoms (``mjcf=``, or a file whose
  root element is ``<mujoco>``), read by :func:`opspace.mjcf_visual_geoms`: boxes,
  spheres, ellipsoids, cylinders, capsules and planes (an outline; an infinite one
  ``PLANE_EXTENT`` m across each way) in their colours, and mesh files (the compiler's
  ``meshdir`` under the model's folder) as ``Asset3D``s with the asset's ``scale``,
  when the file is a mesh file (STL, OBJ, …) inside the model's folder or a
  ``mesh_paths`` folder; MuJoCo's ``.msh`` files, missing files and meshes given by
  their vertices are skipped with a warning. Which geoms: those of ``groups`` (MuJoCo's
  viewer shows 0, 1 and 2), and of them the colliding ones (``contype`` or
  ``conaffinity`` not 0) only on bodies without visual-only geoms there — a body with
  visual geoms apart (robosuite's, MuJoCo Menagerie's) shows those, one whose geoms
  all collide (dm_control's, gymnasium-robotics') shows its colliding ones — unless
  ``collision`` says (``True``: every colliding geom, whatever its group; ``False``:
  none);
* ``robot/inertia/whole`` and ``robot/inertia/mini`` — the ellipsoids of the
  translational block of ``Λ_O`` and of ``Ω Λ_m(O) Ωᵀ`` at the tool: centred on the
  tool, axes along the eigenvectors, each semi-axis ``scale · λᵢ`` (its effective mass
  in kg times ``scale`` in m/kg; by default the mini's largest becomes 0.1 m, so that the
  two share a scale and the whole's never pokes out of the mini's along an axis);
* ``theorem1/ratio_K`` and ``theorem1/lower_bound_K`` — scalars;
* ``robot/tool_path`` — the tool's path of a scenario run (``log_run``), over the
  ``time`` timeline (seconds).

Needs ``rerun-sdk`` (``pip install 'opspace[viz]'``).
"""

from __future__ import annotations

import os
import pathlib
import warnings
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from typing import Any, Literal

import numpy as np

from ._cli import report
from ._meshes import MESH_EXTENSIONS, MeshResolver
from ._native import OptionError, MacroMini, Model, mjcf_visual_geoms
from .plot import ellipsoid_axes

__all__ = ["recording", "log_robot", "log_macro_mini", "log_run", "ellipsoid", "is_mjcf"]


def recording(path: str | os.PathLike[str], application_id: str = "opspace") -> Any:
    """A Rerun recording stream saving to ``path`` (an ``.rrd`` file)."""
    import rerun as rr

    rec = rr.RecordingStream(application_id)
    rec.save(str(path))
    return rec


def _quat_xyzw(r: np.ndarray) -> list[float]:
    """The unit quaternion (x, y, z, w) of a rotation matrix."""
    r = np.asarray(r, dtype=float)
    t = np.trace(r)
    if t > 0:
        s = 2.0 * np.sqrt(t + 1.0)
        w, x, y, z = 0.25 * s, (r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s
    else:
        i = int(np.argmax(np.diag(r)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * np.sqrt(1.0 + r[i, i] - r[j, j] - r[k, k])
        q = np.zeros(4)
        q[i] = 0.25 * s
        q[j] = (r[j, i] + r[i, j]) / s
        q[k] = (r[k, i] + r[i, k]) / s
        q[3] = (r[k, j] - r[j, k]) / s
        x, y, z, w = q
    n = np.sqrt(x * x + y * y + z * z + w * w)
    return [x / n, y / n, z / n, w / n]


def _rpy(rpy: Sequence[float]) -> np.ndarray:
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def _urdf_visuals(urdf: str | os.PathLike[str], meshes: MeshResolver) -> dict[str, list[dict[str, Any]]]:
    """The ``<visual>`` geometry of each link of a URDF: ``{link: [{kind, size…, xyz,
    rpy}]}``, its meshes resolved by ``meshes``."""
    try:
        root = ET.parse(str(urdf)).getroot()
    except (ET.ParseError, OSError) as e:
        raise OptionError(f"{urdf}: cannot read its visual geometry ({e})") from None
    out: dict[str, list[dict[str, Any]]] = {}
    for link in root.iter("link"):
        for vis in link.findall("visual"):
            try:
                item = _visual(vis, meshes)
            except ValueError as e:
                raise OptionError(f"{urdf}: link '{link.get('name', '')}': a visual's numbers do not parse ({e})") from None
            if item is not None:
                out.setdefault(link.get("name", ""), []).append(item)
    return out


#: The readers of visual shapes, by the description's file suffix (any other suffix is
#: read as a URDF; a file whose root element is ``<mujoco>`` is read as MJCF, whatever
#: its suffix): each takes the file and a :class:`MeshResolver` and returns
#: ``{frame: [{kind, size…, xyz, rpy}]}`` in the frames' axes.
VISUAL_SOURCES = {".urdf": _urdf_visuals}


#: MuJoCo's viewer's visible geom groups, the geoms drawn by default.
VISIBLE_GROUPS = (0, 1, 2)
#: The extent (m, each way from the centre) an infinite MJCF plane is drawn with.
PLANE_EXTENT = 5.0


def is_mjcf(path: str | os.PathLike[str]) -> bool:
    """Whether the file at ``path`` is MJCF: its root element is ``<mujoco>``."""
    try:
        for _, el in ET.iterparse(str(path), events=("start",)):
            return bool(el.tag == "mujoco")
    except (ET.ParseError, OSError):
        return False
    return False


def _mjcf_visuals(
    mjcf: str | os.PathLike[str],
    meshes: MeshResolver,
    groups: Sequence[int] = VISIBLE_GROUPS,
    collision: bool | None = None,
) -> dict[str, list[dict[str, Any]]]:
    """The geoms of an MJCF file drawn on each body's frame (the module's text says
    which): ``{frame: [{kind, size…, xyz, rot, rgba}]}``, mesh files resolved by
    ``meshes`` (only files inside the model's folder or a ``mesh_paths`` folder)."""
    geoms = mjcf_visual_geoms(mjcf)
    # The frames with visual-only geoms: their colliding geoms are collision shapes.
    looks = {g.frame for g in geoms if g.group in groups and not g.collides}

    def drawn(g: Any) -> bool:
        if not g.collides:
            return g.group in groups
        if collision is None:
            return g.group in groups and g.frame not in looks
        return collision

    out: dict[str, list[dict[str, Any]]] = {}
    for g in filter(drawn, geoms):
        item = _mjcf_item(g, meshes)
        if item is not None:
            out.setdefault(g.frame, []).append(item)
    return out


def _mjcf_item(g: Any, meshes: MeshResolver) -> dict[str, Any] | None:
    """One geom as :func:`log_robot` draws it; ``None`` (with a warning) if skipped."""
    name = f"geom '{g.name}'" if g.name else f"a {g.kind} geom of '{g.frame}'"
    size = [float(x) for x in g.size]
    item: dict[str, Any] = {"kind": g.kind, "xyz": list(g.pos), "rot": np.asarray(g.rot), "rgba": list(g.rgba)}
    if g.kind == "box":
        item["size"] = [2 * x for x in size]
    elif g.kind == "sphere":
        item["radius"] = size[0]
    elif g.kind in ("cylinder", "capsule"):
        item["radius"], item["length"] = size[0], 2 * size[1]
    elif g.kind == "ellipsoid":
        item["half_sizes"] = size
    elif g.kind == "plane":
        item["half_sizes"] = [x if x > 0 else PLANE_EXTENT for x in size[:2]] + [0.0]
    elif g.kind == "mesh":
        if g.file is None:
            warnings.warn(f"{name}: mesh '{g.mesh}' skipped: {g.unavailable}", stacklevel=4)
            return None
        if g.file.lower().endswith(".msh"):
            warnings.warn(f"{name}: mesh '{g.mesh}' skipped: {g.file} is in MuJoCo's .msh format, not embedded", stacklevel=4)
            return None
        path = meshes.resolve_file(g.file)
        if path is None:
            return None
        item["path"], item["scale"] = str(path), list(g.scale)
    else:
        warnings.warn(f"{name}: a {g.kind} geom is not drawn", stacklevel=4)
        return None
    return item


def _visuals(
    description: str | os.PathLike[str],
    mesh_paths: Sequence[str | os.PathLike[str]] = (),
    groups: Sequence[int] = VISIBLE_GROUPS,
    collision: bool | None = None,
) -> dict[str, list[dict[str, Any]]]:
    """The visual geometry of each link of a robot description (a URDF, or an MJCF file
    by its root element, ``groups`` and ``collision`` choosing its geoms): ``{link:
    [{kind, size…, xyz, rpy or rot}]}``. Meshes resolve as :mod:`opspace._meshes` says:
    against ``mesh_paths``, ``ROS_PACKAGE_PATH`` and the description's folder tree, only
    to mesh files inside the folder each was found through."""
    meshes = MeshResolver(pathlib.Path(description).parent, mesh_paths)
    if is_mjcf(description):
        return _mjcf_visuals(description, meshes, groups, collision)
    reader = VISUAL_SOURCES.get(pathlib.Path(description).suffix.lower(), _urdf_visuals)
    return reader(description, meshes)


def _visual(vis: Any, meshes: MeshResolver) -> dict[str, Any] | None:
    """One ``<visual>``: its kind, size or mesh path, and origin; ``None`` if skipped."""
    o = vis.find("origin")
    xyz = [float(v) for v in (o.get("xyz", "0 0 0") if o is not None else "0 0 0").split()]
    rpy = [float(v) for v in (o.get("rpy", "0 0 0") if o is not None else "0 0 0").split()]
    if len(xyz) != 3 or len(rpy) != 3:
        raise ValueError("an origin needs three numbers in xyz and in rpy")
    g = vis.find("geometry")
    if g is None or len(g) == 0:
        return None
    shape = g[0]
    item: dict[str, Any] = {"kind": shape.tag, "xyz": xyz, "rpy": rpy}
    if shape.tag == "box":
        item["size"] = [float(v) for v in shape.get("size", "0 0 0").split()]
        if len(item["size"]) != 3:
            raise ValueError("a box needs three sizes")
    elif shape.tag == "cylinder":
        item["radius"], item["length"] = float(shape.get("radius", 0)), float(shape.get("length", 0))
    elif shape.tag == "sphere":
        item["radius"] = float(shape.get("radius", 0))
    elif shape.tag == "mesh":
        path = meshes.resolve(shape.get("filename", ""))
        if path is None:
            return None
        item["path"] = str(path)
    else:
        return None
    return item


def log_robot(
    rec: Any,
    model: Model,
    q: Any,
    *,
    urdf: str | os.PathLike[str] | None = None,
    mjcf: str | os.PathLike[str] | None = None,
    prefix: str = "robot",
    mesh_paths: Sequence[str | os.PathLike[str]] = (),
    groups: Sequence[int] = VISIBLE_GROUPS,
    collision: bool | None = None,
) -> int:
    """Logs every frame's pose at ``q`` and, with ``urdf`` (or ``mjcf``: the file the
    model was loaded from), its visual shapes (meshes resolved against ``mesh_paths``,
    ``ROS_PACKAGE_PATH`` and the description's folder tree; an MJCF file's geoms of
    ``groups``, colliding ones as ``collision`` says: the module's text). Either file is
    read as what its root element says. Returns the number of shapes logged."""
    import rerun as rr

    if urdf is not None and mjcf is not None:
        raise OptionError("log_robot takes urdf or mjcf, not both")
    for frame in model.frame_names:
        pose = model.frame_pose(q, frame)
        path = f"{prefix}/frames/{rr.escape_entity_path_part(frame)}"
        rec.log(path, rr.Transform3D(translation=pose[:3, 3], mat3x3=pose[:3, :3]))
    description = urdf if urdf is not None else mjcf
    if description is None:
        return 0
    logged = 0
    for link, items in _visuals(description, mesh_paths, groups, collision).items():
        if link not in model.frame_names:
            continue
        for i, it in enumerate(items):
            path = f"{prefix}/frames/{rr.escape_entity_path_part(link)}/visual_{i}"
            rot = np.asarray(it["rot"]) if "rot" in it else _rpy(it["rpy"])
            rec.log(path, rr.Transform3D(translation=it["xyz"], mat3x3=rot), static=True)
            logged += _log_shape(rec, f"{path}/shape", it)
    return logged


def _log_shape(rec: Any, path: str, it: dict[str, Any]) -> int:
    """Logs one visual shape at ``path`` (in its own frame); 1 if logged, else 0. A shape
    with a colour (MJCF's) is drawn in it, solid; one without (URDF's) as Rerun draws it."""
    import rerun as rr

    colors = [[round(255 * min(max(c, 0.0), 1.0)) for c in it["rgba"]]] if "rgba" in it else None
    fill: Literal["solid"] | None = "solid" if colors else None
    kind = it["kind"]
    if kind == "box":
        rec.log(path, rr.Boxes3D(half_sizes=[np.asarray(it["size"]) / 2], colors=colors, fill_mode=fill), static=True)
    elif kind == "cylinder":
        rec.log(path, rr.Cylinders3D(lengths=[it["length"]], radii=[it["radius"]], colors=colors, fill_mode=fill), static=True)
    elif kind == "capsule":
        # Rerun's capsule runs from its origin along +z; MuJoCo's is centred.
        half = it["length"] / 2
        caps = rr.Capsules3D(lengths=[it["length"]], radii=[it["radius"]], translations=[[0, 0, -half]], colors=colors, fill_mode=fill)
        rec.log(path, caps, static=True)
    elif kind == "sphere":
        rec.log(path, rr.Ellipsoids3D(half_sizes=[[it["radius"]] * 3], colors=colors, fill_mode=fill), static=True)
    elif kind == "ellipsoid":
        rec.log(path, rr.Ellipsoids3D(half_sizes=[it["half_sizes"]], colors=colors, fill_mode=fill), static=True)
    elif kind == "plane":
        rec.log(path, rr.Boxes3D(half_sizes=[it["half_sizes"]], colors=colors), static=True)
    elif kind == "mesh":
        if "scale" in it:
            rec.log(path, rr.Transform3D(mat3x3=np.diag(it["scale"])), static=True)
        rec.log(path, rr.Asset3D(path=it["path"], albedo_factor=colors[0] if colors else None), static=True)
    else:
        return 0
    return 1


def ellipsoid(block: Any, scale: float) -> tuple[np.ndarray, list[float]]:
    """Semi-axes (``scale · λᵢ``, largest first) and the (x, y, z, w) rotation of the
    eigenvectors of a symmetric 3×3 inertia block: the convention of
    :func:`opspace.plot.ellipsoid_axes`, whose numbers these are."""
    half, axes = ellipsoid_axes(block, scale)
    return half, _quat_xyzw(axes)


def log_macro_mini(
    rec: Any,
    model: Model,
    q: Any,
    frame: str,
    split: str,
    *,
    scale: float | None = None,
    prefix: str = "robot",
) -> dict[str, Any]:
    """Logs the inertia ellipsoids of the whole and of the mini at ``frame`` (pose task)
    and Theorem 1's ratios and bounds; returns ``{"scale", "whole", "mini", "ratios",
    "lower_bounds"}`` as logged."""
    import rerun as rr

    if scale is not None and not (np.isfinite(scale) and scale > 0):
        raise OptionError(f"scale must be finite and positive, got {scale}")
    r = MacroMini(model, frame=frame, split=split).analyze(q)
    lo, lm = np.asarray(r.lambda_o)[:3, :3], np.asarray(r.lambda_m_world)[:3, :3]
    if scale is None:
        scale = 0.1 / float(np.linalg.eigvalsh(lm).max())
    centre = model.frame_pose(q, frame)[:3, 3]
    logged: dict[str, Any] = {"scale": scale}
    for name, block, colour in (("whole", lo, [230, 120, 30, 160]), ("mini", lm, [40, 120, 230, 90])):
        half, quat = ellipsoid(block, scale)
        rec.log(
            f"{prefix}/inertia/{name}",
            rr.Ellipsoids3D(half_sizes=[half], centers=[centre], quaternions=[quat], colors=[colour]),
        )
        logged[name] = {"half_sizes": half, "quaternion": quat, "center": centre}
    for k, (ratio, bound) in enumerate(zip(r.ratios, r.lower_bounds)):
        rec.log(f"theorem1/ratio_{k + 1}", rr.Scalars(float(ratio)))
        rec.log(f"theorem1/lower_bound_{k + 1}", rr.Scalars(float(bound)))
    logged["ratios"], logged["lower_bounds"] = np.asarray(r.ratios), np.asarray(r.lower_bounds)
    return logged


def log_run(
    rec: Any,
    model: Model,
    run: Any,
    *,
    frame: str | None = None,
    split: str | None = None,
    every: int = 10,
    prefix: str = "robot",
) -> int:
    """Logs a scenario run (``opspace.scenario_*(...)["runs"][label]``: arrays ``t``, ``q``,
    ``ee_position``) over the ``time`` timeline: the frames every ``every`` steps, the
    tool's path so far, and — with ``frame`` and ``split`` — the ellipsoids and ratios at
    those steps. Returns the number of steps logged."""
    import rerun as rr

    t, qs, ee = np.asarray(run["t"]), np.asarray(run["q"]), np.asarray(run["ee_position"])
    if not (len(t) == len(qs) == len(ee)) or every < 1:
        raise OptionError("a run needs t, q and ee_position of the same length, and every ≥ 1")
    steps = 0
    for i in range(0, len(t), every):
        rec.set_time("time", duration=float(t[i]))
        log_robot(rec, model, qs[i], prefix=prefix)
        rec.log(f"{prefix}/tool_path", rr.LineStrips3D([ee[: i + 1]]))
        if frame is not None and split is not None:
            log_macro_mini(rec, model, qs[i], frame, split, prefix=prefix)
        steps += 1
    return steps


def read_run(csv: str | os.PathLike[str], nq: int) -> dict[str, np.ndarray]:
    """A scenario run from the CSV the command line writes (``t``, ``q0…``, ``qd0…``,
    ``tau0…``, ``x, y, z``, …): ``{"t", "q", "ee_position"}`` as ``log_run`` takes."""
    if not (isinstance(nq, int) and nq >= 0):
        raise OptionError(f"nq must be a non-negative integer, got {nq!r}")
    try:
        with open(csv) as f:
            head = f.readline().strip().split(",")
        data = np.loadtxt(csv, delimiter=",", skiprows=1, ndmin=2)
    except (OSError, ValueError, UnicodeDecodeError) as e:
        raise OptionError(f"{csv}: not a run (cannot read it as the CSV of a run: {e})") from None
    col = {n: i for i, n in enumerate(head)}
    missing = [n for n in ["t", "x", "y", "z"] + [f"q{k}" for k in range(nq)] if n not in col]
    if missing:
        raise OptionError(f"{csv}: not a run of this robot (no column {missing[0]})")
    if f"q{nq}" in col:
        width = sum(1 for n in head if n[:1] == "q" and n[1:].isdigit())
        raise OptionError(f"{csv}: not a run of this robot (q has {width} columns, the robot's nq is {nq})")
    if data.shape[1] != len(head):
        raise OptionError(f"{csv}: {data.shape[1]} values per row under a header of {len(head)} columns")
    return {
        "t": data[:, col["t"]],
        "q": data[:, [col[f"q{k}"] for k in range(nq)]],
        "ee_position": data[:, [col["x"], col["y"], col["z"]]],
    }


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m opspace.viz ROBOT --out FILE.rrd [--frame F --split J] [--runs DIR]``
    (``ROBOT`` a URDF or an MJCF file, by its root element):
    the robot at mid-range with its ellipsoids, and every run of ``DIR/*.csv`` (what
    ``opspace simulate``/``demo`` write) under ``runs/LABEL`` — what ``--rerun FILE.rrd``
    of those commands runs."""
    import argparse
    import sys

    from ._native import Error

    ap = argparse.ArgumentParser(prog="python -m opspace.viz")
    ap.add_argument("robot", help="the robot's URDF or MJCF file")
    ap.add_argument("--out", required=True)
    ap.add_argument("--frame")
    ap.add_argument("--split")
    ap.add_argument("--runs")
    ap.add_argument("--every", type=int, default=20)
    args = ap.parse_args(argv)
    try:
        mjcf = is_mjcf(args.robot)
        model = Model.from_mjcf(args.robot) if mjcf else Model.from_urdf(args.robot)
        rec = recording(args.out)
        q = model.mid_range()
        log_robot(rec, model, q, **{"mjcf" if mjcf else "urdf": args.robot})
        if args.frame and args.split:
            log_macro_mini(rec, model, q, args.frame, args.split)
        runs = sorted(pathlib.Path(args.runs).glob("*.csv")) if args.runs else []
        for csv in runs:
            run = read_run(csv, model.nq)
            if len(run["t"]) == 0:
                continue
            log_run(rec, model, run, frame=args.frame, split=args.split, every=args.every, prefix=f"runs/{csv.stem}")
        rec.flush()
        rec.disconnect()
    except (Error, ValueError, OSError) as e:
        print(f"opspace: error: {e}", file=sys.stderr)
        return 1
    return report([f"recording with {len(runs)} run(s) written to {args.out} (open it with: rerun {args.out})"])


if __name__ == "__main__":
    import sys

    sys.exit(main())
