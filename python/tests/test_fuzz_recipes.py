"""Mutated pickle recipes and study specs, as `tests/fuzz_urdf.rs` mutates URDFs: every
mutant either works or raises an `opspace.Error` (a `ValueError` or `TypeError` from
Python's own argument conversion is also accepted, and counted), in bounded time —
never another exception, a panic or a hang. `OPSPACE_FUZZ_SECONDS` lengthens the run."""

from __future__ import annotations

import os
import pathlib
import random
import time
from typing import Any, cast

import numpy as np
import pytest

import opspace
from opspace import _native
from conftest import ROBOTS, nine

SECONDS = float(os.environ.get("OPSPACE_FUZZ_SECONDS", "4"))
EXTREME: list[Any] = [0, -1, 1, 2**31, 2**64, -(2**70), 1e308, -1e308, float("nan"), float("inf"), 1e-308,
                      "", "x", "\x00", None, [], [1.0], [float("nan")] * 3, (), {}, True]


def mutate(value: Any, rng: random.Random, depth: int = 0) -> Any:
    """`value` with one random change somewhere inside it."""
    if isinstance(value, (list, tuple)) and value and depth < 4 and rng.random() < 0.7:
        items = list(value)
        i = rng.randrange(len(items))
        r = rng.random()
        if r < 0.7:
            items[i] = mutate(items[i], rng, depth + 1)
        elif r < 0.85:
            del items[i]
        else:
            items.insert(i, rng.choice(EXTREME))
        return type(value)(items) if isinstance(value, tuple) else items
    return rng.choice(EXTREME)


def run_fuzz(make: Any, base: list[Any], seed: int) -> dict[str, int]:
    rng = random.Random(seed)
    counts = {"ok": 0, "opspace": 0, "python": 0}
    t_end = time.perf_counter() + SECONDS
    while time.perf_counter() < t_end:
        args = mutate(base, rng)
        t0 = time.perf_counter()
        try:
            make(*args)
            counts["ok"] += 1
        except opspace.Error:
            counts["opspace"] += 1
        except (TypeError, ValueError, OverflowError):
            counts["python"] += 1  # the binding's own argument conversion
        assert time.perf_counter() - t0 < 5.0, args
    return counts


def test_mutated_model_controller_and_priority_recipes() -> None:
    m = nine()
    ctor, model_args = cast(Any, m.with_gravity([0.0, 0.0, -9.0])).__reduce__()
    ctl = opspace.Controller(m, "tool")
    ctl.add_dextrous([3, 4, 5], 10.0)
    ctl.add_posture(m.mid_range(), 1.0)
    ctl.set_gains(10.0, 10.0)
    _, ctl_args = cast(Any, ctl).__reduce__()
    pc = opspace.PriorityController(m, [["tool"], ["mini_link3"]], position_only=[False, True])
    pc.add_damping(1.0)
    _, pc_args = cast(Any, pc).__reduce__()
    total: dict[str, int] = {}
    for i, (make, base) in enumerate([
        (ctor, list(model_args)),
        (_native._controller, list(ctl_args)),
        (_native._priority_controller, list(pc_args)),
        (_native._testbed_from_state, [m, 1e-3, False, list(m.mid_range()), [0.0] * m.nv, 0.0]),
    ]):
        c = run_fuzz(make, base, seed=i)
        for k, v in c.items():
            total[k] = total.get(k, 0) + v
    print("recipes:", total)
    assert total["opspace"] > 0


def test_mutated_study_specs(tmp_path: pathlib.Path) -> None:
    pytest.importorskip("pyarrow")
    from opspace import study

    robot = str(ROBOTS / "spatial_9dof.urdf")
    base = {
        "robot": robot, "frame": "tool", "split": "mini_joint1", "samples": 3, "seed": 1,
        "grid": {"mass_scale:macro_": [1.0, 2.0]}, "directions": {"x": [1.0, 0.0, 0.0]},
    }
    rng = random.Random(7)
    counts = {"ok": 0, "refused": 0}
    t_end = time.perf_counter() + SECONDS
    k = 0
    while time.perf_counter() < t_end:
        spec = dict(base)
        key = rng.choice(list(spec) + ["floating_base", "locked_joints", "workers", "executor", "position_only"])
        changed = mutate([spec.get(key)], rng)
        spec[key] = changed[0] if isinstance(changed, list) and changed else rng.choice(EXTREME)
        lines = [f"{name} = {_toml(value)}" for name, value in spec.items() if not isinstance(value, dict)]
        for name, value in spec.items():
            if isinstance(value, dict):
                lines.append(f"[{name}]")
                lines.extend(f'"{kk}" = {_toml(vv)}' for kk, vv in value.items())
        text = "\n".join(lines) + "\n"
        path = tmp_path / f"s{k}.toml"
        k += 1
        path.write_text(text)
        t0 = time.perf_counter()
        try:
            study.run_spec(path, tmp_path / f"o{k}")
            counts["ok"] += 1
        except opspace.Error:
            counts["refused"] += 1
        assert time.perf_counter() - t0 < 30.0, text
    print("study specs:", counts)
    assert counts["refused"] > 0


def _toml(v: Any) -> str:
    """A TOML value for `v` (values TOML cannot hold written as strings)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int) and -(2**63) <= v < 2**63:
        return str(v)
    if isinstance(v, float):
        return "nan" if np.isnan(v) else ("inf" if v == float("inf") else "-inf" if v == -float("inf") else repr(v))
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f'"{k}" = {_toml(x)}' for k, x in v.items()) + "}"
    return '"' + str(v).replace("\\", "\\\\").replace('"', '\\"').replace("\x00", "") + '"'
