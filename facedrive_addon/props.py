"""FaceDrive's settings as Blender properties: ``Scene.facedrive`` and ``Object.facedrive``.

Each group turns itself into the core's plain settings (:meth:`fit_settings`, :meth:`curve_params`),
so operators never copy fields by hand.
"""
from __future__ import annotations

import bpy
from bpy.props import (BoolProperty, CollectionProperty, EnumProperty, FloatProperty, FloatVectorProperty,
                       IntProperty, IntVectorProperty, PointerProperty, StringProperty)

from .core import linkage
from .core.channels import ARKIT_OF, EXTRA_CHANNELS
from .core.curves import CurveParams
from .core.fitting import FitSettings

FIT_MODES = (
    ("AUTO", "Auto", "The paper's single polynomial for short clips (≤ 200 frames), windowed polynomials beyond"),
    ("POLYNOMIAL", "Polynomial", "One least-squares polynomial over the whole clip (the paper's method)"),
    ("WINDOWED", "Windowed", "Overlapping local polynomials blended smoothly (long clips)"),
    ("SPLINE", "Smoothing spline", "A smoothing spline (long clips; slower)"),
)
# Each item carries its stored number: files keep the number, so a mode added later must not renumber
# the others (OPENING came after CONTINUOUS and CURVE, and is listed second for the menu).
JAW_MODES = (
    ("AMPLITUDE", "Follow the mouth", "Crank angle = the widest opening's angle × mouth curve: the video sets "
                                      "how far, the linkage shapes the speed (default)", 0),
    ("OPENING", "Open as the video", "The mouth opens as wide as the mouth curve says, lips and jaw together "
                                     "(the crank turns to match): small openings of speech are not damped", 3),
    ("CONTINUOUS", "Continuous crank", "The paper's continuous mode: the crank turns at ω regardless of the video",
     1),
    ("CURVE", "Curve-driven crank", "The paper's discontinuous mode: the crank turns at ±ω, reversing where the "
                                    "mouth curve turns", 2),
)


def _redrive(self, context):
    """Property update: show the change on the current frame at once."""
    from . import handler

    handler.drive_scene(context.scene)


def _jaw_changed(self, context):
    """Jaw mode, α or ω changed: the curve-driven crank depends on them; recompute it, then redrive."""
    from . import workflow

    obj = self.id_data
    try:
        workflow.refresh_crank(obj, context.scene)
    except Exception as exc:                            # said in the panel, never a traceback
        obj.facedrive.error = f"the jaw could not be updated: {exc}"
        return
    _redrive(self, context)


class FaceDriveSceneSettings(bpy.types.PropertyGroup):
    """Tracking and fitting settings of a scene (``scene.facedrive``)."""

    fit_mode: EnumProperty(name="Fit", items=FIT_MODES, default="AUTO",
                           description="How the raw curve samples are fitted")
    degree: IntProperty(name="Degree", default=15, min=1, max=30,
                        description="Polynomial degree (the paper's 15); lowered automatically for short clips")
    window: IntProperty(name="Window", default=60, min=8, max=1000,
                        description="Frames per window of the windowed fit")
    alpha: FloatProperty(name="α", default=1.0, min=0.0, soft_max=4.0,
                         description="Weight of the right mouth corner P4 in the face curve (l4)")
    beta: FloatProperty(name="β", default=1.0, min=0.0, soft_max=4.0,
                        description="Weight of the left eye corner P9 in the face curve (l4)")
    gamma: FloatProperty(name="γ", default=1.0, min=0.0, soft_max=4.0,
                         description="Weight of the right eye corner P10 in the face curve (l4)")
    brow_weights: FloatVectorProperty(name="Brow weights", size=4, default=(0.25, 0.25, 0.25, 0.25), min=0.0,
                                      description="Weights of P11, P12, P13, P14 in the brow curve (l5)")
    neutral_mode: EnumProperty(
        name="Neutral", default="AUTO",
        items=(("AUTO", "Auto", "Pick the neutral frame from the clip: where the face is most at rest (lips "
                "together, eyes open, still, no expression, facing the camera)"),
               ("FRAME", "Frame", "The neutral frame set by hand (Neutral Frame, from the clip's first tracked "
                "frame); the paper takes the first")),
        description="Which frame the curves and the head's pose are measured from")
    neutral_offset: IntProperty(name="Neutral Frame", default=0, min=0,
                                description="The neutral (expressionless) frame, counted from the clip's first "
                                            "tracked frame (0 = the first)")
    mirrored: BoolProperty(name="Mirrored video", default=False,
                           description="Selfie footage: the subject's left is on the image's left")
    head_model: EnumProperty(
        name="Head Model", default="IMAGE",
        items=(("IMAGE", "Image Plane", "Track the head's motion as a turn, scale and shift of the image (or an "
                "affine map where the face is foreshortened): for clips where the head keeps mostly facing the "
                "camera"),
               ("TURNING", "Turning Head", "Track the head as a rigid face turning in 3D, each point carried by how "
                "near the camera it lies (the nose tip moves farther in a turn than the eye corners): for clips "
                "where the head turns or nods a lot")),
        description="How the tracker follows the head's own motion between frames")
    stabilise: BoolProperty(name="Stabilise", default=False,
                            description="Clip Maximum scale: remove in-plane head rotation and scale (from the "
                                        "eye corners) so that head moves do not read as expression (the "
                                        "Calibrated scale takes the whole head pose out by itself)")
    curve_scale: EnumProperty(
        name="Curve Scale", default="CALIBRATED",
        items=(("CALIBRATED", "Calibrated", "1 is a real face's full expression (jaw open, blink, broad smile, brows "
                "raised, from ICT-FaceKit's scans), measured between the eye corners so that leaning, tilting "
                "or moving the head is no expression; a part of the face that hardly moves stays near 0, and each "
                "curve reads its own expression's way only (eyes opened wide are no blink, a frown no raised "
                "brow, a pucker no smile)"),
               ("CLIP_MAX", "Clip Maximum", "The paper's: each curve divided by its own maximum over the clip, so "
                "that every curve reaches 1")),
        description="How the measured motion becomes curves from 0 to 1")
    dead_zone: FloatVectorProperty(name="Dead Zone", size=5, default=(0.0,) * 5, min=0.0, max=0.9, precision=2,
                                   description="Per curve (mouth, eye L, eye R, face, brow): motion below this "
                                               "share of the range is none, and the rest is stretched back to 1")
    gain: FloatVectorProperty(name="Gain", size=5, default=(1.0,) * 5, min=0.0, soft_max=3.0, precision=2,
                              description="Per curve (mouth, eye L, eye R, face, brow): a factor on the curve "
                                          "before the fit (the fitted curve still stays within 0 … 1)")
    show_per_curve: BoolProperty(name="Per Curve", default=False, options={"SKIP_SAVE"},
                                 description="Show each curve's dead zone and gain")
    noise_floor: FloatProperty(name="Noise Floor", default=0.02, min=0.0, max=0.5, precision=3,
                               description="A curve whose motion over the clip stays below this (in eye-corner "
                                           "distances) is no motion and stays at 0, instead of stretching the "
                                           "tracking noise of a still face to a full expression (0: the "
                                           "paper's normalisation)")
    head_motion: BoolProperty(
        name="Head Motion", default=False,
        description="Also turn and move the face object as the head turns and moves in the video (rotation "
                    "and location F-curves in the fit's NLA strip, relative to where the object stands now). "
                    "The motion toward the camera needs the clip's focal length (Clip Editor ▸ Track ▸ Camera)")
    match_clip_fps: BoolProperty(name="Match Clip Frame Rate", default=True,
                                 description="Track & Drive sets the scene's frame rate to the clip's (Clear "
                                             "sets it back). Off: the face still follows the clip frame by "
                                             "frame, so it plays faster or slower than the video did")
    max_lost: FloatProperty(name="Max Lost", default=0.5, min=0.05, max=1.0, subtype="FACTOR",
                            description="Track & Drive stops, writing nothing, when more than this share of the "
                                        "point-frames was lost (a face out of view, a very dark clip); above "
                                        "a fifth it warns")
    # What Track & Drive changed on the scene, for Clear to set back (the object that changed it).
    range_owner: StringProperty(options={"HIDDEN"})
    saved_range: IntVectorProperty(size=2, options={"HIDDEN"})
    saved_fps: IntProperty(default=0, options={"HIDDEN"})
    saved_fps_base: FloatProperty(default=0.0, options={"HIDDEN"})

    def fit_settings(self) -> FitSettings:
        return FitSettings(mode=self.fit_mode, degree=self.degree, window=self.window)

    def curve_params(self) -> CurveParams:
        return CurveParams(alpha=self.alpha, beta=self.beta, gamma=self.gamma,
                           brow_weights=tuple(self.brow_weights),
                           neutral=None if self.neutral_mode == "AUTO" else self.neutral_offset,
                           stabilise=self.stabilise, noise_floor=self.noise_floor, scale=self.curve_scale,
                           dead_zone=tuple(self.dead_zone), gain=tuple(self.gain))


GAIN_MAX = 10.0
"""The largest per-muscle gain: ten times the rig's contraction already folds a face over itself."""


class FaceDriveMuscleGain(bpy.types.PropertyGroup):
    """One muscle's gain; the name is the muscle's (``zygomatic_major.L`` …)."""

    gain: FloatProperty(name="Gain", default=1.0, min=0.0, max=GAIN_MAX, soft_max=3.0, update=_redrive,
                        description="Scales this muscle's contraction")


def _key_map_changed(self, context):
    from . import keydrive

    keydrive.mapping_changed(self.id_data)


_EXTRA_LABELS = {"smile_l": "Smile L", "smile_r": "Smile R", "stretch_l": "Stretch L", "stretch_r": "Stretch R",
                 "pucker": "Pucker", "jaw_left": "Jaw L", "jaw_right": "Jaw R", "mouth_left": "Lips L",
                 "mouth_right": "Lips R", "brow_inner": "Brow In", "brow_outer_l": "Brow L", "brow_outer_r": "Brow R"}
_CURVE_ITEMS = tuple((c, c.replace("_l", " L").replace("_r", " R").title(), f"The {c} curve (fd_{c})")
                     for c in ("mouth", "eye_l", "eye_r", "face", "brow")) + tuple(
    (c, _EXTRA_LABELS[c], f"The extra channel fd_{c}: the weight of ARKit's {ARKIT_OF[c]}") for c in EXTRA_CHANNELS)
"""The channels a mapping row can name: the five curves, then the extra ones (appended, so that files
saved with the five keep their rows)."""


class FaceDriveKeyMapItem(bpy.types.PropertyGroup):
    """One row of the shape-key mapping: this curve, times the gain, drives that shape key."""

    curve: EnumProperty(name="Curve", items=_CURVE_ITEMS, update=_key_map_changed,
                        description="The FaceDrive curve that drives the key")
    key: StringProperty(name="Shape Key", update=_key_map_changed, description="The shape key it drives")
    gain: FloatProperty(name="Gain", default=1.0, min=0.0, soft_max=2.0, update=_key_map_changed,
                        description="The key's value is the curve times this (summed over the rows of one key)")


class FaceDriveOwnedItem(bpy.types.PropertyGroup):
    """One thing FaceDrive made on the object (see ``facedrive_addon.owned``); ``name`` names it."""

    kind: StringProperty()
    id: PointerProperty(type=bpy.types.ID)


def _is_armature(_self, obj) -> bool:
    return obj.type == "ARMATURE"


class FaceDriveObjectSettings(bpy.types.PropertyGroup):
    """The rig and driving state of a face object (``object.facedrive``)."""

    driving: BoolProperty(name="Drive", default=False, update=_redrive,
                          description="Deform this mesh from its FaceDrive curves on every frame change")
    has_rig: BoolProperty(name="Has rig", default=False, options={"HIDDEN"})
    rig_version: IntProperty(name="Rig Version", default=1, min=1, options={"HIDDEN"},
                             description="The rig definition this object was set up with (an older one keeps "
                                         "deforming as it did; Set Up Rig moves it to the newest)")
    show_muscles: BoolProperty(name="Show Muscles", default=False,
                               description="Draw the rig's muscles over the face in the 3D Viewport")
    jaw_mode: EnumProperty(name="Jaw", items=JAW_MODES, default="AMPLITUDE", update=_jaw_changed,
                           description="How the mouth curve turns the jaw linkage's crank")
    jaw_alpha: FloatProperty(name="Jaw α", default=0.1745329, min=0.01, max=0.6, subtype="ANGLE", update=_jaw_changed,
                             description="Half the widest jaw opening (the linkage's α)")
    omega: FloatProperty(name="ω", default=linkage.DEFAULT_OMEGA, min=0.01, soft_max=20.0, update=_jaw_changed,
                         description="Crank speed for the crank modes, radians per second")
    gains: CollectionProperty(type=FaceDriveMuscleGain)
    clip_name: StringProperty(name="Clip", default="", description="The movie clip the curves came from")
    neutral_frame: IntProperty(name="Neutral Frame Used", default=0,
                               description="The scene frame the last fit measured the curves from (picked or set)")
    status: StringProperty(name="Status", default="", description="What FaceDrive last did to this object")
    error: StringProperty(name="Error", default="", description="Why driving stopped, if it did")
    details: StringProperty(name="Details", default="", description="The last result in full")
    show_details: BoolProperty(name="Details", default=False, options={"SKIP_SAVE"},
                               description="Show the last result in full")
    owned: CollectionProperty(type=FaceDriveOwnedItem, options={"HIDDEN"})
    key_names: StringProperty(options={"HIDDEN"})
    drive_key: StringProperty(name="Drive key", default="", options={"HIDDEN"},
                              description="The shape key FaceDrive writes the deformation into")
    fit_action: PointerProperty(type=bpy.types.Action, options={"HIDDEN"})
    pose_rest: FloatVectorProperty(size=16, options={"HIDDEN"},
                                   description="The object's own transform (matrix_basis, by rows) under the head "
                                               "motion FaceDrive wrote; put back by Clear")
    has_pose: BoolProperty(default=False, options={"HIDDEN"})
    head_rig: PointerProperty(type=bpy.types.Object, name="Head Rig", poll=_is_armature,
                              description="With Head Motion: the armature whose bone turns and moves as the head "
                                          "in the video does (the face object then stays where it is); none: the "
                                          "face object itself moves")
    head_bone: StringProperty(name="Head Bone", default="",
                              description="The bone of the Head Rig that carries the head's motion (its location and "
                                          "rotation F-curves, in the bone's rotation mode)")
    head_action: PointerProperty(type=bpy.types.Action, options={"HIDDEN"},
                                 description="The action FaceDrive wrote the head bone's motion into (on the Head "
                                             "Rig, in its own NLA track 'FaceDrive fit'); removed by Clear")
    head_anim_made: BoolProperty(default=False, options={"HIDDEN"},
                                 description="FaceDrive created the Head Rig's animation data")
    head_written_rig: PointerProperty(type=bpy.types.Object, options={"HIDDEN"},
                                      description="The armature whose bone FaceDrive wrote the head motion on")
    head_written_bone: StringProperty(options={"HIDDEN"}, description="… and that bone")
    head_bone_rest: FloatVectorProperty(size=16, options={"HIDDEN"},
                                        description="That bone's own matrix_basis (by rows) before FaceDrive wrote "
                                                    "its motion; put back by Clear")
    bake_action: PointerProperty(type=bpy.types.Action, options={"HIDDEN"})
    drive_target: EnumProperty(
        name="Drive With", default="AUTO",
        items=(("AUTO", "Auto", "The mesh's ARKit-named shape keys where it has any (jawOpen, eyeBlinkLeft, "
                "eyeBlink_L, …), else FaceDrive's muscles"),
               ("MUSCLES", "Muscles", "FaceDrive's muscle rig, jaw linkage and lids"),
               ("SHAPE_KEYS", "Shape Keys", "The mesh's own shape keys, through the mapping below (drivers that "
                "play and render without the add-on)")),
        description="What the curves drive on this mesh")
    key_map: CollectionProperty(type=FaceDriveKeyMapItem)
    keys_driven: BoolProperty(default=False, options={"HIDDEN"},
                              description="FaceDrive's drivers are on the shape keys (the mapping's edits rewrite them)")
    arkit_action: PointerProperty(type=bpy.types.Action, options={"HIDDEN"},
                                  description="The action an imported ARKit CSV keyed the shape keys with")
    arkit_rest: StringProperty(options={"HIDDEN"},
                               description="The keyed shape keys' values before the import (JSON), put back by Clear")


classes = (FaceDriveSceneSettings, FaceDriveMuscleGain, FaceDriveKeyMapItem, FaceDriveOwnedItem, FaceDriveObjectSettings)


def register():
    bpy.types.Scene.facedrive = PointerProperty(type=FaceDriveSceneSettings)
    bpy.types.Object.facedrive = PointerProperty(type=FaceDriveObjectSettings)
    # Share of the running job done, for the panel's progress bar (−1: none running; never saved).
    bpy.types.WindowManager.facedrive_progress = FloatProperty(default=-1.0, options={"SKIP_SAVE"})
    # … and what it is doing where that is not tracking ("looking for the face"; "" otherwise).
    bpy.types.WindowManager.facedrive_doing = StringProperty(default="", options={"SKIP_SAVE"})


def unregister():
    del bpy.types.WindowManager.facedrive_doing
    del bpy.types.WindowManager.facedrive_progress
    del bpy.types.Object.facedrive
    del bpy.types.Scene.facedrive
