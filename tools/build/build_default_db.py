# SPDX-License-Identifier: GPL-3.0-or-later
"""Build the default motion database that ships in ``models/`` from CMU motion capture only.

    python -m tools.build.build_default_db [--out models/default_motion_db.npz] [--card models/default_motion_db.md]

Sources: the CMU salsa BVH clips and the CMU ASF/AMC dance trials of ``../shared/data`` (CMU's
terms allow including them in a product). Dance with Melody never enters it: its license does
not allow shipping.
"""

import argparse
import csv
import hashlib
import sys
import time
from pathlib import Path

from pcdance_addon.formats.database import build_database, save_database
from pcdance_addon.rig.motion_files import load_clip
from tools.data.shared_data import REPO, data_set

CMU_LICENSE = (
    "CMU Graphics Lab Motion Capture Database (mocap.cs.cmu.edu): free for research and commercial use, "
    "may be included in products; the data itself may not be resold"
)
SUBJECT_STYLE = {
    "05": "ballet/modern",
    "18": "chicken dance",
    "55": "animal-imitation dance",
    "90": "russian dance",
    "143": "macarena",
}
# Frame rates that differ from the 120 fps CMU's index states, with the evidence.
FPS_OVERRIDES = {
    # At 120 fps the eight Macarena arm moves come every 0.38 s (158 bpm), far faster than the
    # song's 103 bpm; at 60 fps every 0.76 s (79 bpm), the nearer of the two. See the model card.
    "143_35": 60.0,
}


def default_clips():
    """(path, skeleton or None, source info) of every clip that goes into the default database."""
    salsa = data_set("cmu-salsa")
    for path in sorted(salsa.glob("*.bvh")):
        role = "lead" if path.name.startswith("60_") else "follow"
        yield path, None, {"name": f"cmu_{path.stem}", "style": "salsa", "role": role, "license": CMU_LICENSE}
    dance = data_set("cmu-dance")
    with open(dance / "INDEX.csv", newline="") as handle:
        index = {(row["subject"], row["trial"]): row for row in csv.DictReader(handle)}
    for (subject, trial), row in sorted(index.items()):
        amc = dance / subject / f"{subject}_{trial}.amc"
        if not amc.exists():
            continue  # 55_01 comes only as FBX, which needs Blender's importer
        info = {
            "name": f"cmu_{subject}_{trial}",
            "style": SUBJECT_STYLE.get(subject, "dance"),
            "description": row["description"],
            "license": CMU_LICENSE,
        }
        if f"{subject}_{trial}" in FPS_OVERRIDES:
            info["fps_override"] = FPS_OVERRIDES[f"{subject}_{trial}"]
        yield amc, dance / subject / f"{subject}.asf", info


def load_default_motions(progress=print):
    """Every default clip on the canonical skeleton, and per-clip round-trip errors in metres."""
    motions, errors = [], {}
    clips = list(default_clips())
    for k, (path, skeleton, info) in enumerate(clips):
        clip = load_clip(path, skeleton=skeleton, source_info=info)
        if "fps_override" in info:
            clip.motion.fps = info["fps_override"]
            clip.motion.source["fps"] = info["fps_override"]
        errors[info["name"]] = clip_round_trip_error(clip) * clip.unit_to_metres
        motions.append(clip.motion)
        progress(f"[{k + 1}/{len(clips)}] {info['name']}: {clip.motion.duration:.1f} s ({clip.rig})")
    return motions, errors


def build(progress=print):
    """The default database (with dance embeddings when the encoders exist) and the round-trip errors."""
    from pcdance_addon import MODELS_DIR
    from pcdance_addon.synthesis.encoders import embed_units

    motions, errors = load_default_motions(progress)
    # Every clip also left-right mirrored: twice the material for the search and the beat warp.
    db = build_database(motions, mirror=True)
    if (MODELS_DIR / "dance_encoder.onnx").exists():
        embed_units(db)
    return db, errors


def beat_kinds(db) -> str:
    """Which beat detector each unit's beats came from, counted."""
    import numpy as np

    from pcdance_addon.motion.beats import BEAT_KINDS

    counts = np.bincount(db.beat_kind, minlength=len(BEAT_KINDS))
    return ", ".join(f"{kind} in {n} units" for kind, n in zip(BEAT_KINDS, counts, strict=True))


def clip_round_trip_error(clip) -> float:
    """Max distance (file units) between the source joints and FK of the stored rotations."""
    import numpy as np

    from pcdance_addon.motion.skeleton import PARENTS, forward_kinematics

    pos = forward_kinematics(clip.local_rot, clip.root_pos_source, clip.clip_offsets, PARENTS)
    return float(np.linalg.norm(pos - clip.source_positions, axis=-1).max())


def write_card(db, errors, db_path: Path, card: Path, seconds: float):
    summary = db.summary()
    digest = hashlib.sha256(db_path.read_bytes()).hexdigest()
    lines = [
        "# Default motion database",
        "",
        f"`{db_path.name}`: {summary['units']} units of {summary['unit_seconds']:.0f} s "
        f"({summary['minutes']:.1f} min) at {db.fps:.0f} fps on the canonical 22-joint skeleton.",
        "",
        f"- Built by `make models` (`python -m tools.build.build_default_db`) in {seconds:.0f} s.",
        f"- SHA-256: `{digest}`",
        "- Sources: CMU Graphics Lab Motion Capture Database only. " + CMU_LICENSE + ".",
        "- Every clip is in twice: as recorded, and its left-right mirror image (sources named '... (mirrored)').",
        "- Every unit carries its motion beats (schema 3) and its motion intensity (schema 4): " + beat_kinds(db) + ".",
        "- Not included: Dance with Melody (may not ship); CMU 55_01 (FBX only, needs Blender's importer).",
        "- Subject 143 (Macarena) is read at 60 fps, not the 120 fps of CMU's index: at 120 fps its eight arm",
        "  moves come every 0.38 s (158 bpm) against the song's 103 bpm; at 60 fps every 0.76 s (79 bpm).",
        "",
        "| source | style | units | round-trip error (mm) |",
        "| --- | --- | ---: | ---: |",
    ]
    for src in summary["sources"]:
        lines.append(
            f"| {src['name']} | {src['style']} | {src['units']} | {1000 * errors.get(src['name'], float('nan')):.2g} |"
        )
    lines += [
        "",
        "Round-trip error: the largest distance between a source joint and the same joint recomputed by forward",
        "kinematics from the stored rotations on the clip's own bone lengths, in millimetres. The ASF/AMC errors",
        "are all at the head: CMU's 'upperneck' bone rotates between the two canonical neck joints.",
    ]
    card.write_text("\n".join(lines) + "\n")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=REPO / "models" / "default_motion_db.npz")
    parser.add_argument("--card", type=Path, default=None, help="model card to write (default: beside --out)")
    args = parser.parse_args(argv)
    start = time.perf_counter()
    db, errors = build(progress=lambda msg: print(msg, file=sys.stderr))
    save_database(db, args.out)
    seconds = time.perf_counter() - start
    card = args.card or args.out.with_suffix(".md")
    write_card(db, errors, args.out, card, seconds)
    s = db.summary()
    print(f"{args.out}: {s['units']} units, {s['minutes']:.1f} min, {len(s['sources'])} sources, {seconds:.1f} s")


if __name__ == "__main__":
    main()
