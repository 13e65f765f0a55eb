"""Map a foreign skeleton's joint positions onto SMPL-22: by naming scheme, else by topology.

Naming schemes are data: each maps canonical joints to source names. The first scheme whose names
all occur in a file wins; a rig no scheme fits is mapped by its hierarchy and names together
(``rig_mapping.py``); a user map (canonical → source name) overrides either. Canonical joints a
rig lacks (extra spine segments, neck, collars, ...) are interpolated by the rules in
``FILL_RULES``.
"""

from __future__ import annotations

import re
from functools import lru_cache

import numpy as np

from ..errors import MotionFormatError
from ..skeleton import SMPL22
from .rig_mapping import RigMapping, map_by_topology, rig_error


def _sided(mapping: dict[str, str], left: str, right: str) -> dict[str, str]:
    """Expand 'L_x': 'name{side}' templates into both sides."""
    out = {}
    for canon, name in mapping.items():
        if canon.startswith("*_"):
            out["L_" + canon[2:]] = name.format(side=left)
            out["R_" + canon[2:]] = name.format(side=right)
        else:
            out[canon] = name
    return out


SCHEMES: dict[str, dict[str, str]] = {
    "smpl": _sided({"pelvis": "pelvis", "spine1": "spine1", "spine2": "spine2", "spine3": "spine3",
                    "neck": "neck", "head": "head", "*_hip": "{side}_hip", "*_knee": "{side}_knee",
                    "*_ankle": "{side}_ankle", "*_foot": "{side}_foot", "*_collar": "{side}_collar",
                    "*_shoulder": "{side}_shoulder", "*_elbow": "{side}_elbow",
                    "*_wrist": "{side}_wrist"}, "L", "R"),
    "bandai": _sided({"pelvis": "Hips", "spine1": "Spine", "spine3": "Chest", "neck": "Neck",
                      "head": "Head", "*_hip": "UpperLeg_{side}", "*_knee": "LowerLeg_{side}",
                      "*_ankle": "Foot_{side}", "*_foot": "Toes_{side}",
                      "*_collar": "Shoulder_{side}", "*_shoulder": "UpperArm_{side}",
                      "*_elbow": "LowerArm_{side}", "*_wrist": "Hand_{side}"}, "L", "R"),
    "mixamo": _sided({"pelvis": "Hips", "spine1": "Spine", "spine2": "Spine1", "spine3": "Spine2",
                      "neck": "Neck", "head": "Head", "*_hip": "{side}UpLeg", "*_knee": "{side}Leg",
                      "*_ankle": "{side}Foot", "*_foot": "{side}ToeBase",
                      "*_collar": "{side}Shoulder", "*_shoulder": "{side}Arm",
                      "*_elbow": "{side}ForeArm", "*_wrist": "{side}Hand"}, "Left", "Right"),
    # CMU conversions: Hips → LowerBack → Spine → Spine1 (the collars hang off Spine1).
    "cmu": _sided({"pelvis": "Hips", "spine1": "Spine", "spine3": "Spine1", "neck": "Neck",
                   "head": "Head", "*_hip": "{side}UpLeg", "*_knee": "{side}Leg",
                   "*_ankle": "{side}Foot", "*_foot": "{side}ToeBase",
                   "*_collar": "{side}Shoulder", "*_shoulder": "{side}Arm",
                   "*_elbow": "{side}ForeArm", "*_wrist": "{side}Hand"}, "Left", "Right"),
}

# target = a + t * (b - a), applied in order where the target is missing and a, b are known.
FILL_RULES: tuple[tuple[str, str, str, float], ...] = (
    ("spine2", "spine1", "spine3", 0.5),
    ("spine3", "spine2", "neck", 0.3),
    ("spine1", "pelvis", "spine3", 0.35),
    ("spine2", "spine1", "spine3", 0.5),
    ("L_collar", "spine3", "L_shoulder", 0.4),
    ("R_collar", "spine3", "R_shoulder", 0.4),
    ("neck", "spine3", "head", 0.7),
    ("head", "spine3", "neck", 1.45),
)


@lru_cache(maxsize=4096)
def normalize_name(name: str) -> str:
    """'mixamorig:LeftUpLeg' → 'leftupleg', 'UpperLeg_L' → 'upperlegl'."""
    return re.sub(r"[^0-9a-z]", "", re.split(r"[:|]", name)[-1].lower())


def resolve_joint_map(names: list[str], source: str, user_map: dict[str, str] | None = None):
    """Pick the naming scheme for these source joint names.

    Returns (scheme name, {canonical joint: source index}). Raises MotionFormatError listing what
    is missing when no scheme fits.
    """
    lookup = {normalize_name(n): i for i, n in enumerate(names)}
    if user_map:
        found = _user_joints(names, source, user_map)
        return "user", found
    scheme = _scheme_map(lookup)
    if scheme is not None:
        return scheme
    found, missing = _match(SCHEMES[_closest_scheme(lookup)], lookup)
    # Clipped names: the message is one line a user reads, whatever the file holds.
    shown = ", ".join(n if len(n) <= 40 else n[:40] + "..." for n in names[:12]) + (", ..." if len(names) > 12 else "")
    raise MotionFormatError(
        source,
        f"unknown skeleton: no built-in joint map fits (closest: {_closest_scheme(lookup)}, missing "
        f"{', '.join(_unfillable(found, missing))}); joints in the file: {shown}. "
        "Pass a joint map (canonical name → file name).")


def _user_joints(names: list[str], source: str, user_map: dict[str, str]) -> dict[str, int]:
    """A user map (canonical → file joint name) as indices; exact names first, then normalized."""
    unknown = sorted(set(user_map) - set(SMPL22.joints))
    if unknown:
        raise MotionFormatError(source, f"joint map names unknown canonical joints {unknown} "
                                        f"(canonical names: {', '.join(SMPL22.joints)})")
    exact = {n: i for i, n in enumerate(names)}
    lookup = {normalize_name(n): i for i, n in enumerate(names)}
    found, lacking = {}, []
    for canon, name in user_map.items():
        index = exact.get(name, lookup.get(normalize_name(name)))
        if index is None:
            lacking.append(f"{canon}: {name!r}")
        else:
            found[canon] = index
    if lacking:
        raise MotionFormatError(source, f"joint map names joints not in the file: {', '.join(lacking)}")
    return found


def _scheme_map(lookup: dict[str, int]):
    """(scheme, found) of the first built-in scheme that fits (fully, or missing only joints the
    fill rules make), else None."""
    for scheme, mapping in SCHEMES.items():
        found, missing = _match(mapping, lookup)
        if not missing:
            return scheme, found
    scheme = _closest_scheme(lookup)
    found, missing = _match(SCHEMES[scheme], lookup)
    return None if _unfillable(found, missing) else (scheme, found)


def _closest_scheme(lookup: dict[str, int]) -> str:
    return min(SCHEMES, key=lambda s: len(_match(SCHEMES[s], lookup)[1]))


def map_rig(names: list[str], parents: list[int], first_frame: np.ndarray, source: str,
            user_map: dict[str, str] | None = None, end_site: list[bool] | None = None) -> RigMapping:
    """The canonical joints of a rig: a built-in naming scheme when one fits, else topology and
    names together (rig_mapping.py); a user map (canonical → file joint name) overrides either
    for the joints it names. Raises MotionFormatError naming what is missing, the file's joints
    and an example ``--joint-map`` when legs, arms or head cannot be found."""
    lookup = {normalize_name(n): i for i, n in enumerate(names)}
    user = _user_joints(names, source, user_map) if user_map else {}
    scheme = _scheme_map(lookup)
    if scheme is not None:
        ends: dict[str, int] = {}
        missing: list[str] = []
        method, found = scheme[0], scheme[1]
    else:
        found, ends, missing = map_by_topology(names, parents, first_frame, end_site)
        method = "names+topology"
    if user:
        method = "user" if found.keys() <= user.keys() else f"user+{method}"
        found = {**found, **user}
        ends = {c: j for c, j in ends.items() if c not in user}
    unfillable = _unfillable({**found, **ends}, [])
    if unfillable:
        raise rig_error(source, names, unfillable if user or not missing else missing)
    synthesized = [c for c in SMPL22.joints if c not in found and c not in ends]
    return RigMapping(found, method, synthesized, ends)


def _match(mapping: dict[str, str], lookup: dict[str, int]):
    found = {c: lookup[normalize_name(n)] for c, n in mapping.items() if normalize_name(n) in lookup}
    missing = [c for c in mapping if c not in found]
    return found, missing


def _unfillable(found: dict, missing: list[str]) -> list[str]:
    have = set(found)
    for target, a, b, _ in FILL_RULES:
        if target not in have and a in have and b in have:
            have.add(target)
    return [c for c in SMPL22.joints if c not in have]


def retarget(positions: np.ndarray, joint_map: dict[str, int],
             extra: dict[str, np.ndarray] | None = None) -> tuple[np.ndarray, list[str]]:
    """(T, J_src, 3) source positions → (T, 22, 3) SMPL-22, and the names of filled joints.
    ``extra``: canonical joints given as (T, 3) positions (End Sites)."""
    canon: dict[str, np.ndarray] = {c: positions[:, i] for c, i in joint_map.items()}
    canon.update(extra or {})
    filled = []
    for target, a, b, t in FILL_RULES:
        if target not in canon and a in canon and b in canon:
            canon[target] = canon[a] + t * (canon[b] - canon[a])
            filled.append(target)
    return np.stack([canon[name] for name in SMPL22.joints], axis=1), filled
