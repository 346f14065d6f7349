#!/usr/bin/env python3
"""Per-call and batch timings of the Python API beside Pinocchio called from Python,
on the Panda (fingers locked), same process, same random configurations.

    .venv/bin/python tools/bench_python.py [--out bench_python.md]
"""
from __future__ import annotations

import argparse
import pathlib
import timeit

import numpy as np
import pinocchio as pin

import opspace

ROOT = pathlib.Path(__file__).resolve().parent.parent
URDF = str(ROOT / "robots" / "panda.urdf")
LOCK = ["panda_finger_joint1", "panda_finger_joint2"]
FRAME = "panda_hand"


def per_call(fn, qs, repeat=7) -> float:
    """Median over `repeat` runs of the mean time per call over all `qs` (seconds)."""
    times = timeit.repeat(lambda: [fn(q) for q in qs], number=1, repeat=repeat)
    return float(np.median(times)) / len(qs)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--out")
    args = ap.parse_args()
    m = opspace.Model.from_urdf(URDF, locked_joints=LOCK)
    pm = pin.buildModelFromUrdf(URDF)
    pm = pin.buildReducedModel(pm, [pm.getJointId(j) for j in LOCK], pin.neutral(pm))
    pd = pm.createData()
    fid = pm.getFrameId(FRAME)
    rng = np.random.default_rng(1)
    lo, hi = m.lower_limits, m.upper_limits
    qs = rng.uniform(lo, hi, size=(2000, m.dof))
    vs = rng.normal(size=qs.shape)

    def pin_set(q, v):
        A = pin.crba(pm, pd, q)
        A = np.triu(A) + np.triu(A, 1).T
        J = pin.computeFrameJacobian(pm, pd, q, fid, pin.LOCAL_WORLD_ALIGNED)
        Ainv_Jt = np.linalg.solve(A, J.T)
        L = np.linalg.inv(J @ Ainv_Jt)
        Jbar = Ainv_Jt @ L
        NT = np.eye(len(q)) - J.T @ Jbar.T
        b = pin.nonLinearEffects(pm, pd, q, v)
        return A, J, L, Jbar, NT, b

    rows = []
    pairs = list(zip(qs, vs))
    for label, ours, theirs in [
        ("mass_matrix", lambda q: m.mass_matrix(q), lambda q: pin.crba(pm, pd, q)),
        ("jacobian", lambda q: m.jacobian(q, FRAME), lambda q: pin.computeFrameJacobian(pm, pd, q, fid, pin.LOCAL_WORLD_ALIGNED)),
        ("operational-space set (A, J, Λ, J̄, Nᵀ, b, …)", lambda p: m.operational_space(p[0], p[1], FRAME), lambda p: pin_set(p[0], p[1])),
    ]:
        data = pairs if "set" in label else list(qs)
        t_ours, t_pin = per_call(ours, data), per_call(theirs, data)
        rows.append((label, t_ours, t_pin))
    big_q = rng.uniform(lo, hi, size=(10000, m.dof))
    big_v = rng.normal(size=big_q.shape)
    t_batch_a = min(timeit.repeat(lambda: m.mass_matrix_batch(big_q), number=1, repeat=5))
    t_loop_a = min(timeit.repeat(lambda: [pin.crba(pm, pd, q) for q in big_q], number=1, repeat=3))
    t_batch_s = min(timeit.repeat(lambda: m.operational_space_batch(big_q, big_v, FRAME), number=1, repeat=5))
    t_loop_s = min(timeit.repeat(lambda: [pin_set(q, v) for q, v in zip(big_q, big_v)], number=1, repeat=3))
    lines = ["| Panda, from Python | opspace | pin | speed-up |", "|---|---:|---:|---:|"]
    for label, a, b in rows:
        lines.append(f"| {label}, per call | {a * 1e6:.2f} µs | {b * 1e6:.2f} µs | {b / a:.1f}× |")
    lines.append(f"| mass_matrix, batch of 10,000 (vs a loop of pin.crba) | {t_batch_a * 1e3:.2f} ms | {t_loop_a * 1e3:.2f} ms | {t_loop_a / t_batch_a:.1f}× |")
    lines.append(f"| operational-space set, batch of 10,000 (vs a loop) | {t_batch_s * 1e3:.2f} ms | {t_loop_s * 1e3:.1f} ms | {t_loop_s / t_batch_s:.1f}× |")
    table = "\n".join(lines)
    print(table)
    if args.out:
        pathlib.Path(args.out).write_text(table + "\n")


if __name__ == "__main__":
    main()
