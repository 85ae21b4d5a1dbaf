# SPDX-License-Identifier: GPL-3.0-or-later
"""Does the music drive the dance? BAS on songs no weight was chosen on, against its chance level.

The beat rule: BAS at least 0.30 and at least twice the score against the same beats shifted by half
a beat, against the medoid of three trackers independent of the add-on's (librosa, essentia and
madmom's RNN; ``reference_beats.medoid_beats``: the tracker with the highest mean F-measure against
the other two). A song whose medoid agrees with neither of the others at F >= 0.6 is reported as
ambiguous and not judged. The scores against librosa alone (the former rule) and essentia are
printed beside it.

    python -m tools.checks.check_musicality [--songs SONG ...] [--db DB] [--seed N]    (make check-musicality)
    python -m tools.checks.check_musicality --seeds N    (the same over seeds 0 .. N-1, with their spread)
    python -m tools.checks.check_musicality --crowd N    (a crowd of N per song, every dancer checked)
    python -m tools.checks.check_musicality --preset on-the-beat    (any of these with a weight preset)
    python -m tools.checks.check_musicality [--crowd N] --record JSON    (the figures also as JSON)

For every song that ``../shared/data/get-music.sh`` unpacks (or the ``--songs`` given), a dance is
generated with the default database, with beat sync on and off. The check is independent of the
code it checks where it can be:
- music beats come from librosa's tracker (``librosa.beat.beat_track``), not the one the warp uses;
- motion beats are found here, not with ``pcdance_addon.motion.beats``: local minima of the mean
  joint speed after Gaussian smoothing (sigma 2.5 frames at 30 fps, Bailando's 5 frames at 60);
- BAS is Bailando's: the mean over music beats of exp(-d^2 / (2 * 0.05^2)), d the distance to the
  nearest motion beat. Beside it, the same dance against the song's beats shifted by half a beat:
  a dance that follows the beat scores well above that, a dance that ignores it scores the same.
With essentia installed (``requirements-check.txt``; AGPL, a checking tool only, never shipped),
the same two scores against essentia's multi-feature beat tracker (``RhythmExtractor2013``) are
printed too: a third tracker, so that a song on which librosa and the add-on's tracker disagree
can be told apart from a dance that misses the beat.

Also printed: cuts per minute, foot skating (cm/s) and the mean joint jerk at cuts (m/s^3), and,
to tell the warp's failures from the trackers' disagreements, BAS against the beats the warp was
given (the add-on's own tracker), how well the two trackers agree (F-measure, 70 ms window), and by
how much librosa's beats trail the add-on's where they agree, and the rule's ceiling: the score of a
dance whose motion beats fall exactly on the add-on's beats (below the rule, no dance on those beats
alone passes on that song). Last, for reading the librosa figures:
librosa's own lag on click tracks (true beats known) is measured, and the pass count against
librosa's beats moved back by it is printed beside the rule's, which does not use it.
"""

import argparse
import sys
from pathlib import Path

import numpy as np
from scipy.ndimage import gaussian_filter1d
from scipy.signal import argrelextrema

from pcdance_addon.errors import PCDanceError
from pcdance_addon.motion.features import foot_skating
from pcdance_addon.synthesis.generate import generate
from pcdance_addon.synthesis.presets import PRESETS, preset_settings
from pcdance_addon.synthesis.settings import SynthesisSettings
from tools.eval.eval_metrics import jerk
from tools.eval.reference_beats import essentia_beats, librosa_beats, librosa_click_lag, medoid_beats
from tools.figures.measurements import record_argument, write_measurement

SIGMA = 0.05  # s, Bailando's BAS
SPEED_SMOOTH_FRAMES = 2.5  # at 30 fps


def speed_minima(positions: np.ndarray, fps: float) -> np.ndarray:
    """Times (s) of the local minima of the smoothed mean joint speed of positions [T, J, 3]."""
    speed = np.linalg.norm(np.diff(positions, axis=0), axis=-1).mean(axis=1) * fps
    smooth = gaussian_filter1d(speed, SPEED_SMOOTH_FRAMES)
    return (argrelextrema(smooth, np.less)[0] + 0.5) / fps


def bas(music: np.ndarray, motion: np.ndarray) -> float:
    """Bailando's beat alignment score of music beats against motion beats (s)."""
    if len(music) == 0 or len(motion) == 0:
        return 0.0
    nearest = np.abs(music[:, None] - motion[None, :]).min(axis=1)
    return float(np.mean(np.exp(-(nearest**2) / (2 * SIGMA**2))))


def jerk_at_cuts(positions: np.ndarray, fps: float, cuts) -> float:
    """The mean joint jerk (m/s^3) over the frames around the cuts (3 before to 1 after each)."""
    return jerk_near_and_away(positions, fps, cuts)[0]


def jerk_near_and_away(positions: np.ndarray, fps: float, cuts) -> tuple[float, float]:
    """The mean joint jerk (m/s^3) around the cuts (3 frames before to 1 after each) and over every
    other frame: a cut is as smooth as its dance where the two are alike, whatever the dance's energy."""
    j = jerk(positions, fps)
    near = np.zeros(len(j), dtype=bool)
    for c in cuts:
        near[max(0, c - 3) : c + 2] = True
    at = float(j[near].mean()) if near.any() else 0.0
    return at, float(j[~near].mean()) if (~near).any() else 0.0


def tracker_agreement(reference: np.ndarray, estimate: np.ndarray, window: float = 0.07) -> tuple[float, float]:
    """F-measure of ``estimate`` against ``reference`` beats (MIREX's 70-ms window), and the median
    signed offset (s) of reference minus estimate over the beats that agree."""
    if len(reference) == 0 or len(estimate) == 0:
        return 0.0, 0.0
    gap = reference[:, None] - estimate[None, :]
    nearest = gap[np.arange(len(reference)), np.abs(gap).argmin(axis=1)]
    recall = float(np.mean(np.abs(nearest) <= window))
    precision = float(np.mean(np.abs(gap).min(axis=0) <= window))
    f = 2 * precision * recall / max(precision + recall, 1e-9)
    close = np.abs(nearest) <= window
    return f, float(np.median(nearest[close])) if close.any() else 0.0


def measure(song: Path, beat_sync: bool, db=None, seed: int = 0, lag: float = 0.0, preset: str = "default") -> dict:
    """One dance for ``song`` with the weights of ``preset``, and its figures."""
    settings = preset_settings(preset, SynthesisSettings(seed=seed, beat_sync=beat_sync))
    dance, _ = generate(song, db, settings=settings)
    return measure_dance(song, dance, beat_sync, lag)


def on_the_beat(row: dict, score: str = "bas") -> bool:
    """This check's pass rule: BAS against librosa's beats at least 0.30 and at least twice the
    score against the same beats shifted by half a beat. ``score`` names another pair of the row's
    figures to judge by the same rule ("bas_essentia", "bas_unlagged" and their "_shifted")."""
    return row[score] >= 0.30 and row[score] >= 2 * row[f"{score}_shifted"]


def measure_dance(song: Path, dance, beat_sync: bool = True, lag: float = 0.0) -> dict:
    """The figures of a dance already made for ``song`` (a GeneratedDance: one crowd dancer, say).
    ``lag``: librosa's lag on click tracks (``reference_beats.librosa_click_lag``), for the extra
    figures against librosa's beats moved back by it; the pass rule does not use them."""
    motion = dance.result.motion
    positions = motion.positions()
    music = librosa_beats(song)
    whole_song = {"librosa": music, "essentia": essentia_beats(song)}
    third = whole_song["essentia"]
    rule = _song_rule(song, whole_song)
    music = music[music < motion.duration]
    half = 0.5 * float(np.median(np.diff(music))) if len(music) > 1 else 0.0
    motion_beats = speed_minima(positions, motion.fps)
    own = dance.analysis.beats[dance.analysis.beats < motion.duration]
    agreement, offset = tracker_agreement(music, own)
    if third is not None:
        third = third[third < motion.duration]
        third_half = 0.5 * float(np.median(np.diff(third))) if len(third) > 1 else 0.0
    return {
        "song": song.stem,
        "beat_sync": beat_sync,
        "bas": bas(music, motion_beats),
        "bas_shifted": bas(music + half, motion_beats),
        "bas_unlagged": bas(music - lag, motion_beats),
        "bas_unlagged_shifted": bas(music - lag + half, motion_beats),
        "cuts_per_min": len(dance.result.cuts) / (motion.duration / 60.0),
        "skating_cm_s": 100.0 * float(foot_skating(positions, motion.fps).mean()),
        "jerk_at_cuts": jerk_at_cuts(positions, motion.fps, dance.result.cuts),
        "matched": dance.result.beat_sync.get("matched", 0),
        "music_beats": dance.result.beat_sync.get("music_beats", 0),
        "bas_own": bas(own, motion_beats),
        # What a dance timed by the add-on's tracker scores by the rule when its motion beats fall on
        # exactly the add-on's beats. Below 0.30, or under twice its shifted score, no dance on those
        # beats meets the rule on this song, however well it hits them; one can score more only by
        # stepping between them too, on beats of librosa's the add-on's tracker does not hear.
        "ceiling": bas(music, own),
        "ceiling_shifted": bas(music + half, own),
        "tracker_f": agreement,
        "offset_ms": 1000.0 * offset,
        "bas_essentia": bas(third, motion_beats) if third is not None else None,
        "bas_essentia_shifted": bas(third + third_half, motion_beats) if third is not None else None,
        "essentia_f": tracker_agreement(music, third)[0] if third is not None else None,
    } | rule_scores(rule, motion_beats, motion.duration)


_RULES: dict = {}


def _song_rule(song: Path, found: dict) -> dict:
    """The song's medoid beats, once per song in this process (madmom's network is the slow part)."""
    key = str(song)
    if key not in _RULES:
        _RULES[key] = medoid_beats(song, found)
    return _RULES[key]


def rule_scores(rule: dict, motion_beats: np.ndarray, duration: float) -> dict:
    """BAS against the medoid's beats and shifted by half a beat, and whether the song is judged."""
    scores = {"medoid": rule["tracker"], "judged": rule["judged"], "rule_reason": rule["reason"]}
    if rule["beats"] is None:
        return scores | {"bas_medoid": None, "bas_medoid_shifted": None}
    beats = rule["beats"][rule["beats"] < duration]
    half = 0.5 * float(np.median(np.diff(beats))) if len(beats) > 1 else 0.0
    return scores | {"bas_medoid": bas(beats, motion_beats), "bas_medoid_shifted": bas(beats + half, motion_beats)}


def _rule_cell(row: dict) -> str:
    if row.get("bas_medoid") is None:
        return f" | rule: not judged ({row.get('rule_reason', '')})"
    judged = "" if row["judged"] else " (not judged)"
    return f" | rule by {row['medoid']}: {row['bas_medoid']:.3f}/{row['bas_medoid_shifted']:.3f}{judged}"


def judged_pass(row: dict) -> bool | None:
    """The beat rule on one dance: None where the song is not judged (ambiguous beat, or a tracker
    missing), else whether BAS against the medoid passes."""
    return on_the_beat(row, "bas_medoid") if row.get("judged") else None


def print_rule(rows: list[dict], what: str = "songs") -> None:
    """The rule's line: passes among the judged dances, and the songs not judged with why."""
    judged = [r for r in rows if r.get("judged")]
    skipped = {r["song"]: r["rule_reason"] for r in rows if not r.get("judged")}
    print(
        f"beat rule (medoid of librosa, essentia, madmom): {sum(judged_pass(r) for r in judged)} of {len(judged)} "
        f"judged {what} pass"
        + (f"; not judged: {'; '.join(f'{k} ({v})' for k, v in skipped.items())}" if skipped else "")
    )


def print_ceiling(out_of_reach: list[str], songs: int) -> None:
    """The rule's ceiling line: on how many songs a dance exactly on the add-on's beats would pass."""
    why = f" (not on {', '.join(out_of_reach)}: out of reach there for a dance on those beats)"
    print(
        f"  a dance exactly on the add-on's beats would pass on {songs - len(out_of_reach)} of {songs} songs"
        + (why if out_of_reach else "")
    )


def check_crowds(songs, n: int, db=None, preset: str = "default", record=None) -> int:
    """A crowd of ``n`` per song (``synthesis.crowd.dances``), every dancer measured as a single dance is;
    with ``record``, every song's crowd and every dancer's figures also as JSON there."""
    from pcdance_addon.synthesis.crowd.dances import generate_crowd

    passed = total = 0
    every, crowds = [], []
    for song in songs:
        try:
            crowd = generate_crowd(song, n, db, settings=preset_settings(preset))
        except PCDanceError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
        rows = [measure_dance(song, d) for d in crowd.dances]
        every += rows
        ok = [on_the_beat(r) for r in rows]
        crowds.append(
            {
                "song": song.stem,
                "seeds": list(crowd.seeds),
                "closest_cm": crowd.closest_cm,
                "passed": sum(ok),
                "rule_passed": [judged_pass(r) for r in rows],
                "dancers": rows,
            }
        )
        passed, total = passed + sum(ok), total + len(ok)
        essentia = " ".join(f"{r['bas_essentia']:.3f}" for r in rows if r["bas_essentia"] is not None)
        print(
            f"{song.stem:13s} seeds {crowd.seeds}, closest two {crowd.closest_cm:.0f} cm; BAS "
            + " ".join(f"{r['bas']:.3f}/{r['bas_shifted']:.3f}" for r in rows)
            + f" (against shifted); {sum(ok)} of {len(ok)} pass"
            + f"; exactly on the add-on's beats: {rows[0]['ceiling']:.3f}/{rows[0]['ceiling_shifted']:.3f}"
            + (f"; essentia BAS {essentia}" if essentia else "")
        )
        sys.stdout.flush()
    print(f"crowds of {n}: {passed} of {total} dancers reach BAS >= 0.30 and >= 2x their shifted score (librosa)")
    print_rule(every, "dancers")
    if record:
        write_measurement(record, {"crowd": n, "preset": preset, "crowds": crowds})
    return 0


def seed_summary(rows: list[dict]) -> dict:
    """One song's figures over several seeds: ``rows`` are measure()'s, beat sync on and off for the
    same seeds. The means, the range over seeds, how many seeds pass the rule against librosa's and
    essentia's beats, and the paired differences (on minus off, seed by seed) of skating and jerk."""
    on = sorted((r for r in rows if r["beat_sync"]), key=lambda r: r["seed"])
    off = sorted((r for r in rows if not r["beat_sync"]), key=lambda r: r["seed"])
    bas = np.array([r["bas"] for r in on])
    skating = np.array([a["skating_cm_s"] - b["skating_cm_s"] for a, b in zip(on, off, strict=True)])
    jerk_diff = np.array([a["jerk_at_cuts"] - b["jerk_at_cuts"] for a, b in zip(on, off, strict=True)])
    essentia = [r for r in on if r["bas_essentia"] is not None]
    return {
        "song": on[0]["song"],
        "seeds": len(on),
        "bas": float(bas.mean()),
        "bas_range": (float(bas.min()), float(bas.max())),
        "bas_shifted": float(np.mean([r["bas_shifted"] for r in on])),
        "passed": sum(on_the_beat(r) for r in on),
        "passed_essentia": sum(on_the_beat(r, "bas_essentia") for r in essentia) if essentia else None,
        "judged": bool(on[0].get("judged")),
        "passed_rule": sum(bool(judged_pass(r)) for r in on),
        # The same for every seed: the song's beats by either tracker do not depend on the dance.
        "ceiling_passes": on_the_beat(on[0], "ceiling") if "ceiling" in on[0] else None,
        "skating_on": float(np.mean([r["skating_cm_s"] for r in on])),
        "skating_off": float(np.mean([r["skating_cm_s"] for r in off])),
        "skating_diff": (float(skating.mean()), float(skating.min()), float(skating.max())),
        "jerk_on": float(np.mean([r["jerk_at_cuts"] for r in on])),
        "jerk_off": float(np.mean([r["jerk_at_cuts"] for r in off])),
        "jerk_diff": (float(jerk_diff.mean()), float(jerk_diff.min()), float(jerk_diff.max())),
    }


def check_seeds(songs, seeds: int, db=None, preset: str = "default") -> int:
    """Every song with seeds 0 .. seeds-1, beat sync on and off: a song's figures with their spread
    over seeds, since one seed's skating or jerk moves by more than beat sync's effect on some songs."""
    summaries = []
    print(
        "song          seeds  BAS (range)            shifted  pass librosa  pass essentia"
        "  | skating on  off  on-off (range)       | jerk at cuts on  off  on-off (range)"
    )
    for song in songs:
        rows = []
        for seed in range(seeds):
            for beat_sync in (True, False):
                try:
                    rows.append(measure(song, beat_sync, db, seed, preset=preset) | {"seed": seed})
                except PCDanceError as exc:
                    print(f"error: {exc}", file=sys.stderr)
                    return 2
        s = seed_summary(rows)
        summaries.append(s)
        sk, jk = s["skating_diff"], s["jerk_diff"]
        ess = f"{s['passed_essentia']}/{seeds}" if s["passed_essentia"] is not None else "-"
        print(
            f"{s['song']:13s} {seeds:5d}  {s['bas']:.3f} ({s['bas_range'][0]:.3f} to {s['bas_range'][1]:.3f})  "
            f"{s['bas_shifted']:7.3f}  {s['passed']:>5d}/{seeds:<6d} {ess:>13s}  | {s['skating_on']:10.2f} "
            f"{s['skating_off']:4.2f}  {sk[0]:+.2f} ({sk[1]:+.2f} to {sk[2]:+.2f})  | {s['jerk_on']:15.0f} "
            f"{s['jerk_off']:4.0f}  {jk[0]:+4.0f} ({jk[1]:+.0f} to {jk[2]:+.0f})"
        )
        sys.stdout.flush()
    n = len(summaries) * seeds
    judged = [s for s in summaries if s["judged"]]
    print(
        f"beat rule (medoid of librosa, essentia, madmom), beat sync on: {sum(s['passed_rule'] for s in judged)} of "
        f"{len(judged) * seeds} dances on the {len(judged)} judged songs pass"
        f" (not judged: {', '.join(s['song'] for s in summaries if not s['judged']) or 'none'})"
    )
    print(f"beat sync on: {sum(s['passed'] for s in summaries)} of {n} dances (songs x seeds) pass against librosa")
    if summaries and summaries[0]["passed_essentia"] is not None:
        print(f"  against essentia's beats: {sum(s['passed_essentia'] for s in summaries)} of {n}")
    print_ceiling([s["song"] for s in summaries if s["ceiling_passes"] is False], len(summaries))
    for name, key in (("skating", "skating_diff"), ("jerk at cuts", "jerk_diff")):
        worse = [s["song"] for s in summaries if s[key][1] > 0]
        better = [s["song"] for s in summaries if s[key][2] < 0]
        print(
            f"  {name} with beat sync on: higher on every seed on {len(worse)} songs ({', '.join(worse) or 'none'}), "
            f"lower on every seed on {len(better)}"
        )
    return 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--songs", nargs="*", type=Path, help="songs (default: the get-music.sh tracks)")
    parser.add_argument("--db", default=None, help="motion database (default: the one that ships)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--preset", default="default", choices=sorted(PRESETS), help="weight preset")
    parser.add_argument("--crowd", type=int, default=0, help="instead: a crowd of N per song, every dancer checked")
    parser.add_argument(
        "--seeds", type=int, default=0, help="instead: seeds 0 .. N-1 per song, each song's figures with their spread"
    )
    parser.add_argument(
        "--record", type=record_argument, help="also write the dances' figures as JSON there (make figures)"
    )
    args = parser.parse_args(argv)
    if args.record and args.seeds:
        parser.error("--record: the check over seeds is not recorded (leave out --seeds)")
    if args.seeds < 0:
        parser.error(f"--seeds {args.seeds}: give a number of seeds, 1 or more")
    if args.songs:
        songs = args.songs
    else:
        from tools.checks.check_music import xmoto_tracks

        songs = xmoto_tracks()
    if args.crowd:
        return check_crowds(songs, args.crowd, args.db, args.preset, args.record)
    if args.seeds:
        return check_seeds(songs, args.seeds, args.db, args.preset)
    lag = librosa_click_lag()
    print(f"librosa's beats come {1000 * lag:+.0f} ms after the clicks of click tracks (90, 120, 150 bpm)")
    header = (
        "song          beat sync   BAS   shifted  ratio  cuts/min  skating cm/s  jerk at cuts  beats matched"
        "  | BAS own beats  trackers F  librosa later by  ceiling | essentia: BAS  shifted  F with librosa"
        " | rule: BAS/shifted"
    )
    print(header)
    rows = []
    for song in songs:
        for beat_sync in (True, False):
            try:
                r = measure(song, beat_sync, args.db, args.seed, lag, args.preset)
            except PCDanceError as exc:
                print(f"error: {exc}", file=sys.stderr)
                return 2
            rows.append(r)
            ratio = r["bas"] / max(r["bas_shifted"], 1e-9)
            matched = f"{r['matched']}/{r['music_beats']}" if beat_sync else "-"
            print(
                f"{r['song']:13s} {'on ' if beat_sync else 'off':9s} {r['bas']:6.3f} {r['bas_shifted']:7.3f} "
                f"{ratio:6.2f} {r['cuts_per_min']:8.1f} {r['skating_cm_s']:12.2f} {r['jerk_at_cuts']:12.0f}  "
                f"{matched:>13s}  | {r['bas_own']:13.3f} {r['tracker_f']:11.2f} {r['offset_ms']:11.0f} ms"
                f" {r['ceiling']:.3f}/{r['ceiling_shifted']:.3f}"
                + (
                    f" | {r['bas_essentia']:13.3f} {r['bas_essentia_shifted']:8.3f} {r['essentia_f']:15.2f}"
                    if r["bas_essentia"] is not None
                    else ""
                )
                + _rule_cell(r)
            )
            sys.stdout.flush()
    on = [r for r in rows if r["beat_sync"]]
    print_rule(on)
    passed = [on_the_beat(r) for r in on]
    print(f"beat sync on: {sum(passed)} of {len(on)} songs reach BAS >= 0.30 and >= 2x their shifted score")
    if on and on[0]["bas_essentia"] is not None:
        third = [on_the_beat(r, "bas_essentia") for r in on]
        print(f"  against essentia's beats: {sum(third)} of {len(on)} songs")
    print_ceiling([r["song"] for r in on if not on_the_beat(r, "ceiling")], len(on))
    unlagged = [on_the_beat(r, "bas_unlagged") for r in on]
    print(
        f"  against librosa's beats moved back by its click lag ({1000 * lag:.0f} ms; not the rule, for reading it): "
        f"{sum(unlagged)} of {len(on)} songs ("
        + ", ".join(f"{r['song']} {r['bas_unlagged']:.3f}/{r['bas_unlagged_shifted']:.3f}" for r in on)
        + ")"
    )
    if args.record:
        verdicts = {
            r["song"]: {
                "librosa": on_the_beat(r),
                "essentia": on_the_beat(r, "bas_essentia") if r["bas_essentia"] is not None else None,
                "rule": judged_pass(r),
                "ceiling": on_the_beat(r, "ceiling"),
            }
            for r in on
        }
        write_measurement(
            args.record, {"seed": args.seed, "preset": args.preset, "lag_s": lag, "rows": rows, "verdicts": verdicts}
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
