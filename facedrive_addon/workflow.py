"""The steps behind the operators: track a clip, fit the curves, set up the rig, drive, clear.

Each step is a *plan* and an *apply*. The plan reads the file and computes everything (where it can
fail: an unreadable clip, no face, too few frames, a bad setting or landmark) and writes nothing; the
apply only writes, inside :func:`.guard.all_or_nothing`, so that whatever fails while writing puts
the file back as it was. Every failure is a :class:`FaceDriveError` with one sentence for the user.
Operators, the batch command and scripts all call these; the operators only add the UI.
"""
from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field, replace

import numpy as np

from . import clip_io, fcurves, handler, head_motion, keydrive, owned, rig_io
from .core import points as P
from .core.curves import CURVE_PROPS, CurveParams, compute_curves
from .core.detect import NoFaceError, TurnedFaceError, check_upright, detect_points
from .core.fitting import FitSettings
from .core.landmarks import LANDMARK_IDS
from .core.tracking import StartSearch, TrackResult, TrackerSettings, track_frames, work_reduction
from .core.video import read_ahead
from .errors import FaceDriveError
from .guard import all_or_nothing

StepError = FaceDriveError
"""The name the operators and scripts have used; the same type."""

WARN_LOST = 0.2
"""Above this share of lost point-frames Track & Drive warns (above the scene's Max Lost it stops)."""


# ---- settings ----------------------------------------------------------------------------------

def plan_settings(scene, n_frames: int | None = None) -> tuple[CurveParams, FitSettings]:
    """The scene's curve and fit settings, checked (and the neutral frame against the clip's length)."""
    s = scene.facedrive
    try:
        params, fit = s.curve_params(), s.fit_settings()
    except ValueError as exc:
        raise StepError(f"the FaceDrive settings of scene '{scene.name}' are not usable: {exc}") from None
    if n_frames is not None and s.neutral_mode == "FRAME" and not (0 <= s.neutral_offset < n_frames):
        raise StepError(f"the neutral frame is {s.neutral_offset} frames after the clip's first, but the clip has "
                        f"{n_frames} frames: set Neutral Frame between 0 and {n_frames - 1}")
    return params, fit


def resolve_path(path: str) -> str:
    """An absolute path for a clip path a user typed; a ``//`` path needs a saved file to be relative to."""
    import bpy

    if path.startswith("//") and not bpy.data.filepath:
        raise StepError(f"the clip path {path!r} is relative to the .blend file, and this file has not been saved: "
                        "save it first, or give an absolute path")
    return bpy.path.abspath(path)


def load_clip(path: str):
    """Load ``path`` as a movie clip (or reuse the one already loaded); returns (clip, newly loaded)."""
    import bpy

    path = resolve_path(path)
    if not os.path.exists(path):
        raise StepError(f"no clip at {path!r}")
    if os.path.isdir(path):
        raise StepError(f"{path!r} is a folder: give a movie file, or one image of a numbered sequence")
    n_before = len(bpy.data.movieclips)
    try:
        clip = bpy.data.movieclips.load(path, check_existing=True)
    except RuntimeError as exc:
        raise StepError(f"Blender cannot open {path!r} as a movie clip: {exc}") from None
    return clip, len(bpy.data.movieclips) > n_before


# ---- tracking ------------------------------------------------------------------------------------

TURN_HINT = 18.0
"""Degrees: where the head turns or nods farther than this (its pose from the tracked points) in a tenth of
the frames, the report suggests the Turning Head model. The pose read so on the talking-face recording,
whose head mostly faces the camera, passes 13° there (frames 0–999; 7–9° on frames 2000–3999); on the
rendered heads turning ±25° and nodding ±15° (bench/bench_turn.py), 20–28°."""


def _large_turn(points) -> float | None:
    """The angle the head's turn and nod pass in a tenth of the frames, where it is above TURN_HINT."""
    from .core.pose import head_pose, turn_degrees

    if len(points) < 2 or not np.isfinite(points).all():
        return None
    try:
        p90 = float(np.percentile(turn_degrees(head_pose(points)), 90))
    except (ValueError, np.linalg.LinAlgError):
        return None
    return p90 if p90 > TURN_HINT else None


def tracker_settings(scene) -> TrackerSettings:
    """The tracker's settings as the scene's FaceDrive settings choose them (the head model)."""
    return TrackerSettings(head_model=scene.facedrive.head_model.lower())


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
        if clip.library is not None:
            raise StepError(f"the clip '{clip.name}' is linked from {clip.library.filepath}: its tracks cannot be "
                            "written here; make it local first")
        if clip.filepath.startswith("//"):
            resolve_path(clip.filepath)
        try:
            self.source = clip_io.source_of(clip)
        except (FileNotFoundError, ValueError) as exc:
            raise StepError(f"the clip '{clip.name}' cannot be tracked: {exc}") from None
        n = min(self.source.info.n_frames - int(clip.frame_offset), int(clip.frame_duration))
        if n < 2:
            raise StepError(f"the clip '{clip.name}' has {max(n, 0)} frame(s) to track; tracking needs at least 2")
        self.start = int(clip.frame_offset)
        self.stop = self.start + n
        try:
            w, h = clip_io.clip_size(clip)
        except ValueError as exc:
            raise StepError(str(exc)) from None
        info = self.source.info
        if (info.width, info.height) != (w, h):
            # The markers are written in Blender's pixels: a file decoded here at another size (or turned)
            # would put every one of them in the wrong place.
            raise StepError(f"the clip '{clip.name}' is {w}×{h} in Blender, but its file decodes at "
                            f"{info.width}×{info.height} here: re-encode it (or save its frames as images) so that "
                            "both read the same picture")
        last_clip_frame = clip_io.clip_frame_of_index(clip, self.stop - 1)
        self.hints = clip_io.hints(clip, 1, last_clip_frame)
        init = self.hints.get(self.start, np.full((P.N_POINTS, 2), np.nan)).copy()
        self.init_notes = []
        self.auto_points = []
        self._first_shows = None            # a clip that opens on no face: what its first frame shows
        self._search = None
        self.reduction = 1
        self._gen = None
        self.total = self.stop - self.start
        self.index = np.empty(self.total, int)
        self.points = np.empty((self.total, P.N_POINTS, 2))
        self.conf = np.zeros((self.total, P.N_POINTS))
        self.lost = np.ones((self.total, P.N_POINTS), bool)
        self.away = np.zeros(self.total, bool)
        self.bad = []
        self.done = 0
        self._first = 0                     # where the track starts in these arrays
        missing = ~np.isfinite(init).all(axis=1)
        first = self.source.frame_bgr(self.start)
        if first is None:
            raise StepError(f"the first frame of '{clip.name}' ({self.source.frame_name(self.start)}) cannot be decoded")
        self.first_grey = float(first.mean())
        if missing.any():
            try:
                det = detect_points(first, mirrored=self.mirrored, frame_label=f"the first frame of '{clip.name}'",
                                    known=init)
            except TurnedFaceError as exc:
                raise StepError(self._shown_as_stored() or str(exc)) from None
            except NoFaceError as exc:
                if not missing.all():       # markers placed there: that is where the user starts
                    raise StepError(str(exc)) from None
                # A clip that opens on no face (black, a fade-in, a title card): the face is looked for
                # in the frames after it (advance), and tracked from the first that shows it.
                self._first_shows = "is blank" if "blank" in str(exc) else "shows none"
                self._search = StartSearch(self.source.frames(self.start + 1, self.stop, colour=True), self.hints,
                                           self.mirrored)
                return
            init[missing] = det.points[missing]
            self.init_notes = det.notes
            self.auto_points = [P.POINTS[i].id for i in np.where(missing)[0]]
        self._begin(self.start, init)

    def _shown_as_stored(self) -> str:
        """Why a movie flagged to be turned (a phone's portrait video) shows no upright face in a Blender
        that shows it as stored (4.2, 4.3), or "" where that is not so."""
        info = self.source.info
        if not info.rotation or info.turned:
            return ""
        import bpy

        version = ".".join(str(v) for v in bpy.app.version[:2])
        return (f"'{self.clip.name}' is stored turned, with a flag that turns it {info.rotation}° to show it (a phone's "
                f"portrait video): Blender {version} shows it as stored (4.4 and later turn it), and FaceDrive "
                "tracks the picture Blender shows; re-encode it upright, or open it in Blender 4.4 or later")

    def _begin(self, start: int, init) -> None:
        """Start tracking at clip frame index ``start`` from the points ``init`` there."""
        clip = self.clip
        problem = check_upright(init, self.mirrored)
        if problem:
            where = "placed automatically" if self.auto_points else "on the first frame"
            raise StepError(f"the points {where} of '{clip.name}' are not an upright face looking at the camera: "
                            f"{problem}")
        self.init = init
        eye = float(np.linalg.norm(init[P.index_of("P9")] - init[P.index_of("P10")]))
        self.reduction = work_reduction(eye, self.settings)
        self._first = self.done = start - self.start
        # The next frames decode in a background thread while this one is tracked (see close()).
        self._gen = track_frames(read_ahead(self.source.frames(start, self.stop, reduce=self.reduction)),
                                 init, 1.0 / self.reduction, self.hints, self.settings, self.mirrored)

    def _look(self, n: int) -> int:
        """Look for the face in up to ``n`` more frames of a clip that opens on none; how many frames it
        read, once tracking can start (it has: :meth:`_begin`), else None."""
        search = self._search
        before = search.looked
        for _ in range(n):
            if search.step():
                break
        self.done = search.looked
        if not search.done:
            return None
        search.close()
        self._search = None
        if search.found is None:
            stored = self._shown_as_stored()
            if stored:
                raise StepError(stored)
            raise StepError(f"no face in any of the {self.stop - self.start} frames of '{self.clip.name}' (its first "
                            f"{self._first_shows}): FaceDrive needs a frontal face looking at the camera; place the "
                            "points by hand in the Clip Editor (tracks P1 … P14, N) on a frame that shows it")
        i, init, notes, auto = search.found
        self.init_notes, self.auto_points = notes, auto
        self._begin(i, init)
        return search.looked - before

    @property
    def doing(self) -> str | None:
        """What the job is doing, for the status bar, where it is not tracking (None)."""
        return "looking for the face" if self._search is not None else None

    def advance(self, n: int = 1 << 30) -> bool:
        """Track up to ``n`` more frames (or look for the face in them, where the clip opens on none); True
        when the clip is finished."""
        if self._search is not None:
            used = self._look(n)
            if used is None:
                return False
            n = max(n - used, 1)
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
            self.away[k] = ft.face_away
            if ft.bad_frame:
                self.bad.append(int(i))
            self.done += 1
            if self.done >= self.total:
                self.close()
                return True
        return False

    def close(self) -> None:
        """Stop reading the clip (finished, failed or cancelled); the tracked frames stay."""
        if self._search is not None:
            self._search.close()
        if self._gen is not None:
            self._gen.close()

    def result(self) -> TrackResult:
        a, k = self._first, self.done
        return TrackResult(self.index[a:k], self.points[a:k], self.conf[a:k], self.lost[a:k], self.bad,
                           self.reduction, face_away=self.away[a:k].copy())

    def check(self, max_lost: float) -> list[str]:
        """Refuse a track that means nothing (named reason); returns warnings for a poor one."""
        res = self.result()
        name = self.clip.name
        if len(res.frames) < 2:
            raise StepError(f"only {len(res.frames)} frame(s) of '{name}' could be tracked")
        share = res.lost_share
        dark = f" (the clip is very dark: its first frame's mean grey is {self.first_grey:.0f} of 255)" \
            if self.first_grey < 40 and not self._first else ""
        if share > max_lost:
            raise StepError(f"the face was lost in {100 * share:.0f}% of point-frames of '{name}'{dark}, more than "
                            f"Max Lost ({100 * max_lost:.0f}%): nothing was written; correct markers in the Clip "
                            "Editor, or raise Max Lost to accept the track")
        warnings = []
        if self._first:
            warnings.append(f"no face on the first {self._first} frame(s) of '{name}': tracked from "
                            f"{self.source.frame_name(self.start + self._first)}, where the face is first seen (and "
                            "the picture's brightness holds); the frames before it have no markers")
        if share > WARN_LOST:
            warnings.append(f"{100 * share:.0f}% of point-frames lost{dark}: check the tracks in the Clip Editor")
        if res.face_away.any():
            warnings.append(f"a face in {100 * (1 - res.face_away.mean()):.0f}% of the clip (out of view on "
                            f"{int(res.face_away.sum())} frames, its markers muted there)")
        if self.bad:
            names = ", ".join(self.source.frame_name(i) for i in self.bad[:3])
            warnings.append(f"{len(self.bad)} unreadable or blank frame(s): {names}" + (" …" if len(self.bad) > 3 else ""))
        if self.settings.head_model == "image":
            turn = _large_turn(res.points)
            if turn is not None:
                warnings.append(f"the head turns or nods by {turn:.0f}° or more in a tenth of '{name}': Head: Turning "
                                "Head may follow it better (set it and track again)")
        return warnings

    def summary(self) -> str:
        res = self.result()
        msg = f"tracked '{self.clip.name}': {res.summary(with_bad=False)}"
        if self.auto_points:
            hand = [p.id for p in P.POINTS if p.id not in self.auto_points]
            which = ("all 15 points" if not hand else f"all but {', '.join(hand)}" if len(hand) < len(self.auto_points)
                     else ', '.join(self.auto_points))
            where = "the first frame" if not self._first else self.source.frame_name(self.start + self._first)
            msg += f"; placed automatically on {where}: {which}"
            if self.init_notes:
                msg += " (" + "; ".join(self.init_notes) + ")"
        return msg

    def apply(self) -> None:
        """Write the tracks into the clip."""
        res = self.result()
        clip_io.write_tracks(self.clip, res.frames, res.points, res.lost)


def track_clip(clip, scene) -> str:
    """Track a clip and write its tracks (the whole job in one call, for scripts)."""
    job = TrackJob(clip, scene.facedrive.mirrored)
    try:
        job.advance()
    finally:
        job.close()
    warnings = job.check(scene.facedrive.max_lost)
    with all_or_nothing(None, scene, clip, "Track Face"):
        job.apply()
    return "; ".join([job.summary()] + warnings)


# ---- curves ------------------------------------------------------------------------------------

def curves_from_clip(clip, scene):
    """Read the clip's point tracks and compute the five curves (nothing written)."""
    return curves_from_points(*points_from_clip(clip), scene, clip)


def points_from_clip(clip):
    """The clip's point tracks: (F, 15, 2) pixels, (F, 15) present, the F scene frames (nothing written)."""
    tracks = clip_io.point_tracks(clip)
    missing = [p.id for p in P.POINTS if p.id not in tracks]
    if missing:
        raise StepError(f"the clip '{clip.name}' has no track for {', '.join(missing)}: track it first "
                        "(or name your tracks P1 … P14, N)")
    try:
        clip_io.clip_size(clip)
    except ValueError as exc:
        raise StepError(str(exc)) from None
    frames = [f for f in range(1, int(clip.frame_duration) + 1)]
    pts, present, _ = clip_io.read_points(clip, frames)
    have = present.any(axis=1)
    if have.sum() < 2:
        raise StepError(f"the clip '{clip.name}' has point markers on {int(have.sum())} frame(s); "
                        "the curves need at least 2")
    lo, hi = np.where(have)[0][[0, -1]]
    pts, present = pts[lo:hi + 1], present[lo:hi + 1]
    scene_frames = clip_io.scene_frame_of_clip_frame(clip, np.arange(lo + 1, hi + 2))
    return pts, present, scene_frames


def curves_from_points(points, valid, scene_frames, scene, clip=None):
    """The five curves of (F, 15, 2) tracked points with the scene's settings (nothing written); with the
    clip they came from, the head's pose is taken out as its camera sees it where its lens is set
    (:func:`.clip_io.clip_lens`)."""
    params, fit = plan_settings(scene, len(points))
    lens = None if clip is None else clip_io.clip_lens(clip)
    if lens is not None:
        params = replace(params, focal_px=lens[0], centre=lens[1])
    try:
        return compute_curves(points, frames=np.asarray(scene_frames, float), valid=valid, params=params, fit=fit)
    except ValueError as exc:
        raise StepError(f"the curves cannot be computed: {exc}") from None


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


def _crank(obj, drv, res, scene):
    if obj.facedrive.jaw_mode != "CURVE" or drv is None or drv.rig.jaw is None:
        return None
    fps = scene.render.fps / scene.render.fps_base
    return drv.crank_series(res.frames, res.fitted[:, 0], fps)


def plan_head_motion(obj, points, valid, scene, clip, neutral: int, landmarks=None):
    """The head motion to write with the curves, where the scene asks for it (else None), relative to the
    curves' neutral frame (``CurveResult.neutral``); nothing written."""
    if not scene.facedrive.head_motion:
        return None
    if landmarks is None:
        try:
            landmarks = rig_io.landmarks_of(obj)
        except FaceDriveError as exc:
            raise StepError(f"Head Motion turns '{obj.name}' about its nose tip, and it has no usable landmarks "
                            f"({exc}): add them (Add Landmarks), or turn Head Motion off") from None
    return head_motion.plan(obj, points, valid, neutral, clip, landmarks)


def apply_curves(obj, res, scene, clip_name: str = "", drv=None, motion=None) -> str:
    """Write the fitted curves, the raw samples and the coefficients onto the face object (and the head's
    motion: :func:`plan_head_motion`)."""
    if drv is None and rig_io.has_rig(obj):
        drv = rig_io.driver_for(obj)
    fcurves.write_fit(obj, res.frames, res.fitted, res.raw, _crank(obj, drv, res, scene),
                      None if motion is None else motion.transforms, res.extra_fitted, res.extra_raw)
    if motion is None or motion.transforms is None:
        head_motion.put_back(obj)
    else:
        head_motion.written(obj, motion)
    if motion is not None and motion.rig is not None:
        fcurves.write_bone_motion(obj, motion.rig, motion.bone, res.frames, motion.bases)
    else:
        fcurves.remove_bone_motion(obj)
    owned.set_prop(obj, "fd_coefficients", [float(x) for x in np.asarray(res.fit.coefficients).ravel()])
    owned.set_prop(obj, "fd_fit", json.dumps(res.fit.to_dict(), default=_plain))  # CurveFit.from_dict(json.loads(…))
    obj.facedrive.clip_name = clip_name
    obj.facedrive.neutral_frame = int(round(res.frames[res.neutral]))
    scale = ("calibrated scale: 1 is a real face's full expression, " + _pose_note(clip_name)
             if scene.facedrive.curve_scale == "CALIBRATED" else "the paper's scale: each curve over its maximum in the clip")
    msg = f"{len(res.frames)} frames fitted ({res.fit.reason}; {scale}); {res.neutral_note}"
    for w in res.warnings:                    # gaps bridged, degree lowered, no motion, …
        msg += f"; {w}"
    if motion is not None:
        msg += f"; {motion.note}"
    return msg


def _pose_note(clip_name: str) -> str:
    """How the calibrated curves took the head's pose out (:func:`curves_from_points`)."""
    import bpy

    clip = bpy.data.movieclips.get(clip_name)
    if clip is not None and clip_io.clip_lens(clip) is not None:
        return f"the head's pose taken out as the clip's {clip.tracking.camera.focal_length:g} mm lens sees it"
    return ("the head's pose taken out as a distant camera sees it (for a face near the lens, set the clip's "
            "lens in the Clip Editor ▸ Track ▸ Camera)")


def _plain(x):
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, np.generic):
        return x.item()
    raise TypeError(f"cannot store {type(x).__name__}")


def fit_from_clip(obj, clip, scene) -> str:
    check_face(obj)
    pts, present, scene_frames = points_from_clip(clip)
    res = curves_from_points(pts, present, scene_frames, scene, clip)
    motion = plan_head_motion(obj, pts, present, scene, clip, res.neutral)
    drv = rig_io.driver_for(obj) if rig_io.has_rig(obj) else None
    with all_or_nothing(obj, scene, None, "Fit Curves"):
        return apply_curves(obj, res, scene, clip.name, drv, motion)


# ---- rig ---------------------------------------------------------------------------------------

def check_face(obj) -> None:
    """A local, editable, single-user mesh object in Object Mode (else a sentence saying what to do)."""
    rig_io.check_face_object(obj)
    if obj.data.users > 1:
        raise StepError(f"the mesh of '{obj.name}' is used by {obj.data.users} objects; FaceDrive writes a "
                        "shape key into it: make it single-user first (Object ▸ Relations ▸ Make Single User)")


def landmarks_from_empties(obj) -> dict | None:
    """Landmarks from the face's landmark empties (object space), or None if it has none."""
    found = {}
    inv = obj.matrix_world.inverted()
    for child in obj.children:
        lid = child.get(rig_io.LANDMARK_EMPTY_PROP)
        if lid in LANDMARK_IDS:
            found[lid] = np.array(inv @ child.matrix_world.translation)
    return found or None


@dataclass
class RigPlan:
    """A rig ready to be written: its landmarks and the driver built on them (nothing written yet)."""

    landmarks: dict
    driver: object
    new: bool
    note: str = ""                # what the rig leaves out by itself (loose parts), for the report
    guessed: str = ""             # said when the landmarks were guessed from the geometry
    version: int = 0              # a new rig's definition version (:mod:`.core.rig_versions`)




def plan_rig(obj, rebuild: bool = False, version: int | None = None) -> RigPlan:
    """The rig a step will use: the stored one, or one from the landmark empties; checked and built,
    nothing written. ``rebuild`` (Set Up Rig) prefers the empties where there are any and builds the
    rig afresh (the mesh's vertex groups may have changed since). A new rig is of ``version``
    (:mod:`.core.rig_versions`; default the newest)."""
    check_face(obj)
    lm = landmarks_from_empties(obj) if (rebuild or not rig_io.has_rig(obj)) else None
    guessed = False
    if lm is None:
        if not rig_io.has_rig(obj):
            # No landmarks yet: guess them from the geometry, as Add Landmarks would, and say so.
            try:
                found = rig_io.guess_landmarks(obj)
                lm = found.landmarks
            except ValueError as exc:
                raise StepError(f"'{obj.name}' has no landmarks, and none can be found on it: {exc}; add them (Add "
                                "Landmarks), move them onto the face, then Set Up Rig") from None
            guessed = True
            new = True
        else:
            lm = rig_io.landmarks_of(obj)
            new = rebuild or not obj.facedrive.has_rig
    else:
        new = True
    from .core.landmarks import check_landmarks

    try:
        lm = check_landmarks(lm)
    except ValueError as exc:
        if guessed:
            raise StepError(f"'{obj.name}' has no landmarks, and the ones guessed from its geometry are not a face "
                            f"({exc}): add them (Add Landmarks), move them onto the face, then Set Up Rig") from None
        raise StepError(f"the rig of '{obj.name}' cannot be built: {exc}") from None
    if not new:
        return RigPlan(lm, rig_io.driver_for(obj), False)
    exclude, note = rig_io.exclude_info(obj)
    said = (f"landmarks guessed from the geometry: check them ({', '.join(found.unsure) or 'all'} first; Add "
            "Landmarks shows them), then Set Up Rig") if guessed else ""
    from .core.rig_versions import RIG_VERSION, definition_of

    version = RIG_VERSION if version is None else version
    try:
        definition_of(version)
    except ValueError as exc:
        raise StepError(str(exc)) from None
    return RigPlan(lm, rig_io.build_driver(obj, lm, exclude, version=version), True, note, said, version)


def apply_rig(obj, plan: RigPlan) -> str:
    if plan.new:
        import math

        from .core.rig_versions import definition_of

        rig_io.store_landmarks(obj, plan.landmarks)
        obj.facedrive.rig_version = plan.version
        if not obj.facedrive.is_property_set("jaw_alpha"):       # the animator's α stays theirs
            obj.facedrive.jaw_alpha = math.radians(definition_of(plan.version).jaw.alpha_deg)
        rig_io.adopt_driver(obj, plan.driver)
        obj.facedrive.has_rig = True
        rig_io.sync_gains(obj)
    drv = plan.driver
    msg = f"rig of '{obj.name}': {len(drv.rig.muscles)} muscles, jaw and both eyelids on {drv.touched.size} vertices"
    return "; ".join(m for m in (plan.guessed, msg, plan.note) if m)


def setup_rig(obj, scene=None, version: int | None = None) -> str:
    """Build (or rebuild) the rig of a face object from its landmark empties or stored landmarks, of the
    rig definition's ``version`` (default the newest)."""
    import bpy

    plan = plan_rig(obj, rebuild=True, version=version)
    with all_or_nothing(obj, scene or bpy.context.scene, None, "Set Up Rig"):
        return apply_rig(obj, plan)


def plan_drive(obj, drv, first_values=None) -> None:
    """Check the gains and one frame's deformation before anything is written."""
    gains = rig_io.gains_of(obj, drv) if len(obj.facedrive.gains) else drv.rig.default_gains()
    values = np.zeros(5) if first_values is None else np.asarray(first_values, float)
    try:
        off = drv.offsets(values, gains, None if obj.facedrive.jaw_mode in ("AMPLITUDE", "OPENING") else 0.0)
    except ValueError as exc:
        raise StepError(f"'{obj.name}' cannot be driven: {exc}") from None
    if not np.all(np.isfinite(off)):
        raise StepError(f"'{obj.name}' cannot be driven: the deformation is not finite (check the muscle gains)")


def start_driving(obj, scene) -> None:
    if obj.facedrive.keys_driven:                     # driven through its shape keys until now
        keydrive.remove_drivers(obj)
        obj.facedrive.keys_driven = False
    rig_io.ensure_drive_key(obj)
    obj.facedrive.error = ""
    obj.facedrive.driving = True
    handler.drive_scene(scene)
    if not obj.facedrive.driving:
        raise StepError(f"'{obj.name}' could not be driven ({obj.facedrive.error})")


def drive(obj, scene) -> str:
    check_face(obj)
    if keydrive.uses_keys(obj):
        keys = keydrive.plan(obj)
        with all_or_nothing(obj, scene, None, "Drive"):
            return keydrive.apply(obj, keys)
    plan = plan_rig(obj)
    plan_drive(obj, plan.driver)
    with all_or_nothing(obj, scene, None, "Drive"):
        apply_rig(obj, plan)
        start_driving(obj, scene)
    return f"driving '{obj.name}'"


# ---- the scene ---------------------------------------------------------------------------------

def fps_of(scene) -> float:
    return scene.render.fps / scene.render.fps_base


def plan_scene(scene, clip) -> tuple[tuple[int, float] | None, str]:
    """The frame rate Track & Drive will give the scene (None: keep), and what to tell the user."""
    clip_fps = float(clip.fps)
    if not clip_fps > 0 or math.isclose(clip_fps, fps_of(scene), rel_tol=1e-4):
        return None, ""
    if scene.facedrive.match_clip_fps:
        fps = max(1, int(round(clip_fps)))
        return (fps, fps / clip_fps), (f"scene frame rate set to the clip's {clip_fps:g} fps (was "
                                       f"{fps_of(scene):g}; Clear sets it back)")
    ratio = fps_of(scene) / clip_fps
    how = f"{abs(ratio - 1) * 100:.0f}% {'faster' if ratio > 1 else 'slower'}"
    return None, (f"the clip is {clip_fps:g} fps and the scene {fps_of(scene):g} fps: the face follows the clip "
                  f"frame by frame, so it plays {how} than the video (Match Clip Frame Rate sets the scene's)")


def apply_scene(scene, obj, first: int, last: int, fps) -> None:
    s = scene.facedrive
    if not s.range_owner:
        s.range_owner = obj.name
        s.saved_range = (scene.frame_start, scene.frame_end)
        s.saved_fps, s.saved_fps_base = scene.render.fps, scene.render.fps_base
    if fps is not None:
        scene.render.fps, scene.render.fps_base = fps
    scene.frame_start, scene.frame_end = first, last


def restore_scene(scene, obj) -> None:
    s = scene.facedrive
    if s.range_owner and s.range_owner == obj.name:
        scene.frame_start, scene.frame_end = s.saved_range
        if s.saved_fps > 0:
            scene.render.fps, scene.render.fps_base = s.saved_fps, s.saved_fps_base
        s.range_owner = ""


# ---- Track & Drive -----------------------------------------------------------------------------

class TrackAndDriveJob:
    """Check everything, track, then compute the curves and the rig, and only then write tracks, rig,
    curves, scene settings and the drive key, all or nothing."""

    def __init__(self, context, obj, clip, loaded_clip: bool):
        self.obj, self.clip, self.loaded_clip = obj, clip, loaded_clip
        self.scene = context.scene
        check_face(obj)
        # A mesh with ARKit-named shape keys (Drive With: Auto) is driven through them, with no muscle rig.
        self.keys = keydrive.plan(obj) if keydrive.uses_keys(obj) else None
        self.rig = plan_rig(obj) if self.keys is None else None
        if self.rig is not None:
            plan_drive(obj, self.rig.driver)
        plan_settings(self.scene)
        self.fps, self.fps_note = plan_scene(self.scene, clip)
        self.track = TrackJob(clip, mirrored=self.scene.facedrive.mirrored, settings=tracker_settings(self.scene))
        plan_settings(self.scene, self.track.total)
        self.total = self.track.total

    @property
    def done(self):
        return self.track.done

    @property
    def doing(self):
        return self.track.doing

    def advance(self, n=1 << 30):
        return self.track.advance(n)

    def close(self):
        self.track.close()

    def apply(self) -> tuple[str, str]:
        """Write everything; returns (one sentence for the report, the details)."""
        warnings = self.track.check(self.scene.facedrive.max_lost)
        res = self.track.result()
        clip, obj, scene = self.clip, self.obj, self.scene
        scene_frames = clip_io.scene_frame_of_clip_frame(
            clip, np.array([clip_io.clip_frame_of_index(clip, i) for i in res.frames]))
        curves = curves_from_points(res.points_or_nan(), ~res.lost, scene_frames, scene, clip)
        rig = self.rig
        motion = plan_head_motion(obj, res.points_or_nan(), ~res.lost, scene, clip, curves.neutral,
                                  rig.landmarks if rig is not None else None)
        if rig is not None:
            plan_drive(obj, rig.driver, curves.fitted[0])
        details = [self.track.summary()] + warnings
        with all_or_nothing(obj, scene, clip, "Track & Drive"):
            self.track.apply()
            details.append(apply_rig(obj, rig) if rig is not None else keydrive.apply(obj, self.keys))
            details.append(apply_curves(obj, curves, scene, clip.name, rig.driver if rig is not None else None, motion))
            scene.active_clip = clip
            # The clip's range, also where it opens on no face (the curves hold their first value there).
            opens = clip_io.clip_frame_of_index(clip, self.track.start)
            first = clip_io.scene_frame_of_clip_frame(clip, np.array([opens]))[0]
            apply_scene(scene, obj, int(first), int(scene_frames[-1]), self.fps)
            if self.fps_note:
                details.append(self.fps_note)
            scene.frame_set(int(scene_frames[0]))
            if rig is not None:
                start_driving(obj, scene)
        short = f"Drove '{obj.name}' from {len(res.frames)} frames of '{clip.name}'"
        if rig is None:
            short += f" through {len(self.keys.drivers)} of its shape keys"
        notes = ([rig.guessed] if rig is not None and rig.guessed else []) + warnings + \
            ([self.fps_note] if self.fps_note and self.fps is None else [])
        short += f" ({notes[0]})" if notes else ""
        detail = "; ".join(details)
        obj.facedrive.status = short
        obj.facedrive.details = detail
        return short, detail

    def discard(self):
        """Remove the clip this job loaded, where nothing in the file uses it (after a failure or Esc)."""
        if self.loaded_clip:
            discard_clip(self.clip)
        self.loaded_clip = False


def discard_clip(clip) -> None:
    """Remove a clip FaceDrive loaded for a job that did not finish, unless something uses it now."""
    import bpy

    if clip.name in bpy.data.movieclips and not bpy.data.user_map(subset=[clip]).get(clip):
        bpy.data.movieclips.remove(clip)


# ---- Clear -------------------------------------------------------------------------------------

def clear(obj, scene=None) -> str:
    """Remove what FaceDrive made on the object (and the scene range it set); the rest stays as it is."""
    import bpy

    from . import arkit_io, baking

    scene = scene or bpy.context.scene
    owned.adopt_legacy(obj)
    with all_or_nothing(obj, scene, None, "Clear FaceDrive"):
        obj.facedrive.driving = False
        baking.remove_bake(obj)
        arkit_io.remove_import(obj)
        keydrive.remove_drivers(obj)
        obj.facedrive.keys_driven = False
        rig_io.remove_owned_keys(obj)
        fcurves.remove_fit(obj)
        head_motion.put_back(obj)
        fcurves.remove_bone_motion(obj)
        for name in owned.names(obj, owned.PROP):
            if name in obj.keys():
                del obj[name]
        for child in owned.ids(obj, owned.OBJECT):
            if child.name in bpy.data.objects:
                bpy.data.objects.remove(child)
        for child in list(obj.children):                 # landmark empties (0.1 kept no record of them)
            if child.get(rig_io.LANDMARK_EMPTY_PROP) is not None:
                bpy.data.objects.remove(child)
        ad = obj.animation_data
        if ad is not None:
            for prev in owned.names(obj, owned.BLEND_TYPE):
                ad.action_blend_type = prev
            if owned.owns(obj, owned.ANIM_DATA, "") and ad.action is None and not len(ad.nla_tracks) \
                    and not len(ad.drivers):
                obj.animation_data_clear()
        restore_scene(scene, obj)
        s = obj.facedrive
        s.gains.clear()
        s.owned.clear()
        s.has_rig = False                         # landmarks that came with the mesh stay, unrigged
        s.status = s.error = s.details = s.clip_name = s.drive_key = s.key_names = ""
        rig_io.forget(obj)
    return f"removed FaceDrive from '{obj.name}'"


__all__ = ["StepError", "TrackJob", "TrackAndDriveJob", "track_clip", "curves_from_clip", "curves_from_points",
           "apply_curves", "fit_from_clip", "plan_rig", "apply_rig", "setup_rig", "drive", "start_driving",
           "clear", "landmarks_from_empties", "load_clip", "plan_scene", "CURVE_PROPS"]
