"""FaceDrive's numerical core: plain arrays in, plain arrays out; never imports bpy.

The data's way through it, one module per step:

    points     the fifteen feature points (ids, names, pairing)
    tracking   video → points (F, 15, 2) with per-point confidence            (OpenCV)
    curves     points → five normalised raw samples → fitted curves (F, 5)   (fitting: the fits)
    rigdef     landmarks + mesh → a Rig (muscles, jaw, lids as data)          (landmarks, rig)
    muscles    Waters linear / sphincter / sheet muscles → unit fields
    linkage    the jaw's crank-rocker: crank angle → jaw angle
    drive      five curve values + gains → vertex offsets (N, 3)

Import the modules you need (``from facedrive_addon.core import curves``); this package itself
imports nothing heavy.
"""
