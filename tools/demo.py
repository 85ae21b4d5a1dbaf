# SPDX-License-Identifier: GPL-3.0-or-later
"""`make demo`: the main job on the embedded defaults, headless, as batch mode runs it.

The committed 12-s X-Moto clip (GPL-2+) and the shipped motion database and encoders -> a PC-Dance
dancer (armature with a simple body) animated in out/demo.blend, the dance as out/demo.bvh with its
path (which database unit plays when, and why) in out/demo.txt, and out/demo_preview.png, a contact
sheet of eight frames rendered with Workbench.
"""

import sys
import time

from tools.data.shared_data import REPO

SONG = REPO / "tests" / "fixtures" / "xmoto_madeirastew_trim.ogg"
OUT = REPO / "out"


def main() -> int:
    import batch

    OUT.mkdir(exist_ok=True)
    start = time.perf_counter()
    code = batch.run(
        [
            "--audio", str(SONG),
            "--out", str(OUT / "demo.blend"),
            "--bvh", str(OUT / "demo.bvh"),
            "--preview", str(OUT / "demo_preview.png"),
        ]
    )  # fmt: skip
    if code == 0:
        print(f"\nDemo done in {time.perf_counter() - start:.1f} s:")
        for name in ("demo.blend", "demo.bvh", "demo.txt", "demo_preview.png"):
            print(f"  {OUT / name}")
        print("Open out/demo.blend in Blender 4.2+ and press play (the song is in the sequencer).")
    return code


if __name__ == "__main__":
    sys.exit(main())
