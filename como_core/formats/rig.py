"""What a BVH import keeps so that an edited motion can go back onto the file's own rig."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..canonical import uncanonicalize
from ..skeleton import SMPL22
from .bvh import BvhFile
from .rig_mapping import RigMapping


@dataclass(frozen=True, eq=False)
class SourceRig:
    bvh: BvhFile                 # the file as parsed: hierarchy, channels, every frame
    mapping: RigMapping          # canonical joint → file joint (or End Site), synthesized ones
    scale: float                 # file units → metres
    yaw: float                   # canonical = R_y(-yaw) (scale · file positions − offset)
    offset: np.ndarray           # (3,) metres
    joints: np.ndarray           # (T, 22, 3) the canonical motion as imported (its fps)
    fps: float                   # the import's frame rate (20)

    def to_file(self, canonical: np.ndarray) -> np.ndarray:
        """Canonical joints (metres, placed) → positions in the file's space and units."""
        return uncanonicalize(canonical, self.yaw, self.offset) / self.scale

    def describe(self) -> list[str]:
        """'Hips → pelvis' lines in canonical joint order (for `como info`)."""
        names = self.bvh.names
        order = {c: k for k, c in enumerate(SMPL22.joints)}
        pairs = sorted([(names[j], c) for c, j in self.mapping.joints.items()] +
                       [(f"End Site of {names[j]}", c) for c, j in self.mapping.end_sites.items()],
                       key=lambda p: order[p[1]])
        return [f"{name} → {canon}" for name, canon in pairs]
