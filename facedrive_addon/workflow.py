"""The steps behind the operators: track a clip, fit the curves, set up the rig, drive.

Each step first computes everything in memory (where it can fail: unreadable clip, no face, too few
frames, bad landmarks) and only then writes to the file, so a failure leaves the file as it was.
Operators, the batch command and scripts all call these; the operators only add the UI.
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field

import numpy as np

from . import clip_io, fcurves, handler, rig_io
from .core import points as P
from .core.curves import CURVE_PROPS, compute_curves
from .core.detect import NoFaceError, detect_points
from .core.drive import FaceDriver
from .core.landmarks import LANDMARK_IDS, check_landmarks
from .core.rigdef import DEFAULT_DEFINITION, build_rig
from .core.tracking import TrackResult, TrackerSettings, track_frames, work_reduction
from .core.video import open_source, read_ahead


class StepError(ValueError):
    """A step that cannot run; the message says why and what to do."""


# ---- tracking ------------------------------------------------------------------------------------

@dataclass
class TrackJob:
    """Tracking a clip, one frame at a time (the modal operator calls :meth:`advance` on a timer).

    Nothing is written to the clip until :meth:`apply`.
    """

    clip: object
    mirrored: bool = False
    settings: TrackerSettings = field(default_factory=TrackerSettings)

    def __post_init__(self):
        clip = self.clip
        path = clip_io.clip_file(clip)
        try:
            self.source = open_source(path)
        except (FileNotFoundError, ValueError) as exc:
            raise StepError(f"the clip '{clip.name}' cannot be tracked: {exc}") from None
        n = min(self.source.info.n_frames - int(clip.frame_offset), int(clip.frame_duration))
        if n < 2:
            raise StepError(f"the clip '{clip.name}' has {n} frame(s); tracking needs at least 2")
        self.start = int(clip.frame_offset)
        self.stop = self.start + n
        last_clip_frame = clip_io.clip_frame_of_index(clip, self.stop - 1)
        self.hints = clip_io.hints(clip, 1, last_clip_frame)
        init = self.hints.get(self.start, np.full((P.N_POINTS, 2), np.nan)).copy()
        self.init_notes = []
        missing = ~np.isfinite(init).all(axis=1)
        if missing.any():
            img = self.source.frame_bgr(self.start)
            if img is None:
                raise StepError(f"the first frame of '{clip.name}' cannot be decoded")
            try:
                det = detect_points(img, mirrored=self.mirrored, frame_label=f"the first frame of '{clip.name}'")
            except NoFaceError as exc:
                raise StepError(str(exc)) from None
            init[missing] = det.points[missing]
            self.init_notes = det.notes
            self.auto_points = [P.POINTS[i].id for i in np.where(missing)[0]]
        else:
            self.auto_points = []
        self.init = init
        eye = float(np.linalg.norm(init[P.index_of("P9")] - init[P.index_of("P10")]))
        self.reduction = work_reduction(eye, self.settings)
        self.total = self.stop - self.start
        # The next frames decode in a background thread while this one is tracked (see close()).
        self._gen = track_frames(read_ahead(self.source.frames(self.start, self.stop, reduce=self.reduction)),
                                 init, 1.0 / self.reduction, self.hints, self.settings)
        self.index = np.empty(self.total, int)
        self.points = np.empty((self.total, P.N_POINTS, 2))
        self.conf = np.zeros((self.total, P.N_POINTS))
        self.lost = np.ones((self.total, P.N_POINTS), bool)
        self.bad = []
        self.done = 0

    def advance(self, n: int = 1 << 30) -> bool:
        """Track up to ``n`` more frames; True when the clip is finished."""
        for _ in range(n):
            try:
                i, ft = next(self._gen)
            except StopIteration:
                self.total = self.done
                self.close()
                return True
            except ValueError as exc:
                self.close()
                raise StepError(f"tracking '{self.clip.name}' failed: {exc}") from None
            k = self.done
            self.index[k], self.points[k], self.conf[k], self.lost[k] = i, ft.points, ft.confidence, ft.lost
            if ft.bad_frame:
                self.bad.append(int(i))
            self.done += 1
            if self.done >= self.total:
                self.close()
                return True
        return False

    def close(self) -> None:
        """Stop reading the clip (finished, failed or cancelled); the tracked frames stay."""
        self._gen.close()

    def result(self) -> TrackResult:
        k = self.done
        return TrackResult(self.index[:k], self.points[:k], self.conf[:k], self.lost[:k], self.bad, self.reduction)

    def apply(self) -> str:
        """Write the tracks into the clip; returns a one-line summary."""
        res = self.result()
        if len(res.frames) < 2:
            raise StepError(f"only {len(res.frames)} frame(s) of '{self.clip.name}' were tracked")
        clip_io.write_tracks(self.clip, res.frames, res.points, res.lost)
        msg = f"tracked '{self.clip.name}': {res.summary()}"
        if self.auto_points:
            msg += f"; placed automatically on the first frame: {len(self.auto_points)} point(s)"
        return msg


def track_clip(clip, mirrored=False) -> str:
    job = TrackJob(clip, mirrored)
    job.advance()
    return job.apply()


# ---- curves ------------------------------------------------------------------------------------

def curves_from_clip(clip, scene):
    """Read the clip's point tracks and compute the five curves (nothing written)."""
    tracks = clip_io.point_tracks(clip)
    missing = [p.id for p in P.POINTS if p.id not in tracks]
    if missing:
        raise StepError(f"the clip '{clip.name}' has no track for {', '.join(missing)}: track it first "
                        "(or name your tracks P1 … P14, N)")
    frames = [f for f in range(1, int(clip.frame_duration) + 1)]
    pts, present, _ = clip_io.read_points(clip, frames)
    have = present.any(axis=1)
    if have.sum() < 2:
        raise StepError(f"the clip '{clip.name}' has point markers on {int(have.sum())} frame(s); "
                        "the curves need at least 2")
    lo, hi = np.where(have)[0][[0, -1]]
    pts, present = pts[lo:hi + 1], present[lo:hi + 1]
    scene_frames = clip_io.scene_frame_of_clip_frame(clip, np.arange(lo + 1, hi + 2))
    return curves_from_points(pts, present, scene_frames, scene)


def curves_from_points(points, valid, scene_frames, scene):
    """The five curves of (F, 15, 2) tracked points with the scene's settings (nothing written)."""
    s = scene.facedrive
    try:
        res = compute_curves(points, frames=np.asarray(scene_frames, float), valid=valid,
                             params=s.curve_params(), fit=s.fit_settings())
    except ValueError as exc:
        raise StepError(f"the curves cannot be computed: {exc}") from None
    return res


def crank_series(obj, drv: FaceDriver, res, scene) -> np.ndarray | None:
    if obj.facedrive.jaw_mode != "CURVE" or drv.rig.jaw is None:
        return None
    fps = scene.render.fps / scene.render.fps_base
    return drv.crank_series(res.frames, res.fitted[:, 0], fps)


def refresh_crank(obj, scene) -> None:
    """After a change of jaw mode: recompute the curve-driven crank from the fitted mouth curve."""
    if fcurves.fit_action(obj) is None or not rig_io.has_rig(obj):
        return
    drv = rig_io.driver_for(obj)
    if obj.facedrive.jaw_mode != "CURVE" or drv.rig.jaw is None:
        fcurves.replace_crank(obj, None, None)
        return
    frames, mouth = fcurves.fitted_series(obj, 0)
    fps = scene.render.fps / scene.render.fps_base
    fcurves.replace_crank(obj, frames, drv.crank_series(frames, mouth, fps))


def apply_curves(obj, res, scene, clip_name: str = "") -> str:
    """Write the fitted curves, the raw samples and the coefficients onto the face object."""
    crank = None
    if rig_io.has_rig(obj) and obj.facedrive.jaw_mode == "CURVE":
        crank = crank_series(obj, rig_io.driver_for(obj), res, scene)
    fcurves.write_fit(obj, res.frames, res.fitted, res.raw, crank)
    obj["fd_coefficients"] = [float(x) for x in np.asarray(res.fit.coefficients).ravel()]
    obj["fd_fit"] = json.dumps(res.fit.to_dict(), default=_plain)   # CurveFit.from_dict(json.loads(…))
    obj.facedrive.clip_name = clip_name
    msg = f"{len(res.frames)} frames fitted ({res.fit.reason})"
    for w in res.warnings:                    # gaps bridged, degree lowered, …
        msg += f"; {w}"
    return msg


def _plain(x):
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, np.generic):
        return x.item()
    raise TypeError(f"cannot store {type(x).__name__}")


def fit_from_clip(obj, clip, scene) -> str:
    res = curves_from_clip(clip, scene)
    return apply_curves(obj, res, scene, clip.name)


# ---- rig ---------------------------------------------------------------------------------------

def landmarks_from_empties(obj) -> dict | None:
    """Landmarks from the face's landmark empties (object space), or None if it has none."""
    found = {}
    inv = obj.matrix_world.inverted()
    for child in obj.children:
        lid = child.get(rig_io.LANDMARK_EMPTY_PROP)
        if lid in LANDMARK_IDS:
            found[lid] = np.array(inv @ child.matrix_world.translation)
    return found or None


def prepare_rig(obj) -> dict:
    """Check that a rig can be built on the object (nothing written); returns its landmarks."""
    rig_io.check_face_object(obj)
    if obj.data.users > 1:
        raise StepError(f"the mesh of '{obj.name}' is used by {obj.data.users} objects; FaceDrive writes a "
                        "shape key into it: make it single-user first (Object ▸ Relations ▸ Make Single User)")
    lm = landmarks_from_empties(obj)
    if lm is None:
        if not rig_io.has_rig(obj):
            raise StepError(f"'{obj.name}' has no landmarks: add them (Add Landmarks), move them onto the face, "
                            "then Set Up Rig")
        lm = rig_io.landmarks_of(obj)
    try:
        q = check_landmarks(lm)
        build_rig(rig_io.rest_positions(obj), q, DEFAULT_DEFINITION, exclude=rig_io.exclude_mask(obj),
                  edges=rig_io.mesh_edges(obj.data))
    except ValueError as exc:
        raise StepError(f"the rig of '{obj.name}' cannot be built: {exc}") from None
    return q


def store_rig(obj, landmarks: dict) -> str:
    rig_io.store_landmarks(obj, landmarks)
    rig_io.forget(obj)
    obj.facedrive.has_rig = True
    rig_io.sync_gains(obj)
    drv = rig_io.driver_for(obj)
    return f"rig of '{obj.name}': {len(drv.rig.muscles)} muscles, jaw and both eyelids on {drv.touched.size} vertices"


def setup_rig(obj) -> str:
    """Build (or rebuild) the rig of a face object from its landmark empties or stored landmarks."""
    return store_rig(obj, prepare_rig(obj))


def start_driving(obj, scene) -> None:
    rig_io.ensure_drive_key(obj)
    obj.facedrive.error = ""
    obj.facedrive.driving = True
    handler.drive_scene(scene)
    if not obj.facedrive.driving:
        raise StepError(obj.facedrive.error)


def clear(obj) -> None:
    """Remove everything FaceDrive added to the object; its geometry is then as before."""
    obj.facedrive.driving = False
    from . import baking

    baking.remove_bake(obj)
    rig_io.remove_drive_key(obj)
    fcurves.remove_fit(obj)
    for key in list(obj.keys()):
        if key.startswith("fd_") or key.startswith("facedrive_"):
            del obj[key]
    for child in list(obj.children):
        if child.get(rig_io.LANDMARK_EMPTY_PROP) is not None or child.get("facedrive_overlay"):
            import bpy

            bpy.data.objects.remove(child)
    obj.facedrive.gains.clear()
    obj.facedrive.has_rig = False
    obj.facedrive.status = ""
    obj.facedrive.error = ""
    obj.facedrive.clip_name = ""
    rig_io.forget(obj)
    for prop in CURVE_PROPS:
        if prop in obj.keys():
            del obj[prop]
