#!/usr/bin/env python3
"""The robot MJCF files of the test-only model packages (robosuite, gymnasium-robotics,
dm_control; tools/requirements-mjcf.txt), each compiled with MuJoCo and loaded with
opspace, compared where both load (tools/mjcf_compare.py), tabulated:

    python tools/mjcf_models.py              # a plain table on stdout
    python tools/mjcf_models.py --markdown   # the README's Markdown table
    python tools/mjcf_models.py --features   # which files use which MJCF features

The packages are located with `importlib.util.find_spec`, never imported: installed
with `--no-deps`, most of them could not be.
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib.util
import pathlib
import re
import sys
import xml.etree.ElementTree as ET
from typing import Any, Iterator

# The files, per package: glob patterns under the package's directory.
PATTERNS: dict[str, list[str]] = {
    "robosuite": [
        "models/assets/robots/*/robot.xml",
        "models/assets/grippers/*.xml",
        "models/assets/bases/*.xml",
    ],
    "gymnasium_robotics": [
        "envs/assets/fetch/*.xml",
        "envs/assets/hand/*.xml",
        "envs/assets/adroit_hand/*.xml",
        "envs/assets/kitchen_franka/franka_assets/*.xml",
        "envs/assets/point/*.xml",
        "envs/mujoco/assets/*.xml",
        "envs/multiagent_mujoco/assets/*.xml",
    ],
    "dm_control": [
        "suite/*.xml",
        "third_party/*/*.xml",
        "locomotion/walkers/assets/*.xml",
        "locomotion/walkers/assets/*/*.xml",
        "locomotion/walkers/assets/build_fruitfly/assets/*.xml",
        "locomotion/soccer/assets/boxhead/boxhead.xml",
    ],
}


@dataclasses.dataclass(frozen=True)
class ModelFile:
    """One MJCF file: its package, its path in the package, its path on disk."""

    package: str
    relative: str
    path: pathlib.Path

    @property
    def label(self) -> str:
        return f"{self.package}/{self.relative}"


def package_dir(name: str) -> pathlib.Path | None:
    """The installed package's directory, or None where it is not installed."""
    spec = importlib.util.find_spec(name)
    if spec is None or not spec.submodule_search_locations:
        return None
    return pathlib.Path(list(spec.submodule_search_locations)[0])


def model_files() -> list[ModelFile]:
    """Every file matched by `PATTERNS` in the installed packages, sorted, each once."""
    out: dict[pathlib.Path, ModelFile] = {}
    for package, patterns in PATTERNS.items():
        root = package_dir(package)
        if root is None:
            continue
        for pattern in patterns:
            for p in sorted(root.glob(pattern)):
                out.setdefault(p, ModelFile(package, p.relative_to(root).as_posix(), p))
    return sorted(out.values(), key=lambda f: f.label)


# ---------------------------------------------------------------------------------------
# The features a loader must handle, found in the XML (the file and its includes).


def elements(path: pathlib.Path, seen: set[pathlib.Path] | None = None) -> Iterator[ET.Element]:
    """Every element of the file and of the files it `<include>`s, recursively (includes
    resolved against the including file's directory, as MuJoCo does for the top file)."""
    seen = set() if seen is None else seen
    if path in seen or not path.exists():
        return
    seen.add(path)
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError:
        return
    for e in root.iter():
        yield e
        if e.tag == "include" and "file" in e.attrib:
            yield from elements(path.parent / e.attrib["file"], seen)


def features(path: pathlib.Path) -> set[str]:
    """The MJCF features of `path` that change the kinematics or the mass properties."""
    found: set[str] = set()
    joints_per_body: dict[int, int] = {}
    for e in elements(path):
        t, a = e.tag, e.attrib
        if t == "include":
            found.add("include")
        if t == "frame":
            found.add("frame element")
        if t == "body" and "childclass" in a:
            found.add("childclass")
        if t in ("default",) and "class" in a:
            found.add("default classes")
        if t == "body":
            n = sum(1 for c in e if c.tag == "joint")
            if n > 1:
                found.add("several joints in one body")
            if any(c.tag == "freejoint" for c in e) or any(
                c.tag == "joint" and c.attrib.get("type") == "free" for c in e
            ):
                found.add("free joint")
            joints_per_body[id(e)] = n
            for k in ("axisangle", "xyaxes", "zaxis", "euler"):
                if k in a:
                    found.add(f"body orientation as {k}")
        if t == "freejoint":
            found.add("free joint")
        if t == "joint":
            kind = a.get("type", "hinge")
            if kind == "ball":
                found.add("ball joint")
            if kind == "slide":
                found.add("slide joint")
            if "ref" in a:
                found.add("joint ref")
            if "springref" in a:
                found.add("joint springref")
            if "pos" in a and a["pos"].split() != ["0", "0", "0"]:
                found.add("joint pos (axis off the body origin)")
        if t == "geom":
            if "fromto" in a:
                found.add("geom fromto")
            if a.get("type") == "mesh" or ("mesh" in a and "type" not in a):
                found.add("mesh geom (mesh inertia)")
            if "mesh" in a and a.get("type", "mesh") != "mesh":
                found.add("primitive geom fitted to a mesh")
            if "mass" in a:
                found.add("geom mass")
            if "density" in a:
                found.add("geom density")
            if "shellinertia" in a:
                found.add("geom shellinertia")
            for k in ("axisangle", "xyaxes", "zaxis", "euler"):
                if k in a:
                    found.add(f"geom orientation as {k}")
        if t == "mesh":
            if "scale" in a:
                found.add("mesh scale")
            if "inertia" in a:
                found.add(f"mesh inertia={a['inertia']}")
            if "refpos" in a or "refquat" in a:
                found.add("mesh refpos/refquat")
            if "vertex" in a:
                found.add("mesh given by vertices in the XML")
            f = a.get("file", "")
            if f:
                found.add(f"mesh file .{f.rsplit('.', 1)[-1].lower()}")
        if t == "inertial":
            found.add("explicit inertial")
            if "fullinertia" in a:
                found.add("inertial fullinertia")
        if t == "site":
            found.add("sites")
        if t == "compiler":
            for k in (
                "angle",
                "inertiafromgeom",
                "settotalmass",
                "boundmass",
                "boundinertia",
                "balanceinertia",
                "eulerseq",
                "meshdir",
                "assetdir",
                "coordinate",
                "autolimits",
                "inertiagrouprange",
                "fitaabb",
                "alignfree",
                "discardvisual",
                "fusestatic",
            ):
                if k in a:
                    valued = k in ("angle", "inertiafromgeom", "coordinate", "eulerseq")
                    found.add(f"compiler {k}={a[k]}" if valued else f"compiler {k}")
        if t == "option" and "gravity" in a:
            found.add("option gravity")
        if t == "tendon":
            found.add("tendons")
        if t == "equality":
            found.add("equality constraints")
        if t == "contact" and len(e):
            found.add("contact pairs/excludes")
        if t == "keyframe":
            found.add("keyframes")
        if t == "replicate":
            found.add("replicate")
        if t == "attach":
            found.add("attach")
        if t == "composite" or t == "flexcomp":
            found.add(t)
        if t == "actuator" and len(e):
            found.add("actuators")
        if t == "joint" and "armature" in a:
            found.add("joint armature")
    return found


def print_features(files: list[ModelFile]) -> None:
    by_feature: dict[str, list[str]] = {}
    for f in files:
        for feat in features(f.path):
            by_feature.setdefault(feat, []).append(f.label)
    for feat in sorted(by_feature):
        labels = by_feature[feat]
        print(f"- **{feat}** ({len(labels)}): " + ", ".join(labels))


# ---------------------------------------------------------------------------------------
# Loading and comparing.


def first_line(e: BaseException) -> str:
    lines = [x for x in str(e).splitlines() if x.strip()]
    return (lines[0] if lines else type(e).__name__)[:160]


def mujoco_compile(path: pathlib.Path) -> tuple[Any | None, str]:
    """MuJoCo's compiled model of the file, or None and MuJoCo's message."""
    import mujoco

    try:
        return mujoco.MjModel.from_xml_path(str(path)), ""
    except Exception as e:  # MuJoCo raises ValueError for every model error
        return None, first_line(e)


def opspace_load(path: pathlib.Path) -> tuple[Any | None, str]:
    """opspace's model of the file (`Model.from_mjcf`), or None and opspace's message."""
    import opspace

    try:
        return opspace.Model.from_mjcf(path), ""
    except opspace.Error as e:
        # A package's file that reads files beside its folder (dm_control's dog takes
        # its meshes from ../../../../suite/dog_assets): trusted here, so read anyway.
        if "outside the model's folder" not in str(e):
            return None, first_line(e)
    try:
        return opspace.Model.from_mjcf(path, includes="anywhere"), ""
    except Exception as e:  # opspace raises ValueError (and OSError for files)
        return None, first_line(e)


def pinocchio_load(path: pathlib.Path) -> tuple[Any | None, str]:
    """Pinocchio's model of the file (`buildModelFromMJCF`), or None and its message."""
    import pinocchio as pin

    try:
        return pin.buildModelFromMJCF(str(path)), ""
    except Exception as e:  # Pinocchio raises ValueError or RuntimeError
        return None, first_line(e)


@dataclasses.dataclass
class Row:
    """One file's line of the table."""

    label: str
    bodies: int | None = None
    nq: int | None = None
    nv: int | None = None
    status: str = ""
    pinocchio: str = ""
    #: The worst relative errors against MuJoCo (None: not compared).
    worst: dict[str, float] | None = None
    #: Against Pinocchio: its worst errors, or None with the reason in `pinocchio`.
    pin_worst: dict[str, float] | None = None


def row(f: ModelFile) -> Row:
    """Compiles the file with MuJoCo, loads it with opspace and Pinocchio, compares."""
    import mjcf_compare

    r = Row(f.label)
    mj, why = mujoco_compile(f.path)
    if mj is None:
        r.status = f"refused by MuJoCo: {why}"
        return r
    r.bodies, r.nq, r.nv = mj.nbody, mj.nq, mj.nv
    ours, why = opspace_load(f.path)
    if ours is None:
        r.status = f"refused by opspace: {why}"
    else:
        try:
            worst = mjcf_compare.compare_mujoco(ours, mj)
            r.worst = worst
            r.status = "matches to " + ", ".join(f"{k} {v:.0e}" for k, v in worst.items())
        except ValueError as e:
            r.status = f"different coordinates: {first_line(e)}"
    pm, why = pinocchio_load(f.path)
    if pm is None:
        r.pinocchio = f"refuses: {why}"
    elif ours is not None:
        try:
            worst = mjcf_compare.compare_pinocchio(ours, pm)
            r.pin_worst = worst
            r.pinocchio = ", ".join(f"{k} {v:.0e}" for k, v in worst.items())
        except ValueError as e:
            r.pinocchio = f"other joints: {first_line(e)}"
    else:
        try:
            worst = mjcf_compare.compare_mujoco(mjcf_compare.PinocchioModel(pm), mj)
            r.pinocchio = "vs MuJoCo " + ", ".join(f"{k} {v:.0e}" for k, v in worst.items())
        except ValueError as e:
            r.pinocchio = f"other joints: {first_line(e)}"
    return r


def print_table(rows: list[Row], markdown: bool) -> None:
    def cell(x: object) -> str:
        return "" if x is None else str(x).replace("|", "\\|")

    if markdown:
        def short(text: str, n: int = 70) -> str:
            # Paths into the installed packages, shown from the package.
            text = re.sub(r"/\S*/site-packages/", "", text)
            return text if len(text) <= n else text[: n - 1] + "…"

        compared = [r for r in rows if r.worst is not None]
        ok = [r for r in compared if max(r.worst.values(), default=0.0) <= 1e-9]  # type: ignore[union-attr]
        print(
            f"{len(rows)} files; MuJoCo compiles {sum(r.bodies is not None for r in rows)}; "
            f"opspace loads {len(compared)} of those and matches MuJoCo to 1e-9 on {len(ok)} "
            "(the worst relative error over A, the bias forces, every site's Jacobian and pose "
            "and every body's pose, 4 random states)."
        )
        print()
        print("| file | bodies | nq | nv | opspace against MuJoCo | Pinocchio 4.1 against opspace |")
        print("| --- | ---: | ---: | ---: | --- | --- |")
        for r in rows:
            sizes = f"{cell(r.bodies)} | {cell(r.nq)} | {cell(r.nv)}"
            if r.worst is not None:
                status = f"matches, ≤ {max(r.worst.values(), default=0.0):.0e}"
            else:
                status = short(r.status)
            if r.pin_worst is not None:
                w = max(r.pin_worst.values(), default=0.0)
                pin = f"agrees, ≤ {w:.0e}" if w <= 1e-9 else f"differs ({max(r.pin_worst, key=r.pin_worst.get)} {w:.0e})"  # type: ignore[arg-type]
            elif r.pinocchio.startswith("other joints"):
                pin = "other joints (merges a body's joints)"
            else:
                pin = short(r.pinocchio, 50)
            print(f"| `{r.label}` | {sizes} | {cell(status)} | {cell(pin)} |")
    else:
        for r in rows:
            print(f"{r.label}\t{cell(r.bodies)}\t{cell(r.nq)}\t{cell(r.nv)}\t{r.status}\t{r.pinocchio}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--markdown", action="store_true", help="print the Markdown table")
    parser.add_argument("--features", action="store_true", help="list the MJCF features per file")
    args = parser.parse_args(argv)
    files = model_files()
    if args.features:
        print_features(files)
        return 0
    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
    print_table([row(f) for f in files], args.markdown)
    return 0


if __name__ == "__main__":
    sys.exit(main())
