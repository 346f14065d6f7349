"""The centre of mass and the centroidal momentum against Pinocchio (`pin`): `centerOfMass`,
`jacobianCenterOfMass`, `ccrba`, `computeCentroidalMomentum`,
`computeCentroidalMomentumTimeVariation` (and `dccrba`) to 1e-12 relative, on every
floating robot of test_pinocchio.FLOATING (free-flyer) and every bundled fixed robot of
robots/ whose layout Pinocchio shares; the batches row by row; the input errors."""

from __future__ import annotations

import pathlib
import warnings

import numpy as np
import pinocchio as pin
import pytest

import opspace
from conftest import ROBOTS, nine, random_q
from test_pinocchio import FLOATING, _erd_dir

TOL = 1e-12

# The bundled fixed-base robots: continuous joints ((cos, sin) in both libraries) on the
# Kinova and the TIAGos' wheels, a planar base on mobile_panda.
FIXED = [
    "panda",
    "talos",
    "tiago",
    "tiago_dual",
    "tiago_no_hand",
    "mobile_panda",
    "ur5",
    "kinova",
    "baxter",
    "xarm7",
    "icub",
    "icub_reduced",
    "romeo_laas_small",
    "artisan_10dof",
    "spatial_9dof",
    "cartesian_macro_mini",
]


def rel(a: np.ndarray, b: np.ndarray) -> float:
    """max |a − b| / max(1, max |b|), as test_pinocchio's."""
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / max(1.0, float(np.max(np.abs(b)))))


def compare(ours: opspace.Model, pm, rng: np.random.Generator, samples: int) -> dict[str, float]:
    """The worst relative difference of each centroidal quantity over random states."""
    pd = pm.createData()
    zero = np.zeros(pm.nv)
    worst = dict.fromkeys(["com", "Jcom", "Ag", "hg", "dhg", "dAg_v", "acom"], 0.0)
    for _ in range(samples):
        q = random_q(ours, rng)
        v = rng.normal(size=ours.nv)
        com = pin.centerOfMass(pm, pd, q)
        worst["com"] = max(worst["com"], rel(ours.center_of_mass(q), com))
        jc = pin.jacobianCenterOfMass(pm, pd, q)
        worst["Jcom"] = max(worst["Jcom"], rel(ours.com_jacobian(q), jc))
        ag = pin.ccrba(pm, pd, q, v).copy()
        worst["Ag"] = max(worst["Ag"], rel(ours.centroidal_momentum_matrix(q), ag))
        hg = pin.computeCentroidalMomentum(pm, pd, q, v).vector.copy()
        worst["hg"] = max(worst["hg"], rel(ours.centroidal_momentum(q, v), hg))
        pin.computeCentroidalMomentumTimeVariation(pm, pd, q, v, zero)
        dhg = pd.dhg.vector.copy()
        bias = ours.centroidal_momentum_bias(q, v)
        worst["dhg"] = max(worst["dhg"], rel(bias, dhg))
        dag = pin.computeCentroidalMapTimeVariation(pm, pd, q, v).copy()
        worst["dAg_v"] = max(worst["dAg_v"], rel(bias, dag @ v))
        pin.centerOfMass(pm, pd, q, v, zero)
        worst["acom"] = max(worst["acom"], rel(ours.com_jdot_qdot(q, v), pd.acom[0]))
    return worst


def report(name: str, worst: dict[str, float]) -> None:
    print(name, {k: f"{x:.1e}" for k, x in worst.items()})
    for k, w in worst.items():
        assert w < TOL, f"{name}: {k} differs from Pinocchio by {w:.2e}"


@pytest.mark.parametrize("rel_path,frame", FLOATING)
def test_free_flyer_robots_match_pinocchio(rel_path: str, frame: str, rng) -> None:
    path = str(_erd_dir() / rel_path)
    ours = opspace.Model.from_urdf(path, floating_base=True)
    pm = pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer())
    assert (ours.nq, ours.nv) == (pm.nq, pm.nv)
    report(pathlib.Path(rel_path).stem + " (free-flyer)", compare(ours, pm, rng, 5))


@pytest.mark.parametrize("name", FIXED)
def test_bundled_fixed_robots_match_pinocchio(name: str, rng) -> None:
    path = str(ROBOTS / f"{name}.urdf")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", opspace.ModelWarning)  # mimic joints given their own coordinate
        ours = opspace.Model.from_urdf(path)
    pm = pin.buildModelFromUrdf(path)
    assert (ours.nq, ours.nv) == (pm.nq, pm.nv) and ours.joint_names == list(pm.names)[1:], name
    report(name, compare(ours, pm, rng, 5))


def test_the_fixed_robots_cover_continuous_and_planar_joints() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", opspace.ModelWarning)
        kinds = {j.kind for name in FIXED for j in opspace.Model.from_urdf(ROBOTS / f"{name}.urdf").joints}
    assert {"revolute", "continuous", "prismatic", "planar"} <= kinds, kinds


def test_batches_are_the_single_calls_row_by_row(rng) -> None:
    m = opspace.Model.from_urdf(str(_erd_dir() / FLOATING[1][0]), floating_base=True)
    qs = np.array([random_q(m, rng) for _ in range(37)])
    c = m.center_of_mass_batch(qs)
    j = m.com_jacobian_batch(qs)
    a = m.centroidal_momentum_matrix_batch(qs)
    assert c.shape == (37, 3) and j.shape == (37, 3, m.nv) and a.shape == (37, 6, m.nv)
    for i, q in enumerate(qs):
        np.testing.assert_array_equal(c[i], m.center_of_mass(q))
        np.testing.assert_array_equal(j[i], m.com_jacobian(q))
        np.testing.assert_array_equal(a[i], m.centroidal_momentum_matrix(q))
    # `out=`: written in place.
    out = np.empty((37, 6, m.nv))
    assert m.centroidal_momentum_matrix_batch(qs, out=out) is out
    np.testing.assert_array_equal(out, a)
    with pytest.raises(opspace.DimensionError, match="shape"):
        m.com_jacobian_batch(qs, out=np.empty((37, 6, m.nv)))


def test_shapes_and_identities() -> None:
    m = nine()
    q = m.mid_range()
    v = np.linspace(-1.0, 1.0, m.nv)
    ag = m.centroidal_momentum_matrix(q)
    assert m.center_of_mass(q).shape == (3,) and m.com_jacobian(q).shape == (3, m.nv)
    assert ag.shape == (6, m.nv)
    assert m.centroidal_momentum(q, v).shape == (6,) and m.centroidal_momentum_bias(q, v).shape == (6,)
    assert m.com_jdot_qdot(q, v).shape == (3,)
    mass = sum(b["mass"] for b in m.body_inertias())
    np.testing.assert_allclose(m.com_jacobian(q), ag[:3] / mass, rtol=1e-13, atol=1e-15)
    # The linear momentum is the mass times the centre of mass velocity.
    np.testing.assert_allclose(m.centroidal_momentum(q, v)[:3], mass * m.com_jacobian(q) @ v, rtol=1e-12)
    np.testing.assert_allclose(m.centroidal_momentum(q, v), ag @ v, rtol=1e-12, atol=1e-14)


def test_errors_are_opspace_errors_and_name_the_argument_or_row() -> None:
    m = nine()
    q, v = m.mid_range(), np.zeros(m.nv)
    with pytest.raises(opspace.DimensionError, match="'q'"):
        m.center_of_mass(q[1:])
    with pytest.raises(opspace.DimensionError, match="'q'"):
        m.com_jacobian(np.append(q, 0.0))
    with pytest.raises(opspace.DimensionError, match="'q'"):
        m.centroidal_momentum_matrix([])
    with pytest.raises(opspace.DimensionError, match="'v'"):
        m.centroidal_momentum(q, v[1:])
    with pytest.raises(opspace.DimensionError, match="'v'"):
        m.centroidal_momentum_bias(q, np.append(v, 1.0))
    bad = v.copy()
    bad[2] = np.nan
    with pytest.raises(opspace.DimensionError, match="'v'"):
        m.com_jdot_qdot(q, bad)
    with pytest.raises(opspace.Error):
        m.center_of_mass(np.full(m.nq, np.inf))
    qs = np.tile(q, (300, 1))
    qs[211, 1] = np.nan
    for f in (m.center_of_mass_batch, m.com_jacobian_batch, m.centroidal_momentum_matrix_batch):
        with pytest.raises(opspace.DimensionError, match=r"row 211"):
            f(qs)
    with pytest.raises(opspace.DimensionError):
        m.center_of_mass_batch(np.zeros((4, m.nq + 1)))
