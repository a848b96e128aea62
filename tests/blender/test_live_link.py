"""The capture as ARKit weights in a Live Link Face CSV (issue 19, item 4: the export half): written from
the curves as the scene plays them, the animator's keys included, with the head's angles from the clip."""
from __future__ import annotations

import numpy as np
import pytest

from tests.blender.test_track_and_drive import drive_grid


def _read(path):
    from facedrive.facedrive_addon.core import arkit

    return arkit.read_live_link_csv(path.read_text())


def test_the_export_writes_every_frame_of_each_curve_as_its_arkit_shapes(bl, head, grid_clip, tmp_path):
    from facedrive.facedrive_addon.core import arkit

    scene = drive_grid(bl, head, grid_clip)
    scene.frame_set(40)
    head["fd_mouth"] = 0.7                                    # an animator's key over the fit
    head.keyframe_insert('["fd_mouth"]', frame=40)
    frames = range(scene.frame_start, scene.frame_end + 1)
    scene.frame_set(frames[-1])                               # the key's change evaluated before frame 1 is read
    played = {}
    for f in frames:
        scene.frame_set(f)
        played[f] = [head[f"fd_{c}"] for c in arkit.CHANNELS]           # the five curves and the extra channels
    scene.frame_set(12)
    out = tmp_path / "capture.csv"
    assert bl.ops.facedrive.export_live_link(filepath=str(out)) == {"FINISHED"}
    assert scene.frame_current == 12
    cap = _read(out)
    assert len(cap.timecodes) == len(frames)
    col = {n: cap.weights[:, i] for i, n in enumerate(arkit.ARKIT_NAMES)}
    expect = np.array([played[f] for f in frames])
    for k, curve in enumerate(arkit.CHANNELS):
        for name, gain in arkit.DEFAULT_MAPPING.get(curve, ()):
            np.testing.assert_allclose(col[name], np.clip(gain * expect[:, k], 0, 1), atol=2e-6, err_msg=name)
    assert not col["mouthPucker"].any()                               # the extra channels only on request
    assert col["jawOpen"][40 - scene.frame_start] == pytest.approx(0.7, abs=2e-6)
    mapped = {n for t in arkit.DEFAULT_MAPPING.values() for n, _ in t}
    assert not any(col[n].any() for n in arkit.ARKIT_NAMES if n not in mapped)
    assert cap.timecodes[0] == "00:00:00:00.000"
    # The GRID speaker faces the camera and holds still: the head's angles are small but measured.
    assert np.all(np.isfinite(cap.head)) and np.abs(cap.head).max() < np.radians(10) and np.abs(cap.head).max() > 0


def test_the_extra_channels_go_out_on_their_own_shapes_on_request(bl, head, grid_clip, tmp_path):
    """Export with Extra Channels: each side's smile, the pucker, the stretches, the jaw's and lips'
    sideways motion and the brows' parts on their own ARKit shapes (arkit.EXTRA_MAPPING), as the scene
    plays them."""
    from facedrive.facedrive_addon.core import arkit

    scene = drive_grid(bl, head, grid_clip)
    frames = range(scene.frame_start, scene.frame_end + 1)
    played = []
    for f in frames:
        scene.frame_set(f)
        played.append([head[f"fd_{c}"] for c in arkit.CHANNELS])
    out = tmp_path / "extra.csv"
    assert bl.ops.facedrive.export_live_link(filepath=str(out), extra_channels=True) == {"FINISHED"}
    cap = _read(out)
    col = {n: cap.weights[:, i] for i, n in enumerate(arkit.ARKIT_NAMES)}
    expect = np.array(played)
    for k, channel in enumerate(arkit.CHANNELS):
        for name, gain in arkit.EXTRA_MAPPING.get(channel, ()):
            np.testing.assert_allclose(col[name], np.clip(gain * expect[:, k], 0, 1), atol=2e-6, err_msg=name)
    assert col["mouthPucker"].any() or col["mouthStretchLeft"].any()   # the speaker's lips moved one


def test_without_curves_there_is_nothing_to_export(bl, head, tmp_path):
    out = tmp_path / "none.csv"
    assert not bl.ops.facedrive.export_live_link.poll()
    from facedrive.facedrive_addon import arkit_io
    from facedrive.facedrive_addon.errors import FaceDriveError

    with pytest.raises(FaceDriveError, match="no FaceDrive curves"):
        arkit_io.export_live_link(head, bl.context.scene, str(out))
    assert not out.exists()


def test_a_file_that_cannot_be_written_is_said_and_nothing_is_left(bl, head, grid_clip, tmp_path):
    """A folder that is a file (a mistyped path): the report says so, and no partial file or temporary
    one is left anywhere."""
    drive_grid(bl, head, grid_clip)
    blocker = tmp_path / "notes.txt"
    blocker.write_text("not a folder")
    before = sorted(tmp_path.iterdir())
    with pytest.raises(RuntimeError, match="is a file, not a folder"):
        bl.ops.facedrive.export_live_link(filepath=str(blocker / "capture.csv"))
    assert sorted(tmp_path.iterdir()) == before and blocker.read_text() == "not a folder"


@pytest.fixture
def ict_with_keys(bl, shared_data):
    """ICT's head with all 53 of its expression scans as shape keys (ARKit names with _L/_R)."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "scripts"))
    from film_ict import add_ict_head
    from ict import ICT

    ict = ICT(shared_data / "ict_facekit")
    obj, _ = add_ict_head(bl.context.scene.collection, ict, keys=sorted(ict.expressions))
    bl.context.view_layer.objects.active = obj
    obj.select_set(True)
    return obj


def _capture(tmp_path, fps=60.0, seconds=2.0):
    from facedrive.facedrive_addon.core import arkit

    n = int(round(fps * seconds)) + 1
    t = np.arange(n) / fps
    w = np.zeros((n, len(arkit.ARKIT_NAMES)))
    w[:, arkit.ARKIT_NAMES.index("jawOpen")] = 0.5 - 0.5 * np.cos(2 * np.pi * t / seconds)
    w[:, arkit.ARKIT_NAMES.index("eyeBlinkLeft")] = (t > 0.5) & (t < 0.7)
    w[:, arkit.ARKIT_NAMES.index("browInnerUp")] = 0.4
    w[:, arkit.ARKIT_NAMES.index("tongueOut")] = 0.3                # ICT has no such shape
    path = tmp_path / "live_link.csv"
    path.write_text(arkit.write_live_link_csv(t + 37.0, fps, w))
    return path, t, w


def test_a_capture_keys_the_arkit_shape_keys_frame_by_frame(bl, ict_with_keys, tmp_path):
    """A 60 fps capture on a 25 fps scene: each scene frame gets the row nearest its time; ICT's halves of
    browInnerUp both get its weight; what the mesh has no key for is named in the report."""
    from facedrive.facedrive_addon.core import arkit

    obj = ict_with_keys
    scene = bl.context.scene
    scene.render.fps, scene.render.fps_base, scene.frame_start = 25, 1.0, 5
    path, t, w = _capture(tmp_path)
    assert bl.ops.facedrive.import_live_link(filepath=str(path)) == {"FINISHED"}
    assert "tongueOut" in obj.facedrive.status and "53 shape keys" in obj.facedrive.status
    kb = obj.data.shape_keys.key_blocks
    for f in (5, 17, 20, 30, 55):
        scene.frame_set(f)
        row = int(np.argmin(np.abs(t - (f - 5) / 25.0)))
        assert kb["jawOpen"].value == pytest.approx(w[row, arkit.ARKIT_NAMES.index("jawOpen")], abs=1e-6), f
        assert kb["eyeBlink_L"].value == pytest.approx(w[row, arkit.ARKIT_NAMES.index("eyeBlinkLeft")], abs=1e-6), f
        assert kb["browInnerUp_L"].value == kb["browInnerUp_R"].value == pytest.approx(0.4, abs=1e-6)
        assert kb["mouthSmile_L"].value == 0.0


def test_the_imported_capture_plays_without_the_addon_and_clear_takes_it_away(bl, ict_with_keys, tmp_path, addon):
    obj = ict_with_keys
    name = obj.name
    scene = bl.context.scene
    kb = obj.data.shape_keys.key_blocks
    kb["jawOpen"].value = 0.25                                      # the user's own setting before
    scene.render.fps, scene.render.fps_base = 25, 1.0
    path, _, _ = _capture(tmp_path, fps=25.0)
    assert bl.ops.facedrive.import_live_link(filepath=str(path)) == {"FINISHED"}
    scene.frame_set(scene.frame_start + 25)                          # half way: the jaw wide open
    open_value = kb["jawOpen"].value
    assert open_value == pytest.approx(1.0, abs=1e-6)
    blend = tmp_path / "imported.blend"
    bl.ops.wm.save_as_mainfile(filepath=str(blend))
    addon.unregister()
    try:
        bl.ops.wm.open_mainfile(filepath=str(blend))
        bl.context.scene.frame_set(bl.context.scene.frame_start + 25)
        assert bl.data.objects[name].data.shape_keys.key_blocks["jawOpen"].value == pytest.approx(open_value)
    finally:
        addon.register()
    obj = bl.data.objects[name]
    bl.context.view_layer.objects.active = obj
    assert bl.ops.facedrive.clear() == {"FINISHED"}
    keys = obj.data.shape_keys
    assert keys.animation_data is None or keys.animation_data.action is None
    assert not [a for a in bl.data.actions if a.name.startswith("FaceDrive ARKit")]
    assert keys.key_blocks["jawOpen"].value == pytest.approx(0.25)


def test_a_capture_is_not_keyed_over_the_users_own_shape_key_action(bl, ict_with_keys, tmp_path):
    obj = ict_with_keys
    keys = obj.data.shape_keys
    keys.key_blocks["jawOpen"].keyframe_insert("value", frame=1)
    mine = keys.animation_data.action
    path, _, _ = _capture(tmp_path)
    with pytest.raises(RuntimeError, match=f"already animated by the action '{mine.name}'"):
        bl.ops.facedrive.import_live_link(filepath=str(path))
    assert keys.animation_data.action == mine and obj.facedrive.arkit_action is None


def test_a_file_that_is_no_capture_is_refused_with_the_reason(bl, ict_with_keys, tmp_path):
    bad = tmp_path / "notes.csv"
    bad.write_text("name,value\nsmile,1\n")
    with pytest.raises(RuntimeError, match="cannot be read as a Live Link Face CSV: no 'Timecode' column"):
        bl.ops.facedrive.import_live_link(filepath=str(bad))
    with pytest.raises(RuntimeError, match="cannot be read"):
        bl.ops.facedrive.import_live_link(filepath=str(tmp_path / "missing.csv"))
    assert ict_with_keys.data.shape_keys.animation_data is None


def test_a_mesh_without_arkit_keys_offers_no_import(bl, head):
    assert not bl.ops.facedrive.import_live_link.poll()
