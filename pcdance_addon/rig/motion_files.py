# SPDX-License-Identifier: GPL-3.0-or-later
"""One entry point from a motion file to a canonical motion: BVH, ASF/AMC, Dance with Melody."""

from pathlib import Path

from ..errors import InputFileError
from ..formats.asf_amc import load_amc, load_asf
from ..formats.bvh import load_bvh
from .canonicalize import CanonicalClip, canonicalize


def load_clip(path, skeleton=None, mapping=None, source_info=None) -> CanonicalClip:
    """Read a ``.bvh`` file, or an ``.amc`` file with its ``.asf`` ``skeleton``, onto the canonical skeleton.

    ``mapping`` ({canonical joint: source joint}) overrides the name tables; ``source_info`` is
    merged into the motion's provenance (name, license, style).
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".bvh":
        source = load_bvh(path)
    elif suffix == ".amc":
        if skeleton is None:
            candidates = sorted(path.parent.glob("*.asf"))
            if len(candidates) != 1:
                raise InputFileError(path, "an AMC motion needs its ASF skeleton: give it explicitly")
            skeleton = candidates[0]
        source = load_amc(load_asf(skeleton), path)
    else:
        raise InputFileError(path, f"unsupported motion file type '{suffix}' (use .bvh or .amc with .asf)")
    info = {"name": path.stem, "path": str(path)}
    info.update(source_info or {})
    return canonicalize(source, mapping, info)
