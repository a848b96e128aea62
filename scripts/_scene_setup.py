# Development aid shared by preview scripts: expects `head`, `hp`; makes a lit scene with a camera.
import math, os
import bpy, mathutils
from facedrive_addon.core.head import make_eyeballs
from facedrive_addon import mesh_io
scene = bpy.context.scene
def vc_material(name):
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    nt = mat.node_tree
    bsdf = nt.nodes["Principled BSDF"]
    attr = nt.nodes.new("ShaderNodeVertexColor"); attr.layer_name = "Col"
    nt.links.new(attr.outputs["Color"], bsdf.inputs["Base Color"])
    bsdf.inputs["Roughness"].default_value = 0.55
    return mat
for m, name in ((head, "Head"), (make_eyeballs(hp), "Eyes")):
    me = mesh_io.new_mesh(name, m.vertices, m.faces, m.colors)
    me.materials.append(vc_material(name + "Mat"))
    for p in me.polygons: p.use_smooth = True
    ob = bpy.data.objects.new(name, me); scene.collection.objects.link(ob)
cam = bpy.data.objects.new("Cam", bpy.data.cameras.new("Cam"))
yaw = math.radians(float(os.environ.get("YAW", "0"))); dist = float(os.environ.get("DIST", "0.45")); cz = float(os.environ.get("CZ", "-0.01"))
cam.location = (dist * math.sin(yaw), -dist * math.cos(yaw), cz); cam.rotation_euler = (math.pi / 2, 0, yaw); cam.data.lens = 85
scene.collection.objects.link(cam); scene.camera = cam
for loc, energy in (((0.3, -0.5, 0.3), 9), ((-0.4, -0.4, 0.1), 4), ((0, 0.4, 0.3), 4)):
    l = bpy.data.objects.new("L", bpy.data.lights.new("L", "AREA")); l.data.energy = energy; l.data.size = 0.3
    l.location = loc; l.rotation_euler = mathutils.Vector(loc).to_track_quat("Z", "Y").to_euler(); scene.collection.objects.link(l)
world = bpy.data.worlds.new("W"); world.use_nodes = True
world.node_tree.nodes["Background"].inputs[0].default_value = (0.05, 0.1, 0.35, 1); scene.world = world
scene.render.engine = "CYCLES"; scene.cycles.samples = 12; scene.cycles.device = "CPU"
scene.render.resolution_x, scene.render.resolution_y = 320, 320
