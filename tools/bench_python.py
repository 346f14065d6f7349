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
        # The same with every array read (the result makes its arrays on access).
        ("operational-space set, all ten arrays read", lambda p: m.operational_space(p[0], p[1], FRAME).values(),
         lambda p: pin_set(p[0], p[1])),
    ]:
        data = pairs if "set" in label else list(qs)
        t_ours, t_pin = per_call(ours, data), per_call(theirs, data)
        rows.append((label, t_ours, t_pin))
    big_q = rng.uniform(lo, hi, size=(10000, m.dof))
    big_v = rng.normal(size=big_q.shape)
    big_a = rng.normal(size=big_q.shape)

    def pin_lambda(q):
        A = pin.crba(pm, pd, q)
        A = np.triu(A) + np.triu(A, 1).T
        J = pin.computeFrameJacobian(pm, pd, q, fid, pin.LOCAL_WORLD_ALIGNED)
        return np.linalg.inv(J @ np.linalg.solve(A, J.T))

    def pin_pose(q):
        pin.framesForwardKinematics(pm, pd, q)
        return pd.oMf[fid].homogeneous

    rows3 = [q for q in big_q]
    batches = [
        ("mass_matrix", lambda: m.mass_matrix_batch(big_q), lambda: [m.mass_matrix(q) for q in rows3],
         lambda: [pin.crba(pm, pd, q) for q in rows3]),
        ("jacobian", lambda: m.jacobian_batch(big_q, FRAME), lambda: [m.jacobian(q, FRAME) for q in rows3],
         lambda: [pin.computeFrameJacobian(pm, pd, q, fid, pin.LOCAL_WORLD_ALIGNED) for q in rows3]),
        ("frame_pose", lambda: m.frame_pose_batch(big_q, FRAME), lambda: [m.frame_pose(q, FRAME) for q in rows3],
         lambda: [pin_pose(q) for q in rows3]),
        ("gravity", lambda: m.gravity_forces_batch(big_q), lambda: [m.gravity_forces(q) for q in rows3],
         lambda: [pin.computeGeneralizedGravity(pm, pd, q) for q in rows3]),
        ("rnea", lambda: m.rnea_batch(big_q, big_v, big_a), lambda: [m.rnea(q, v, a) for q, v, a in zip(big_q, big_v, big_a)],
         lambda: [pin.rnea(pm, pd, q, v, a) for q, v, a in zip(big_q, big_v, big_a)]),
        ("aba", lambda: m.aba_batch(big_q, big_v, big_a), lambda: [m.aba(q, v, a) for q, v, a in zip(big_q, big_v, big_a)],
         lambda: [pin.aba(pm, pd, q, v, a) for q, v, a in zip(big_q, big_v, big_a)]),
        ("task_inertia (Λ)", lambda: m.task_inertia_batch(big_q, FRAME), lambda: [m.task_inertia(q, FRAME) for q in rows3],
         lambda: [pin_lambda(q) for q in rows3]),
        ("operational-space set", lambda: m.operational_space_batch(big_q, big_v, FRAME),
         lambda: [m.operational_space(q, v, FRAME) for q, v in zip(big_q, big_v)],
         lambda: [pin_set(q, v) for q, v in zip(big_q, big_v)]),
    ]
    lines = ["| Panda, from Python | opspace | pin | speed-up |", "|---|---:|---:|---:|"]
    for label, a, b in rows:
        lines.append(f"| {label}, per call | {a * 1e6:.2f} µs | {b * 1e6:.2f} µs | {b / a:.1f}× |")
    lines += [
        "",
        "| batch of 10,000, Panda | opspace `*_batch` | opspace loop of single calls | pin loop | batch vs pin loop |",
        "|---|---:|---:|---:|---:|",
    ]
    for label, batch, loop, pin_loop in batches:
        t_b = min(timeit.repeat(batch, number=1, repeat=5))
        t_l = min(timeit.repeat(loop, number=1, repeat=3))
        t_p = min(timeit.repeat(pin_loop, number=1, repeat=3))
        lines.append(f"| {label} | {t_b * 1e3:.2f} ms | {t_l * 1e3:.2f} ms | {t_p * 1e3:.2f} ms | {t_p / t_b:.1f}× |")
    table = "\n".join(lines)
    print(table)
    if args.out:
        pathlib.Path(args.out).write_text(table + "\n")


if __name__ == "__main__":
    main()
