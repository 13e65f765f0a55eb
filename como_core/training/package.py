"""Package trained checkpoints as the embedded default: model-only, float16 safetensors + JSON.

    como package-default --decoder artifacts/decoder/best --generator artifacts/generator/best
    como package-default --decoder artifacts/decoder/best        # the decoder alone
    como package-default --generator artifacts/generator/best      # only the generator

Float16 halves the files (the default must stay small in the repository); models load back
into float32. ``check_half_precision`` measures what the rounding costs and refuses a package
that changes the decoded motion by more than a millimetre.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..models.checkpoint import read_checkpoint, save_half
from ..models.decoder import load_decoder
from ..models.generator import load_generator

MAX_HALF_ERROR_M = 1e-3


def check_half_precision(decoder_path: Path, packaged_path: Path, grid: np.ndarray) -> float:
    """Max joint difference (m) between the full and the float16 network on one grid (before
    conform_turns, whose level tests would turn a rounding difference into a step)."""
    full, half = load_decoder(decoder_path), load_decoder(packaged_path)
    return float(np.abs(full.decode_levels(grid, conform=False) - half.decode_levels(grid, conform=False)).max())


def package_default(decoder: str | Path | None, generator: str | Path | None, out_dir: str | Path,
                    sample_grid: np.ndarray | None = None, train_levels: np.ndarray | None = None) -> dict:
    """Write the given checkpoints (either may be None: that file is left as it is) as float16
    ``<out>/decoder`` and ``<out>/generator``; a decoder is checked on ``sample_grid``. With
    ``train_levels`` (the training split's grids) the generator carries the keyword states' code
    profiles (keyword_states.state_profiles) in its JSON."""
    if decoder is None and generator is None:
        raise ValueError("nothing to package: give a decoder, a generator or both")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    error = None
    if decoder is not None:
        dec_meta, _ = read_checkpoint(decoder)
        save_half(load_decoder(decoder), dec_meta, out / "decoder")
        assert sample_grid is not None, "a decoder is checked on sample_grid: give one"
        error = check_half_precision(Path(decoder), out / "decoder", sample_grid)
        if error > MAX_HALF_ERROR_M:
            raise ValueError(f"float16 changes the decoded joints by {error * 1000:.2f} mm (limit "
                             f"{MAX_HALF_ERROR_M * 1000:.0f} mm): package in float32 instead")
    if generator is not None:
        gen_meta, _ = read_checkpoint(generator)
        if train_levels is not None:
            from ..codebook import codebook_named
            from ..keyword_states import state_profiles

            book = codebook_named(gen_meta["config"].get("codebook", "paper"))
            gen_meta["keyword_profiles"] = state_profiles(train_levels, book)
        save_half(load_generator(generator), gen_meta, out / "generator")
    written = [n for n, p in (("decoder", decoder), ("generator", generator)) if p is not None]
    sizes = {f"{n}.safetensors": (out / f"{n}.safetensors").stat().st_size for n in written}
    return {"half_precision_error_mm": None if error is None else error * 1000, "sizes": sizes}
