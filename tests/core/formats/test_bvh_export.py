# SPDX-License-Identifier: GPL-3.0-or-later
import numpy as np

from pcdance_addon.formats.bvh import load_bvh
from pcdance_addon.formats.bvh_export import write_bvh
from pcdance_addon.rig.canonicalize import canonicalize
from pcdance_addon.rig.motion_files import load_clip


def test_written_bvh_reads_back_to_the_same_motion(tmp_path, salsa_bvh):
    motion = load_clip(salsa_bvh).motion
    path = write_bvh(motion, tmp_path / "out.bvh")
    back = load_bvh(path)
    assert back.fps == motion.fps and back.n_frames == motion.n_frames
    assert back.unit_to_metres == 1.0
    clip = canonicalize(back)
    assert clip.rig == "pcdance"
    # Same joint positions on the canonical skeleton (the file carries its offsets).
    assert np.abs(clip.source_positions - motion.positions()).max() < 1e-5
    assert np.abs(clip.local_rot - motion.local_rot).max() < 1e-5
    assert not list(tmp_path.glob("*.partial"))
