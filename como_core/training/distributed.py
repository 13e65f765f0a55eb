"""Data-parallel training under torchrun; a plain single process otherwise.

    torchrun --standalone --nproc_per_node 2 -m app.cli train decoder --steps 6000

torchrun starts N copies of the same trainer and tells each its place through the environment
(RANK, WORLD_SIZE, LOCAL_RANK). Every copy builds the same model from the same seed, samples its
own batches (seed + rank), and DistributedDataParallel averages the gradients in ``backward``, so
the weights stay identical on every rank and one step sees N batches. Rank 0 alone validates,
saves checkpoints, writes the log and shows the progress bar; the others wait for it. A checkpoint
keeps every rank's sampler state, and ``--resume`` loads it on every rank (with another N, ranks
without a saved state start fresh streams). torchrun with N > 1 gives each process one CPU thread
unless ``--threads`` or OMP_NUM_THREADS says otherwise.

Backends: gloo on CPU, nccl when CUDA is available (one GPU per process, by LOCAL_RANK). Without
torchrun nothing here starts a process group and training runs on the CPU exactly as before (use
``--nproc_per_node 1`` to train one process on a GPU).
"""

from __future__ import annotations

import importlib
import os
from contextlib import contextmanager
from dataclasses import dataclass, field
from datetime import timedelta

import torch
import torch.distributed as dist
from torch.nn.parallel import DistributedDataParallel

# rank 0 validates and saves while the others wait in a collective: give it time
WAIT_TIMEOUT = timedelta(hours=1)


@dataclass
class Distributed:
    """This process's place in a torchrun job (rank 0 of 1 when not under torchrun)."""

    rank: int = 0
    world_size: int = 1
    local_rank: int = 0
    device: torch.device = torch.device("cpu")
    owns_group: bool = False    # this object started the process group, so ends it
    wrapped: list = field(default_factory=list, repr=False)   # the DDP wrappers made by wrap

    @property
    def enabled(self) -> bool:
        """Several processes in a live group (torchrun with N = 1 needs no DDP)."""
        return self.world_size > 1 and dist.is_initialized()

    @property
    def is_main(self) -> bool:
        return self.rank == 0

    @classmethod
    def start(cls) -> Distributed:
        """Join the torchrun job this process belongs to, if any."""
        if "RANK" not in os.environ or "WORLD_SIZE" not in os.environ:
            return cls()
        rank, world = int(os.environ["RANK"]), int(os.environ["WORLD_SIZE"])
        local = int(os.environ.get("LOCAL_RANK", 0))
        device = torch.device("cpu")
        if torch.cuda.is_available():
            if local >= torch.cuda.device_count():
                raise RuntimeError(f"process {local} of this machine has no GPU of its own "
                                   f"({torch.cuda.device_count()} visible): start at most that many "
                                   "processes, or train on the CPU with CUDA_VISIBLE_DEVICES=''")
            device = torch.device("cuda", local)
            torch.cuda.set_device(device)
        owns = not dist.is_initialized()
        if owns:
            # DDP imports torch._dynamo, whose import keeps references to an existing group: the
            # group then outlives destroy_process_group, and gloo's threads, still alive at
            # interpreter exit, sometimes abort the process there (SIGABRT). Import it first.
            importlib.import_module("torch._dynamo")
            dist.init_process_group("nccl" if device.type == "cuda" else "gloo",
                                    timeout=WAIT_TIMEOUT)
        return cls(rank, world, local, device, owns)

    def wrap(self, model: torch.nn.Module) -> torch.nn.Module:
        """The model for training steps: DDP (its backward averages gradients over the ranks;
        its construction copies rank 0's weights to all) or the model itself."""
        if not self.enabled:
            return model
        ids = [self.device.index] if self.device.type == "cuda" else None
        self.wrapped.append(DistributedDataParallel(model, device_ids=ids))
        return self.wrapped[-1]

    def mean(self, values: dict[str, float]) -> dict[str, float]:
        """Each value averaged over the ranks (every rank must call this)."""
        if not self.enabled:
            return values
        t = torch.tensor([float(values[k]) for k in values], dtype=torch.float64, device=self.device)
        dist.all_reduce(t)
        return {k: float(v) / self.world_size for k, v in zip(values, t.tolist())}

    def gather(self, obj) -> list:
        """Every rank's ``obj`` (picklable), in rank order, on every rank."""
        if not self.enabled:
            return [obj]
        out = [None] * self.world_size
        dist.all_gather_object(out, obj)
        return out

    def from_main(self, obj):
        """Rank 0's ``obj`` on every rank; the others wait here until rank 0 gets here."""
        if not self.enabled:
            return obj
        box = [obj]
        dist.broadcast_object_list(box, src=0)
        return box[0]

    def barrier(self) -> None:
        if self.enabled:
            dist.barrier(device_ids=[self.device.index] if self.device.type == "cuda" else None)

    @contextmanager
    def main_first(self):
        """Rank 0 runs the block first (e.g. filling a disk cache), then the others do."""
        if not self.is_main:
            self.barrier()
        yield
        if self.is_main:
            self.barrier()

    def close(self) -> None:
        """Let go of the DDP wrappers' hold on the group, then end it (if this object started it).

        destroy_process_group then frees the group itself, joining gloo's threads without the
        GIL. Freed later by a DDP reducer, it would join them holding the GIL, which a thread may
        still need to drop a finished collective's tensors (a deadlock); never freed, the threads
        meet the interpreter's exit and abort the process."""
        for ddp in self.wrapped:
            ddp.reducer = ddp.logger = ddp.process_group = None
        self.wrapped.clear()
        if self.owns_group and dist.is_initialized():
            dist.destroy_process_group()
        self.owns_group = False


def to_device(batch, device: torch.device):
    """A tensor or (nested) tuple of tensors on ``device`` (nothing moves on the CPU)."""
    if isinstance(batch, torch.Tensor):
        return batch.to(device, non_blocking=True)
    return type(batch)(to_device(b, device) for b in batch)
