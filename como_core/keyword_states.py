"""Body-part states a user names ("left hand raised above the head", "knees bent"), as data.

Each :class:`PartState` is one table row: the keyword slots it speaks for, the code conditions a
time step must meet to show it (all of them), the share of a clip's steps that must show it for
the clip to *have* it, and several phrasings in a user's words. The same rows serve three uses:

- training keywords: a clip's phrase for a part is one phrasing of the state it shows most
  (``clip_keywords``), so a keyword names what a person would ask for, not a code meaning;
- compositional grids: ``swap_parts`` are the body parts whose categories a grid borrows from a
  clip that shows the state (training/compose.py);
- keyword adherence: the share of steps of a re-parsed motion that show the state (``shares``).

Rows are written for the left side (and the sides-free ones); the right-side rows are their
mirror images (category names, parts and phrasings with left and right swapped), so the two sides
can never drift apart.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np

from .codebook import PAPER_CODEBOOK, Codebook
from .skeleton import KEYWORD_PARTS


@dataclass(frozen=True)
class Condition:
    type: str                  # threshold type of the category ("angle", "relpos_y", ...)
    name: str                  # category name within its type ("L-wrist vs neck")
    levels: tuple[int, ...]    # levels that meet the condition


@dataclass(frozen=True)
class PartState:
    key: str                           # stable id, "left-hand-raised"
    parts: tuple[str, ...]             # keyword slots the phrasings go to
    conditions: tuple[Condition, ...]  # a step shows the state when all hold
    min_share: float                   # share of a clip's steps that must show it
    swap_parts: tuple[str, ...]        # body parts a composite grid takes from a donor clip
    phrasings: tuple[str, ...]         # what a user writes (first: the canonical one)


def _at_most(degrees: int) -> tuple[int, ...]:
    """Angle levels whose whole bin is at most ``degrees`` (level k covers (10k, 10k + 10])."""
    return tuple(range(degrees // 10))


def _above(meters: float, levels: int = 10) -> tuple[int, ...]:
    """Distance levels whose whole bin is beyond ``meters`` (cuts at 0.1, 0.2, ...)."""
    return tuple(range(int(round(meters * 10)), levels))


_ARM, _HAND, _LEG, _FOOT = ("left arm",), ("left hand",), ("left leg",), ("left foot",)
_LEFT_LIMB_ARM = ("left arm", "left hand")
_LEFT_LIMB_LEG = ("left leg", "left foot")
_ALL_ARMS = ("left arm", "left hand", "right arm", "right hand")
_ALL_LEGS = ("left leg", "left foot", "right leg", "right foot")

# (left-side or side-free rows; see the module docstring for the right side)
_ROWS: tuple[PartState, ...] = (
    PartState("left-hand-raised", _HAND, (Condition("relpos_y", "L-wrist vs neck", (2,)),), 0.3,
              _LEFT_LIMB_ARM,
              ("left hand raised above the head", "left hand up high", "left arm lifted overhead",
               "raising the left hand high")),
    PartState("left-hand-forward", _HAND,
              (Condition("relpos_z", "L-hand vs torso", (2,)),
               Condition("orientation", "L-elbow vs L-wrist", (2,))), 0.2, _LEFT_LIMB_ARM,
              ("left hand reaching forward", "left hand held out in front",
               "left arm stretched forward")),
    PartState("left-elbow-bent", _ARM, (Condition("angle", "L-elbow", _at_most(90)),), 0.4,
              _LEFT_LIMB_ARM,
              ("left elbow bent", "left arm bent at the elbow", "left elbow sharply bent")),
    PartState("left-arm-out", _ARM,
              (Condition("orientation", "L-shoulder vs L-elbow", (2,)),), 0.3, _LEFT_LIMB_ARM,
              ("left arm lifted to shoulder height", "left arm held out horizontally",
               "left arm raised sideways")),
    PartState("arms-spread", ("left arm", "right arm"),
              (Condition("distance", "L-hand vs R-hand", _above(0.9)),
               Condition("orientation", "L-shoulder vs L-elbow", (2,)),
               Condition("orientation", "R-shoulder vs R-elbow", (2,))), 0.3, _ALL_ARMS,
              ("arms spread wide", "both arms stretched out wide", "arms wide open")),
    PartState("lean-forward", ("torso",), (Condition("relpos_z", "neck vs pelvis", (2,)),), 0.25,
              ("torso", "head"),
              ("leaning forward", "upper body bent forward", "bending forward at the waist",
               "torso tilted forward")),
    PartState("lean-back", ("torso",), (Condition("relpos_z", "neck vs pelvis", (0,)),), 0.25,
              ("torso", "head"),
              ("leaning back", "upper body tilted backward", "arching backward")),
    PartState("knees-bent", ("left leg", "right leg"),
              (Condition("angle", "L-knee", _at_most(120)),
               Condition("angle", "R-knee", _at_most(120))), 0.3, _ALL_LEGS,
              ("knees bent", "both knees bent", "crouching with bent knees")),
    PartState("left-knee-bent", _LEG, (Condition("angle", "L-knee", _at_most(110)),), 0.35,
              _LEFT_LIMB_LEG,
              ("left knee bent", "left leg bent at the knee", "left knee deeply bent")),
    PartState("left-leg-kick", _LEG,
              (Condition("relpos_z", "L-foot vs torso", (2,)), Condition("ground", "L-foot", (1,))),
              0.08, _LEFT_LIMB_LEG,
              ("left leg kicks forward", "left foot kicks out in front", "kicking with the left leg")),
    PartState("left-knee-lifted", _LEG, (Condition("relpos_y", "L-hip vs L-knee", (0, 1)),), 0.15,
              _LEFT_LIMB_LEG,
              ("left knee lifted high", "left thigh raised", "left knee pulled up")),
    PartState("feet-apart", ("left foot", "right foot"),
              (Condition("relpos_x", "L-foot vs L-hip", (2,)),
               Condition("relpos_x", "R-foot vs R-hip", (0,))), 0.3, _ALL_LEGS,
              ("feet wide apart", "legs spread wide", "standing with the feet far apart")),
)


def _mirror(state: PartState) -> PartState:
    from .mirroring import mirror_text

    return replace(state, key=mirror_text(state.key),
                   parts=tuple(mirror_text(p) for p in state.parts),
                   conditions=tuple(replace(c, name=mirror_text(c.name)) for c in state.conditions),
                   swap_parts=tuple(mirror_text(p) for p in state.swap_parts),
                   phrasings=tuple(mirror_text(p) for p in state.phrasings))


def _all_states() -> tuple[PartState, ...]:
    out, seen = [], set()
    for row in _ROWS:
        for state in (row, _mirror(row)):
            if state.key not in seen:
                seen.add(state.key)
                out.append(state)
    return tuple(out)


STATES: tuple[PartState, ...] = _all_states()
STATE_BY_KEY: dict[str, PartState] = {s.key: s for s in STATES}


def mirror_state(key: str) -> str:
    """The key of a state's mirror image ("left-hand-raised" → "right-hand-raised")."""
    from .mirroring import mirror_text

    return mirror_text(key)


@lru_cache(maxsize=8)
def _category_ids(codebook: Codebook) -> dict[tuple[str, str], int]:
    return {(c.type.name, c.name): c.id for c in codebook.categories}


def step_mask(levels: np.ndarray, state: PartState, codebook: Codebook = PAPER_CODEBOOK) -> np.ndarray:
    """(L,) bool: the steps of a (L, K) grid that show the state."""
    ids = _category_ids(codebook)
    levels = np.asarray(levels)
    ok = np.ones(len(levels), dtype=bool)
    for c in state.conditions:
        ok &= np.isin(levels[:, ids[(c.type, c.name)]], c.levels)
    return ok


def shares(levels: np.ndarray, codebook: Codebook = PAPER_CODEBOOK) -> np.ndarray:
    """(S,) the share of steps showing each state of STATES (0 for an empty grid)."""
    if len(levels) == 0:
        return np.zeros(len(STATES))
    return np.array([step_mask(levels, s, codebook).mean() for s in STATES])


def present_states(levels: np.ndarray, codebook: Codebook = PAPER_CODEBOOK) -> list[str]:
    """Keys of the states a clip has (share of its steps at least the state's min_share)."""
    return [s.key for s, v in zip(STATES, shares(levels, codebook)) if v >= s.min_share]


def slot_states(levels_shares: np.ndarray) -> dict[str, str]:
    """Keyword slot → the key of the state the clip shows most clearly there (its share over its
    min_share, the largest), for the slots where it shows one."""
    best: dict[str, tuple[float, str]] = {}
    for state, v in zip(STATES, levels_shares):
        if v < state.min_share:
            continue
        for part in state.parts:
            score = v / state.min_share
            if part not in best or score > best[part][0]:
                best[part] = (score, state.key)
    return {part: key for part, (_, key) in best.items()}


def clip_keywords(levels: np.ndarray, rng: np.random.Generator | None = None,
                  codebook: Codebook = PAPER_CODEBOOK) -> dict[str, str]:
    """Keyword slot → a phrasing of the clip's state there ("" where it shows none); a random
    phrasing with ``rng``, else the canonical (first) one. The mood slot is left to the labels."""
    return phrases_of(slot_states(shares(levels, codebook)), rng)


def phrases_of(chosen: dict[str, str], rng: np.random.Generator | None = None) -> dict[str, str]:
    """{slot: state key} → {slot: phrasing} over every keyword slot ("" where none)."""
    out = {part: "" for part in KEYWORD_PARTS}
    for part, key in chosen.items():
        phrasings = STATE_BY_KEY[key].phrasings
        out[part] = phrasings[int(rng.integers(len(phrasings)))] if rng is not None else phrasings[0]
    return out


def all_phrasings() -> list[str]:
    """Every phrasing of every state (for embedding them once)."""
    return [p for s in STATES for p in s.phrasings]


def swap_categories(state: PartState, codebook: Codebook = PAPER_CODEBOOK,
                    limit: int = PAPER_CODEBOOK.num_categories) -> np.ndarray:
    """Category ids a composite takes from the donor: every category that involves one of the
    state's swap parts, among the first ``limit`` (the paper's 70: trajectory categories stay the
    base clip's, so a walk keeps walking). Taking the shared ones too ("L-hand vs R-hand" for a
    right-hand state) keeps the grid consistent, so the decoder realizes it."""
    ids = [c.id for c in codebook.categories[:limit]
           if any(p in state.swap_parts for p in c.body_parts)]
    return np.array(ids, dtype=np.int64)


# ---------------------------------------------------------------------------------- profiles

def profile_steps(levels: np.ndarray, state: PartState, codebook: Codebook) -> np.ndarray:
    """(S,) bool: the steps a state's profile is measured on. A one-sided state counts only the
    steps where its mirror state does not hold: a raised right hand is mostly seen with both hands
    up (raise-both, wave-both), whose hand-vs-hand codes ("level with the left hand") would put the
    right hand back down in a walk whose left hand hangs."""
    shows = step_mask(levels, state, codebook)
    mirror = mirror_state(state.key)
    if mirror != state.key and mirror in STATE_BY_KEY:
        shows &= ~step_mask(levels, STATE_BY_KEY[mirror], codebook)
    return shows


def state_profiles(levels: np.ndarray, codebook: Codebook, smoothing: float = 0.5) -> dict[str, dict]:
    """State key → {category id: log p(level | the state holds)} over the state's swap
    categories, measured on the steps of ``levels`` (a whole training split's grids) and their
    mirror images that show the state (profile_steps). Generation adds these to the generator's
    logits for a keyword that names the state (a product of the generator and the data's
    picture of that limb). The mirror images make a state and its mirror state each other's
    mirror profile: the data has unequal left and right clips (the right hand's profile once
    carried the both-hands codes the left hand's did not)."""
    levels = np.concatenate([levels, codebook.mirror_levels(levels)]).astype(np.int64)
    out = {}
    for state in STATES:
        shows = profile_steps(levels, state, codebook)
        if not shows.any():
            continue
        prof = {}
        for cid in swap_categories(state, codebook).tolist():
            counts = np.bincount(levels[shows, cid],
                                 minlength=codebook.categories[cid].size) + smoothing
            prof[cid] = np.log(counts / counts.sum()).round(3).tolist()
        out[state.key] = prof
    return out


def profile_bias(profiles: dict[str, dict], keys: list[str], codebook: Codebook,
                 strength: float = 1.0) -> np.ndarray:
    """(num_codes,) logit bias: the sum of the named states' profiles (code ids by category)."""
    bias = np.zeros(codebook.num_codes, dtype=np.float32)
    for key in keys:
        for cid, logp in profiles.get(key, {}).items():
            cat = codebook.categories[int(cid)]
            bias[cat.offset:cat.offset + cat.size] += strength * np.asarray(logp, dtype=np.float32)
    return bias


SETTLED = 0.5   # a shared category goes with the state when its profile's likeliest level is this sure


def keyword_categories(profiles: dict[str, dict], keys: list[str], codebook: Codebook) -> np.ndarray:
    """Category ids a named state sets in a generated grid: its swap categories that lie within
    its swap parts, and those it shares with another part (hand vs knee, hand vs other hand) only
    where its profile settles them (likeliest level ≥ SETTLED). A raised right hand settles
    "R-hand above L-hand", which the decoder needs to lift it; bent knees, seen mostly in runs,
    leave the hand-vs-knee distances open, and taking them would drop a raised hand."""
    out: set[int] = set()
    for key in keys:
        state, profile = STATE_BY_KEY[key], profiles.get(key, {})
        own = set(state.swap_parts)
        for cid in swap_categories(state, codebook).tolist():
            logp = profile.get(cid, profile.get(str(cid)))
            if set(codebook.categories[cid].body_parts) <= own or (
                    logp is not None and float(np.exp(max(logp))) >= SETTLED):
                out.add(cid)
    return np.array(sorted(out), dtype=np.int64)

