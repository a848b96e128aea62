"""The fifteen points as tracking tracks of a movie clip, and back (SPEC §7 names).

A track per point, named ``"P1 upper lip"`` … ``"N nose tip"`` (a track whose name starts with the
id also counts: ``"P1"``, ``"P1 my note"``; Blender's duplicates ``"P1.001"`` do not). Markers are
in clip frames (1 = the clip's first frame), normalised coordinates with the origin at the bottom
left; the core's arrays are pixels with the origin at the top left.

Markers FaceDrive's tracker wrote are *tracked* (``is_keyed`` False) and muted where the point was
lost. Markers a user placed or moved are *keyed*: a re-run keeps them and takes them as truth.
"""
from __future__ import annotations

import numpy as np

from .core import points as P


def clip_file(clip) -> str:
    """The clip's file (for an image sequence, one of its images) as an absolute path."""
    import bpy

    return bpy.path.abspath(clip.filepath, library=clip.library)


def clip_size(clip) -> tuple[int, int]:
    w, h = clip.size[:]
    if w <= 0 or h <= 0:
        raise ValueError(f"the clip '{clip.name}' cannot be read ({clip_file(clip)}): it has no frames "
                         "Blender can decode")
    return int(w), int(h)


def turns_movies() -> bool:
    """Whether this Blender shows a movie turned as its rotation metadata says (a phone's portrait video):
    4.4 and later do, 4.2 and 4.3 show the stored picture (tried on the bpy modules 4.2.23, 4.4.0, 4.5.18
    and 5.0.1 and on Blender 4.3.2). FaceDrive reads the frames the same way (:func:`.core.video.open_source`)."""
    import bpy

    return bpy.app.version >= (4, 4, 0)


def source_of(clip):
    """The clip's footage opened for streaming (:func:`.core.video.open_source`) as this Blender shows it:
    at its frame rate, turned as Blender turns it. Raises what ``open_source`` raises."""
    from .core.video import open_source

    shown = tuple(int(v) for v in clip.size[:])             # 0 × 0: Blender cannot show it
    return open_source(clip_file(clip), fps=float(clip.fps) if clip.fps > 0 else None,
                       size=shown if min(shown) > 0 else None, turned=turns_movies())


BLENDER_LENS = (24.0, 35.0)
"""A movie clip's camera as Blender loads every clip: 24 mm on a 35 mm sensor, whatever filmed it."""


def clip_camera(clip):
    """The clip camera's focal length and optical centre in the clip's pixels (x right, y down), as
    ``(focal_px, (x, y))``; the focal length None where it is not positive."""
    cam = clip.tracking.camera
    focal = float(cam.focal_length_pixels)
    _, h = clip_size(clip)
    pp = cam.principal_point_pixels                       # from the bottom-left
    return (focal if focal > 0 else None), (float(pp[0]), float(h - pp[1]))


def clip_lens(clip):
    """:func:`clip_camera`, or None where the camera is still the one Blender gives every clip
    (:data:`BLENDER_LENS`), which says nothing of the lens that filmed it."""
    cam = clip.tracking.camera
    focal, centre = clip_camera(clip)
    if (round(float(cam.focal_length), 6), round(float(cam.sensor_width), 6)) == BLENDER_LENS or focal is None:
        return None
    return focal, centre


def index_of_clip_frame(clip, frame: int) -> int:
    """Clip frame (1-based, as markers use) → 0-based frame index in the file."""
    return int(frame) - 1 + int(clip.frame_offset)


def clip_frame_of_index(clip, index: int) -> int:
    return int(index) + 1 - int(clip.frame_offset)


def scene_frame_of_clip_frame(clip, frame):
    return np.asarray(frame) + clip.frame_start - 1


def point_tracks(clip) -> dict:
    """``{point id: track}`` of the clip's point tracks (the first one per id)."""
    out = {}
    for t in clip.tracking.tracks:
        pid = P.parse_track_name(t.name)               # "P1.001" (a duplicate) is not a point track
        if pid is not None and pid not in out:
            out[pid] = t
    return out


def _to_px(co, w, h):
    return np.array([co[0] * w, (1.0 - co[1]) * h])


def read_points(clip, clip_frames) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Point positions on the given clip frames.

    Returns
    -------
    points : (F, 15, 2) float64
        Pixels (y down), NaN where the track has no marker or the marker is muted.
    present : (F, 15) bool
    keyed : (F, 15) bool
        Markers a user placed (keyed, not muted).
    """
    w, h = clip_size(clip)
    frames = np.asarray(list(clip_frames), dtype=np.int64)
    pts = np.full((len(frames), P.N_POINTS, 2), np.nan)
    keyed = np.zeros((len(frames), P.N_POINTS), bool)
    for pid, t in point_tracks(clip).items():
        i = P.index_of(pid)
        m_frame, m_co, m_mute, m_keyed = markers_of(t)
        k = np.searchsorted(frames, m_frame) if np.all(np.diff(frames) > 0) else None
        if k is None:                                   # frames not sorted: look each one up
            where = {int(f): j for j, f in enumerate(frames)}
            k = np.array([where.get(int(f), -1) for f in m_frame], dtype=np.int64)
            hit = k >= 0
        else:
            hit = (k < len(frames)) & (frames[np.minimum(k, len(frames) - 1)] == m_frame)
        use = hit & ~m_mute
        rows = k[use]
        pts[rows, i, 0] = m_co[use, 0] * w
        pts[rows, i, 1] = (1.0 - m_co[use, 1]) * h
        keyed[rows, i] = m_keyed[use]
    return pts, np.isfinite(pts).all(axis=2), keyed


def markers_of(track) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A track's markers in bulk: frames (M,) int, normalised co (M, 2), mute (M,), is_keyed (M,)."""
    n = len(track.markers)
    frame, co = np.empty(n, np.int32), np.empty(2 * n, np.float32)
    mute, keyed = np.empty(n, bool), np.empty(n, bool)
    track.markers.foreach_get("frame", frame)
    track.markers.foreach_get("co", co)
    track.markers.foreach_get("mute", mute)
    track.markers.foreach_get("is_keyed", keyed)
    return frame.astype(np.int64), co.reshape(-1, 2).astype(np.float64), mute, keyed


def hints(clip, first_frame: int, last_frame: int) -> dict:
    """Keyed (hand-placed) markers as tracker hints: ``{file index: (15, 2) pixels, NaN where none}``."""
    w, h = clip_size(clip)
    out = {}
    for pid, t in point_tracks(clip).items():
        i = P.index_of(pid)
        frame, co, mute, keyed = markers_of(t)
        for j in np.flatnonzero(keyed & ~mute & (frame >= first_frame) & (frame <= last_frame)):
            idx = index_of_clip_frame(clip, int(frame[j]))
            out.setdefault(idx, np.full((P.N_POINTS, 2), np.nan))[i] = _to_px(co[j], w, h)
    return out


def write_tracks(clip, index, points, lost, keep_keyed: bool = True) -> int:
    """Write tracked points as markers (making the tracks that are missing).

    Parameters
    ----------
    index : (F,) int
        0-based file frame indices.
    points : (F, 15, 2) float
        Pixels.
    lost : (F, 15) bool
        Muted markers there.
    keep_keyed : bool
        Leave the user's keyed markers as they are.

    Returns
    -------
    int: number of markers written.
    """
    w, h = clip_size(clip)
    tracks = point_tracks(clip)
    first = clip_frame_of_index(clip, int(index[0]))
    written = 0
    for p in P.POINTS:
        t = tracks.get(p.id)
        if t is None:
            t = clip.tracking.tracks.new(name=P.track_name(p), frame=first)
            t.markers[0].is_keyed = False                   # placeholder: written below
        for k, idx in enumerate(index):
            f = clip_frame_of_index(clip, int(idx))
            m = t.markers.find_frame(f, exact=True)
            if m is not None and keep_keyed and m.is_keyed and not m.mute:
                continue
            x, y = points[k, p.index]
            co = (float(x) / w, 1.0 - float(y) / h)
            if m is None:
                m = t.markers.insert_frame(f, co=co)
            else:
                m.co = co
            # The initialisation frame's markers are keyed (a re-run starts from them, and the
            # user corrects them there); every other marker is a tracked one.
            m.is_keyed = f == first
            m.mute = bool(lost[k, p.index])
            written += 1
    return written
