"""Least-squares fits of the raw curve samples (SPEC §2, "Fitting").

The paper fits one polynomial of degree 15 in the frame number to each curve and clamps it to [0, 1].
Done naively over raw frame numbers that is hopelessly ill-conditioned (frame 150¹⁵ ≈ 4·10³²); here
every polynomial is fitted in the Legendre basis over its own domain mapped to [−1, 1], whose
Vandermonde matrix is well conditioned at any length.

A single degree-15 polynomial can follow about seven rises and falls: enough for the paper's 6.24 s
clip, not for minutes of talking. For long clips there are two more modes:

``"WINDOWED"`` (the long-clip default)
    Overlapping windows (default 60 frames, half overlapping), each with its own degree-15 Legendre
    polynomial, blended with Hann weights that form a partition of unity. Keeps the paper's "a table
    of polynomial coefficients reproduces the performance": one 16-row table per window.
``"SPLINE"``
    A cubic smoothing spline whose smoothing is chosen by generalised cross-validation
    (:func:`scipy.interpolate.make_smoothing_spline`). Adapts its smoothing to the data, but costs
    about 50× more than ``"WINDOWED"`` (5–8 s per curve at 18,000 frames).

``"AUTO"`` (the default) uses the paper's global polynomial up to ``poly_max_frames`` frames (200,
8 s at 25 fps) and ``"WINDOWED"`` beyond; on a short clip where the polynomial loses a peak of the raw
samples (``keep_peak``), the smoothing spline instead. The result says which mode it used and why.

Error bound of the long-clip mode (tested in ``tests/core/test_fitting.py``): for a curve in [0, 1]
whose content lies below 2 Hz at 25 fps (periods of 12.5 frames and longer), sampled with white noise
of standard deviation σ ≤ 0.05, the ``"WINDOWED"`` fit with its default 60-frame windows has an RMS
error against the true curve of at most 0.5·σ + 0.005 and a largest error of at most 2.5·σ + 0.015,
for clips up to 18,000 frames (12 minutes at 25 fps).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.polynomial import legendre

__all__ = ["FitSettings", "CurveFit", "fit_curves", "PAPER_DEGREE", "FIT_MODES"]

PAPER_DEGREE = 15
FIT_MODES = ("AUTO", "POLYNOMIAL", "WINDOWED", "SPLINE")


@dataclass(frozen=True)
class FitSettings:
    """How to fit the raw curve samples.

    Attributes
    ----------
    mode : {"AUTO", "POLYNOMIAL", "WINDOWED", "SPLINE"}
        See the module docstring. ``"POLYNOMIAL"`` is the paper's method.
    degree : int
        Polynomial degree (``"POLYNOMIAL"`` and ``"WINDOWED"``); the paper's 15. Lowered to
        ``n - 1`` for a series of ``n`` samples, with a warning.
    poly_max_frames : int
        ``"AUTO"`` uses the global polynomial for clips of at most this many frames (default 200,
        8 s at 25 fps; the paper's clip has 156) and ``"WINDOWED"`` beyond.
    window : int
        Window length in frames for ``"WINDOWED"`` (default 60, 2.4 s at 25 fps).
    smoothing : float or None
        ``"SPLINE"`` smoothing parameter λ (scipy's ``lam``); None chooses it per curve by
        generalised cross-validation.
    clamp : bool
        Clamp fitted values to [0, 1] (the paper does).
    keep_peak : float
        ``"AUTO"`` on a short clip: where the paper's polynomial keeps less than this share of a curve's
        peak (a blink, a quick opening: narrower than a degree-15 polynomial can follow over the
        clip) and the smoothing spline keeps it, the spline is used instead, and the reason says so.
        0 never switches.
    """

    mode: str = "AUTO"
    degree: int = PAPER_DEGREE
    poly_max_frames: int = 200
    window: int = 60
    smoothing: float | None = None
    clamp: bool = True
    keep_peak: float = 0.8

    def __post_init__(self):
        if self.mode not in FIT_MODES:
            raise ValueError(f"fit mode must be one of {FIT_MODES}, got {self.mode!r}")
        if not (isinstance(self.degree, (int, np.integer)) and self.degree >= 0):
            raise ValueError(f"fit degree must be a non-negative integer, got {self.degree!r}")
        if self.window < 4:
            raise ValueError(f"fit window must be at least 4 frames, got {self.window}")
        if self.poly_max_frames < 2:
            raise ValueError(f"poly_max_frames must be at least 2, got {self.poly_max_frames}")
        if self.smoothing is not None and not (self.smoothing >= 0 and math.isfinite(self.smoothing)):
            raise ValueError(f"smoothing must be a finite λ ≥ 0 or None, got {self.smoothing!r}")


@dataclass
class CurveFit:
    """A fitted set of curves, evaluable at any frame, and storable as plain data.

    Attributes
    ----------
    mode : str
        The mode actually used (never ``"AUTO"``).
    reason : str
        Why that mode (and degree) was used, for the user.
    frames : (2,) float
        First and last frame of the fitted range.
    degree : int
        Polynomial degree used (``"POLYNOMIAL"`` / ``"WINDOWED"``), 3 for ``"SPLINE"``.
    data : dict
        Mode-specific coefficients (plain lists, JSON-ready):
        ``"POLYNOMIAL"``: ``coefficients`` (degree+1, C) Legendre coefficients over ``frames``;
        ``"WINDOWED"``: ``windows`` (W, 2) frame ranges and ``coefficients`` (W, degree+1, C);
        ``"SPLINE"``: ``knots`` (K,) and ``coefficients`` (K-4, C) of a cubic B-spline.
    clamp : bool
        Whether :meth:`evaluate` clamps to [0, 1].
    warnings : list of str
        Things the user should know (degree lowered, rank deficiency …).
    """

    mode: str
    reason: str
    frames: tuple[float, float]
    degree: int
    data: dict
    clamp: bool = True
    warnings: list[str] = field(default_factory=list)

    @property
    def coefficients(self) -> np.ndarray:
        """The coefficient table: (degree+1, C) for ``"POLYNOMIAL"`` (the paper's 16 × 5)."""
        return np.asarray(self.data["coefficients"], dtype=np.float64)

    def evaluate(self, frames) -> np.ndarray:
        """Evaluate the fitted curves.

        Parameters
        ----------
        frames : (F,) array_like of float
            Frame numbers (fractional frames allowed). Outside the fitted range the curves hold
            their end values.

        Returns
        -------
        (F, C) float64
            Curve values, clamped to [0, 1] if :attr:`clamp`.
        """
        x = np.clip(np.atleast_1d(np.asarray(frames, dtype=np.float64)), self.frames[0], self.frames[1])
        if self.mode == "POLYNOMIAL":
            y = _legendre_eval(x, self.frames, self.coefficients)
        elif self.mode == "WINDOWED":
            y = _windowed_eval(x, np.asarray(self.data["windows"], float), self.coefficients)
        elif self.mode == "SPLINE":
            from scipy.interpolate import BSpline

            y = BSpline(np.asarray(self.data["knots"], float), self.coefficients, 3, extrapolate=False)(x)
        else:
            raise ValueError(f"unknown fit mode {self.mode!r}")
        return np.clip(y, 0.0, 1.0) if self.clamp else y

    def to_dict(self) -> dict:
        """Plain-data form (JSON-ready), the inverse of :meth:`from_dict`."""
        return {"mode": self.mode, "reason": self.reason, "frames": list(self.frames),
                "degree": self.degree, "data": self.data, "clamp": self.clamp,
                "warnings": list(self.warnings)}

    @classmethod
    def from_dict(cls, d: dict) -> "CurveFit":
        return cls(mode=d["mode"], reason=d["reason"], frames=(float(d["frames"][0]), float(d["frames"][1])),
                   degree=int(d["degree"]), data=d["data"], clamp=bool(d.get("clamp", True)),
                   warnings=list(d.get("warnings", [])))


def fit_curves(frames, samples, settings: FitSettings = FitSettings(), weights=None) -> CurveFit:
    """Fit curves to raw samples.

    Parameters
    ----------
    frames : (F,) array_like of float
        Frame numbers of the samples, strictly increasing.
    samples : (F,) or (F, C) array_like of float
        Raw samples, one column per curve. Must be finite (bridge gaps first, see
        :func:`facedrive_addon.core.curves.bridge_gaps`).
    settings : FitSettings
    weights : (F,) array_like of float, optional
        Non-negative sample weights (default all 1).

    Returns
    -------
    CurveFit

    Raises
    ------
    ValueError
        Fewer than 2 frames, shapes that do not match, non-finite samples, frames not increasing.
    """
    x = np.asarray(frames, dtype=np.float64)
    y = np.asarray(samples, dtype=np.float64)
    if y.ndim == 1:
        y = y[:, None]
    if x.ndim != 1 or y.ndim != 2 or y.shape[0] != x.shape[0]:
        raise ValueError(f"frames must be (F,) and samples (F,) or (F, C); got {x.shape} and {np.shape(samples)}")
    n = x.shape[0]
    if n < 2:
        raise ValueError(f"a curve needs at least 2 frames to fit, got {n}")
    if not (np.all(np.isfinite(x)) and np.all(np.diff(x) > 0)):
        raise ValueError("frame numbers must be finite and strictly increasing")
    if not np.all(np.isfinite(y)):
        bad = np.unique(np.nonzero(~np.isfinite(y))[1]).tolist()
        raise ValueError(f"curve samples contain NaN or infinite values (columns {bad}); bridge gaps before fitting")
    w = np.ones(n) if weights is None else np.asarray(weights, dtype=np.float64)
    if w.shape != (n,) or not np.all(np.isfinite(w)) or np.any(w < 0) or not np.any(w > 0):
        raise ValueError(f"weights must be (F,) = ({n},), finite, non-negative and not all zero")

    mode, reason = _choose_mode(n, settings)
    warnings: list[str] = []
    span = (float(x[0]), float(x[-1]))
    if mode == "POLYNOMIAL":
        degree = _usable_degree(settings.degree, n, warnings)
        coef = _legendre_fit(x, y, w, span, degree, warnings)
        data = {"coefficients": coef.tolist()}
        reason += f"; degree {degree}"
        if settings.mode == "AUTO":
            lost = _lost_peak(x, y, w, CurveFit(mode=mode, reason=reason, frames=span, degree=degree, data=data,
                                                clamp=settings.clamp), settings.keep_peak)
            if lost is not None:
                # A short clip's blink or quick opening is narrower than a degree-15 polynomial can follow.
                k, kept, frame, spline = lost
                mode, degree, data = "SPLINE", 3, spline
                reason += (f", which kept {100 * kept:.0f}% of curve {k + 1}'s peak at frame {frame:g}: a "
                           "smoothing spline keeps the peaks instead; cubic smoothing spline, λ by generalised "
                           "cross-validation")
    elif mode == "WINDOWED":
        degree, windows, coefs = _windowed_fit(x, y, w, settings, warnings)
        data = {"windows": windows.tolist(), "coefficients": coefs.tolist()}
        reason += f"; {len(windows)} windows of {settings.window} frames, degree {degree}"
    else:
        knots, coefs = _spline_fit(x, y, w, settings.smoothing)
        degree = 3
        data = {"knots": knots.tolist(), "coefficients": coefs.tolist()}
        reason += "; cubic smoothing spline, " + (
            "λ by generalised cross-validation" if settings.smoothing is None else f"λ = {settings.smoothing:g}")
    return CurveFit(mode=mode, reason=reason, frames=span, degree=degree, data=data,
                    clamp=settings.clamp, warnings=warnings)


# --- mode choice -------------------------------------------------------------------------------

def _lost_peak(x, y, w, fit: "CurveFit", keep: float):
    """The first curve whose polynomial fit keeps less than ``keep`` of a raw peak that a smoothing spline
    (its smoothing chosen by cross-validation, i.e. by what in the samples is signal) keeps: (column,
    share kept, frame, the spline's data), or None. A peak is the largest sample after a 3-sample median
    (a single stray sample is no peak), where it is at least 0.2 (below, the curve hardly moves);
    tracking noise, which the spline smooths away too, is no lost peak."""
    from scipy.ndimage import median_filter

    if keep <= 0 or len(x) < 5:
        return None
    smooth = median_filter(y, size=(3, 1), mode="nearest")
    poly = fit.evaluate(x)
    data = spline = None
    for k in range(y.shape[1]):
        i = int(np.argmax(smooth[:, k]))
        peak = smooth[i, k]
        near = slice(max(i - 2, 0), i + 3)
        if peak < 0.2 or poly[near, k].max() >= keep * peak:
            continue
        if spline is None:
            knots, coefs = _spline_fit(x, y, w, None)
            data = {"knots": knots.tolist(), "coefficients": coefs.tolist()}
            spline = CurveFit(mode="SPLINE", reason="", frames=fit.frames, degree=3, data=data,
                              clamp=fit.clamp).evaluate(x)
        if spline[near, k].max() >= keep * peak:
            return k, float(poly[near, k].max() / peak), float(x[i]), data
    return None


def _choose_mode(n: int, s: FitSettings) -> tuple[str, str]:
    if s.mode != "AUTO":
        return s.mode, f"{s.mode.lower()} fit chosen in the settings ({n} frames)"
    if n <= s.poly_max_frames:
        return "POLYNOMIAL", (f"{n} frames ≤ {s.poly_max_frames}: the paper's single polynomial")
    return "WINDOWED", (f"{n} frames > {s.poly_max_frames}: one degree-{s.degree} polynomial cannot "
                        f"follow a clip this long")


def _usable_degree(degree: int, n: int, warnings: list[str]) -> int:
    if degree > n - 1:
        warnings.append(f"only {n} frames: polynomial degree lowered from {degree} to {n - 1}")
        return n - 1
    return int(degree)


# --- global polynomial (the paper) -------------------------------------------------------------

def _to_unit(x: np.ndarray, span: tuple[float, float]) -> np.ndarray:
    a, b = span
    return (2.0 * x - (a + b)) / (b - a)


def _legendre_fit(x, y, w, span, degree, warnings) -> np.ndarray:
    """Weighted least squares in the Legendre basis over ``span`` mapped to [−1, 1]; (degree+1, C).

    numpy's ``legfit`` weights residuals by ``w`` (so ``√weights`` gives weighted least squares) and
    scales its columns; ``full=True`` returns the rank instead of warning.
    """
    coef, (_, rank, _, _) = legendre.legfit(_to_unit(x, span), y, degree, w=np.sqrt(w), full=True)
    if rank < degree + 1:
        warnings.append(f"the degree-{degree} fit is rank deficient (rank {rank}): too few distinct weighted samples")
    return np.asarray(coef).reshape(degree + 1, -1)


def _legendre_eval(x: np.ndarray, span, coef: np.ndarray) -> np.ndarray:
    if span[1] == span[0]:
        return np.broadcast_to(coef[0], (x.shape[0], coef.shape[1])).copy()
    return legendre.legvander(_to_unit(x, span), coef.shape[0] - 1) @ coef


# --- windowed polynomials ----------------------------------------------------------------------

def _window_ranges(first: float, last: float, length: int) -> np.ndarray:
    """Half-overlapping windows ``[a, a + length - 1]`` covering [first, last]; (W, 2)."""
    span = last - first
    if span <= length - 1:
        return np.array([[first, last]])
    hop = length / 2.0
    count = int(math.ceil((span - (length - 1)) / hop)) + 1
    starts = first + np.linspace(0.0, span - (length - 1), count)
    return np.stack([starts, starts + length - 1], axis=1)


def _hann_weights(x: np.ndarray, windows: np.ndarray) -> np.ndarray:
    """Blend weights (F, W): a Hann bump per window, normalised to sum to 1 at every frame.

    The first and last window stay at full weight towards the clip's ends, so the ends are covered.
    """
    a, b = windows[:, 0][None, :], windows[:, 1][None, :]
    u = (x[:, None] - a) / (b - a)                      # 0…1 across each window
    inside = (u >= -1e-9) & (u <= 1 + 1e-9)
    wgt = np.where(inside, np.sin(np.pi * np.clip(u, 0, 1)) ** 2, 0.0)
    # No neighbour shares the outer half of the first and last window: full weight there.
    wgt[:, 0] = np.where(inside[:, 0] & (u[:, 0] <= 0.5), 1.0, wgt[:, 0])
    wgt[:, -1] = np.where(inside[:, -1] & (u[:, -1] >= 0.5), 1.0, wgt[:, -1])
    total = wgt.sum(axis=1, keepdims=True)
    total[total == 0] = 1.0
    return wgt / total


def _windowed_fit(x, y, w, s: FitSettings, warnings):
    windows = _window_ranges(x[0], x[-1], s.window)
    degree = None
    coefs = []
    for a, b in windows:
        inside = (x >= a - 1e-9) & (x <= b + 1e-9)
        m = int(inside.sum())
        d = min(s.degree, m - 1)
        if degree is None or d < degree:
            degree = d
        coefs.append((inside, (a, b)))
    if degree < s.degree:
        warnings.append(f"windows of {s.window} frames hold too few samples: degree lowered from {s.degree} to {degree}")
    table = np.empty((len(windows), degree + 1, y.shape[1]))
    for k, (inside, span) in enumerate(coefs):
        table[k] = _legendre_fit(x[inside], y[inside], w[inside], span, degree, warnings)
    return degree, windows, table


def _windowed_eval(x: np.ndarray, windows: np.ndarray, table: np.ndarray) -> np.ndarray:
    blend = _hann_weights(x, windows)
    out = np.zeros((x.shape[0], table.shape[2]))
    for k, (a, b) in enumerate(windows):
        sel = blend[:, k] > 0
        if np.any(sel):
            out[sel] += blend[sel, k, None] * _legendre_eval(np.clip(x[sel], a, b), (a, b), table[k])
    return out


# --- smoothing spline --------------------------------------------------------------------------

def _spline_fit(x, y, w, lam):
    from scipy.interpolate import make_smoothing_spline

    knots = None
    coefs = []
    for c in range(y.shape[1]):
        col = y[:, c]
        if np.ptp(col) == 0:            # a constant curve: GCV is undefined, the answer is not
            spl = make_smoothing_spline(x, col, w=w, lam=1.0)
        else:
            spl = make_smoothing_spline(x, col, w=w, lam=lam)
        if knots is None:
            knots = spl.t
        coefs.append(spl.c)
    return np.asarray(knots), np.stack(coefs, axis=1)
