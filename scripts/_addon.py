"""Import the repository as the add-on package ``facedrive``, as Blender imports an extension."""
from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def import_addon(register: bool = True):
    """Put a ``facedrive`` link to the repository on ``sys.path``, import it and register it."""
    home = Path(tempfile.mkdtemp(prefix="facedrive-addon-"))
    os.environ.setdefault("BLENDER_USER_RESOURCES", str(home / "user"))    # never the real user config
    (home / "facedrive").symlink_to(REPO, target_is_directory=True)
    sys.path.insert(0, str(home))
    import facedrive

    if register:
        facedrive.register()
    return facedrive
