# SPDX-License-Identifier: GPL-3.0-or-later
"""PC-Dance core: music-driven dance synthesis on numpy. Never imports bpy.

The pipeline (see docs/architecture.md): motion files -> canonical motions -> 2-s units in a motion database;
later stages add music analysis, the ONNX encoders, the motion graph search and composition.
"""

import os
from pathlib import Path

from .files import user_cache_dir

__version__ = "0.1.0"

PACKAGE_DIR = Path(__file__).resolve().parent
MODELS_DIR = PACKAGE_DIR.parent / "models"
DEFAULT_DATABASE = MODELS_DIR / "default_motion_db.npz"

# librosa and the search kernel compile with numba on first use (seconds to tens of seconds). numba
# keeps the compiled code only where NUMBA_CACHE_DIR points, read when numba is first imported;
# without it the cache goes beside the packages' files, which may not be writable. The add-on sets
# this to its own extension user folder first (register()); a value the user set wins over both.
os.environ.setdefault("NUMBA_CACHE_DIR", str(user_cache_dir("numba")))
