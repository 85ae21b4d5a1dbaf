# SPDX-License-Identifier: GPL-3.0-or-later
"""BVH files as other exporters write them, each a small hand-written file: position channels on every
joint, any channel order per joint, a dummy root above the hips, zero-length offsets, rounded frame times."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from pcdance_addon.formats.bvh import frame_rate, load_bvh

SIX = "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"

# A dummy root, then hips and a spine that translate (six channels on every joint, as one public
# dance dataset's exporter writes them), in metres.
TRANSLATING = f"""HIERARCHY
ROOT joint_Root
{{
  OFFSET 0 0 0
  {SIX}
  JOINT Hips
  {{
    OFFSET 0 0.9 0
    {SIX}
    JOINT Spine
    {{
      OFFSET 0 0.1 0
      {SIX}
      End Site
      {{
        OFFSET 0 0.2 0
      }}
    }}
  }}
}}
MOTION
Frames: 2
Frame Time: 0.0333
0 0 0 0 0 0   0 0.9 0 0 0 0      0 0.1 0 0 0 0
1 0 2 0 0 0   0.1 0.95 0.05 90 0 0   0 0.12 0.03 0 30 0
"""


def test_position_channels_on_any_joint_are_its_offset_frame_by_frame(tmp_path):
    path = tmp_path / "translating.bvh"
    path.write_text(TRANSLATING)
    motion = load_bvh(path)
    assert motion.names == ["joint_Root", "Hips", "Spine", "Spine_end"] and motion.fps == 30.0
    world, _ = motion.world()
    # Frame 0: the rest. Frame 1 by hand: the root moves to (1, 0, 2); the hips sit 0.1, 0.95, 0.05
    # from it and turn 90 degrees about z; the spine sits (0, 0.12, 0.03) from the hips in their
    # turned frame and turns 30 degrees about x; the end site is 0.2 up in the spine's frame.
    hips_rot = Rotation.from_euler("Z", 90, degrees=True).as_matrix()
    spine_rot = hips_rot @ Rotation.from_euler("X", 30, degrees=True).as_matrix()
    root = np.array([1.0, 0.0, 2.0])
    hips = root + np.array([0.1, 0.95, 0.05])
    spine = hips + hips_rot @ np.array([0.0, 0.12, 0.03])
    end = spine + spine_rot @ np.array([0.0, 0.2, 0.0])
    assert np.abs(world[0] - [[0, 0, 0], [0, 0.9, 0], [0, 1.0, 0], [0, 1.2, 0]]).max() < 1e-4
    assert np.abs(world[1] - np.stack([root, hips, spine, end])).max() < 1e-4
    assert np.allclose(motion.offsets[1], [0, 0.9, 0])  # the rest skeleton stays the OFFSET lines'


def test_a_position_channel_left_out_keeps_that_axis_of_the_offset(tmp_path):
    four = "CHANNELS 4 Yposition Zrotation Xrotation Yrotation"
    text = TRANSLATING.replace(f"OFFSET 0 0.1 0\n      {SIX}", f"OFFSET 0 0.1 0.5\n      {four}")
    text = text.replace("0 0.1 0 0 0 0\n", "0.1 0 0 0\n").replace("0 0.12 0.03 0 30 0\n", "0.12 0 30 0\n")
    path = tmp_path / "partial.bvh"
    path.write_text(text)
    world, _ = load_bvh(path).world()
    hips_rot = Rotation.from_euler("Z", 90, degrees=True).as_matrix()
    hips = np.array([1.1, 0.95, 2.05])
    assert np.abs(world[1, 2] - (hips + hips_rot @ np.array([0.0, 0.12, 0.5]))).max() < 1e-6


def test_each_joint_reads_its_own_channel_order(tmp_path):
    text = """HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Xrotation Yrotation Zrotation
  JOINT Chest
  {
    OFFSET 0 1 0
    CHANNELS 3 Yrotation Zrotation Xrotation
    End Site
    {
      OFFSET 0 1 0
    }
  }
}
MOTION
Frames: 1
Frame Time: 0.04
0 0 0 10 20 30 40 50 60
"""
    path = tmp_path / "orders.bvh"
    path.write_text(text)
    motion = load_bvh(path)
    assert motion.fps == 25.0
    hips = Rotation.from_euler("XYZ", [10, 20, 30], degrees=True).as_matrix()
    chest = Rotation.from_euler("YZX", [40, 50, 60], degrees=True).as_matrix()
    assert np.allclose(motion.local_rot[0, 0], hips) and np.allclose(motion.local_rot[0, 1], chest)


def test_zero_length_offsets_are_read(tmp_path):
    text = TRANSLATING.replace("OFFSET 0 0.1 0\n", "OFFSET 0 0 0\n").replace("0 0.1 0 0 0 0\n", "0 0 0 0 0 0\n")
    path = tmp_path / "zero.bvh"
    path.write_text(text)
    motion = load_bvh(path)
    world, _ = motion.world()
    assert np.allclose(motion.offsets[2], 0.0) and np.allclose(world[0, 2], world[0, 1])


@pytest.mark.parametrize(
    "written, fps",
    [("0.0333", 30.0), ("0.033", 30.0), ("0.0333333", 30.0), ("0.0167", 60.0), ("0.008333", 120.0),
     ("0.0416667", 24.0), ("0.04", 25.0), ("0.034567", 1 / 0.034567)],
)  # fmt: skip
def test_a_rounded_frame_time_means_the_whole_rate_it_was_rounded_from(written, fps):
    decimals = len(written.split(".")[1])
    assert frame_rate(float(written), decimals) == pytest.approx(fps)


def _dataset_bvh(path):
    """The public dance dataset's layout: a dummy root, six channels on every joint, its own names."""
    chain = {
        "Hips": ("joint_Root", (0, 0.95, 0)), "Spine": ("Hips", (0, 0.12, 0)), "Chest": ("Spine", (0, 0.15, 0)),
        "Neck": ("Chest", (0, 0.2, 0)), "Head": ("Neck", (0, 0.1, 0)),
    }  # fmt: skip
    for s, x in (("L", 1), ("R", -1)):
        chain.update({
            f"Shoulder_{s}": ("Chest", (0.05 * x, 0.15, 0)), f"UpperArm_{s}": (f"Shoulder_{s}", (0.12 * x, 0, 0)),
            f"LowerArm_{s}": (f"UpperArm_{s}", (0.28 * x, 0, 0)), f"Hand_{s}": (f"LowerArm_{s}", (0.25 * x, 0, 0)),
            f"UpperLeg_{s}": ("Hips", (0.09 * x, -0.05, 0)), f"LowerLeg_{s}": (f"UpperLeg_{s}", (0, -0.42, 0)),
            f"Foot_{s}": (f"LowerLeg_{s}", (0, -0.42, 0)), f"Toes_{s}": (f"Foot_{s}", (0, -0.05, 0.12)),
        })  # fmt: skip
    children = {}
    for name, (parent, _) in chain.items():
        children.setdefault(parent, []).append(name)

    def block(name, offset, depth):
        pad = "  " * depth
        head = "ROOT" if depth == 0 else "JOINT"
        text = f"{pad}{head} {name}\n{pad}{{\n{pad}  OFFSET {offset[0]} {offset[1]} {offset[2]}\n{pad}  {SIX}\n"
        kids = children.get(name, [])
        for kid in kids:
            text += block(kid, chain[kid][1], depth + 1)
        if not kids:
            text += f"{pad}  End Site\n{pad}  {{\n{pad}    OFFSET 0 0.05 0\n{pad}  }}\n"
        return text + f"{pad}}}\n"

    order = ["joint_Root"]
    for name in order:
        order += children.get(name, [])
    offsets = {"joint_Root": (0, 0, 0), **{n: o for n, (_, o) in chain.items()}}
    frames = []
    for t in range(70):
        row = []
        for name in order:
            x, y, z = offsets[name]
            swing = 20 * np.sin(t / 5) if name.startswith(("UpperLeg", "UpperArm")) else 0.0
            row += [x, y, z, 0, swing, 0]
        frames.append(" ".join(f"{v:.5f}" for v in row))
    path.write_text(
        f"HIERARCHY\n{block('joint_Root', (0, 0, 0), 0)}MOTION\nFrames: 70\nFrame Time: 0.0333\n"
        + "\n".join(frames)
        + "\n"
    )
    return path


def test_the_public_dance_datasets_bvh_is_read_and_mapped_by_its_shape(tmp_path):
    from pcdance_addon.rig.canonicalize import canonicalize
    from pcdance_addon.rig.joint_matcher import MATCHED

    clip = canonicalize(load_bvh(_dataset_bvh(tmp_path / "dataset.bvh")))
    assert clip.rig == MATCHED and clip.mapping["pelvis"] == "Hips" and clip.mapping["l_knee"] == "LowerLeg_L"
    assert clip.motion.fps == 30.0 and clip.motion.n_frames == 70
