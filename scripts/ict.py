"""ICT-FaceKit (USC ICT, MIT licence) as FaceDrive's development code reads it: the generic neutral
head, its 53 expression scans, its 50 identities, and FaceDrive's fifteen points on it.

The files are in ``../shared/data/ict_facekit`` (see its README); nothing of them is shipped.
Coordinates are the files' own: centimetres, Y up, the face toward +Z, "left" the subject's left (+X).
"""
from __future__ import annotations

import json
from functools import cached_property
from pathlib import Path

import numpy as np

# Our point id → the 68 Multi-PIE landmark indices averaged for it (../shared/data/README.md).
ICT_OF = {
    "P1": (51,), "P2": (57,), "P3": (54,), "P4": (48,),
    "P5": (43, 44), "P6": (37, 38), "P7": (46, 47), "P8": (40, 41),
    "P9": (45,), "P10": (36,),
    "P11": (23, 24, 25), "P12": (18, 19, 20), "P13": (26,), "P14": (17,),
    "N": (30,),
}


class ICT:
    """The ICT-FaceKit files in ``folder``."""

    def __init__(self, folder: Path):
        self.folder = Path(folder)

    @cached_property
    def neutral(self) -> np.ndarray:
        """(26719, 3) vertex positions of the generic neutral head."""
        rows = [line.split()[1:4] for line in open(self.folder / "generic_neutral_mesh.obj") if line.startswith("v ")]
        return np.array(rows, dtype=np.float64)

    @cached_property
    def expressions(self) -> dict[str, np.ndarray]:
        """Expression name (ARKit-style, ``_L``/``_R``) → (26719, 3) offset from the neutral."""
        with np.load(self.folder / "expressions.npz") as z:
            return {k: z[k].astype(np.float64) for k in z.files}

    @cached_property
    def identities(self) -> list[np.ndarray]:
        """The 50 identity shapes, each (26719, 3) offsets from the neutral: a face is neutral + one."""
        with np.load(self.folder / "identities_000_049.npz") as z:
            return [z[k].astype(np.float64) for k in sorted(z.files)]

    @cached_property
    def polygons(self) -> list[list[int]]:
        """The mesh's polygons (vertex indices)."""
        return [[int(t.split("/")[0]) - 1 for t in line.split()[1:]]
                for line in open(self.folder / "generic_neutral_mesh.obj") if line.startswith("f ")]

    @cached_property
    def edges(self) -> np.ndarray:
        """(E, 2) the mesh's unique edges (from its polygons)."""
        e = np.array([(f[k], f[(k + 1) % len(f)]) for f in self.polygons for k in range(len(f))])
        return np.unique(np.sort(e, axis=1), axis=0)

    @cached_property
    def face_triangles(self) -> np.ndarray:
        """(T, 3) triangles (fans of the polygons) wholly on the narrow face area (vertices 0–6705)."""
        tris = [(f[0], f[k], f[k + 1]) for f in self.polygons if max(f) < 6706 for k in range(1, len(f) - 1)]
        return np.array(tris)

    @cached_property
    def face_triangle_pairs(self) -> np.ndarray:
        """(P, 2) indices into :attr:`face_triangles` of the triangles that share an edge."""
        t = self.face_triangles
        e = np.sort(np.stack([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]], axis=1).reshape(-1, 2), axis=1)
        owner = np.repeat(np.arange(len(t)), 3)
        order = np.lexsort((e[:, 1], e[:, 0]))
        e, owner = e[order], owner[order]
        same = np.all(e[1:] == e[:-1], axis=1)
        return np.stack([owner[:-1][same], owner[1:][same]], axis=1)

    def face(self, identity: int | None = None) -> np.ndarray:
        """The neutral head, or identity ``identity``'s (neutral + its offsets)."""
        return self.neutral if identity is None else self.neutral + self.identities[identity]

    def sampled_face(self, seed: int) -> np.ndarray:
        """A face nobody scanned: the neutral plus every identity shape times a standard normal weight.

        The identity shapes are the modes of the scanned faces' differences, largest first: identity 0
        moves the face by up to 0.9 cm, identity 30 by 0.08 cm, so one identity alone above the first few
        is the neutral face within a millimetre. A sample of all of them is a face as different from
        the neutral as the scanned people are (seed 3: eye distance 8.1 cm against 8.9, the mouth 0.9 cm
        nearer the eyes)."""
        return self.neutral + np.tensordot(self.sampled_weights(seed), np.stack(self.identities), axes=1)

    def sampled_weights(self, seed: int) -> np.ndarray:
        """The identity shapes' weights of :meth:`sampled_face` (standard normal, one per shape)."""
        return np.random.default_rng(seed).normal(0.0, 1.0, len(self.identities))

    @cached_property
    def landmarks68(self) -> np.ndarray:
        """The 68 landmark vertex indices (iBUG order)."""
        return np.array(json.loads((self.folder / "landmarks68.json").read_text())["vertex_indices"])

    def points(self, vertices: np.ndarray) -> np.ndarray:
        """FaceDrive's fifteen points (3D, in :mod:`facedrive_addon.core.points` order) on a face."""
        from facedrive_addon.core.points import POINTS

        lm = vertices[self.landmarks68]
        return np.array([lm[list(ICT_OF[p.id])].mean(axis=0) for p in POINTS])

    def eye_distance(self, vertices: np.ndarray) -> float:
        """The outer eye corners' distance (landmarks 36–45), the unit of every figure."""
        lm = vertices[self.landmarks68]
        return float(np.linalg.norm(lm[36] - lm[45]))
