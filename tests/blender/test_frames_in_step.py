"""The frame FaceDrive tracks is the frame Blender shows for that clip frame (issue 14, item 4).

Blender's own decode is the reference: each clip frame is rendered through a clip strip in the
Sequencer (the same MovieClip image Blender shows in the Clip Editor), and compared with the image
FaceDrive's tracking job reads for that clip frame. Every source kind Blender reads: an image
sequence opened on a file in the middle of its numbers, a variable-frame-rate Matroska file, an
MPEG-1 program stream with a start frame and a frame offset, and an MP4 with an offset.
"""
from __future__ import annotations

import fractions

import numpy as np
import pytest

from tests.fixtures.footage import flagged_movie, with_exif_orientation


def numbered(i: int, w: int = 96, h: int = 64) -> np.ndarray:
    """A BGR image that tells its number by its grey level and its text."""
    import cv2

    img = np.full((h, w, 3), (i * 7) % 200 + 20, np.uint8)
    cv2.putText(img, str(i), (4, h - 12), cv2.FONT_HERSHEY_SIMPLEX, 1.1, (255, 255, 255), 2)
    return img


def blender_shows(bl, clip, clip_frames, tmp_path) -> list[np.ndarray]:
    """Grey images Blender shows for these clip frames (rendered through a Sequencer clip strip)."""
    import cv2

    scene = bl.data.scenes.new("frames in step")
    ed = scene.sequence_editor_create()
    strips = ed.strips if hasattr(ed, "strips") else ed.sequences
    strips.new_clip("clip", clip, 1, clip.frame_start)
    r = scene.render
    r.resolution_x, r.resolution_y = clip.size[0], clip.size[1]
    r.resolution_percentage = 100
    r.use_sequencer = True
    if hasattr(r.image_settings, "media_type"):
        r.image_settings.media_type = "IMAGE"
    r.image_settings.file_format = "PNG"
    scene.view_settings.view_transform = "Standard"
    window = bl.context.window_manager.windows[0]
    old = window.scene
    window.scene = scene
    out = []
    try:
        for k in clip_frames:
            scene.frame_set(int(clip.frame_start + k - 1))
            r.filepath = str(tmp_path / "shown.png")
            bl.ops.render.render(write_still=True, scene=scene.name)
            out.append(cv2.imread(str(tmp_path / "shown.png"), cv2.IMREAD_GRAYSCALE).astype(np.float64))
    finally:
        window.scene = old
        bl.data.scenes.remove(scene)
    return out


def facedrive_reads(clip, clip_frames) -> list[np.ndarray]:
    """Grey images FaceDrive's tracking job reads for these clip frames."""
    from facedrive.facedrive_addon import clip_io

    src = clip_io.source_of(clip)
    want = {clip_io.index_of_clip_frame(clip, k): k for k in clip_frames}
    got = {}
    for i, img in src.frames(min(want), max(want) + 1):
        if i in want:
            got[want[i]] = img.astype(np.float64)
    return [got[k] for k in clip_frames]


def set_offset(clip, offset: int) -> None:
    """Set a clip's frame offset as the Clip Editor does (it reloads the footage; a script's assignment
    alone leaves the first frame Blender decoded at load time in its cache)."""
    clip.frame_offset = offset
    clip.filepath = clip.filepath


def assert_in_step(bl, clip, clip_frames, tmp_path):
    shown = blender_shows(bl, clip, clip_frames, tmp_path)
    read = facedrive_reads(clip, clip_frames)
    for k, a, b in zip(clip_frames, shown, read):
        assert np.abs(a - b).mean() < 2.0, (k, np.abs(a - b).mean())


def test_an_image_sequence_opened_in_the_middle(bl, tmp_path):
    import cv2

    for i in range(1, 31):
        cv2.imwrite(str(tmp_path / f"f_{i:04d}.png"), numbered(i))
    clip = bl.data.movieclips.load(str(tmp_path / "f_0010.png"))
    assert clip.frame_duration == 21
    assert_in_step(bl, clip, [1, 2, 9, 21], tmp_path)
    set_offset(clip, 4)
    assert_in_step(bl, clip, [1, 5, 17], tmp_path)


def test_a_variable_frame_rate_movie(bl, tmp_path):
    av = pytest.importorskip("av")
    path = tmp_path / "vfr.mkv"
    out = av.open(str(path), "w")
    st = out.add_stream("mjpeg", rate=25)
    st.width, st.height, st.pix_fmt = 96, 64, "yuvj420p"
    st.time_base = fractions.Fraction(1, 1000)
    t, rng = 0, np.random.default_rng(0)
    for i in range(75):
        fr = av.VideoFrame.from_ndarray(numbered(i)[:, :, ::-1].copy(), format="rgb24").reformat(format="yuvj420p")
        fr.pts, fr.time_base = t, st.time_base
        for p in st.encode(fr):
            out.mux(p)
        t += int(rng.choice([40, 40, 80, 120]))
    for p in st.encode():
        out.mux(p)
    out.close()
    clip = bl.data.movieclips.load(str(path))
    assert clip.frame_duration > 75                     # Blender counts the duration × fps, not the images
    assert_in_step(bl, clip, [1, 3, 4, 15, 50, 75, 100, clip.frame_duration], tmp_path)


def test_an_mpeg_program_stream_with_a_start_frame_and_an_offset(bl, tmp_path, grid_clip):
    clip = bl.data.movieclips.load(str(grid_clip))
    clip.frame_start = 101
    set_offset(clip, 10)
    assert_in_step(bl, clip, [1, 20, 33, 50, 60], tmp_path)


def test_an_mp4_with_an_offset(bl, tmp_path):
    import cv2

    path = tmp_path / "numbers.mp4"
    w = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), 25, (96, 64))
    for i in range(60):
        w.write(numbered(i))
    w.release()
    clip = bl.data.movieclips.load(str(path))
    set_offset(clip, 7)
    assert_in_step(bl, clip, [1, 2, 30, 53], tmp_path)


def test_a_phone_movie_stored_sideways_with_a_rotation_flag(bl, tmp_path):
    """A phone films a portrait video as a landscape stream with a flag to turn it: Blender shows it
    turned, and so must the frames FaceDrive tracks (before, they were the stored sideways picture, and
    Track & Drive refused an upright face as "turned 90°")."""
    import cv2

    path = tmp_path / "portrait.mp4"
    flagged_movie(path, [numbered(i) for i in range(30)])
    clip = bl.data.movieclips.load(str(path))
    assert tuple(clip.size) == (96, 64)                               # Blender follows the flag
    assert_in_step(bl, clip, [1, 2, 17, 30], tmp_path)


def test_an_image_sequence_with_an_exif_orientation(bl, tmp_path):
    """Blender shows an image as it is stored, whatever its EXIF orientation says; OpenCV turns it unless
    told not to. FaceDrive reads it as Blender shows it (before, its markers went where the turned
    picture had the face)."""
    import cv2

    for i in range(1, 13):
        p = tmp_path / f"f_{i:04d}.jpg"
        cv2.imwrite(str(p), numbered(i), [cv2.IMWRITE_JPEG_QUALITY, 95])
        with_exif_orientation(p)
    assert cv2.imread(str(tmp_path / "f_0001.jpg")).shape[:2] == (96, 64)   # the EXIF is there: OpenCV turns it
    clip = bl.data.movieclips.load(str(tmp_path / "f_0001.jpg"))
    assert tuple(clip.size) == (96, 64)
    assert_in_step(bl, clip, [1, 5, 12], tmp_path)
