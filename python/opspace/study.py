"""Design studies: sweep macro/mini designs × configurations and get Theorem-1 and
effective-mass statistics back as a table.

>>> import opspace, opspace.study
>>> model = opspace.Model.from_urdf("robots/spatial_9dof.urdf")
>>> t = opspace.study.run(model, "tool", "mini_joint1",
...                       grid={"mass_scale:macro_": [0.5, 1.0, 2.0]}, samples=100)
>>> t.num_rows
300

A design is a set of named parameters that edit the model without re-parsing the URDF:

* ``mass_scale:PREFIX`` — the mass and rotational inertia of every URDF link whose name
  starts with ``PREFIX`` scaled by the value (``mass_scale:macro_``, ``mass_scale:mini_``);
* ``armature:PREFIX`` — the armature (kg·m², kg) of every joint whose name starts with
  ``PREFIX`` set to the value (``armature:macro_``);
* ``payload:FRAME`` — a point mass (kg) held at the origin of ``FRAME``;
* ``split`` — the first mini joint (a joint name), overriding ``split``.

or any parameters a function ``build(params) -> Model`` of the user's turns into a model.
``grid`` gives each parameter's values (the designs are their Cartesian product, in
``itertools.product`` order) and ``designs`` an explicit list of parameter dicts.

Each design is analyzed at ``samples`` configurations drawn within the limits from a
generator seeded by ``(seed, design index)`` — or at the given ``configurations`` — by
:meth:`opspace.MacroMini.analyze_batch` (Rust, all cores). The executors —
``"inprocess"`` (the default), ``"process"`` (a ``concurrent.futures`` process pool;
models travel by pickling) and ``"ray"`` (tasks on a Ray cluster: ``ray_address`` or a
local one) — split the designs in chunks and give the same table, bit for bit.

The table (pyarrow; ``output="pandas"`` or ``"polars"`` converts it) has one row per
design and configuration: ``design``, the parameters, ``sample``, ``singular``, and per
direction ``k = 1..m`` of the task ``ratio_k`` (``λ_k(Λ_O)/λ_k(Λ_m(O))``),
``lower_bound_k`` (Theorem 1), ``eig_o_k``, ``eig_m_k``; ``min_ratio``, ``min_margin``
(the smallest ``ratio_k − lower_bound_k``), ``cond_lambda_o`` (``λ₁/λ_m`` of ``Λ_O``),
``lambda_bar_c_norm``, ``eq5_residual``; and with ``directions`` (named unit vectors,
world frame) the effective masses at the tool ``mass_whole_pushed_NAME``,
``mass_whole_moving_NAME``, ``mass_mini_pushed_NAME``, ``mass_mini_moving_NAME`` (kg).
Singular configurations are kept as rows with ``singular = True`` and NaN values.

Needs ``pyarrow`` (``pip install 'opspace[study]'``; Ray for ``executor="ray"``).
"""

from __future__ import annotations

import itertools
import os
import sys
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from ._native import MacroMini, Model

__all__ = ["run", "designs_from_grid", "apply_design"]

Params = dict[str, Any]


def designs_from_grid(grid: Mapping[str, Sequence[Any]]) -> list[Params]:
    """The Cartesian product of the parameter values, in ``itertools.product`` order."""
    names = list(grid)
    for n in names:
        if len(grid[n]) == 0:
            raise ValueError(f"grid: parameter '{n}' has no values")
    return [dict(zip(names, values)) for values in itertools.product(*(grid[n] for n in names))]


def apply_design(model: Model, params: Mapping[str, Any]) -> Model:
    """``model`` edited by the named parameters (see the module documentation); ``split``
    is not a model edit and is ignored here."""
    for name, value in params.items():
        if name == "split":
            continue
        kind, _, target = name.partition(":")
        if kind == "mass_scale":
            f = float(value)
            if not (np.isfinite(f) and f > 0):
                raise ValueError(f"design parameter '{name}': a mass scale must be finite and positive, got {value}")
            links = [l for l in model.link_inertias if l.startswith(target)]
            if not links:
                raise ValueError(f"design parameter '{name}': no link with mass starts with '{target}'")
            for link in links:
                li = model.link_inertias[link]
                model = model.with_link_inertia(link, li["mass"] * f, li["com"], li["inertia"] * f)
        elif kind == "armature":
            idx = [i for i, j in enumerate(model.joint_names) if j.startswith(target)]
            if not idx:
                raise ValueError(f"design parameter '{name}': no joint starts with '{target}'")
            arm = np.array(model.armature)
            arm[idx] = float(value)
            model = model.with_armature(arm)
        elif kind == "payload":
            model = model.with_payload(target, float(value), name=f"payload_{len(model.payloads)}")
        else:
            raise ValueError(
                f"unknown design parameter '{name}' (mass_scale:PREFIX, armature:PREFIX, payload:FRAME, split; "
                "or pass build=)"
            )
    return model


def _directions(directions: Mapping[str, Sequence[float]] | None) -> tuple[list[str], np.ndarray | None]:
    if not directions:
        return [], None
    names = list(directions)
    u = np.array([np.asarray(directions[n], dtype=float) for n in names])
    if u.shape != (len(names), 3):
        raise ValueError("directions: each must be a 3-vector")
    return names, u


def _run_designs(task: dict[str, Any]) -> dict[str, np.ndarray]:
    """The columns of the designs ``task["indices"]`` (the unit of work of every
    executor; a module-level function so that it pickles)."""
    model: Model = task["model"]
    build: Callable[[Params], Model] | None = task["build"]
    names, dirs = task["direction_names"], task["directions"]
    cols: dict[str, list[np.ndarray]] = {}

    def put(k: str, v: np.ndarray) -> None:
        cols.setdefault(k, []).append(v)

    for i in task["indices"]:
        params = task["designs"][i]
        m = build(dict(params)) if build is not None else apply_design(model, params)
        split = str(params.get("split", task["split"]))
        mm = MacroMini(m, frame=task["frame"], split=split, position_only=task["position_only"])
        if task["configurations"] is not None:
            qs = np.asarray(task["configurations"], dtype=float)
        else:
            # One generator per design: (seed, design index) → the same rows on any
            # executor and in any order.
            qs = m.random_configuration(int(np.random.SeedSequence([task["seed"], i]).generate_state(1)[0]), task["samples"])
        r = mm.analyze_batch(qs, directions=dirs, on_singular="nan")
        n, dim = r["ratios"].shape
        put("design", np.full(n, i, dtype=np.int64))
        put("sample", np.arange(n, dtype=np.int64))
        put("singular", r["singular"])
        for k in range(dim):
            put(f"ratio_{k + 1}", r["ratios"][:, k])
            put(f"lower_bound_{k + 1}", r["lower_bounds"][:, k])
            put(f"eig_o_{k + 1}", r["eig_o"][:, k])
            put(f"eig_m_{k + 1}", r["eig_m"][:, k])
        with np.errstate(invalid="ignore"):
            put("min_ratio", r["ratios"].min(axis=1))
            put("min_margin", (r["ratios"] - r["lower_bounds"]).min(axis=1))
            put("cond_lambda_o", r["eig_o"][:, 0] / r["eig_o"][:, -1])
        put("lambda_bar_c_norm", r["lambda_bar_c_norm"])
        put("eq5_residual", r["eq5_residual"])
        for d, name in enumerate(names):
            e = r["effective_masses"][:, d, :]
            put(f"mass_whole_moving_{name}", e[:, 0])
            put(f"mass_whole_pushed_{name}", e[:, 1])
            put(f"mass_mini_moving_{name}", e[:, 2])
            put(f"mass_mini_pushed_{name}", e[:, 3])
    return {k: np.concatenate(v) for k, v in cols.items()}


class _Progress:
    def __init__(self, total: int, enabled: bool) -> None:
        self.total, self.done, self.enabled = total, 0, enabled and total > 0

    def update(self, k: int) -> None:
        self.done += k
        if self.enabled:
            width = 30
            filled = int(width * self.done / self.total)
            sys.stderr.write(f"\rstudy [{'#' * filled}{'.' * (width - filled)}] {self.done}/{self.total} designs")
            if self.done >= self.total:
                sys.stderr.write("\n")
            sys.stderr.flush()


def run(
    model: Model,
    frame: str,
    split: str,
    grid: Mapping[str, Sequence[Any]] | None = None,
    *,
    designs: Sequence[Mapping[str, Any]] | None = None,
    build: Callable[[Params], Model] | None = None,
    samples: int = 100,
    seed: int = 0,
    configurations: Any = None,
    position_only: bool = False,
    directions: Mapping[str, Sequence[float]] | None = None,
    executor: str = "inprocess",
    workers: int | None = None,
    chunk: int | None = None,
    ray_address: str | None = None,
    progress: bool = False,
    output: str = "arrow",
) -> Any:
    """Runs a design study (see the module documentation) and returns its table."""
    import pyarrow as pa

    if designs is not None and grid is not None:
        raise ValueError("give grid or designs, not both")
    design_list: list[Params] = (
        [dict(d) for d in designs] if designs is not None else designs_from_grid(grid) if grid else [{}]
    )
    if not design_list:
        raise ValueError("no designs")
    if configurations is None and not (isinstance(samples, int) and samples > 0):
        raise ValueError(f"samples must be a positive integer, got {samples}")
    if output not in ("arrow", "pandas", "polars"):
        raise ValueError(f"output must be 'arrow', 'pandas' or 'polars', got '{output}'")
    names, dirs = _directions(directions)
    n_designs = len(design_list)
    workers = workers or os.cpu_count() or 1
    chunk = chunk or max(1, n_designs // (4 * workers))
    chunks = [list(range(s, min(s + chunk, n_designs))) for s in range(0, n_designs, chunk)]
    base: dict[str, Any] = {
        "model": model, "build": build, "designs": design_list, "frame": frame, "split": split,
        "position_only": position_only, "samples": samples, "seed": seed,
        "configurations": None if configurations is None else np.asarray(configurations, dtype=float),
        "direction_names": names, "directions": dirs,
    }
    tasks: list[dict[str, Any]] = [dict(base, indices=c) for c in chunks]
    bar = _Progress(n_designs, progress)
    parts: list[dict[str, np.ndarray]] = [dict() for _ in chunks]
    if executor == "inprocess":
        for i, t in enumerate(tasks):
            parts[i] = _run_designs(t)
            bar.update(len(t["indices"]))
    elif executor == "process":
        import concurrent.futures as cf

        with cf.ProcessPoolExecutor(max_workers=workers) as pool:
            futures = {pool.submit(_run_designs, t): i for i, t in enumerate(tasks)}
            for f in cf.as_completed(futures):
                i = futures[f]
                parts[i] = f.result()
                bar.update(len(tasks[i]["indices"]))
    elif executor == "ray":
        os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
        import ray

        started = False
        if not ray.is_initialized():
            ray.init(address=ray_address, include_dashboard=False, log_to_driver=False)
            started = True
        try:
            remote = ray.remote(_run_designs)
            refs = [remote.remote(t) for t in tasks]
            pending = list(refs)
            while pending:
                ready, pending = ray.wait(pending, num_returns=1)
                for ref in ready:
                    i = refs.index(ref)
                    parts[i] = ray.get(ref)
                    bar.update(len(tasks[i]["indices"]))
        finally:
            if started:
                ray.shutdown()
    else:
        raise ValueError(f"executor must be 'inprocess', 'process' or 'ray', got '{executor}'")
    columns = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    design_idx = columns["design"]
    table_cols: dict[str, Any] = {"design": design_idx}
    for pname in dict.fromkeys(k for d in design_list for k in d):
        values = [d.get(pname) for d in design_list]
        table_cols[pname] = pa.array(values).take(pa.array(design_idx))
    table_cols.update({k: v for k, v in columns.items() if k != "design"})
    table = pa.table(table_cols)
    if output == "pandas":
        return table.to_pandas()
    if output == "polars":
        import polars as pl

        return pl.from_arrow(table)
    return table
