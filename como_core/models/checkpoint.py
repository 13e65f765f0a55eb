"""Checkpoints as a pair: ``<stem>.safetensors`` (tensors only) + ``<stem>.json`` (config, state).

Both files are written atomically (safetensors first). A random token stored in both ties them
together, so a pair mixed from two saves, a missing half, an unreadable file or tensors that do
not fit the config each give a clear ``CheckpointError`` instead of a half-loaded model. Nothing
is unpickled: optimizer state is flattened into named tensors plus JSON.
"""

from __future__ import annotations

import copy
import json
import secrets
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

import torch

from ..atomic import atomic_path, write_text_atomic
from ..errors import CheckpointError  # noqa: F401  (raised here, re-exported)

M = TypeVar("M", bound=torch.nn.Module)

FORMAT = "como-checkpoint"
VERSION = 1
# what a model-only (packaged) checkpoint keeps of a training checkpoint's description
PACKAGED_META = ("kind", "config", "train", "step", "best", "metrics", "data", "length_head",
                 "keyword_profiles")


def checkpoint_stem(path: str | Path) -> Path:
    """'dir/best', 'dir/best.json' or 'dir/best.safetensors' → Path('dir/best')."""
    path = Path(path)
    return path.with_suffix("") if path.suffix in (".json", ".safetensors") else path


def _flatten_optimizer(optimizer: torch.optim.Optimizer) -> tuple[dict, dict]:
    sd = optimizer.state_dict()
    tensors, scalars = {}, {}
    for index, state in sd["state"].items():
        for key, value in state.items():
            if torch.is_tensor(value):
                tensors[f"optim.{index}.{key}"] = value.detach().cpu().contiguous()
            else:
                scalars[f"{index}.{key}"] = value
    return tensors, {"param_groups": sd["param_groups"], "scalars": scalars}


def save_checkpoint(path: str | Path, model: torch.nn.Module, meta: dict,
                    optimizer: torch.optim.Optimizer | None = None,
                    state: dict[str, torch.Tensor] | None = None) -> Path:
    """Write model (and optimizer) tensors and ``meta`` (JSON-able; holds "config"); ``state``
    adds tensors named ``state.<key>`` (a trainer's random-generator state), which loading a
    model ignores."""
    from safetensors.torch import save_file

    stem = checkpoint_stem(path)
    stem.parent.mkdir(parents=True, exist_ok=True)
    token = secrets.token_hex(8)
    tensors = {f"model.{k}": v.detach().cpu().contiguous() for k, v in model.state_dict().items()}
    info = dict(meta, format=FORMAT, version=VERSION, token=token)
    if optimizer is not None:
        opt_tensors, info["optimizer"] = _flatten_optimizer(optimizer)
        tensors.update(opt_tensors)
    tensors.update({f"state.{k}": v.detach().cpu().contiguous() for k, v in (state or {}).items()})
    with atomic_path(stem.with_suffix(".safetensors")) as tmp:
        save_file(tensors, tmp, metadata={"format": FORMAT, "token": token})
    write_text_atomic(stem.with_suffix(".json"), json.dumps(info, indent=1))
    return stem


def read_checkpoint(path: str | Path) -> tuple[dict, dict[str, torch.Tensor]]:
    """(meta, tensors) of a checkpoint pair, checked for presence, format and pairing."""
    from safetensors import safe_open

    stem = checkpoint_stem(path)
    weights, config = stem.with_suffix(".safetensors"), stem.with_suffix(".json")
    for f in (weights, config):
        if not f.is_file():
            raise CheckpointError(f"{f}: missing (a checkpoint is a .safetensors + .json pair)")
    try:
        meta = json.loads(config.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise CheckpointError(f"{config}: not readable JSON ({exc})") from None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT or "config" not in meta:
        raise CheckpointError(f"{config}: not a CoMo checkpoint description")
    try:
        with safe_open(str(weights), framework="pt") as fh:
            token = (fh.metadata() or {}).get("token")
            tensors = {k: fh.get_tensor(k) for k in fh.keys()}
    except Exception as exc:  # safetensors raises its own error types for corrupt files
        raise CheckpointError(f"{weights}: not a readable safetensors file ({exc})") from None
    if token != meta.get("token"):
        raise CheckpointError(f"{weights} and {config} come from different saves")
    return meta, tensors


def load_model(path: str | Path, build: Callable[[dict], M], device: str | torch.device = "cpu") -> M:
    """build(meta["config"]) and fill it with the checkpoint's weights (strictly)."""
    meta, tensors = read_checkpoint(path)
    try:
        model = build(meta["config"])
    except (TypeError, ValueError) as exc:
        raise CheckpointError(f"{checkpoint_stem(path)}.json: config does not build a model "
                              f"({exc})") from None
    load_weights(model, tensors, path)
    model.to(device).eval()             # in place: Module.to returns the same module
    return model


def load_weights(model: torch.nn.Module, tensors: dict[str, torch.Tensor], path="checkpoint") -> None:
    state = {k[len("model."):]: v for k, v in tensors.items() if k.startswith("model.")}
    try:
        model.load_state_dict(state, strict=True)
    except RuntimeError as exc:
        first = str(exc).strip().splitlines()
        raise CheckpointError(f"{path}: weights do not match the model ({' '.join(first[:3])})") from None


def load_optimizer(optimizer: torch.optim.Optimizer, meta: dict,
                   tensors: dict[str, torch.Tensor]) -> None:
    info = meta.get("optimizer")
    if info is None:
        raise CheckpointError("the checkpoint holds no optimizer state")
    state: dict[int, dict] = {}
    for name, value in tensors.items():
        if name.startswith("optim."):
            _, index, key = name.split(".", 2)
            state.setdefault(int(index), {})[key] = value
    for name, value in info["scalars"].items():
        index, key = name.split(".", 1)
        state.setdefault(int(index), {})[key] = value
    groups = [dict(g, betas=tuple(g["betas"])) if "betas" in g else g for g in info["param_groups"]]
    optimizer.load_state_dict({"state": state, "param_groups": groups})


def save_half(model: torch.nn.Module, meta: dict, path: str | Path) -> Path:
    """Write ``model`` as a model-only float16 checkpoint (the packaged defaults): parameters
    halved, buffers (normalization statistics, code offsets) as they are; loads back as float32."""
    half = copy.deepcopy(model)
    for p in half.parameters():
        p.data = p.data.half()
    keep = {k: meta[k] for k in PACKAGED_META if k in meta}
    return save_checkpoint(path, half, {**keep, "dtype": "float16"})
