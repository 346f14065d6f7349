"""Design studies (opspace.study): the table, the physics it shows, and the same table
bit for bit through the in-process, process-pool and Ray executors."""

from __future__ import annotations

import os
from typing import Any

import numpy as np
import pytest

import opspace
import opspace.study as study
from conftest import ROBOTS, nine

os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")


GRID = {"mass_scale:macro_": [0.1, 1.0, 10.0], "armature:macro_": [0.0, 5.0]}


def test_study_table_and_physics() -> None:
    t = study.run(nine(), "tool", "mini_joint1", GRID, samples=200, seed=3,
                  directions={"x": [1, 0, 0], "z": [0, 0, 1]})
    assert t.num_rows == 6 * 200
    cols = set(t.column_names)
    assert {"design", "sample", "singular", "mass_scale:macro_", "armature:macro_", "ratio_1", "lower_bound_6",
            "min_ratio", "min_margin", "cond_lambda_o", "eq5_residual", "mass_whole_pushed_x", "mass_mini_moving_z"} <= cols
    df = t.to_pandas()
    ok = df[~df["singular"]]
    assert len(ok) > 0.9 * len(df)
    # Theorem 1 on every row; Eq. 5 to rounding.
    for k in range(1, 7):
        assert (ok[f"ratio_{k}"] <= 1 + 1e-9).all() and (ok[f"ratio_{k}"] >= ok[f"lower_bound_{k}"] - 1e-9).all()
    assert ok["eq5_residual"].max() < 1e-9
    # A heavier or geared macro brings the whole closer to the mini (the ratios rise).
    by = ok.groupby(["mass_scale:macro_", "armature:macro_"])["min_ratio"].mean()
    assert by[(0.1, 0.0)] < by[(1.0, 0.0)] < by[(10.0, 0.0)]
    assert by[(1.0, 0.0)] < by[(1.0, 5.0)]
    # The pushed mass at the tool is at most the mini's, design by design.
    assert (ok["mass_whole_pushed_x"] <= ok["mass_mini_pushed_x"] * (1 + 1e-9)).all()
    # The same seed gives the same table; another seed other configurations.
    again = study.run(nine(), "tool", "mini_joint1", GRID, samples=200, seed=3,
                      directions={"x": [1, 0, 0], "z": [0, 0, 1]})
    assert again.equals(t)
    other = study.run(nine(), "tool", "mini_joint1", GRID, samples=200, seed=4)
    assert not np.array_equal(other.column("ratio_1").to_numpy(), t.column("ratio_1").to_numpy())


@pytest.mark.parametrize("executor", ["process", "ray"])
def test_executors_give_the_same_table(executor: str) -> None:
    kw: dict[str, Any] = dict(samples=50, seed=11, directions={"y": [0, 1, 0]}, chunk=2)
    ref = study.run(nine(), "tool", "mini_joint1", GRID, **kw)
    got = study.run(nine(), "tool", "mini_joint1", GRID, executor=executor, workers=2, **kw)
    assert got.equals(ref), executor


def test_designs_build_and_configurations() -> None:
    m = nine()
    qs = np.array([m.mid_range(), m.random_configuration(5)])
    # Explicit designs, a payload and another split.
    t = study.run(m, "tool", "mini_joint1", designs=[{}, {"payload:tool": 0.5}, {"split": "macro_elbow"}],
                  configurations=qs, directions={"x": [1, 0, 0]})
    assert t.num_rows == 6 and t.column("sample").to_pylist() == [0, 1] * 3
    mass = t.column("mass_whole_pushed_x").to_numpy()
    assert mass[2] > mass[0]  # the payload at the tool is felt there
    # A user's builder.
    calls: list[dict] = []

    def build(p: dict) -> opspace.Model:
        calls.append(p)
        return m.with_gravity([0, 0, -9.81 * p["g"]])

    t = study.run(m, "tool", "mini_joint1", {"g": [0.0, 1.0]}, build=build, samples=10)
    assert t.num_rows == 20 and calls == [{"g": 0.0}, {"g": 1.0}]
    df = study.run(m, "tool", "mini_joint1", {"mass_scale:mini_": [2.0]}, samples=5, output="pandas")
    assert len(df) == 5 and "mass_scale:mini_" in df.columns


def test_bad_studies_are_clear_errors() -> None:
    m = nine()
    cases: list[tuple[dict[str, Any], str]] = [
        (dict(grid={"nope:x": [1]}), "unknown design parameter 'nope:x'"),
        (dict(grid={"mass_scale:zzz": [1.0]}), "no link with mass starts with 'zzz'"),
        (dict(grid={"mass_scale:macro_": [-1.0]}), "finite and positive"),
        (dict(grid={"armature:zzz": [1.0]}), "no joint starts with 'zzz'"),
        (dict(grid={"mass_scale:macro_": []}), "has no values"),
        (dict(grid={}, samples=0), "samples"),
        (dict(grid={}, executor="threads"), "executor"),
        (dict(grid={}, output="csv"), "output"),
        (dict(grid={}, directions={"x": [1, 0]}), "3-vector"),
        (dict(grid={}, chunk=-1), "chunk must be a positive integer"),
        (dict(grid={}, workers=0), "workers must be a positive integer"),
        (dict(grid={}, samples=10**12), "samples must be an integer in 1..1000000"),
    ]
    for kwargs, needle in cases:
        with pytest.raises(ValueError, match=needle):
            study.run(m, "tool", "mini_joint1", **kwargs)
    with pytest.raises(opspace.UnknownNameError):
        study.run(m, "tool", "mini_joint1", designs=[{"split": "nope"}], samples=2)


def test_spec_files_write_parquet_summary_and_plots(tmp_path) -> None:
    """`python -m opspace.study SPEC --out DIR` and `opspace study SPEC --out DIR`: the
    Parquet table is the study's, the summary its per-design statistics."""
    import json
    import subprocess
    import sys

    import pyarrow.parquet as pq

    from conftest import ROOT

    spec = tmp_path / "s.toml"
    spec.write_text(
        f'robot = "{ROBOTS / "spatial_9dof.urdf"}"\nframe = "tool"\nsplit = "mini_joint1"\nsamples = 40\nseed = 2\n'
        '[grid]\n"mass_scale:macro_" = [0.5, 2.0]\n[directions]\nx = [1, 0, 0]\n'
    )
    out = tmp_path / "out"
    assert study.main([str(spec), "--out", str(out)]) == 0
    table = pq.read_table(out / "study.parquet")
    ref = study.run(nine(), "tool", "mini_joint1", {"mass_scale:macro_": [0.5, 2.0]}, samples=40, seed=2,
                    directions={"x": [1, 0, 0]})
    assert table.equals(ref)
    summary = json.loads((out / "summary.json").read_text())
    assert [d["mass_scale:macro_"] for d in summary["designs"]] == [0.5, 2.0]
    assert summary["designs"][0]["min_ratio_mean"] < summary["designs"][1]["min_ratio_mean"]
    assert summary["rows"] == 80 and set(summary["plots"]) == {"ratios.png", "effective_mass.png"}
    assert (out / "ratios.png").stat().st_size > 1000
    # A bad spec: one line, exit 1.
    bad = tmp_path / "bad.toml"
    bad.write_text('robot = "x.urdf"\nframe = "tool"\nsplit = "mini_joint1"\nbogus = 1\n')
    r = subprocess.run([sys.executable, "-m", "opspace.study", str(bad)], capture_output=True, text=True)
    assert r.returncode == 1 and "unknown key(s) ['bogus']" in r.stderr and "Traceback" not in r.stderr
    bad.write_text('robot = "missing.urdf"\nframe = "tool"\nsplit = "mini_joint1"\n')
    r = subprocess.run([sys.executable, "-m", "opspace.study", str(bad)], capture_output=True, text=True)
    assert r.returncode == 1 and "missing.urdf" in r.stderr and "Traceback" not in r.stderr
    # The command line runs the same study (the binary the test command builds).
    from conftest import opspace_exe

    exe = opspace_exe()
    out2 = tmp_path / "cli"
    r = subprocess.run([str(exe), "study", str(spec), "--out", str(out2)], capture_output=True, text=True,
                       env={**os.environ, "OPSPACE_PYTHON": sys.executable})
    assert r.returncode == 0, r.stderr
    assert pq.read_table(out2 / "study.parquet").equals(ref)
    # A reader that goes away at once (`opspace study … | head -0`): exit 141, quietly.
    p = subprocess.Popen([str(exe), "study", str(spec), "--out", str(out2)], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, env={**os.environ, "OPSPACE_PYTHON": sys.executable})
    assert p.stdout is not None and p.stderr is not None
    p.stdout.close()
    err = p.stderr.read().decode()
    assert p.wait() == 141 and "Traceback" not in err and "error" not in err, err
