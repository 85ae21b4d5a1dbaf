# SPDX-License-Identifier: GPL-3.0-or-later
"""The Blender tier: the built extension zip installed into the bpy module, as a user installs it.

Blender reads BLENDER_USER_RESOURCES when bpy is first imported, so it is pointed at a fresh
temporary folder here, before the import: the tests never touch the machine's own Blender setup.
"""

import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
_RESOURCES = Path(tempfile.mkdtemp(prefix="pcdance-blender-"))
os.environ["BLENDER_USER_RESOURCES"] = str(_RESOURCES)

import bpy  # noqa: E402  (must follow the environment set-up above)

from tests.blender.keys import ADDON_MODULE  # noqa: E402


def _zip_path() -> Path:
    given = os.environ.get("PCDANCE_EXT_ZIP")
    if given:
        return Path(given)
    # Run on its own (not from make): build the Linux zip first.
    out = REPO / "build" / "ext-test"
    subprocess.run(
        [sys.executable, "-m", "tools.build.build_extension", "--platforms", "linux-x64", "--out", str(out)],
        cwd=REPO,
        check=True,
    )
    return next(out.glob("pc_dance-*-linux_x64.zip"))


@pytest.fixture(scope="session")
def extension_zip() -> Path:
    path = _zip_path()
    assert path.exists(), f"extension zip {path} was not built"
    return path


@pytest.fixture(scope="session")
def installed(extension_zip):
    """Install the zip once per session into the temporary user repository, enabled."""
    result = bpy.ops.extensions.package_install_files(
        filepath=str(extension_zip), repo="user_default", enable_on_install=True
    )
    assert result == {"FINISHED"}
    yield ADDON_MODULE
    shutil.rmtree(_RESOURCES, ignore_errors=True)


@pytest.fixture
def fresh_scene(installed):
    """An empty scene for each test, with the add-on still enabled."""
    bpy.ops.wm.read_homefile(use_empty=True)
    import addon_utils

    if not addon_utils.check(installed)[1]:
        addon_utils.enable(installed, default_set=True)
    yield bpy.context.scene


def pytest_report_header(config):
    return f"Blender {bpy.app.version_string}, user resources in {_RESOURCES}"


def pytest_unconfigure(config):
    """The bpy module of 4.2 crashes as Python shuts down (any registered property callback does it,
    see batch.exit_past_bpy_42_teardown); end with the tests' own exit status instead."""
    if not bpy.app.binary_path and bpy.app.version < (4, 4, 0):
        import os

        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(int(getattr(config, "_pcdance_exit_status", 0)))


def pytest_sessionfinish(session, exitstatus):
    session.config._pcdance_exit_status = exitstatus
