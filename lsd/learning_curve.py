"""The learning curve of a CVAE training: training and held-out reconstruction and KL per logged step.

Reads the ``history`` of ``training.json`` (:func:`lsd.train.train_model`): ``train_eval_recon`` /
``train_eval_kl`` (a fixed subset of the training rows) against ``val_recon`` / ``val_kl`` (the
held-out problems), both measured the same way, so memorization shows as the held-out curve
leaving the training one. A vertical line marks early stopping's best step when there is one.
Drawn on a plain :class:`matplotlib.figure.Figure` (no pyplot, no backend change).

Example:
    >>> import tempfile, os
    >>> from lsd.learning_curve import plot_learning_curve
    >>> history = [{"step": s, "train_eval_recon": 1 / s, "val_recon": 2 / s, "train_eval_kl": 3.0,
    ...             "val_kl": 3.5} for s in (10, 20, 30)]
    >>> with tempfile.TemporaryDirectory() as d:
    ...     _ = plot_learning_curve(history, os.path.join(d, "curve.png"), best_step=20)
    ...     os.path.getsize(os.path.join(d, "curve.png")) > 1000
    True
"""

from __future__ import annotations

import io
import math

import numpy as np
from matplotlib.figure import Figure

from planners.core.files import atomic_write_bytes

__all__ = ["CURVES", "plot_learning_curve"]

#: (panel title, [(history key, label)]) of each panel
CURVES = (
    ("reconstruction", [("train_eval_recon", "training rows"), ("val_recon", "held-out problems"),
                        ("train_recon", "training batches (running mean)")]),
    ("KL", [("train_eval_kl", "training rows"), ("val_kl", "held-out problems"),
            ("train_kl", "training batches (running mean)")]),
)


def plot_learning_curve(history: list[dict], out=None, title: str | None = None,
                        best_step: int | None = None) -> Figure:
    """Reconstruction and KL against the step (log scale), written to ``out`` if given.

    Args:
        history: the logged entries (each a dict with ``step`` and metric keys; missing keys are skipped).
        out: a PNG path (written atomically), or None.
        title: the figure's title.
        best_step: early stopping's best step (a dashed vertical line), or None.
    """
    fig = Figure(figsize=(10, 4), dpi=100)
    axes = fig.subplots(1, 2)
    steps = np.array([e["step"] for e in history], dtype=float)
    styles = {"train_eval": "-", "val": "-", "train": ":"}
    for ax, (name, curves) in zip(axes, CURVES):
        for i, (key, label) in enumerate(curves):
            values = np.array([e.get(key) if e.get(key) is not None else math.nan for e in history], dtype=float)
            keep = np.isfinite(values) & (values > 0)
            if keep.any():
                ax.plot(steps[keep], values[keep], styles[key.rsplit("_", 1)[0]], color=f"C{i}", label=label,
                        lw=1.5 if i < 2 else 1.0)
        if ax.has_data():
            ax.set_yscale("log")
            ax.legend(fontsize=8)
        else:
            ax.text(0.5, 0.5, "no logged evaluation", ha="center", va="center", transform=ax.transAxes)
        if best_step is not None:
            ax.axvline(best_step, color="k", ls="--", lw=1, alpha=0.6)
        ax.set_title(name)
        ax.set_xlabel("step")
        ax.grid(alpha=0.3)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    if out is not None:  # written whole or not at all
        buf = io.BytesIO()
        fig.savefig(buf, format="png")
        atomic_write_bytes(out, buf.getvalue())
    return fig
