"""Shared fixtures of the Python tests: bundled robots and Pinocchio references."""

from __future__ import annotations

import os
import pathlib

import numpy as np
import pytest

import opspace

ROOT = pathlib.Path(__file__).resolve().parents[2]
ROBOTS = ROOT / "robots"


def opspace_exe() -> pathlib.Path:
    """The `opspace` command: the test command's build (`target/ci`), else a release or a
    debug build. Under the test command (`OPSPACE_TEST_COMMAND=1`) a missing command is a
    failure, elsewhere a skip."""
    for profile in ("ci", "release", "debug"):
        exe = ROOT / "target" / profile / "opspace"
        if exe.exists():
            return exe
    if os.environ.get("OPSPACE_TEST_COMMAND") == "1":
        pytest.fail("the opspace command is not built (tools/test.sh builds it in target/ci)")
    pytest.skip("the opspace command is not built (tools/test.sh builds it)")


def nine() -> opspace.Model:
    """The bundled 9-DoF macro/mini robot (`robots/spatial_9dof.urdf`): a new model on
    every call, so that no test sees another's."""
    return opspace.Model.from_urdf(ROBOTS / "spatial_9dof.urdf")


def random_q(model, rng: np.random.Generator) -> np.ndarray:
    """A configuration within the limits: the library's own generator, seeded from `rng`."""
    q: np.ndarray = model.random_configuration(int(rng.integers(0, 2**63)))
    return q


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20261213)
