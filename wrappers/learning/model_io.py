"""Saving and loading trained CVAEs: safetensors weights + a JSON description.

A model directory holds two files:

* ``model.safetensors`` — every tensor of the model's ``state_dict`` (weights
  and the normalisation buffers ``x_mean``, ``x_std``, ``y_mean``, ``y_std``);
* ``config.json`` — ``format`` (``"lsd-cvae"``), ``format_version``,
  ``architecture`` (:meth:`CVAE.get_config`), ``env_id`` and
  ``data_manifest_hash`` (taken from ``metadata`` when present, else null),
  ``metadata`` (everything given), and ``tensors`` (file name and sha256 of the
  weights, so a weights file from another save or a damaged one is caught).

Both are written to a temporary file and moved into place with ``os.replace``;
the weights go first, so an interrupted save leaves either the old pair or a
pair whose hash mismatch :func:`load_model` reports. Nothing is pickled and
nothing is read with ``torch.load``.

:func:`load_model` compares the tensor names, shapes and dtypes in the
safetensors header with those the architecture implies before it builds the
model, and refuses a model that cannot sample: a tensor with NaN or inf, a
normalisation std (``x_std``, ``y_std``) that is not positive, or weights whose
decoder (or encoder) output, for a few standard-normal latents at the training
mean's condition, is not finite or lies more than :data:`DECODE_BOUND`
standard deviations from the training mean.

Example:
    >>> import tempfile, numpy as np, torch
    >>> from wrappers.learning.cvae import CVAE
    >>> from wrappers.learning.model_io import save_model, load_model
    >>> _ = torch.manual_seed(0)
    >>> model = CVAE(x_dim=2, y_dim=1, latent_dim=2, hidden=(8,))
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     _ = save_model(model, tmp, {"env_id": "lsd/NarrowPassage-v0"})
    ...     again, config = load_model(tmp)
    >>> config["env_id"], bool(np.array_equal(again.sample_numpy([0.0], 4, rng=0), model.sample_numpy([0.0], 4, rng=0)))
    ('lsd/NarrowPassage-v0', True)
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import struct
from pathlib import Path
from typing import Any

import numpy as np

from planners.core.files import atomic_write_bytes
from planners.core.validation import parse_json
from planners.errors import InvalidInput, MissingDependency, ModelFileError

try:
    import torch
    from safetensors import SafetensorError
    from safetensors.torch import load as _st_load
    from safetensors.torch import save as _st_save
except ImportError as err:  # pragma: no cover - exercised only without the extra
    raise MissingDependency(getattr(err, "name", None) or "safetensors", "learn", "wrappers.learning.model_io") from None

from wrappers.learning.cvae import CVAE

__all__ = ["save_model", "load_model", "check_samples", "read_condition_range", "tensor_header", "FORMAT",
           "FORMAT_VERSION", "MODEL_FILE",
           "CONFIG_FILE", "DECODE_BOUND"]

FORMAT = "lsd-cvae"
FORMAT_VERSION = 1
MODEL_FILE = "model.safetensors"
CONFIG_FILE = "config.json"
_REQUIRED = ("format", "format_version", "architecture", "tensors")
#: A loaded model's decoded states must lie within this many training standard deviations of the training mean.
DECODE_BOUND = 1e6
#: Latent rows decoded (and encoded) by the load-time check.
_CHECK_ROWS = 16
_FLOAT_DTYPES = {"F16", "BF16", "F32", "F64"}


def tensors_to_bytes(tensors: dict[str, torch.Tensor]) -> bytes:
    """safetensors bytes of contiguous CPU copies of ``tensors``."""
    return _st_save({k: v.detach().cpu().contiguous() for k, v in tensors.items()})


def tensors_from_bytes(data: bytes, path: str | os.PathLike) -> dict[str, torch.Tensor]:
    """Parse safetensors bytes; any failure is a :class:`ModelFileError` naming ``path``."""
    try:
        return _st_load(data)
    except (SafetensorError, ValueError, RuntimeError, OSError) as err:
        raise ModelFileError(f"{path}: not a readable safetensors file ({err})") from None


def tensor_header(data: bytes, path: str | os.PathLike) -> dict[str, tuple[str, tuple[int, ...]]]:
    """``{name: (dtype, shape)}`` from the JSON header of safetensors bytes, without reading any tensor.

    Raises:
        ModelFileError: naming ``path``, when the header is not a safetensors header.
    """
    bad = f"{path}: not a readable safetensors file"
    if len(data) < 8:
        raise ModelFileError(f"{bad} ({len(data)} bytes, shorter than the 8-byte header length)")
    (size,) = struct.unpack("<Q", data[:8])
    if size > len(data) - 8:
        raise ModelFileError(f"{bad} (the header length {size} runs past the end of the file)")
    try:
        header = json.loads(data[8 : 8 + size].decode("utf-8"))
    except (UnicodeDecodeError, ValueError, RecursionError) as err:
        raise ModelFileError(f"{bad} (the header is not JSON: {err})") from None
    if not isinstance(header, dict):
        raise ModelFileError(f"{bad} (the header is not a JSON object)")
    out = {}
    for name, entry in header.items():
        if name == "__metadata__":
            continue
        shape = entry.get("shape") if isinstance(entry, dict) else None
        if (not isinstance(shape, list) or not isinstance(entry.get("dtype"), str)
                or not all(isinstance(n, int) and not isinstance(n, bool) and n >= 0 for n in shape)):
            raise ModelFileError(f"{bad} (tensor {name!r} has no dtype and shape in the header)")
        out[name] = (entry["dtype"], tuple(shape))
    return out


def _check_names(expected: set, given: set, path) -> None:
    """Refuse tensors missing from ``given`` or not in ``expected`` (the first few of each named)."""
    missing, unexpected = sorted(expected - given), sorted(given - expected)
    if missing or unexpected:
        parts = []
        if missing:
            parts.append(f"missing tensors {missing[:5]}")
        if unexpected:
            parts.append(f"unexpected tensors {unexpected[:5]}")
        raise ModelFileError(f"{path}: does not fit the architecture: {'; '.join(parts)}")


def _check_header(header: dict, expected: dict[str, tuple[int, ...]], path) -> None:
    """Names, shapes and float dtypes of the header against the architecture's ``{name: shape}``."""
    _check_names(set(expected), set(header), path)
    for name, shape in expected.items():
        dtype, got = header[name]
        if got != shape:
            raise ModelFileError(f"{path}: tensor '{name}' has shape {got}, the architecture needs {shape}")
        if dtype not in _FLOAT_DTYPES:
            raise ModelFileError(f"{path}: tensor '{name}' has dtype {dtype}, expected a float tensor")


def _json_bytes(obj: Any, field: str) -> bytes:
    try:
        return (json.dumps(obj, indent=2, sort_keys=True, allow_nan=False) + "\n").encode()
    except (TypeError, ValueError) as err:
        raise InvalidInput(field, "JSON-serialisable values (no NaN, no objects)", f"{err}") from None


def save_model(model: CVAE, directory: str | os.PathLike, metadata: dict | None = None) -> Path:
    """Write ``model.safetensors`` and ``config.json`` into ``directory`` (created if needed).

    Args:
        model: the trained model.
        directory: target folder; existing model files there are replaced.
        metadata: JSON-serialisable facts about the model (training config,
            dataset, ...). Its ``env_id`` and ``data_manifest_hash`` entries are
            also recorded at the top level of ``config.json``.

    Returns:
        The directory, as a ``Path``.
    """
    if not isinstance(model, CVAE):
        raise InvalidInput("model", "a wrappers.learning.cvae.CVAE", type(model).__name__)
    metadata = {} if metadata is None else metadata
    if not isinstance(metadata, dict):
        raise InvalidInput("metadata", "a dict", metadata)
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    data = tensors_to_bytes(model.state_dict())
    config = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "architecture": model.get_config(),
        "env_id": metadata.get("env_id"),
        "data_manifest_hash": metadata.get("data_manifest_hash"),
        "metadata": metadata,
        "tensors": {"file": MODEL_FILE, "sha256": hashlib.sha256(data).hexdigest()},
    }
    config_bytes = _json_bytes(config, "metadata")
    atomic_write_bytes(directory / MODEL_FILE, data)
    atomic_write_bytes(directory / CONFIG_FILE, config_bytes)
    return directory


def read_config(directory: str | os.PathLike) -> dict:
    """Parse and check ``config.json`` of a model directory (no weights are read)."""
    path = Path(directory) / CONFIG_FILE
    if not Path(directory).is_dir():
        raise ModelFileError(f"{directory}: no such model directory")
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise ModelFileError(f"{path}: missing (a model directory needs {CONFIG_FILE} and {MODEL_FILE})") from None
    except (OSError, UnicodeDecodeError) as err:
        raise ModelFileError(f"{path}: unreadable ({err})") from None
    try:
        config = parse_json(text, "file")
    except InvalidInput as err:
        raise ModelFileError(f"{path}: not valid JSON ({err})") from None
    if not isinstance(config, dict):
        raise ModelFileError(f"{path}: expected a JSON object, got {type(config).__name__}")
    missing = [key for key in _REQUIRED if key not in config]
    if missing:
        raise ModelFileError(f"{path}: missing field(s) {', '.join(missing)}")
    if config["format"] != FORMAT:
        raise ModelFileError(f"{path}: format is {config['format']!r}, expected {FORMAT!r}")
    if config["format_version"] != FORMAT_VERSION:
        raise ModelFileError(
            f"{path}: format_version is {config['format_version']!r}; this version of lsd reads {FORMAT_VERSION}"
        )
    tensors = config["tensors"]
    if not isinstance(tensors, dict) or not isinstance(tensors.get("sha256"), str):
        raise ModelFileError(f"{path}: field 'tensors' must be an object with a 'sha256' string")
    if not isinstance(config["architecture"], dict):
        raise ModelFileError(f"{path}: field 'architecture' must be an object, got {config['architecture']!r}")
    return config


def load_model(directory: str | os.PathLike, device: str = "cpu") -> tuple[CVAE, dict]:
    """Load a model saved by :func:`save_model`, with safetensors only.

    Args:
        directory: the model folder.
        device: torch device to put the model on.

    Returns:
        ``(model, config)``: the model in eval mode and the parsed ``config.json``.

    Raises:
        ModelFileError: a file is missing or corrupt, a field is missing or
            wrong, the format version is unsupported, or a tensor's name or
            shape does not fit the architecture; the message names the file.
    """
    config = read_config(directory)
    cfg_path = Path(directory) / CONFIG_FILE
    try:
        with torch.device("meta"):  # the shapes the architecture implies, nothing allocated
            shapes = {k: tuple(v.shape) for k, v in CVAE.from_config(config["architecture"]).state_dict().items()}
    except (InvalidInput, TypeError) as err:
        raise ModelFileError(f"{cfg_path}: field 'architecture' is not a valid CVAE configuration ({err})") from None
    name = config["tensors"].get("file", MODEL_FILE)
    if not isinstance(name, str) or Path(name).name != name or name in ("", ".", ".."):
        raise ModelFileError(f"{cfg_path}: field 'tensors.file' must be a file name in the model directory, got {name!r}")
    path = Path(directory) / name
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise ModelFileError(f"{path}: missing (named by {cfg_path})") from None
    except OSError as err:
        raise ModelFileError(f"{path}: unreadable ({err})") from None
    digest = hashlib.sha256(data).hexdigest()
    if digest != config["tensors"]["sha256"]:
        raise ModelFileError(
            f"{path}: sha256 {digest[:16]}... does not match {config['tensors']['sha256'][:16]}... recorded in "
            f"{cfg_path}: the weights are corrupt or come from another save"
        )
    _check_header(tensor_header(data, path), shapes, path)
    tensors = tensors_from_bytes(data, path)
    model = CVAE.from_config(config["architecture"])
    load_state(model, tensors, path)
    model.eval()
    check_samples(model, path)
    model.condition_range = read_condition_range(config, model.y_dim, cfg_path)
    model.condition = _read_condition(config, model, cfg_path)
    model.to(device)
    return model, config


def _read_condition(config: dict, model: CVAE, path) -> dict | None:
    """``metadata.condition`` (:func:`wrappers.obstacle_sets.read_condition`), checked against the model's set encoder."""
    from wrappers.obstacle_sets import read_condition

    meta = config.get("metadata") if isinstance(config.get("metadata"), dict) else {}
    try:
        record = read_condition(meta.get("condition"), model.y_dim)
    except InvalidInput as err:
        raise ModelFileError(f"{path}: {err}") from None
    if record is not None:
        slots = (int(record["max_boxes"]), 2 * int(record["box_dim"]) + 1)
        if model.set_shape != slots:
            raise ModelFileError(f"{path}: field 'metadata.condition' is a set of {slots[0]} boxes of {slots[1]} "
                                 f"values, the architecture's set_shape is {model.set_shape}")
    return record


def read_condition_range(config: dict, y_dim: int, path: str | os.PathLike = "config.json"):
    """The training conditions' per-feature ``(min, max)`` arrays of ``metadata.condition_range``, or None for a
    model that does not record it (trained before it was recorded).

    Raises:
        ModelFileError: naming ``path``, when the record is not two lists of ``y_dim`` finite numbers, min <= max.
    """
    record = (config.get("metadata") or {}).get("condition_range") if isinstance(config.get("metadata"), dict) \
        else None
    if record is None:
        return None
    try:
        low = np.asarray(record["min"], dtype=np.float64)
        high = np.asarray(record["max"], dtype=np.float64)
    except (KeyError, TypeError, ValueError):
        raise ModelFileError(f"{path}: field 'metadata.condition_range' must be {{'min': [...], 'max': [...]}}, "
                             f"got {str(record)[:80]}") from None
    if low.shape != (y_dim,) or high.shape != (y_dim,) or not (np.isfinite(low).all() and np.isfinite(high).all()) \
            or np.any(low > high):
        raise ModelFileError(f"{path}: field 'metadata.condition_range' must hold {y_dim} finite values in 'min' and "
                             f"'max' with min <= max (the model takes {y_dim} conditions), got shapes {low.shape} "
                             f"and {high.shape}")
    return low, high


def check_samples(model: CVAE, path: str | os.PathLike = "the model") -> None:
    """Refuse a model that cannot sample: a normalisation std that is not positive, or a decoder (or
    encoder) whose output for :data:`_CHECK_ROWS` seeded standard-normal latents at the training mean's
    condition is not finite or lies beyond :data:`DECODE_BOUND` standard deviations.

    Raises:
        ModelFileError: naming ``path`` and the tensor (or layer) at fault.
    """
    for name, effect in (("x_std", "the model would draw its states at the training mean"),
                         ("y_std", "the model would divide the condition by it")):
        std = model.get_buffer(name)
        bad = ~(torch.isfinite(std) & (std > 0))
        if bad.any():
            raise ModelFileError(f"{path}: tensor '{name}' holds {int(bad.sum())} of {std.numel()} values that are "
                                 f"not positive (a standard deviation must be > 0), e.g. {float(std[bad][0])}; "
                                 f"{effect}")
    gen = torch.Generator().manual_seed(0)
    with torch.no_grad():
        y = model.y_mean[None, :].expand(_CHECK_ROWS, -1)
        cond = model._cond(y)
        if not torch.isfinite(cond).all():
            raise ModelFileError(f"{path}: the condition network ('grid_encoder') gives NaN or inf at the training "
                                 "mean's condition: its weights are degenerate")
        z = torch.randn((_CHECK_ROWS, model.latent_dim), generator=gen, dtype=cond.dtype)
        x_n = _run_checked(model.decoder, torch.cat([z, cond], dim=1), "decoder", path)
        _run_checked(model.encoder, torch.cat([x_n, cond], dim=1), "encoder", path)
        raw = x_n * model.x_std + model.x_mean
        if not torch.isfinite(raw).all():
            raise ModelFileError(f"{path}: tensors 'x_std' and 'x_mean' turn the decoder's output into NaN or inf "
                                 "(de-normalised states overflow): the model cannot sample")


def _run_checked(net: torch.nn.Sequential, h: torch.Tensor, prefix: str, path) -> torch.Tensor:
    """``net(h)`` layer by layer; the first linear layer whose output is not finite, or the output beyond
    :data:`DECODE_BOUND`, is a :class:`ModelFileError` naming its weight tensor and the magnitude reached."""
    for index, layer in enumerate(net):
        top = float(h.abs().max()) if h.numel() else 0.0
        h = layer(h)
        if not torch.isfinite(h).all():
            scale = float(layer.weight.abs().max()) if isinstance(layer, torch.nn.Linear) else math.nan
            raise ModelFileError(f"{path}: tensor '{prefix}.{index}.weight' (largest magnitude {scale:.3g}) makes "
                                 f"the {prefix}'s output overflow to NaN or inf (its input reached {top:.3g}) for "
                                 "standard-normal latents at the training mean's condition: the weights are degenerate")
    top = float(h.abs().max()) if h.numel() else 0.0
    if prefix == "decoder" and top > DECODE_BOUND:
        last = max(i for i, layer in enumerate(net) if isinstance(layer, torch.nn.Linear))
        raise ModelFileError(f"{path}: the decoder's output reaches {top:.3g} training standard deviations from "
                             f"the training mean (at most {DECODE_BOUND:.0e} expected) for standard-normal latents: "
                             f"the weights (tensor '{prefix}.{last}.weight' and those before it) are degenerate")
    return h


def load_state(model: torch.nn.Module, tensors: dict[str, torch.Tensor], path: str | os.PathLike) -> None:
    """Copy ``tensors`` into ``model`` after checking names, shapes and values.

    Raises:
        ModelFileError: naming ``path`` and the first tensors that do not fit.
    """
    expected = model.state_dict()
    _check_names(set(expected), set(tensors), path)
    for name, ref in expected.items():
        got = tensors[name]
        if tuple(got.shape) != tuple(ref.shape):
            raise ModelFileError(
                f"{path}: tensor '{name}' has shape {tuple(got.shape)}, the architecture needs {tuple(ref.shape)}"
            )
        if not got.is_floating_point():
            raise ModelFileError(f"{path}: tensor '{name}' has dtype {got.dtype}, expected a float tensor")
        if not torch.isfinite(got).all():
            raise ModelFileError(f"{path}: tensor '{name}' holds NaN or inf")
    model.load_state_dict({k: v.to(expected[k].dtype) for k, v in tensors.items()}, strict=True)
