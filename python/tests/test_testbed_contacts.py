"""Contacts in the Python Testbed: a box dropped on the ground carries its weight, the
readout's keys, Solo-12's feet, bad options and the pickle."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import opspace
from conftest import ROBOTS

SIDE, MASS = 0.2, 2.0
I = MASS * SIDE * SIDE / 6.0
CUBE = f"""<robot name="cube"><link name="cube">
  <inertial><mass value="{MASS}"/><inertia ixx="{I}" ixy="0" ixz="0" iyy="{I}" iyz="0" izz="{I}"/></inertial>
  <collision><geometry><box size="{SIDE} {SIDE} {SIDE}"/></geometry></collision>
</link></robot>"""


def dropped_cube() -> opspace.Testbed:
    model = opspace.Model.from_urdf_string(CUBE, floating_base=True)
    tb = opspace.Testbed(model, dt=1e-3, ground=True, friction=0.8)
    q = model.neutral()
    q[2] = SIDE / 2 + 0.05
    tb.set_state(q, np.zeros(6))
    for _ in range(1500):
        tb.step(np.zeros(6))
    return tb


def test_a_dropped_box_rests_on_the_ground() -> None:
    tb = dropped_cube()
    assert abs(tb.q[2] - SIDE / 2) < 1e-3
    (r,) = tb.contact_forces()
    assert set(r) == {"link", "frame", "force", "normal_force", "tangential_force", "center_of_pressure", "torque", "points"}
    assert r["link"] == "cube" and r["points"] > 0
    assert abs(r["normal_force"] - MASS * 9.81) < 0.01 * MASS * 9.81
    np.testing.assert_allclose(r["force"], [0.0, 0.0, MASS * 9.81], atol=0.02 * MASS * 9.81)
    assert r["center_of_pressure"].shape == (3,) and abs(r["center_of_pressure"][2]) < 2e-3
    pose = tb.frame_pose("cube")
    assert pose.shape == (4, 4)
    np.testing.assert_allclose(pose[:3, 3], tb.q[:3], atol=1e-12)
    assert tb.contact_warnings == []


def test_no_ground_no_readings() -> None:
    model = opspace.Model.from_urdf_string(CUBE, floating_base=True)
    assert opspace.Testbed(model).contact_forces() == []


def test_bad_contact_options_are_option_errors() -> None:
    model = opspace.Model.from_urdf_string(CUBE, floating_base=True)
    with pytest.raises(opspace.OptionError, match="friction"):
        opspace.Testbed(model, ground=True, friction=-1.0)
    with pytest.raises(opspace.OptionError, match="ground_height"):
        opspace.Testbed(model, ground=True, ground_height=float("nan"))
    with pytest.raises(opspace.OptionError, match="links"):
        opspace.Testbed(model, ground=True, contact_links=["nope"])


def test_solo12_feet_and_warnings_for_missing_meshes() -> None:
    model = opspace.Model.from_urdf(ROBOTS / "solo12.urdf", floating_base=True)
    feet = ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"]
    # Every link collides: the links whose meshes are missing are named.
    with pytest.warns(opspace.ModelWarning, match="link 'base_link'"):
        every = opspace.Testbed(model, ground=True, mesh_dirs=[ROBOTS / "meshes"])
    assert any("not found" in w for w in every.contact_warnings)
    # Only the feet collide: only their shapes matter, and theirs are all there.
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error", opspace.ModelWarning)
        tb = opspace.Testbed(model, ground=True, contact_links=feet, mesh_dirs=[ROBOTS / "meshes"])
    assert [r["link"] for r in tb.contact_forces()] == feet
    assert tb.contact_warnings == []


def test_a_pickled_testbed_keeps_its_ground() -> None:
    tb = dropped_cube()
    back = pickle.loads(pickle.dumps(tb))
    np.testing.assert_allclose(back.q, tb.q, atol=1e-12)
    back.step(np.zeros(6))
    (r,) = back.contact_forces()
    assert r["points"] > 0 and r["force"][2] > 0.0
