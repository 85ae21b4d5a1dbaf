# SPDX-License-Identifier: GPL-3.0-or-later
"""PC-Dance, a Blender extension that choreographs an armature to a song.

register()/unregister() only: the bpy layer (operators, ui) is imported here, the numpy core
(pcdance_addon) only when an operator runs. Imports are relative because Blender imports an
extension as ``bl_ext.<repository>.pc_dance``.
"""


def register():
    from . import operators, ui

    operators.register()
    ui.register()


def unregister():
    from . import operators, ui

    ui.unregister()
    operators.unregister()
