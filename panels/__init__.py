"""The N-panel "Track & Drive"."""
from .track_drive import CLIP_PT_facedrive, VIEW3D_PT_facedrive, VIEW3D_PT_facedrive_muscles

classes = (VIEW3D_PT_facedrive, VIEW3D_PT_facedrive_muscles, CLIP_PT_facedrive)
