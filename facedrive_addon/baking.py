"""Bake a driven face into plain shape keys keyed per frame (see :mod:`.core.bake`)."""
from __future__ import annotations

import numpy as np

from . import fcurves, handler, owned, rig_io
from .core.bake import ARKIT_BAKE, arkit_shapes, bake_error_bound, bake_keys, bake_values
from .core.linkage import FRAME_LOCAL_MODES

BAKE_PREFIX = "FD "
BAKE_ACTION = "FaceDrive bake"


def remove_bake(obj) -> None:
    """Remove the baked keys and their action (only those FaceDrive made: a user's "FD smile" stays)."""
    import bpy

    owned.adopt_legacy(obj)
    act = obj.facedrive.bake_action
    keys = obj.data.shape_keys
    if keys is not None:
        keep = {obj.facedrive.drive_key, keys.reference_key.name} | set(owned.names(obj, owned.ARKIT_KEY))
        for n in [n for n in owned.names(obj, owned.SHAPE_KEY) if n not in keep]:
            kb = keys.key_blocks.get(n)
            if kb is not None:
                obj.shape_key_remove(kb)
            owned.disown(obj, owned.SHAPE_KEY, n)
        keys = obj.data.shape_keys
        if keys is not None and keys.animation_data is not None and act is not None \
                and keys.animation_data.action == act:
            keys.animation_data.action = None
            owned.release_key_anim_data(obj)
    obj.facedrive.bake_action = None
    if act is not None and act.users == 0:
        bpy.data.actions.remove(act)
    owned.remember_key_names(obj)


def sample_curves(obj, scene, frames, drv=None, extras: bool = False):
    """The five curves as the scene plays them (the fit, the NLA, the animator's keys) on each frame
    (F, 5), with ``extras`` the extra channels after them (F, 17), and with a driver whose jaw turns by its
    own crank, θ2 per frame (else None). Driving is off while sampling (the curves are evaluated, not the
    mesh); the current frame is put back."""
    from .core.channels import EXTRA_PROPS

    was = obj.facedrive.driving
    obj.facedrive.driving = False
    curves = np.empty((len(frames), 5 + (len(EXTRA_PROPS) if extras else 0)))
    crank = np.empty(len(frames)) if drv is not None and obj.facedrive.jaw_mode not in FRAME_LOCAL_MODES else None
    current = scene.frame_current
    try:
        for i, f in enumerate(frames):
            scene.frame_set(int(f))
            curves[i, :5] = handler.curve_values(obj)
            if extras:
                curves[i, 5:] = [float(obj.get(p, 0.0)) for p in EXTRA_PROPS]
            if crank is not None:
                crank[i] = handler.crank_for(obj, scene, drv)
    finally:
        scene.frame_set(current)
        obj.facedrive.driving = was
    return curves, crank


def bake(obj, scene, frame_start: int, frame_end: int) -> str:
    """Bake frames ``frame_start … frame_end``; driving is switched off and the FaceDrive key muted."""
    drv = rig_io.driver_for(obj)
    gains = rig_io.gains_of(obj, drv)
    frames = np.arange(frame_start, frame_end + 1)
    current = scene.frame_current
    curves, crank = sample_curves(obj, scene, frames, drv)
    keys = bake_keys(drv, gains)
    values = bake_values(drv, keys, curves, crank, gains)
    remove_bake(obj)
    rig_io.ensure_drive_key(obj)
    rest = rig_io.rest_of(obj)
    made = []
    for k in keys:
        kb = owned.add_shape_key(obj, k.name)       # "FD jaw 01.001" where the user has one of that name
        rig_io.write_key(kb, (rest + k.offsets).astype(np.float32))
        kb.value = 0.0
        made.append(kb.name)
    act = fcurves.key_values_action(obj, f"{BAKE_ACTION}: {obj.name}", frames,
                                    {name: values[:, j] for j, name in enumerate(made)})
    obj.facedrive.bake_action = act
    obj.facedrive.driving = False
    kb = rig_io.drive_key(obj)
    if kb is not None:
        kb.mute = True
    owned.remember_key_names(obj)
    scene.frame_set(current)
    return (f"baked {len(frames)} frames of '{obj.name}' into {len(keys)} shape keys "
            f"(largest difference from the driven face {bake_error_bound(drv):.2e} object units)")


def bake_arkit(obj) -> str:
    """Make the ARKit shape keys the rig's channels can make (:data:`.core.bake.ARKIT_BAKE`) as shape keys
    of the mesh at value 0, FaceDrive's (Clear removes them); any tool that drives ARKit shapes can then
    drive the mesh. Refused where the mesh has ARKit-named keys of those names already."""
    from . import keydrive
    from .errors import FaceDriveError

    have = set(keydrive.arkit_keys(obj, ours_too=True).values()) & set(ARKIT_BAKE)
    if have:
        raise FaceDriveError(f"'{obj.name}' already has ARKit shape keys ({', '.join(sorted(have))}): remove them "
                             "first, or drive those with Drive With: Shape Keys")
    drv = rig_io.driver_for(obj)
    shapes = arkit_shapes(drv, rig_io.gains_of(obj, drv))
    rest = rig_io.rest_of(obj)
    if obj.data.shape_keys is None:
        owned.add_shape_key(obj, "Basis")
    ref = obj.data.shape_keys.reference_key
    made = []
    for name, off in shapes.items():
        kb = owned.add_shape_key(obj, name)
        owned.own(obj, owned.ARKIT_KEY, kb.name)
        rig_io.write_key(kb, (rest + off).astype(np.float32))
        kb.value = 0.0
        kb.relative_key = ref
        made.append(kb.name)
    owned.remember_key_names(obj)
    return (f"baked {len(made)} ARKit shape keys on '{obj.name}' ({', '.join(made)}) from its rig: any tool "
            "that drives ARKit shapes can drive them")
