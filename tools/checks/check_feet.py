# SPDX-License-Identifier: GPL-3.0-or-later
"""Do the feet stay planted? The foot lock measured on real songs, lock on against lock off.

    python -m tools.checks.check_feet [--songs SONG ...] [--seed N] [--record JSON]

For the 7 songs that ``../shared/data/get-music.sh`` unpacks (or the given ones), the default dance
(seed 0 unless told) with the foot lock on and off; the two dances have the same path, so every
difference is the lock's. For each, measured from the joint positions alone:

- foot speed during contact: the ankles' speed over the floor (cm/s) on the frames where the dance
  as the material has it (lock off) plants them (``foot_lock.contacts``), median over both feet,
  and the share of those frames sliding faster than 15 cm/s;
- the knees: each knee's bend (degrees) from the thigh and shin directions, signed by the hinge (the
  knee's own x axis), from the rest pose's: 0 is the rest pose's leg, below 0 a knee bent past it.
  The smallest over the dance is printed (the rest limit is 0);
- BAS by the beat rule (``reference_beats.medoid_beats``, as ``tools.checks.check_variety``) with the lock
  on and off: the lock changes where a foot is, never when, so the two should agree;
- jerk (m/s^3) around the lock's contact boundaries (3 frames before to 1 after each start and end
  of a contact), beside the jerk around cuts.

The issue "Animator-ready keys" asks for, per song: foot speed during contact under 2 cm/s
(median), no knee past its rest limit, BAS within 0.01 of the lock off, and jerk at contact
boundaries no worse than at cuts. Needs essentia, mir_eval and madmom, as ``tools.checks.check_variety``.
"""

import argparse
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

from pcdance_addon.errors import PCDanceError
from pcdance_addon.motion.foot_lock import LEGS, contacts, knee_bend
from pcdance_addon.motion.skeleton import JOINT_INDEX
from pcdance_addon.motion.skeleton import world_rotations as canonical_world_rotations
from pcdance_addon.synthesis.generate import generate
from pcdance_addon.synthesis.settings import SynthesisSettings
from tools.checks.check_musicality import jerk_near_and_away, judged_pass, rule_scores, speed_minima
from tools.data.shared_data import needs_data
from tools.eval.reference_beats import librosa_beats, medoid_beats
from tools.figures.measurements import record_argument, write_measurement

SLIDING_CM_S = 15.0  # a planted foot moving faster than this over the floor slides visibly
# The knee limit allows 0.01 degrees, the figure's printed precision: the lock bends a knee past its
# rest to within 1e-6 rad of it.
LIMITS = {"contact_speed": 2.0, "knee_past_rest": -0.01, "bas_change": 0.01}


def ankle_speeds(positions: np.ndarray, fps: float) -> np.ndarray:
    """Each ankle's speed over the floor (cm/s), [T, 2] (left, right), central differences."""
    ankles = [JOINT_INDEX[leg[2]] for leg in LEGS]
    ground = positions[:, ankles][..., [0, 2]]
    return 100.0 * np.linalg.norm(np.gradient(ground, 1.0 / fps, axis=0), axis=-1)


def knee_bends(local_rot: np.ndarray, positions: np.ndarray) -> np.ndarray:
    """Each knee's signed bend (degrees) from its rest pose, [T, 2] (``foot_lock.knee_bend``): 0 is the
    rest pose's leg (1.4 degrees short of straight), below 0 a knee straighter or bent backwards."""
    world = canonical_world_rotations(local_rot)
    return np.degrees(np.stack([knee_bend(world, positions, leg) for leg in LEGS], axis=1))


def contact_edges(planted: np.ndarray) -> np.ndarray:
    """Frames where a contact starts or ends, either foot, sorted."""
    edges = [np.flatnonzero(np.diff(planted[:, leg].astype(np.int8)) != 0) + 1 for leg in range(planted.shape[1])]
    return np.unique(np.concatenate(edges)) if edges else np.zeros(0, dtype=int)


def measure(song: Path, seed: int) -> dict:
    """One song's figures, lock on against lock off."""
    reference = medoid_beats(song, {"librosa": librosa_beats(song)})
    row = {"song": song.parent.name if song.stem == "audio" else song.stem, "seed": seed}
    dances = {}
    for lock in (True, False):
        dance, _ = generate(song, settings=replace(SynthesisSettings(seed=seed), foot_lock=lock))
        dances[lock] = dance.result
    off = dances[False].motion.positions()
    fps = dances[False].motion.fps
    planted = contacts(off, fps)
    for lock, result in dances.items():
        key = "on" if lock else "off"
        pos = result.motion.positions() if lock else off
        speeds = ankle_speeds(pos, fps)[planted]
        row[f"contact_speed_{key}"] = float(np.median(speeds)) if speeds.size else 0.0
        row[f"sliding_{key}"] = float(np.mean(speeds > SLIDING_CM_S)) if speeds.size else 0.0
        row[f"knee_min_{key}"] = float(knee_bends(result.motion.local_rot, pos).min())
        scores = rule_scores(reference, speed_minima(pos, fps), result.motion.duration)
        row[f"bas_{key}"] = scores["bas_medoid"]
        row[f"shifted_{key}"] = scores["bas_medoid_shifted"]
        row[f"rule_{key}"] = judged_pass(scores)
        # Jerk around the contacts' edges with the lock off too: feet landing and lifting are jerky
        # moments of the material's own, apart from what the lock adds.
        row[f"jerk_contacts_{key}"] = jerk_near_and_away(pos, fps, contact_edges(planted))[0]
        if lock:
            row["jerk_cuts"] = jerk_near_and_away(pos, fps, result.cuts)[0]
    return row


def verdicts(row: dict) -> dict:
    """Each of the issue's limits on one song: True where met (None where BAS is not judged)."""
    bas_change = None if row["bas_on"] is None else abs(row["bas_on"] - row["bas_off"]) <= LIMITS["bas_change"]
    return {
        "contact speed < 2 cm/s": row["contact_speed_on"] < LIMITS["contact_speed"],
        "no knee past rest": row["knee_min_on"] >= LIMITS["knee_past_rest"],
        "BAS within 0.01": bas_change,
        "jerk at contacts <= at cuts": row["jerk_contacts_on"] <= row["jerk_cuts"],
    }


HEADER = (
    "song          seed | contact cm/s on  off | sliding >15 on   off | knee min deg on  off"
    " | BAS on  off   | jerk contacts on  off  cuts"
)


def print_row(row: dict) -> None:
    bas = "  -      -  " if row["bas_on"] is None else f"{row['bas_on']:.3f} {row['bas_off']:.3f}"
    print(
        f"{row['song']:13s} {row['seed']:4d} | {row['contact_speed_on']:15.2f} {row['contact_speed_off']:5.2f}"
        f" | {row['sliding_on']:14.1%} {row['sliding_off']:5.1%}"
        f" | {row['knee_min_on']:15.1f} {row['knee_min_off']:5.1f}"
        f" | {bas} | {row['jerk_contacts_on']:16.0f} {row['jerk_contacts_off']:4.0f} {row['jerk_cuts']:5.0f}"
    )


@needs_data
def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--songs", nargs="*", type=Path, help="songs (default: get-music.sh's 7)")
    parser.add_argument("--seed", type=int, default=0, help="the dance's seed (default 0, the best dance)")
    parser.add_argument(
        "--record", type=record_argument, help="also write every song's figures as JSON there (make figures)"
    )
    args = parser.parse_args(argv)
    if args.seed < 0:
        parser.error(f"--seed {args.seed}: must be 0 (the best dance) or more")
    if args.songs:
        missing = [str(s) for s in args.songs if not s.is_file()]
        if missing:
            parser.error(f"--songs: not a file: {', '.join(missing)}")
        songs = list(args.songs)
    else:
        from tools.checks.check_music import xmoto_tracks

        songs = list(xmoto_tracks())
    print(HEADER)
    rows = []
    for song in songs:
        try:
            row = measure(song, args.seed)
        except PCDanceError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
        row["verdicts"] = verdicts(row)
        rows.append(row)
        print_row(row)
    print(f"{len(rows)} songs; each limit of the issue 'Animator-ready keys', songs that meet it:")
    for name in verdicts(rows[0]):
        met = [verdicts(r)[name] for r in rows]
        judged = [m for m in met if m is not None]
        print(f"  {name}: {sum(judged)} of {len(judged)}" + (" judged" if len(judged) < len(met) else ""))
    if args.record:
        write_measurement(args.record, {"rows": rows})
    return 0


if __name__ == "__main__":
    sys.exit(main())
