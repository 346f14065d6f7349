"""One MJCF model loaded by opspace, compared with MuJoCo (and Pinocchio) at random states:
the mass matrix, the bias forces at zero acceleration, every site's Jacobian and pose.

Coordinates (the MJCF loader's guarantee): opspace's joints are MuJoCo's, in MuJoCo's
order, matched by name. Hinge and slide coordinates are equal (`ref` is baked into the
placement). A ball joint is `[qx, qy, qz, qw]` in opspace, `[w, x, y, z]` in MuJoCo, with
the same angular velocity (child frame). A free joint is `q = [x, y, z, qx, qy, qz, qw]`,
`v = [v_local; ω_local]` in opspace and `qpos = [x, y, z, w, x, y, z]`,
`qvel = [v_world; ω_local]` in MuJoCo: `qvel = T v` with `T = diag(R, I)` on its six
coordinates (R the body's orientation). Then, from the equal kinetic energies and powers,

    M_op = Tᵀ M_mj T,   τ_op = Tᵀ τ_mj,   J_op = J_mj T,

and, since `q̈_mj = T v̇ + Ṫ v` (`Ṫ v = [R (ω × v_local); 0]`), the bias forces at zero
acceleration of each side are related by

    b_op(q, v) = Tᵀ (b_mj(q, T v) + M_mj Ṫ v).

Errors are relative, ‖Δ‖ / max(‖ref‖, 1) per quantity (Frobenius norms).
"""

from __future__ import annotations

import dataclasses
import re
from typing import Any

import numpy as np

# MuJoCo's joint types (mjtJoint).
FREE, BALL, SLIDE, HINGE = 0, 1, 2, 3


def rel(a: np.ndarray, b: np.ndarray) -> float:
    """‖a − b‖ / max(‖b‖, 1)."""
    return float(np.linalg.norm(a - b) / max(float(np.linalg.norm(b)), 1.0))


@dataclasses.dataclass
class Mapping:
    """How opspace's `q`, `v` are MuJoCo's `qpos`, `qvel`, joint by joint."""

    # Per MuJoCo joint: (type, qposadr, dofadr, opspace idx_q, opspace idx_v).
    joints: list[tuple[int, int, int, int, int]]
    nq: int
    nv: int


def mujoco_joint_names(mj: Any) -> list[str]:
    """MuJoCo's joint names, in its order (empty for an unnamed joint)."""
    import mujoco

    return [mujoco.mj_id2name(mj, mujoco.mjtObj.mjOBJ_JOINT, j) or "" for j in range(mj.njnt)]


def mapping(ours: Any, mj: Any) -> Mapping:
    """Matches opspace's joints with MuJoCo's: by name where MuJoCo names the joint, by
    position in the order otherwise; raises ValueError where the two disagree."""
    names = mujoco_joint_names(mj)
    theirs = list(ours.joints)
    if (ours.nq, ours.nv) != (mj.nq, mj.nv) or len(theirs) != mj.njnt:
        raise ValueError(
            f"opspace has nq={ours.nq}, nv={ours.nv}, {len(theirs)} joints;"
            f" MuJoCo nq={mj.nq}, nv={mj.nv}, {mj.njnt} joints"
        )
    by_name = {j.name: j for j in theirs}
    out = []
    for k, name in enumerate(names):
        j = by_name.get(name) if name else theirs[k]
        if j is None:
            raise ValueError(f"MuJoCo joint '{name}' is not an opspace joint")
        kind = int(mj.jnt_type[k])
        want = {FREE: (7, 6), BALL: (4, 3), SLIDE: (1, 1), HINGE: (1, 1)}[kind]
        if (j.nq, j.nv) != want:
            raise ValueError(f"joint '{name}': opspace nq={j.nq}, nv={j.nv}; MuJoCo type {kind}")
        out.append((kind, int(mj.jnt_qposadr[k]), int(mj.jnt_dofadr[k]), j.idx_q, j.idx_v))
    return Mapping(out, mj.nq, mj.nv)


def quat_wxyz_to_matrix(q: np.ndarray) -> np.ndarray:
    w, x, y, z = q / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def to_mujoco(m: Mapping, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """MuJoCo's `qpos`, `qvel` of opspace's `(q, v)`, and the matrices `T` (`qvel = T v`)
    and `Ṫ v` (as a vector), both in MuJoCo's velocity order by opspace's columns."""
    qpos = np.zeros(m.nq)
    qvel = np.zeros(m.nv)
    T = np.zeros((m.nv, m.nv))
    tdot_v = np.zeros(m.nv)
    for kind, qa, da, iq, iv in m.joints:
        if kind in (HINGE, SLIDE):
            qpos[qa] = q[iq]
            qvel[da] = v[iv]
            T[da, iv] = 1.0
        elif kind == BALL:
            x, y, z, w = q[iq : iq + 4]
            qpos[qa : qa + 4] = [w, x, y, z]
            qvel[da : da + 3] = v[iv : iv + 3]
            T[da : da + 3, iv : iv + 3] = np.eye(3)
        else:
            x, y, z, w = q[iq + 3 : iq + 7]
            qpos[qa : qa + 3] = q[iq : iq + 3]
            qpos[qa + 3 : qa + 7] = [w, x, y, z]
            R = quat_wxyz_to_matrix(np.array([w, x, y, z]))
            lin, ang = v[iv : iv + 3], v[iv + 3 : iv + 6]
            qvel[da : da + 3] = R @ lin
            qvel[da + 3 : da + 6] = ang
            T[da : da + 3, iv : iv + 3] = R
            T[da + 3 : da + 6, iv + 3 : iv + 6] = np.eye(3)
            tdot_v[da : da + 3] = R @ np.cross(ang, lin)
    return qpos, qvel, T, tdot_v


def random_state(mj: Any, m: Mapping, rng: np.random.Generator, first: bool) -> tuple[np.ndarray, np.ndarray]:
    """An opspace `(q, v)`: MuJoCo's `qpos0` (first) or uniform within the joint ranges
    (unlimited hinges in [-π, π], unlimited slides in [-1, 1]; free joints at a random
    position and orientation), with normal random velocities."""
    q = np.zeros(m.nq)
    for k, (kind, qa, _, iq, _) in enumerate(m.joints):
        if kind in (HINGE, SLIDE):
            if first:
                q[iq] = mj.qpos0[qa]
            elif mj.jnt_limited[k]:
                lo, hi = mj.jnt_range[k]
                q[iq] = rng.uniform(lo, hi)
            else:
                q[iq] = rng.uniform(-np.pi, np.pi) if kind == HINGE else rng.uniform(-1, 1)
        else:
            quat = mj.qpos0[qa + (0 if kind == BALL else 3) : qa + (4 if kind == BALL else 7)].copy()
            if not first:
                quat = rng.normal(size=4)
                quat /= np.linalg.norm(quat)
            w, x, y, z = quat
            if kind == BALL:
                q[iq : iq + 4] = [x, y, z, w]
            else:
                q[iq : iq + 3] = mj.qpos0[qa : qa + 3] if first else rng.uniform(-1, 1, 3)
                q[iq + 3 : iq + 7] = [x, y, z, w]
    v = rng.normal(size=m.nv)
    return q, v


def site_frames(mj: Any, frames: set[str]) -> list[tuple[int, str]]:
    """Each MuJoCo site with its opspace frame: the site's name (`site{id}` unnamed), with
    `#1` appended where a body has the name (the loader's rule), where opspace has it."""
    import mujoco

    out = []
    for sid in range(mj.nsite):
        name = mujoco.mj_id2name(mj, mujoco.mjtObj.mjOBJ_SITE, sid) or f"site{sid}"
        frame = name + "#1" if name + "#1" in frames else name
        if frame in frames:
            out.append((sid, frame))
    return out


def compare_mujoco(ours: Any, mj: Any, states: int = 3, seed: int = 0) -> dict[str, float]:
    """The worst relative errors of opspace against MuJoCo over `states` states (the first
    at `qpos0`): `M`, `bias` (at the state's velocity and, for free joints, also at zero
    velocity), over every site that is an opspace frame `J` and `pose`, and over every
    body that is one its pose (`bodies`)."""
    import mujoco

    m = mapping(ours, mj)
    data = mujoco.MjData(mj)
    rng = np.random.default_rng(seed)
    frames = set(ours.frame_names)
    sites = site_frames(mj, frames)
    # The bodies under their opspace frames (`body{id}` unnamed).
    bodies = [
        (b, n)
        for b in range(1, mj.nbody)
        if (n := mujoco.mj_id2name(mj, mujoco.mjtObj.mjOBJ_BODY, b) or f"body{b}") in frames
    ]
    worst = {"M": 0.0, "bias": 0.0, "J": 0.0, "pose": 0.0, "bodies": 0.0}
    for k in range(states):
        q, v = random_state(mj, m, rng, first=(k == 0))
        for vel in (v, np.zeros_like(v)) if k == 0 else (v,):
            qpos, qvel, T, tdot_v = to_mujoco(m, q, vel)
            data.qpos[:] = qpos
            data.qvel[:] = qvel
            mujoco.mj_forward(mj, data)
            M = np.zeros((mj.nv, mj.nv))
            mujoco.mj_fullM(mj, data, M)
            worst["M"] = max(worst["M"], rel(np.asarray(ours.mass_matrix(q)), T.T @ M @ T))
            b = T.T @ (data.qfrc_bias + M @ tdot_v)
            worst["bias"] = max(worst["bias"], rel(np.asarray(ours.nonlinear_effects(q, vel)), b))
        for sid, s in sites:
            jp = np.zeros((3, mj.nv))
            jr = np.zeros((3, mj.nv))
            mujoco.mj_jacSite(mj, data, jp, jr, sid)
            J = np.vstack([jp, jr]) @ T
            worst["J"] = max(worst["J"], rel(np.asarray(ours.jacobian(q, s)), J))
            pose = np.eye(4)
            pose[:3, :3] = data.site_xmat[sid].reshape(3, 3)
            pose[:3, 3] = data.site_xpos[sid]
            worst["pose"] = max(worst["pose"], rel(np.asarray(ours.frame_pose(q, s)), pose))
        for b, n in bodies:
            pose = np.eye(4)
            pose[:3, :3] = data.xmat[b].reshape(3, 3)
            pose[:3, 3] = data.xpos[b]
            worst["bodies"] = max(worst["bodies"], rel(np.asarray(ours.frame_pose(q, n)), pose))
    return worst


def compare_pinocchio(ours: Any, pm: Any, states: int = 3, seed: int = 0) -> dict[str, float]:
    """The worst relative errors of opspace against a Pinocchio model of the same file:
    `crba`, `rnea` at zero acceleration, and the placement of every joint, matched by name
    (Pinocchio's layout of a free joint is opspace's)."""
    import pinocchio as pin

    pd = pm.createData()
    names = list(pm.names)[1:]
    joints = {j.name: j for j in ours.joints}
    # An unnamed MJCF joint is opspace's `joint{id}`; Pinocchio names it after its body.
    # Both keep the document's order, so such joints pair up by position.
    if len(names) == len(ours.joints):
        for pn, j in zip(names, ours.joints):
            if pn != j.name and re.fullmatch(r"joint\d+", j.name) and pn not in joints:
                joints[pn] = joints.pop(j.name)
    if sorted(names) != sorted(joints) or (pm.nq, pm.nv) != (ours.nq, ours.nv):
        raise ValueError(f"Pinocchio's joints {names} are not opspace's {sorted(joints)}")
    # Pinocchio's coordinates of opspace's: a permutation, joint by joint.
    pq = np.array([k for n in names for k in range(joints[n].idx_q, joints[n].idx_q + joints[n].nq)], dtype=int)
    pv = np.array([k for n in names for k in range(joints[n].idx_v, joints[n].idx_v + joints[n].nv)], dtype=int)
    # The bodies: Pinocchio's BODY frames that are opspace frames.
    frames = [f.name for f in pm.frames if f.type == pin.FrameType.BODY and f.name in set(ours.frame_names)]
    rng = np.random.default_rng(seed)
    worst = {"M": 0.0, "bias": 0.0, "placement": 0.0}
    for k in range(states):
        q = np.asarray(ours.random_configuration(int(rng.integers(0, 2**62)))) if k else np.asarray(ours.neutral())
        v = rng.normal(size=ours.nv)
        qp, vp = q[pq], v[pv]
        M = pin.crba(pm, pd, qp)
        M = np.triu(M) + np.triu(M, 1).T
        ours_M = np.asarray(ours.mass_matrix(q))[np.ix_(pv, pv)]
        worst["M"] = max(worst["M"], rel(ours_M, M))
        b = pin.rnea(pm, pd, qp, vp, np.zeros(pm.nv))
        worst["bias"] = max(worst["bias"], rel(np.asarray(ours.nonlinear_effects(q, v))[pv], b))
        pin.framesForwardKinematics(pm, pd, qp)
        for name in frames:
            worst["placement"] = max(
                worst["placement"],
                rel(np.asarray(ours.frame_pose(q, name)), pd.oMf[pm.getFrameId(name, pin.FrameType.BODY)].homogeneous),
            )
    return worst


class PinocchioModel:
    """A Pinocchio model seen through the part of opspace's `Model` API the comparisons use
    (`joints`, `frame_names`, `mass_matrix`, `nonlinear_effects`, `jacobian` in world-aligned
    axes, `frame_pose`, `neutral`, `random_configuration`, `joint_id`): so that Pinocchio's
    MJCF parser can be held against MuJoCo by `compare_mujoco` too."""

    @dataclasses.dataclass
    class Joint:
        name: str
        idx_q: int
        nq: int
        idx_v: int
        nv: int

    def __init__(self, pm: Any) -> None:
        self.pm = pm
        self.pd = pm.createData()
        self.nq, self.nv = pm.nq, pm.nv
        self.joints = [
            PinocchioModel.Joint(pm.names[i], pm.joints[i].idx_q, pm.joints[i].nq, pm.joints[i].idx_v, pm.joints[i].nv)
            for i in range(1, pm.njoints)
        ]
        self.frame_names = [f.name for f in pm.frames]

    def joint_id(self, name: str) -> int:
        return int(self.pm.getJointId(name)) - 1

    def frame_id(self, name: str) -> int:
        """The frame of a site (an operational frame), else of a body, else any."""
        import pinocchio as pin

        for kind in (pin.FrameType.OP_FRAME, pin.FrameType.BODY):
            if self.pm.existFrame(name, kind):
                return int(self.pm.getFrameId(name, kind))
        return int(self.pm.getFrameId(name))

    def neutral(self) -> np.ndarray:
        import pinocchio as pin

        return np.asarray(pin.neutral(self.pm))

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        import pinocchio as pin

        M = pin.crba(self.pm, self.pd, q)
        return np.asarray(np.triu(M) + np.triu(M, 1).T)

    def nonlinear_effects(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        import pinocchio as pin

        return np.asarray(pin.rnea(self.pm, self.pd, q, v, np.zeros(self.nv)))

    def jacobian(self, q: np.ndarray, frame: str) -> np.ndarray:
        import pinocchio as pin

        fid = self.frame_id(frame)
        return np.asarray(pin.computeFrameJacobian(self.pm, self.pd, q, fid, pin.LOCAL_WORLD_ALIGNED))

    def frame_pose(self, q: np.ndarray, frame: str) -> np.ndarray:
        import pinocchio as pin

        pin.framesForwardKinematics(self.pm, self.pd, q)
        return np.asarray(self.pd.oMf[self.frame_id(frame)].homogeneous)
