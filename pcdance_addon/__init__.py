# SPDX-License-Identifier: GPL-3.0-or-later
"""PC-Dance core: music-driven dance synthesis on numpy. Never imports bpy.

The pipeline (see DESIGN.md): motion files -> canonical motions -> 2-s units in a motion database;
later stages add music analysis, the ONNX encoders, the motion graph search and composition.
"""

from pathlib import Path

__version__ = "0.1.0"

PACKAGE_DIR = Path(__file__).resolve().parent
MODELS_DIR = PACKAGE_DIR.parent / "models"
DEFAULT_DATABASE = MODELS_DIR / "default_motion_db.npz"
