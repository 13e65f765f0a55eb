"""trimesh primitives as unit "stretchable" meshes for instanced drawing.

Every vertex is stored as (offset xyz, normal xyz, end): the vertex sits at
``mix(a, b, end) + R @ (offset * radius)`` where a, b are the instance's endpoints and R turns +Z
onto the a→b axis. A capsule keeps its end caps round at any bone length (end 0 for the lower
hemisphere, 1 for the upper), and a sphere is the same thing with a = b, so bones and joints share
one vertex layout and one shader program.
"""

from __future__ import annotations

import numpy as np
import trimesh

VERTEX_FORMAT = "3f 3f 1f"     # offset, normal, end
VERTEX_ATTRIBUTES = ("in_offset", "in_normal", "in_end")


def _pack(offsets: np.ndarray, ends: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    # Analytic normals: every vertex lies on a unit sphere around its end's centre (the cylinder
    # of a capsule has no vertices of its own, only the two hemisphere rims it joins), so the
    # offset direction is the exact smooth normal; trimesh's face-averaged ones are blurred at the rims.
    normals = offsets / np.linalg.norm(offsets, axis=1, keepdims=True)
    vertices = np.column_stack([offsets, normals, ends]).astype(np.float32)   # (V, 7)
    return vertices, faces.astype(np.uint32).reshape(-1)                      # (F*3,)


def sphere(subdivisions: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """Unit icosphere: (V, 7) float32 vertices and (F*3,) uint32 indices; 2 subdivisions = 320 faces."""
    mesh = trimesh.creation.icosphere(subdivisions=subdivisions, radius=1.0)
    return _pack(np.asarray(mesh.vertices), np.zeros(len(mesh.vertices)), np.asarray(mesh.faces))


def capsule(sections: int = 12, rings: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """Unit-radius capsule along +Z split at its middle into two hemispheres (end 0 and end 1).

    ``sections`` is the count around the axis, ``rings`` along the profile (trimesh's ``count``).
    """
    mesh = trimesh.creation.capsule(height=1.0, radius=1.0, count=[sections, rings])
    v = np.asarray(mesh.vertices)
    if np.any(np.abs(v[:, 2]) < 0.5 - 1e-6):
        raise ValueError("capsule has vertices on its cylinder; the end split needs only cap vertices")
    ends = (v[:, 2] > 0).astype(np.float64)
    offsets = v - np.column_stack([np.zeros((len(v), 2)), ends - 0.5])  # relative to its cap centre
    return _pack(offsets, ends, np.asarray(mesh.faces))
