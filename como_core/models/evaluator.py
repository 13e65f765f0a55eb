"""The text-motion evaluator: a motion encoder and a text encoder in one shared embedding space.

The paper scores generation (FID, R-precision, MM-Dist, Diversity, MModality) with Guo et al.'s
feature extractors pretrained on HumanML3D; those weights are not available here, so we train our
own pair on our data in the same spirit: matched text/motion pairs close, mismatched pairs far
(a symmetric contrastive loss, ``contrastive_loss``). Metrics then use Euclidean distances
between the embeddings, exactly as with Guo's extractors.

    motion (B, T, 263) raw features ─ normalize (training Mean/Std, kept as buffers)
      ─ conv k3 + ReLU → (B, C, T) ─ 2 × [conv k4 stride 2 + ReLU] → (B, C, T/4)  (one per code step)
      ─ bidirectional GRU over the T/4 steps (packed: padding is never read)
      ─ both directions' last states (B, 2H) ─ linear → (B, E) ─ unit length
    text: frozen sentence embedding (B, 384, MiniLM) ─ MLP → (B, E) ─ unit length

Padded frames are zeroed after every convolution, so a motion's embedding does not depend on
what else is in its batch (the same as encoding it alone). Embeddings have unit length: distances
lie in [0, 2], so absolute numbers are on another scale than Guo's unnormalized 512-dim ones.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F

from ..features import normalize
from ..units import STEP as FRAMES_PER_STEP
from .checkpoint import load_model


@dataclass
class EvaluatorConfig:
    feature_dim: int = 263        # motion features per frame (HumanML3D SMPL-22)
    text_dim: int = 384           # frozen sentence embedding (MiniLM-L6-v2)
    width: int = 192              # channels of the motion convolutions
    hidden: int = 192             # GRU state per direction
    text_width: int = 384         # hidden width of the text MLP
    embed_dim: int = 128          # the shared embedding space (FID's covariance is E × E)
    max_frames: int = 196         # longest motion scored (HumanML3D's 9.8 s); longer ones are cut
    temperature: float = 0.07     # contrastive softmax temperature on cosine similarities


class MotionEncoder(nn.Module):
    def __init__(self, cfg: EvaluatorConfig):
        super().__init__()
        self.conv_in = nn.Conv1d(cfg.feature_dim, cfg.width, 3, padding=1)
        self.down = nn.ModuleList([nn.Conv1d(cfg.width, cfg.width, 4, stride=2, padding=1)
                                   for _ in range(2)])
        self.gru = nn.GRU(cfg.width, cfg.hidden, batch_first=True, bidirectional=True)
        self.out = nn.Linear(2 * cfg.hidden, cfg.embed_dim)

    def forward(self, x: torch.Tensor, lengths: torch.Tensor) -> torch.Tensor:
        """x (B, T, D) normalized features, T and lengths (B,) multiples of 4 → (B, E)."""
        t = x.shape[1]
        mask = (torch.arange(t, device=x.device)[None] < lengths[:, None])[:, None]   # (B, 1, T)
        h = F.relu(self.conv_in(x.transpose(1, 2))) * mask                           # (B, C, T)
        for conv in self.down:
            mask = mask[..., ::2]
            h = F.relu(conv(h)) * mask                                               # (B, C, T/2), (B, C, T/4)
        steps = (lengths // FRAMES_PER_STEP).clamp(min=1).cpu()
        packed = nn.utils.rnn.pack_padded_sequence(h.transpose(1, 2), steps, batch_first=True,
                                                   enforce_sorted=False)
        _, last = self.gru(packed)                                                   # (2, B, H)
        return self.out(torch.cat([last[0], last[1]], dim=-1))                       # (B, E)


class TextEncoder(nn.Module):
    def __init__(self, cfg: EvaluatorConfig):
        super().__init__()
        self.mlp = nn.Sequential(nn.Linear(cfg.text_dim, cfg.text_width), nn.GELU(),
                                 nn.Linear(cfg.text_width, cfg.text_width), nn.GELU(),
                                 nn.Linear(cfg.text_width, cfg.embed_dim))

    def forward(self, sentence: torch.Tensor) -> torch.Tensor:
        """(B, text_dim) sentence embeddings → (B, E)."""
        return self.mlp(sentence)


class Evaluator(nn.Module):
    mean: torch.Tensor         # (D,) buffers: the training features' Mean/Std
    std: torch.Tensor

    def __init__(self, config: EvaluatorConfig):
        super().__init__()
        self.config = config
        self.motion = MotionEncoder(config)
        self.text = TextEncoder(config)
        self.register_buffer("mean", torch.zeros(config.feature_dim))
        self.register_buffer("std", torch.ones(config.feature_dim))

    def set_normalization(self, mean, std) -> None:
        self.mean.copy_(torch.as_tensor(np.asarray(mean), dtype=torch.float32))
        self.std.copy_(torch.as_tensor(np.asarray(std), dtype=torch.float32))

    def embed_motion(self, features: torch.Tensor, lengths: torch.Tensor) -> torch.Tensor:
        """(B, T, D) raw (not normalized) features, zero-padded past lengths (B,) → (B, E) unit."""
        x = normalize(features, self.mean, self.std)
        x = x * (torch.arange(x.shape[1], device=x.device)[None, :, None] < lengths[:, None, None])
        return F.normalize(self.motion(x, lengths), dim=-1)

    def forward(self, features: torch.Tensor, lengths: torch.Tensor,
                sentence: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Both embeddings of a batch of (motion, text) pairs: a training step calls this, so
        that under torchrun the DDP wrapper sees it."""
        return self.embed_motion(features, lengths), self.embed_text(sentence)

    def embed_text(self, sentence: torch.Tensor) -> torch.Tensor:
        """(B, text_dim) frozen sentence embeddings → (B, E) unit length."""
        return F.normalize(self.text(sentence), dim=-1)

    @torch.inference_mode()
    def encode_motions(self, motions: list[np.ndarray], batch: int = 64) -> np.ndarray:
        """Raw feature arrays (T_i, D) → (N, E) float64 embeddings. Each is cut to max_frames
        and to whole code steps; batches group similar lengths (the result does not depend on
        the grouping)."""
        self.eval()
        cut = [np.asarray(m, np.float32)[:self.clip_frames(len(m))] for m in motions]
        order = np.argsort([len(m) for m in cut], kind="stable")
        out = np.zeros((len(cut), self.config.embed_dim))
        device = self.mean.device
        for s in range(0, len(order), batch):
            idx = order[s:s + batch]
            lengths = torch.tensor([len(cut[i]) for i in idx])
            x = torch.zeros(len(idx), int(lengths.max()), self.config.feature_dim)
            for j, i in enumerate(idx):
                x[j, :len(cut[i])] = torch.from_numpy(cut[i])
            out[idx] = self.embed_motion(x.to(device), lengths.to(device)).double().cpu().numpy()
        return out

    @torch.inference_mode()
    def encode_texts(self, sentences: np.ndarray) -> np.ndarray:
        """(N, text_dim) sentence embeddings → (N, E) float64."""
        self.eval()
        x = torch.as_tensor(np.asarray(sentences), dtype=torch.float32, device=self.mean.device)
        return self.embed_text(x).double().cpu().numpy()

    def clip_frames(self, frames: int) -> int:
        """How many leading frames of a motion the encoder reads: whole steps, up to max_frames."""
        return min(frames, self.config.max_frames) // FRAMES_PER_STEP * FRAMES_PER_STEP

    def num_parameters(self) -> int:
        return sum(p.numel() for p in self.parameters())

    def config_dict(self) -> dict:
        return asdict(self.config)


def contrastive_loss(motion: torch.Tensor, text: torch.Tensor, same: torch.Tensor,
                     temperature: float) -> torch.Tensor:
    """Symmetric InfoNCE over a batch of unit embeddings motion, text (B, E): pair i is the
    positive of row i, every other pair a negative, except pairs that ``same`` (B, B) bool marks
    as describing the same thing (another clip with the same label): those are left out rather
    than pushed apart."""
    logits = motion @ text.T / temperature                                    # (B, B)
    off = same & ~torch.eye(len(same), dtype=torch.bool, device=same.device)
    logits = logits.masked_fill(off, -torch.inf)
    target = torch.arange(len(logits), device=logits.device)
    return 0.5 * (F.cross_entropy(logits, target) + F.cross_entropy(logits.T, target))


def load_evaluator(path, device: str | torch.device = "cpu") -> Evaluator:
    """An evaluator from ``<path>.safetensors`` + ``<path>.json`` (either name may be given)."""
    return load_model(path, lambda cfg: Evaluator(EvaluatorConfig(**cfg)), device=device)
