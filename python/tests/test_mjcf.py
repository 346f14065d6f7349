"""The MJCF loader against MuJoCo on every robot MJCF of the test-only model packages
(tools/mjcf_models.py enumerates them; tools/requirements-mjcf.txt installs them): for each
file MuJoCo compiles, opspace's model at MuJoCo's `qpos0` and at random states within the
joint ranges — the mass matrix (`mj_fullM`), the bias forces at zero acceleration
(`qfrc_bias`, with the free joints' change of velocity coordinates, tools/mjcf_compare.py),
every site's world-aligned Jacobian (`mj_jacSite`) and pose, and every body's pose — to
1e-9 relative; and, where Pinocchio's MJCF parser loads the file with the same joints and
agrees with MuJoCo itself, the mass matrix and bias forces against Pinocchio too."""

from __future__ import annotations

import os
import pathlib
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))

import mjcf_compare  # noqa: E402
import mjcf_models  # noqa: E402

import opspace  # noqa: E402

TOL = 1e-9
UNDER_TEST_COMMAND = os.environ.get("OPSPACE_TEST_COMMAND") == "1"


def _require(condition: bool, why: str) -> None:
    """Skips where the reference is missing, fails instead under the test command (which
    installs it)."""
    if condition:
        return
    if UNDER_TEST_COMMAND:
        pytest.fail(why + " (tools/test.sh installs it)")
    pytest.skip(why)


FILES = mjcf_models.model_files()

# Files opspace refuses, with a phrase of its message: fragments MuJoCo compiles to an empty
# world (no <worldbody>), and bodies whose mass is their mesh geoms' (the loader does not
# compute mesh inertias yet: crates/core/src/model/mesh.rs does, MuJoCo's, for it to call).
REFUSED: dict[str, str] = {}


@pytest.fixture(scope="module", autouse=True)
def references() -> None:
    try:
        import mujoco  # noqa: F401
    except ImportError:
        _require(False, "MuJoCo is not installed")
    _require(bool(FILES), "the MJCF model packages (tools/requirements-mjcf.txt) are not installed")
    if not hasattr(opspace.Model, "from_mjcf"):
        pytest.skip("this opspace has no MJCF loader (Model.from_mjcf)")


# Each file's MuJoCo and opspace models (with their messages), made once for both tests.
_LOADED: dict[str, tuple] = {}


def load(f: mjcf_models.ModelFile):
    if f.label not in _LOADED:
        mj, why_mj = mjcf_models.mujoco_compile(f.path)
        _LOADED[f.label] = (mj, why_mj, *(mjcf_models.opspace_load(f.path) if mj is not None else (None, "")))
    mj, why, ours, why_ours = _LOADED[f.label]
    if mj is None:
        pytest.skip(f"MuJoCo refuses: {why}")
    if ours is None:
        expected = REFUSED.get(f.label)
        if expected is not None and expected in why_ours:
            pytest.skip(f"opspace refuses, as expected: {why_ours}")
        pytest.fail(f"opspace refuses a file MuJoCo compiles: {why_ours}")
    return mj, ours


@pytest.mark.parametrize("f", FILES, ids=[f.label for f in FILES])
def test_matches_mujoco(f: mjcf_models.ModelFile) -> None:
    mj, ours = load(f)
    worst = mjcf_compare.compare_mujoco(ours, mj, states=4, seed=20261213)
    bad = {k: v for k, v in worst.items() if not v <= TOL}
    assert not bad, f"{f.label}: relative errors above {TOL:g}: {bad} (all: {worst})"


@pytest.mark.parametrize("f", FILES, ids=[f.label for f in FILES])
def test_matches_pinocchio(f: mjcf_models.ModelFile) -> None:
    mj, ours = load(f)
    pm, why = mjcf_models.pinocchio_load(f.path)
    if pm is None:
        pytest.skip(f"Pinocchio refuses: {why}")
    # Pinocchio's MJCF parser is a reference only where it reads the file as MuJoCo does.
    try:
        theirs = mjcf_compare.compare_mujoco(mjcf_compare.PinocchioModel(pm), mj, states=2)
    except ValueError as e:
        pytest.skip(f"Pinocchio's joints differ from MuJoCo's: {mjcf_models.first_line(e)}")
    if not all(v <= TOL for v in theirs.values()):
        pytest.skip(f"Pinocchio disagrees with MuJoCo here: {theirs}")
    worst = mjcf_compare.compare_pinocchio(ours, pm, states=4, seed=20261213)
    # The body placements are MuJoCo's test (`bodies`): Pinocchio's body frames of an MJCF
    # file are not always MuJoCo's (robosuite's rethink_mount), and are not checked here.
    worst.pop("placement")
    bad = {k: v for k, v in worst.items() if not v <= TOL}
    assert not bad, f"{f.label}: relative errors above {TOL:g} against Pinocchio: {bad}"
