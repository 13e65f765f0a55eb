"""Moved to ``como_core.models.checkpoint`` (inference reads checkpoints without the trainers);
this name stays for code written against it."""

from ..models.checkpoint import (  # noqa: F401
    CheckpointError,
    checkpoint_stem,
    load_model,
    load_optimizer,
    load_weights,
    read_checkpoint,
    save_checkpoint,
    save_half,
)
