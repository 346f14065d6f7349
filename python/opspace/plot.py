"""Optional plotting helpers (``pip install opspace[plot]`` for matplotlib).

>>> import opspace, opspace.plot
>>> m = opspace.Model.from_urdf("robots/spatial_9dof.urdf")
>>> r = opspace.MacroMini(m, "tool", "mini_joint1").analyze(m.mid_range())
>>> fig = opspace.plot.inertia_ellipsoids(r)          # doctest: +SKIP

The module also renders the CSV time series that ``opspace simulate`` and ``opspace
demo`` write: ``python -m opspace.plot DIR`` writes ``NAME.png`` next to every
``NAME.csv`` in ``DIR``. It needs only numpy and matplotlib (the command line runs this
file's source with whichever Python has them), so nothing here imports the compiled
extension.
"""

from __future__ import annotations

import glob
import os
import sys
from typing import TYPE_CHECKING, Any, Iterable, Sequence

import numpy as np

if TYPE_CHECKING:  # the module runs without the package too (see above)
    from opspace.types import Scenario


def _plt() -> Any:
    try:
        import matplotlib.pyplot as plt
    except ImportError as e:  # pragma: no cover - exercised only without matplotlib
        raise ImportError("opspace.plot needs matplotlib: pip install 'opspace[plot]'") from e
    return plt


def ellipsoid_axes(block: Any, scale: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """The inertia ellipsoid of a symmetric 3×3 block of Λ, opspace's one convention
    (here and in :mod:`opspace.viz`): its principal axes are the eigenvectors of Λ and
    each semi-axis is ``scale · λᵢ`` — the values of Rust's ``Ellipsoid`` and of
    ``Model.inertia_ellipsoid``: ``λᵢ = uᵀΛu`` is the mass felt moving the point along the
    axis with the other task coordinates held (kg); the mass a push meets,
    ``1/(uᵀΛ⁻¹u)``, equals it only when the block is the whole Λ (a position task). Returns ``(semi_axes (3,), axes (3, 3))``: semi-axes
    largest first, the matching unit axes as the columns of a rotation matrix."""
    try:  # the package's errors; plain ValueErrors where this file runs on its own
        from opspace import DimensionError, OptionError
    except ImportError:  # pragma: no cover
        DimensionError = OptionError = ValueError  # type: ignore[misc,assignment]

    b = np.asarray(block, dtype=float)
    if b.shape != (3, 3):
        raise DimensionError(f"the ellipsoid's block must be 3×3, got shape {b.shape}")
    if not np.all(np.isfinite(b)):
        raise OptionError("the ellipsoid's block has a non-finite entry")
    if np.abs(b - b.T).max() > 1e-9 * max(np.abs(b).max(), 1e-300):
        raise OptionError("the ellipsoid's block is not symmetric (a block of Λ is)")
    if not (np.isfinite(scale) and scale > 0):
        raise OptionError(f"the ellipsoid's scale must be finite and positive, got {scale}")
    w, v = np.linalg.eigh(b)
    order = np.argsort(w)[::-1]
    w, v = w[order], v[:, order]
    if np.linalg.det(v) < 0:
        v[:, 2] = -v[:, 2]
    return scale * np.maximum(w, 0.0), v


def ellipsoid_points(block: np.ndarray, n: int = 24, scale: float = 1.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Surface points of the inertia ellipsoid of a 3×3 block (:func:`ellipsoid_axes`:
    semi-axes ``scale · λᵢ`` along the eigenvectors of Λ, in kg at ``scale = 1``)."""
    half, axes = ellipsoid_axes(block, scale)
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, n), np.linspace(0, np.pi, n))
    sphere = np.stack([np.cos(u) * np.sin(v), np.sin(u) * np.sin(v), np.cos(v)])
    pts = np.einsum("ij,j,jkl->ikl", axes, half, sphere)
    return pts[0], pts[1], pts[2]


def inertia_ellipsoids(result: Any, ax: Any = None) -> Any:
    """The translational inertia ellipsoid of the whole system (Λ_O) against the mini's
    alone (ΩΛ_m(O)Ωᵀ), from a ``MacroMiniResult``: semi-axes the effective masses along
    the principal axes, in kg (:func:`ellipsoid_axes`). Returns the figure."""
    plt = _plt()
    if ax is None:
        fig = plt.figure()
        ax = fig.add_subplot(projection="3d")
    else:
        fig = ax.figure
    for block, label, color in [
        (result.lambda_m_world[:3, :3], "mini alone", "tab:orange"),
        (result.lambda_o[:3, :3], "macro + mini", "tab:blue"),
    ]:
        x, y, z = ellipsoid_points(block)
        ax.plot_wireframe(x, y, z, color=color, linewidth=0.5, label=label)
    ax.set_xlabel("x (kg)")
    ax.set_ylabel("y (kg)")
    ax.set_zlabel("z (kg)")
    ax.legend()
    return fig


def scenario(result: "Scenario", keys: Iterable[str] = ("task_error", "mid_range")) -> Any:
    """The time series of a testbed scenario's runs, one panel per key. Returns the figure."""
    plt = _plt()
    keys = list(keys)
    fig, axes = plt.subplots(len(keys), 1, sharex=True, squeeze=False)
    for ax, key in zip(axes[:, 0], keys):
        for label, run in result["runs"].items():
            ax.plot(run["t"], run[key], label=label)
        ax.set_ylabel(key)
        ax.legend()
    axes[-1, 0].set_xlabel("t (s)")
    fig.suptitle(result.get("name", ""))
    return fig


def scenario_csv(path: str) -> Any:
    """The position error and the mini's distance to mid-range of one CSV time series
    written by the command line (columns ``t, …, task_error, mid_range``). Returns the
    figure."""
    plt = _plt()
    with open(path) as f:
        head = f.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    col = {name: i for i, name in enumerate(head)}
    fig, axes = plt.subplots(2, 1, sharex=True)
    axes[0].plot(data[:, 0], 1e3 * data[:, col["task_error"]])
    axes[0].set_ylabel("position error (mm)")
    axes[1].plot(data[:, 0], data[:, col["mid_range"]])
    axes[1].axhline(1.0, color="k", lw=0.5)
    axes[1].set_ylabel("mini distance to mid-range")
    axes[1].set_xlabel("t (s)")
    fig.suptitle(os.path.basename(path)[:-4])
    return fig


def main(argv: Sequence[str]) -> int:
    """``python -m opspace.plot DIR``: a PNG next to every CSV time series in ``DIR``."""
    if len(argv) != 1:
        print("usage: python -m opspace.plot DIR", file=sys.stderr)
        return 2
    import matplotlib

    matplotlib.use("Agg")
    plt = _plt()
    for path in sorted(glob.glob(os.path.join(argv[0], "*.csv"))):
        fig = scenario_csv(path)
        fig.savefig(path[:-4] + ".png", dpi=90)
        plt.close(fig)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
