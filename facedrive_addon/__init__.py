"""FaceDrive's code: ``core`` (bpy-free numerics) and the thin Blender-facing runtime beside it."""
