"""Render the sample head from the front (development aid): python scripts/preview_head.py OUT.png [topology]"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import bpy
import numpy as np

from facedrive_addon.core.head import HeadParams, make_eyeballs, make_head
from facedrive_addon import mesh_io

out = sys.argv[1]
topo = sys.argv[2] if len(sys.argv) > 2 else "latlong"
engine = sys.argv[3] if len(sys.argv) > 3 else "CYCLES"
bpy.ops.wm.read_factory_settings(use_empty=True)
hp = HeadParams(topology=topo)
import time
t = time.perf_counter()
head = make_head(hp)
print("head", len(head.vertices), "verts", len(head.faces), "faces", f"{time.perf_counter() - t:.1f}s")
eyes = make_eyeballs(hp)
scene = bpy.context.scene


def vc_material(name):
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    nt = mat.node_tree
    bsdf = nt.nodes["Principled BSDF"]
    attr = nt.nodes.new("ShaderNodeVertexColor")
    attr.layer_name = "Col"
    nt.links.new(attr.outputs["Color"], bsdf.inputs["Base Color"])
    bsdf.inputs["Roughness"].default_value = 0.55
    return mat


for m, name in ((head, "Head"), (eyes, "Eyes")):
    me = mesh_io.new_mesh(name, m.vertices, m.faces, m.colors)
    me.materials.append(vc_material(name + "Mat"))
    for p in me.polygons:
        p.use_smooth = True
    ob = bpy.data.objects.new(name, me)
    scene.collection.objects.link(ob)
for k, v in head.landmarks.items():
    e = bpy.data.objects.new("LM_" + k, None)
    e.location = v
    scene.collection.objects.link(e)
cam = bpy.data.objects.new("Cam", bpy.data.cameras.new("Cam"))
import math, os
yaw = math.radians(float(os.environ.get("YAW", "0")))
dist = float(os.environ.get("DIST", "0.6"))
cz = float(os.environ.get("CZ", "0"))
cam.location = (dist * math.sin(yaw), -dist * math.cos(yaw), cz)
cam.rotation_euler = (np.pi / 2, 0, yaw)
cam.data.lens = 85
scene.collection.objects.link(cam)
scene.camera = cam
for loc, energy in (((0.3, -0.5, 0.3), 9), ((-0.4, -0.4, 0.1), 4), ((0, 0.4, 0.3), 4)):
    l = bpy.data.objects.new("L", bpy.data.lights.new("L", "AREA"))
    l.data.energy = energy
    l.data.size = 0.3
    l.location = loc
    l.rotation_euler = __import__("mathutils").Vector(loc).to_track_quat("Z", "Y").to_euler()
    scene.collection.objects.link(l)
world = bpy.data.worlds.new("W")
world.use_nodes = True
world.node_tree.nodes["Background"].inputs[0].default_value = (0.05, 0.1, 0.35, 1)
scene.world = world
scene.render.engine = engine
if engine == "CYCLES":
    scene.cycles.samples = 16
    scene.cycles.device = "CPU"
else:
    scene.display.shading.color_type = "VERTEX"
scene.render.resolution_x, scene.render.resolution_y = 480, 480
scene.render.filepath = out
t = time.perf_counter()
bpy.ops.render.render(write_still=True)
print("render", f"{time.perf_counter() - t:.1f}s")
if len(sys.argv) > 4:
    bpy.ops.wm.save_as_mainfile(filepath=sys.argv[4])
