#!/usr/bin/env python3
"""Generate (or check) the Pinocchio reference fixtures used by `tests/pinocchio.rs`.

For each robot of example-robot-data listed in ROBOTS, this copies the URDF verbatim to
`robots/` and writes `tests/fixtures/pinocchio/<name>.json` holding, for
seeded random states, what Pinocchio computes: the mass matrix (CRBA), the frame Jacobian
of the end frame (LOCAL_WORLD_ALIGNED and LOCAL), the frame pose, RNEA, gravity, the
nonlinear effects, ABA and the classical bias acceleration J̇q̇ of the end frame.

Everything is expressed in opspace's coordinate order (joint names), with one angle per
continuous joint (Pinocchio uses (cos, sin) there).

    python tools/pinocchio_reference.py            # regenerate the fixtures
    python tools/pinocchio_reference.py --check    # recompute and compare with the committed ones
"""
from __future__ import annotations

import argparse
import json
import pathlib
import shutil
import sys

import numpy as np
import pinocchio as pin

ROOT = pathlib.Path(__file__).resolve().parent.parent
FIX = ROOT / "tests" / "fixtures"

# name: (path inside example-robot-data's robots/, end frame, joints locked at 0, configs)
ROBOTS = {
    "panda": ("panda_description/urdf/panda.urdf", "panda_hand", ["panda_finger_joint1", "panda_finger_joint2"], 20),
    "ur5": ("ur_description/urdf/ur5_robot.urdf", "tool0", [], 20),
    "kinova": ("kinova_description/robots/kinova.urdf", "j2s6s200_end_effector", [], 20),
    "xarm7": ("xarm_description/urdf/xarm7.urdf", "link7", [], 20),
    "baxter": ("baxter_description/urdf/baxter.urdf", "left_gripper", [], 20),
    "talos": ("talos_data/robots/talos_full_v2.urdf", "gripper_left_base_link", [], 12),
    # Loaded since the XML pre-pass ignores <material>/<texture> (iCub, Romeo) and the
    # default inertia policy warns on negative principal moments (TIAGo's antennas).
    "icub": ("icub_description/robots/icub.urdf", "r_hand", [], 8),
    "icub_reduced": ("icub_description/robots/icub_reduced.urdf", "l_hand", [], 8),
    "romeo_laas_small": ("romeo_description/urdf/romeo_laas_small.urdf", "r_wrist", [], 8),
    "tiago": ("tiago_description/robots/tiago.urdf", "arm_tool_link", [], 8),
    "tiago_dual": ("tiago_description/robots/tiago_dual.urdf", "arm_left_tool_link", [], 4),
    "tiago_no_hand": ("tiago_description/robots/tiago_no_hand.urdf", "arm_tool_link", [], 12),
    # Quadrupeds, benchmarked on a free-flyer (`tools/bench_compare.py`); checked here on
    # a fixed base, and on a free-flyer by `python/tests/test_pinocchio.py`.
    "anymal": ("anymal_b_simple_description/robots/anymal.urdf", "LF_FOOT", [], 12),
    "go2": ("go2_description/urdf/go2.urdf", "FL_foot", [], 12),
}


def erd_robots_dir() -> pathlib.Path:
    for p in sys.path:
        cand = pathlib.Path(p).parent.parent.parent / "share" / "example-robot-data" / "robots"
        if cand.is_dir():
            return cand
    import cmeel  # noqa: F401  (the wheels install under cmeel.prefix)

    for p in map(pathlib.Path, sys.path):
        cand = p / "cmeel.prefix" / "share" / "example-robot-data" / "robots"
        if cand.is_dir():
            return cand
    raise SystemExit("example-robot-data not found: pip install example-robot-data")


def load(name: str, urdf: pathlib.Path, locked: list[str]):
    model = pin.buildModelFromUrdf(str(urdf))
    if locked:
        ids = [model.getJointId(j) for j in locked]
        model = pin.buildReducedModel(model, ids, pin.neutral(model))
    return model


def joint_table(model):
    """(name, idx_q, idx_v, nq, lower, upper) for each 1-DoF joint, in Pinocchio order."""
    rows = []
    for jid in range(1, model.njoints):
        j = model.joints[jid]
        name = model.names[jid]
        lo = model.lowerPositionLimit[j.idx_q]
        hi = model.upperPositionLimit[j.idx_q]
        rows.append((name, j.idx_q, j.idx_v, j.nq, lo, hi))
    return rows


def generate(name: str, robots_dir: pathlib.Path) -> dict:
    rel, frame, locked, count = ROBOTS[name]
    urdf = robots_dir / rel
    model = load(name, urdf, locked)
    data = model.createData()
    table = joint_table(model)
    n = model.nv
    rng = np.random.default_rng(20261213 + sum(map(ord, name)))
    fid = model.getFrameId(frame)
    names = [t[0] for t in table]
    out = {
        "robot": name,
        "urdf": f"robots/{name}.urdf",  # relative to the repository root
        "locked": locked,
        "frame": frame,
        "pinocchio_version": pin.__version__,
        "joint_names": names,
        "samples": [],
    }

    def to_pin_q(theta):
        qp = np.zeros(model.nq)
        for (nm, iq, iv, nq, lo, hi), t in zip(table, theta):
            if nq == 2:
                qp[iq], qp[iq + 1] = np.cos(t), np.sin(t)
            else:
                qp[iq] = t
        return qp

    vidx = [t[2] for t in table]
    for _ in range(count):
        theta = []
        for (nm, iq, iv, nq, lo, hi) in table:
            if nq == 2 or not (np.isfinite(lo) and np.isfinite(hi)) or hi - lo > 1e3:
                theta.append(rng.uniform(-np.pi, np.pi))
            else:
                theta.append(rng.uniform(lo, hi))
        theta = np.array(theta)
        v = rng.normal(size=n)
        a = rng.normal(size=n)
        tau = rng.normal(size=n) * 5.0
        qp = to_pin_q(theta)
        # Pinocchio vectors in its own v order → ours (joint-name order) via vidx.
        vp = np.zeros(n); ap = np.zeros(n); taup = np.zeros(n)
        vp[vidx] = v; ap[vidx] = a; taup[vidx] = tau
        M = pin.crba(model, data, qp)
        M = np.triu(M) + np.triu(M, 1).T
        A = M[np.ix_(vidx, vidx)]
        rnea = pin.rnea(model, data, qp, vp, ap)[vidx]
        grav = pin.computeGeneralizedGravity(model, data, qp)[vidx]
        nle = pin.nonLinearEffects(model, data, qp, vp)[vidx]
        aba = pin.aba(model, data, qp, vp, taup)[vidx]
        pin.computeJointJacobians(model, data, qp)
        pin.updateFramePlacements(model, data)
        J = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)[:, vidx]
        JL = pin.getFrameJacobian(model, data, fid, pin.LOCAL)[:, vidx]
        oMf = data.oMf[fid]
        pin.forwardKinematics(model, data, qp, vp, np.zeros(n))
        pin.updateFramePlacements(model, data)
        acc = pin.getFrameClassicalAcceleration(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
        out["samples"].append(
            {
                "q": theta.tolist(),
                "v": v.tolist(),
                "a": a.tolist(),
                "tau": tau.tolist(),
                "mass_matrix": A.tolist(),
                "jacobian_lwa": J.tolist(),
                "jacobian_local": JL.tolist(),
                "frame_rotation": oMf.rotation.tolist(),
                "frame_translation": oMf.translation.tolist(),
                "rnea": rnea.tolist(),
                "gravity": grav.tolist(),
                "nle": nle.tolist(),
                # Pinocchio's ABA divides by zero on a massless leaf (Romeo's grippers):
                # null there, where opspace reports Error::Singular instead.
                "aba": aba.tolist() if np.all(np.isfinite(aba)) else None,
                "jdot_qdot": np.concatenate([acc.linear, acc.angular]).tolist(),
            }
        )
    return out


def compare(a, b, path="") -> float:
    """Max relative difference between two fixtures; structure and names must match."""
    if isinstance(a, dict):
        if set(a) != set(b):
            raise SystemExit(f"{path}: keys {sorted(a)} != {sorted(b)}")
        return max([compare(a[k], b[k], f"{path}.{k}") for k in a if k != "pinocchio_version"] or [0.0])
    if isinstance(a, list) and a and isinstance(a[0], dict):
        if len(a) != len(b):
            raise SystemExit(f"{path}: {len(a)} samples != {len(b)}")
        return max(compare(x, y, f"{path}[{i}]") for i, (x, y) in enumerate(zip(a, b)))
    if a is None or b is None:
        if (a is None) != (b is None):
            raise SystemExit(f"{path}: {a!r} != {b!r}")
        return 0.0
    if isinstance(a, str) or (isinstance(a, list) and a and isinstance(a[0], str)):
        if a != b:
            raise SystemExit(f"{path}: {a!r} != {b!r}")
        return 0.0
    x, y = np.asarray(a, float), np.asarray(b, float)
    if x.shape != y.shape:
        raise SystemExit(f"{path}: shape {x.shape} != {y.shape}")
    return float(np.max(np.abs(x - y) / (1.0 + np.abs(y)))) if x.size else 0.0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--check", action="store_true", help="recompute and compare, write nothing")
    ap.add_argument("robots", nargs="*", default=list(ROBOTS))
    args = ap.parse_args()
    robots_dir = erd_robots_dir()
    worst = 0.0
    for name in args.robots:
        ref = generate(name, robots_dir)
        src = robots_dir / ROBOTS[name][0]
        if args.check:
            committed = json.loads((FIX / "pinocchio" / f"{name}.json").read_text())
            if (ROOT / "robots" / f"{name}.urdf").read_bytes() != src.read_bytes():
                raise SystemExit(f"{name}: committed URDF differs from example-robot-data's")
            err = compare(ref, committed)
            worst = max(worst, err)
            print(f"{name}: fixture reproduced by Pinocchio {pin.__version__}, max rel. diff {err:.2e}")
        else:
            shutil.copyfile(src, ROOT / "robots" / f"{name}.urdf")
            (FIX / "pinocchio" / f"{name}.json").write_text(json.dumps(ref, indent=None))
            print(f"{name}: {len(ROBOTS[name][2]) and 'reduced ' or ''}nv={len(ref['joint_names'])}, {len(ref['samples'])} samples")
    if args.check and worst > 1e-9:
        raise SystemExit(f"fixtures differ from Pinocchio by {worst:.2e}")


if __name__ == "__main__":
    main()
