#!/usr/bin/env python3
"""The controller's QP solver (`opspace.solve_qp`, Goldfarb–Idnani in Rust) against
quadprog (Goldfarb–Idnani in Fortran, the implementation TSID's eiquadprog descends
from) and Clarabel (interior point, Rust, through its Python package), all called from
Python on the same problems, one core, interleaved rounds.

The problems have the controller's sizes: n = 7 (the Panda) and 9 (the nine-DoF
system) variables, 4n box-and-effort rows of which a few bind, as a step within the
limits produces. Both timings include the Python call and the NumPy conversions, so the
ratio compares solver plus binding; the Rust step itself is measured by criterion
(`benches/control.rs`, `control_step_limits_*`).

    .venv/bin/python tools/bench_qp.py [--rounds 5]
"""
import argparse
import os
import time

import clarabel
import numpy as np
import quadprog
import scipy.sparse as sp

import opspace


def problems(n: int, count: int, seed: int):
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        m = rng.normal(size=(n, n))
        h = m @ m.T + n * np.eye(n)
        c = rng.normal(size=n) * 10
        a = np.vstack([h, -h, np.eye(n), -np.eye(n)])  # effort rows through A, then boxes
        b = -np.concatenate([np.full(2 * n, 30.0), np.full(2 * n, 1.0)])
        out.append((h, c, a, b))
    return out


def time_it(f, ps) -> float:
    t0 = time.perf_counter()
    for p in ps:
        f(*p)
    return (time.perf_counter() - t0) / len(ps)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[-1]})
    ours = lambda h, c, a, b: opspace.solve_qp(h, c, inequalities=(a, b))  # noqa: E731
    theirs = lambda h, c, a, b: quadprog.solve_qp(h, -c, a.T, b, 0)  # noqa: E731
    settings = clarabel.DefaultSettings()
    settings.verbose = False

    def clarabel_qp(h, c, a, b):
        return clarabel.DefaultSolver(
            sp.csc_matrix(np.triu(h)), c, sp.csc_matrix(-a), -b, [clarabel.NonnegativeConeT(len(b))], settings
        ).solve()

    for n in (7, 9):
        ps = problems(n, 2000, n)
        # Same answers first.
        for p in ps[:50]:
            x1, _ = ours(*p)
            x2 = theirs(*p)[0]
            assert np.abs(x1 - x2).max() <= 1e-9 * (1 + np.abs(x2).max())
        active = np.mean([len(ours(*p)[1]) for p in ps[:200]])
        ratios, t_ours, t_theirs, t_clarabel = [], [], [], []
        for _ in range(args.rounds):
            a = time_it(ours, ps)
            b = time_it(theirs, ps)
            t_clarabel.append(time_it(clarabel_qp, ps[:200]))
            ratios.append(a / b)
            t_ours.append(a)
            t_theirs.append(b)
        print(
            f"n = {n}, {4 * n} rows, {active:.1f} active: opspace.solve_qp / quadprog.solve_qp = "
            f"{min(ratios):.2f}–{max(ratios):.2f} over {args.rounds} interleaved rounds "
            f"(median {np.median(t_ours) * 1e6:.1f} µs vs {np.median(t_theirs) * 1e6:.1f} µs a call, Python included); "
            f"Clarabel {np.median(t_clarabel) * 1e6:.0f} µs a call ({np.median(t_clarabel) / np.median(t_ours):.0f}× ours)"
        )


if __name__ == "__main__":
    main()
