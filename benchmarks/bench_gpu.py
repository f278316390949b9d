"""CVAE training steps/s and decoding samples/s on the CPU against a CUDA device, in one run (issue #16).

Prepared for a session that has a GPU: one short command, every figure from one process.
For each device it trains a CVAE of the shipped Geometric2D shape (x 2-D, condition
125 values, latent 3, hidden 128-128, batch 256) and of the NarrowPassage shape
(x 6-D, condition 133, hidden 512-512) on synthetic rows for ``--steps`` steps
(after a warm-up of 20 steps outside the clock), then decodes ``--batches`` sizes for
one condition through :meth:`wrappers.learning.cvae.CVAE.conditioned` (CUDA timed with
synchronisation). It also runs ``lsd train --device`` end to end on a tiny dataset
(generate → train on the device → load on the CPU → sample), which is what "``--device
cuda`` works end to end" means. Without CUDA only the CPU rows are written and the
report says so.

Usage::

    python benchmarks/bench_gpu.py --out benchmarks/results/gpu.md --json benchmarks/results/gpu.json
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

#: (name, x_dim, y_dim, hidden) of the two shapes measured.
SHAPES = (("geometric2d", 2, 125, (128, 128)), ("narrow_passage", 6, 133, (512, 512)))


def _sync(device: str) -> None:
    import torch

    if device.startswith("cuda"):
        torch.cuda.synchronize()


def train_rate(device: str, x_dim: int, y_dim: int, hidden, steps: int, rows: int = 20_000) -> float:
    """Adam steps per second of :func:`wrappers.learning.training.train_cvae` on ``device`` (warm-up excluded)."""
    from wrappers.learning.training import TrainConfig, train_cvae

    rng = np.random.default_rng(0)
    x, y = rng.random((rows, x_dim)).astype(np.float32), rng.random((rows, y_dim)).astype(np.float32)
    common = dict(batch_size=256, hidden=hidden, val_fraction=0.1, checkpoint_every=None, log_every=10_000,
                  device=device, num_threads=1 if device == "cpu" else None)
    train_cvae(x, y, TrainConfig(steps=20, **common), progress=False)
    _sync(device)
    result = train_cvae(x, y, TrainConfig(steps=steps, **common), progress=False)
    _sync(device)
    return float(result.steps_per_second)


def decode_rate(device: str, x_dim: int, y_dim: int, hidden, n: int, repeats: int = 5) -> float:
    """States per second decoded for one condition (the planners' sampling path) on ``device``."""
    import torch

    from wrappers.learning.cvae import CVAE

    torch.manual_seed(0)
    model = CVAE(x_dim, y_dim, 3, hidden).to(device).eval()
    decoder = model.conditioned(np.zeros(y_dim, dtype=np.float32))
    decoder.sample_numpy(n, rng=0)
    best = np.inf
    for r in range(repeats):
        _sync(device)
        t = time.perf_counter()
        decoder.sample_numpy(n, rng=r)
        _sync(device)
        best = min(best, time.perf_counter() - t)
    return n / best


def end_to_end(device: str) -> dict:
    """``lsd generate`` → ``lsd train --device`` → load on the CPU → learned samples: what happened."""
    from lsd.cli import main
    from wrappers.learning.model_io import load_model

    with tempfile.TemporaryDirectory() as tmp:
        data, model = os.path.join(tmp, "data"), os.path.join(tmp, "model")
        rc_gen = main(["generate", "--env", "lsd/Geometric2D-v0", "--problems", "6", "--out", data, "--samples", "300",
                       "--runs", "1", "--workers", "1", "--no-progress"])
        t = time.perf_counter()
        rc = main(["train", "--env", "lsd/Geometric2D-v0", "--data", data, "--out", model, "--steps", "200",
                   "--hidden", "32", "--device", device, "--no-progress"])
        wall = time.perf_counter() - t
        cvae, _ = load_model(model)
        x = cvae.sample_numpy(np.zeros(cvae.y_dim, dtype=np.float32), n=100, rng=0)
        return {"generate_rc": rc_gen, "train_rc": rc, "train_s": wall, "samples_finite": bool(np.isfinite(x).all()),
                "loaded_on": str(next(cvae.parameters()).device)}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=500)
    parser.add_argument("--batches", type=int, nargs="+", default=[1_000, 100_000, 1_000_000])
    parser.add_argument("--out", default="benchmarks/results/gpu.md")
    parser.add_argument("--json", default=None)
    args = parser.parse_args(argv)

    import torch

    devices = ["cpu"] + (["cuda"] if torch.cuda.is_available() else [])
    gpu = torch.cuda.get_device_name(0) if len(devices) > 1 else None
    rows = []
    for name, x_dim, y_dim, hidden in SHAPES:
        for device in devices:
            row = {"shape": name, "device": device, "train_steps_per_s": train_rate(device, x_dim, y_dim, hidden,
                                                                                  args.steps)}
            for n in args.batches:
                row[f"decode_{n}"] = decode_rate(device, x_dim, y_dim, hidden, n)
            rows.append(row)
            print(row, flush=True)
    e2e = {d: end_to_end(d) for d in devices}
    lines = [f"Command: `python {' '.join(sys.argv)}`", "",
             f"torch {torch.__version__}; CPU: {os.cpu_count()} cores, one torch thread for training on the CPU; "
             f"GPU: {gpu or 'none (CUDA not available: CPU rows only)'}.", "",
             "| shape | device | train steps/s (batch 256) | " + " | ".join(f"decode {n:,} states/s" for n in args.batches)
             + " |", "|---|---|---:|" + "---:|" * len(args.batches)]
    for r in rows:
        lines.append(f"| {r['shape']} | {r['device']} | {r['train_steps_per_s']:.0f} | "
                     + " | ".join(f"{r[f'decode_{n}']:,.0f}" for n in args.batches) + " |")
    lines += ["", "End to end (`lsd generate` → `lsd train --device D` → load on the CPU → sample):", ""]
    lines += [f"- {d}: {json.dumps(v)}" for d, v in e2e.items()]
    text = "\n".join(lines) + "\n"
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(text)
    if args.json:
        Path(args.json).write_text(json.dumps({"gpu": gpu, "rows": rows, "end_to_end": e2e}, indent=1))
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
