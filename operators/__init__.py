"""One module per user action."""
from .bake import FACEDRIVE_OT_bake, FACEDRIVE_OT_bake_arkit
from .clear import FACEDRIVE_OT_clear
from .drive import FACEDRIVE_OT_drive, FACEDRIVE_OT_track_and_drive
from .export import FACEDRIVE_OT_export_live_link, FACEDRIVE_OT_import_live_link
from .keymap import FACEDRIVE_OT_key_map_add, FACEDRIVE_OT_key_map_extra, FACEDRIVE_OT_key_map_remove
from .fit import FACEDRIVE_OT_fit_curves, FACEDRIVE_OT_goto_neutral, FACEDRIVE_OT_set_neutral
from .rig import FACEDRIVE_OT_add_landmarks, FACEDRIVE_OT_add_sample_head, FACEDRIVE_OT_setup_rig
from .track import FACEDRIVE_OT_track_clip

classes = (FACEDRIVE_OT_track_clip, FACEDRIVE_OT_fit_curves, FACEDRIVE_OT_track_and_drive, FACEDRIVE_OT_drive,
           FACEDRIVE_OT_add_sample_head, FACEDRIVE_OT_add_landmarks, FACEDRIVE_OT_setup_rig, FACEDRIVE_OT_bake,
           FACEDRIVE_OT_clear, FACEDRIVE_OT_goto_neutral, FACEDRIVE_OT_set_neutral, FACEDRIVE_OT_export_live_link,
           FACEDRIVE_OT_import_live_link, FACEDRIVE_OT_key_map_add, FACEDRIVE_OT_key_map_extra, FACEDRIVE_OT_key_map_remove,
           FACEDRIVE_OT_bake_arkit)
