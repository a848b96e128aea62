"""The sample head in Blender (made by the project's own code) and a small studio to film it in."""
from __future__ import annotations

import math

import bpy
import numpy as np

from . import mesh_io, rig_io
from .samples.head import HeadParams, make_eyeballs, sample_head


def _vertex_colour_material(name: str):
    mat = bpy.data.materials.new(name)
    if bpy.app.version < (5, 0, 0):                    # 5.0 materials always use nodes
        mat.use_nodes = True
    nt = mat.node_tree
    bsdf = nt.nodes.get("Principled BSDF")
    attr = nt.nodes.new("ShaderNodeVertexColor")
    attr.layer_name = "Col"
    nt.links.new(attr.outputs["Color"], bsdf.inputs["Base Color"])
    bsdf.inputs["Roughness"].default_value = 0.55
    return mat


def add_sample_head(collection, params: HeadParams = HeadParams(), name: str = "FaceDrive head"):
    """Add the sample head (with its eyeballs as a child object) and store its exact landmarks.

    Returns the head object. Its teeth and mouth cavity are in the vertex group "FaceDrive exclude".
    """
    head = sample_head(params)
    me = mesh_io.new_mesh(name, head.vertices, head.faces, head.colors)
    me.materials.append(_vertex_colour_material(name + " skin"))
    me.polygons.foreach_set("use_smooth", np.ones(len(me.polygons), bool))
    obj = bpy.data.objects.new(name, me)
    collection.objects.link(obj)
    vg = obj.vertex_groups.new(name=rig_io.EXCLUDE_GROUP)
    vg.add([int(i) for i in head.groups["exclude"]], 1.0, "REPLACE")
    rig_io.store_landmarks(obj, head.landmarks, own=False)      # they come with the mesh: Clear keeps them
    eyes = make_eyeballs(params)
    eme = mesh_io.new_mesh(name + " eyes", eyes.vertices, eyes.faces, eyes.colors)
    eme.materials.append(_vertex_colour_material(name + " eyes"))
    eme.polygons.foreach_set("use_smooth", np.ones(len(eme.polygons), bool))
    eobj = bpy.data.objects.new(name + " eyes", eme)
    collection.objects.link(eobj)
    eobj.parent = obj
    return obj


def add_studio(scene, width: int = 480, height: int = 480, distance: float = 0.6):
    """A front camera (85 mm) and three area lights on a blue backdrop; Cycles on the CPU, few samples.

    The lights are small (10 cm): with few samples a large light's soft shadows leave noise, and with
    one seed for every frame that noise stays put on the screen while the face moves under it, which
    holds a tracker's patches back where the motion is small (the eye corners). At 30 cm the face's
    noise was 4.0 grey levels (sd), at 10 cm 2.9, for the same look and render time.
    """
    col = scene.collection
    cam = bpy.data.objects.new("FaceDrive camera", bpy.data.cameras.new("FaceDrive camera"))
    cam.location = (0.0, -distance, -0.005)
    cam.rotation_euler = (math.pi / 2, 0.0, 0.0)
    cam.data.lens = 85.0
    col.objects.link(cam)
    scene.camera = cam
    for i, (loc, energy) in enumerate((((0.3, -0.5, 0.3), 9.0), ((-0.4, -0.4, 0.1), 4.0), ((0.0, 0.4, 0.3), 4.0))):
        light = bpy.data.objects.new(f"FaceDrive light {i + 1}", bpy.data.lights.new(f"FaceDrive light {i + 1}", "AREA"))
        light.data.energy = energy
        light.data.size = 0.1
        light.location = loc
        from mathutils import Vector

        light.rotation_euler = Vector(loc).to_track_quat("Z", "Y").to_euler()
        col.objects.link(light)
    world = bpy.data.worlds.new("FaceDrive backdrop")
    if bpy.app.version < (5, 0, 0):
        world.use_nodes = True
    world.node_tree.nodes["Background"].inputs[0].default_value = (0.05, 0.1, 0.35, 1.0)
    scene.world = world
    scene.render.engine = "CYCLES"
    scene.cycles.samples = 8
    scene.cycles.device = "CPU"
    if hasattr(scene.cycles, "use_denoising"):
        scene.cycles.use_denoising = False
    scene.render.resolution_x, scene.render.resolution_y = width, height
    scene.render.resolution_percentage = 100
    scene.render.use_lock_interface = True
    return cam
