"""Baking the drive into plain shape keys: the scene then plays and renders without FaceDrive.

The muscle part of a frame is linear in the contractions, so each muscle becomes one shape key
(its unit field × gain × largest contraction) whose value is the muscle's curve value. The jaw and
the lids rotate, which is not linear in the angle: each is sampled at evenly spaced angles (jaw
β ∈ [0, 2α], lids closing ∈ [0, 1]) and a frame's angle blends its two neighbouring samples
(piecewise-linear "hat" weights). The baked shape equals the driven one exactly at the samples and
differs by the chord of the rotation between them (:func:`bake_error_bound`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .drive import FaceDriver

__all__ = ["BakedKey", "bake_keys", "bake_values", "bake_error_bound", "JAW_SAMPLES", "LID_SAMPLES", "ARKIT_BAKE",
           "arkit_shapes"]

JAW_SAMPLES = 24
"""Jaw keys over β ∈ [0, 2α]: a step of about 1° at the scans' 25° opening, so that the chord between
two samples stays below 0.01 mm on a head's chin."""
LID_SAMPLES = 16
"""Keys per lid over its closing: a step of under 3° for a lid that turns 40° to meet the other."""


@dataclass
class BakedKey:
    """One shape key of the bake.

    Attributes
    ----------
    name : str
    offsets : (N, 3) float32
        Relative to the rest shape, object space.
    kind : str
        ``"muscle"``, ``"jaw"`` or ``"lid"``.
    index : int
        The muscle's index; the sample number (1 …) for jaw and lid keys.
    side : int
        For lid keys: the index of the eyelid in the rig.
    """

    name: str
    offsets: np.ndarray
    kind: str
    index: int
    side: int = -1


def bake_keys(driver: FaceDriver, gains=None) -> list[BakedKey]:
    """The shape keys that reproduce ``driver`` (with these gains) as plain shape-key blends."""
    rig = driver.rig
    g = rig.default_gains() if gains is None else np.asarray(gains, dtype=np.float64)
    keys = []
    for m, rm in enumerate(rig.muscles):
        off = driver.muscles.unit_field(m) * np.float32(g[m] * rm.max_contraction)
        keys.append(BakedKey(f"FD muscle {rm.name}", off, "muscle", m))
    if driver.jaw is not None and driver.jaw.index.size:
        top = 2.0 * rig.jaw.alpha
        for k in range(1, JAW_SAMPLES + 1):
            keys.append(BakedKey(f"FD jaw {k:02d}", driver.jaw.offsets(top * k / JAW_SAMPLES), "jaw", k))
    slides = {id(lid): rotor for lid, rotor in driver.slides}
    for s, (lid, upper, lower) in enumerate(driver.lids):
        for k in range(1, LID_SAMPLES + 1):
            c = k / LID_SAMPLES
            off = upper.offsets(c * lid.upper_angle)
            lower.offsets(-c * lid.lower_angle, out=off)
            if id(lid) in slides:
                slides[id(lid)].offsets(c * lid.slide_angle, out=off)
            keys.append(BakedKey(f"FD lid {lid.side} {k:02d}", off, "lid", k, s))
    return keys


def _hat(x, n):
    """Weights (len(x), n) of samples 1 … n on [0, 1] for values x (sample 0 is the rest shape)."""
    t = np.clip(np.asarray(x, dtype=np.float64), 0.0, 1.0) * n
    k = np.arange(1, n + 1)
    return np.clip(1.0 - np.abs(t[:, None] - k[None, :]), 0.0, 1.0)


def bake_values(driver: FaceDriver, keys: list[BakedKey], curves, crank=None, gains=None) -> np.ndarray:
    """Shape-key values per frame.

    Parameters
    ----------
    curves : (F, 5) float
        Curve values per frame (as the handler read them).
    crank : (F,) float, optional
        Crank angle per frame (the jaw's crank modes); default: follow the mouth curve.
    gains : (M,) float, optional
        The gains the keys were baked with (the ``"OPENING"`` jaw depends on them).

    Returns
    -------
    (F, len(keys)) float64
    """
    c = np.clip(np.asarray(curves, dtype=np.float64), 0.0, 1.0)
    rig = driver.rig
    out = np.zeros((len(c), len(keys)))
    jaw_w = lid_w = None
    if rig.jaw is not None:
        th = [None] * len(c) if crank is None else np.asarray(crank, float)
        beta = np.array([driver.jaw_angle(cf, gains, t) for cf, t in zip(c, th)])
        jaw_w = _hat(beta / (2.0 * rig.jaw.alpha), JAW_SAMPLES)
    lid_w = {s: _hat(c[:, lid.curve], LID_SAMPLES) for s, (lid, _, _) in enumerate(driver.lids)}
    for j, key in enumerate(keys):
        if key.kind == "muscle":
            out[:, j] = c[:, rig.muscles[key.index].curve]
        elif key.kind == "jaw":
            out[:, j] = jaw_w[:, key.index - 1]
        else:
            out[:, j] = lid_w[key.side][:, key.index - 1]
    return out


def bake_error_bound(driver: FaceDriver) -> float:
    """The largest distance (object units) between the baked and the driven shape, any frame."""
    bound = 0.0
    if driver.jaw is not None and driver.jaw.index.size:
        r = float(np.linalg.norm(driver.jaw._perp, axis=1).max())
        step = 2.0 * driver.rig.jaw.alpha / JAW_SAMPLES * float(driver.jaw.weights.max())
        bound += r * step ** 2 / 8.0
    turns = [(rot, ang) for lid, upper, lower in driver.lids for rot, ang in ((upper, lid.upper_angle), (lower, lid.lower_angle))]
    turns += [(rot, lid.slide_angle) for lid, rot in driver.slides]
    for rot, ang in turns:
        if rot.index.size:
            r = float(np.linalg.norm(rot._perp, axis=1).max())
            step = abs(ang) / LID_SAMPLES * float(np.abs(rot.weights).max())
            bound += r * step ** 2 / 8.0
    return bound


ARKIT_BAKE = {
    "jawOpen": (0, None),
    "eyeBlinkLeft": (1, None),
    "eyeBlinkRight": (2, None),
    "mouthSmileLeft": (3, "L"),
    "mouthSmileRight": (3, "R"),
    "browInnerUp": (4, "frontalis_medial"),
    "browOuterUpLeft": (4, "frontalis.L"),
    "browOuterUpRight": (4, "frontalis.R"),
}
"""The ARKit shapes a rig's channels make: the curve (index into l1 … l5) at 1, and which of its muscles:
None all of them; ``"L"`` / ``"R"`` that side's (``.L`` / ``.R``) with the muscles of both sides at half
gain, so that the two sides' shapes make the whole channel's; else that muscle alone (both its sides, for
one defined on each: the medial frontalis from rig version 7 on)."""


def arkit_shapes(driver: FaceDriver, gains=None) -> dict:
    """{ARKit name: offsets (N, 3) float32} of the shapes in :data:`ARKIT_BAKE`, each its curve at 1 with
    its muscles at their gains (the rig's default gains where ``gains`` is None), the jaw at its widest
    opening for jawOpen, the lid closed for the blinks. The muscles' shares of a side are linear in their
    gains only as far as each muscle's field is, so a left and a right smile at 1 sum to the face curve
    at 1 within that."""
    rig = driver.rig
    g = rig.default_gains() if gains is None else np.asarray(gains, dtype=np.float64)
    names = [m.name for m in rig.muscles]
    out = {}
    for shape, (curve, which) in ARKIT_BAKE.items():
        if which is None:
            keep = np.ones(len(names))
        elif which in ("L", "R"):
            keep = np.array([1.0 if n.endswith("." + which) else 0.0 if n.endswith((".L", ".R")) else 0.5
                             for n in names])
        else:
            keep = np.array([1.0 if n == which or (n.endswith((".L", ".R")) and n[:-2] == which) else 0.0
                             for n in names])
        c = np.zeros(5)
        c[curve] = 1.0
        if rig.jaw is None or rig.jaw.mode in ("AMPLITUDE", "OPENING"):
            out[shape] = driver.offsets(c, g * keep)
        else:                                        # a crank mode: the crank angle that opens widest
            tries = [driver.offsets(c, g * keep, a) for a in np.linspace(0.0, 2 * np.pi, 36, endpoint=False)]
            out[shape] = max(tries, key=lambda o: float(np.abs(o).sum())) if curve == 0 else tries[0]
    return out
