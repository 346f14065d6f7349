#!/usr/bin/env python3
"""Benchmark opspace against Pinocchio on the same machine, in the same run.

Builds `tools/pinocchio_bench/bench.cpp` against the Pinocchio of the virtual
environment (the `pin` wheel's headers and its precompiled `libpinocchio_default`, plus
`cmeel-eigen` for the Eigen headers), runs it on the Panda (fingers locked), the UR5 and
Talos, runs `cargo bench --bench dynamics`, and prints a Markdown table of medians.

    .venv/bin/pip install pin cmeel-eigen
    .venv/bin/python tools/bench_compare.py [--skip-rust] [--out bench.md]
"""
from __future__ import annotations

import argparse
import json
import os
import pathlib
import subprocess
import sys

import pinocchio as pin

ROOT = pathlib.Path(__file__).resolve().parent.parent
BUILD = ROOT / "target" / "pinbench"
ROBOTS = {
    "panda": ("panda_hand", ["panda_finger_joint1", "panda_finger_joint2"]),
    "ur5": ("tool0", []),
    "spatial_9dof": ("tool", []),
    "talos": ("gripper_left_base_link", []),
}
DYNAMICS = ["panda", "ur5", "talos"]
CONTROL = ["panda", "spatial_9dof", "talos"]
ALGOS = ["fk", "jacobian", "crba", "rnea", "aba"]
DOF = {"panda": 7, "ur5": 6, "spatial_9dof": 9, "talos": 44}


def prefix() -> pathlib.Path:
    for p in map(pathlib.Path, sys.path):
        cand = p / "cmeel.prefix"
        if (cand / "include" / "pinocchio").is_dir():
            return cand
    raise SystemExit("Pinocchio headers not found: pip install pin")


def build_pinocchio_bench(src: pathlib.Path, exe: pathlib.Path) -> None:
    if exe.exists() and exe.stat().st_mtime > src.stat().st_mtime:
        return
    p = prefix()
    if not (p / "include" / "eigen3").is_dir():
        raise SystemExit("Eigen headers not found: pip install cmeel-eigen")
    cmd = [
        "g++", "-O3", "-DNDEBUG", "-std=c++17",
        "-DBOOST_MPL_LIMIT_LIST_SIZE=30", "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30",
        "-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", "-DBOOST_FUSION_INVOKE_MAX_ARITY=12",
        "-DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION",
        f"-I{p / 'include'}", f"-I{p / 'include' / 'eigen3'}",
        str(src), "-o", str(exe), f"-L{p / 'lib'}", "-lpinocchio_default",
        "-lboost_serialization", f"-Wl,-rpath,{p / 'lib'}",
    ]
    print("building the Pinocchio benchmark (about two minutes)...", file=sys.stderr)
    subprocess.run(cmd, check=True)


def pinocchio_model(name: str) -> pathlib.Path:
    frame, locked = ROBOTS[name]
    model = pin.buildModelFromUrdf(str(ROOT / "robots" / f"{name}.urdf"))
    if locked:
        model = pin.buildReducedModel(model, [model.getJointId(j) for j in locked], pin.neutral(model))
    out = BUILD / f"{name}.bin"
    model.saveToBinary(str(out))
    return out


def run_pinocchio(exe: pathlib.Path, name: str, extra: list[str] | None = None) -> dict[str, float]:
    frame, _ = ROBOTS[name]
    res = subprocess.run([str(exe), str(pinocchio_model(name)), frame, *(extra or [])],
                         check=True, capture_output=True, text=True)
    return {d["algorithm"]: d["median_ns"] for d in map(json.loads, res.stdout.split("\n")[:-1])}


def criterion_median(group: str, bench: str) -> float:
    est = ROOT / "target" / "criterion" / group / bench / "new" / "estimates.json"
    return json.loads(est.read_text())["median"]["point_estimate"]


def fmt(ns: float) -> str:
    return f"{ns / 1000:.2f} µs" if ns >= 1000 else f"{ns:.0f} ns"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--skip-rust", action="store_true", help="reuse the last criterion results")
    ap.add_argument("--out", help="also write the table to this file")
    args = ap.parse_args()
    BUILD.mkdir(parents=True, exist_ok=True)
    exe = BUILD / "bench"
    build_pinocchio_bench(ROOT / "tools" / "pinocchio_bench" / "bench.cpp", exe)
    if not args.skip_rust:
        for bench in ["dynamics", "control"]:
            subprocess.run(["cargo", "bench", "--bench", bench], cwd=ROOT, check=True,
                           stdout=subprocess.DEVNULL)
    pin_res = {name: run_pinocchio(exe, name) for name in ROBOTS}
    lines = [
        f"| robot (DoF) | algorithm | opspace | Pinocchio {pin.__version__} | speed-up |",
        "|---|---|---:|---:|---:|",
    ]
    for name in DYNAMICS:
        for algo in ALGOS:
            ours = criterion_median(name, algo)
            theirs = pin_res[name][algo]
            lines.append(f"| {name} ({DOF[name]}) | {algo} | {fmt(ours)} | {fmt(theirs)} | {theirs / ours:.2f}× |")
    lines += [
        "",
        f"| robot (DoF) | operational-space work | opspace | Pinocchio {pin.__version__} building blocks | speed-up |",
        "|---|---|---:|---:|---:|",
    ]
    for name in CONTROL:
        ours = criterion_median(name, "opspace_set")
        theirs = pin_res[name]["opspace_set"]
        lines.append(f"| {name} ({DOF[name]}) | A, J, Λ, J̄, Nᵀ, b (+ g, J̇q̇, μ, p for opspace) | {fmt(ours)} | {fmt(theirs)} | {theirs / ours:.2f}× |")
        lines.append(f"| {name} ({DOF[name]}) | one control step (all of it + F*, Γ, null-space objectives) | {fmt(criterion_median(name, 'control_step'))} | — | |")
        if name == "spatial_9dof":
            lines.append(f"| {name} ({DOF[name]}) | macro/mini analysis (Eq. 1, 3, 5, Theorem 1) | {fmt(criterion_median(name, 'macro_mini_analysis'))} | — | |")
    table = "\n".join(lines)
    print(table)
    if args.out:
        pathlib.Path(args.out).write_text(table + "\n")


if __name__ == "__main__":
    main()
