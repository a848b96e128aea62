"""A character's own ARKit shape keys driven by the curves instead of muscles (issue 19, item 1): ICT's
head with its 53 light-stage expression scans as shape keys (ARKit names with _L/_R), driven end to end
from a real clip, through plain drivers that play and render without the add-on."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
pytestmark = pytest.mark.shared_data
PROPS = ("fd_mouth", "fd_eye_l", "fd_eye_r", "fd_face", "fd_brow")


@pytest.fixture
def character(bl, shared_data):
    sys.path.insert(0, str(REPO / "scripts"))
    from film_ict import add_ict_head
    from ict import ICT

    ict = ICT(shared_data / "ict_facekit")
    obj, _ = add_ict_head(bl.context.scene.collection, ict, keys=sorted(ict.expressions))
    for kb in obj.data.shape_keys.key_blocks[1:]:
        kb.value = 0.0                                                  # a character at rest
    bl.context.view_layer.objects.active = obj
    obj.select_set(True)
    return obj


def _expected(obj, key):
    """The key's value as the mapping says: Σ gain × curve over its rows, within the key's slider."""
    total = sum(r.gain * obj[f"fd_{r.curve}"] for r in obj.facedrive.key_map if r.key == key)
    kb = obj.data.shape_keys.key_blocks[key]
    return min(max(total, kb.slider_min), kb.slider_max)


def test_track_and_drive_drives_the_characters_own_keys(bl, character, grid_clip):
    obj = character
    assert obj.facedrive.drive_target == "AUTO"
    assert bl.ops.facedrive.track_and_drive(clip_path=str(grid_clip)) == {"FINISHED"}
    s = obj.facedrive
    assert "through 9 of its shape keys" in s.status and s.keys_driven and not s.driving
    mapped = {(r.curve, r.key) for r in s.key_map}
    assert mapped == {("mouth", "jawOpen"), ("eye_l", "eyeBlink_L"), ("eye_r", "eyeBlink_R"), ("face", "mouthSmile_L"),
                      ("face", "mouthSmile_R"), ("brow", "browInnerUp_L"), ("brow", "browInnerUp_R"),
                      ("brow", "browOuterUp_L"), ("brow", "browOuterUp_R")}
    for prop in ("fd_smile_l", "fd_pucker", "fd_jaw_left", "fd_brow_outer_r"):
        assert prop in obj.keys(), prop                                 # every extra channel is fitted too
    keys = obj.data.shape_keys
    assert "FaceDrive" not in keys.key_blocks and not s.has_rig            # no muscle rig, no drive key
    for fc in keys.animation_data.drivers:
        assert fc.driver.is_simple_expression, fc.data_path             # plays without Python scripts
    scene = bl.context.scene
    mouth = []
    for f in range(scene.frame_start, scene.frame_end + 1):
        scene.frame_set(f)
        mouth.append(obj["fd_mouth"])
        for key in {r.key for r in s.key_map}:
            # (Within 1e-4: a key read 0.0 where its curve read 1.05e-5, on a frame where the curve leaves 0.)
            assert keys.key_blocks[key].value == pytest.approx(_expected(obj, key), abs=1e-4), (f, key)
    assert max(mouth) > 0.05                                            # the speaker's mouth moved it
    assert keys.key_blocks["mouthFunnel"].value == 0.0                  # unmapped keys stay the user's


def test_an_animators_key_on_a_curve_moves_its_shape_keys(bl, character, grid_clip, tmp_path):
    """The README's recipe: key the curve as it is on both sides, then the value wanted between. (Keys
    inserted from a script show once Blender rebuilds the object's animation, as the UI's key insertion,
    a render or opening the file does; the muscles' handler happens to do it on every frame, so the file
    is saved and opened again here.)"""
    obj = character
    assert bl.ops.facedrive.track_and_drive(clip_path=str(grid_clip)) == {"FINISHED"}
    scene = bl.context.scene
    for f in (25, 35):
        scene.frame_set(f)
        obj.keyframe_insert('["fd_face"]', frame=f)
    scene.frame_set(30)
    obj["fd_face"] = 0.8
    obj.keyframe_insert('["fd_face"]', frame=30)
    name = obj.name
    bl.ops.wm.save_as_mainfile(filepath=str(tmp_path / "keyed.blend"))
    bl.ops.wm.open_mainfile(filepath=str(tmp_path / "keyed.blend"))
    scene, obj = bl.context.scene, bl.data.objects[name]
    scene.frame_set(31)
    scene.frame_set(30)
    kb = obj.data.shape_keys.key_blocks
    assert kb["mouthSmile_L"].value == pytest.approx(0.8, abs=1e-5)
    assert kb["mouthSmile_R"].value == pytest.approx(0.8, abs=1e-5)


def test_the_mapping_is_edited_in_place_and_the_drivers_follow(bl, character, grid_clip):
    obj = character
    assert bl.ops.facedrive.track_and_drive(clip_path=str(grid_clip)) == {"FINISHED"}
    s = obj.facedrive
    jaw = next(r for r in s.key_map if r.key == "jawOpen")
    jaw.gain = 0.5
    scene = bl.context.scene
    frame = max(range(scene.frame_start, scene.frame_end + 1), key=lambda f: (scene.frame_set(f), obj["fd_mouth"])[1])
    scene.frame_set(frame)
    kb = obj.data.shape_keys.key_blocks
    assert kb["jawOpen"].value == pytest.approx(0.5 * obj["fd_mouth"], abs=1e-5)
    assert bl.ops.facedrive.key_map_add() == {"FINISHED"}
    row = s.key_map[-1]
    row.curve, row.key, row.gain = "mouth", "mouthFunnel", 0.25
    scene.frame_set(frame)
    assert kb["mouthFunnel"].value == pytest.approx(0.25 * obj["fd_mouth"], abs=1e-5)
    assert bl.ops.facedrive.key_map_remove(index=len(s.key_map) - 1) == {"FINISHED"}
    scene.frame_set(frame)
    ad = obj.data.shape_keys.animation_data
    assert ad.drivers.find('key_blocks["mouthFunnel"].value') is None


def test_the_driven_keys_play_without_the_addon_and_clear_removes_only_ours(bl, character, grid_clip, tmp_path,
                                                                             addon):
    obj = character
    keys = obj.data.shape_keys
    theirs = keys.key_blocks["cheekPuff_L"].driver_add("value")      # the user's own driver stays
    theirs.driver.expression = "0.125"
    assert bl.ops.facedrive.track_and_drive(clip_path=str(grid_clip)) == {"FINISHED"}
    scene = bl.context.scene
    scene.frame_set(40)
    want = {k.name: k.value for k in keys.key_blocks}
    blend = tmp_path / "character.blend"
    bl.ops.wm.save_as_mainfile(filepath=str(blend))
    name = obj.name
    addon.unregister()
    try:
        bl.ops.wm.open_mainfile(filepath=str(blend))
        bl.context.scene.frame_set(41)
        bl.context.scene.frame_set(40)
        got = {k.name: k.value for k in bl.data.objects[name].data.shape_keys.key_blocks}
        assert got == pytest.approx(want, abs=1e-6)
    finally:
        addon.register()
    obj = bl.data.objects[name]
    bl.context.view_layer.objects.active = obj
    assert bl.ops.facedrive.clear() == {"FINISHED"}
    ad = obj.data.shape_keys.animation_data
    assert [fc.data_path for fc in ad.drivers] == ['key_blocks["cheekPuff_L"].value']
    assert not obj.facedrive.keys_driven


def test_muscles_can_still_be_chosen(bl, character, grid_clip):
    obj = character
    obj.facedrive.drive_target = "MUSCLES"
    assert bl.ops.facedrive.track_and_drive(clip_path=str(grid_clip)) == {"FINISHED"}
    assert obj.facedrive.driving and obj.facedrive.has_rig and not obj.facedrive.keys_driven
    ad = obj.data.shape_keys.animation_data
    assert ad is None or not len(ad.drivers)


def test_a_key_the_user_already_drives_is_refused_by_name(bl, character, grid_clip):
    obj = character
    obj.data.shape_keys.key_blocks["jawOpen"].driver_add("value").driver.expression = "0.5"
    with pytest.raises(RuntimeError, match="'jawOpen' of 'ICT head' is already driven by a driver of yours"):
        bl.ops.facedrive.track_and_drive(clip_path=str(grid_clip))
    assert not obj.facedrive.keys_driven and not len(obj.facedrive.key_map)


sys.path.insert(0, str(REPO / "scripts"))
from scan_match import SCAN_OF_KEY  # noqa: E402  (the baked keys → ICT's scans of those shapes)

NOT_MET: dict[str, str] = {}
"""Keys whose goal is not met yet, with the reason (strict expected failures). browInnerUp read 0.899 up to
rig version 8 (each side's medial frontalis fitted with the parts weighed as much as the whole raise)."""


@pytest.fixture(scope="module")
def baked_cosines(addon, shared_data):
    """ICT's neutral head (as an OBJ import leaves it, painted, no expression keys), rigged from its true
    landmarks (as the rig's own scan comparison is, scripts/scan_match.py), its ARKit keys baked: each
    key's offsets against ICT's scan of that shape on the face area (cosine, magnitude ratio). (From
    the landmarks Set Up Rig finds on it the blinks read 0.84: the found lids are the opening's.)"""
    import bpy

    sys.path.insert(0, str(REPO / "scripts"))
    import scan_match as S
    from film_ict import LEFT_OUT, add_ict_head
    from ict import ICT

    from facedrive.facedrive_addon import rig_io
    from facedrive.facedrive_addon.core.arkit import canonical

    bpy.ops.wm.read_factory_settings(use_empty=True)
    ict = ICT(shared_data / "ict_facekit")
    obj, _ = add_ict_head(bpy.context.scene.collection, ict, keys=[])
    bpy.context.view_layer.objects.active = obj
    rig_io.store_landmarks(obj, S.true_landmarks(ict, ict.neutral))       # the mesh keeps the file's cm
    assert bpy.ops.facedrive.setup_rig() == {"FINISHED"}
    assert bpy.ops.facedrive.bake_arkit() == {"FINISHED"}
    keep = np.ones(len(ict.neutral), bool)
    keep[LEFT_OUT.start:LEFT_OUT.stop] = False
    area = np.zeros(len(ict.neutral), bool)
    area[S.FACE_AREA] = True
    face = area[keep]
    kb = obj.data.shape_keys.key_blocks
    basis = np.array([v.co[:] for v in kb[0].data])
    out = {}
    for name, scans in SCAN_OF_KEY.items():
        ours = np.array([v.co[:] for v in kb[name].data]) - basis
        scan = sum(ict.expressions[s] for s in scans)[keep]
        a, b = ours[face].ravel(), scan[face].ravel()
        out[name] = (float(a @ b / (np.linalg.norm(a) * np.linalg.norm(b))), float(np.linalg.norm(a) / np.linalg.norm(b)))
        assert canonical(name) == name
    out["_status"] = obj.facedrive.status
    return out


def test_bake_arkit_makes_the_keys_and_says_so(baked_cosines):
    assert "baked 8 ARKit shape keys" in baked_cosines["_status"]


@pytest.mark.parametrize("name", [pytest.param(n, marks=pytest.mark.xfail(strict=True, reason=NOT_MET[n]))
                                  if n in NOT_MET else n for n in SCAN_OF_KEY])
def test_each_baked_key_moves_the_face_as_the_scan_of_that_shape(baked_cosines, name):
    """Issue 19's goal: the baked ARKit keys of a FaceDrive-rigged ICT face against the scan's own shapes,
    cosine ≥ 0.9."""
    cos, ratio = baked_cosines[name]
    assert cos >= 0.9, (name, round(cos, 3), round(ratio, 3))


def test_a_muscle_bake_keeps_the_baked_arkit_keys(bl, head, grid_clip):
    """Bake to Shape Keys replaces its own earlier bake, not the ARKit keys baked beside it."""
    assert bl.ops.facedrive.track_and_drive(clip_path=str(grid_clip)) == {"FINISHED"}
    assert bl.ops.facedrive.bake_arkit() == {"FINISHED"}
    assert bl.ops.facedrive.bake() == {"FINISHED"}
    assert bl.ops.facedrive.bake() == {"FINISHED"}
    names = set(head.data.shape_keys.key_blocks.keys())
    assert {"jawOpen", "eyeBlinkLeft", "browOuterUpRight"} <= names
    assert bl.ops.facedrive.clear() == {"FINISHED"}
    assert head.data.shape_keys is None or not {"jawOpen", "eyeBlinkLeft"} & set(head.data.shape_keys.key_blocks.keys())


def test_clear_keeps_a_driver_the_user_added_on_the_shape_keys_after_a_bake(bl, head, grid_clip):
    assert bl.ops.facedrive.track_and_drive(clip_path=str(grid_clip)) == {"FINISHED"}
    assert bl.ops.facedrive.bake() == {"FINISHED"}
    mine = head.shape_key_add(name="smile", from_mix=False)
    mine.driver_add("value").driver.expression = "0.25"
    assert bl.ops.facedrive.clear() == {"FINISHED"}
    ad = head.data.shape_keys.animation_data
    assert ad is not None and [fc.data_path for fc in ad.drivers] == ['key_blocks["smile"].value']


def test_use_extra_channels_maps_each_channel_to_its_own_key(bl, character, grid_clip):
    """*Use Extra Channels* (issue 19, item 2): the jaw and the eyes as before, every extra channel on its
    own ARKit key (both halves of ICT's split browInnerUp), the face and brow curves' rows gone; the
    drivers follow at once and each key is its channel on every frame."""
    obj = character
    assert bl.ops.facedrive.track_and_drive(clip_path=str(grid_clip)) == {"FINISHED"}
    assert bl.ops.facedrive.key_map_extra() == {"FINISHED"}
    s = obj.facedrive
    assert {(r.curve, r.key) for r in s.key_map} == {
        ("mouth", "jawOpen"), ("eye_l", "eyeBlink_L"), ("eye_r", "eyeBlink_R"), ("smile_l", "mouthSmile_L"),
        ("smile_r", "mouthSmile_R"), ("stretch_l", "mouthStretch_L"), ("stretch_r", "mouthStretch_R"),
        ("pucker", "mouthPucker"), ("jaw_left", "jawLeft"), ("jaw_right", "jawRight"), ("mouth_left", "mouthLeft"),
        ("mouth_right", "mouthRight"), ("brow_inner", "browInnerUp_L"), ("brow_inner", "browInnerUp_R"),
        ("brow_outer_l", "browOuterUp_L"), ("brow_outer_r", "browOuterUp_R")}
    keys = obj.data.shape_keys
    assert len(keys.animation_data.drivers) == 16
    scene = bl.context.scene
    for f in range(scene.frame_start, scene.frame_end + 1, 7):
        scene.frame_set(f)
        for key in {r.key for r in s.key_map}:
            assert keys.key_blocks[key].value == pytest.approx(_expected(obj, key), abs=1e-4), (f, key)


def test_a_fit_from_before_the_extra_channels_says_their_keys_stay_at_rest(bl, character):
    """A file whose fit has the five curves alone (made before the extra channels): mapped to the extra
    channels, Drive says their keys stay at 0 until the curves are fitted again, and the Live Link export
    of the extra channels is refused with the reason, no file written."""
    from facedrive.facedrive_addon import arkit_io, fcurves
    from facedrive.facedrive_addon.errors import FaceDriveError

    obj = character
    five = np.linspace(0.0, 0.8, 20)[:, None] * np.ones(5)
    fcurves.write_fit(obj, np.arange(1, 21), five, five)
    assert not fcurves.has_extras(obj)
    assert bl.ops.facedrive.key_map_extra() == {"FINISHED"}
    assert bl.ops.facedrive.drive() == {"FINISHED"}
    assert obj.facedrive.keys_driven
    from facedrive.facedrive_addon import keydrive

    assert "the fit has no extra channels" in keydrive.apply(obj, keydrive.plan(obj))
    out = Path(bl.app.tempdir) / "extra.csv"
    with pytest.raises(FaceDriveError, match="no extra channels"):
        arkit_io.export_live_link(obj, bl.context.scene, str(out), extra_channels=True)
    assert not out.exists()


def test_a_row_on_an_extra_channel_drives_its_key(bl, character, grid_clip):
    """A mapping row edited to the left smile's own channel: mouthSmile_L then follows fd_smile_l."""
    obj = character
    assert bl.ops.facedrive.track_and_drive(clip_path=str(grid_clip)) == {"FINISHED"}
    row = next(r for r in obj.facedrive.key_map if r.key == "mouthSmile_L")
    row.curve = "smile_l"
    scene = bl.context.scene
    kb = obj.data.shape_keys.key_blocks
    seen = []
    for f in range(scene.frame_start, scene.frame_end + 1):
        scene.frame_set(f)
        # (a driven key's value below 1e-4 reads 0)
        assert kb["mouthSmile_L"].value == pytest.approx(min(obj["fd_smile_l"], 1.0), abs=1e-4), f
        seen.append(obj["fd_smile_l"])
    assert max(seen) > 0.01
    fc = obj.data.shape_keys.animation_data.drivers.find('key_blocks["mouthSmile_L"].value')
    assert fc.driver.variables[0].targets[0].data_path == '["fd_smile_l"]' and fc.driver.is_simple_expression
