"""Shared fixtures of the Python tests: bundled robots and Pinocchio references."""

from __future__ import annotations

import pathlib

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
ROBOTS = ROOT / "robots"


def random_q(model, rng: np.random.Generator) -> np.ndarray:
    lo, hi = model.lower_limits, model.upper_limits
    bounded = np.isfinite(lo) & np.isfinite(hi)
    q = rng.uniform(-np.pi, np.pi, model.dof)
    q[bounded] = rng.uniform(lo[bounded], hi[bounded])
    return q


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20261213)
