"""Set up a real Blender for a screenshot of the N-panel (maintainers; run under a display):

    blender --python scripts/panel_screenshot.py -- ZIP SCENE.blend [--no-track] [--head-rig] [--calibrated] [--face NAME]
        [--extra-channels] &
    # wait for FACEDRIVE_READY on stdout, then: import -window root docs/panel.png
    # (Blender 4.3 under Xvfb may keep the sidebar on its Item tab: click the FaceDrive tab first,
    #  e.g. xdotool mousemove 1308 259 click 1 on a 1600 × 1000 screen.)

Installs the extension zip into the (temporary) user folder, opens the scene, runs Track & Drive and
shows the FaceDrive tab of the 3D Viewport's sidebar. With --head-rig, Head Motion goes onto the bone of
an armature added under the head (the panel's Head Rig and Head Bone). With --calibrated, the curves are on
the calibrated scale (the panel then shows the clip's lens). With --extra-channels, the shape-key mapping is
set to the extra channels (Use Extra Channels) after Track & Drive. (Blender's own screen.screenshot reads back
black under a software-GL virtual display, hence the outside grab.)
"""
import sys

import bpy

args = sys.argv[sys.argv.index("--") + 1:]
zip_path, scene_path = args[:2]
TRACK = "--no-track" not in args          # with --no-track the button is left for a click
HEAD_RIG = "--head-rig" in args
CALIBRATED = "--calibrated" in args
FACE = args[args.index("--face") + 1] if "--face" in args else "FaceDrive head"   # the face object's name
EXTRA = "--extra-channels" in args        # the mapping set to the extra channels after Track & Drive


def shoot():
    win = bpy.context.window_manager.windows[0]
    screen = win.screen
    area = max((a for a in screen.areas if a.type == "VIEW_3D"), key=lambda a: a.width * a.height)
    space = area.spaces.active
    space.show_region_ui = True
    ui = next(r for r in area.regions if r.type == "UI")
    try:
        ui.active_panel_category = "FaceDrive"
    except (AttributeError, TypeError):
        pass
    space.shading.type = "SOLID"
    space.shading.color_type = "VERTEX"
    region = next(r for r in area.regions if r.type == "WINDOW")
    with bpy.context.temp_override(window=win, area=area, region=region):
        bpy.ops.view3d.view_axis(type="FRONT")
        bpy.ops.view3d.view_selected()
    print("FACEDRIVE_READY", flush=True)           # the caller grabs the screen (import -window root)
    return None


def start():
    bpy.ops.extensions.package_install_files(filepath=zip_path, repo="user_default", enable_on_install=True)
    bpy.ops.wm.open_mainfile(filepath=scene_path)
    head = bpy.data.objects[FACE]
    for o in bpy.context.view_layer.objects:
        o.select_set(o == head)
    bpy.context.view_layer.objects.active = head
    win = bpy.context.window_manager.windows[0]
    if HEAD_RIG:
        rig = bpy.data.objects.new("Rig", bpy.data.armatures.new("Rig"))
        bpy.context.scene.collection.objects.link(rig)
        bpy.context.view_layer.objects.active = rig
        with bpy.context.temp_override(window=win):
            bpy.ops.object.mode_set(mode="EDIT")
            b = rig.data.edit_bones.new("Head")
            b.head, b.tail = (0.0, 0.05, -0.12), (0.0, 0.05, 0.1)
            bpy.ops.object.mode_set(mode="OBJECT")
        bpy.context.view_layer.objects.active = head
        bpy.context.scene.facedrive.head_motion = True
        head.facedrive.head_rig, head.facedrive.head_bone = rig, "Head"
    if CALIBRATED:
        bpy.context.scene.facedrive.curve_scale = "CALIBRATED"
    if TRACK:
        with bpy.context.temp_override(window=win, view_layer=bpy.context.scene.view_layers[0]):
            print("FACEDRIVE_TRACK", bpy.ops.facedrive.track_and_drive())
            if EXTRA:
                print("FACEDRIVE_EXTRA", bpy.ops.facedrive.key_map_extra())
        head.facedrive.show_muscles = True
        head.facedrive.show_details = True
        bpy.context.scene.frame_set(min(130, bpy.context.scene.frame_end))
    bpy.app.timers.register(shoot, first_interval=2.0)
    return None


def guarded(fn):
    def run():
        try:
            return fn()
        except Exception:
            import traceback

            traceback.print_exc()
            bpy.ops.wm.quit_blender()
    return run


shoot = guarded(shoot)
bpy.app.timers.register(guarded(start), first_interval=1.0)
