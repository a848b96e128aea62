"""Automatic initialisation: the fifteen points on one frame, from what the OpenCV package ships.

No model file is downloaded: the face and the eyes are found with the Haar cascades under
``cv2.data.haarcascades``; a proportional face template placed on the eyes gives every point; then
local image evidence refines what it can — the pupils (darkest blob in each eye box), the lids
(grey-level edges above and below the pupil), the brows (darkest band above each eye, followed out to
its end), the lips (the slit between them: its ends, and each lip's highlight beside its middle), the
nose tip (above the nostrils). Where the eye cascade finds no pair, the pupils are looked for as the
darkest spots where a face box has its eyes. The points no evidence placed (the eye corners always) are
then put where a real face has them given the ones that were (:mod:`.face_points`: a model of faces
sampled from ICT-FaceKit's scanned identities, fitted to the found points and, lightly, the
template's). Each point carries a confidence saying how it was found (1 refined by evidence, 0.5 placed
from the face on the eyes, 0.25 on the face box alone).

Template proportions are anthropometric averages in units of the distance D between the eye
centres, y down from the eye line (Farkas, *Anthropometry of the Head and Face*, adult means:
inter-pupillary 63 mm, outer canthi 90 mm, pupils to nose tip ≈ 38 mm and to the stomion ≈ 72 mm
below, mouth width ≈ 50 mm, the brow's tail ≈ 10 mm above the outer canthus).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import points as P
from .face_points import FacePoints

__all__ = ["Detection", "NoFaceError", "TurnedFaceError", "detect_points", "check_upright", "has_face", "TEMPLATE"]

TEMPLATE_WEIGHT = 0.1
"""The weight of a point the template placed (against 1 for one image evidence placed) in the fit of a
real face's points (:mod:`.face_points`) that then places it: enough to hold the fit where evidence is
scarce. Chosen on FGNet frames 0–999 (every 20th frame)."""

LID_MISS = 0.05
"""An eye's lids found both farther than this (eye distances) from the face fitted to every point found
are taken as found on something else. Chosen on FGNet frames 0–999 (every 10th frame's worst 0.097 with
none, 0.091 at 0.05, 0.095 at 0.08, 0.097 at 0.12; every 100th frame's worst 0.053, 0.041, 0.041, 0.053)."""

NOSE_ABOVE_NOSTRILS = 0.13
"""The nose tip's height above the midpoint of the nostrils, in pupil distances (D) along the eye frame's
up. Chosen on FGNet frames 0–999 (every 10th frame: the median of the annotated tip's height, −0.131 D,
its interquartile range 0.017 D; the tip's offset across the face, +0.035 D, varies with the head's turn
and is left at 0)."""

NOSTRIL_MIN_CONTRAST = 12.0
"""How much darker (grey levels) than the skin around them the two nostrils must both be to place the nose
tip from them."""

NOSTRILS_APART, NOSTRILS_OFF_MIDDLE = (0.22, 0.42), 0.25
"""The nostrils' distance apart (D) and how far their middle may sit from the pupils' middle across the face
(D). On FGNet frames 0–999 the markup has them 0.29–0.35 D apart and their middle within ±0.11 D (1st–99th
percentile); the margins are for other faces and larger turns."""

UPRIGHT_MAX_ROLL_DEG = 60.0
"""The largest head roll (in the image plane) the tracker is started on; beyond, the points are taken
as a face on its side or upside down (a rotated video)."""


class NoFaceError(ValueError):
    """No face was found where one was looked for."""


class TurnedFaceError(NoFaceError):
    """The face is there but turned on its side (a video that needs rotating): no frame of it will do."""


# Template: point id → (x, y) in units of D; x positive toward the *subject's left* (mirrored below
# for ordinary footage, where that is the image's right); y down from the eye line.
TEMPLATE = {
    "P1": (0.0, 1.03), "P2": (0.0, 1.27), "P3": (0.40, 1.16), "P4": (-0.40, 1.16),
    "P5": (0.50, -0.08), "P6": (-0.50, -0.08), "P7": (0.50, 0.08), "P8": (-0.50, 0.08),
    "P9": (0.72, 0.0), "P10": (-0.72, 0.0),
    "P11": (0.50, -0.34), "P12": (-0.50, -0.34), "P13": (0.88, -0.12), "P14": (-0.88, -0.12),
    "N": (0.0, 0.60),
}


@dataclass
class Detection:
    """Points found on one frame.

    Attributes
    ----------
    points : (15, 2) float64
        Image pixels (x right, y down), :mod:`.points` order.
    confidence : (15,) float64
        1 where local evidence placed the point, 0.5 template on detected eyes, 0.25 template only.
    face_box : (4,) int
        x, y, w, h of the detected face.
    notes : list of str
        What could not be refined, in words.
    """

    points: np.ndarray
    confidence: np.ndarray
    face_box: np.ndarray
    notes: list


def check_upright(points, mirrored: bool = False) -> str:
    """Why fifteen points are not an upright face looking at the camera, or "" if they are one.

    Parameters
    ----------
    points : (15, 2) float
        Image pixels (x right, y down), :mod:`.points` order.
    mirrored : bool
        Mirrored (selfie) footage: the subject's left is on the image's left.
    """
    a = np.asarray(points, dtype=np.float64)
    ix = P.index_of
    eyes = 0.5 * (a[ix("P9")] + a[ix("P10")])
    mouth = a[[ix("P1"), ix("P2"), ix("P3"), ix("P4")]].mean(axis=0)
    down = mouth - eyes
    length = float(np.linalg.norm(down))
    across = a[ix("P9")] - a[ix("P10")]
    if length < 1e-6 or float(np.linalg.norm(across)) < 1e-6:
        return "the eyes and the mouth are at the same place"
    roll = math.degrees(math.atan2(-down[0], down[1]))            # 0 for a face upright in the image
    if abs(roll) > UPRIGHT_MAX_ROLL_DEG:
        how = "upside down" if abs(roll) > 120 else "on its side"
        return (f"the mouth is not below the eyes (the face is turned {abs(roll):.0f}° in the image: {how}); "
                "rotate the video upright first (e.g. in the Clip Editor's Stabilization or by re-encoding)")
    side = across[0] * down[1] - across[1] * down[0]
    if (side > 0) == mirrored:
        return ("the subject's left points are on the wrong side: switch Mirrored Video "
                f"({'off' if mirrored else 'on'}), or swap the left and right markers")
    t = float((a[ix("N")] - eyes) @ down) / (length * length)
    if not 0.1 < t < 0.95:
        return "the nose tip is not between the eyes and the mouth"
    return ""


def _face_and_eyes(eq):
    """The largest frontal face in an equalised grey image and the eyes found in it:
    ``((x, y, w, h), eyes on the image's left, eyes on its right)``, or None without a face."""
    h_img, w_img = eq.shape
    min_face = max(24, min(h_img, w_img) // 10)
    faces = _cascade("haarcascade_frontalface_alt2.xml").detectMultiScale(eq, 1.1, 4, minSize=(min_face,) * 2)
    if len(faces) == 0:
        faces = _cascade("haarcascade_frontalface_default.xml").detectMultiScale(eq, 1.1, 5,
                                                                                 minSize=(min_face,) * 2)
    if len(faces) == 0:
        return None
    x, y, w, h = max(faces, key=lambda f: f[2] * f[3])          # the largest face
    roi = eq[y + h // 6: y + h // 2 + h // 10, x: x + w]
    eye_cascade = _cascade("haarcascade_eye.xml")
    left_img = right_img = []
    for neighbours in (3, 1):                 # strict first; a weaker vote only where that finds no pair
        eyes = eye_cascade.detectMultiScale(roi, 1.05, neighbours, minSize=(w // 10,) * 2,
                                            maxSize=(w // 3,) * 2)
        centres = [(x + ex + ew / 2, y + h // 6 + ey + eh / 2, ew) for ex, ey, ew, eh in eyes]
        left_img = [c for c in centres if c[0] < x + w / 2]
        right_img = [c for c in centres if c[0] >= x + w / 2]
        if left_img and right_img:
            break
    return (x, y, w, h), left_img, right_img


LOOK_SIDE_PX = 480
""":func:`has_face` looks at the image reduced so that its shorter side is at most this (the face cascades
look for faces of a tenth of that side and more: 48 px)."""


def has_face(image: np.ndarray) -> bool:
    """Whether a frontal face shows in the image (BGR or grey uint8): the face cascades of
    :func:`detect_points` alone, on the image reduced to :data:`LOOK_SIDE_PX`, for looking through many
    frames for the first that shows one (a frame with no face costs :func:`detect_points` its turned
    views too)."""
    import cv2

    img = np.asarray(image)
    grey = img if img.ndim == 2 else cv2.cvtColor(img, cv2.COLOR_BGR2GRAY)
    if float(grey.std()) < 2.0:
        return False
    k = LOOK_SIDE_PX / min(grey.shape)
    if k < 1.0:
        grey = cv2.resize(grey, None, fx=k, fy=k, interpolation=cv2.INTER_AREA)
    return _face_and_eyes(cv2.equalizeHist(grey)) is not None


def _turned(eq) -> str:
    """How the image would have to be turned for a face with both eyes to show ("" if no turn does):
    a video filmed upside down or on its side."""
    import cv2

    for code, how in ((cv2.ROTATE_180, "upside down"), (cv2.ROTATE_90_CLOCKWISE, "turned 90° to the left"),
                      (cv2.ROTATE_90_COUNTERCLOCKWISE, "turned 90° to the right")):
        f = _face_and_eyes(cv2.rotate(eq, code))
        if f is not None and f[1] and f[2]:
            return how
    return ""


def _cascade(name):
    import cv2

    c = cv2.CascadeClassifier(cv2.data.haarcascades + name)
    if c.empty():
        raise RuntimeError(f"OpenCV's cascade {name} is missing from {cv2.data.haarcascades}")
    return c


def detect_points(image: np.ndarray, mirrored: bool = False, frame_label: str = "the frame",
                  known=None) -> Detection:
    """Find the fifteen points on one frame.

    Parameters
    ----------
    image : (H, W, 3) uint8 BGR or (H, W) uint8 grey
        Colour helps the lips.
    mirrored : bool
        Mirrored (selfie) footage.
    frame_label : str
        How to name the frame in messages.
    known : (15, 2) float, optional
        Points already placed (by hand: image pixels, NaN where not): kept as they are, and the points
        placed from the face's shape are placed given them too.

    Raises
    ------
    NoFaceError
        No frontal face in the image.
    """
    import cv2

    img = np.asarray(image)
    if img.ndim not in (2, 3) or img.dtype != np.uint8:
        raise ValueError(f"image must be (H, W[, 3]) uint8, got {img.shape} {img.dtype}")
    grey = img if img.ndim == 2 else cv2.cvtColor(img, cv2.COLOR_BGR2GRAY)
    if float(grey.std()) < 2.0:
        raise NoFaceError(f"no face in {frame_label}: the image is blank")
    eq = cv2.equalizeHist(grey)
    h_img, w_img = grey.shape
    found = _face_and_eyes(eq)
    if found is None or not (found[1] and found[2]):
        turned = _turned(eq)
        if turned:
            raise TurnedFaceError(f"the face in {frame_label} is {turned}: FaceDrive tracks an upright face; rotate "
                              "the video first (e.g. re-encode it rotated, or rotate the images)")
    if found is None:
        raise NoFaceError(f"no face found in {frame_label}: FaceDrive needs a frontal face looking at the "
                          "camera; place the points by hand in the Clip Editor (tracks P1 … P14, N)")
    (x, y, w, h), left_img, right_img = found
    notes = []
    base_conf = 0.5
    if left_img and right_img:
        a = max(left_img, key=lambda c: c[2])
        b = max(right_img, key=lambda c: c[2])
        eye_a, eye_b = np.array(a[:2]), np.array(b[:2])
        eye_a = _pupil(grey, eye_a, a[2])
        eye_b = _pupil(grey, eye_b, b[2])
    else:
        # No eye boxes: the pupils looked for where a face box has its eyes.
        guess_a, guess_b = np.array([x + 0.30 * w, y + 0.40 * h]), np.array([x + 0.70 * w, y + 0.40 * h])
        eye_a, eye_b = _pupil(grey, guess_a, w / 4), _pupil(grey, guess_b, w / 4)
        sep = eye_b - eye_a
        looked = eye_a is not guess_a and eye_b is not guess_b          # (_pupil gives the guess back)
        if looked and 0.3 * w <= sep[0] <= 0.55 * w and abs(sep[1]) <= 0.15 * w:
            notes.append("the eyes were found as the darkest spots where the face box has them")
        else:
            notes.append("the eyes were not found separately: points placed from the face box")
            base_conf = 0.25
            eye_a, eye_b = guess_a, guess_b
    # Eye frame: origin between the eyes, u toward the image right, v down; unit D.
    mid = (eye_a + eye_b) / 2
    ux = eye_b - eye_a
    d = float(np.linalg.norm(ux))
    if d < 4:
        raise NoFaceError(f"no usable face in {frame_label}: the eyes are {d:.1f} px apart")
    ux /= d
    vy = np.array([-ux[1], ux[0]])                             # 90° clockwise in image axes = down
    left_sign = -1.0 if mirrored else 1.0                       # subject's left on the image's right
    pts = np.empty((P.N_POINTS, 2))
    for p in P.POINTS:
        tx, ty = TEMPLATE[p.id]
        pts[p.index] = mid + (left_sign * tx) * d * ux + ty * d * vy
    conf = np.full(P.N_POINTS, base_conf)

    to_img = lambda tx, ty: mid + tx * d * ux + ty * d * vy     # noqa: E731 (image-side tx)
    ix = P.index_of
    if base_conf == 0.5:
        # Lids: grey-level edges above and below each pupil.
        for c, (up, lo) in ((eye_b, ("P5", "P7")), (eye_a, ("P6", "P8"))):
            if mirrored:
                up, lo = P.mirror_id(up), P.mirror_id(lo)
            lid = _lids(grey, c, d, vy)
            if lid is not None:
                pts[ix(up)], pts[ix(lo)] = lid
                conf[[ix(up), ix(lo)]] = 1.0
        # Brows: the darkest band above each eye, at the eye's middle and its outer end.
        for side in (1.0, -1.0):
            for tx_abs, (v0, v1), ids in ((0.5, (-0.55, -0.12), ("P11",)), (0.88, (-0.38, -0.02), ("P13",))):
                pid = ids[0] if (side > 0) != mirrored else P.mirror_id(ids[0])
                found = _darkest_along(grey, to_img(side * tx_abs, v0), to_img(side * tx_abs, v1), d)
                if found is not None:
                    pts[ix(pid)] = found
                    conf[ix(pid)] = 1.0
            # The brow's outer end: followed along the band from its middle to where it fades (the
            # tail's place across the face varies with the face and its turn; the fixed line above is
            # what is left where the band cannot be followed).
            mid_id, end_id = ("P11", "P13") if (side > 0) != mirrored else ("P12", "P14")
            if conf[ix(mid_id)] >= 1.0:
                tail = _brow_tail(grey, to_img, d, side, pts[ix(mid_id)])
                if tail is not None:
                    pts[ix(end_id)] = tail
                    conf[ix(end_id)] = 1.0
                    # The brow's middle: toward the middle of its band, between the ends (its inner end
                    # the band followed toward the nose), not over the pupil (a brow arches over the eye
                    # by the face's own shape, and a turn shifts it against the pupil).
                    inner = _brow_tail(grey, to_img, d, -side, pts[ix(mid_id)], limit=0.0, beyond=0.0)
                    if inner is not None:
                        u_in = _in_eye_frame(to_img, inner)[0]
                        u_out = _in_eye_frame(to_img, tail)[0] - side * BROW_TAIL_BEYOND
                        u = (1.0 - BROW_MIDDLE_SHARE) * side * 0.5 + BROW_MIDDLE_SHARE * (u_in + u_out) / 2
                        found = _darkest_along(grey, to_img(u, -0.55), to_img(u, -0.12), d)
                        if found is not None:
                            pts[ix(mid_id)] = found
        # The nose tip: above the middle of the nostrils, the two small dark blobs below the eyes.
        nostrils = _nostrils(grey, to_img, d)
        if nostrils is not None:
            pts[ix("N")] = nostrils.mean(axis=0) - NOSE_ABOVE_NOSTRILS * d * vy
            conf[ix("N")] = 1.0
    # Lips from the slit between them.
    lips = _lips(grey, to_img, d)
    if lips is None:
        notes.append("no slit between the lips was found: the mouth points are placed from the rest "
                     "of the face")
    else:
        top, bottom, end_a, end_b = lips                    # end_a: image-left end
        pts[ix("P1")], pts[ix("P2")] = top, bottom
        left_c, right_c = (end_b, end_a) if not mirrored else (end_a, end_b)
        pts[ix("P3")], pts[ix("P4")] = left_c, right_c
        conf[[ix("P1"), ix("P2"), ix("P3"), ix("P4")]] = 1.0
    # The points no image evidence placed (the eye corners always; the nose tip, lips, lids or
    # brows where they were not found) go where a real face fitted to those it did place has them.
    given = np.zeros(P.N_POINTS, bool)
    if known is not None:
        k = np.asarray(known, dtype=np.float64)
        if k.shape != (P.N_POINTS, 2):
            raise ValueError(f"known points must have shape ({P.N_POINTS}, 2), got {k.shape}")
        given = np.isfinite(k).all(axis=1)
        pts[given], conf[given] = k[given], 1.0
    found_here = conf >= 1.0
    fitted, miss = FacePoints().fit(pts, np.where(found_here, 1.0, TEMPLATE_WEIGHT), mirrored=mirrored)
    # An eye whose two lids both sit away from that face had its edges found on something else (the
    # brow, the lashes' shadow, a pupil found off the eye): its lids are that face's too.
    for a, b in (("P5", "P7"), ("P6", "P8")):
        pair = [ix(a), ix(b)]
        if found_here[pair].all() and not given[pair].any() and (miss[pair] > LID_MISS).all():
            found_here[pair] = False
            conf[pair] = base_conf
            notes.append(f"the lids {a} and {b} were not found where a face has them: they are placed from "
                         "the rest of the face")
    pts[~found_here] = fitted[~found_here]
    inside = (pts[:, 0] >= 0) & (pts[:, 0] < w_img) & (pts[:, 1] >= 0) & (pts[:, 1] < h_img)
    if not inside.all():
        notes.append("some points fall outside the image: " +
                     ", ".join(P.POINTS[i].id for i in np.where(~inside)[0]))
        pts[:, 0] = np.clip(pts[:, 0], 0, w_img - 1)
        pts[:, 1] = np.clip(pts[:, 1], 0, h_img - 1)
        conf[~inside] = 0.0
    return Detection(pts, conf, np.array([x, y, w, h]), notes)


def _pupil(grey, centre, size):
    """The darkest blob near a Haar eye-box centre (the pupil/iris), or the centre itself."""
    import cv2

    r = int(size * 0.35)
    cx, cy = int(centre[0]), int(centre[1])
    y0, y1, x0, x1 = max(cy - r, 0), cy + r, max(cx - r, 0), cx + r
    patch = grey[y0:y1, x0:x1]
    if patch.size < 16:
        return centre
    blur = cv2.GaussianBlur(patch, (0, 0), max(size / 20.0, 1.0)).astype(np.float64)
    thr = np.percentile(blur, 10)
    ys, xs = np.nonzero(blur <= thr)
    if len(xs) == 0:
        return centre
    return np.array([x0 + xs.mean(), y0 + ys.mean()])


def _profile(grey, a, b, n, width_px):
    """Mean grey values along the segment a → b (n samples), averaged across ``width_px``."""
    import cv2

    t = np.linspace(0.0, 1.0, n)[:, None]
    line = a + t * (b - a)
    dirv = (b - a) / max(np.linalg.norm(b - a), 1e-9)
    perp = np.array([-dirv[1], dirv[0]])
    offs = np.linspace(-width_px / 2, width_px / 2, max(int(width_px), 1))
    xs = (line[:, 0][:, None] + offs[None] * perp[0]).astype(np.float32)
    ys = (line[:, 1][:, None] + offs[None] * perp[1]).astype(np.float32)
    vals = cv2.remap(grey, xs, ys, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    return vals.astype(np.float64).mean(axis=1), line


def _darkest_along(grey, a, b, d):
    """Where the segment a → b crosses the darkest band (a brow), or None if there is no clear band: the
    middle of the band at :data:`BROW_BAND_LEVEL` of its depth, between the rows where it is that dark
    (a brow darkens toward its lower edge, so its darkest row lies below the middle of the band)."""
    vals, line = _profile(grey, a, b, 40, 0.15 * d)
    from scipy.ndimage import uniform_filter1d

    vals = uniform_filter1d(vals, 3, mode="nearest")
    k = int(np.argmin(vals[2:-2])) + 2
    if vals.max() - vals[k] < 12.0:                  # no band darker than its surroundings
        return None
    level = vals[k] + BROW_BAND_LEVEL * (min(vals[:k + 1].max(), vals[k:].max()) - vals[k])
    t = []
    for step in (-1, 1):                             # the band's edges at that level, interpolated
        j = k
        while 0 <= j + step < len(vals) and vals[j + step] < level:
            j += step
        n = j + step
        inside = 0 <= n < len(vals) and vals[n] > vals[j]
        t.append(j + step * (level - vals[j]) / (vals[n] - vals[j]) if inside else float(j))
    m = 0.5 * (t[0] + t[1])
    i = min(int(m), len(line) - 2)
    return line[i] + (m - i) * (line[i + 1] - line[i])


BROW_BAND_LEVEL = 0.5
"""A brow's band is taken between the rows where it is this share of its depth dark (its darkest row
plus this share of the way to the lighter of the skin above and below). Chosen on FGNet frames 0–999,
every 10th frame: the brow middles' median errors 0.026 / 0.035 E at the darkest row, 0.019 / 0.031 at
0.3, 0.017 / 0.029 at 0.5, 0.016 / 0.027 at 0.7 and 0.017 / 0.027 at 0.85 (0.5–0.85 within 0.002, the
usual half depth taken)."""


def _window(grey, to_img, us, vs, blur_px):
    """The grey image, blurred by ``blur_px`` (Gaussian sigma), sampled in the eye frame: row i, column j
    at ``to_img(us[j], vs[i])`` (D units, image-side across, down from the eye line)."""
    import cv2

    g = cv2.GaussianBlur(grey, (0, 0), blur_px)
    org, ex, ey = to_img(0.0, 0.0), to_img(1.0, 0.0) - to_img(0.0, 0.0), to_img(0.0, 1.0) - to_img(0.0, 0.0)
    U, V = np.meshgrid(us, vs)
    X = (org[0] + U * ex[0] + V * ey[0]).astype(np.float32)
    Y = (org[1] + U * ex[1] + V * ey[1]).astype(np.float32)
    return cv2.remap(g, X, Y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE).astype(np.float64)


def _valleys(w, k):
    """How much darker each row of a window is than both the rows ``k`` above and below it (−inf within
    ``k`` of its edges): a narrow dark band (a slit, a brow) is a deep valley, a broad shadow is not."""
    out = np.full_like(w, -np.inf)
    out[k:-k] = np.minimum(w[:-2 * k], w[2 * k:]) - w[k:-k]
    return out


def _nostrils(grey, to_img, d):
    """The two nostrils: the pair of small dark blobs, side by side below the eyes (NOSTRILS_APART apart,
    at most 0.08 D apart in height, their middle within NOSTRILS_OFF_MIDDLE of the pupils') whose lighter
    one is the darkest against the skin around it, as (2, 2) image points (image-left first), or None
    where no pair is at least NOSTRIL_MIN_CONTRAST dark."""
    import cv2
    from scipy.ndimage import maximum_filter

    step = 0.02
    us, vs = np.arange(-0.45, 0.45 + 1e-9, step), np.arange(0.40, 1.0 + 1e-9, step)
    w = _window(grey, to_img, us, vs, max(d / 60.0, 0.8))
    dark = cv2.GaussianBlur(w, (0, 0), 4.0) - w             # a blob's darkness against the skin 0.08 D around
    rows, cols = np.nonzero((dark == maximum_filter(dark, size=5)) & (dark > 0))
    best, pair = NOSTRIL_MIN_CONTRAST, None
    for a in range(len(cols)):
        for b in range(len(cols)):
            across, height = us[cols[b]] - us[cols[a]], abs(vs[rows[b]] - vs[rows[a]])
            if NOSTRILS_APART[0] <= across <= NOSTRILS_APART[1] and height <= 0.08 \
                    and abs(us[cols[a]] + us[cols[b]]) <= 2 * NOSTRILS_OFF_MIDDLE:
                s = min(dark[rows[a], cols[a]], dark[rows[b], cols[b]])
                if s > best:
                    best, pair = s, (a, b)
    if pair is None:
        return None
    return np.array([to_img(us[cols[k]], vs[rows[k]]) for k in pair])


BROW_TAIL_DEPTH, BROW_TAIL_BEYOND = 0.2, 0.03
"""A brow is followed outward while its band stays at least BROW_TAIL_DEPTH as dark (against the skin
0.08 D above and below) as at its middle; its outer end is BROW_TAIL_BEYOND (D) past the last column
that is. Chosen on FGNet frames 0–999, every 10th frame (90th percentile of the two ends' errors: 0.080
and 0.267 E from the fixed line; 0.066 / 0.097 following to 0.3 of the depth, 0.058 / 0.075 to 0.2,
0.055 / 0.086 to 0.1; with 0.2, 0.053 / 0.058 with 0.03 D beyond, 0.062 / 0.051 with 0.05)."""


BROW_MIDDLE_SHARE = 0.75
"""The brow's middle point is looked for on the column this share of the way from over the pupil (0.5 D out)
to the middle of the brow's band, between its ends. Chosen on FGNet frames 0–999, every 10th frame (the
brow middles' median errors 0.048 and 0.041 E over the pupil, 0.036/0.037 at 0.25, 0.028/0.036 at 0.5,
0.026/0.035 at 0.75, 0.033/0.037 at the band's middle)."""


def _in_eye_frame(to_img, p) -> np.ndarray:
    """The image point ``p`` in the eye frame of ``to_img``: (across, down), D units (image-side across)."""
    org = to_img(0.0, 0.0)
    M = np.column_stack([to_img(1.0, 0.0) - org, to_img(0.0, 1.0) - org])
    return np.linalg.solve(M, np.asarray(p, dtype=np.float64) - org)


def _brow_tail(grey, to_img, d, side, start, limit=1.25, beyond=None):
    """A brow's end: its dark band followed column by column (0.02 D) from ``start`` (its middle) toward
    ``side`` (±1: image right / left) as far as ``limit`` (D across, on that side: 0 stops at the face's
    middle), within two rows of where it was and over gaps of up to two columns, while it stays
    BROW_TAIL_DEPTH as dark as at the start; ``beyond`` (D, default BROW_TAIL_BEYOND) past the last column
    so followed; or None where there is no band."""
    rel = _in_eye_frame(to_img, start)
    us = np.arange(side * rel[0], limit, 0.02)              # distance across, toward ``side`` from the start
    if len(us) < 2:
        return None
    vs = np.arange(-0.75, 0.15 + 1e-9, 0.01)
    valley = _valleys(_window(grey, to_img, side * us, vs, max(d / 50.0, 0.8)), 8)    # 0.08 D
    r = int(np.argmin(np.abs(vs - rel[1])))
    lo = max(r - 3, 0)
    r = lo + int(np.argmax(valley[lo: r + 4, 0]))
    if not valley[r, 0] > 5.0:                                # no band at the brow's middle
        return None
    thr, c, last = BROW_TAIL_DEPTH * valley[r, 0], 0, None
    while True:
        for cc in range(c + 1, min(c + 4, len(us))):
            lo = max(r - 2, 0)
            j = int(np.argmax(valley[lo: r + 3, cc]))
            if valley[lo + j, cc] > thr:
                c, r = cc, lo + j
                last = (c, r)
                break
        else:
            break
    if last is None:
        return None
    return to_img(side * (us[last[0]] + (BROW_TAIL_BEYOND if beyond is None else beyond)), vs[last[1]])


def _lids(grey, pupil, d, down):
    """Upper and lower lid points over a pupil: the strongest dark-to-light edges above and below."""
    up_a, up_b = pupil, pupil - 0.22 * d * down
    lo_a, lo_b = pupil, pupil + 0.20 * d * down
    vu, lu = _profile(grey, up_a, up_b, 24, 0.08 * d)
    vl, ll = _profile(grey, lo_a, lo_b, 24, 0.08 * d)
    gu, gl = np.diff(vu), np.diff(vl)
    ku, kl = int(np.argmax(gu)), int(np.argmax(gl))
    if gu[ku] < 3.0 or gl[kl] < 3.0:
        return None
    return lu[ku + 1], ll[kl + 1]


SLIT_GAP = 4
"""Columns of the mouth window (0.02 D each) that the slit may fade over and still be followed (chosen on
FGNet frames 0–999, every 10th frame: the lips were found on 97, 98, 100 and 100 of 100 frames with 0,
2, 4 and 6)."""


def _slit_step(valley, k, r, step, thr):
    """The slit's next column from column ``k`` at row ``r`` going ``step`` (±1): ``(column, row)`` of the
    first of the next ``SLIT_GAP + 1`` columns whose deepest valley within three rows of ``r`` is deeper
    than ``thr``, or None (the slit ends, or the window does)."""
    for kk in range(k + step, k + step * (SLIT_GAP + 2), step):
        if not 0 <= kk < valley.shape[1]:
            return None
        lo = max(r - 3, 0)
        seg = valley[lo: r + 4, kk]
        j = int(np.argmax(seg))
        if seg[j] > thr:
            return kk, lo + j
    return None


CORNER_REACH, CORNER_RISE, CORNER_DROP, CORNER_DEPTH = 0.30, 0.14, 0.06, 0.35
"""Where the slit fades before the mouth ends (a broad smile: the valley followed is the lower lip's edge
against the teeth, which ends short of the mouth's dark corners, higher up), it is looked for on beyond
that: within CORNER_REACH (D) outward, CORNER_RISE above and CORNER_DROP below its last row, the nearest
column with a valley at least CORNER_DEPTH as deep as the deepest of the slit followed so far (a mouth's
corner is as dark as its opening; a cheek's fold beside a closed mouth is faint), from which it is
followed on. Chosen on FGNet frames 0–999, every 5th frame: the mouth corners' 90th-percentile error 0.071 E
without it, 0.055 with it; 7% of them more than 0.1 off without it, one with it (frame 0's, whose markup is
off its later frames'; so without it too). Tried: reaches 0.20–0.40 D, rises 0.10–0.18 D, drops 0.03–0.06
D, depths 0.35–0.7 of the slit's deepest and 0.25–1.0 of its middle's; 0.35 of the deepest and 0.53 of the
middle's tie there, and on the held-out frames 2000–3999 the middle's took a corner on the cheek's fold
beside a closed mouth whose slit is faint in the middle."""


def _mouth_corner(valley, rows, start, k, step, du, dv):
    """The slit's next column beyond where it faded at column ``k`` (:data:`CORNER_REACH`; ``rows``: the
    slit's row in each column followed from ``start``; the mouth window's columns ``du`` D apart, its rows
    ``dv``): ``(column, row)`` or None."""
    a, b = min(start, k), max(start, k)
    deep = CORNER_DEPTH * float(valley[rows[a:b + 1], np.arange(a, b + 1)].max())
    r = int(rows[k])
    lo = max(r - int(round(CORNER_RISE / dv)), 0)
    hi = r + int(round(CORNER_DROP / dv)) + 1
    for kk in range(k + step, k + step * (int(round(CORNER_REACH / du)) + 1), step):
        if not 0 <= kk < valley.shape[1]:
            return None
        seg = valley[lo:hi, kk]
        j = int(np.argmax(seg))
        if seg[j] >= deep:
            return kk, lo + j
    return None


LIP_REACH = (0.16, 0.20)
"""How far above and below the slit (D) each lip's highlight is looked for."""

TEETH_REACH, TEETH_EDGE_DEPTH = 0.2, 0.3
"""Where teeth show between the lips, the other lip's edge against them is looked for within TEETH_REACH
(D) of the slit: a valley at least TEETH_EDGE_DEPTH as deep as the slit's. Chosen on FGNet frames 0–999,
every 10th frame (the upper lip's point on the teeth in 8 laughing frames with none; in 5 with 0.3; in 6
and 8 with 0.2 and 0.5)."""

UPPER_LIP_BELOW_HIGHLIGHT = 0.03
"""The upper lip's middle point (the markup's) below the upper lip's highlight, in D. Chosen on FGNet
frames 0–999, every 10th frame (the signed height error's median −0.022 E with 0, −0.008 with 0.02 D,
−0.001 with 0.03 D, +0.006 with 0.04 D)."""


def _lips(grey, to_img, d):
    """The mouth from its slit: top, bottom, image-left end, image-right end.

    The slit is the darkest valley running across the mouth; its ends (where the valley fades, and no
    deep valley lies just beyond: :data:`CORNER_REACH`) are the corners. Halfway between them, each lip's
    middle is at the lip's highlight: the brightest row next to the slit (the lips' outer borders, red
    against skin, are too faint a signal in compressed chroma: they put the lips' middles 0.05–0.06 E off
    on FGNet's frames).
    """
    # Rectified mouth window in the eye frame: columns along u, rows along v.
    us = np.linspace(-0.75, 0.75, 76)
    vs = np.linspace(0.85, 1.65, 81)
    g = _window(grey, to_img, us, vs, max(d / 60.0, 0.8))
    # Valley depth against the rows 0.06 D above and below (a slit is a narrow valley; a beard's or a
    # shadow's broad darkness is not).
    valley = _valleys(g, 6)
    rows = np.argmax(valley, axis=0)
    depth = valley[rows, np.arange(len(us))]
    centre = np.abs(us) < 0.15
    if depth[centre].mean() < 10.0:                       # no slit to be seen
        return None
    # The slit: followed outward from its deepest column near the middle, along the deepest valley within
    # three rows of where it was (a smile curves it, and where teeth show the lips' two inner edges are
    # both valleys: the deepest row of a column may jump between them), while it stays deep; a gap of up to
    # SLIT_GAP columns (a tooth, the tongue) is stepped over.
    thr = 0.35 * depth[centre].mean()
    c0 = np.flatnonzero(centre)
    start = int(c0[np.argmax(depth[c0])])
    ends = []
    for step in (-1, 1):
        k, r = start, int(rows[start])
        while (found := _slit_step(valley, k, r, step, thr)
               or _mouth_corner(valley, rows, start, k, step, us[1] - us[0], vs[1] - vs[0])) is not None:
            kk, r = found
            rows[k + step: kk + step: step] = r             # the gap stepped over lies on the slit's row
            k = kk
        ends.append(k)
    if us[ends[1]] - us[ends[0]] < 0.35:
        return None
    mid = (ends[0] + ends[1]) // 2                        # the lips' middle: halfway between the slit's ends
    slit_v = vs[rows[mid - 2: mid + 3]].mean()
    kr = int(np.argmin(np.abs(vs - slit_v)))
    # The lips' middles: the brightest rows of the lips' middle column next to the slit (each lip's
    # highlight), within LIP_REACH of it; the upper lip's point sits UPPER_LIP_BELOW_HIGHLIGHT under its own.
    col = g[:, mid - 2: mid + 3].mean(axis=1)
    step = vs[1] - vs[0]
    # Where teeth show, the slit found may be the edge of either lip against them: the lip beyond the
    # teeth starts at the other edge, a valley of its own past the teeth, which are brighter than it.
    vcol = valley[:, mid - 2: mid + 3].mean(axis=1)
    reach, m = int(round(TEETH_REACH / step)), int(round(LIP_REACH[0] / step))
    deep = lambda k: (vcol[k] > TEETH_EDGE_DEPTH * vcol[kr] and vcol[k] >= vcol[k - 1]  # noqa: E731
                      and vcol[k] >= vcol[k + 1])
    kr_up = next((k for k in range(kr - 3, max(kr - reach, 1), -1)
                  if deep(k) and col[k + 1: kr].max() > col[max(k - m, 0): k].max(initial=0)), kr)
    kr_dn = next((k for k in range(kr + 3, min(kr + reach, len(vs) - 2))
                  if deep(k) and col[kr + 1: k].max() > col[k + 1: k + 1 + m].max(initial=0)), kr)
    up_lo = max(kr_up - m, 0)
    k_up = up_lo + int(np.argmax(col[up_lo: max(kr_up - 1, up_lo + 1)]))
    dn_hi = min(kr_dn + int(round(LIP_REACH[1] / step)), len(vs) - 1)
    k_dn = kr_dn + 2 + int(np.argmax(col[kr_dn + 2: dn_hi + 1])) if dn_hi > kr_dn + 2 else kr_dn

    def img(ku, kv):
        return to_img(us[ku], vs[kv])

    top = to_img(us[mid], vs[k_up] + UPPER_LIP_BELOW_HIGHLIGHT)
    bottom = img(mid, k_dn)
    return top, bottom, img(ends[0], rows[ends[0]]), img(ends[1], rows[ends[1]])
