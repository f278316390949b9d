"""Training checkpoints: safetensors weights and optimizer state plus a JSON record, written atomically.

A checkpoint folder holds ``checkpoint.json`` (step, config, data hash, history,
RNG states, the tensors' file and sha256) and one ``checkpoint-<step>.safetensors``.
Nothing is pickled; a resumed run continues bit for bit (see
:func:`wrappers.learning.training.train_cvae`).
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import torch

from planners.core.files import atomic_write_bytes
from planners.errors import ModelFileError
from wrappers.learning.model_io import load_state, tensors_from_bytes, tensors_to_bytes

__all__ = ["CHECKPOINT_FILE", "CHECKPOINT_VERSION", "read_checkpoint", "restore_checkpoint", "write_checkpoint"]

CHECKPOINT_FILE = "checkpoint.json"
CHECKPOINT_VERSION = 1


def _rng_to_list(state: torch.Tensor) -> list[int]:
    return [int(b) for b in state.numpy().tolist()]


def _rng_from_list(values: list[int]) -> torch.Tensor:
    return torch.tensor(values, dtype=torch.uint8)


def write_checkpoint(out_dir: Path, step: int, model, optimizer, gen, meta: dict,
                     extra_tensors: dict | None = None) -> None:
    """Write the run's state at ``step`` (weights, Adam state, RNG states, ``meta``, and ``extra_tensors`` under
    their own names, e.g. ``best.<name>`` for early stopping's best weights); drop older tensors."""
    tensors = {f"model.{k}": v for k, v in model.state_dict().items()}
    tensors.update(extra_tensors or {})
    scalars: dict[str, dict] = {}
    for idx, state in optimizer.state_dict()["state"].items():
        for key, value in state.items():
            if isinstance(value, torch.Tensor):
                tensors[f"optim.{idx}.{key}"] = value
            else:
                scalars.setdefault(str(idx), {})[key] = value
    data = tensors_to_bytes(tensors)
    name = f"checkpoint-{step:09d}.safetensors"
    atomic_write_bytes(out_dir / name, data)
    record = dict(meta)
    record.update(
        {
            "format": "lsd-cvae-checkpoint",
            "format_version": CHECKPOINT_VERSION,
            "step": step,
            "tensors": {"file": name, "sha256": hashlib.sha256(data).hexdigest()},
            "optimizer_scalars": scalars,
            "generator_state": _rng_to_list(gen.get_state()),
            "torch_rng_state": _rng_to_list(torch.get_rng_state()),
        }
    )
    atomic_write_bytes(out_dir / CHECKPOINT_FILE, (json.dumps(record) + "\n").encode())
    for old in out_dir.glob("checkpoint-*.safetensors"):
        if old.name != name:
            old.unlink(missing_ok=True)


def read_checkpoint(out_dir: Path) -> tuple[dict, dict] | None:
    """The checkpoint record and its tensors (None: no checkpoint); a corrupt one is a :class:`ModelFileError`."""
    path = out_dir / CHECKPOINT_FILE
    if not path.exists():
        return None
    try:
        record = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise ModelFileError(f"{path}: unreadable checkpoint ({err}); delete it to start afresh") from None
    required = ("format_version", "step", "tensors", "config", "data_sha256", "history", "sums",
                "generator_state", "torch_rng_state", "optimizer_scalars")
    missing = [k for k in required if not isinstance(record, dict) or k not in record]
    if missing:
        raise ModelFileError(f"{path}: checkpoint misses field(s) {', '.join(missing)}")
    if record["format_version"] != CHECKPOINT_VERSION:
        raise ModelFileError(
            f"{path}: checkpoint format_version {record['format_version']!r}; this lsd reads {CHECKPOINT_VERSION}"
        )
    tpath = out_dir / str(record["tensors"].get("file"))
    try:
        data = tpath.read_bytes()
    except OSError as err:
        raise ModelFileError(f"{tpath}: checkpoint tensors unreadable ({err})") from None
    if hashlib.sha256(data).hexdigest() != record["tensors"].get("sha256"):
        raise ModelFileError(f"{tpath}: sha256 does not match {path}: the checkpoint tensors are corrupt")
    return record, tensors_from_bytes(data, tpath)


def restore_checkpoint(record: dict, tensors: dict, model, optimizer, gen, path: Path) -> None:
    """Load a checkpoint into the model, the optimizer and the RNGs (bit-exact resumption)."""
    model_t = {k[len("model."):]: v for k, v in tensors.items() if k.startswith("model.")}
    load_state(model, model_t, path)
    state: dict[int, dict] = {}
    for key, value in tensors.items():
        if key.startswith("optim."):
            _, idx, name = key.split(".", 2)
            state.setdefault(int(idx), {})[name] = value
    for idx, extra in record["optimizer_scalars"].items():
        state.setdefault(int(idx), {}).update(extra)
    try:
        optimizer.load_state_dict({"state": state, "param_groups": optimizer.state_dict()["param_groups"]})
        gen.set_state(_rng_from_list(record["generator_state"]))
        torch.set_rng_state(_rng_from_list(record["torch_rng_state"]))
    except (RuntimeError, ValueError, KeyError, TypeError) as err:
        raise ModelFileError(f"{path}: checkpoint state does not fit this run ({err})") from None
