"""A character's own ARKit shape keys driven by the five curves, instead of muscles (issue 19, item 1).

On a mesh whose shape keys carry ARKit names (:func:`.core.arkit.canonical`: ``jawOpen``, ``JawOpen``,
``jaw_open``, ``eyeBlink_L`` …), the object's *Drive With* setting (``facedrive.drive_target``: Auto,
the default, takes the shape keys where any is found) makes Track & Drive and Drive write, on each mapped
key's value, a plain driver that reads the channels' custom properties: ``gain × fd_mouth`` (a sum where
several channels map to one key; the five curves and the extra channels of :mod:`.core.channels`). A driver of this form is one of Blender's simple expressions, evaluated
without Python, so the file plays and renders without the add-on; the animator's keys on ``fd_mouth`` …
(the NLA story of :mod:`.fcurves`) move the shape keys as they move the muscles.

The mapping is the object's ``facedrive.key_map`` (curve, key, gain), shown and edited in the panel; a new
one is :data:`.core.arkit.DEFAULT_MAPPING` on the mesh's keys (mouth → jawOpen, the eyes → eyeBlinkLeft /
Right, face → mouthSmileLeft + Right, brow → browInnerUp + browOuterUpLeft + Right; both halves of a shape
the mesh splits, as ICT-FaceKit's browInnerUp_L/_R). The panel's *Use Extra Channels* sets the mapping
to :data:`.core.arkit.EXTRA_MAPPING` instead: each side's smile, the pucker, the stretches, the jaw's and
lips' sideways motion and the brows' parts on their own keys. The drivers are recorded as FaceDrive's (:mod:`.owned`),
so Clear removes them and only them; a key that already has a driver of the user's is refused by name.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from . import fcurves, owned
from .core import arkit
from .core.arkit import CHANNELS
from .core.curves import CURVES
from .errors import FaceDriveError


@dataclass(frozen=True)
class KeyPlan:
    """The drivers a step will write: {shape key name: ((curve, gain), …)}, and whether the mapping is new."""

    drivers: dict
    new_map: tuple          # rows to store as the object's mapping where it has none (else ())


def _path(key: str) -> str:
    return f'key_blocks["{key}"].value'


def arkit_keys(obj, ours_too: bool = False) -> dict:
    """{shape key name: ARKit name} of the keys whose names spell ARKit shapes (the Basis and FaceDrive's
    drive key left out, and, unless ``ours_too``, the ARKit keys FaceDrive baked from the muscles: those
    the muscles already make)."""
    keys = obj.data.shape_keys if obj is not None and obj.type == "MESH" else None
    if keys is None:
        return {}
    mine = ({obj.facedrive.drive_key} if ours_too else set(owned.names(obj, owned.SHAPE_KEY))
            | {obj.facedrive.drive_key})
    out = {}
    for kb in keys.key_blocks:
        if kb == keys.reference_key or kb.name in mine:
            continue
        name = arkit.canonical(kb.name)
        if name is not None:
            out[kb.name] = name
    return out


def default_map(obj, mapping=None) -> list[tuple[str, str, float]]:
    """A mapping (default :data:`.core.arkit.DEFAULT_MAPPING`; :data:`.core.arkit.EXTRA_MAPPING` for the
    extra channels) on this mesh's keys: (channel, key, gain) rows, [] where no key matches."""
    found = arkit_keys(obj)
    rows = []
    for curve in CHANNELS:
        for shape, gain in (arkit.DEFAULT_MAPPING if mapping is None else mapping).get(curve, ()):
            rows += [(curve, key, float(gain)) for key, name in found.items() if name == shape]
    return rows


def set_map(obj, rows) -> None:
    """Replace the object's mapping by ``rows`` ((channel, key, gain), …)."""
    s = obj.facedrive
    s.key_map.clear()
    for curve, key, gain in rows:
        row = s.key_map.add()
        row.curve, row.key, row.gain = curve, key, gain


def uses_keys(obj) -> bool:
    """Whether the object is driven through its shape keys (its setting, or Auto and ARKit keys found)."""
    target = obj.facedrive.drive_target
    return target == "SHAPE_KEYS" or (target == "AUTO" and bool(default_map(obj)))


def _rows(obj) -> list[tuple[str, str, float]]:
    return [(r.curve, r.key, float(r.gain)) for r in obj.facedrive.key_map]


def plan(obj) -> KeyPlan:
    """Check the mapping (the object's, or the default on its keys) and the keys it names; nothing written.

    Raises
    ------
    FaceDriveError
        No mapping row, a key that is not there, a gain that is not a finite number ≥ 0, or a key that
        already has a driver of the user's.
    """
    rows = _rows(obj)
    new = ()
    if not rows:
        rows = default_map(obj)
        new = tuple(rows)
    if not rows:
        raise FaceDriveError(f"'{obj.name}' is set to drive its shape keys, but none is named after ARKit's shapes "
                             "(jawOpen, eyeBlinkLeft, eyeBlink_L, …) and its mapping is empty: add rows to the "
                             "mapping, or set Drive With to Muscles")
    keys = obj.data.shape_keys
    drivers: dict = {}
    for curve, key, gain in rows:
        if curve not in CHANNELS:
            raise FaceDriveError(f"the shape key mapping of '{obj.name}' names a channel FaceDrive does not have: "
                                 f"{curve!r}")
        if not key:
            raise FaceDriveError(f"a row of the shape key mapping of '{obj.name}' ({curve}) names no shape key")
        if keys is None or keys.key_blocks.get(key) is None:
            raise FaceDriveError(f"the shape key mapping of '{obj.name}' names the shape key '{key}', which the "
                                 "mesh does not have")
        if not (math.isfinite(gain) and gain >= 0):
            raise FaceDriveError(f"the gain of {curve} → '{key}' must be a finite number ≥ 0, got {gain}")
        drivers.setdefault(key, []).append((curve, gain))
    ad = keys.animation_data
    if ad is not None:
        ours = set(owned.names(obj, owned.KEY_DRIVER))
        theirs = [key for key in drivers if key not in ours and ad.drivers.find(_path(key)) is not None]
        if theirs:
            raise FaceDriveError(f"the shape key '{theirs[0]}' of '{obj.name}' is already driven by a driver of "
                                 "yours: remove it from the mapping, or remove that driver first")
    return KeyPlan({k: tuple(v) for k, v in drivers.items()}, new)


def remove_drivers(obj) -> None:
    """Remove the drivers FaceDrive wrote on the shape keys (and the keys' animation data, where FaceDrive
    made it and nothing else is left in it)."""
    keys = obj.data.shape_keys if obj.type == "MESH" else None
    names = owned.names(obj, owned.KEY_DRIVER)
    if keys is not None and keys.animation_data is not None:
        ad = keys.animation_data
        for key in names:
            fc = ad.drivers.find(_path(key))
            if fc is not None:
                ad.drivers.remove(fc)
        owned.release_key_anim_data(obj)
    owned.disown(obj, owned.KEY_DRIVER)


def write_drivers(obj, drivers: dict) -> None:
    """Replace FaceDrive's shape-key drivers with ``drivers`` ({key: ((channel, gain), …)}); the channels'
    properties are made where they are not yet (0 until a fit)."""
    remove_drivers(obj)
    fcurves.ensure_curve_props(obj)
    keys = obj.data.shape_keys
    if keys.animation_data is None:
        owned.own(obj, owned.KEY_ANIM_DATA)
    keys.animation_data_create()
    for key, terms in drivers.items():
        fc = keys.driver_add(_path(key))
        d = fc.driver
        d.type = "SCRIPTED"
        for v in list(d.variables):
            d.variables.remove(v)
        parts = []
        for i, (curve, gain) in enumerate(terms):
            var = d.variables.new()
            var.name = f"c{i}"
            var.type = "SINGLE_PROP"
            var.targets[0].id_type = "OBJECT"
            var.targets[0].id = obj
            var.targets[0].data_path = f'["fd_{curve}"]'
            parts.append(f"{gain:.6g} * c{i}")
        d.expression = " + ".join(parts)
        for m in list(fc.modifiers):                  # driver_add gives a generator modifier: the value is the driver's
            fc.modifiers.remove(m)
        owned.own(obj, owned.KEY_DRIVER, key)


def apply(obj, plan_: KeyPlan) -> str:
    """Write the plan: the mapping (where the object had none) and the drivers; returns the report."""
    from . import rig_io

    s = obj.facedrive
    s.driving = False                                 # the muscles' handler has nothing to do here
    kb = rig_io.drive_key(obj)
    if kb is not None:                                # the muscles' deformation, from an earlier drive
        name = kb.name
        obj.shape_key_remove(kb)
        owned.disown(obj, owned.SHAPE_KEY, name)
        s.drive_key = ""
        owned.remember_key_names(obj)
    if plan_.new_map:
        set_map(obj, plan_.new_map)
    write_drivers(obj, plan_.drivers)
    s.keys_driven = True
    msg = (f"driving {len(plan_.drivers)} shape keys of '{obj.name}' ("
           + ", ".join(sorted(plan_.drivers)[:8]) + (", …" if len(plan_.drivers) > 8 else "") + ")")
    unfitted = sorted({c for terms in plan_.drivers.values() for c, _ in terms if c not in CURVES})
    if unfitted and fcurves.fit_action(obj) is not None and not fcurves.has_extras(obj):
        msg += (f"; the fit has no extra channels ({', '.join(unfitted)}: made before them), so their keys stay at "
                "0: Fit Curves again")
    return msg


def mapping_changed(obj) -> None:
    """The panel changed the mapping: write the drivers again where they are written (errors go to the
    object's error line, not a traceback)."""
    if not obj.facedrive.keys_driven:
        return
    try:
        p = plan(obj)
        write_drivers(obj, p.drivers)
        obj.facedrive.error = ""
    except FaceDriveError as exc:
        obj.facedrive.error = str(exc)
