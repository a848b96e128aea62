"""The head's own motion per frame, from the tracked points: turn, nod, tilt, and where the head is.

The pose is fitted to the nose tip and the outer eye corners, which no expression moves, as a scaled
orthographic view of the neutral frame's own points given this face's depths as its shape on the image
tells them (:func:`face_depth`).
The neutral frame is taken as seen from the front: every pose is relative to it.

Camera frame: x to the image's right, y up, z toward the camera (right-handed). Lengths are in the
neutral frame's eye-corner distances (the distance between P9 and P10 there).

The calibrated curves take this pose out of the points (:func:`facedrive_addon.core.curves.frontal`);
:func:`head_pose` gives it to whoever moves the head (the face object's rotation and location).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import points as P

__all__ = ["FACE_DEPTH", "HeadPose", "axis_angle", "depth_features", "face_depth", "fit_pose", "fit_pinhole", "head_pose", "pose_in_object", "smooth_pose", "turn_degrees"]

FACE_DEPTH = (-0.138, -0.17, -0.323, -0.323, -0.406, -0.406, -0.42, -0.42, -0.501, -0.501, -0.37, -0.37,
              -0.578, -0.578, 0.0)
"""How far each point lies toward a camera in front of the face (eye distances, the nose tip at 0) on
ICT-FaceKit's neutral (``scripts/derive_full_range.py``): the face-shape model's (:mod:`.shape`). The
pose uses each face's own (:func:`face_depth`)."""

_MODEL = None


_READ = [p.index for p in P.POINTS if p.id not in ("N", "P5", "P6", "P7", "P8")]
"""The points the depth model reads: all but the nose tip (the origin) and the lids, which a tracker
holds least well and which tell the depths little (0.033 eye distances at the eye corners without them,
0.031 with, on the validation faces)."""


def depth_features(points) -> np.ndarray:
    """What the depth model reads of a face seen from the front: (F, 20) the points of :data:`_READ`
    relative to the nose tip, in the eye-corner frame (x from P10 to P9, y at right angles and up,
    unit the corners' distance), so that a mirrored view, a tilt or the face's size changes nothing.

    ``points``: (F, 15, 2), y up (any unit and origin)."""
    q = np.asarray(points, dtype=np.float64)
    ax = q[:, P.index_of("P9")] - q[:, P.index_of("P10")]
    e = np.hypot(ax[:, 0], ax[:, 1])
    u = ax / e[:, None]
    v = np.stack([-u[:, 1], u[:, 0]], axis=1)
    v *= np.where(v[:, 1] < 0, -1.0, 1.0)[:, None]                 # up, also where the view is mirrored
    rel = (q - q[:, P.NOSE:P.NOSE + 1]) / e[:, None, None]
    f = np.stack([np.einsum("fpk,fk->fp", rel, u), np.einsum("fpk,fk->fp", rel, v)], axis=-1)
    return f[:, _READ].reshape(len(q), -1)


def face_depth(neutral) -> np.ndarray:
    """Each point's depth toward the camera (15,), nose tip 0, in eye distances, for the face whose
    neutral frame shows these points (15, 2), y up: a linear function of its shape
    (``face_depth.json``, fitted on faces sampled from ICT-FaceKit's identities by
    ``scripts/derive_face_depth.py``), held within the depths of the faces it was fitted on.

    Only for a face whose shape is like theirs: beyond the Mahalanobis distance that 99% of them stay
    within, the depths go back to the one table (:data:`FACE_DEPTH`) by degrees, reaching it at twice
    that distance, rather than extrapolate (points marked by other conventions than ICT's, a stylised
    head)."""
    global _MODEL
    if _MODEL is None:
        import json
        from pathlib import Path

        m = json.loads((Path(__file__).with_name("face_depth.json")).read_text())
        _MODEL = tuple(np.asarray(m[k], dtype=np.float64)
                       for k in ("weights", "bias", "lowest", "highest", "mean", "inverse_covariance", "typical"))
    W, b, lo, hi, mean, inverse, typical = _MODEL
    f = depth_features(np.asarray(neutral, dtype=np.float64)[None])[0]
    trust = float(np.clip(2.0 - (f - mean) @ inverse @ (f - mean) / typical, 0.0, 1.0))
    table = np.asarray(FACE_DEPTH)
    d = table + trust * (np.clip(f @ W + b, lo, hi) - table)
    d[P.NOSE] = 0.0
    return d


RIGID = (P.NOSE, P.index_of("P9"), P.index_of("P10"))
"""The points the pose is fitted to: the nose tip and the outer eye corners."""

MAX_TURN = np.radians(60.0)
"""A fitted rotation beyond this is a tracking slip, not a pose (the frame is left without one)."""

MAX_SCALE = 10.0
"""A frame whose face is fitted this many times larger or smaller than the neutral frame's is a tracking
slip, not a pose (the frame is left without one)."""

MAX_RESIDUAL = 0.02
"""Eye distances: where the fitted pose misses one of its three points by more, it is no pose."""


def rotations(rv) -> np.ndarray:
    """(F, 3) rotation vectors → (F, 3, 3) matrices."""
    from scipy.spatial.transform import Rotation

    return Rotation.from_rotvec(np.asarray(rv, dtype=np.float64)).as_matrix()


def fit_pose(y, neutral: int = 0, depth=None):
    """Fit each frame's pose to the neutral frame's head.

    Parameters
    ----------
    y : (F, 15, 2) float
        Points in the neutral frame's eye distances, y up, any common origin.
    neutral : int
    depth : (15,) float, optional
        The points' depths (eye distances toward the camera, nose tip 0); default this face's
        (:func:`face_depth` of the neutral frame).

    Returns
    -------
    X : (15, 3) the neutral head in 3D (its points with their depths);
    rotvec : (F, 3) rotation vectors (camera frame) taking the neutral head to the frame's;
    log_scale : (F,) log of the frame's scale against the neutral's (> 0: nearer the camera);
    shift : (F, 2) where the neutral nose tip went, in the image plane;
    ok : (F,) bool, False where no pose explains the three points (a tracking slip): the other
    outputs there are the front view's (rotation 0, the eye corners' scale, the nose tip's shift).
    """
    y = np.asarray(y, dtype=np.float64)
    X = np.c_[y[neutral], face_depth(y[neutral]) if depth is None else np.asarray(depth, dtype=np.float64)]
    n = len(y)
    rig = list(RIGID)
    # Batched Gauss–Newton on (rotation vector, log scale, shift), 6 equations for 6 unknowns per frame.
    prm = np.zeros((n, 6))

    def resid(q):
        R = rotations(q[:, :3])
        # A scale beyond MAX_SCALE either way is no head: its residuals are not finite.
        top = np.log(MAX_SCALE)
        s = np.where(np.abs(q[:, 3]) <= top, np.exp(np.clip(q[:, 3], -top, top)), np.inf)
        proj = s[:, None, None] * (X[rig] @ R.transpose(0, 2, 1))[:, :, :2] + q[:, None, 4:6]
        return (proj - y[:, rig]).reshape(n, -1)

    prm[:, 4:6] = y[:, P.NOSE] - X[P.NOSE, :2]
    prm = _gauss_newton(resid, prm)
    ok = _explains(resid, prm)
    if not ok.all():
        i9, i10 = P.index_of("P9"), P.index_of("P10")
        off = ~ok
        prm[off] = 0.0
        size = np.linalg.norm(y[off, i9] - y[off, i10], axis=1)
        prm[off, 3] = np.log(np.clip(size, 1.0 / MAX_SCALE, MAX_SCALE))
        prm[off, 4:6] = y[off, P.NOSE] - X[P.NOSE, :2]
    return X, prm[:, :3], prm[:, 3], prm[:, 4:6], ok


def _gauss_newton(resid, prm, steps=12):
    """Batched Gauss–Newton on ``prm`` (F, 6): ``resid(prm)`` (F, 6) residuals, numeric Jacobians.

    A frame whose fit runs away (points no head can make: its residuals not finite) is left as NaN; the
    other frames go on."""
    prm = np.array(prm, dtype=np.float64)
    dead = ~np.isfinite(prm).all(axis=1)
    prm[dead] = 0.0
    with np.errstate(all="ignore"):
        for _ in range(steps):
            r0 = resid(prm)
            J = np.empty((len(prm), r0.shape[1], prm.shape[1]))
            for k in range(prm.shape[1]):
                d = np.zeros(prm.shape[1])
                d[k] = 1e-6
                J[..., k] = (resid(prm + d) - r0) / 1e-6
            H = J.transpose(0, 2, 1) @ J + 1e-9 * np.eye(prm.shape[1])
            g = (J.transpose(0, 2, 1) @ r0[..., None])[..., 0]
            dead |= ~(np.isfinite(H).all(axis=(1, 2)) & np.isfinite(g).all(axis=1))
            live = np.flatnonzero(~dead)
            try:
                step = np.linalg.solve(H[live], g[live][..., None])[..., 0]
            except np.linalg.LinAlgError:                   # a singular frame: the least-squares step
                step = (np.linalg.pinv(H[live]) @ g[live][..., None])[..., 0]
            prm[live] -= step
            dead |= ~np.isfinite(prm).all(axis=1)
            prm[dead] = 0.0
    prm[dead] = np.nan
    return prm


def _explains(resid, prm) -> np.ndarray:
    """(F,) bool: the frames whose fitted pose ``prm`` (rotation vector first) explains the three points
    within :data:`MAX_RESIDUAL` with a turn within :data:`MAX_TURN` (NaN: no pose was found)."""
    found = np.isfinite(prm).all(axis=1)
    q = np.where(found[:, None], prm, 0.0)
    return found & (np.abs(resid(q)).max(axis=1) <= MAX_RESIDUAL) & (np.linalg.norm(q[:, :3], axis=1) <= MAX_TURN)


def fit_pinhole(y, neutral: int, focal: float, depth=None):
    """Each frame's pose as a pinhole camera sees the head: the perspective counterpart of
    :func:`fit_pose`, for a known focal length.

    Parameters
    ----------
    y : (F, 15, 2) float
        Points in the neutral frame's eye distances, y up, relative to the optical centre.
    neutral : int
    focal : float
        The focal length in the neutral frame's eye distances (pixels over the neutral eye-corner
        distance in pixels).
    depth : (15,) float, optional
        As for :func:`fit_pose`.

    Returns
    -------
    rotvec : (F, 3) rotation vectors (camera frame) of the head about its neutral nose tip;
    translation : (F, 3) how far the nose tip moved (camera frame, z toward the camera), in the head's
    eye distances (the neutral head stands about ``focal`` of them from the camera);
    ok : (F,) bool, False where no pose explains the three points (a tracking slip): there the
    rotation is 0 and the translation the nose tip's.
    """
    y = np.asarray(y, dtype=np.float64)
    depth = face_depth(y[neutral]) if depth is None else np.asarray(depth, dtype=np.float64)
    rig = list(RIGID)
    eye = 0.5 * (depth[P.index_of("P9")] + depth[P.index_of("P10")])
    dist = focal + eye - depth                        # each neutral point's distance from the camera
    X = np.c_[y[neutral] * (dist / focal)[:, None], -dist]      # the neutral head in 3D (camera frame)
    nose = X[P.NOSE]
    n = len(y)

    def project(q):
        R = rotations(q[:, :3])
        Xp = (X[rig] - nose) @ R.transpose(0, 2, 1) + nose + q[:, None, 3:6]
        return focal * Xp[..., :2] / -Xp[..., 2:3]

    def resid(q):
        return (project(q) - y[:, rig]).reshape(n, -1)

    # Start from the front view: the nose tip where it is seen, at the distance the eye corners' size gives.
    i9, i10 = P.index_of("P9"), P.index_of("P10")
    size = np.linalg.norm(y[:, i9] - y[:, i10], axis=1)
    far = -nose[2] / np.where(size > 0, size, 1.0)
    start = np.zeros((n, 6))
    start[:, 3:5] = y[:, P.NOSE] * (far / focal)[:, None] - nose[:2]
    start[:, 5] = -far - nose[2]
    prm = _gauss_newton(resid, start.copy())
    ok = _explains(resid, prm)
    with np.errstate(invalid="ignore"):
        ok &= np.abs(np.log(-(nose[2] + prm[:, 5]) / -nose[2])) <= np.log(MAX_SCALE)   # its distance from the camera
    prm[~ok] = start[~ok]
    return prm[:, :3], prm[:, 3:6], ok


@dataclass
class HeadPose:
    """The head's pose in every frame, relative to the neutral frame (camera frame, eye distances).

    Attributes
    ----------
    rotvec : (F, 3) rotation vectors: the head's turn (about y), nod (about x) and tilt (about z).
    translation : (F, 3) how far the nose tip moved: across, up, toward the camera (0 without a focal length).
    ok : (F,) bool, where a pose was found (elsewhere it is interpolated from the neighbouring frames).
    mirrored : bool, the subject's left appears on the image's left (selfie footage).
    depth : bool, whether the motion toward the camera was measured (it needs the focal length).
    """

    rotvec: np.ndarray
    translation: np.ndarray
    ok: np.ndarray
    mirrored: bool
    depth: bool

    @property
    def degrees(self) -> np.ndarray:
        """(F,) how far the head is turned from the neutral frame's pose, degrees."""
        return np.degrees(np.linalg.norm(self.rotvec, axis=1))


def axis_angle(w) -> np.ndarray:
    """The rotation matrix of one rotation vector ``w`` (3,) (Rodrigues; :func:`rotations` for a clip's)."""
    w = np.asarray(w, dtype=np.float64)
    a = float(np.linalg.norm(w))
    if a < 1e-12:
        return np.eye(3)
    k = w / a
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + np.sin(a) * kx + (1 - np.cos(a)) * kx @ kx


def turn_degrees(pose: HeadPose) -> np.ndarray:
    """(F,) how far the head is turned out of the image plane from the neutral frame's pose (its turn and
    nod together, not its tilt, which the image plane holds), degrees."""
    return np.degrees(np.hypot(pose.rotvec[:, 0], pose.rotvec[:, 1]))


def _bridged(ok, *series):
    """Each series (F,) or (F, K) with the frames where no pose was found (a slip) taken from their
    neighbours' by linear interpolation (as they are where fewer than two frames have a pose)."""
    if ok.sum() < 2 or ok.all():
        return series
    f = np.arange(len(ok))
    return tuple(np.interp(f, f[ok], x[ok]) if x.ndim == 1 else
                 np.column_stack([np.interp(f, f[ok], x[ok, k]) for k in range(x.shape[1])]) for x in series)


def head_pose(points_px, neutral: int = 0, centre=None, focal_px: float | None = None, depth=None) -> HeadPose:
    """The head's pose per frame from tracked points.

    Parameters
    ----------
    points_px : (F, 15, 2) float, finite (bridge gaps first)
        Image pixels, x right, y down.
    neutral : int
        The frame taken as the head seen from the front.
    centre : (x, y), optional
        The optical centre in the same pixels (the image's middle, or the camera's principal point);
        default: the neutral nose tip.
    focal_px : float, optional
        The camera's focal length in pixels: the pose is then a pinhole camera's (:func:`fit_pinhole`),
        the motion toward the camera measured. Without it the view is scaled orthographic
        (:func:`fit_pose`): no motion toward the camera (0), the motion across taken as seen at the
        neutral frame's distance.
    depth : (15,) float, optional
        The points' depths where they are known (eye distances toward the camera, nose tip 0); default
        as the neutral frame's shape tells them (:func:`face_depth`).

    Raises
    ------
    ValueError
        Non-finite points, a neutral frame outside the clip, coinciding eye corners.
    """
    a = np.asarray(points_px, dtype=np.float64)
    if a.ndim != 3 or a.shape[1:] != (P.N_POINTS, 2):
        raise ValueError(f"points must have shape (F, {P.N_POINTS}, 2), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError("points contain NaN or infinite values: bridge gaps first (bridge_gaps)")
    if not 0 <= neutral < len(a):
        raise ValueError(f"neutral frame index {neutral} is outside the {len(a)} frames")
    if focal_px is not None and not (np.isfinite(focal_px) and focal_px > 0):
        raise ValueError(f"the focal length must be a positive number of pixels, got {focal_px!r}")
    i9, i10 = P.index_of("P9"), P.index_of("P10")
    e0 = float(np.linalg.norm(a[neutral, i9] - a[neutral, i10]))
    if not e0 > 0:
        raise ValueError("the eye outer corners P9 and P10 coincide in the neutral frame")
    centre = a[neutral, P.NOSE] if centre is None else np.asarray(centre, dtype=np.float64)
    y = (a - centre) * (1.0, -1.0) / e0                            # y up, origin at the optical centre
    if focal_px is not None:
        # A pinhole camera: a head that turns near the camera foreshortens as no scaled orthographic
        # view can (that over-reads a 25° turn 85 mm from the lens by about a quarter).
        rotvec, translation, ok = fit_pinhole(y, neutral, focal_px / e0, depth)
        rotvec, translation = _bridged(ok, rotvec, translation)
    else:
        nose0 = y[neutral, P.NOSE]
        _, rotvec, log_s, shift, ok = fit_pose(y - nose0, neutral, depth)  # about the neutral nose tip
        rotvec, log_s, shift = _bridged(ok, rotvec, log_s, shift)
        s = np.exp(log_s)
        # Scaled orthographic: at scale s the head stands at 1/s of the neutral distance, so a point seen
        # at u stands at u / s across (in the neutral frame's eye distances); how far toward the camera
        # is not known without the focal length.
        translation = np.column_stack([(nose0 + shift) / s[:, None] - nose0, np.zeros(len(a))])
    mirrored = bool(a[neutral, i9, 0] < a[neutral, i10, 0])         # the subject's left on the image's left
    return HeadPose(rotvec=rotvec, translation=translation, ok=ok, mirrored=mirrored, depth=focal_px is not None)


def pose_in_object(pose: HeadPose, axes, unit: float):
    """The pose as the face object would move: rotations (F, 3, 3) and translations (F, 3) in the
    object's own space, about and of its nose tip.

    Parameters
    ----------
    pose : HeadPose
    axes : (3, 3) float
        Rows: the face's left (from P10 to P9), up and forward directions in object space
        (:func:`facedrive_addon.core.landmarks.face_frame`).
    unit : float
        The face's eye-corner distance in object units.
    """
    A = np.array(axes, dtype=np.float64)
    if pose.mirrored:
        A[0] *= -1.0               # the image's right is the subject's right
    R = np.einsum("ji,fjk,kl->fil", A, rotations(pose.rotvec), A)
    return R, (pose.translation @ A) * unit


def smooth_pose(pose: HeadPose, frames) -> HeadPose:
    """The pose through a cubic smoothing spline per channel (λ by generalised cross-validation): the
    per-frame fit to three points follows their jitter, a head does not."""
    from dataclasses import replace

    from .fitting import FitSettings, fit_curves

    f = np.asarray(frames, dtype=np.float64)
    series = np.column_stack([pose.rotvec, pose.translation])
    smooth = fit_curves(f, series, FitSettings(mode="SPLINE", clamp=False)).evaluate(f)
    return replace(pose, rotvec=smooth[:, :3], translation=smooth[:, 3:])
