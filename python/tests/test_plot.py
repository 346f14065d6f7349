"""The plotting helpers render (Agg backend, PNG files)."""

from __future__ import annotations

import numpy as np

import matplotlib

matplotlib.use("Agg")

import opspace  # noqa: E402
import opspace.plot  # noqa: E402
from conftest import ROBOTS, nine  # noqa: E402


def test_ellipsoid_semi_axis_along_a_principal_axis_is_the_mass(tmp_path) -> None:
    lam = np.diag([4.0, 1.0, 0.25])
    x, y, z = opspace.plot.ellipsoid_points(lam, n=9)
    assert np.isclose(np.max(x), 4.0) and np.isclose(np.max(y), 1.0) and np.isclose(np.max(z), 0.25)
    x, _, _ = opspace.plot.ellipsoid_points(lam, n=9, scale=0.1)
    assert np.isclose(np.max(x), 0.4)
    m = nine()
    r = opspace.MacroMini(m, "tool", "mini_joint1").analyze(m.mid_range())
    fig = opspace.plot.inertia_ellipsoids(r)
    fig.savefig(tmp_path / "ellipsoids.png")
    d = opspace.scenario_dynamic_consistency(m, "tool", duration=0.2, amplitude=1.0)
    fig = opspace.plot.scenario(d)
    fig.savefig(tmp_path / "scenario.png")
    assert (tmp_path / "ellipsoids.png").stat().st_size > 1000
    assert (tmp_path / "scenario.png").stat().st_size > 1000
