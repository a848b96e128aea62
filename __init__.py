# SPDX-License-Identifier: GPL-3.0-or-later
"""FaceDrive: drive a face mesh from one video (Zhang Kang et al., 2011).

Blender installs this folder as the package ``bl_ext.<repository>.facedrive``. This file only
registers and unregisters; bpy is imported inside the functions, so that the numerical core
(``facedrive_addon.core``) stays importable without Blender.
"""


def register():
    from .facedrive_addon import registration

    registration.register()


def unregister():
    from .facedrive_addon import registration

    registration.unregister()
