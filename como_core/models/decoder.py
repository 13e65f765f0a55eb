"""The motion decoder (DESIGN §5): a pose-code grid (L steps) → 4L frames of HumanML3D features.

Each step's latent is the sum of the learnable codebook rows of its active codes (one per
category, so 70 of 392 rows; a K-hot vector times the codebook, which also takes soft or edited
inputs). A 1D convolutional stack in the style of T2M-GPT's decoder turns latents into frames:

    khot (B, L, N) ─ @ codebook (N, d_c) → (B, L, d_c) → conv_in + ReLU → (B, C, L)
      ─ stage 1: residual dilated blocks, ×2 nearest upsampling, conv → (B, C, 2L)
      ─ stage 2: residual dilated blocks, ×2 nearest upsampling, conv → (B, C, 4L)
      ─ conv + ReLU, conv_out → (B, 4L, D) normalized features

Features are normalized with the training set's Mean/Std, which the module keeps as buffers, so
that a checkpoint alone decodes a grid into joints (``decode_levels``).
"""

from __future__ import annotations

import math
from collections.abc import Collection
from dataclasses import asdict, dataclass

import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F

from ..codebook import Codebook, codebook_named
from ..features import denormalize, features_to_joints, features_to_joints_torch
from ..pose_conform import conform_poses
from ..turning import conform_turns
from .checkpoint import load_model

# what decode_levels holds the network's motion to, in this order (each f(joints, levels, codebook)):
# every limb to the grid's pose codes (pose_conform.py), then each step's turn to its turn code
CONFORM_PASSES = {"poses": conform_poses, "turns": conform_turns}


@dataclass
class DecoderConfig:
    num_codes: int = 392          # rows of the learnable codebook (the codebook's codes)
    num_categories: int = 70      # codes active per step (one per category)
    code_dim: int = 256           # d_c, width of a codebook row (paper: 512)
    width: int = 256              # channels of the convolution stack
    depth: int = 3                # residual blocks per resolution
    dilation_growth: int = 3      # block k dilates by growth**k (1, 3, 9), applied largest first
    upsamplings: int = 2          # ×2 nearest upsamplings: 2**upsamplings frames per code step
    feature_dim: int = 263        # output features per frame (HumanML3D SMPL-22)
    codebook: str = "paper"       # which codebook the code ids belong to (a key of CODEBOOKS)

    @classmethod
    def for_codebook(cls, name: str, **fields) -> DecoderConfig:
        """A config whose code and category counts are those of CODEBOOKS[name]."""
        cb = codebook_named(name)
        return cls(num_codes=cb.num_codes, num_categories=cb.num_categories, codebook=name,
                   **fields)

    @property
    def frames_per_step(self) -> int:
        return 2 ** self.upsamplings


class ResBlock(nn.Module):
    """x + conv1(relu(conv3_dilated(relu(x)))): T2M-GPT's ResConv1DBlock."""

    def __init__(self, width: int, dilation: int):
        super().__init__()
        self.conv1 = nn.Conv1d(width, width, 3, padding=dilation, dilation=dilation)
        self.conv2 = nn.Conv1d(width, width, 1)

    def forward(self, x):                                       # (B, C, T)
        return x + self.conv2(F.relu(self.conv1(F.relu(x))))    # (B, C, T)


class UpStage(nn.Module):
    """Residual blocks at one resolution, then ×2 nearest upsampling and a 3-tap conv."""

    def __init__(self, config: DecoderConfig):
        super().__init__()
        dilations = [config.dilation_growth ** k for k in range(config.depth)][::-1]
        self.blocks = nn.Sequential(*[ResBlock(config.width, d) for d in dilations])
        self.conv = nn.Conv1d(config.width, config.width, 3, padding=1)

    def forward(self, x):                                       # (B, C, T)
        x = self.blocks(x)                                      # (B, C, T)
        x = F.interpolate(x, scale_factor=2, mode="nearest")    # (B, C, 2T)
        return self.conv(x)                                     # (B, C, 2T)


# codebook names a config may give: the paper's 70 categories / 392 codes, and the same plus
# the 4 trajectory categories (74 / 409, codebook.TRAJECTORY_CODEBOOK)
class Decoder(nn.Module):
    offsets: torch.Tensor      # (K,) buffers: each category's first code id,
    mean: torch.Tensor         # (D,) and the training features' Mean/Std
    std: torch.Tensor

    def __init__(self, config: DecoderConfig, codebook: Codebook | None = None):
        super().__init__()
        if codebook is None:
            codebook = codebook_named(config.codebook)
        if codebook.num_codes != config.num_codes or codebook.num_categories != config.num_categories:
            raise ValueError(f"the codebook has {codebook.num_categories} categories and "
                             f"{codebook.num_codes} codes, the config says "
                             f"{config.num_categories} and {config.num_codes}")
        self.config = config
        self.codebook = codebook                   # what the input levels' columns mean
        # each step sums num_categories rows: scale them so the sum starts near unit variance
        self.codes = nn.Parameter(torch.randn(config.num_codes, config.code_dim)
                                  / math.sqrt(config.num_categories))
        self.conv_in = nn.Conv1d(config.code_dim, config.width, 3, padding=1)
        self.stages = nn.ModuleList([UpStage(config) for _ in range(config.upsamplings)])
        self.conv_mid = nn.Conv1d(config.width, config.width, 3, padding=1)
        self.conv_out = nn.Conv1d(config.width, config.feature_dim, 3, padding=1)
        self.register_buffer("offsets", torch.as_tensor(codebook.offsets, dtype=torch.long))
        self.register_buffer("mean", torch.zeros(config.feature_dim))
        self.register_buffer("std", torch.ones(config.feature_dim))

    # -- inputs --------------------------------------------------------------------------------

    def khot(self, levels: torch.Tensor) -> torch.Tensor:
        """(..., K) integer levels → (..., N) float K-hot vectors."""
        out = torch.zeros(*levels.shape[:-1], self.config.num_codes, device=self.codes.device)
        return out.scatter_(-1, levels.long() + self.offsets, 1.0)

    # -- network -------------------------------------------------------------------------------

    def forward(self, khot: torch.Tensor) -> torch.Tensor:
        """(B, L, N) K-hot steps (or per-code weights) → (B, 4L, D) normalized features."""
        z = khot @ self.codes                                   # (B, L, d_c)
        x = F.relu(self.conv_in(z.transpose(1, 2)))             # (B, C, L)
        for stage in self.stages:
            x = stage(x)                                        # (B, C, 2L), then (B, C, 4L)
        x = self.conv_out(F.relu(self.conv_mid(x)))             # (B, D, 4L)
        return x.transpose(1, 2)                                # (B, 4L, D)

    def forward_levels(self, levels: torch.Tensor) -> torch.Tensor:
        """(B, L, K) levels → (B, 4L, D) normalized features."""
        return self(self.khot(levels))

    def set_normalization(self, mean, std) -> None:
        self.mean.copy_(torch.as_tensor(np.asarray(mean), dtype=torch.float32))
        self.std.copy_(torch.as_tensor(np.asarray(std), dtype=torch.float32))

    def features(self, normalized: torch.Tensor) -> torch.Tensor:
        """Normalized network output → raw HumanML3D features."""
        return denormalize(normalized, self.mean, self.std)

    def joints(self, normalized: torch.Tensor) -> torch.Tensor:
        """(B, T, D) normalized features → (B, T, J, 3) joints, differentiably."""
        return features_to_joints_torch(self.features(normalized))

    @torch.inference_mode()
    def decode_levels(self, levels, conform: bool | Collection[str] = True) -> np.ndarray:
        """(L, K) level grid → (4L, 22, 3) float32 joints (meters, canonical placement).

        conform: the passes of CONFORM_PASSES that hold the network's motion to the grid, by
        name ("poses": the limbs to the pose codes, pose_conform.py; "turns": each step's turn
        to its turn code, turning.py); True is all of them, False the network's motion alone."""
        passes = conform_passes(conform)
        lv = torch.as_tensor(np.array(levels, dtype=np.int64), dtype=torch.long, device=self.codes.device)
        if lv.dim() != 2 or lv.shape[-1] != self.config.num_categories:
            raise ValueError(f"levels must have shape (L, {self.config.num_categories}), "
                             f"got {tuple(lv.shape)}")
        out = self.features(self.forward_levels(lv[None]))[0]    # (4L, D)
        joints = features_to_joints(out.float().cpu().numpy())
        grid = lv.cpu().numpy()
        for conform_pass in passes:
            joints = conform_pass(joints, grid, self.codebook)
        return joints

    def num_parameters(self) -> int:
        return sum(p.numel() for p in self.parameters())

    def config_dict(self) -> dict:
        return asdict(self.config)


def conform_passes(conform: bool | Collection[str]) -> list:
    """The CONFORM_PASSES functions that decode_levels' ``conform`` names, in their order."""
    if conform is True or conform is False:
        return list(CONFORM_PASSES.values()) if conform else []
    if isinstance(conform, str):
        conform = (conform,)
    unknown = sorted(set(conform) - set(CONFORM_PASSES))
    if unknown:
        raise ValueError(f"unknown conform pass {unknown[0]!r}; expected some of {sorted(CONFORM_PASSES)}")
    return [f for name, f in CONFORM_PASSES.items() if name in conform]


def reconstruction_loss(pred: torch.Tensor, target: torch.Tensor, mask: torch.Tensor | None = None,
                        velocity_weight: float = 0.5) -> tuple[torch.Tensor, dict[str, float]]:
    """Smooth L1 on (normalized) features + velocity_weight × smooth L1 on their frame-to-frame
    differences. pred, target (B, T, D); mask (B, T) bool marks real (unpadded) frames."""
    if mask is None:
        mask = torch.ones(pred.shape[:2], dtype=torch.bool, device=pred.device)
    m = mask[..., None].to(pred.dtype)                                      # (B, T, 1)
    per = F.smooth_l1_loss(pred, target, reduction="none")                  # (B, T, D)
    feat = (per * m).sum() / (m.sum() * pred.shape[-1]).clamp(min=1)
    mv = m[:, 1:] * m[:, :-1]                                               # (B, T-1, 1)
    vel_per = F.smooth_l1_loss(pred[:, 1:] - pred[:, :-1], target[:, 1:] - target[:, :-1],
                               reduction="none")                            # (B, T-1, D)
    vel = (vel_per * mv).sum() / (mv.sum() * pred.shape[-1]).clamp(min=1)
    total = feat + velocity_weight * vel
    return total, {"loss": float(total.detach()), "feature": float(feat.detach()),
                   "velocity": float(vel.detach())}


def load_decoder(path, device: str | torch.device = "cpu") -> Decoder:
    """A decoder from ``<path>.safetensors`` + ``<path>.json`` (either name may be given)."""
    return load_model(path, lambda cfg: Decoder(DecoderConfig(**cfg)), device=device)
