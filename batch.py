# SPDX-License-Identifier: GPL-3.0-or-later
"""PC-Dance headless: a dance for a song onto an armature, saved, exported and rendered in one command.

    blender -b -c pc_dance --audio SONG [--blend scene.blend] [options]   (Blender 4.2+, installed)
    blender -b scene.blend -P <extension folder>/batch.py -- --audio SONG [options]
    python -m batch --audio SONG [--blend scene.blend] [options]     (bpy module, from the add-on folder)
    python -m batch --build-db OUT.npz FILE... [--mirror]            (a database from motion files)

``--help`` lists the options: the dance's are the core command line's (``python -m pcdance_addon
generate --help``), declared once in ``pcdance_addon/command_line.py``. This file only finds the
add-on, registers it and hands over to ``operators/batch_mode.py``.
"""

import importlib
import importlib.util
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent


def run(argv) -> int:
    """Batch mode with ``argv`` in the add-on this file belongs to; its exit code."""
    package = load_addon()
    # The one import by name: the package's name is only known once it is loaded (an installed
    # extension is bl_ext.<repository>.pc_dance).
    return importlib.import_module(f"{package.__name__}.operators.batch_mode").run(argv)


def load_addon():
    """The PC-Dance package this file belongs to, registered: the installed extension when Blender
    knows it, else this folder loaded as a package (a source checkout under the bpy module)."""
    # Importing bpy first puts Blender's own modules, addon_utils among them, on the path.
    import bpy  # noqa: F401, I001

    import addon_utils  # noqa: I001

    for module in addon_utils.modules():
        if Path(module.__file__).resolve().parent == HERE:
            addon_utils.enable(module.__name__, default_set=False)
            return sys.modules[module.__name__]
    name = "pc_dance"
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, HERE / "__init__.py", submodule_search_locations=[str(HERE)])
    package = importlib.util.module_from_spec(spec)
    sys.modules[name] = package
    spec.loader.exec_module(package)
    package.register()
    return package


def main() -> None:
    code = run(sys.argv[1:])
    exit_past_bpy_42_teardown(code)
    sys.exit(code)


def exit_past_bpy_42_teardown(code: int) -> None:
    """End the process now with ``code`` under the bpy module of Blender 4.2 and 4.3.

    That module crashes (SIGSEGV) while Python shuts down once any property with a Python callback
    has been registered, even after it is unregistered, so the exit code of finished work would be
    lost. Every output is already written and flushed (atomic writes fsync) when this is called.
    Blender itself (``blender -b -P``), 4.4 and later are left to exit normally.
    """
    import os

    import bpy

    if not bpy.app.binary_path and bpy.app.version < (4, 4, 0):
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)


if __name__ == "__main__":
    main()
