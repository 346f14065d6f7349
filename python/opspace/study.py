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
generator seeded by ``seed`` — the same configurations for every design, so that what
differs between designs' rows is the design — or at the given ``configurations`` — by
:meth:`opspace.MacroMini.analyze_batch` (Rust, all cores). The executors —
``"inprocess"`` (the default), ``"process"`` (a ``concurrent.futures`` process pool;
models travel by pickling) and ``"ray"`` (tasks on a Ray cluster: ``ray_address`` or a
local one) — split the designs in chunks and give the same table, bit for bit, on
machines with the same vector kernels (``opspace.vector_kernels()``; without them a row
differs in its last digits, about 1e-11 relative).

The table (pyarrow; ``output="pandas"`` or ``"polars"`` converts it) has one row per
design and configuration: ``design``, the parameters, ``sample``, ``singular``, and per
direction ``k = 1..m`` of the task ``ratio_k`` (``λ_k(Λ_O)/λ_k(Λ_m(O))``),
``lower_bound_k`` (Theorem 1), ``eig_o_k``, ``eig_m_k``; ``min_ratio``, ``min_margin``
(the smallest ``ratio_k − lower_bound_k``), ``cond_lambda_o`` (``λ₁/λ_m`` of ``Λ_O``),
``lambda_bar_c_norm``, ``eq5_residual``; and with ``directions`` (named unit vectors,
world frame) the effective masses at the tool ``mass_whole_moving_NAME``,
``mass_whole_pushed_NAME``, ``mass_mini_moving_NAME``, ``mass_mini_pushed_NAME`` (kg) —
moving before pushed, whole before mini, as everywhere (``Model.effective_mass``,
``MacroMini.effective_masses``, ``analyze_batch``'s ``effective_masses``).
``a22_residual`` is Eq. 3's. Singular configurations are kept as rows with
``singular = True`` and NaN values.

Each column of the Arrow table is a chunked array, one chunk per chunk of designs (the
batch's arrays as they are, not copied once more into one array): ``chunk`` (by default
from the number of workers, so from the machine's cores) sets how the table is chunked,
never its values; ``table.combine_chunks()`` or ``ChunkedArray.to_numpy()`` give one
array a column, and ``to_pandas()`` and Parquet files do not keep the chunks.

Needs ``pyarrow`` (``pip install 'opspace[study]'``; Ray for ``executor="ray"``).
"""

from __future__ import annotations

import itertools
import os
import pathlib
import sys
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from ._cli import report
from ._native import OptionError, Error, MacroMini, Model

__all__ = ["run", "run_spec", "summarize", "designs_from_grid", "apply_design", "main"]

Params = dict[str, Any]

#: The most designs a study may hold (a grid's product included), checked before any
#: work: 100,000.
MAX_DESIGNS = 100_000
#: The most configurations per design: 1,000,000.
MAX_SAMPLES = 1_000_000
#: The most rows (designs × configurations) a study may return: 50,000,000.
MAX_ROWS = 50_000_000
#: The most worker processes: the work's chunks, the machine's cores and this, whichever
#: is least.
MAX_WORKERS = 256
#: Seconds to wait for a Ray cluster's address to answer before giving up.
RAY_CONNECT_TIMEOUT = 10.0


def _is_scalar(v: Any) -> bool:
    return isinstance(v, (bool, int, float, str)) and not (isinstance(v, float) and not np.isfinite(v))


def designs_from_grid(grid: Mapping[str, Sequence[Any]]) -> list[Params]:
    """The Cartesian product of the parameter values, in ``itertools.product`` order
    (each parameter a non-empty list of numbers, strings or booleans; at most
    ``MAX_DESIGNS`` designs in all, checked before they are made)."""
    if not isinstance(grid, Mapping):
        raise OptionError(f"grid must be a table of parameter → list of values, got {type(grid).__name__}")
    names = list(grid)
    total = 1
    for n in names:
        values = grid[n]
        if isinstance(values, (str, bytes)) or not isinstance(values, Sequence):
            raise OptionError(f"grid: parameter '{n}' must be a list of values, got {values!r:.60}")
        if len(values) == 0:
            raise OptionError(f"grid: parameter '{n}' has no values")
        bad = next((v for v in values if not _is_scalar(v)), None)
        if bad is not None:
            raise OptionError(f"grid: parameter '{n}' has a value that is not a finite number, a string or a boolean: {bad!r:.60}")
        total *= len(values)
        if total > MAX_DESIGNS:
            raise OptionError(f"grid: more than {MAX_DESIGNS} designs (the product of the value counts)")
    return [dict(zip(names, values)) for values in itertools.product(*(grid[n] for n in names))]


def apply_design(model: Model, params: Mapping[str, Any]) -> Model:
    """``model`` edited by the named parameters (see the module documentation); ``split``
    is not a model edit and is ignored here."""
    for name, value in params.items():
        if name == "split":
            continue
        kind, _, target = name.partition(":")
        if kind in ("mass_scale", "armature", "payload") and (
            isinstance(value, bool) or not isinstance(value, (int, float))
        ):
            raise OptionError(f"design parameter '{name}': the value must be a number, got {value!r:.40}")
        if kind == "mass_scale":
            f = float(value)
            if not (np.isfinite(f) and f > 0):
                raise OptionError(f"design parameter '{name}': a mass scale must be finite and positive, got {value}")
            links = [l for l in model.link_inertias if l.startswith(target)]
            if not links:
                raise OptionError(f"design parameter '{name}': no link with mass starts with '{target}'")
            for link in links:
                li = model.link_inertias[link]
                model = model.with_link_inertia(link, li["mass"] * f, li["com"], li["inertia"] * f)
        elif kind == "armature":
            idx = [i for i, j in enumerate(model.velocity_names) if j.startswith(target)]
            if not idx:
                raise OptionError(f"design parameter '{name}': no joint starts with '{target}'")
            arm = np.array(model.armature)
            arm[idx] = float(value)
            model = model.with_armature(arm)
        elif kind == "payload":
            model = model.with_payload(target, float(value), name=f"payload_{len(model.payload_names)}")
        else:
            raise OptionError(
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
        raise OptionError("directions: each must be a 3-vector")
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
            # The same configurations for every design (common random numbers: what
            # differs between two designs' rows is the design), from `seed` alone — the
            # same rows on any executor and in any order.
            qs = m.random_configuration(int(task["seed"]), task["samples"])
        r = mm.analyze_batch(qs, directions=dirs, on_singular="nan")
        n, dim = r.ratios.shape
        put("design", np.full(n, i, dtype=np.int64))
        put("sample", np.arange(n, dtype=np.int64))
        put("singular", r.singular)
        for k in range(dim):
            put(f"ratio_{k + 1}", r.ratios[:, k])
            put(f"lower_bound_{k + 1}", r.lower_bounds[:, k])
            put(f"eig_o_{k + 1}", r.eig_o[:, k])
            put(f"eig_m_{k + 1}", r.eig_m[:, k])
        with np.errstate(invalid="ignore"):
            put("min_ratio", r.ratios.min(axis=1))
            put("min_margin", (r.ratios - r.lower_bounds).min(axis=1))
            put("cond_lambda_o", r.eig_o[:, 0] / r.eig_o[:, -1])
        put("lambda_bar_c_norm", r.lambda_bar_c_norm)
        put("eq5_residual", r.eq5_residual)
        put("a22_residual", r.a22_residual)
        for d, name in enumerate(names):
            # (moving, pushed) of the whole, then of the mini: the core API's order.
            e = r.effective_masses[:, d, :]
            put(f"mass_whole_moving_{name}", e[:, 0])
            put(f"mass_whole_pushed_{name}", e[:, 1])
            put(f"mass_mini_moving_{name}", e[:, 2])
            put(f"mass_mini_pushed_{name}", e[:, 3])
    # One design's columns as they are (views of the batch's arrays): the table's
    # concatenation of all the parts copies them once, and a second copy here was a
    # twentieth of a two-million-row study.
    return {k: v[0] if len(v) == 1 else np.concatenate(v) for k, v in cols.items()}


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
        raise OptionError("give grid or designs, not both")
    design_list: list[Params] = (
        [dict(d) for d in designs] if designs is not None else designs_from_grid(grid) if grid else [{}]
    )
    if not design_list:
        raise OptionError("no designs")
    if len(design_list) > MAX_DESIGNS:
        raise OptionError(f"{len(design_list)} designs, more than {MAX_DESIGNS}")
    if configurations is None and not (
        isinstance(samples, int) and not isinstance(samples, bool) and 0 < samples <= MAX_SAMPLES
    ):
        raise OptionError(f"samples must be an integer in 1..{MAX_SAMPLES}, got {samples!r:.40}")
    if not (isinstance(seed, int) and not isinstance(seed, bool) and 0 <= seed < 2**64):
        raise OptionError(f"seed must be an integer in 0..2**64-1, got {seed!r:.40}")
    rows = len(design_list) * (samples if configurations is None else len(np.asarray(configurations)))
    if rows > MAX_ROWS:
        raise OptionError(f"the study would have {rows} rows, more than {MAX_ROWS}; fewer designs or samples")
    if output not in ("arrow", "pandas", "polars"):
        raise OptionError(f"output must be 'arrow', 'pandas' or 'polars', got '{output}'")
    for name, value in (("workers", workers), ("chunk", chunk)):
        if value is not None and not (isinstance(value, int) and value >= 1):
            raise OptionError(f"{name} must be a positive integer, got {value}")
    names, dirs = _directions(directions)
    n_designs = len(design_list)
    cores = os.cpu_count() or 1
    workers = min(workers or cores, MAX_WORKERS)
    chunk = chunk or max(1, n_designs // (4 * workers))
    chunks = [list(range(s, min(s + chunk, n_designs))) for s in range(0, n_designs, chunk)]
    # No more processes than chunks of work or cores.
    workers = max(1, min(workers, len(chunks), cores))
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
            if ray_address:
                _check_reachable(ray_address)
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
        raise OptionError(f"executor must be 'inprocess', 'process' or 'ray', got '{executor}'")
    # Each column one chunk per part, each chunk its part's arrays as they are (one copy
    # of the strided ones into Arrow), not the parts concatenated first: a second copy of
    # the whole table was 0.7 s of a two-million-row study's 7.7 s.
    columns = {k: pa.chunked_array([pa.array(p[k]) for p in parts]) for k in parts[0]}
    design_idx = columns["design"]
    table_cols: dict[str, Any] = {"design": design_idx}
    for pname in dict.fromkeys(k for d in design_list for k in d):
        values = pa.array([d.get(pname) for d in design_list])
        table_cols[pname] = pa.chunked_array([values.take(c) for c in design_idx.chunks])
    table_cols.update({k: v for k, v in columns.items() if k != "design"})
    table = pa.table(table_cols)
    if output == "pandas":
        return table.to_pandas()
    if output == "polars":
        try:
            import polars as pl
        except ImportError as e:
            raise OptionError("output='polars' needs polars (pip install polars)") from e

        return pl.from_arrow(table)
    return table


def _check_reachable(address: str) -> None:
    """An ``OptionError`` unless ``host:port`` (or ``ray://host:port``) accepts a TCP
    connection within ``RAY_CONNECT_TIMEOUT`` seconds (``auto`` and other forms are left
    to Ray)."""
    import socket

    rest = address.split("://", 1)[-1]
    host, sep, port = rest.rpartition(":")
    if not sep or not port.isdigit():
        return
    try:
        with socket.create_connection((host or "127.0.0.1", int(port)), timeout=RAY_CONNECT_TIMEOUT):
            pass
    except OSError as e:
        raise OptionError(f"ray_address '{address}': cannot connect ({e})") from None


def summarize(table: Any, grid_names: Sequence[str]) -> dict[str, Any]:
    """Per-design statistics of a study table: rows, singular rows, the smallest
    Theorem-1 ratio's min/median/mean, the smallest margin above the bound, the largest
    Eq. 5 residual, and the mean of every effective-mass column."""
    df = table.to_pandas()
    out = []
    mass_cols = [c for c in df.columns if c.startswith(("mass_whole_", "mass_mini_"))]
    for d, g in df.groupby("design", sort=True):
        ok = g[~g["singular"]]
        row: dict[str, Any] = {"design": int(d)}
        row.update({n: g[n].iloc[0] for n in grid_names if n in g})
        row.update(
            rows=int(len(g)),
            singular=int(g["singular"].sum()),
            min_ratio_min=float(ok["min_ratio"].min()) if len(ok) else None,
            min_ratio_median=float(ok["min_ratio"].median()) if len(ok) else None,
            min_ratio_mean=float(ok["min_ratio"].mean()) if len(ok) else None,
            min_margin=float(ok["min_margin"].min()) if len(ok) else None,
            max_eq5_residual=float(ok["eq5_residual"].max()) if len(ok) else None,
        )
        for c in mass_cols:
            row[f"{c}_mean"] = float(ok[c].mean()) if len(ok) else None
        out.append(row)
    return {"designs": out}


def _plots(table: Any, grid_names: Sequence[str], out: Any) -> list[str]:
    """`ratios.png` (the smallest ratio's distribution per design) and, with a swept
    parameter and a direction, `effective_mass.png` (mean pushed mass at the tool
    against the first parameter). Skipped without matplotlib."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        sys.stderr.write("opspace study: matplotlib is not installed, so ratios.png and effective_mass.png were skipped (pip install matplotlib)\n")
        return []
    df = table.to_pandas()
    ok = df[~df["singular"]]
    written = []
    fig, ax = plt.subplots(figsize=(max(4.0, 0.6 * ok["design"].nunique() + 2), 3.5))
    groups = [g["min_ratio"].to_numpy() for _, g in ok.groupby("design", sort=True)]
    ax.boxplot(groups, showfliers=False)
    ax.set_xlabel("design")
    ax.set_ylabel("smallest λ_k(Λ_O)/λ_k(Λ_m)")
    ax.set_title("Theorem 1 ratios per design")
    fig.tight_layout()
    fig.savefig(out / "ratios.png", dpi=120)
    plt.close(fig)
    written.append("ratios.png")
    pushed = [c for c in df.columns if c.startswith("mass_whole_pushed_")]
    if grid_names and pushed:
        x = grid_names[0]
        fig, ax = plt.subplots(figsize=(5, 3.5))
        others = list(grid_names[1:])
        # One line per combination of the other parameters (one line without any).
        groups = ok.groupby(others, sort=True) if others else [((), ok)]
        for key, g in groups:
            values = key if isinstance(key, tuple) else (key,)
            means = g.groupby(x)[pushed[0]].mean()
            label = ", ".join(f"{n}={v}" for n, v in zip(others, values)) or None
            ax.plot(means.index, means.to_numpy(), marker="o", label=label)
        xs = ok[x].to_numpy(dtype=float)
        if xs.min() > 0 and xs.max() / xs.min() >= 10:
            ax.set_xscale("log")
        ax.set_xlabel(x)
        ax.set_ylabel(f"mean {pushed[0]} (kg)")
        if others:
            ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(out / "effective_mass.png", dpi=120)
        plt.close(fig)
        written.append("effective_mass.png")
    return written


def _load_robot(path: pathlib.Path, **options: Any) -> Model:
    """The robot of a URDF or MJCF file (told apart by its root element: `<robot>` or
    `<mujoco>`), loaded with `options`."""
    import xml.etree.ElementTree as ET

    root = ""
    try:
        for _, el in ET.iterparse(path, events=("start",)):
            root = el.tag
            break
    except (ET.ParseError, OSError):
        pass  # the loader's own error names the problem
    if root == "mujoco":
        return Model.from_mjcf(str(path), **options)
    return Model.from_urdf(str(path), **options)


def run_spec(spec_path: str | os.PathLike[str], out_dir: str | os.PathLike[str], progress: bool = False) -> dict[str, Any]:
    """Runs the study a TOML spec file describes and writes ``study.parquet``,
    ``summary.json`` and the plots into ``out_dir``; returns the summary.

    The spec: ``robot`` (a URDF or MJCF path, relative to the spec file), ``frame``,
    ``split``, optional ``position_only``, ``samples`` (default 100), ``seed`` (0),
    ``executor``, ``workers``, ``ray_address``, ``floating_base``, ``planar_base``,
    ``locked_joints``, ``keep_joints``, a table ``[grid]`` of parameter value lists and a
    table ``[directions]`` of named 3-vectors.
    """
    import json

    try:
        import tomllib
    except ImportError:  # Python < 3.11
        import tomli as tomllib  # type: ignore[no-redef]
    import pyarrow.parquet as pq

    spec_file = pathlib.Path(spec_path)
    try:
        spec = tomllib.loads(spec_file.read_text())
    except (tomllib.TOMLDecodeError, RecursionError, UnicodeDecodeError) as e:
        raise OptionError(f"{spec_file}: not a TOML spec ({str(e).splitlines()[0] if str(e) else type(e).__name__})") from None
    known = {"robot", "frame", "split", "position_only", "samples", "seed", "executor", "workers", "ray_address",
             "grid", "directions", "floating_base", "planar_base", "locked_joints", "keep_joints"}
    unknown = sorted(set(spec) - known)
    if unknown:
        raise OptionError(f"{spec_file}: unknown key(s) {unknown} (known: {sorted(known)})")
    for key in ("robot", "frame", "split"):
        if key not in spec:
            raise OptionError(f"{spec_file}: '{key}' is missing")

    def typed(key: str, kinds: tuple[type, ...], what: str, default: Any = None) -> Any:
        v = spec.get(key, default)
        if v is None and default is None:
            return None
        if not isinstance(v, kinds) or (isinstance(v, bool) and bool not in kinds):
            raise OptionError(f"{spec_file}: '{key}' must be {what}, got {v!r:.60}")
        return v

    for key in ("robot", "frame", "split"):
        typed(key, (str,), "a string")
    floating = typed("floating_base", (bool,), "true or false", False)
    planar = typed("planar_base", (bool,), "true or false", False)
    keep = spec.get("keep_joints")
    if keep is not None and not (isinstance(keep, list) and all(isinstance(n, str) for n in keep)):
        raise OptionError(f"{spec_file}: 'keep_joints' must be a list of joint names or patterns")
    position_only = typed("position_only", (bool,), "true or false", False)
    samples = typed("samples", (int,), f"an integer in 1..{MAX_SAMPLES}", 100)
    seed = typed("seed", (int,), "an integer in 0..2**64-1", 0)
    executor = typed("executor", (str,), "'inprocess', 'process' or 'ray'", "inprocess")
    workers = typed("workers", (int,), f"an integer in 1..{MAX_WORKERS}")
    ray_address = typed("ray_address", (str,), "a string")
    grid = typed("grid", (dict,), "a table of parameter = [values]", {})
    directions = typed("directions", (dict,), "a table of name = [x, y, z]")
    locked = spec.get("locked_joints")
    if locked is not None and not (
        (isinstance(locked, list) and all(isinstance(n, str) for n in locked))
        or (isinstance(locked, dict) and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in locked.values()))
    ):
        raise OptionError(f"{spec_file}: 'locked_joints' must be a list of joint names or a table of name = value")
    if not 0 < samples <= MAX_SAMPLES:
        raise OptionError(f"{spec_file}: 'samples' must be an integer in 1..{MAX_SAMPLES}, got {samples}")
    if not 0 <= seed < 2**64:
        raise OptionError(f"{spec_file}: 'seed' must be an integer in 0..2**64-1, got {seed}")
    if workers is not None and not 1 <= workers <= MAX_WORKERS:
        raise OptionError(f"{spec_file}: 'workers' must be an integer in 1..{MAX_WORKERS}, got {workers}")
    if directions is not None:
        for name, u in directions.items():
            if not (isinstance(u, list) and len(u) == 3 and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in u)):
                raise OptionError(f"{spec_file}: direction '{name}' must be three numbers, got {u!r:.60}")
    robot = (spec_file.parent / spec["robot"]).resolve()
    model = _load_robot(robot, floating_base=floating, planar_base=planar, locked_joints=locked, keep_joints=keep)
    grid = dict(grid)
    table = run(
        model, spec["frame"], spec["split"], grid or None,
        samples=samples, seed=seed, position_only=position_only, directions=directions,
        executor=executor, workers=workers, ray_address=ray_address, progress=progress,
    )
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    pq.write_table(table, out / "study.parquet")
    summary = summarize(table, list(grid))
    summary.update(robot=str(robot), frame=spec["frame"], split=spec["split"], rows=table.num_rows,
                   samples=samples, seed=seed, grid=grid)
    summary["plots"] = _plots(table, list(grid), out)
    (out / "summary.json").write_text(json.dumps(summary, indent=2, default=float) + "\n")
    return summary


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m opspace.study SPEC.toml --out DIR`` (what ``opspace study`` runs)."""
    import argparse

    ap = argparse.ArgumentParser(prog="opspace study", description="Run a design study from a TOML spec.")
    ap.add_argument("spec")
    ap.add_argument("--out", default="study-output")
    ap.add_argument("--progress", action="store_true")
    args = ap.parse_args(argv)
    import warnings

    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            s = run_spec(args.spec, args.out, progress=args.progress)
    except (Error, ValueError, TypeError, OSError, RecursionError, MemoryError) as e:
        msg = " ".join(str(e).split()) or type(e).__name__
        print(f"opspace: error: {msg}", file=sys.stderr)
        return 1
    for w in caught:
        print(f"opspace: warning: {' '.join(str(w.message).split())}", file=sys.stderr)

    def num(x: Any) -> str:
        return "n/a" if x is None else f"{x:.4f}"

    lines = [f"{s['rows']} rows ({len(s['designs'])} designs) → {args.out}/study.parquet, summary.json"
             + (f", {', '.join(s['plots'])}" if s["plots"] else "")]
    for d in s["designs"]:
        params = ", ".join(f"{k}={d[k]}" for k in s["grid"])
        lines.append(f"  design {d['design']} ({params}): smallest ratio min {num(d['min_ratio_min'])}, "
                     f"mean {num(d['min_ratio_mean'])}; {d['singular']} singular")
    return report(lines)


if __name__ == "__main__":
    sys.exit(main())

