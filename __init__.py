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
    # `blender -c pc_dance --audio SONG ...` runs batch mode (Blender 4.2+ command-line commands).
    # Command ids must be Python identifiers. A failure here (a command of that id already there)
    # costs the command line only, never the add-on.
    if hasattr(bpy.utils, "register_cli_command"):
        try:
            _cli["handle"] = bpy.utils.register_cli_command("pc_dance", cli_command)
        except (RuntimeError, ValueError) as exc:
            print(f"PC-Dance: the command line 'blender -c pc_dance' is not available ({exc})")


def cli_command(argv: list[str]) -> int:
    """``blender -b -c pc_dance ARGS``: batch mode (batch.py) with ARGS, its exit code returned."""
    from . import batch

    return batch.run(list(argv))  # argparse's refusals and --help come back as exit codes too


_cli = {"handle": None}


def unregister():
    from . import operators, ui

    if _cli["handle"] is not None:
        import bpy

        bpy.utils.unregister_cli_command(_cli["handle"])
        _cli["handle"] = None

    ui.unregister()
    operators.unregister()
