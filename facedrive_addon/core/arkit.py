"""Apple ARKit's 52 blendshape names, FaceDrive's curves as ARKit weights, and Live Link Face's CSV (no bpy).

Most production characters carry expression shape keys named after ARKit's blendshapes, and the tools
around Blender read and write them; Epic's Live Link Face app records a capture as a CSV of those
weights per frame. This module is what FaceDrive needs of that world:

- :data:`ARKIT_NAMES`: the 52 names in ARKit's (and Live Link Face's) order; :func:`canonical` reads the
  usual spellings of them (``jawOpen``, ``JawOpen``, ``jaw_open``, ``eyeBlink_L``, ``EyeBlinkLeft`` …);
- :data:`DEFAULT_MAPPING`: which ARKit shapes each of FaceDrive's five curves stands for, with a gain
  (mouth → jawOpen; the eyes → eyeBlinkLeft / eyeBlinkRight; face → both mouthSmiles; brow → browInnerUp
  and both browOuterUps); :data:`EXTRA_MAPPING`, the same with the extra channels (:mod:`.channels`) on
  their own shapes; and :func:`weights` that turns channels into ARKit weights with one;
- :func:`write_live_link_csv` / :func:`read_live_link_csv`: the CSV as Live Link Face writes it: a
  ``Timecode`` (``HH:MM:SS:FF.mmm``), ``BlendShapeCount`` (61), the 52 weights (0 where FaceDrive
  has no curve), then the head's yaw, pitch and roll and the eyes' (FaceDrive measures no gaze: 0).

"Left" in ARKit's names is the subject's left, as FaceDrive's ``eye_l`` is.
"""
from __future__ import annotations

import csv
import io
import math
import re

import numpy as np

from .channels import ARKIT_OF, EXTRA_CHANNELS
from .curves import CURVES

CHANNELS = CURVES + EXTRA_CHANNELS
"""Everything a mapping can name: the paper's five curves, then the extra channels (:mod:`.channels`)."""

__all__ = ["ARKIT_NAMES", "LIVE_LINK_ROTATIONS", "LIVE_LINK_HEADER", "CHANNELS", "DEFAULT_MAPPING", "EXTRA_MAPPING",
           "canonical", "weights",
           "head_angles", "write_live_link_csv", "read_live_link_csv", "LiveLinkCapture", "timecode_seconds",
           "rows_on_frames"]

ARKIT_NAMES = (
    "eyeBlinkLeft", "eyeLookDownLeft", "eyeLookInLeft", "eyeLookOutLeft", "eyeLookUpLeft", "eyeSquintLeft",
    "eyeWideLeft", "eyeBlinkRight", "eyeLookDownRight", "eyeLookInRight", "eyeLookOutRight", "eyeLookUpRight",
    "eyeSquintRight", "eyeWideRight", "jawForward", "jawLeft", "jawRight", "jawOpen", "mouthClose", "mouthFunnel",
    "mouthPucker", "mouthLeft", "mouthRight", "mouthSmileLeft", "mouthSmileRight", "mouthFrownLeft",
    "mouthFrownRight", "mouthDimpleLeft", "mouthDimpleRight", "mouthStretchLeft", "mouthStretchRight",
    "mouthRollLower", "mouthRollUpper", "mouthShrugLower", "mouthShrugUpper", "mouthPressLeft", "mouthPressRight",
    "mouthLowerDownLeft", "mouthLowerDownRight", "mouthUpperUpLeft", "mouthUpperUpRight", "browDownLeft",
    "browDownRight", "browInnerUp", "browOuterUpLeft", "browOuterUpRight", "cheekPuff", "cheekSquintLeft",
    "cheekSquintRight", "noseSneerLeft", "noseSneerRight", "tongueOut",
)
"""ARKit's 52 blendshapes, in the order of ``ARFaceAnchor.BlendShapeLocation`` as Live Link Face lists them."""

LIVE_LINK_ROTATIONS = ("HeadYaw", "HeadPitch", "HeadRoll", "LeftEyeYaw", "LeftEyePitch", "LeftEyeRoll",
                       "RightEyeYaw", "RightEyePitch", "RightEyeRoll")
"""The rotations Live Link Face writes after the 52 weights (radians)."""

LIVE_LINK_HEADER = (("Timecode", "BlendShapeCount") + tuple(n[0].upper() + n[1:] for n in ARKIT_NAMES)
                    + LIVE_LINK_ROTATIONS)
"""A Live Link Face CSV's header row."""

DEFAULT_MAPPING = {
    "mouth": (("jawOpen", 1.0),),
    "eye_l": (("eyeBlinkLeft", 1.0),),
    "eye_r": (("eyeBlinkRight", 1.0),),
    "face": (("mouthSmileLeft", 1.0), ("mouthSmileRight", 1.0)),
    "brow": (("browInnerUp", 1.0), ("browOuterUpLeft", 1.0), ("browOuterUpRight", 1.0)),
}
"""FaceDrive's curve → the ARKit shapes it stands for, each with a gain. On the calibrated scale a curve
of 1 is ICT-FaceKit's scan of that very shape (or shapes) at 1, so the gains are 1."""

EXTRA_MAPPING = {c: DEFAULT_MAPPING[c] for c in ("mouth", "eye_l", "eye_r")} | {
    c: ((ARKIT_OF[c], 1.0),) for c in EXTRA_CHANNELS}
"""The mapping with the extra channels (:mod:`.channels`): the jaw and the eyes as by default, and every
extra channel to its own shape (each side's smile to its mouthSmile, the inner and outer brows to theirs,
in place of the face and brow curves; the pucker, the stretches and the jaw's and lips' sideways motion
to shapes no curve stands for). Not the default: on a rendered face the stretches, the pucker and the
jaw's sideways motion do not yet follow the known weights through the tracker, and on the real recording
the tracked stretches read up to 1 where the annotation has none (the README's figures)."""

_SIDE = re.compile(r"(?:[_.\- ]?(left|right|l|r))$", re.IGNORECASE)
_BY_KEY = {n.lower(): n for n in ARKIT_NAMES}


def canonical(name: str) -> str | None:
    """The ARKit name a shape key's name spells, or None: case, underscores and the side's spelling do
    not matter (``jaw_open``, ``JawOpen`` → ``jawOpen``; ``eyeBlink_L``, ``EyeBlinkLeft``, ``eye_blink.l``
    → ``eyeBlinkLeft``). One side of a shape that ARKit has whole is that shape (ICT-FaceKit's
    ``browInnerUp_L`` and ``_R`` are both ``browInnerUp``)."""
    s = str(name).strip()
    m = _SIDE.search(s)
    side = ""
    if m and s[:m.start()]:
        side = "left" if m.group(1).lower() in ("l", "left") else "right"
        s = s[:m.start()]
    base = re.sub(r"[^0-9a-z]", "", s.lower())
    if base + side in _BY_KEY:
        return _BY_KEY[base + side]
    plain = re.sub(r"[^0-9a-z]", "", str(name).lower())        # "mouthLeft" is a name of its own
    if plain in _BY_KEY:
        return _BY_KEY[plain]
    if side and base in _BY_KEY and base + "left" not in _BY_KEY:
        return _BY_KEY[base]                     # one side of a shape ARKit has whole (browInnerUp_L)
    return None


def _check_mapping(mapping) -> dict:
    out = {}
    for curve, targets in mapping.items():
        if curve not in CHANNELS:
            raise ValueError(f"the mapping names a channel FaceDrive does not have: {curve!r} (it has {', '.join(CHANNELS)})")
        pairs = []
        for name, gain in targets:
            arkit = canonical(name)
            if arkit is None:
                raise ValueError(f"{name!r} is no ARKit blendshape name")
            if not (math.isfinite(float(gain)) and float(gain) >= 0):
                raise ValueError(f"the gain of {curve} → {name} must be a finite number ≥ 0, got {gain!r}")
            pairs.append((arkit, float(gain)))
        out[curve] = pairs
    return out


def weights(curves, mapping=None) -> np.ndarray:
    """ARKit weights (F, 52), in :data:`ARKIT_NAMES`' order, from FaceDrive's channels: (F, 17) in
    :data:`CHANNELS`' order, or (F, 5), the five curves alone (a fit made before the extra channels;
    the rows of the mapping that name extra channels are then left out). Each shape is the sum of gain ×
    channel over the channels mapped to it, within 0 … 1; 0 for the shapes no channel maps to.
    ``mapping`` defaults to :data:`DEFAULT_MAPPING` (:data:`EXTRA_MAPPING` takes the extra channels).

    Raises
    ------
    ValueError
        Channels of another shape or not finite, or a mapping naming an unknown channel or shape.
    """
    c = np.asarray(curves, dtype=np.float64)
    if c.ndim != 2 or c.shape[1] not in (len(CURVES), len(CHANNELS)):
        raise ValueError(f"curves must have shape (F, {len(CHANNELS)}) or (F, {len(CURVES)}), got {c.shape}")
    if not np.all(np.isfinite(c)):
        raise ValueError("the curves contain NaN or infinite values")
    m = _check_mapping(DEFAULT_MAPPING if mapping is None else mapping)
    out = np.zeros((len(c), len(ARKIT_NAMES)))
    index = {n: i for i, n in enumerate(ARKIT_NAMES)}
    for curve, targets in m.items():
        k = CHANNELS.index(curve)
        if k >= c.shape[1]:
            continue
        for name, gain in targets:
            out[:, index[name]] += gain * c[:, k]
    return np.clip(out, 0.0, 1.0)


def head_angles(rotvec) -> np.ndarray:
    """Yaw, pitch and roll (F, 3), radians, of head rotations given as rotation vectors in the camera
    frame of :mod:`.pose` (x to the image's right, y up, z toward the camera): the turn about y first,
    then the nod about x, then the tilt about z."""
    from scipy.spatial.transform import Rotation

    r = np.asarray(rotvec, dtype=np.float64).reshape(-1, 3)
    if len(r) == 0:
        return np.zeros((0, 3))
    return Rotation.from_rotvec(r).as_euler("YXZ")


def _timecode(seconds: float, fps: float) -> str:
    frames_total = seconds * fps
    whole = int(math.floor(frames_total + 1e-9))
    sub = frames_total - whole
    per_second = max(1, int(round(fps)))
    ff = whole % per_second
    s = whole // per_second
    return f"{s // 3600:02d}:{(s // 60) % 60:02d}:{s % 60:02d}:{ff:02d}.{int(round(sub * 1000)) % 1000:03d}"


def write_live_link_csv(times, fps: float, arkit_weights, head=None) -> str:
    """A Live Link Face CSV (the text) of weights (F, 52) at times (F,) seconds from the start, recorded
    at ``fps``, with the head's yaw, pitch and roll (F, 3) radians (0 where None).

    Raises
    ------
    ValueError
        Shapes that do not agree, values that are not finite, or fps ≤ 0.
    """
    t = np.asarray(times, dtype=np.float64).ravel()
    w = np.asarray(arkit_weights, dtype=np.float64)
    if not (math.isfinite(fps) and fps > 0):
        raise ValueError(f"fps must be a positive number, got {fps!r}")
    if w.shape != (len(t), len(ARKIT_NAMES)):
        raise ValueError(f"weights must have shape ({len(t)}, {len(ARKIT_NAMES)}), got {w.shape}")
    h = np.zeros((len(t), 3)) if head is None else np.asarray(head, dtype=np.float64)
    if h.shape != (len(t), 3):
        raise ValueError(f"the head's angles must have shape ({len(t)}, 3), got {h.shape}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(w)) and np.all(np.isfinite(h))):
        raise ValueError("the times, weights or head angles contain NaN or infinite values")
    buf = io.StringIO()
    out = csv.writer(buf, lineterminator="\n")
    out.writerow(LIVE_LINK_HEADER)
    n_values = len(ARKIT_NAMES) + len(LIVE_LINK_ROTATIONS)
    for k in range(len(t)):
        row = [_timecode(t[k], fps), n_values] + [f"{x:.6f}" for x in w[k]] + [f"{x:.6f}" for x in h[k]]
        row += ["0.000000"] * (len(LIVE_LINK_ROTATIONS) - 3)
        out.writerow(row)
    return buf.getvalue()


class LiveLinkCapture:
    """A Live Link Face CSV as read: ``timecodes`` (F,) str, ``weights`` (F, 52) in :data:`ARKIT_NAMES`'
    order (0 for a shape the file does not have), ``head`` (F, 3) yaw, pitch, roll (radians; 0 where
    the file has none)."""

    def __init__(self, timecodes, weights_, head):
        self.timecodes, self.weights, self.head = timecodes, weights_, head


def read_live_link_csv(text: str) -> LiveLinkCapture:
    """Read a Live Link Face CSV (its text). Columns are found by name, whatever their order; the
    blendshape columns may be spelt as :func:`canonical` reads them.

    Raises
    ------
    ValueError
        No ``Timecode`` column, no blendshape column, a row of another length, or a value that is not a
        finite number.
    """
    rows = list(csv.reader(io.StringIO(text)))
    rows = [r for r in rows if any(c.strip() for c in r)]
    if not rows:
        raise ValueError("the file is empty")
    header = [c.strip() for c in rows[0]]
    if "Timecode" not in header:
        raise ValueError("no 'Timecode' column")
    shape_cols = {}
    for i, name in enumerate(header):
        arkit = canonical(name) if name not in LIVE_LINK_ROTATIONS else None
        if arkit is not None:
            shape_cols[i] = ARKIT_NAMES.index(arkit)
    if not shape_cols:
        raise ValueError("no column is an ARKit blendshape")
    head_cols = [header.index(n) if n in header else None for n in LIVE_LINK_ROTATIONS[:3]]
    tc = header.index("Timecode")
    times, w, h = [], np.zeros((len(rows) - 1, len(ARKIT_NAMES))), np.zeros((len(rows) - 1, 3))
    for k, r in enumerate(rows[1:]):
        if len(r) != len(header):
            raise ValueError(f"row {k + 2} has {len(r)} values, the header {len(header)}")
        times.append(r[tc].strip())
        try:
            for i, j in shape_cols.items():
                w[k, j] = float(r[i])
            for a, i in enumerate(head_cols):
                if i is not None:
                    h[k, a] = float(r[i])
        except ValueError:
            raise ValueError(f"row {k + 2} has a value that is not a number") from None
    if not (np.all(np.isfinite(w)) and np.all(np.isfinite(h))):
        raise ValueError("the file has NaN or infinite values")
    return LiveLinkCapture(times, w, h)


TIMECODE_RATES = (24, 25, 30, 48, 50, 60, 120)
"""The frame rates a timecode's frame field is read at: the smallest that holds its largest frame number."""

_TIMECODE = re.compile(r"^(\d+):(\d{1,2}):(\d{1,2})[:;](\d{1,3})(?:\.(\d+))?$")


def timecode_seconds(timecodes) -> tuple[np.ndarray, int]:
    """Seconds (F,) of ``HH:MM:SS:FF[.fff]`` timecodes (the fraction is of a frame), and the frame rate
    their frame numbers count at (the smallest of :data:`TIMECODE_RATES` above the largest of them).

    Raises
    ------
    ValueError
        A timecode of another form, or frame numbers beyond 119.
    """
    parts = []
    for k, tc in enumerate(timecodes):
        m = _TIMECODE.match(str(tc).strip())
        if m is None:
            raise ValueError(f"row {k + 2}'s timecode {tc!r} is not HH:MM:SS:FF")
        h, mi, se, ff = (int(x) for x in m.groups()[:4])
        frac = float("0." + m.group(5)) if m.group(5) else 0.0
        parts.append((h * 3600 + mi * 60 + se, ff, frac))
    if not parts:
        return np.zeros(0), TIMECODE_RATES[0]
    top = max(p[1] for p in parts)
    rate = next((r for r in TIMECODE_RATES if r > top), None)
    if rate is None:
        raise ValueError(f"a timecode's frame number is {top}: no frame rate FaceDrive knows counts that far")
    return np.array([sec + (ff + frac) / rate for sec, ff, frac in parts]), rate


def rows_on_frames(seconds, fps: float, first_frame: int) -> tuple[np.ndarray, np.ndarray]:
    """Which row goes on which scene frame: the rows' times (seconds, rising; from the first row) at the
    scene's ``fps`` from ``first_frame``. Returns (frames (K,), the row of each (K,)): every frame the
    rows reach, each with the row nearest its time (the earlier of two as near), so a 60 fps capture
    on a 30 fps scene keeps every other row."""
    t = np.asarray(seconds, dtype=np.float64)
    if len(t) == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    t = t - t[0]
    frames = np.unique(first_frame + np.floor(t * fps + 0.5).astype(np.int64))
    at = (frames - first_frame) / fps
    i = np.clip(np.searchsorted(t, at), 1, len(t) - 1) if len(t) > 1 else np.zeros(len(at), np.int64)
    if len(t) > 1:
        i = np.where(np.abs(t[i - 1] - at) <= np.abs(t[i] - at), i - 1, i)
    return frames, i.astype(np.int64)
