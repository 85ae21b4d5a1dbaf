# SPDX-License-Identifier: GPL-3.0-or-later
import numpy as np
import pytest

from pcdance_addon.errors import InputFileError
from pcdance_addon.formats.asf_amc import load_amc, load_asf


def test_reads_the_ballet_fixture(ballet_amc):
    asf, amc = ballet_amc
    m = load_amc(asf, amc)
    assert m.n_frames == 300
    assert m.unit_to_metres == pytest.approx(0.0254 / 0.45)
    pos, _ = m.world()
    pos = pos * m.unit_to_metres
    # A standing adult: head end about 1.5-1.9 m above the toes.
    height = pos[0, m.index("head_end"), 1] - pos[0, m.index("ltoes"), 1]
    assert 1.4 < height < 1.9
    assert np.isfinite(pos).all()


def test_bone_rotation_convention(tmp_path):
    asf = tmp_path / "s.asf"
    asf.write_text(
        """:version 1.10
:units
  length 1
  angle deg
:root
   order TX TY TZ RX RY RZ
   axis XYZ
   position 0 0 0
   orientation 0 0 0
:bonedata
  begin
     name arm
     direction 1 0 0
     length 2
     axis 0 0 90 XYZ
     dof rx
  end
:hierarchy
  begin
    root arm
  end
"""
    )
    amc = tmp_path / "s.amc"
    amc.write_text(":FULLY-SPECIFIED\n:DEGREES\n1\nroot 0 0 0 0 0 0\narm 90\n")
    m = load_amc(asf, amc)
    pos, _ = m.world()
    # The bone's local x axis is world y (axis rotates 90 about z); rx 90 about world y turns +x to -z.
    assert np.allclose(pos[0, m.index("arm_end")], [0, 0, -2], atol=1e-9)


def test_bad_asf_and_amc(tmp_path, ballet_amc):
    asf, amc = ballet_amc
    with pytest.raises(InputFileError, match="file not found"):
        load_asf(tmp_path / "none.asf")
    (tmp_path / "empty.asf").write_text("")
    with pytest.raises(InputFileError, match="no :bonedata"):
        load_asf(tmp_path / "empty.asf")
    lines = amc.read_text().splitlines()
    frame_line = max(i for i, line in enumerate(lines[: len(lines) // 2]) if line.strip().isdigit())
    cut = tmp_path / "cut.amc"
    cut.write_text("\n".join(lines[: frame_line + 5]) + "\n")  # the last frame stops after 4 bones
    with pytest.raises(InputFileError, match="truncated"):
        load_amc(asf, cut)
    nan = tmp_path / "nan.amc"
    nan.write_text(amc.read_text().replace("lradius 32.4658", "lradius nan", 1))
    with pytest.raises(InputFileError, match="non-finite rotation"):
        load_amc(asf, nan)
    (tmp_path / "empty.amc").write_text(":FULLY-SPECIFIED\n:DEGREES\n")
    with pytest.raises(InputFileError, match="no frames"):
        load_amc(asf, tmp_path / "empty.amc")
