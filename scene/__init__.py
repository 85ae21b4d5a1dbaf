# SPDX-License-Identifier: GPL-3.0-or-later
"""The bpy helpers the operators use: they read and write the scene, and hold no operator.

``action_writer`` (the dancer armature, keys into a new action), ``rig_binding`` (an armature's rest
pose and bone map for the core's retarget), ``armature_sampling`` (actions and imported BVH files as
source motions), ``dancer_body`` (the dancer's mesh), ``preview`` (contact sheets and renders) and
``timeline`` (the scene's frame rate).
"""
