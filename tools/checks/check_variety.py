# SPDX-License-Identifier: GPL-3.0-or-later
"""Is it a dance or a loop? Variety, energy and sources of the dances, beside their beat and feet.

    python -m tools.checks.check_variety [--songs SONG ...] [--seeds N] [--no-validation | --validation-only]
                                  [--db DB] [--preset NAME] [--window UNITS] [--alpha A] [--energy W] [--tempo W]
                                  [--leave-out TAGS] [--no-foot-lock] [--blend-frames N] [--beat-grid GRID]
                                  [--record JSON]

For the 7 songs that ``../shared/data/get-music.sh`` unpacks and the Dance with Melody validation
songs (``tools/data/split.json``; not the test split), with seeds 0 .. N-1 (default 5), a dance with the
given settings (default: the shipped ones), and for each (``tools.eval.variety_metrics`` says how each is
measured, from the dance's joint positions and path only):

- distinct units (share of the units placed), 3-unit phrases that recur, pose recurrence, energy
  against the database units' mean, the largest source clip's share, structure agreement;
- BAS against the medoid of three trackers independent of the add-on's (librosa, essentia,
  madmom's RNN: ``reference_beats.medoid_beats``), beside the same beats shifted by half a beat; a
  song whose medoid agrees with neither other tracker at F >= 0.6 is reported, not judged;
- foot skating (cm/s) and the mean joint jerk at cuts and elsewhere (m/s^3), as
  ``tools.checks.check_musicality``.

Each criterion of the issue "A dance, not a loop" is then counted over every song and seed: pose
recurrence at most 0.25, energy at least 0.75 of the database's, no source over 20 %, at least half
the units distinct, BAS at least 0.30 and twice its shifted score on every judged song.
``--window`` sets the search's repetition window p (units; 0 the whole song), ``--alpha`` the
repetition term's scale, ``--energy`` the energy term's weight, ``--tempo`` beat sync's tempo
term's, ``--leave-out`` the sources left out (comma-separated tags or names, "" for none) and
``--blend-frames`` the cut smoothing's width, for experiments; each overrides the preset's.
``--validation-only`` checks the validation songs alone: what a preset is chosen on.
Needs essentia and mir_eval (``make check-musicality`` installs them) and madmom.
"""

import argparse
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

from pcdance_addon.command_line import leave_out_tags
from pcdance_addon.errors import PCDanceError
from pcdance_addon.formats.database import load_database
from pcdance_addon.motion.features import foot_skating
from pcdance_addon.music.beat_grid import AS_TRACKED, BEAT_GRIDS
from pcdance_addon.synthesis.generate import generate
from pcdance_addon.synthesis.presets import PRESETS, preset_settings
from pcdance_addon.synthesis.settings import SynthesisSettings
from tools.checks.check_musicality import jerk_near_and_away, judged_pass, rule_scores, speed_minima
from tools.data.shared_data import needs_data
from tools.eval import variety_metrics as vm
from tools.eval.reference_beats import librosa_beats, medoid_beats
from tools.figures.measurements import record_argument, write_measurement

LIMITS = {  # the "done when", per dance
    "pose_recurrence": ("<=", 0.25),
    "energy_ratio": (">=", 0.75),
    "largest_source": ("<=", 0.20),
    "distinct": (">=", 0.50),
}


def song_reference(song: Path, n_units: int) -> dict:
    """What a song's dances are measured against, once per song: its medoid beats and features."""
    return {
        "beats": medoid_beats(song, {"librosa": librosa_beats(song)}),
        "music": vm.music_unit_features(song, n_units),
    }


def measure(song: Path, settings: SynthesisSettings, db, db_path, reference: dict | None) -> tuple[dict, dict]:
    """One dance's figures; returns (row, the song's reference, made on the first call)."""
    dance, _ = generate(song, db_path, settings=settings)
    motion, result = dance.result.motion, dance.result
    positions = motion.positions()
    if reference is None:
        reference = song_reference(song, len(dance.analysis.logmel))
    shares = vm.source_shares(result.path, db.source_index, db.sources)
    largest = next(iter(shares.items()))
    jerk_at, jerk_away = jerk_near_and_away(positions, motion.fps, result.cuts)
    row = {
        "song": song.parent.name if song.stem == "audio" else song.stem,  # Dance with Melody: DANCE_X_N/audio.mp3
        "seed": settings.seed,
        "units": len(result.path),
        "distinct": vm.distinct_share(result.path),
        "distinct_units": len(np.unique(result.path)),
        "phrase_recurrence": vm.phrase_recurrence(result.path),
        "pose_recurrence": vm.pose_recurrence(positions, motion.fps),
        "speed": vm.joint_speed(positions, motion.fps),
        "largest_source": largest[1],
        "largest_source_name": largest[0],
        "structure": vm.structure_agreement(
            reference["music"], vm.dance_unit_features(positions, motion.fps, len(reference["music"]))
        ),
        "skating_cm_s": 100.0 * float(foot_skating(positions, motion.fps).mean()),
        "jerk_at_cuts": jerk_at,
        "jerk_elsewhere": jerk_away,
    } | rule_scores(reference["beats"], speed_minima(positions, motion.fps), motion.duration)
    return row, reference


def passes(row: dict, name: str) -> bool:
    """Whether ``row`` meets the issue's limit ``name`` (a LIMITS key, or "beat")."""
    if name == "beat":
        return bool(judged_pass(row))
    kind, limit = LIMITS[name]
    return row[name] <= limit if kind == "<=" else row[name] >= limit


def songs_to_check(validation: bool, unseen: bool = True) -> list[Path]:
    """get-music.sh's songs (``unseen``) and the Dance with Melody validation songs (``validation``)."""
    from tools.checks.check_music import xmoto_tracks

    songs = list(xmoto_tracks()) if unseen else []
    if validation:
        from tools.data.shared_data import data_set
        from tools.eval.eval_data import validation_split

        folder = data_set("dance-with-melody")
        songs += [folder / name / "audio.mp3" for name in validation_split()[1]]
    return songs


HEADER = (
    "song          seed units distinct phrases poses  speed  energy  largest source            structure"
    "  | beats by     BAS   shifted | skating  jerk@cuts elsewhere"
)


def print_row(r: dict) -> None:
    beat = (
        f"{r['medoid']:10s} {r['bas_medoid']:5.3f} {r['bas_medoid_shifted']:7.3f}"
        + ("" if r["judged"] else " (not judged)")
        if r["bas_medoid"] is not None
        else f"- ({r['rule_reason']})"
    )
    source = f"{r['largest_source']:4.0%} {r['largest_source_name'][:20]}"
    print(
        f"{r['song'][:13]:13s} {r['seed']:4d} {r['units']:5d} {r['distinct_units']:4d} {r['distinct']:3.0%} "
        f"{r['phrase_recurrence']:7.0%} {r['pose_recurrence']:5.2f} {r['speed']:6.2f} {r['energy_ratio']:7.2f}  "
        f"{source:25s} {r['structure']:9.2f}  | {beat} | {r['skating_cm_s']:7.2f} {r['jerk_at_cuts']:10.0f}"
        f" {r['jerk_elsewhere']:9.0f}"
    )
    sys.stdout.flush()


@needs_data
def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--songs", nargs="*", type=Path, help="songs (default: get-music.sh's and the validation songs)"
    )
    parser.add_argument("--seeds", type=int, default=5, help="seeds 0 .. N-1 per song (default 5)")
    which = parser.add_mutually_exclusive_group()
    which.add_argument("--no-validation", action="store_true", help="without the Dance with Melody validation songs")
    which.add_argument("--validation-only", action="store_true", help="the Dance with Melody validation songs alone")
    parser.add_argument("--db", default=None, help="motion database (default: the one that ships)")
    parser.add_argument("--preset", default="default", choices=sorted(PRESETS), help="weight preset")
    parser.add_argument("--window", type=int, default=None, help="the search's repetition window p, in units")
    parser.add_argument("--alpha", type=float, default=None, help="the repetition term's scale alpha (eq. 15)")
    parser.add_argument("--energy", type=float, default=None, help="the energy term's weight")
    parser.add_argument("--tempo", type=float, default=None, help="beat sync's tempo term's weight (Tempo Fit)")
    parser.add_argument("--leave-out", default=None, help="sources left out: comma-separated tags or names")
    parser.add_argument("--no-foot-lock", action="store_true", help="the feet as the material has them")
    parser.add_argument("--blend-frames", type=int, default=None, help="frames each side of a cut it is smoothed over")
    parser.add_argument(
        "--beat-grid", default=AS_TRACKED, choices=list(BEAT_GRIDS), help="the beats the dances step on (every song)"
    )
    parser.add_argument(
        "--record", type=record_argument, help="also write every dance's figures as JSON there (make figures)"
    )
    args = parser.parse_args(argv)
    if args.seeds < 1:
        parser.error(f"--seeds {args.seeds}: give a number of seeds, 1 or more")
    if args.blend_frames is not None and args.blend_frames < 0:
        parser.error(f"--blend-frames {args.blend_frames}: give a number of frames, 0 (no smoothing) or more")
    if args.window is not None and args.window < 0:
        parser.error(f"--window {args.window}: give a number of units, 0 (the whole song) or more")
    for name in ("alpha", "energy", "tempo"):
        value = getattr(args, name)
        if value is not None and not (np.isfinite(value) and value >= 0):
            parser.error(f"--{name} {value}: give a finite weight of 0 or more")
    songs = args.songs or songs_to_check(not args.no_validation, not args.validation_only)
    validation = set(songs_to_check(True, False)) if args.record else set()
    try:
        from pcdance_addon import DEFAULT_DATABASE

        db = load_database(args.db or DEFAULT_DATABASE)
    except PCDanceError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    db_speed = vm.joint_speed(db.positions, db.fps)
    print(f"database: {db.n_units} units, mean joint speed {db_speed:.2f} m/s (relative to the joints' centre)")
    print(HEADER)
    rows = []
    for song in songs:
        reference = None
        for seed in range(args.seeds):
            settings = preset_settings(args.preset, SynthesisSettings(seed=seed))
            for name in ("window", "alpha"):
                if getattr(args, name) is not None:
                    settings = replace(settings, search=replace(settings.search, **{name: getattr(args, name)}))
            for name in ("energy", "tempo"):
                if getattr(args, name) is not None:
                    settings = replace(settings, cost=replace(settings.cost, **{name: getattr(args, name)}))
            if args.no_foot_lock:
                settings = replace(settings, foot_lock=False)
            if args.blend_frames is not None:
                settings = replace(settings, blend_frames=args.blend_frames)
            if args.leave_out is not None:
                settings = replace(settings, leave_out=leave_out_tags(args.leave_out))
            settings = replace(settings, beat_grid=args.beat_grid)
            try:
                row, reference = measure(song, settings, db, args.db, reference)
            except PCDanceError as exc:
                print(f"error: {exc}", file=sys.stderr)
                return 2
            row["energy_ratio"] = row["speed"] / db_speed
            row["set"] = "validation" if song in validation else "get-music.sh"
            row["passes"] = {name: passes(row, name) for name in [*LIMITS, "beat"]}
            rows.append(row)
            print_row(row)
    judged = [r for r in rows if r["judged"]]
    print(f"{len(rows)} dances ({len(songs)} songs x {args.seeds} seeds); each limit, dances that meet it:")
    for name, (kind, limit) in LIMITS.items():
        print(f"  {name} {kind} {limit}: {sum(passes(r, name) for r in rows)} of {len(rows)}")
    ambiguous = sorted({r["song"] for r in rows if not r["judged"]})
    print(
        f"  BAS >= 0.30 and >= 2x shifted: {sum(passes(r, 'beat') for r in judged)} of {len(judged)} judged"
        f" ({len(ambiguous)} songs not judged: {', '.join(ambiguous) or 'none'})"
    )
    for name in ("phrase_recurrence", "structure", "skating_cm_s", "jerk_at_cuts", "jerk_elsewhere"):
        values = np.array([r[name] for r in rows])
        print(f"  {name}: mean {values.mean():.3f}, range {values.min():.3f} to {values.max():.3f}")
    if args.record:
        write_measurement(args.record, {"db_speed": db_speed, "seeds": args.seeds, "limits": LIMITS, "rows": rows})
    return 0


if __name__ == "__main__":
    sys.exit(main())
