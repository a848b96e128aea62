"""Known performances: smooth five-curve animations with a known answer.

Used to make the sample clip (the sample head driven by a known performance and rendered) and to
check the whole chain against it: what comes out of tracking and fitting should be what went in.
"""
from __future__ import annotations

import numpy as np

__all__ = ["laugh"]


def _bump(t, centre, width):
    return np.exp(-0.5 * ((t - centre) / width) ** 2)


def _plateau(t, start, end, ramp):
    """0 → 1 over [start, start + ramp], 1 until end − ramp, → 0 at end (smoothstep ramps)."""
    def s(x):
        x = np.clip(x, 0.0, 1.0)
        return x * x * (3 - 2 * x)
    return s((t - start) / ramp) * s((end - t) / ramp)


def laugh(n_frames: int = 156, blinks: bool = True) -> np.ndarray:
    """A laugh like the paper's (6.24 s at 25 fps by default): (F, 5) curve values in [0, 1].

    The mouth opens in three bursts, the smile (face curve) rises and holds, the brows lift in the
    middle; with ``blinks``, both eyes blink twice (slow blinks of about half a second). Every curve
    starts at 0 in frame 0 (the neutral frame) and reaches 1 somewhere, as normalised curves do.
    """
    if n_frames < 20:
        raise ValueError(f"a laugh needs at least 20 frames, got {n_frames}")
    t = np.linspace(0.0, 1.0, n_frames)
    mouth = 0.55 * _bump(t, 0.28, 0.06) + 1.0 * _bump(t, 0.52, 0.07) + 0.7 * _bump(t, 0.76, 0.06)
    face = _plateau(t, 0.1, 0.95, 0.2) * (0.85 + 0.15 * _bump(t, 0.55, 0.12))
    brow = _bump(t, 0.5, 0.12)
    eyes = (_bump(t, 0.35, 0.025) + _bump(t, 0.82, 0.025)) if blinks else np.zeros_like(t)
    curves = np.stack([mouth, eyes, eyes, face, brow], axis=1)
    curves -= curves[0]                                         # neutral at frame 0
    peak = curves.max(axis=0)
    curves = np.where(peak > 0, curves / np.where(peak > 0, peak, 1), 0.0)
    return np.clip(curves, 0.0, 1.0)
