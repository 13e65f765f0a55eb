"""Map any humanoid hierarchy onto SMPL-22 by topology and names together.

Names find the five ends of the body (head, hands, feet) and the sides; the hierarchy finds
everything between them:

- pelvis: the lowest common ancestor of the two feet and the head;
- chest (SMPL's spine3): the lowest common ancestor of the two hands, where the arms branch
  (or its parent, where that joint is named a neck: 3ds Max's Biped hangs the arms there);
- spine: the joints from the pelvis to the chest, any number from 1 up: the first is spine1,
  the last spine3, one in the middle spine2 (fewer than three: the rest are synthesized along
  the chain); the first joint from the chest towards the head is the neck (none: synthesized);
- legs: the last three joints of the path pelvis → foot (hip, knee, ankle), the foot's first
  child towards the toes as SMPL's foot (none: the foot's End Site);
- arms: the last three joints of the path chest → hand (shoulder, elbow, wrist), the one before
  them the collar (none: synthesized).

Twist and roll bones inside a chain are skipped; fingers, toes, twist bones beside a chain and
props are never on these paths, so they are ignored. Names are split into words at separators
(``_ . - : |`` and spaces) and case changes after common prefixes are dropped (``mixamorig:``,
``Bip01``, ``CC_Base_``, ``RL_``, ...); a side is a ``left``/``l`` or ``right``/``r`` word.
Where names give no side, the geometry of the first frame does: the body's left is
up × forward, forward the way the feet point.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np

from ..errors import MotionFormatError

# words naming each end of the body, and words that disqualify a joint from being one
END_WORDS = {"head": ("head",), "hand": ("hand", "wrist"), "foot": ("foot", "ankle")}
NOT_AN_END = {"end", "top", "nub", "site", "tip", "toe", "toes", "toebase", "ball", "finger",
              "thumb", "index", "middle", "ring", "pinky", "little", "twist", "roll", "jaw",
              "eye", "prop", "weapon", "helper"}
CHAIN_SKIP = {"twist", "roll"}                     # in-chain helper bones
PELVIS_WORDS = {"pelvis", "hips"}
PREFIXES = ("mixamorig", "bip01", "bip001", "ccbase", "rl", "valvebiped", "def", "mch", "org",
            "armature", "skeleton", "root")
SIDE_WORDS = {"left": "L", "l": "L", "lft": "L", "right": "R", "r": "R", "rt": "R", "rgt": "R"}


def name_words(name: str) -> list[str]:
    """'mixamorig:LeftUpLeg' → ['left', 'up', 'leg']; 'Bip01 L Thigh' → ['l', 'thigh'];
    'CC_Base_L_Forearm' → ['l', 'forearm']; 'UpperLeg_L' → ['upper', 'leg', 'l']."""
    tail = re.split(r"[:|]", name)[-1]
    spaced = re.sub(r"([a-z0-9])([A-Z])", r"\1 \2", tail)          # camelCase
    spaced = re.sub(r"([A-Z])([A-Z][a-z])", r"\1 \2", spaced)      # LThigh → L Thigh
    spaced = re.sub(r"([A-Za-z])(\d)", r"\1 \2", spaced)
    words = [w for w in re.split(r"[\s_.\-]+", spaced.lower()) if w]
    joined = "".join(words)
    for prefix in PREFIXES:                        # drop a known prefix spelled in any split
        acc, k = "", 0
        while k < len(words) and len(acc) < len(prefix):
            acc += words[k]
            k += 1
        if acc == prefix and k < len(words) and joined != prefix:
            words = words[k:]
            joined = "".join(words)
    return [w for w in words if not w.isdigit()] or words


def side_of(words: list[str]) -> str | None:
    sides = {SIDE_WORDS[w] for w in words if w in SIDE_WORDS}
    return sides.pop() if len(sides) == 1 else None


@dataclass
class RigMapping:
    """Which file joint each canonical joint reads, and how the map was found."""
    joints: dict[str, int]                      # canonical name → file joint index
    method: str                                 # "names+topology", a scheme name, or "user"
    synthesized: list[str] = field(default_factory=list)   # canonical joints the file lacks
    end_sites: dict[str, int] = field(default_factory=dict)  # canonical → joint whose End Site it is


class _Tree:
    def __init__(self, names: list[str], parents: list[int]):
        self.names, self.parents = names, parents
        self.children: list[list[int]] = [[] for _ in names]
        for j, p in enumerate(parents):
            if p >= 0:
                self.children[p].append(j)
        self.depth = [0] * len(names)
        for j, p in enumerate(parents):        # parents come before children in a BVH
            self.depth[j] = self.depth[p] + 1 if p >= 0 else 0
        self.words = [name_words(n) for n in names]

    def ancestors(self, j: int) -> list[int]:
        """j, its parent, ..., the root."""
        out = []
        while j >= 0:
            out.append(j)
            j = self.parents[j]
        return out

    def lca(self, *joints: int) -> int:
        common = set(self.ancestors(joints[0]))
        for j in joints[1:]:
            common &= set(self.ancestors(j))
        return max(common, key=lambda a: self.depth[a])

    def path(self, top: int, bottom: int, skip: bool = True) -> list[int]:
        """Joints strictly below ``top`` down to ``bottom`` (inclusive), helper bones skipped."""
        up = self.ancestors(bottom)
        chain = list(reversed(up[:up.index(top)]))
        return [j for j in chain if not (skip and CHAIN_SKIP & set(self.words[j])) or j == bottom]


def _ends(tree: _Tree, kind: str) -> list[int]:
    """Joints whose words name this end of the body, shallowest first."""
    hits = [j for j, w in enumerate(tree.words)
            if set(w) & set(END_WORDS[kind]) and not set(w) & NOT_AN_END]
    return sorted(hits, key=lambda j: tree.depth[j])


def _sided_ends(tree: _Tree, kind: str, first_frame: np.ndarray, left_axis) -> dict[str, int]:
    """{'L': joint, 'R': joint} for the hands or feet: the shallowest of each side by name; where
    names give no sides, the two shallowest disjoint ones by geometry."""
    found: dict[str, int] = {}
    for j in _ends(tree, kind):
        side = side_of(tree.words[j])
        if side and side not in found:
            found[side] = j
    if len(found) == 2:
        return found
    unsided = [j for j in _ends(tree, kind) if side_of(tree.words[j]) is None]
    pair = [j for j in unsided if not any(a in unsided and a != j for a in tree.ancestors(j))][:2]
    if len(pair) == 2 and left_axis is not None:
        a, b = pair
        left = float(np.dot(first_frame[a] - first_frame[b], left_axis)) > 0
        return {"L": a, "R": b} if left else {"L": b, "R": a}
    return found


def _left_axis(first_frame: np.ndarray, tree: _Tree, head: int | None, feet: list[int]) -> np.ndarray | None:
    """The body's left at frame 0: up × forward, up from the feet to the head, forward the way
    the feet's first children (toes) point."""
    if head is None or not feet:
        return None
    base = np.mean([first_frame[f] for f in feet], axis=0)
    up = first_frame[head] - base
    toes = [tree.children[f][0] for f in feet if tree.children[f]]
    if not toes:
        return None
    fwd = np.mean([first_frame[t] - first_frame[f] for f, t in zip(feet, toes)], axis=0)
    fwd = fwd - up * np.dot(fwd, up) / max(np.dot(up, up), 1e-12)
    left = np.cross(up, fwd)
    n = np.linalg.norm(left)
    return left / n if n > 1e-9 else None


def map_by_topology(names: list[str], parents: list[int], first_frame: np.ndarray,
                    end_site: list[bool] | None = None) -> tuple[dict[str, int], dict[str, int], list[str]]:
    """(canonical → joint, canonical → joint whose End Site it is, what could not be found).

    first_frame: (J, 3) world positions at frame 0 (any units). ``end_site[j]``: joint j has an
    End Site (used as SMPL's foot when the ankle has no child)."""
    tree = _Tree(names, parents)
    end_site = end_site or [False] * len(names)
    heads = _ends(tree, "head")
    head = heads[0] if heads else None
    feet_by_name = _sided_ends(tree, "foot", first_frame, None)
    left = _left_axis(first_frame, tree, head, list(feet_by_name.values()) or _ends(tree, "foot")[:2])
    feet = _sided_ends(tree, "foot", first_frame, left)
    hands = _sided_ends(tree, "hand", first_frame, left)
    missing = ([] if head is not None else ["head"]) + \
        [f"{s}_{kind}" for kind, got in (("ankle", feet), ("wrist", hands)) for s in "LR" if s not in got]
    if missing:
        return {}, {}, missing
    assert head is not None                                          # else "head" is missing

    out: dict[str, int] = {"head": head}
    ends: dict[str, int] = {}
    pelvis = tree.lca(feet["L"], feet["R"], head)
    # rigs that hang the thighs off the first spine joint (3ds Max's Biped) name the pelvis above it
    named = [a for a in tree.ancestors(pelvis)[1:3] if PELVIS_WORDS & set(tree.words[a])]
    pelvis = named[0] if named else pelvis
    chest = tree.lca(hands["L"], hands["R"])
    if chest == pelvis or pelvis not in tree.ancestors(chest):
        return {}, {}, ["spine (the arms do not branch above the pelvis)"]
    out["pelvis"] = pelvis
    spine = tree.path(pelvis, chest)                                # 1.. joints, chest last
    neck = tree.path(chest, head, skip=False)[:-1]     # CC's neck joints are "NeckTwist"
    if "neck" in tree.words[chest] and len(spine) >= 2:
        neck, spine = [chest], spine[:-1]              # Biped hangs the clavicles off the neck
    out["spine3"] = spine[-1]
    if len(spine) >= 2:
        out["spine1"] = spine[0]
    if len(spine) >= 3:
        out["spine2"] = spine[(len(spine) - 1) // 2]
    if neck:
        out["neck"] = neck[0]
    for s in "LR":
        leg = tree.path(pelvis, feet[s])
        arm = tree.path(chest, hands[s])
        if len(leg) < 3:
            missing.append(f"{s}_hip/{s}_knee (the leg to {names[feet[s]]} has {len(leg)} joints)")
        if len(arm) < 3:
            missing.append(f"{s}_shoulder/{s}_elbow (the arm to {names[hands[s]]} has {len(arm)} joints)")
        if missing:
            continue
        out[f"{s}_hip"], out[f"{s}_knee"], out[f"{s}_ankle"] = leg[-3:]
        out[f"{s}_shoulder"], out[f"{s}_elbow"], out[f"{s}_wrist"] = arm[-3:]
        if len(arm) >= 4:
            out[f"{s}_collar"] = arm[-4]
        toes = [c for c in tree.children[feet[s]] if not CHAIN_SKIP & set(tree.words[c])]
        if toes:
            out[f"{s}_foot"] = toes[0]
        elif end_site[feet[s]]:
            ends[f"{s}_foot"] = feet[s]
        else:
            missing.append(f"{s}_foot (no toe joint or End Site below {names[feet[s]]})")
    return out, ends, missing


def _clipped(name: str) -> str:
    return name if len(name) <= 40 else name[:40] + "..."


def describe_hierarchy(names: list[str], limit: int = 60) -> str:
    """The file's joint names for an error message, clipped."""
    shown = [_clipped(n) for n in names[:limit]]
    return ", ".join(shown) + (f", ... ({len(names)} joints)" if len(names) > limit else "")


def example_joint_map(names: list[str]) -> str:
    return (f'--joint-map \'{{"pelvis": "{_clipped(names[0])}", "L_hip": "...", "L_knee": "...", "L_ankle": "...", '
            '"L_shoulder": "...", "L_elbow": "...", "L_wrist": "...", "head": "..."}\'')


def rig_error(source: str, names: list[str], missing: list[str]) -> MotionFormatError:
    return MotionFormatError(
        source, f"cannot map the rig onto the body: {', '.join(missing)} not found. Joints in the "
                f"file: {describe_hierarchy(names)}. Name them with a joint map (canonical → file "
                f"joint), e.g. {example_joint_map(names)}")
