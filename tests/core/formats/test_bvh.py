# SPDX-License-Identifier: GPL-3.0-or-later
import numpy as np
import pytest

from pcdance_addon.errors import InputFileError
from pcdance_addon.formats.bvh import load_bvh

TINY = """HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Xrotation Yrotation Zrotation
  JOINT Chest
  {
    OFFSET 0 10 0
    CHANNELS 3 Yrotation Xrotation Zrotation
    End Site
    {
      OFFSET 0 5 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.04
1 2 3 0 0 0 0 0 0
1 2 3 0 90 0 90 90 0
"""


def test_reads_the_salsa_fixture(salsa_bvh):
    m = load_bvh(salsa_bvh)
    assert m.n_frames == 300
    assert m.fps == 120.0
    assert m.unit_to_metres == 1.0  # the salsa set is in metres
    assert m.names[0] == "hip" and "lFoot_end" in m.names
    assert m.local_rot.shape == (300, len(m.names), 3, 3)
    pos, _ = m.world()
    assert np.isfinite(pos).all()


def test_channel_order_is_applied_intrinsically(tmp_path):
    path = tmp_path / "tiny.bvh"
    path.write_text(TINY)
    m = load_bvh(path)
    assert m.fps == 25.0
    assert np.allclose(m.root_pos[1], [1, 2, 3])
    pos, _ = m.world()
    # Frame 1: the chest's "Yrotation Xrotation" 90, 90 is Ry @ Rx (intrinsic), turning its +y end
    # site to +x; the root's 90-degree yaw then turns that to -z. (Extrinsic order would give +z.)
    assert np.allclose(pos[1, m.index("Chest_end")], [1, 12, -2], atol=1e-9)
    # A unit guess: this 15-unit tall skeleton reads as inches.
    assert m.unit_to_metres == pytest.approx(0.0254)


@pytest.mark.parametrize(
    "mutate, message",
    [
        (lambda t: t[: t.index("MOTION")], "no MOTION section"),
        (lambda t: t[: t.index("End Site")], "no MOTION section"),
        (lambda t: t.rsplit("\n", 2)[0] + "\n", "declares 2 frames but only 1 follow"),
        (lambda t: t.replace("1 2 3 0 90 0 90 90 0", "1 2 3 0 90 0 90 90"), "frame 1 has 8 values"),
        (lambda t: t.replace("1 2 3 0 90 0 90 90 0", "1 2 3 0 nan 0 90 90 0"), "non-finite rotation"),
        (lambda t: t.replace("1 2 3 0 90 0 90 90 0", "1 2 inf 0 90 0 90 90 0"), "non-finite root position"),
        (lambda t: t.replace("0 90 0 90 90 0", "0 90 0 x 90 0"), "not a number"),
        (lambda t: t.replace("OFFSET 0 10 0", "OFFSET 0 ten 0"), "should be a number"),
        (lambda t: t.replace("Yrotation Xrotation", "Yrotation Wrotation"), "unknown channel 'Wrotation'"),
        (lambda t: t.replace("HIERARCHY", "HELLO"), "not a BVH file"),
        (lambda t: t.replace("JOINT Chest", "JOINT Hips"), "used twice"),
    ],
)
def test_bad_bvh_names_the_file_and_the_problem(tmp_path, mutate, message):
    path = tmp_path / "bad.bvh"
    path.write_text(mutate(TINY))
    with pytest.raises(InputFileError) as info:
        load_bvh(path)
    assert message in str(info.value)
    assert str(path) in str(info.value)


def test_missing_empty_and_binary_files(tmp_path):
    with pytest.raises(InputFileError, match="file not found"):
        load_bvh(tmp_path / "nope.bvh")
    (tmp_path / "empty.bvh").write_text("")
    with pytest.raises(InputFileError, match="not a BVH file"):
        load_bvh(tmp_path / "empty.bvh")
    (tmp_path / "bin.bvh").write_bytes(b"\x89PNG\r\n\x1a\n\xff\xfe\x00")
    with pytest.raises(InputFileError, match="not a BVH file"):
        load_bvh(tmp_path / "bin.bvh")


def test_truncated_real_file(tmp_path, salsa_bvh):
    text = salsa_bvh.read_text()
    path = tmp_path / "cut.bvh"
    path.write_text(text[: len(text) // 2])
    with pytest.raises(InputFileError, match="truncated"):
        load_bvh(path)
