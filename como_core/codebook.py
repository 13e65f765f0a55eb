"""The pose codebook as data: threshold types, category rows, and everything derived from them.

Two tables drive the whole method (DESIGN §4, in the manner of PoseScript's posecode tables):

- ``THRESHOLD_TYPES``: what a kind of code measures, where its cuts are, the word for each level.
- ``PAPER_CATEGORIES``: the paper's 70 categories in id order, each one threshold type applied to a
  set of joints, with its body parts and readable name.

A :class:`Codebook` is built from such rows and derives code ids, offsets, meanings, the left/right
mirror map and the body-part lookup. No category name appears in a branch anywhere: a new category
is a new row, and an extended codebook (for instance with trajectory categories) is another
``Codebook`` instance built from more rows, see :meth:`Codebook.extended`.

Levels are small integers per category; a level ``k`` of a type with cuts ``c`` covers
``c[k-1] < x <= c[k]`` (a value exactly on a cut goes to the lower level).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from .skeleton import BODY_PARTS, SMPL22, Skeleton

# ----------------------------------------------------------------------------------------------
# Table 1: threshold types


@dataclass(frozen=True)
class ThresholdType:
    name: str                      # id used in rows and exports ("angle", "relpos_x", ...)
    measure: str                   # which measurement the parser takes (key of posecodes.MEASURES)
    arity: int                     # joints per category
    cuts: tuple[float, ...]        # increasing; level k covers cuts[k-1] < x <= cuts[k]
    words: tuple[str, ...]         # one word per level, len(cuts) + 1
    unit: str                      # unit of the measurement (for tooltips)
    describe: str                  # category meaning, "{name}" is the category's readable name
    template: str = "{name}: {word}"  # code meaning
    ignored: tuple[int, ...] = ()  # levels that say nothing (skipped in captions and keywords)
    axis: int | None = None        # heading-frame axis for "offset" (0 left, 1 up, 2 forward)
    mirror_sign: int = 1           # sign the measurement takes when the body is mirrored
    antisymmetric: bool = False    # swapping the joints negates the measurement
    typical: tuple[float, ...] = ()  # per level, the training data's mean measurement (turning.py)

    def __post_init__(self):
        if len(self.words) != len(self.cuts) + 1:
            raise ValueError(f"threshold type {self.name!r}: {len(self.words)} words for "
                             f"{len(self.cuts)} cuts (need cuts + 1)")
        if any(b <= a for a, b in zip(self.cuts[:-1], self.cuts[1:])):
            raise ValueError(f"threshold type {self.name!r}: cuts must increase, got {self.cuts}")
        if self.typical and len(self.typical) != len(self.words):
            raise ValueError(f"threshold type {self.name!r}: {len(self.typical)} typical values "
                             f"for {len(self.words)} levels")
        if any(not 0 <= k < len(self.words) for k in self.ignored):
            raise ValueError(f"threshold type {self.name!r}: ignored levels {self.ignored} "
                             f"out of range")

    @property
    def num_levels(self) -> int:
        return len(self.words)

    def quantize(self, values: np.ndarray, dtype=np.int64) -> np.ndarray:
        """Levels of measurements (any shape): the number of cuts strictly below each value.

        So a value exactly on a cut goes to the lower level. The cuts are cast to the values'
        float dtype, so that a float32 measurement of exactly 0.1 equals the cut 0.1 instead of
        lying just above it. (One comparison pass per cut is several times faster than
        np.searchsorted for these short cut lists.) NaN gives level 0.
        """
        values = np.asarray(values)
        ftype = values.dtype if np.issubdtype(values.dtype, np.floating) else np.float64
        out = np.zeros(values.shape, dtype=dtype)
        for cut in np.asarray(self.cuts, dtype=ftype):
            out += values > cut
        return out


def _angle_words():
    return tuple(f"bent to almost {d} degrees" for d in range(10, 180, 10)) + ("straight",)


_OFFSET_CUTS = (-0.15, 0.15)

THRESHOLD_TYPES: dict[str, ThresholdType] = {t.name: t for t in (
    ThresholdType("angle", "angle", 3, tuple(float(d) for d in range(10, 180, 10)),
                  _angle_words(), "degrees", "{name} bend angle", template="{name} {word}"),
    ThresholdType("distance", "distance", 2, tuple(round(0.1 * i, 1) for i in range(1, 10)),
                  ("very close", "slightly close", "close", "almost shoulder width apart",
                   "shoulder width apart", "almost spread", "spread", "slightly wide", "wide",
                   "very wide"), "m", "{name} distance"),
    ThresholdType("relpos_x", "offset", 2, _OFFSET_CUTS,
                  ("at the right of", "ignored", "at the left of"), "m",
                  "{name} left/right position", ignored=(1,), axis=0, mirror_sign=-1,
                  antisymmetric=True),
    ThresholdType("relpos_y", "offset", 2, _OFFSET_CUTS, ("below", "ignored", "above"), "m",
                  "{name} up/down position", ignored=(1,), axis=1, antisymmetric=True),
    ThresholdType("relpos_z", "offset", 2, _OFFSET_CUTS, ("behind", "ignored", "in front of"),
                  "m", "{name} front/back position", ignored=(1,), axis=2, antisymmetric=True),
    # Angle of the (undirected) segment joint1→joint2 to the vertical, 0..90 degrees. The paper's
    # table prints "horizontal x <= 80"; it means x > 80.
    ThresholdType("orientation", "orientation", 2, (10.0, 80.0),
                  ("vertical", "ignored", "horizontal"), "degrees", "{name} segment orientation",
                  ignored=(1,)),
    ThresholdType("ground", "height", 1, (0.1,), ("on the ground", "ground-ignored"), "m",
                  "{name} ground contact", template="{name} {word}", ignored=(1,)),
)}

# Joints the codebook may name besides the skeleton's own: the mean of a few skeleton joints.
VIRTUAL_JOINTS: dict[str, tuple[str, ...]] = {"torso": ("spine1", "spine2", "spine3")}


# ----------------------------------------------------------------------------------------------
# Table 2: the paper's 70 categories, in DESIGN §4's id order


@dataclass(frozen=True)
class CategoryRow:
    type: str                      # key of THRESHOLD_TYPES
    name: str                      # readable name, "L-knee", "L-hand vs R-shoulder"
    joints: tuple[str, ...]        # skeleton (or virtual) joint names, len == type arity
    body_parts: tuple[str, ...]    # BODY_PARTS, primary first


def _rows(type_name: str, *rows) -> list[CategoryRow]:
    return [CategoryRow(type_name, name, tuple(joints), tuple(parts))
            for name, joints, parts in rows]


_LA, _RA, _LH, _RH = "left arm", "right arm", "left hand", "right hand"
_LL, _RL, _LF, _RF = "left leg", "right leg", "left foot", "right foot"
_T, _H = "torso", "head"

PAPER_CATEGORIES: tuple[CategoryRow, ...] = tuple(
    _rows("angle",
          ("L-knee", ("L_hip", "L_knee", "L_ankle"), (_LL,)),
          ("R-knee", ("R_hip", "R_knee", "R_ankle"), (_RL,)),
          ("L-elbow", ("L_shoulder", "L_elbow", "L_wrist"), (_LA,)),
          ("R-elbow", ("R_shoulder", "R_elbow", "R_wrist"), (_RA,)))
    + _rows("distance",
            ("L-elbow vs R-elbow", ("L_elbow", "R_elbow"), (_LA, _RA)),
            ("L-hand vs R-hand", ("L_wrist", "R_wrist"), (_LH, _RH)),
            ("L-knee vs R-knee", ("L_knee", "R_knee"), (_LL, _RL)),
            ("L-foot vs R-foot", ("L_foot", "R_foot"), (_LF, _RF)),
            ("L-hand vs L-shoulder", ("L_wrist", "L_shoulder"), (_LH, _LA)),
            ("L-hand vs R-shoulder", ("L_wrist", "R_shoulder"), (_LH, _RA)),
            ("R-hand vs R-shoulder", ("R_wrist", "R_shoulder"), (_RH, _RA)),
            ("R-hand vs L-shoulder", ("R_wrist", "L_shoulder"), (_RH, _LA)),
            ("L-hand vs R-elbow", ("L_wrist", "R_elbow"), (_LH, _RA)),
            ("R-hand vs L-elbow", ("R_wrist", "L_elbow"), (_RH, _LA)),
            ("L-hand vs L-knee", ("L_wrist", "L_knee"), (_LH, _LL)),
            ("L-hand vs R-knee", ("L_wrist", "R_knee"), (_LH, _RL)),
            ("R-hand vs R-knee", ("R_wrist", "R_knee"), (_RH, _RL)),
            ("R-hand vs L-knee", ("R_wrist", "L_knee"), (_RH, _LL)),
            ("L-hand vs L-foot", ("L_wrist", "L_foot"), (_LH, _LF)),
            ("L-hand vs R-foot", ("L_wrist", "R_foot"), (_LH, _RF)),
            ("R-hand vs R-foot", ("R_wrist", "R_foot"), (_RH, _RF)),
            ("R-hand vs L-foot", ("R_wrist", "L_foot"), (_RH, _LF)))
    + _rows("relpos_x",
            ("L-hand vs R-hand", ("L_wrist", "R_wrist"), (_LH, _RH)),
            ("neck vs pelvis", ("neck", "pelvis"), (_T, _H)),
            ("L-hand vs L-shoulder", ("L_wrist", "L_shoulder"), (_LH, _LA)),
            ("R-hand vs R-shoulder", ("R_wrist", "R_shoulder"), (_RH, _RA)),
            ("L-foot vs L-hip", ("L_foot", "L_hip"), (_LF, _LL)),
            ("R-foot vs R-hip", ("R_foot", "R_hip"), (_RF, _RL)))
    + _rows("relpos_y",
            ("L-shoulder vs R-shoulder", ("L_shoulder", "R_shoulder"), (_T, _LA, _RA)),
            ("L-elbow vs R-elbow", ("L_elbow", "R_elbow"), (_LA, _RA)),
            ("L-hand vs R-hand", ("L_wrist", "R_wrist"), (_LH, _RH)),
            ("L-ankle vs neck", ("L_ankle", "neck"), (_LL, _LF)),
            ("R-ankle vs neck", ("R_ankle", "neck"), (_RL, _RF)),
            ("L-knee vs R-knee", ("L_knee", "R_knee"), (_LL, _RL)),
            ("L-hip vs L-knee", ("L_hip", "L_knee"), (_LL,)),
            ("R-hip vs R-knee", ("R_hip", "R_knee"), (_RL,)),
            ("L-hand vs L-shoulder", ("L_wrist", "L_shoulder"), (_LH, _LA)),
            ("R-hand vs R-shoulder", ("R_wrist", "R_shoulder"), (_RH, _RA)),
            ("L-foot vs L-hip", ("L_foot", "L_hip"), (_LF, _LL)),
            ("R-foot vs R-hip", ("R_foot", "R_hip"), (_RF, _RL)),
            ("L-wrist vs neck", ("L_wrist", "neck"), (_LH,)),
            ("R-wrist vs neck", ("R_wrist", "neck"), (_RH,)),
            ("L-hand vs L-hip", ("L_wrist", "L_hip"), (_LH, _T)),
            ("R-hand vs R-hip", ("R_wrist", "R_hip"), (_RH, _T)))
    + _rows("relpos_z",
            ("L-shoulder vs R-shoulder", ("L_shoulder", "R_shoulder"), (_T, _LA, _RA)),
            ("L-elbow vs R-elbow", ("L_elbow", "R_elbow"), (_LA, _RA)),
            ("L-hand vs R-hand", ("L_wrist", "R_wrist"), (_LH, _RH)),
            ("L-knee vs R-knee", ("L_knee", "R_knee"), (_LL, _RL)),
            ("neck vs pelvis", ("neck", "pelvis"), (_T, _H)),
            ("L-hand vs torso", ("L_wrist", "torso"), (_LH, _T)),
            ("R-hand vs torso", ("R_wrist", "torso"), (_RH, _T)),
            ("L-foot vs torso", ("L_foot", "torso"), (_LF, _T)),
            ("R-foot vs torso", ("R_foot", "torso"), (_RF, _T)))
    + _rows("orientation",
            ("L-hip vs L-knee", ("L_hip", "L_knee"), (_LL,)),
            ("R-hip vs R-knee", ("R_hip", "R_knee"), (_RL,)),
            ("L-knee vs L-ankle", ("L_knee", "L_ankle"), (_LL,)),
            ("R-knee vs R-ankle", ("R_knee", "R_ankle"), (_RL,)),
            ("L-shoulder vs L-elbow", ("L_shoulder", "L_elbow"), (_LA,)),
            ("R-shoulder vs R-elbow", ("R_shoulder", "R_elbow"), (_RA,)),
            ("L-elbow vs L-wrist", ("L_elbow", "L_wrist"), (_LA, _LH)),
            ("R-elbow vs R-wrist", ("R_elbow", "R_wrist"), (_RA, _RH)),
            ("pelvis vs L-shoulder", ("pelvis", "L_shoulder"), (_T, _LA)),
            ("pelvis vs R-shoulder", ("pelvis", "R_shoulder"), (_T, _RA)),
            ("pelvis vs neck", ("pelvis", "neck"), (_T, _H)),
            ("L-hand vs R-hand", ("L_wrist", "R_wrist"), (_LH, _RH)),
            ("L-foot vs R-foot", ("L_foot", "R_foot"), (_LF, _RF)))
    + _rows("ground",
            ("L-knee", ("L_knee",), (_LL,)),
            ("R-knee", ("R_knee",), (_RL,)),
            ("L-foot", ("L_foot",), (_LF,)),
            ("R-foot", ("R_foot",), (_RF,)))
)


# ----------------------------------------------------------------------------------------------
# The codebook: everything else is derived from the two tables


@dataclass(frozen=True)
class Category:
    id: int
    row: CategoryRow
    type: ThresholdType
    offset: int                    # id of the category's first code

    @property
    def name(self) -> str:
        return self.row.name

    @property
    def joints(self) -> tuple[str, ...]:
        return self.row.joints

    @property
    def body_parts(self) -> tuple[str, ...]:
        return self.row.body_parts

    @property
    def size(self) -> int:
        return self.type.num_levels

    @property
    def meaning(self) -> str:
        return self.type.describe.format(name=self.name)

    def code_meaning(self, level: int) -> str:
        return self.type.template.format(name=self.name, word=self.type.words[level])

    def is_ignored(self, level: int) -> bool:
        return level in self.type.ignored


@dataclass(frozen=True)
class TypeGroup:
    """All categories of one threshold type, for one vectorized measurement in the parser."""
    type: ThresholdType
    columns: np.ndarray            # (C,) category ids
    joint_index: np.ndarray        # (C, arity) indices into the skeleton + virtual joints


class Codebook:
    """Categories and codes derived from category rows and threshold types."""

    def __init__(self, rows: Sequence[CategoryRow],
                 types: Mapping[str, ThresholdType] = THRESHOLD_TYPES,
                 skeleton: Skeleton = SMPL22,
                 virtual_joints: Mapping[str, tuple[str, ...]] = VIRTUAL_JOINTS,
                 body_parts: tuple[str, ...] = BODY_PARTS):
        self.rows = tuple(rows)
        self.types = dict(types)
        self.skeleton = skeleton
        self.virtual_joints = dict(virtual_joints)
        self.body_parts = tuple(body_parts)
        # the parser appends virtual joints after the skeleton's joints
        self.joint_names = tuple(skeleton.joints) + tuple(self.virtual_joints)
        self.virtual_index = tuple(tuple(skeleton.index(j) for j in parts)
                                   for parts in self.virtual_joints.values())

        cats, offset = [], 0
        for cid, row in enumerate(self.rows):
            t = self._check_row(cid, row)
            cats.append(Category(cid, row, t, offset))
            offset += t.num_levels
        self.categories: tuple[Category, ...] = tuple(cats)
        self.num_categories = len(cats)
        self.num_codes = offset
        self.offsets = np.array([c.offset for c in cats], dtype=np.int64)   # (K,)
        self.sizes = np.array([c.size for c in cats], dtype=np.int64)       # (K,)
        self.code_category = np.repeat(np.arange(self.num_categories), self.sizes)  # (N,)
        self.code_level = np.arange(self.num_codes) - self.offsets[self.code_category]  # (N,)
        # (K, max size) code ids per category, padded with -1, for per-category argmax
        width = int(self.sizes.max()) if cats else 0
        lv = np.arange(width)
        self._code_grid = np.where(lv < self.sizes[:, None], self.offsets[:, None] + lv, -1)
        self.groups = self._build_groups()
        self.mirror_categories, self.mirror_codes = self._build_mirror()
        self._by_part = {p: tuple(c.id for c in cats if p in c.body_parts) for p in self.body_parts}
        self._by_primary = {p: tuple(c.id for c in cats if c.body_parts[0] == p)
                            for p in self.body_parts}

    # -- construction -------------------------------------------------------------------------

    def _check_row(self, cid: int, row: CategoryRow) -> ThresholdType:
        where = f"category {cid} ({row.name!r})"
        if row.type not in self.types:
            raise ValueError(f"{where}: unknown threshold type {row.type!r}")
        t = self.types[row.type]
        if len(row.joints) != t.arity:
            raise ValueError(f"{where}: type {t.name!r} needs {t.arity} joints, got {row.joints}")
        unknown = [j for j in row.joints if j not in self.joint_names]
        if unknown:
            raise ValueError(f"{where}: unknown joints {unknown}")
        if not row.body_parts or any(p not in self.body_parts for p in row.body_parts):
            raise ValueError(f"{where}: body parts must be a non-empty subset of "
                             f"{self.body_parts}, got {row.body_parts}")
        return t

    def _build_groups(self) -> tuple[TypeGroup, ...]:
        groups = []
        for name, t in self.types.items():
            cols = [c.id for c in self.categories if c.type.name == name]
            if cols:
                idx = [[self.joint_names.index(j) for j in self.categories[c].joints] for c in cols]
                groups.append(TypeGroup(t, np.array(cols), np.array(idx, dtype=np.intp)))
        return tuple(groups)

    def mirror_joint_name(self, name: str) -> str:
        if name in self.virtual_joints:
            parts = {self.mirror_joint_name(p) for p in self.virtual_joints[name]}
            return next(v for v, ps in self.virtual_joints.items() if set(ps) == parts)
        return self.skeleton.joints[self.skeleton.mirror[self.skeleton.index(name)]]

    def _build_mirror(self) -> tuple[np.ndarray, np.ndarray]:
        """Category and code permutations of a left/right mirror of the body.

        Mirroring swaps L/R joints and negates X. A category maps to the one of its type on the
        mirrored joints, in the same order (the measurement changes by the type's mirror_sign) or
        reversed (antisymmetric measurements change sign once more). A negated measurement
        reverses the levels, which needs cuts symmetric about zero.
        """
        key = {(c.type.name, c.joints): c.id for c in self.categories}
        if len(key) != self.num_categories:
            raise ValueError("two categories share a threshold type and joint list")
        cat_map = np.empty(self.num_categories, dtype=np.int64)
        code_map = np.empty(self.num_codes, dtype=np.int64)
        for c in self.categories:
            mj = tuple(self.mirror_joint_name(j) for j in c.joints)
            sign = c.type.mirror_sign
            target = key.get((c.type.name, mj))
            if target is None:
                target = key.get((c.type.name, mj[::-1]))
                sign *= -1 if c.type.antisymmetric else 1
            if target is None:
                raise ValueError(f"category {c.id} ({c.name!r}): its mirror {mj} is not in the "
                                 f"codebook")
            levels = np.arange(c.size)
            if sign < 0:
                cuts = np.asarray(c.type.cuts)
                if not np.allclose(cuts, -cuts[::-1]):
                    raise ValueError(f"category {c.id} ({c.name!r}): mirroring negates it but "
                                     f"the cuts {c.type.cuts} are not symmetric about 0")
                levels = levels[::-1]
            cat_map[c.id] = target
            code_map[c.offset:c.offset + c.size] = self.categories[target].offset + levels
        return cat_map, code_map

    def extended(self, rows: Iterable[CategoryRow],
                 types: Mapping[str, ThresholdType] | None = None) -> Codebook:
        """A new codebook with extra category rows (and threshold types) after these ones."""
        return Codebook(self.rows + tuple(rows), {**self.types, **(types or {})}, self.skeleton,
                        self.virtual_joints, self.body_parts)

    # -- meanings -----------------------------------------------------------------------------

    def code_meaning(self, code_id: int) -> str:
        cat = self.categories[int(self.code_category[code_id])]
        return cat.code_meaning(int(self.code_level[code_id]))

    def category_table(self) -> dict[int, str]:
        """Category id → category meaning ("L-knee bend angle")."""
        return {c.id: c.meaning for c in self.categories}

    def code_table(self) -> dict[int, str]:
        """Code id → code meaning ("L-knee bent to almost 90 degrees")."""
        return {i: self.code_meaning(i) for i in range(self.num_codes)}

    def to_json(self) -> list[dict]:
        return [{"id": c.id, "name": c.name, "type": c.type.name,
                 "body_parts": list(c.body_parts),
                 "codes": [{"id": c.offset + k, "meaning": c.code_meaning(k)}
                           for k in range(c.size)]}
                for c in self.categories]

    # -- lookups ------------------------------------------------------------------------------

    def categories_for_part(self, part: str, primary_only: bool = False) -> tuple[int, ...]:
        """Ids of the categories that involve a body part (or have it as their primary part)."""
        table = self._by_primary if primary_only else self._by_part
        if part not in table:
            raise ValueError(f"unknown body part {part!r}; expected one of {self.body_parts}")
        return table[part]

    def code_id(self, category_id: int, level: int) -> int:
        return int(self.offsets[category_id] + level)

    # -- grids ----------------------------------------------------------------------------------

    def validate_levels(self, levels) -> np.ndarray:
        """Check a level grid (..., K); return it as int64. Errors name the step and category."""
        arr = np.asarray(levels)
        if arr.ndim < 1 or arr.shape[-1] != self.num_categories:
            raise ValueError(f"levels must have shape (L, {self.num_categories}), got {arr.shape}")
        if not (np.issubdtype(arr.dtype, np.integer) or np.issubdtype(arr.dtype, np.bool_)):
            if not np.issubdtype(arr.dtype, np.floating):
                raise ValueError(f"levels must be integers, got dtype {arr.dtype}")
            bad = ~np.isfinite(arr) | (arr != np.round(arr))
            if bad.any():
                pos = tuple(int(i) for i in np.argwhere(bad)[0])
                raise ValueError(f"{self._where(pos)}: level {arr[pos]!r} is not an integer")
        arr = arr.astype(np.int64)
        bad = (arr < 0) | (arr >= self.sizes)
        if bad.any():
            pos = tuple(int(i) for i in np.argwhere(bad)[0])
            c = self.categories[pos[-1]]
            raise ValueError(f"{self._where(pos)}: level {arr[pos]} is out of range "
                             f"0..{c.size - 1}")
        return arr

    def _where(self, pos: tuple[int, ...]) -> str:
        c = self.categories[pos[-1]]
        step = f"step {pos[0]}" if len(pos) == 2 else f"index {pos[:-1]}"
        return f"{step}, category {c.id} ({c.meaning})"

    def levels_to_khot(self, levels, dtype=np.float32) -> np.ndarray:
        """(..., K) levels → (..., N) K-hot vectors (one code per category)."""
        lv = self.validate_levels(levels)
        out = np.zeros(lv.shape[:-1] + (self.num_codes,), dtype=dtype)
        np.put_along_axis(out, lv + self.offsets, 1, axis=-1)
        return out

    def khot_to_levels(self, khot, strict: bool = False) -> np.ndarray:
        """(..., N) K-hot vectors or per-code scores → (..., K) levels, argmax per category.

        With ``strict`` every category must hold exactly one 1 and the rest 0.
        """
        arr = np.asarray(khot)
        if arr.ndim < 1 or arr.shape[-1] != self.num_codes:
            raise ValueError(f"K-hot vectors must have shape (L, {self.num_codes}), "
                             f"got {arr.shape}")
        if not (np.issubdtype(arr.dtype, np.number) or np.issubdtype(arr.dtype, np.bool_)):
            raise ValueError(f"K-hot vectors must be numbers, got dtype {arr.dtype}")
        arr = arr.astype(np.float64)
        if not np.isfinite(arr).all():
            pos = tuple(int(i) for i in np.argwhere(~np.isfinite(arr))[0])
            raise ValueError(f"K-hot vectors hold NaN or infinite values (first at {pos})")
        grid = np.take(arr, np.maximum(self._code_grid, 0), axis=-1)  # (..., K, max size)
        if strict:
            valid = self._code_grid >= 0
            binary = np.asarray(np.isin(arr, (0.0, 1.0)).all(axis=-1))
            ones = np.where(valid, grid, 0).sum(axis=-1)
            bad = ~binary[..., None] | (ones != 1)
            if bad.any():
                pos = tuple(int(i) for i in np.argwhere(bad)[0])
                raise ValueError(f"{self._where(pos)}: expected exactly one active code")
        grid = np.where(self._code_grid >= 0, grid, -np.inf)
        return grid.argmax(axis=-1).astype(np.int64)

    def quantize(self, measurements: np.ndarray) -> np.ndarray:
        """(..., K) float measurements → (..., K) int64 levels, binned per threshold type."""
        m = np.asarray(measurements)
        if m.shape[-1] != self.num_categories:
            raise ValueError(f"measurements must have {self.num_categories} columns, "
                             f"got shape {m.shape}")
        out = np.empty(m.shape, dtype=np.int64)
        for g in self.groups:
            out[..., g.columns] = g.type.quantize(m[..., g.columns])
        return out

    def mirror_levels(self, levels) -> np.ndarray:
        """The level grid of the left/right mirrored motion."""
        lv = self.validate_levels(levels)
        codes = self.mirror_codes[lv + self.offsets]              # (..., K), in mirrored cats
        out = np.empty_like(lv)
        out[..., self.mirror_categories] = codes - self.offsets[self.mirror_categories]
        return out


PAPER_CODEBOOK = Codebook(PAPER_CATEGORIES)
NUM_CATEGORIES = PAPER_CODEBOOK.num_categories   # 70
NUM_CODES = PAPER_CODEBOOK.num_codes             # 392


# ----------------------------------------------------------------------------------------------
# Beyond the paper: trajectory categories (issue 3)
#
# The paper's codes describe the pose only; these four say how the whole body travels. Each is
# a *temporal* measure of the root (pelvis) over its code step's window (posecodes.MEASURES marks
# them temporal): velocities in m/s in the heading frame of the step's sampled frame, and the yaw
# rate of the facing direction in degrees/s, positive to the left (+X is the body's left).
#
# Cuts, from the 48,836 code steps of the training split (Bandai + DeepMimic, 0.2 s windows):
# - forward: "walk" clips have a median of 1.18 m/s (80 % of their steps land in 0.9..1.8),
#   "run" 2.69 m/s (66 % above 2.4, the rest mostly accelerating), "walk-back" −0.65 (95 %
#   below −0.3); standing clips (waves, raises) stay within ±0.03, so ±0.3 is "still".
# - lateral: walking sways the pelvis sideways by up to ±0.23 m/s (p90); the side-stepping
#   "walk-left/right" clips move at a median 0.4 m/s, so ±0.3 keeps 96 % of walking steps at
#   "no sideways motion" and puts 71-74 % of side-steps on their side.
# - turn: walking straight oscillates the facing by about 11 degrees/s (median, p90 32); ±35
#   keeps 92 % of straight walking steps "straight" while turning walks turn at 35-150 for about
#   a quarter of their steps (their turning part); spins turn at a median 203, hence 150 for
#   "fast". Typical rates per level (the mean over those steps, left and right averaged since
#   the decoder trains mirrored: -261/-59/0/58/247 measured): ±254, ±58, 0; turning.py sets a
#   decoded step that strays from its level to these (benchmarks/bench_rigs.py --typical).
# - vertical: walking bobs the pelvis at up to ±0.45 m/s (p99); jumps and flips reach 1.5-1.8,
#   getting up 0.8: ±0.5 keeps walking "level" on 99.5 % of its steps.

_T_FWD, _T_LAT, _T_TURN, _T_VERT = "root_forward", "root_lateral", "root_turn", "root_vertical"

TRAJECTORY_TYPES: dict[str, ThresholdType] = {t.name: t for t in (
    ThresholdType(_T_FWD, "velocity", 1, (-0.3, 0.3, 0.9, 1.8, 2.4),
                  ("moves backward", "stands still", "moves forward slowly",
                   "moves forward at walking speed", "moves forward fast",
                   "moves forward at running speed"), "m/s", "{name} forward speed",
                  template="{word}", ignored=(1,), axis=2),
    ThresholdType(_T_LAT, "velocity", 1, (-0.3, 0.3),
                  ("moves to the right", "no sideways motion", "moves to the left"), "m/s",
                  "{name} sideways speed", template="{word}", ignored=(1,), axis=0,
                  mirror_sign=-1),
    ThresholdType(_T_TURN, "yaw_rate", 1, (-150.0, -35.0, 35.0, 150.0),
                  ("turns right fast", "turns right", "goes straight", "turns left",
                   "turns left fast"), "degrees/s", "{name} turn rate", template="{word}",
                  ignored=(2,), mirror_sign=-1, typical=(-254.0, -58.0, 0.0, 58.0, 254.0)),
    ThresholdType(_T_VERT, "velocity", 1, (-0.5, 0.5), ("goes down", "stays level", "goes up"),
                  "m/s", "{name} vertical speed", template="{word}", ignored=(1,), axis=1),
)}

TRAJECTORY_CATEGORIES: tuple[CategoryRow, ...] = tuple(
    row for type_name in TRAJECTORY_TYPES
    for row in _rows(type_name, ("root", ("pelvis",), (_T,))))

# the paper's 70 categories unchanged (ids 0..69, codes 0..391), then the 4 trajectory ones
TRAJECTORY_CODEBOOK = PAPER_CODEBOOK.extended(TRAJECTORY_CATEGORIES, TRAJECTORY_TYPES)


def levels_to_khot(levels, codebook: Codebook = PAPER_CODEBOOK, dtype=np.float32) -> np.ndarray:
    return codebook.levels_to_khot(levels, dtype)


def khot_to_levels(khot, codebook: Codebook = PAPER_CODEBOOK, strict: bool = False) -> np.ndarray:
    return codebook.khot_to_levels(khot, strict)


def validate_levels(levels, codebook: Codebook = PAPER_CODEBOOK) -> np.ndarray:
    return codebook.validate_levels(levels)


def category_table(codebook: Codebook = PAPER_CODEBOOK) -> dict[int, str]:
    return codebook.category_table()


def code_table(codebook: Codebook = PAPER_CODEBOOK) -> dict[int, str]:
    return codebook.code_table()


def codebook_json(codebook: Codebook = PAPER_CODEBOOK) -> list[dict]:
    return codebook.to_json()

# Codebooks by the name checkpoints store (DecoderConfig.codebook, GeneratorConfig.codebook).
CODEBOOKS: dict[str, Codebook] = {"paper": PAPER_CODEBOOK, "trajectory": TRAJECTORY_CODEBOOK}


def codebook_named(name: str) -> Codebook:
    if name not in CODEBOOKS:
        raise ValueError(f"unknown codebook {name!r} (known: {', '.join(CODEBOOKS)})")
    return CODEBOOKS[name]


def codebook_for(grid: np.ndarray) -> Codebook:
    """The built-in codebook whose width a level grid has (paper or trajectory)."""
    width = np.asarray(grid).shape[-1] if np.ndim(grid) == 2 else -1
    for cb in (PAPER_CODEBOOK, TRAJECTORY_CODEBOOK):
        if width == cb.num_categories:
            return cb
    raise ValueError(f"a level grid must have shape (L, {PAPER_CODEBOOK.num_categories}) or "
                     f"(L, {TRAJECTORY_CODEBOOK.num_categories}), got {np.shape(grid)}")
