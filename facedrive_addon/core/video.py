"""Frames from a video file or an image sequence, streamed one at a time (OpenCV, no bpy).

Whatever a Blender MovieClip can be is accepted: a movie file (.mp4, .avi, .webm, .mpg, .mov, …),
a printf-style sequence pattern (``shot_%04d.png``), or the path of one image of a numbered
sequence (``shot_0001.png``; its siblings with the same prefix, digit count and suffix follow).

Frame k (0-based) is the image Blender shows for that frame of a MovieClip opened on the same path:

- an image sequence starts at the file it was opened on (``shot_0010.png``: frame 0 is file 10, not
  the lowest-numbered file of the folder) and runs over consecutive numbers up to the first missing
  one, as Blender counts it;
- a movie is decoded from its start, in order, never by seeking (OpenCV's seek lands frames late on
  MPEG program streams); frame k is the last decoded image whose timestamp is at or before k / fps
  from the first one, which is what Blender shows on a variable-frame-rate file too (several frames
  then show the same image).

Pixels are the ones Blender shows, too. An image's EXIF orientation is not applied (Blender 4.2 to 5.0
shows an image as it is stored; OpenCV alone would turn it). A movie's rotation metadata (a phone's
portrait video is stored sideways with a flag to turn it) is applied or not as the caller says
(:func:`open_source`'s ``turned``: Blender turns such movies from 4.4 on, and 4.2 and 4.3 show them as
stored), and where the caller also gives the size Blender shows, a reading of the other size is turned
the other way.

Frames are decoded lazily and handed out as 8-bit grey images; nothing is kept, so memory does not
grow with the clip's length. A frame that fails to decode in the middle of a clip is reported as
``None`` (the caller flags it and goes on), never as an exception.
"""
from __future__ import annotations

import os
import queue
import re
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

import numpy as np

__all__ = ["ClipInfo", "VideoSource", "open_source", "read_ahead", "IMAGE_SUFFIXES"]

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".tif", ".tiff", ".exr", ".bmp", ".webp", ".jp2")
_DIGITS = re.compile(r"^(.*?)(\d+)(\.[^.]+)$")


@dataclass(frozen=True)
class ClipInfo:
    """What is known about a clip before reading it.

    Attributes
    ----------
    path : str
        The file or pattern as given.
    width, height : int
        Frame size in pixels.
    n_frames : int
        Number of frames (for movies, what the container says; decoding may find fewer).
    fps : float
        Frames per second (0 for image sequences, which carry none).
    kind : str
        ``"movie"`` or ``"sequence"``.
    first_number : int
        For a sequence, the number in the name of frame 0's file (0 for movies).
    turned : bool
        For a movie, its frames are turned as its rotation metadata says (see the module docstring).
    rotation : int
        For a movie, the quarter turns its rotation metadata asks for, in degrees (0: none; a phone's
        portrait video: 90 or 270).
    """

    path: str
    width: int
    height: int
    n_frames: int
    fps: float
    kind: str
    first_number: int = 0
    turned: bool = True
    rotation: int = 0


class VideoSource:
    """A clip opened for streaming. Use :func:`open_source` to make one.

    Frame indices are 0-based positions in the clip (the Blender side adds the clip's start frame).
    """

    def __init__(self, info: ClipInfo, files: list[str] | None):
        self.info = info
        self._files = files

    @property
    def files(self) -> list[str] | None:
        """The image files of a sequence, in order (None for a movie)."""
        return None if self._files is None else list(self._files)

    def frame_name(self, index: int) -> str:
        """How to name frame ``index`` to a person: the image's file name, or "frame k of <movie>"."""
        if self._files is not None and 0 <= index < len(self._files):
            return os.path.basename(self._files[index])
        return f"frame {index + 1} of {os.path.basename(self.info.path)}"

    def frames(self, start: int = 0, stop: int | None = None, reduce: int = 1, colour: bool = False
               ) -> Iterator[tuple[int, np.ndarray | None]]:
        """Yield ``(index, image)`` for ``start <= index < stop``.

        Parameters
        ----------
        start, stop : int
            Range of 0-based frame indices (``stop`` defaults to the clip's end).
        reduce : {1, 2, 4, 8}
            Decode at 1/reduce of the full size (JPEG sequences decode that way directly, which is
            much faster; other sources are resized).
        colour : bool
            BGR (H, W, 3) images instead of grey ones.

        Yields
        ------
        index : int
        image : (H, W) or (H, W, 3) uint8, or None
            None where the frame could not be decoded.
        """
        import cv2

        if reduce not in (1, 2, 4, 8):
            raise ValueError(f"reduce must be 1, 2, 4 or 8, got {reduce}")
        n = self.info.n_frames
        stop = n if stop is None else min(int(stop), n)
        start = max(int(start), 0)
        if self._files is not None:
            grey_flag = {1: cv2.IMREAD_GRAYSCALE, 2: cv2.IMREAD_REDUCED_GRAYSCALE_2,
                         4: cv2.IMREAD_REDUCED_GRAYSCALE_4, 8: cv2.IMREAD_REDUCED_GRAYSCALE_8}[reduce]
            colour_flag = {1: cv2.IMREAD_COLOR, 2: cv2.IMREAD_REDUCED_COLOR_2,
                           4: cv2.IMREAD_REDUCED_COLOR_4, 8: cv2.IMREAD_REDUCED_COLOR_8}[reduce]
            grey_flag |= cv2.IMREAD_IGNORE_ORIENTATION              # as Blender shows it (module docstring)
            colour_flag |= cv2.IMREAD_IGNORE_ORIENTATION
            for i in range(start, stop):
                img = cv2.imread(self._files[i], colour_flag if colour else grey_flag)
                if img is not None and img.dtype != np.uint8:     # 16-bit PNG, EXR
                    img = _to_uint8(img, colour)
                yield i, img
            return
        size = (self.info.width // reduce, self.info.height // reduce)
        for i, img in self._movie_frames(start, stop):
            if img is not None:
                if not colour and img.ndim == 3:
                    img = cv2.cvtColor(img, cv2.COLOR_BGR2GRAY)
                if reduce != 1:
                    img = cv2.resize(img, size, interpolation=cv2.INTER_AREA)
            yield i, img

    def _movie_frames(self, start: int, stop: int) -> Iterator[tuple[int, np.ndarray | None]]:
        """BGR frames ``start … stop − 1`` of a movie, decoded in order from the file's start.

        Frame k is the last image whose timestamp is at most k / fps after the first image's (a
        constant-rate file: image k). Timestamps that do not increase (a container without them)
        fall back to counting images. An image that fails to decode is None for the frames it covers.
        """
        import cv2

        fps = self.info.fps if self.info.fps > 0 else 25.0
        tol_ms = 1e-3 * 1000.0 / fps                     # float noise in the timestamps, not a frame
        cap = _capture(self.info.path, self.info.turned)
        try:
            shown = None                 # the image on screen at the current time, and its timestamp
            shown_ms = None
            pending = None               # the next decoded image (timestamp, image), not yet shown
            count = 0
            t0 = None
            ended = False
            last_ms = -np.inf
            for i in range(0, stop):
                t_ms = 1000.0 * i / fps
                while not ended:
                    if pending is None:
                        ok = cap.grab()
                        if not ok:
                            ended = True
                            break
                        ok, img = cap.retrieve()
                        ms = float(cap.get(cv2.CAP_PROP_POS_MSEC))
                        if t0 is None:
                            t0 = ms
                        rel = ms - t0
                        if not np.isfinite(rel) or rel <= last_ms:
                            rel = last_ms + 1000.0 / fps if count else 0.0
                        last_ms = rel
                        count += 1
                        pending = (rel, img if ok else None)
                    if pending[0] <= t_ms + tol_ms:
                        shown_ms, shown = pending
                        pending = None
                        continue
                    break
                if ended and pending is None and (shown_ms is None or t_ms > shown_ms + 1500.0 / fps):
                    return                                   # past the last image: the clip is over
                if i >= start:
                    yield i, shown
        finally:
            cap.release()

    def frame_bgr(self, index: int) -> np.ndarray | None:
        """One frame in colour (H, W, 3) uint8 BGR, or None if it cannot be decoded (for initialisation)."""
        for _, img in self.frames(index, index + 1, colour=True):
            return img
        return None


def _to_uint8(img: np.ndarray, colour: bool = False) -> np.ndarray:
    import cv2

    if img.ndim == 3 and not colour:
        img = cv2.cvtColor(img, cv2.COLOR_BGR2GRAY)
    if img.dtype == np.uint16:
        return (img >> 8).astype(np.uint8)
    return np.clip(np.nan_to_num(img.astype(np.float32)) * 255.0, 0, 255).astype(np.uint8)


def _sequence_files(path: str) -> tuple[list[str], int] | None:
    """The files of an image sequence given by a pattern or one member, and the first one's number;
    None if the path is not an image sequence.

    Given one member (``shot_0010.png``), the sequence starts there and runs over consecutive numbers
    up to the first missing file, as a Blender MovieClip opened on that file does; given a pattern, it
    starts at the lowest number present.
    """
    p = Path(path)
    if "%" in p.name:                                   # printf pattern, e.g. frame_%04d.png
        m = re.search(r"%0?(\d*)d", p.name)
        if not m:
            return None
        prefix, suffix = p.name[:m.start()], p.name[m.end():]
        rx = re.compile(re.escape(prefix) + r"(\d+)" + re.escape(suffix) + "$")
    elif p.suffix.lower() in IMAGE_SUFFIXES:
        m = _DIGITS.match(p.name)
        if not m:
            return ([str(p)] if p.is_file() else []), 0      # a single still image
        prefix, digits, suffix = m.groups()
        first = int(digits)
        files = []
        while True:
            f = p.parent / f"{prefix}{first + len(files):0{len(digits)}d}{suffix}"
            if not f.is_file():
                return files, first
            files.append(str(f))
    else:
        return None
    folder = p.parent if str(p.parent) else Path(".")
    if not folder.is_dir():
        return [], 0
    found = sorted((int(mm.group(1)), str(folder / name)) for name in os.listdir(folder)
                   if (mm := rx.match(name)))
    return [f for _, f in found], (found[0][0] if found else 0)


def open_source(path: str | os.PathLike, fps: float | None = None, size: tuple[int, int] | None = None,
                turned: bool = True) -> VideoSource:
    """Open a movie file or an image sequence for streaming.

    ``fps`` (a movie's frame rate as the caller counts frames, e.g. Blender's ``MovieClip.fps``)
    overrides the rate the container reports; it sets which image each frame shows. ``turned``: a
    movie's frames are turned as its rotation metadata says (as Blender shows them from 4.4 on), or
    read as stored. ``size`` (width, height: the size Blender shows the clip at, ``MovieClip.size``):
    where the frames read so are not that size and read the other way they are, they are read the
    other way (a quarter turn tells; a half turn does not, and ``turned`` decides).

    Raises
    ------
    FileNotFoundError
        The file (or every file of the sequence) is missing.
    ValueError
        The file exists but OpenCV cannot read it, or it holds fewer than two frames (tracking needs
        a neutral frame and at least one more).
    """
    import cv2

    path = os.fspath(path)
    seq = _sequence_files(path)
    if seq is not None:
        files, number = seq
        if not files:
            raise FileNotFoundError(f"no image sequence found at {path!r}")
        first = cv2.imread(files[0], cv2.IMREAD_UNCHANGED)
        if first is None:
            raise ValueError(f"cannot read the image {files[0]!r}: not an image OpenCV can decode")
        info = ClipInfo(path, int(first.shape[1]), int(first.shape[0]), len(files), 0.0, "sequence", number)
        src = VideoSource(info, files)
    else:
        if not os.path.isfile(path):
            raise FileNotFoundError(f"no movie file at {path!r}")
        cap = _capture(path, turned)
        try:
            ok, img = cap.read() if cap.isOpened() else (False, None)
            if not ok:
                raise ValueError(f"cannot read the movie {path!r}: OpenCV/FFmpeg cannot decode it")
            if size is not None and tuple(size) == (img.shape[0], img.shape[1]) != (img.shape[1], img.shape[0]):
                cap.release()                              # a quarter turn the caller shows the other way
                turned = not turned
                cap = _capture(path, turned)
                ok, img = cap.read()
                if not ok:
                    raise ValueError(f"cannot read the movie {path!r}: OpenCV/FFmpeg cannot decode it")
            n = int(cap.get(cv2.CAP_PROP_FRAME_COUNT))
            rotation = int(round(float(cap.get(cv2.CAP_PROP_ORIENTATION_META) or 0.0))) % 360
            fps = float(fps) if fps and fps > 0 else float(cap.get(cv2.CAP_PROP_FPS) or 0.0)
            if n <= 0:                                     # some containers do not say: count
                n = 1
                while cap.grab():
                    n += 1
        finally:
            cap.release()
        info = ClipInfo(path, int(img.shape[1]), int(img.shape[0]), n, fps, "movie", turned=turned, rotation=rotation)
        src = VideoSource(info, None)
    if info.n_frames < 2:
        raise ValueError(f"{path!r} holds {info.n_frames} frame(s); tracking needs at least 2 "
                         "(the neutral frame and one more)")
    return src


def _capture(path, turned: bool = True):
    """An OpenCV capture of the movie at ``path`` that turns its frames as the movie's rotation metadata
    says (``turned``: as Blender 4.4 and later do; OpenCV's FFmpeg backend leaves them as stored unless
    told), or leaves them as stored."""
    import cv2

    cap = cv2.VideoCapture(path)
    if cap.isOpened():
        cap.set(cv2.CAP_PROP_ORIENTATION_AUTO, 1 if turned else 0)
    return cap


class _Failed:
    def __init__(self, exc: BaseException):
        self.exc = exc


_END = object()


def read_ahead(frames, depth: int = 4):
    """Iterate ``frames`` with the next ``depth`` items decoded by a background thread.

    OpenCV decodes without holding Python's lock, so the next frames are read while the caller
    works on this one. Items, their order and exceptions are the same as iterating ``frames``
    directly; closing this generator (or dropping it) stops the thread and closes ``frames``.
    """
    box: queue.Queue = queue.Queue(maxsize=max(int(depth), 1))
    stop = threading.Event()

    def put(item) -> bool:
        while not stop.is_set():
            try:
                box.put(item, timeout=0.05)
                return True
            except queue.Full:
                pass
        return False

    def work():
        it = iter(frames)
        try:
            for item in it:
                if not put(item):
                    break
            else:
                put(_END)
        except BaseException as exc:       # handed to the consumer, raised there
            put(_Failed(exc))
        finally:
            close = getattr(it, "close", None)
            if close is not None:
                close()

    thread = threading.Thread(target=work, name="facedrive-read-ahead", daemon=True)
    thread.start()
    try:
        while True:
            item = box.get()
            if item is _END:
                return
            if isinstance(item, _Failed):
                raise item.exc
            yield item
    finally:
        stop.set()
        thread.join()
