"""What FaceDrive brings of its own that is not a step of the method (no bpy): the sample head the
code builds, and known performances (curves with a known answer) to film it with and check against."""
