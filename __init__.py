# SPDX-License-Identifier: GPL-3.0-or-later
"""PC-Dance, a Blender extension that choreographs an armature to a song.

register()/unregister() only: the bpy layer (operators, ui) is imported here, the numpy core
(pcdance_addon) only when an operator runs. Imports are relative because Blender imports an
extension as ``bl_ext.<repository>.pc_dance``.
"""


def register():
    import contextlib
    import os

    import bpy

    # librosa's numba-compiled code, kept across Blender sessions in the extension's user folder
    # (before the core is imported: numba reads this once); pcdance_addon/music/__init__.py says why.
    if "NUMBA_CACHE_DIR" not in os.environ:
        # ValueError: loaded as a plain package (batch.py from a source checkout); the core's default then.
        with contextlib.suppress(ValueError):
            os.environ["NUMBA_CACHE_DIR"] = bpy.utils.extension_path_user(__package__, path="numba", create=True)

    from . import operators, ui

    operators.register()
    ui.register()


def unregister():
    from . import operators, ui

    ui.unregister()
    operators.unregister()
