"""The one error type of FaceDrive's Blender side: a step that cannot run, in one sentence for the user."""
from __future__ import annotations


class FaceDriveError(ValueError):
    """A step that cannot run (or could not finish); the message says why and what to do."""
