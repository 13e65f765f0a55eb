"""The models, loaded once and off the UI thread.

Importing torch and reading the decoder takes about a second; the text encoder several more.
The hub starts both on its own thread at once, so the studio draws its first frame while they
load, and every caller that needs a model waits only for the part it needs.
"""

from __future__ import annotations

import gc
import json
import threading
import time
from concurrent.futures import Future
from pathlib import Path

import numpy as np

from como_core.codebook import codebook_named
from como_core.errors import CheckpointError
from como_core.paths import MODELS

from .jobs import JobQueue


def default_model_dir() -> Path:
    return MODELS


def decoder_codebook_name(model_dir: str | Path) -> str:
    """The codebook the decoder reads, from its JSON (no torch needed)."""
    path = Path(model_dir) / "decoder.json"
    try:
        return json.loads(path.read_text())["config"].get("codebook", "paper")
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
        raise CheckpointError(f"{path}: cannot read the decoder's codebook ({exc})") from None


def _freeze_heap() -> None:
    """Exclude what is loaded so far (torch, the models, the UI) from the cyclic garbage
    collector: a full collection over that heap stalls every thread, the UI's included, for
    100-250 ms, and none of it is garbage."""
    gc.collect()
    gc.freeze()


class ModelHub:
    """Futures for the decoder and for the generator with its text encoder."""

    def __init__(self, model_dir: str | Path | None = None, threads: int = 1):
        self.model_dir = Path(model_dir or default_model_dir())
        self.codebook_name = decoder_codebook_name(self.model_dir)
        self.threads = threads

        self._pool = JobQueue("models")      # a daemon worker: quitting never waits for a load
        self._lock = threading.RLock()      # generation_future takes it, then decoder_future
        self._decoder: Future | None = None
        self._generation: Future | None = None
        self.timings: dict[str, float] = {}
        # scipy asks sys.modules whether torch is there; while torch is half imported on the
        # model thread that check fails, so file readers (scipy rotations) wait for the import.
        self.torch_imported = threading.Event()

    def start(self) -> None:
        """Begin loading everything in the background (idempotent)."""
        self.decoder_future()
        self.generation_future()

    def wait_for_torch(self) -> None:
        """Returns once torch is imported (at once when the hub was never started)."""
        with self._lock:
            started = self._decoder is not None
        if started:
            self.torch_imported.wait()

    def decoder_future(self) -> Future:
        with self._lock:
            if self._decoder is None:
                self._decoder = self._pool.submit_future(self._load_decoder)
            return self._decoder

    def generation_future(self) -> Future:
        with self._lock:
            if self._generation is None:
                self.decoder_future()
                self._generation = self._pool.submit_future(self._load_generation)
            return self._generation

    def decoder(self, timeout: float | None = None):
        return self.decoder_future().result(timeout)

    def generation(self, timeout: float | None = None):
        """generation.MotionModels with a warmed-up text encoder."""
        return self.generation_future().result(timeout)

    def status(self) -> dict[str, str]:
        """'loading' / 'ready' / 'failed: why' per part, for the status bar."""
        def state(f: Future | None) -> str:
            if f is None:
                return "not started"
            if not f.done():
                return "loading"
            if f.cancelled():                   # the session closed before it started
                return "cancelled"
            return "ready" if f.exception() is None else f"failed: {f.exception()}"
        return {"decoder": state(self._decoder), "generator": state(self._generation)}

    def _load_decoder(self):
        t = time.perf_counter()
        try:
            import torch
        finally:
            self.torch_imported.set()
        self.timings["torch_import_s"] = time.perf_counter() - t
        from como_core.models.decoder import load_decoder

        torch.set_num_threads(self.threads)
        decoder = load_decoder(self.model_dir / "decoder")
        decoder.decode_levels(np.zeros((4, decoder.config.num_categories), np.int64))  # first call's setup
        self.timings["decoder_s"] = time.perf_counter() - t
        self._warm_editing()
        _freeze_heap()
        return decoder

    def _warm_editing(self) -> None:
        """Read the pose bank and build the interpreter now rather than on the first instruction;
        the interpreter's meaning matcher (MiniLM) loads in a thread of its own."""
        from como_core.editing.grid.posebank import bank_for
        from como_core.editing.interpret.interpreter import warm

        codebook = codebook_named(self.codebook_name)
        bank_for(codebook)
        warm(codebook, wait=False)

    def _load_generation(self):
        t = time.perf_counter()
        from como_core.generation import load_models
        from como_core.models.text_encoder import make_text_encoder

        encoder = make_text_encoder()
        encoder.encode(["a person stands still"])     # loads the sentence model now, not on first use
        # with the generator's keyword profiles (without them a keyword named no state)
        models = load_models(self.model_dir, encoder, decoder=self.decoder())
        self.timings["generator_s"] = time.perf_counter() - t
        _freeze_heap()
        return models

    def shutdown(self) -> None:
        self._pool.close()
