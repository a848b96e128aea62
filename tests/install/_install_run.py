"""Run inside a fresh Blender Python (bpy module or a Blender binary): install the built zip as a user
would, enable it, run Track & Drive on the sample scene, uninstall, re-install. Prints one JSON line.

    python _install_run.py ZIP SAMPLE_BLEND          (BLENDER_USER_RESOURCES set to a temp folder)
"""
import json
import sys

import bpy

argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:]
zip_path, scene_path = argv[0], argv[1]
report = {"blender": bpy.app.version_string, "python": sys.version.split()[0]}
import numpy

report["numpy_before"] = numpy.__version__
bpy.ops.extensions.package_install_files(filepath=zip_path, repo="user_default", enable_on_install=True)
report["enabled"] = "bl_ext.user_default.facedrive" in bpy.context.preferences.addons
bpy.ops.wm.open_mainfile(filepath=scene_path)
head = bpy.data.objects["FaceDrive head"]
bpy.context.view_layer.objects.active = head
report["result"] = sorted(bpy.ops.facedrive.track_and_drive())
bpy.context.scene.frame_set(40)
report["fd_mouth_40"] = float(head["fd_mouth"])
report["driving"] = bool(head.facedrive.driving)
import cv2
import scipy

report["cv2"] = cv2.__version__
report["cv2_path"] = cv2.__file__
report["scipy"] = scipy.__version__
import numpy as np2

report["numpy_after"] = np2.__version__
# A phone's portrait video (stored sideways, flagged to be turned): FaceDrive reads the picture this
# Blender shows (4.4 on turns it, 4.2 and 4.3 do not).
import importlib
import os
import tempfile
from pathlib import Path

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), os.pardir, os.pardir))
from tests.fixtures.footage import flagged_movie  # noqa: E402

movie = Path(tempfile.mkdtemp()) / "portrait.mp4"
flagged_movie(movie, [np2.full((64, 96, 3), 40 + 5 * k, np2.uint8) for k in range(6)])
clip = bpy.data.movieclips.load(str(movie))
clip_io = importlib.import_module("bl_ext.user_default.facedrive.facedrive_addon.clip_io")
info = clip_io.source_of(clip).info
report["portrait_shown"], report["portrait_read"] = list(clip.size), [info.width, info.height]
# The sample's own clip so (a square picture: the size cannot tell, the version does): tracked upright where
# this Blender shows it upright, refused with the reason where it shows it on its side.
cap, sample_frames = cv2.VideoCapture(os.path.join(os.path.dirname(scene_path), "sample_clip.mp4")), []
while len(sample_frames) < 30:
    ok, img = cap.read()
    if not ok:
        break
    sample_frames.append(img)
flagged_movie(movie.with_name("sample_portrait.mp4"), sample_frames)
try:
    report["portrait_track"] = sorted(bpy.ops.facedrive.track_and_drive(clip_path=str(movie.with_name("sample_portrait.mp4"))))
except RuntimeError as exc:
    report["portrait_track"] = str(exc)
repo_index = next(i for i, r in enumerate(bpy.context.preferences.extensions.repos) if r.module == "user_default")
bpy.ops.extensions.package_uninstall(repo_index=repo_index, pkg_id="facedrive")
report["after_uninstall"] = "bl_ext.user_default.facedrive" in bpy.context.preferences.addons
report["op_after_uninstall"] = hasattr(bpy.types, "FACEDRIVE_OT_track_and_drive")
bpy.ops.extensions.package_install_files(filepath=zip_path, repo="user_default", enable_on_install=True)
report["reinstalled"] = hasattr(bpy.types, "FACEDRIVE_OT_track_and_drive")
print("FACEDRIVE_REPORT " + json.dumps(report), flush=True)
if bpy.app.version < (4, 3, 0) and not bpy.app.binary_path:
    # The bpy *module* of 4.2 crashes at interpreter exit whenever any handler is left in
    # bpy.app.handlers (one @persistent no-op on load_post is enough; 5.0 and the real binaries exit
    # cleanly). Everything above has run and been reported; leave without the teardown.
    import os

    os._exit(0)
