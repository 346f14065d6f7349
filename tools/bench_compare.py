#!/usr/bin/env python3
"""Benchmark opspace against Pinocchio on the same machine, in the same run.

Builds `tools/pinocchio_bench/bench.cpp` header-only against the Pinocchio headers of
the virtual environment (the `pin` wheel, plus `cmeel-eigen` for Eigen) twice: with
`-O3` and with `-O3 -march=native` (the strongest build). Then, for `--rounds` rounds,
interleaves on one pinned core (`taskset -c CORE`): criterion (`cargo bench --bench
dynamics` and `control`), the native build, the default build. Each round gives a
ratio opspace/Pinocchio per algorithm; the table reports the median over the rounds of
the medians and of the ratios (lower is faster), with the date and the CPU.

    .venv/bin/pip install pin cmeel-eigen
    .venv/bin/python tools/bench_compare.py [--rounds 3] [--core 1] [--out bench.md]
"""
from __future__ import annotations

import argparse
import datetime
import json
import os
import pathlib
import platform
import shutil
import statistics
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
    # Floating and planar bases: a free-flyer root (Pinocchio's JointModelFreeFlyer), and
    # the mobile Panda's own planar joint.
    "talos_ff": ("gripper_left_base_link", []),
    "solo12_ff": ("FL_FOOT", []),
    "anymal_ff": ("LF_FOOT", []),
    "go2_ff": ("FL_foot", []),
    "mobile_panda": ("tool", []),
}
# Stacked pose tasks on Talos (the frames of `benches/control.rs`'s STACKS): Λ by
# opspace's automatic route against the fastest of Pinocchio's.
STACKS = {
    "hands": ["gripper_left_base_link", "gripper_right_base_link"],
    "limbs": ["gripper_left_base_link", "gripper_right_base_link", "leg_left_6_link", "leg_right_6_link"],
}
STACK_LABEL = {"hands": "Λ of both hands (m = 12)", "limbs": "Λ of hands and feet (m = 24)"}
DYNAMICS = ["panda", "ur5", "talos", "talos_ff", "solo12_ff", "anymal_ff", "go2_ff", "mobile_panda"]
CONTROL = ["panda", "spatial_9dof", "talos", "talos_ff", "solo12_ff", "anymal_ff", "go2_ff", "mobile_panda"]
ALGOS = ["fk", "jacobian", "crba", "rnea", "aba"]
# The batch kernels (`benches/dynamics.rs`' `*_batch`, one call over all its states),
# per row against the single call of the same round.
BATCHED = ["crba", "rnea", "aba", "jacobian"]
# The control layer's batches (`benches/control.rs`), per row against their single call
# of the same round (Pinocchio has no twin of them): Λ of the end frame's pose task
# (damped), and the macro/mini analysis with the effective masses along one direction.
CONTROL_BATCHED = [(n, "task_inertia_batch", "task_inertia") for n in CONTROL] + [
    ("spatial_9dof", "macro_mini_bounds_masses_batch", "macro_mini_bounds_masses")
]
DOF = {"panda": 7, "ur5": 6, "spatial_9dof": 9, "talos": 44, "talos_ff": 50, "solo12_ff": 18,
       "anymal_ff": 18, "go2_ff": 18, "mobile_panda": 11}


def prefix() -> pathlib.Path:
    for p in map(pathlib.Path, sys.path):
        cand = p / "cmeel.prefix"
        if (cand / "include" / "pinocchio").is_dir():
            return cand
    raise SystemExit("Pinocchio headers not found: pip install pin")


FLAGS = {"native": ["-O3", "-march=native"], "default": ["-O3"]}


def build_pinocchio_bench(src: pathlib.Path, exe: pathlib.Path, flags: list[str]) -> None:
    if exe.exists() and exe.stat().st_mtime > src.stat().st_mtime:
        return
    p = prefix()
    if not (p / "include" / "eigen3").is_dir():
        raise SystemExit("Eigen headers not found: pip install cmeel-eigen")
    cmd = [
        "g++", *flags, "-DNDEBUG", "-std=c++17", "-w",
        "-DBOOST_MPL_LIMIT_LIST_SIZE=30", "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30",
        "-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", "-DBOOST_FUSION_INVOKE_MAX_ARITY=12",
        f"-I{p / 'include'}", f"-I{p / 'include' / 'eigen3'}",
        str(src), "-o", str(exe), f"-L{p / 'lib'}",
        "-lboost_serialization", f"-Wl,-rpath,{p / 'lib'}",
    ]
    print(f"building the Pinocchio benchmark with {' '.join(flags)} (a few minutes)...", file=sys.stderr)
    subprocess.run(cmd, check=True)


def pinned(core: int | None) -> list[str]:
    if core is None or shutil.which("taskset") is None:
        return []
    return ["taskset", "-c", str(core)]


def cpu_name() -> str:
    try:
        for line in pathlib.Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def pinocchio_model(name: str) -> pathlib.Path:
    frame, locked = ROBOTS[name]
    file = ROOT / "robots" / f"{name.removesuffix('_ff')}.urdf"
    if name.endswith("_ff"):
        model = pin.buildModelFromUrdf(str(file), pin.JointModelFreeFlyer())
    else:
        model = pin.buildModelFromUrdf(str(file))
    if locked:
        model = pin.buildReducedModel(model, [model.getJointId(j) for j in locked], pin.neutral(model))
    out = BUILD / f"{name}.bin"
    model.saveToBinary(str(out))
    return out


def run_pinocchio(exe: pathlib.Path, name: str, core: int | None) -> dict[str, float]:
    frame, _ = ROBOTS[name]
    stacks = [f"{k}={','.join(v)}" for k, v in STACKS.items()] if name == "talos" else []
    res = subprocess.run([*pinned(core), str(exe), str(pinocchio_model(name)), frame, *stacks],
                         check=True, capture_output=True, text=True)
    return {d["algorithm"]: d["median_ns"] for d in map(json.loads, res.stdout.split("\n")[:-1])}


def criterion_median(group: str, bench: str) -> float:
    est = ROOT / "target" / "criterion" / group / bench / "new" / "estimates.json"
    return json.loads(est.read_text())["median"]["point_estimate"]


def criterion_per_row(group: str, bench: str) -> float:
    """A batch benchmark's median per row: per call over its throughput's elements."""
    meta = ROOT / "target" / "criterion" / group / bench / "new" / "benchmark.json"
    rows = json.loads(meta.read_text())["throughput"]["Elements"]
    return criterion_median(group, bench) / rows


def fmt(ns: float) -> str:
    return f"{ns / 1000:.2f} µs" if ns >= 1000 else f"{ns:.0f} ns"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rounds", type=int, default=3, help="interleaved rounds (default 3)")
    ap.add_argument("--core", type=int, default=1, help="the core to pin to (default 1)")
    ap.add_argument("--out", help="also write the table to this file")
    args = ap.parse_args()
    BUILD.mkdir(parents=True, exist_ok=True)
    src = ROOT / "tools" / "pinocchio_bench" / "bench.cpp"
    exes = {}
    for label, flags in FLAGS.items():
        exes[label] = BUILD / f"bench_{label}"
        build_pinocchio_bench(src, exes[label], flags)
    subprocess.run(["cargo", "build", "--release", "--benches"], cwd=ROOT, check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    ours: dict[tuple[str, str], list[float]] = {}
    theirs: dict[str, dict[tuple[str, str], list[float]]] = {k: {} for k in FLAGS}
    keys = [(n, a) for n in DYNAMICS for a in ALGOS] + [(n, "opspace_set") for n in CONTROL]
    keys += [("talos", f"lambda_{k}") for k in STACKS]
    for r in range(args.rounds):
        print(f"round {r + 1}/{args.rounds}", file=sys.stderr)
        for bench in ["dynamics", "control"]:
            subprocess.run([*pinned(args.core), "cargo", "bench", "--bench", bench], cwd=ROOT,
                           check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        for key in keys:
            ours.setdefault(key, []).append(criterion_median(*key))
        for name in DYNAMICS:
            for algo in BATCHED:
                key = (name, f"{algo}_batch")
                ours.setdefault(key, []).append(criterion_per_row(name, key[1]))
        for name, batch, single in CONTROL_BATCHED:
            ours.setdefault((name, batch), []).append(criterion_per_row(name, batch))
            ours.setdefault((name, single), []).append(criterion_median(name, single))
        for label, exe in exes.items():
            res = {name: run_pinocchio(exe, name, args.core) for name in ROBOTS}
            for name, algo in keys:
                theirs[label].setdefault((name, algo), []).append(res[name][algo])
            for k in STACKS:
                for route in ["pv", "efpa", "efpa_llt", "dense"]:
                    key = ("talos", f"lambda_{k}_{route}")
                    theirs[label].setdefault(key, []).append(res["talos"][key[1]])
    med = statistics.median

    def ratio(key: tuple[str, str], label: str) -> float:
        return med([o / t for o, t in zip(ours[key], theirs[label][key])])

    head = (
        f"Measured {datetime.date.today().isoformat()} on {cpu_name()}, one core (taskset -c {args.core}), "
        f"{args.rounds} interleaved round{'s' if args.rounds != 1 else ''}; Pinocchio {pin.__version__} header-only. "
        "Ratio = opspace / Pinocchio (lower is faster), the median of the per-round ratios."
    )
    lines = [
        head,
        "",
        "| robot (DoF) | algorithm | opspace | Pinocchio -O3 -march=native | ratio | Pinocchio -O3 | ratio |",
        "|---|---|---:|---:|---:|---:|---:|",
    ]
    for key in keys:
        name, algo = key
        label = "A, J, Λ, J̄, Nᵀ, b (+ g, J̇q̇, μ, p)" if algo == "opspace_set" else algo
        if algo.startswith("lambda_"):
            label = STACK_LABEL[algo.removeprefix("lambda_")]
        lines.append(
            f"| {name} ({DOF[name]}) | {label} | {fmt(med(ours[key]))} | "
            f"{fmt(med(theirs['native'][key]))} | {ratio(key, 'native'):.2f} | "
            f"{fmt(med(theirs['default'][key]))} | {ratio(key, 'default'):.2f} |"
        )
    lines += [
        "",
        "Batches (`crba_batch`, `rnea_batch`, `aba_batch`, `jacobian_batch`: four configurations side by side), "
        "per row: against the single call of the same round, and against Pinocchio's single call.",
        "",
        "| robot (DoF) | algorithm | opspace per row | / single call | / Pinocchio -O3 -march=native |",
        "|---|---|---:|---:|---:|",
    ]
    for name in DYNAMICS:
        for algo in BATCHED:
            key, single = (name, f"{algo}_batch"), (name, algo)
            per_single = med([b / s for b, s in zip(ours[key], ours[single])])
            per_pin = med([b / t for b, t in zip(ours[key], theirs["native"][single])])
            lines.append(
                f"| {name} ({DOF[name]}) | {algo}_batch | {fmt(med(ours[key]))} | "
                f"{per_single:.2f} | {per_pin:.2f} |"
            )
    lines += [
        "",
        "The control layer's batches (four configurations side by side), per row against the single call of "
        "the same round: `task_inertia_batch` (Λ of the end frame's pose task, damped δ = 1e-6) and "
        "`MacroMini::analyze_batch` (Theorem 1, Eq. 3 and 5, the effective masses along one direction).",
        "",
        "| robot (DoF) | batch | opspace per row | single call | / single call |",
        "|---|---|---:|---:|---:|",
    ]
    for name, batch, single in CONTROL_BATCHED:
        per_single = med([b / s for b, s in zip(ours[(name, batch)], ours[(name, single)])])
        lines.append(
            f"| {name} ({DOF[name]}) | {batch} | {fmt(med(ours[(name, batch)]))} | "
            f"{fmt(med(ours[(name, single)]))} | {per_single:.2f} |"
        )
    routes = ["pv", "efpa", "efpa_llt", "dense"]
    for label in FLAGS:
        for k in STACKS:
            per = ", ".join(
                f"{r} {fmt(med(theirs[label][('talos', f'lambda_{k}_{r}')]))}" for r in routes
            )
            lines.append("")
            lines.append(f"Pinocchio ({label}) Λ routes for {k}: {per}.")
    table = "\n".join(lines)
    print(table)
    if args.out:
        pathlib.Path(args.out).write_text(table + "\n")


if __name__ == "__main__":
    main()
