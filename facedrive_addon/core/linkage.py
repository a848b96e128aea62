"""The jaw: the paper's space-bar (crank-rocker) linkage (SPEC §4; paper §1.2, eqs. 4–6).

O is the jaw pivot, OC a fixed link, BC a crank turning about C by θ2. With BC = OC · sin α (our
choice, so the mouth is closed at θ2 = 0):

    OB' = sqrt(OC² + BC² − 2 · OC · BC · cos(π/2 − α + θ2))          (4)
    θ1  = ± arccos((OB'² + OC² − BC²) / (2 · OB' · OC))               (5)
    β   = α − θ1                                                      (6)

θ1 takes the sign of the side of line OC on which B' lies, which is the sign of cos(θ2 − α); so over
one turn of the crank β sweeps [0, 2α] and back with a non-uniform speed, reaching 2α at
θ2 = π + 2α (:func:`crank_at_widest`). The linkage is scale-free: only α matters.

β is the jaw opening angle: the lower-jaw vertices rotate by (weight × β) about the jaw axis through O
(:class:`facedrive_addon.core.rotation.Rotor`).

Crank modes (how θ2 follows time or the mouth curve l1):

``"AMPLITUDE"`` (our default, SPEC §4)
    θ2 = θ2_max · l1(t), θ2_max = π + 2α: the video sets how wide, the linkage shapes the speed.
    A pure function of the frame's l1 value. The opening is an S-shaped function of l1 (β/2α is
    0.03 at l1 = 0.1, 0.5 at 0.5, 0.97 at 0.9): small openings of speech are damped.
``"OPENING"`` (our option)
    The mouth opens as wide as the video did: the mouth curve is itself the measured opening, so
    the lip middles part by l1 × the jaw's widest opening. Where the rig knows its lip vertices,
    :meth:`.drive.FaceDriver.jaw_angle` takes the share the other muscles already open (a smile
    lifts the upper lip) off the jaw's; without them β = 2α · l1. The crank turns to match
    (:func:`crank_opening`). A pure function of the frame's curve values.
``"CONTINUOUS"`` (paper)
    θ2 = ω · t, ω = 2π/3 rad/s by default: the jaw opens and closes on its own.
``"CURVE"`` (paper, "discontinuous")
    The crank turns at +ω while l1 rises and at −ω while it falls (ω changes sign where dl1/dt
    does), holds where l1 is flat, and stays within [0, θ2_max]. θ2 at a frame depends on the curve
    up to that frame: :func:`crank_from_curve` integrates it over the whole sampled curve.
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["jaw_angle", "crank_at_widest", "crank_continuous", "crank_from_curve", "crank_amplitude",
           "crank_opening", "crank_of_mouth", "JAW_MODES", "FRAME_LOCAL_MODES", "DEFAULT_OMEGA"]

JAW_MODES = ("AMPLITUDE", "OPENING", "CONTINUOUS", "CURVE")
FRAME_LOCAL_MODES = ("AMPLITUDE", "OPENING")
"""Modes whose crank angle is a function of the frame's l1 alone (no crank series needed)."""
DEFAULT_OMEGA = 2.0 * math.pi / 3.0
"""The paper's crank speed ω = 2π/3 rad/s."""


def _check_alpha(alpha: float) -> float:
    a = float(alpha)
    if not (math.isfinite(a) and 0.0 < a < math.pi / 2):
        raise ValueError(f"jaw half-opening α must lie in (0, π/2) radians, got {alpha!r}")
    return a


def jaw_angle(theta2, alpha: float):
    """Jaw opening β for crank angle θ2 (eqs. 4–6 with the signed θ1).

    Parameters
    ----------
    theta2 : float or array of float
        Crank angle, radians (any value; periodic in 2π).
    alpha : float
        Half the largest opening, radians, in (0, π/2).

    Returns
    -------
    float or array: β in [0, 2α], radians.
    """
    a = _check_alpha(alpha)
    if isinstance(theta2, (float, int)):
        return _jaw_angle_scalar(float(theta2), a)
    t2 = np.asarray(theta2, dtype=np.float64)
    if not np.all(np.isfinite(t2)):
        raise ValueError("crank angle θ2 contains NaN or infinite values")
    oc = 1.0
    bc = oc * math.sin(a)
    ob = np.sqrt(oc * oc + bc * bc - 2.0 * oc * bc * np.cos(math.pi / 2 - a + t2))              # (4)
    theta1 = np.arccos(np.clip((ob * ob + oc * oc - bc * bc) / (2.0 * ob * oc), -1.0, 1.0))    # (5)
    theta1 = np.where(np.cos(t2 - a) >= 0.0, theta1, -theta1)
    beta = a - theta1                                                                           # (6)
    beta = np.where(beta > CLOSED, beta, 0.0)
    beta = np.clip(beta, 0.0, 2.0 * a)
    return float(beta) if beta.ndim == 0 else beta


def _jaw_angle_scalar(t2: float, a: float) -> float:
    """:func:`jaw_angle` for one crank angle, in plain floats (the per-frame handler's path: the
    array path costs tens of microseconds of numpy overhead for a single value)."""
    if not math.isfinite(t2):
        raise ValueError("crank angle θ2 contains NaN or infinite values")
    oc = 1.0
    bc = oc * math.sin(a)
    ob = math.sqrt(oc * oc + bc * bc - 2.0 * oc * bc * math.cos(math.pi / 2 - a + t2))
    theta1 = math.acos(min(1.0, max(-1.0, (ob * ob + oc * oc - bc * bc) / (2.0 * ob * oc))))
    if math.cos(t2 - a) < 0.0:
        theta1 = -theta1
    beta = a - theta1
    return min(2.0 * a, beta) if beta > CLOSED else 0.0


CLOSED = 1e-12
"""Radians: a β below this is the closed jaw, exactly 0 (at θ2 = 0 rounding leaves ±1e-17, which would
move the rest shape)."""


def crank_at_widest(alpha: float) -> float:
    """θ2_max = π + 2α, the crank angle at which β = 2α (the widest opening)."""
    return math.pi + 2.0 * _check_alpha(alpha)


def crank_amplitude(l1, alpha: float):
    """``"AMPLITUDE"`` mode: θ2 = θ2_max · l1 (l1 clamped to [0, 1])."""
    return crank_at_widest(alpha) * np.clip(np.asarray(l1, dtype=np.float64), 0.0, 1.0)


_INVERSE_SAMPLES = 4097
_inverse_cache: dict = {}


def crank_opening(l1, alpha: float):
    """``"OPENING"`` mode: the θ2 in [0, θ2_max] at which ``jaw_angle(θ2) = 2α · l1`` (l1 clamped).

    β rises monotonically over [0, θ2_max], so the inverse is one-valued; it is tabulated once per α
    (4097 samples, piecewise linear: error below 1e-5 rad in β).
    """
    a = _check_alpha(alpha)
    table = _inverse_cache.get(a)
    if table is None:
        theta = np.linspace(0.0, crank_at_widest(a), _INVERSE_SAMPLES)
        beta = np.maximum.accumulate(jaw_angle(theta, a))
        table = _inverse_cache.setdefault(a, (beta, theta))
    beta, theta = table
    y = np.clip(np.asarray(l1, dtype=np.float64), 0.0, 1.0)
    out = np.interp(2.0 * a * y, beta, theta)
    return float(out) if out.ndim == 0 else out


def crank_of_mouth(mode: str, l1, alpha: float):
    """θ2 of a frame-local mode (:data:`FRAME_LOCAL_MODES`) for mouth curve value(s) ``l1``."""
    if mode == "AMPLITUDE":
        return crank_amplitude(l1, alpha)
    if mode == "OPENING":
        return crank_opening(l1, alpha)
    raise ValueError(f"jaw mode {mode!r} is not a function of the mouth curve alone ({FRAME_LOCAL_MODES})")


def crank_continuous(t_s, omega: float = DEFAULT_OMEGA):
    """``"CONTINUOUS"`` mode: θ2 = ω · t (t in seconds from the start of the clip)."""
    return float(omega) * np.asarray(t_s, dtype=np.float64)


def crank_from_curve(l1, dt_s: float, alpha: float, omega: float = DEFAULT_OMEGA) -> np.ndarray:
    """``"CURVE"`` mode: integrate the crank over a sampled mouth curve.

    Parameters
    ----------
    l1 : (F,) float
        The mouth curve at consecutive frames.
    dt_s : float
        Time between frames, seconds (1 / fps), > 0.
    alpha : float
        Jaw half-opening, radians.
    omega : float
        Crank speed, rad/s, > 0.

    Returns
    -------
    (F,) float: θ2 per frame, starting at 0 (closed), turning at +ω while l1 rises and −ω while it
    falls, holding where l1 is flat (e.g. where the fit is clamped at 0), clamped to [0, θ2_max].
    """
    y = np.asarray(l1, dtype=np.float64)
    if y.ndim != 1 or y.size < 1 or not np.all(np.isfinite(y)):
        raise ValueError("the mouth curve must be a finite (F,) series with F ≥ 1")
    if not (dt_s > 0 and math.isfinite(dt_s)):
        raise ValueError(f"frame time dt_s must be > 0, got {dt_s!r}")
    if not (omega > 0 and math.isfinite(omega)):
        raise ValueError(f"crank speed ω must be > 0, got {omega!r}")
    top = crank_at_widest(alpha)
    direction = np.sign(np.diff(y))
    theta = np.zeros(y.size)
    for j in range(1, y.size):
        theta[j] = min(top, max(0.0, theta[j - 1] + direction[j - 1] * omega * dt_s))
    return theta
