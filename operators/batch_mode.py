# SPDX-License-Identifier: GPL-3.0-or-later
"""Batch mode: a dance for a song onto an armature, saved, exported and rendered in one command, or a
motion database from motion files. ``batch.py`` (and ``blender -b -c pc_dance``) loads the add-on
and runs :func:`run`; ``python batch.py --help`` lists the options.

Every input and output folder is checked and the dance made before the first file is written; the
scene (--out) is saved last. Any failure prints "error: ..." on stderr and exits 2, as the core's
command line (``python -m pcdance_addon``) and argparse's own usage errors do.
"""

import argparse
import sys
import time
from pathlib import Path

import bpy

from ..pcdance_addon.command_line import (
    EXIT_ERROR,
    add_dance_options,
    add_mirror_option,
    dance_settings,
    dancer_bvh_path,
    parse_unison_range,
    progress_bar,
)
from ..pcdance_addon.errors import PCDanceError
from ..pcdance_addon.files import check_output
from ..pcdance_addon.formats.anchor_file import load_anchor_file
from ..pcdance_addon.rig.canonicalize import canonicalize
from ..pcdance_addon.rig.key_reduction import KeyTolerance
from ..pcdance_addon.synthesis.crowd import dances as crowd_dances
from ..pcdance_addon.timing import song_frame
from ..scene import armature_sampling, preview, rig_binding, timeline
from ..scene.tracker_choice import use_tracker_for_session
from . import crowd_ops, database_ops, generate_ops, song_ops


def arguments(argv):
    # Blender passes its own arguments first; ours follow "--".
    if "--" in argv:
        argv = argv[argv.index("--") + 1 :]
    return parser().parse_args(argv)


def parser() -> argparse.ArgumentParser:
    """Batch mode's options: the dance's (pcdance_addon/command_line.py, as the core's command line
    has them) and the scene's, the outputs' and the database build's."""
    found = argparse.ArgumentParser(
        prog="batch.py",
        description="PC-Dance headless: a dance for a song onto an armature, saved, exported and rendered in one "
        "command; or, with --build-db, a motion database from motion files",
        epilog="Any failure prints 'error: ...' on stderr and exits 2. Every input and output folder is checked "
        "and the dance made before the first file is written; the scene (--out) is saved last.",
    )
    add_dance_options(found, audio_required=False, tracker_default=None)
    found.add_argument(
        "--armature",
        action="append",
        default=[],
        metavar="NAME",
        help="the armature to dance (default: the active one, else the only one; none: a PC-Dance dancer with a "
        "body is created). With --crowd: repeat it, or give a name pattern such as 'Dancer*'",
    )
    found.add_argument(
        "--crowd",
        type=int,
        default=0,
        metavar="N",
        help="a crowd: N armatures each with its own dance for the song (the matched ones, or N new dancers "
        "in formation when the scene has no armature)",
    )
    found.add_argument(
        "--formation", default="grid", choices=("grid", "arc"), help="how --crowd places the dancers it creates"
    )
    found.add_argument(
        "--unison",
        action="append",
        default=[],
        type=parse_unison_range,
        metavar="START-END",
        help="with --crowd: song seconds where every dancer dances the first dancer's dance, each from its own "
        "place (repeat for more ranges; they replace the scene's)",
    )
    found.add_argument(
        "--bone-map",
        metavar="FILE",
        help="the armature's bone map (JSON {canonical joint: bone name}), instead of the one stored on it or "
        "detected from its bone names",
    )
    found.add_argument(
        "--song-start",
        type=int,
        default=None,
        metavar="FRAME",
        help="the scene frame the song and the dance start at (default 1); anchors given by song time and "
        "unison ranges count from it",
    )
    found.add_argument("--beat-markers", action="store_true", help="put the song's beats on the timeline as markers")
    found.add_argument("--nla", action="store_true", help="push the dance into an NLA track named after the song")
    found.add_argument(
        "--key-reduction",
        type=_key_tolerance,
        default=None,
        metavar="DEG,CM",
        help="key each bone only where needed (Bezier), within DEG degrees of rotation and CM of root travel, "
        "keeping every beat's and anchor's frame (default: a key on every frame)",
    )
    root_motion = found.add_mutually_exclusive_group()
    root_motion.add_argument(
        "--in-place", action="store_true", help="the dance without ground travel or turning, for game engines"
    )
    root_motion.add_argument(
        "--root-bone", action="store_true", help="the travel and turning on the rig's root bone, the pelvis in place"
    )
    found.add_argument(
        "--rig-controls", choices=("fk", "ik", "both"), default="fk", help="a Rigify rig's controls to key"
    )
    found.add_argument("--out", metavar="OUT.blend", help="save the scene, the dance and the song strip")
    found.add_argument("--bvh", metavar="OUT.bvh", help="the dance on the canonical skeleton")
    found.add_argument("--render", metavar="OUT.mp4", help="the whole dance, Workbench, with the song muxed in as AAC")
    found.add_argument("--preview", metavar="OUT.png", help="a contact sheet of frames across the dance")
    found.add_argument(
        "--resolution",
        default="640x360",
        type=_resolution,
        metavar="WxH",
        help="size of rendered frames when the scene has no camera (default 640x360)",
    )
    found.add_argument("--blend", metavar="IN.blend", help="(bpy module only) the scene to open first")
    found.add_argument(
        "--build-db",
        metavar="OUT.npz",
        help="instead of a dance: a motion database from the FILES that follow (BVH, FBX, glTF, COLLADA where "
        "Blender has it), each read by Blender's own importer; files that fail are listed and the rest builds",
    )
    add_mirror_option(found)
    found.add_argument("files", nargs="*", help=argparse.SUPPRESS)
    return found


def _resolution(text: str) -> tuple[int, int]:
    try:
        width, height = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not WIDTHxHEIGHT, e.g. 640x360") from None
    if not (16 <= width <= 8192 and 16 <= height <= 8192):
        raise argparse.ArgumentTypeError(f"'{text}': width and height must be 16 to 8192 pixels")
    return width, height


def _key_tolerance(text: str) -> tuple[float, float]:
    """``DEG,CM`` as two numbers; the core's KeyTolerance.check refuses a negative one by name."""
    try:
        angle, distance = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"'{text}' is not DEG,CM, e.g. 1,1 (degrees of rotation, cm of travel)"
        ) from None
    return angle, distance


def _choose_armature(names):
    """The armature to dance, by name, active or only one; a new dancer when the scene has none."""
    context = bpy.context
    if len(names) > 1:
        raise ValueError(f"--armature given {len(names)} times: a crowd needs --crowd N")
    name = names[0] if names else None
    if name:
        obj = bpy.data.objects.get(name)
        if obj is None or obj.type != "ARMATURE":
            raise ValueError(f"--armature {name}: the scene has no armature of that name")
        return obj
    active = context.view_layer.objects.active
    if active is not None and active.type == "ARMATURE":
        return active
    rigs = [o for o in context.scene.objects if o.type == "ARMATURE"]
    if len(rigs) == 1:
        return rigs[0]
    if len(rigs) > 1:
        raise ValueError(f"the scene has {len(rigs)} armatures: choose one with --armature")
    if bpy.ops.pcdance.create_dancer() != {"FINISHED"}:
        raise ValueError("could not create a dancer")
    return context.active_object


def run(argv) -> int:
    """Batch mode with the command line ``argv`` (Blender's own arguments before a "--" are
    skipped), in the add-on as registered; the exit code: 0, or EXIT_ERROR with the reason on stderr."""
    try:
        args = arguments(argv)
    except SystemExit as stop:
        # argparse's usage error (its message is on stderr already) or --help: an exit code, not an
        # exception, so the caller can end the process its own way (the bpy module of 4.2 crashes if
        # Python shuts down by SystemExit after the add-on registered its properties).
        return 0 if stop.code in (0, None) else EXIT_ERROR
    started = time.perf_counter()
    if args.build_db:
        return build_database(args, started)
    if not args.audio:
        print("error: --audio SONG is required (or --build-db OUT.npz FILES...)", file=sys.stderr)
        return EXIT_ERROR
    if args.files:
        print(f"error: {args.files[0]}: files are only for --build-db", file=sys.stderr)
        return EXIT_ERROR
    try:
        # The dance's options by the core's own rules, before any work (the scene's properties would
        # clamp a value outside their range without a word).
        dance_settings(args)
        for flag in ("out", "bvh", "render", "preview"):
            value = getattr(args, flag)
            if value:
                check_output(Path(value).resolve(), f"--{flag}")
        if args.blend and not Path(args.blend).is_file():
            raise ValueError(f"--blend {args.blend}: file not found")
        if args.blend:
            bpy.ops.wm.open_mainfile(filepath=str(Path(args.blend).resolve()))
        elif not bpy.data.filepath:
            # No scene given: start from an empty one, not the startup file's cube, camera and light.
            bpy.ops.wm.read_homefile(use_empty=True)
        song = Path(args.audio).resolve()
        if not song.is_file():
            raise ValueError(f"--audio {args.audio}: file not found")
        context = bpy.context
        if context.mode != "OBJECT":
            bpy.ops.object.mode_set(mode="OBJECT")
        if args.crowd < 0 or args.crowd == 1:
            raise ValueError(f"--crowd {args.crowd}: a crowd is 2 dancers or more")
        if args.unison and not args.crowd:
            raise ValueError("--unison is for a crowd: give --crowd N too")
        created = False
        if args.song_start is not None:
            if args.song_start < 0:
                raise ValueError(f"--song-start {args.song_start}: must be a frame, 0 or later")
            context.scene.pcdance.song_start_frame = args.song_start  # before anchors and unison count from it
        if args.crowd:
            rigs, created = _crowd_armatures(args.armature, args.crowd)
        else:
            rigs = [_choose_armature(args.armature)]
        obj = rigs[0]
        context.view_layer.objects.active = obj
        for rig in rigs:
            if args.bone_map:
                try:
                    rig_binding.store_map(rig, rig_binding.load_map_file(Path(args.bone_map).resolve(), rig))
                except rig_binding.RigError as exc:
                    raise ValueError(f"--bone-map {args.bone_map}: {exc}") from None
            if args.anchors:
                start = timeline.song_start(context.scene)
                _load_anchors(args.anchors, rig, timeline.scene_fps(context.scene), start)
        if args.beat_tracker:
            use_tracker_for_session(args.beat_tracker)
        settings = context.scene.pcdance
        settings.song = str(song)
        if settings.song_error:
            raise ValueError(settings.song_error)
        print(f"PC-Dance: beats by {settings.song_tracker}", file=sys.stderr)
        if settings.song_style:
            print(f"PC-Dance: {settings.song_style}, of the training data's 4 ballroom styles", file=sys.stderr)
        settings.database = str(Path(args.db).resolve()) if args.db else ""
        settings.seed, settings.variation = args.seed, args.variation
        settings.preset = args.preset  # sets the weights, as the panel's preset menu does
        settings.dance_style, settings.leave_out = args.style, args.leave_out
        settings.beat_grid = args.beat_grid
        settings.beat_sync, settings.foot_lock = not args.no_beat_sync, not args.no_foot_lock
        if args.speed_range is not None:
            settings.speed_range = args.speed_range
        settings.beat_markers, settings.push_to_nla = args.beat_markers, args.nla
        settings.root_motion = "IN_PLACE" if args.in_place else "ROOT_BONE" if args.root_bone else "TRAVEL"
        settings.rig_controls = args.rig_controls.upper()
        if args.key_reduction is not None:
            # Refused by the core's rule before the scene's property could clamp a negative one to 0.
            KeyTolerance(*args.key_reduction).check()
            settings.key_reduction = True
            settings.key_angle_tolerance, settings.key_distance_tolerance = args.key_reduction
        settings.song_to_sequencer = False  # placed below in any case, replacing an earlier song's strip
        settings.scene_timing = "ALWAYS"  # a render covers the whole dance, whatever range the file had
        if args.unison:
            _set_unison(context.scene, args.unison)
        if args.crowd:
            dances, db, report = _crowd(rigs, created, args.formation, progress_bar(), started)
        else:
            request = generate_ops.gather(context)
            print(f"PC-Dance: {song.name} onto '{obj.name}'", file=sys.stderr)
            dance, db = generate_ops.run_core(request, progress=progress_bar())
            report = generate_ops.apply_result(context, request, dance, time.perf_counter() - started)
            dances = [dance]
        print(f"PC-Dance: {report}", file=sys.stderr)
        if song_ops.add_song_strip(context.scene, str(song)) is None:
            print(f"warning: {song_ops.NO_AUDIO}; the dance is written without it", file=sys.stderr)
        _outputs(args, context.scene, rigs, dances, db)
    except (PCDanceError, ValueError, RuntimeError, OSError, generate_ops.UserError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_ERROR
    print(f"PC-Dance: done in {time.perf_counter() - started:.1f} s", file=sys.stderr)
    return 0


def build_database(args, started) -> int:
    """--build-db: every file through Blender's importer, sampled, mapped and built into one database.

    A file that fails to import or map is listed at the end and the rest still builds; with none
    left, nothing is written and the exit code is 2.
    """
    progress = progress_bar()
    try:
        out = check_output(Path(args.build_db).resolve(), "--build-db")
        if out.suffix != ".npz":
            raise ValueError(f"--build-db {args.build_db}: the database file must end in .npz")
        if not args.files:
            raise ValueError("--build-db: give the motion files to build from")
    except (PCDanceError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_ERROR
    if not bpy.data.filepath:
        bpy.ops.wm.read_homefile(use_empty=True)
    scene, sources, failed = bpy.context.scene, [], []
    for k, name in enumerate(args.files):
        path = str(Path(name).resolve())
        try:
            if Path(path).is_dir():
                raise ValueError(f"{name}: is a folder, not a motion file")
            if not Path(path).is_file():
                raise ValueError(f"{name}: file not found")
            with armature_sampling.imported_motion(path) as (obj, action, fps):
                source = armature_sampling.sample_action(scene, obj, action, fps)
            source.path = path
            clip = canonicalize(source)  # maps, or says why not, before the build
            if clip.motion.duration < 2.0:
                raise ValueError(f"{name}: {clip.motion.duration:.1f} s of motion, shorter than one 2-s unit")
            sources.append(source)
        except (PCDanceError, ValueError, RuntimeError, OSError) as exc:
            failed.append(str(exc))
        progress("import", (k + 1) / len(args.files))
    if not sources:
        print("error: no file could be read:\n  " + "\n  ".join(failed), file=sys.stderr)
        return EXIT_ERROR
    try:
        text = database_ops.build_and_save(
            bpy.context, sources, str(out), lambda f: progress("build", f), mirror=args.mirror
        )
    except (PCDanceError, ValueError, RuntimeError, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_ERROR
    print(f"PC-Dance: {out}: {text}, in {time.perf_counter() - started:.1f} s", file=sys.stderr)
    if failed:
        print(f"PC-Dance: {len(failed)} file(s) left out:\n  " + "\n  ".join(failed), file=sys.stderr)
    return 0


def _crowd_armatures(patterns, count: int):
    """(armatures, created): those the --armature names or patterns match, else all of the scene's;
    ``count`` new PC-Dance dancers when the scene has none."""
    import fnmatch

    rigs = [o for o in bpy.context.scene.objects if o.type == "ARMATURE"]
    if patterns:
        rigs = [o for o in rigs if any(fnmatch.fnmatchcase(o.name, p) for p in patterns)]
        if not rigs:
            raise ValueError(f"--armature {' '.join(patterns)}: no armature of the scene matches")
    if rigs:
        if len(rigs) != count:
            names = ", ".join(o.name for o in rigs)
            raise ValueError(f"--crowd {count}: the scene has {len(rigs)} matching armatures ({names})")
        return sorted(rigs, key=lambda o: o.name), False
    made = []
    for k in range(count):
        if bpy.ops.pcdance.create_dancer() != {"FINISHED"}:
            raise ValueError("could not create a dancer")
        obj = bpy.context.active_object
        obj.name = f"PC-Dance Dancer {k + 1}"
        made.append(obj)
    return made, True


def _crowd(rigs, created: bool, shape: str, progress, started):
    """Every armature's dance from one analysis; new dancers placed in formation. (dances, db, report)"""
    context = bpy.context
    crowd = crowd_ops.CrowdRequest(
        [generate_ops.gather(context, rig) for rig in rigs], crowd_ops.unison_of(context.scene)
    )
    print(f"PC-Dance: a crowd of {len(rigs)} for {Path(crowd.song).name}", file=sys.stderr)
    result = crowd_ops.run_crowd(crowd, progress=progress)
    report = crowd_ops.apply_crowd(context, crowd, result, time.perf_counter() - started)
    if created:
        tracks = [crowd_dances.root_track(d) for d in result.dances]
        slots = crowd_dances.formation(tracks, shape)
        for rig, slot, dance in zip(rigs, slots, result.dances, strict=True):
            start = dance.result.motion.root_pos[0]
            # Canonical (x, z) on the floor is Blender's (x, -y): the root starts on its slot.
            rig.location = (float(slot[0] - start[0]), float(-(slot[1] - start[2])), 0.0)
        report += (
            f"; placed on a {shape}, no two roots closer than {crowd_dances.closest_approach(tracks, slots):.2f} m"
        )
    return result.dances, result.db, report


def _set_unison(scene, ranges):
    """Replace the scene's unison ranges with ``ranges`` (song seconds), as scene frames."""
    fps, first = timeline.scene_fps(scene), timeline.song_start(scene)
    scene.pcdance.unison_ranges.clear()
    for start, end in ranges:
        item = scene.pcdance.unison_ranges.add()
        item.start, item.end = song_frame(start, fps, first), song_frame(end, fps, first)


def _load_anchors(path, obj, fps, start):
    """Replace the armature's anchors with those of the file (checked against its bones first).

    An anchor given by time goes onto the scene frame nearest to it, since the armature keeps frames.
    """
    anchors = load_anchor_file(path, [b.name for b in obj.data.bones])
    obj.pcdance_anchors.clear()
    for anchor in anchors:
        item = obj.pcdance_anchors.add()
        item.frame, item.enabled = anchor.scene_frame(fps, start), anchor.enabled
        for pose_bone in obj.pose.bones:
            bone = item.bones.add()
            bone.name = pose_bone.name
            bone.rotation = anchor.bones.get(pose_bone.name, (1.0, 0.0, 0.0, 0.0))


def _outputs(args, scene, rigs, dances, db):
    import numpy as np

    obj = rigs[0]
    if args.bvh:
        base = Path(args.bvh).resolve()
        for k, dance in enumerate(dances):
            motion = generate_ops.delivered_motion(scene.pcdance, dance.result.motion)
            out, summary = dance.write(db, dancer_bvh_path(base, k, len(dances)), motion)
            print(f"PC-Dance: BVH -> {out}, its path -> {summary}", file=sys.stderr)
    if args.render or args.preview:
        preview.ensure_camera(scene, obj, args.resolution)
        preview.use_workbench(scene)
    if args.preview:
        frames = [int(f) for f in np.linspace(scene.frame_start, scene.frame_end, 8).round()]
        out = preview.render_contact_sheet(scene, frames, Path(args.preview).resolve())
        print(f"PC-Dance: contact sheet of frames {frames} -> {out}", file=sys.stderr)
    if args.render:
        print(f"PC-Dance: video -> {preview.render_video(scene, Path(args.render).resolve())}", file=sys.stderr)
    if args.out:
        out = Path(args.out).resolve()
        bpy.ops.wm.save_as_mainfile(filepath=str(out))
        print(f"PC-Dance: scene -> {out}", file=sys.stderr)
