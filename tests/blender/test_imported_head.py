"""A head as a user brings it: ICT-FaceKit's neutral (MIT; ../shared/data/ict_facekit) through Blender's
OBJ importer, which leaves its axis conversion on the object as a 90° rotation. Add Landmarks and
Track & Drive must read the head where it stands in the scene, not as its mesh data lies."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from tests.blender.conftest import key_co

pytestmark = pytest.mark.shared_data
sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "scripts"))

TRANSFORM_ERROR = 0.5   # eye distances: mesh axes taken for scene axes put landmarks ≥ 1 E off (inside the head)
GOAL_MEAN, GOAL_MAX = 0.05, 0.10      # issue 16's goals for the guess


@pytest.fixture
def ict_head(bl, shared_data):
    """The imported head, active, and its true landmarks in world space (from ICT's landmark vertices)."""
    from ict import ICT

    from facedrive.facedrive_addon.core import points as P

    folder = shared_data / "ict_facekit"
    bl.ops.wm.obj_import(filepath=str(folder / "generic_neutral_mesh.obj"))
    obj = bl.context.selected_objects[0]
    bl.context.view_layer.objects.active = obj
    ict = ICT(folder)
    m = np.array(obj.matrix_world)
    pts = ict.points(ict.neutral) @ m[:3, :3].T + m[:3, 3]
    truth = {p.id: pts[i] for i, p in enumerate(P.POINTS)}
    return obj, truth


def landmark_errors(bl, obj, truth):
    from facedrive.facedrive_addon import rig_io

    world = {e[rig_io.LANDMARK_EMPTY_PROP]: np.array(e.matrix_world.translation)
             for e in bl.data.objects if rig_io.LANDMARK_EMPTY_PROP in e}
    e = np.linalg.norm(truth["P9"] - truth["P10"])
    return np.array([np.linalg.norm(world[k] - truth[k]) / e for k in truth])


def test_the_import_leaves_a_rotation_on_the_object(ict_head):
    obj, _ = ict_head
    assert abs(abs(obj.rotation_euler.x) - np.pi / 2) < 1e-6      # the premise of this module


def test_add_landmarks_reads_the_head_where_it_stands(bl, ict_head):
    obj, truth = ict_head
    assert bl.ops.facedrive.add_landmarks() == {"FINISHED"}
    err = landmark_errors(bl, obj, truth)
    assert err.mean() < TRANSFORM_ERROR and err.max() < 2 * TRANSFORM_ERROR, err.round(3)


def test_add_landmarks_is_accurate(bl, ict_head):
    obj, truth = ict_head
    assert bl.ops.facedrive.add_landmarks() == {"FINISHED"}
    err = landmark_errors(bl, obj, truth)
    assert err.mean() <= GOAL_MEAN and err.max() <= GOAL_MAX, err.round(3)


def test_add_landmarks_marks_the_ones_to_check(bl, ict_head):
    """The brows are hair, not shape: their empties are drawn as cubes and flagged, the others as spheres."""
    from facedrive.facedrive_addon import rig_io

    obj, _ = ict_head
    assert bl.ops.facedrive.add_landmarks() == {"FINISHED"}
    empties = {e[rig_io.LANDMARK_EMPTY_PROP]: e for e in obj.children if rig_io.LANDMARK_EMPTY_PROP in e}
    check = {k for k, e in empties.items() if e.get(rig_io.LANDMARK_CHECK_PROP)}
    assert check == {"P11", "P12", "P13", "P14"}
    assert {e.empty_display_type for k, e in empties.items() if k in check} == {"CUBE"}
    assert {e.empty_display_type for k, e in empties.items() if k not in check} == {"SPHERE"}


def _textured(bl, obj, colours, skin, size=1024):
    """Give the head a UV map (its front seen straight on: the file's X and Y) and an image of ``colours``
    (linear RGB per vertex; each pixel the nearest ``skin`` vertex's that faces the front, stored as an
    8-bit sRGB image, as a painted texture is) on its material's Base Color."""
    from scipy.spatial import cKDTree

    me = obj.data
    co = np.empty(len(me.vertices) * 3)
    me.vertices.foreach_get("co", co)
    co = co.reshape(-1, 3)
    normals = np.empty(len(me.vertices) * 3)
    me.vertex_normals.foreach_get("vector", normals)
    lo, hi = co[:, :2].min(axis=0), co[:, :2].max(axis=0)
    uv_of = (co[:, :2] - lo) / (hi - lo)
    vi = np.empty(len(me.loops), dtype=np.int64)
    me.loops.foreach_get("vertex_index", vi)
    layer = me.uv_layers.new(name="Front")
    layer.uv.foreach_set("vector", uv_of[vi].astype(np.float32).ravel())
    front = np.arange(len(co))[skin][normals.reshape(-1, 3)[skin, 2] > 0.2]
    yy, xx = np.mgrid[0:size, 0:size]
    _, near = cKDTree(uv_of[front]).query(np.c_[(xx.ravel() + 0.5) / size, (yy.ravel() + 0.5) / size])
    lin = colours[front[near]]
    srgb = np.where(lin <= 0.0031308, 12.92 * lin, 1.055 * np.clip(lin, 0, None) ** (1 / 2.4) - 0.055)
    image = bl.data.images.new("skin", size, size)
    image.pixels.foreach_set(np.c_[srgb, np.ones(len(srgb))].astype(np.float32).ravel())
    mat = bl.data.materials.new("skin")
    if bl.app.version < (5, 0, 0):
        mat.use_nodes = True
    tex = mat.node_tree.nodes.new("ShaderNodeTexImage")
    tex.image = image
    mat.node_tree.links.new(tex.outputs["Color"], mat.node_tree.nodes["Principled BSDF"].inputs["Base Color"])
    me.materials.append(mat)


def test_add_landmarks_reads_the_brows_from_the_heads_texture(bl, ict_head, shared_data):
    """The head's skin as an image texture (painted as the known-weights film paints it, brows and all):
    the brows are read from it, nothing is left flagged to check, every point within the goal, and the
    report says where the brows came from."""
    from film_ict import SKIN, vertex_colours
    from ict import ICT

    from facedrive.facedrive_addon import rig_io

    obj, truth = ict_head
    _textured(bl, obj, vertex_colours(ICT(shared_data / "ict_facekit")), SKIN)
    assert rig_io.skin_colours(obj)[1] == "the texture 'skin'"
    found = rig_io.guess_landmarks(obj)
    assert any("read from the mesh's colour (the texture 'skin')" in n for n in found.notes), found.notes
    assert bl.ops.facedrive.add_landmarks() == {"FINISHED"}
    err = landmark_errors(bl, obj, truth)
    assert err.mean() <= GOAL_MEAN and err.max() <= GOAL_MAX, err.round(3)
    assert not any(e.get(rig_io.LANDMARK_CHECK_PROP) for e in obj.children), \
        [e[rig_io.LANDMARK_EMPTY_PROP] for e in obj.children if e.get(rig_io.LANDMARK_CHECK_PROP)]


def test_the_sample_heads_brows_are_read_from_its_colour_attribute(bl, head):
    """The sample head's skin is a colour attribute on its material's Base Color: with its stored landmarks
    taken away, the guess reads the brows from it, within the goal of its true brows."""
    from facedrive.facedrive_addon import rig_io

    truth = rig_io.landmarks_of(head)
    del head[rig_io.LANDMARKS_PROP]
    found = rig_io.guess_landmarks(head)
    assert not found.unsure, found.notes
    assert any("(the colour attribute 'Col')" in n for n in found.notes), found.notes
    e = np.linalg.norm(truth["P9"] - truth["P10"])
    err = {k: float(np.linalg.norm(found.landmarks[k] - truth[k]) / e) for k in ("P11", "P12", "P13", "P14")}
    assert max(err.values()) <= GOAL_MAX, err


def test_track_and_drive_guesses_the_landmarks_and_moves_the_face(bl, ict_head, grid_clip):
    """No landmarks yet: Track & Drive guesses them, says so, and the speaker's face moves the imported
    head's face, not the back of its neck."""
    obj, truth = ict_head
    assert bl.ops.facedrive.track_and_drive(clip_path=str(grid_clip)) == {"FINISHED"}
    assert "landmarks guessed from the geometry" in obj.facedrive.status
    scene = bl.context.scene
    frames = range(scene.frame_start, scene.frame_end + 1)
    mouth = []
    for f in frames:
        scene.frame_set(f)
        mouth.append(obj["fd_mouth"])
    scene.frame_set(frames[int(np.argmax(mouth))])
    kb = obj.data.shape_keys.key_blocks
    rest = key_co(kb[0])
    driven = key_co(kb["FaceDrive"])
    m = np.array(obj.matrix_world)
    move = np.linalg.norm((driven - rest) @ m[:3, :3].T, axis=1)
    world = rest @ m[:3, :3].T + m[:3, 3]
    from facedrive.facedrive_addon.core.landmarks import face_frame

    q = face_frame(truth).to_face(world)                         # eye distances; w out of the face
    assert move.max() > 0.02 * np.linalg.norm(truth["P9"] - truth["P10"])      # the face moved
    top = move >= np.quantile(move, 0.995)
    # What moves most is on the face, before the ears (mesh axes taken for the scene's moved the back of
    # the neck instead, and nothing on the face).
    assert (q[top, 2] > -1.0).all()


@pytest.fixture
def lip_edges(bl, ict_head, shared_data):
    """ICT's neutral rigged from its true lip, eye and nose points, the jaw's pivot where the sample head
    has it, the jaw open: how far the upper lip's inner edge, the lower lip's, and the chin move, and
    the eye distance."""
    from ict import ICT

    from facedrive.facedrive_addon import rig_io, workflow
    from facedrive.facedrive_addon.core import points as P
    from facedrive.facedrive_addon.core.landmarks import face_frame

    obj, _ = ict_head
    ict = ICT(shared_data / "ict_facekit")
    v0 = ict.neutral                                          # the import keeps the file's axes in the mesh
    p = ict.points(v0)
    lm = {q.id: p[i] for i, q in enumerate(P.POINTS)}
    lm["EYE_L"], lm["EYE_R"] = v0[21451:23021].mean(axis=0), v0[23021:24591].mean(axis=0)
    lm["JAW"] = face_frame(lm).to_object([0.0, 0.272, -1.194])   # where the sample head has its pivot
    rig_io.store_landmarks(obj, lm)
    workflow.setup_rig(obj)
    drv = rig_io.driver_for(obj)
    off = drv.offsets(np.array([1.0, 0, 0, 0, 0]), drv.rig.default_gains(), None)
    inner_upper, inner_lower, chin = ict.landmarks68[[62, 66, 8]]
    return (float(np.linalg.norm(off[inner_upper])), float(np.linalg.norm(off[inner_lower])),
            float(np.linalg.norm(off[chin])), ict.eye_distance(v0))


def test_the_jaw_parts_lips_that_lie_on_each_other(lip_edges):
    """ICT's lips are two surfaces touching along the mouth (no shared vertices, no coincident ones):
    the open jaw takes the lower lip's inner edge down with the chin, as a mouth opens (before, both
    edges stayed and the lower lip only stretched)."""
    upper, lower, drop, eye = lip_edges
    assert drop > 0.1 * eye
    assert lower > 0.5 * drop                                            # the lower lip goes with the jaw


def test_the_upper_lip_stays_as_the_jaw_opens(lip_edges):
    """The upper lip's inner edge moves less than a tenth of the chin's motion (the scan's own jawOpen:
    0.06). Rig version 7 told the seam's sides by their neighbours' height, and where ICT's lip edges curl
    round each other it took the upper lip's edge for the lower's: the edge moved 0.11 of the chin."""
    upper, lower, drop, eye = lip_edges
    assert upper < 0.1 * drop                                            # the upper lip stays


def test_lower_teeth_and_tongue_follow_the_jaw_upper_teeth_and_eyes_stay(bl, ict_head, shared_data):
    """ICT's teeth are one piece each, its gums and tongue one more, its eyes their own: with the jaw
    open, the lower teeth go with the chin, the upper teeth and the eyes stay where they are (before,
    the parts inside the mouth followed the skin's weights, and upper teeth moved with the jaw)."""
    from ict import ICT

    from facedrive.facedrive_addon import rig_io, workflow

    obj, _ = ict_head
    ict = ICT(shared_data / "ict_facekit")
    import scan_match as S

    rig_io.store_landmarks(obj, S.true_landmarks(ict, ict.neutral))
    workflow.setup_rig(obj)
    drv = rig_io.driver_for(obj)
    off = np.linalg.norm(drv.offsets(np.array([1.0, 0, 0, 0, 0]), drv.rig.default_gains(), None), axis=1)
    e = ict.eye_distance(ict.neutral)
    chin = off[ict.landmarks68[8]]
    lower_incisor, upper_teeth, lower_molar = slice(19814, 19952), slice(17039, 19247), slice(19247, 19426)
    assert off[lower_incisor].min() > 0.5 * chin and off[lower_molar].min() > 0.3 * chin
    assert off[upper_teeth].max() < 0.01 * e          # every upper tooth, the front ones that hang low too
    assert off[21451:24591].max() < 1e-6 * e                       # the eyeballs
