"""Convergence figures in the style of the paper: success rate and normalized cost,
against the number of samples and against wall time (median per budget).

RL rollouts (rows with ``n_samples`` = 0, :mod:`lsd.rl`) draw no samples: they
are a dashed level against samples and a star against time.

Lines are means; the success band is ± one standard error, the cost band the
25–75% quantiles over solved problems (normalized cost is >= 1, so a ± std band
would dip below the floor).

Example:
    >>> import tempfile, os
    >>> from lsd.plots import plot_convergence
    >>> rows = [{"problem": p, "sampler": s, "n_samples": n, "success": True, "cost": 1.0 + 1 / n,
    ...          "normalized_cost": 1.0 + 1 / n, "time_s": n * 1e-5} for p in range(3)
    ...         for s in ("uniform", "learned:0.5") for n in (100, 200)]
    >>> with tempfile.TemporaryDirectory() as d:
    ...     fig = plot_convergence(rows, os.path.join(d, "c.png"))
    ...     os.path.getsize(os.path.join(d, "c.png")) > 1000
    True
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure


def _series(rows, sampler):
    ns = sorted({r["n_samples"] for r in rows if r["sampler"] == sampler})
    out = {"n": [], "t": [], "succ": [], "succ_se": [], "cost": [], "cost_lo": [], "cost_hi": []}
    for n in ns:
        rs = [r for r in rows if r["sampler"] == sampler and r["n_samples"] == n]
        succ = np.array([r["success"] for r in rs], dtype=float)
        costs = np.array([r["normalized_cost"] for r in rs if r["success"] and not math.isnan(r["normalized_cost"])])
        out["n"].append(n)
        out["t"].append(float(np.median([r["time_s"] for r in rs])))
        out["succ"].append(succ.mean())
        out["succ_se"].append(math.sqrt(succ.mean() * (1 - succ.mean()) / max(len(succ), 1)))
        out["cost"].append(costs.mean() if costs.size else math.nan)
        out["cost_lo"].append(np.quantile(costs, 0.25) if costs.size else math.nan)
        out["cost_hi"].append(np.quantile(costs, 0.75) if costs.size else math.nan)
    return {k: np.asarray(v, dtype=float) for k, v in out.items()}


def plot_convergence(rows: list[dict], out=None, title: str | None = None) -> Figure:
    """The 2x2 convergence figure (success / normalized cost vs samples / time), written to ``out`` if given.

    Drawn on a plain :class:`matplotlib.figure.Figure`: matplotlib's backend is left
    as it is, and a notebook shows the returned figure.
    """
    samplers = list(dict.fromkeys(r["sampler"] for r in rows))
    fig = Figure(figsize=(10, 7), dpi=100)
    axes = fig.subplots(2, 2)
    for i, s in enumerate(samplers):
        d = _series(rows, s)
        color = f"C{i}"
        if d["n"].size and np.all(d["n"] == 0):  # RL rollouts (N = 0): a level against samples, a point against time
            for row, key in ((0, "succ"), (1, "cost")):
                axes[row, 0].axhline(d[key][0], color=color, ls="--", lw=1.2, label=s)
                axes[row, 1].plot(d["t"], d[key], "*", ms=9, color=color, label=s)
            continue
        for col, x in ((0, d["n"]), (1, d["t"])):
            ax = axes[0, col]
            ax.plot(x, d["succ"], "-o", ms=3, color=color, label=s)
            ax.fill_between(x, np.clip(d["succ"] - d["succ_se"], 0, 1), np.clip(d["succ"] + d["succ_se"], 0, 1),
                            color=color, alpha=0.15)
            ax = axes[1, col]
            if np.isfinite(d["cost"]).any():
                ax.plot(x, d["cost"], "-o", ms=3, color=color, label=s)
                ax.fill_between(x, d["cost_lo"], d["cost_hi"], color=color, alpha=0.15)
    for col, label in ((0, "number of samples"), (1, "median planning time (s)")):
        for row in (0, 1):
            ax = axes[row, col]
            if ax.has_data():
                ax.set_xscale("log")
            else:  # nothing solved: say so instead of an empty log axis (which matplotlib cannot scale)
                ax.text(0.5, 0.5, "no run solved a problem", ha="center", va="center", transform=ax.transAxes)
            ax.grid(alpha=0.3)
        axes[1, col].set_xlabel(label)
    axes[0, 0].set_ylabel("success rate")
    axes[1, 0].set_ylabel("normalized cost (solved)")
    axes[0, 0].set_ylim(-0.02, 1.02)
    axes[0, 1].set_ylim(-0.02, 1.02)
    axes[0, 0].legend(fontsize=8)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    if out is not None:
        fig.savefig(out)
    return fig
