"""The generator: a decoder-only causal transformer that writes pose-code grids (DESIGN §5).

Sequence: [text, 11 keywords, step_0, ..., step_{L-1}]. The output at the last condition token
predicts step 0, the output at step t predicts step t+1, and the step after the last predicts
End. Each step enters as its K-hot vector plus an End bit (K+1 = 393) through one linear layer;
each output is K+1 independent Bernoulli logits (binary cross-entropy). At inference every
category takes its most likely code (or samples among its own codes), which keeps grids valid by
construction; generation stops when End is likely, or at a requested length. A key/value cache
makes each new step cost one token.

Classifier-free guidance: training sometimes drops every condition (a zero text vector, every
keyword masked), so the same network also models "any motion". Sampling with a guidance scale s
runs the conditional and the unconditional sequence as one batch of 2B (one KV cache) and takes
u + s (c - u) of their logits, which pushes the grid toward what the text and keywords ask for.
A small length head reads the text embedding and predicts the clip's length (log steps), used when
no length is requested.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F

from ..codebook import PAPER_CODEBOOK, Codebook, codebook_named
from ..skeleton import KEYWORD_PARTS  # re-exported: the generator's condition slots
from .checkpoint import load_model


@dataclass
class GeneratorConfig:
    num_codes: int = PAPER_CODEBOOK.num_codes  # K: width of a step's K-hot vector
    text_dim: int = 384          # size of the frozen text encoder's embeddings
    width: int = 256             # transformer width
    layers: int = 4              # transformer blocks
    heads: int = 4               # attention heads
    max_steps: int = 50          # longest grid (10 s at 5 steps/s)
    dropout: float = 0.1         # dropout in attention and MLP
    codebook: str = "paper"      # which codebook the grids belong to (a key of codebook.CODEBOOKS)
    length_hidden: int = 0       # hidden units of the length head (text → log steps); 0: none

    @classmethod
    def for_codebook(cls, name: str, **fields) -> GeneratorConfig:
        """A config whose code count is that of CODEBOOKS[name]."""
        return cls(num_codes=codebook_named(name).num_codes, codebook=name, **fields)

    @property
    def num_keywords(self) -> int:
        return len(KEYWORD_PARTS)

    @property
    def num_conditions(self) -> int:
        return 1 + self.num_keywords


class KVCache:
    """One block's keys and values at inference, preallocated for the whole sequence so that each
    new token writes its slot instead of concatenating a growing tensor."""

    def __init__(self, rows: int, heads: int, length: int, head_size: int):
        self.k = torch.empty(rows, heads, length, head_size)      # (B, nh, T_max, hs)
        self.v = torch.empty(rows, heads, length, head_size)
        self.n = 0

    def add(self, k, v):
        """k, v (B, nh, t, hs) appended → everything so far (B, nh, n, hs) each."""
        t = k.shape[2]
        self.k[:, :, self.n:self.n + t], self.v[:, :, self.n:self.n + t] = k, v
        self.n += t
        return self.k[:, :, :self.n], self.v[:, :, :self.n]


class CausalSelfAttention(nn.Module):
    def __init__(self, cfg: GeneratorConfig):
        super().__init__()
        self.heads = cfg.heads
        self.qkv = nn.Linear(cfg.width, 3 * cfg.width)
        self.proj = nn.Linear(cfg.width, cfg.width)
        self.dropout = cfg.dropout

    def forward(self, x, cache: KVCache | None = None):     # x: (B, T, C)
        b, t, c = x.shape
        q, k, v = F.linear(x, self.qkv.weight, self.qkv.bias).split(c, dim=2)
        q, k, v = (z.view(b, t, self.heads, c // self.heads).transpose(1, 2) for z in (q, k, v))
        if cache is not None:
            k, v = cache.add(k, v)                           # (B, nh, T_past + t, hs) each
        # With a cache and one new token, the new token sees everything: no mask needed.
        causal = cache is None or t > 1
        y = F.scaled_dot_product_attention(q, k, v, is_causal=causal,
                                           dropout_p=self.dropout if self.training else 0.0)
        return F.linear(y.transpose(1, 2).reshape(b, t, c), self.proj.weight, self.proj.bias)


class Block(nn.Module):
    def __init__(self, cfg: GeneratorConfig):
        super().__init__()
        self.ln1, self.ln2 = nn.LayerNorm(cfg.width), nn.LayerNorm(cfg.width)
        self.attn = CausalSelfAttention(cfg)
        self.mlp = nn.Sequential(nn.Linear(cfg.width, 4 * cfg.width), nn.GELU(),
                                 nn.Linear(4 * cfg.width, cfg.width), nn.Dropout(cfg.dropout))

    def forward(self, x, cache: KVCache | None = None):
        # the layers' functions called directly: at inference, one token at a time, the modules'
        # call machinery cost as much as their arithmetic
        c = (x.shape[-1],)
        x = x + self.attn.forward(F.layer_norm(x, c, self.ln1.weight, self.ln1.bias, self.ln1.eps), cache)
        fc, out, drop = self.mlp[0], self.mlp[2], self.mlp[3]
        assert isinstance(fc, nn.Linear) and isinstance(out, nn.Linear) and isinstance(drop, nn.Dropout)
        h = F.layer_norm(x, c, self.ln2.weight, self.ln2.bias, self.ln2.eps)
        h = F.linear(F.gelu(F.linear(h, fc.weight, fc.bias)), out.weight, out.bias)
        return x + F.dropout(h, drop.p, self.training)


class Generator(nn.Module):
    code_grid: torch.Tensor    # (K, S) buffer: category k's code ids, -1 past its last code
    code_index: torch.Tensor   # (K, S) the same ids, 0 past a category's last code (a gather index)
    code_pad: torch.Tensor     # (K, S) 0 on a category's codes, -inf past them
    code_offsets: torch.Tensor  # (K,) each category's first code id

    def __init__(self, cfg: GeneratorConfig, codebook: Codebook | None = None):
        super().__init__()
        codebook = codebook or codebook_named(cfg.codebook)
        if codebook.num_codes != cfg.num_codes:
            raise ValueError(f"codebook has {codebook.num_codes} codes, config says {cfg.num_codes}")
        self.cfg, self.codebook = cfg, codebook
        self.text_in = nn.Linear(cfg.text_dim, cfg.width)
        self.keyword_in = nn.Linear(cfg.text_dim, cfg.width)
        self.keyword_part = nn.Parameter(torch.zeros(cfg.num_keywords, cfg.width))
        self.keyword_mask = nn.Parameter(torch.zeros(cfg.num_keywords, cfg.width))  # "no keyword"
        self.step_in = nn.Linear(cfg.num_codes + 1, cfg.width)
        self.position = nn.Parameter(torch.zeros(cfg.num_conditions + cfg.max_steps + 1, cfg.width))
        self.drop = nn.Dropout(cfg.dropout)
        self.blocks = nn.ModuleList(Block(cfg) for _ in range(cfg.layers))
        self.ln_f = nn.LayerNorm(cfg.width)
        self.head = nn.Linear(cfg.width, cfg.num_codes + 1)
        self.length_head = (nn.Sequential(nn.Linear(cfg.text_dim, cfg.length_hidden), nn.GELU(),
                                          nn.Linear(cfg.length_hidden, 1))
                            if cfg.length_hidden else None)
        for p in (self.keyword_part, self.keyword_mask, self.position):
            nn.init.normal_(p, std=0.02)
        if self.length_head is not None:
            # start near a typical clip (4 s = 20 steps), so that its early error does not swamp
            # the clipped gradient of the code loss
            last = self.length_head[-1]
            assert isinstance(last, nn.Linear)
            nn.init.constant_(last.bias, math.log(20.0))
            nn.init.zeros_(last.weight)
        # (70, S) code ids of each category's levels, -1 past its size: per-category choices
        grid = np.full((codebook.num_categories, int(codebook.sizes.max())), -1)
        for c, (start, size) in enumerate(zip(codebook.offsets, codebook.sizes)):
            grid[c, :size] = np.arange(start, start + size)
        self.register_buffer("code_grid", torch.as_tensor(grid), persistent=False)
        # made once: at one token per step the sampler's small tensor ops cost more than its math
        self.register_buffer("code_index", self.code_grid.clamp(min=0), persistent=False)
        self.register_buffer("code_pad", torch.zeros(grid.shape).masked_fill(self.code_grid < 0, -math.inf),
                             persistent=False)
        self.register_buffer("code_offsets", torch.as_tensor(codebook.offsets), persistent=False)

    # ------------------------------------------------------------------ sequence building

    def conditions(self, text, keywords, keyword_present):
        """text (B, E), keywords (B, 11, E), keyword_present (B, 11) bool → (B, 12, C)."""
        kw = self.keyword_in(keywords) + self.keyword_part                    # (B, 11, C)
        kw = torch.where(keyword_present[..., None], kw, self.keyword_mask.expand_as(kw))
        return torch.cat([self.text_in(text)[:, None], kw], dim=1)

    def forward(self, text, keywords, keyword_present, steps_in, with_length: bool = False):
        """steps_in (B, L, K+1) K-hot inputs → logits (B, L+1, K+1): position t predicts step t;
        with_length also returns the length head's log steps (B,)."""
        cond = self.conditions(text, keywords, keyword_present)              # (B, 12, C)
        x = torch.cat([cond, self.step_in(steps_in)], dim=1)                 # (B, 12+L, C)
        x = self.drop(x + self.position[: x.shape[1]])
        for block in self.blocks:
            x = block(x)
        n = self.cfg.num_conditions
        logits = self.head(self.ln_f(x[:, n - 1:]))                          # (B, L+1, K+1)
        if not with_length:
            return logits
        log_steps = self.length_head(text)[:, 0] if self.length_head is not None else None
        return logits, log_steps

    @torch.inference_mode()
    def predict_steps(self, text) -> torch.Tensor | None:
        """text (B, E) → (B,) the length head's grid length in whole steps within [2, max_steps];
        None for a generator without one (it stops at End)."""
        if self.length_head is None:
            return None
        steps = torch.exp(self.length_head(text)[:, 0]).round()
        return steps.clamp(2, self.cfg.max_steps).long()

    def num_parameters(self) -> int:
        return sum(p.numel() for p in self.parameters())

    def config_dict(self) -> dict:
        return asdict(self.cfg)

    # ------------------------------------------------------------------ inference

    def _category_choice(self, logits, temperature, top_k, generator):
        """logits (B, K) → one level per category (B, 70): argmax, or sampled per category."""
        z = logits[:, self.code_index] + self.code_pad                       # (B, 70, S)
        if temperature <= 0:
            return z.argmax(-1)
        if temperature != 1:
            z = z / temperature
        if top_k:
            kth = z.topk(min(top_k, z.shape[-1]), dim=-1).values[..., -1:]
            z = z.masked_fill(z < kth, -math.inf)
        probs = F.softmax(z, -1)                                             # (B, 70, S)
        # torch.multinomial's own draw for one sample (argmax of p / q, q ~ Exp(1): the same
        # numbers from the same generator) without its per-call input checks
        race = torch.empty_like(probs).exponential_(1, generator=generator)
        return (probs / race).argmax(-1)

    @torch.inference_mode()
    def generate(self, text, keywords, keyword_present, num_steps: int | None = None,
                 temperature: float = 0.0, top_k: int = 0, seed: int | None = None,
                 end_threshold: float = 0.5, min_steps: int = 2,
                 guidance: float = 1.0, code_bias: torch.Tensor | None = None,
                 contrast_text: torch.Tensor | None = None, contrast: float = 0.0) -> list[np.ndarray]:
        """Write grids for a batch of conditions; returns a list of (L_i, 70) level arrays.

        num_steps: the grid length to write (End is then ignored); else stop at End or max_steps.
        temperature 0 takes each category's most likely code; above 0 it samples (top_k limits
        the choice within a category); seed makes sampling repeatable. guidance 1 samples the
        conditional model as it is; above 1, classifier-free guidance of that scale (a number, or
        a (K+1,) tensor of one scale per code and the End bit: generation.guidance_scales). code_bias
        (B, K), when given, is added to every step's code logits (keyword state profiles).
        contrast_text (M, E) with ``contrast`` > 0, for the first M ≤ B rows: a further sequence
        per such row, conditioned on it (the same keywords), rides in the batch, and the row's
        logits move ``contrast`` (a number or per code) × (conditional − it) further: away from
        what the contrast text (the text with left and right swapped) would write.
        """
        self.eval()
        gen = torch.Generator().manual_seed(seed) if seed is not None else None
        b = text.shape[0]
        limit = min(num_steps or self.cfg.max_steps, self.cfg.max_steps)
        x = self.conditions(text, keywords, keyword_present)                 # (B, 12, C)
        guided = torch.is_tensor(guidance) or guidance != 1.0
        contrasted = contrast_text is not None and bool((torch.as_tensor(contrast) > 0).any())
        m = len(contrast_text) if contrast_text is not None and contrasted else 0
        if guided:   # the unconditional sequences ride in the same batch: (2B, 12, C)
            x = torch.cat([x, self.conditions(torch.zeros_like(text), keywords,
                                              torch.zeros_like(keyword_present))])
        if contrasted:   # and the contrast sequences after them: (B or 2B, + M, 12, C)
            x = torch.cat([x, self.conditions(contrast_text, keywords[:m], keyword_present[:m])])
        copies = 2 if guided else 1
        cfg = self.cfg
        caches = [KVCache(len(x), cfg.heads, x.shape[1] + limit, cfg.width // cfg.heads)
                  for _ in self.blocks]
        pos, done = 0, torch.zeros(b, dtype=torch.bool)
        lengths = torch.full((b,), limit, dtype=torch.long)
        out = torch.empty(b, limit, self.codebook.num_categories, dtype=torch.long)
        for t in range(limit):
            h = x + self.position[pos:pos + x.shape[1]]
            pos += x.shape[1]
            for block, cache in zip(self.blocks, caches):
                h = block.forward(h, cache)
            logits = self.head(self.ln_f(h[:, -1]))                          # (copies × B + M, K+1)
            cond = logits[:b]
            if contrasted:
                logits, far = logits[:-m], cond[:m] - logits[-m:]
            if guided:
                logits = logits[b:2 * b] + guidance * (cond - logits[b:2 * b])  # (B, K+1)
            if contrasted:
                logits = torch.cat([logits[:m] + contrast * far, logits[m:]])
            if code_bias is not None:
                logits = torch.cat([logits[:, :-1] + code_bias, logits[:, -1:]], dim=1)
            if num_steps is None and t >= min_steps:
                ended = (torch.sigmoid(logits[:, -1]) > end_threshold) & ~done
                lengths[ended] = t
                done |= ended
                if done.all():
                    break
            levels = self._category_choice(logits[:, :-1], temperature, top_k, gen)
            out[:, t] = levels
            x = self.step_in(self.khot_input(levels))[:, None]               # (B, 1, C)
            if copies > 1 or m:
                x = torch.cat([x] * copies + [x[:m]])                        # (copies × B + M, 1, C)
        return [out[i, : int(lengths[i])].numpy() for i in range(b)]

    def khot_input(self, levels: torch.Tensor, end: torch.Tensor | None = None) -> torch.Tensor:
        """(..., 70) levels → (..., K+1) K-hot with the End bit (0 unless ``end``)."""
        khot = torch.zeros(*levels.shape[:-1], self.cfg.num_codes + 1, device=levels.device)
        khot.scatter_(-1, levels + self.code_offsets.to(levels.device), 1.0)
        if end is not None:
            khot[..., -1] = end.float()
        return khot


def generator_loss(logits, targets, step_mask, end_mask):
    """BCE over K+1 bits. logits/targets (B, L+1, K+1); step_mask (B, L+1) marks positions with a
    real next step (codes and End=0 are scored); end_mask (B, L+1) marks the End position (only
    the End bit is scored there)."""
    bits = F.binary_cross_entropy_with_logits(logits, targets, reduction="none")   # (B, L+1, K+1)
    code_loss = (bits[..., :-1].mean(-1) * step_mask).sum() / step_mask.sum().clamp(min=1)
    end_weight = step_mask + end_mask
    end_loss = (bits[..., -1] * end_weight).sum() / end_weight.sum().clamp(min=1)
    return code_loss + end_loss, {"codes": float(code_loss.detach()), "end": float(end_loss.detach())}


def load_generator(path, device: str | torch.device = "cpu") -> Generator:
    """A generator from ``<path>.safetensors`` + ``<path>.json`` (either name may be given)."""
    return load_model(path, lambda cfg: Generator(GeneratorConfig(**cfg)), device=device)
