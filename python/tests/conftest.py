"""Shared fixtures of the Python tests: bundled robots and Pinocchio references."""

from __future__ import annotations

import pathlib

import numpy as np
import pytest

import opspace

ROOT = pathlib.Path(__file__).resolve().parents[2]
ROBOTS = ROOT / "robots"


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
