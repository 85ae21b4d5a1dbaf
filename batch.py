# SPDX-License-Identifier: GPL-3.0-or-later
"""PC-Dance headless: a dance for a song onto an armature, saved, exported and rendered in one command.

    blender -b -c pc_dance --audio SONG [--blend scene.blend] [options]   (Blender 4.2+, installed)
    blender -b scene.blend -P <extension folder>/batch.py -- --audio SONG [options]
    python -m batch --audio SONG [--blend scene.blend] [options]     (bpy module, from the add-on folder)
    python -m batch --build-db OUT.npz FILE... [--mirror]            (a database from motion files)

Options:
  --audio SONG        the music (required, except with --build-db)
  --build-db OUT.npz  instead of a dance: a motion database from the FILES that follow (BVH, FBX, glTF,
                      COLLADA where Blender has it), each read by Blender's own importer; files that
                      fail are listed at the end and the rest still builds. --mirror adds mirror images
  --armature NAME     the armature to dance (default: the active one, else the only one; none: a
                      PC-Dance dancer with a body is created). With --crowd: repeat it, or give a
                      name pattern such as "Dancer*"
  --crowd N           a crowd: N armatures each with its own dance for the song (the matched ones,
                      or N new dancers in formation when the scene has no armature)
  --formation SHAPE   grid (default) or arc, for the dancers --crowd creates
  --unison START-END  with --crowd: song seconds where every dancer dances the first dancer's dance,
                      each from its own place (repeat for more ranges; they replace the scene's)
  --bone-map FILE     the armature's bone map (JSON {canonical joint: bone name}), instead of the one
                      stored on it or detected from its bone names
  --anchors FILE      anchor poses (JSON: scene frames or song times, and pose-bone rotations by bone
                      name, see pcdance_addon/formats/anchor_file.py); they replace the armature's anchors
  --db FILE           motion database (default: the one that ships)
  --seed N            0 (default): the best dance; another seed: a variation near it
  --song-start FRAME  the scene frame the song and the dance start at (default 1); anchors given by
                      song time and unison ranges count from it
  --variation V       how far a seed's dance may stray from the best, 0 to 2 (default 0.25)
  --style STYLE       the style the dance is searched for: music (default: as the music sounds),
                      cha-cha, rumba, tango or waltz
  --preset NAME       weight preset: default (the paper's weights), on-the-beat or varied (see README)
  --leave-out TAGS    sources the dance may not use, by tag or name, comma-separated (the default
                      database's tags: salsa, ballet, modern, folk, animal, novelty); default: novelty,
                      '' keeps every source
  --no-beat-sync      the paper's plain 2-s units instead of the dance warped onto the song's beats
  --no-foot-lock      leave the feet as the material has them instead of held where they land
  --speed-range R     beat sync plays the dance at 1/R to R times its recorded speed, R from 1.05 to 2
                      (default 1.41, the narrowest range from which every tempo can be reached)
  --beat-tracker NAME beatnet (default: licence-clean, CC BY 4.0 weights), madmom (non-commercial
                      models, the separate madmom zip) or librosa; default: the preferences' choice
  --beat-markers      put the song's beats on the timeline as markers "PC-Dance beat N"
  --nla               push the dance into an NLA track named after the song
  --in-place          the dance without ground travel or turning (the action and the BVH), for game engines
  --root-bone         the travel and turning on the rig's root bone, the pelvis in place (the action)
  --key-reduction DEG,CM
                      key each bone only where needed (Bezier), within DEG degrees of rotation and CM
                      of root travel, keeping every beat's and anchor's frame (default: a key on every frame)
  --out OUT.blend     save the scene, the dance and the song strip
  --bvh OUT.bvh       the dance on the canonical skeleton
  --render OUT.mp4    the whole dance, Workbench, with the song muxed in as AAC
  --preview OUT.png   a contact sheet of frames across the dance
  --resolution WxH    size of rendered frames when the scene has no camera (default 640x360)
  --blend IN.blend    (bpy module only) the scene to open first

Progress goes to stderr as a text bar; any failure prints "error: ..." on stderr and exits 2, as
the command line (python -m pcdance_addon) and argparse's own usage errors do. Every
input and output folder is checked and the dance made before the first file is written; the scene
(--out) is saved last.
"""

import argparse
import importlib
import importlib.util
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
EXIT_ERROR = 2  # the exit code of every refused input, in batch, the CLI and argparse alike


def _arguments(argv):
    # Blender passes its own arguments first; ours follow "--".
    if "--" in argv:
        argv = argv[argv.index("--") + 1 :]
    parser = argparse.ArgumentParser(prog="batch.py", description="PC-Dance headless")
    parser.add_argument("--audio")
    parser.add_argument("--build-db", metavar="OUT.npz")
    parser.add_argument("--mirror", action="store_true")
    parser.add_argument("files", nargs="*", help=argparse.SUPPRESS)
    parser.add_argument("--armature", action="append", default=[])
    parser.add_argument("--crowd", type=int, default=0)
    parser.add_argument("--formation", default="grid", choices=("grid", "arc"))
    parser.add_argument("--unison", action="append", default=[], type=parse_unison_range, metavar="START-END")
    parser.add_argument("--bone-map")
    parser.add_argument("--anchors")
    parser.add_argument("--db")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--song-start", type=int, default=None, metavar="FRAME")
    parser.add_argument("--variation", type=float, default=0.25)
    parser.add_argument("--preset", default="default")
    parser.add_argument("--style", default="music")
    parser.add_argument("--leave-out", default="novelty")
    parser.add_argument(
        "--no-beat-sync", action="store_true", help="the paper's plain 2-s units, not warped onto the beat"
    )
    parser.add_argument("--no-foot-lock", action="store_true", help="leave the feet sliding as the material has them")
    parser.add_argument("--speed-range", type=float, default=None)
    parser.add_argument("--beat-tracker", choices=("beatnet", "madmom", "librosa"))
    parser.add_argument("--beat-markers", action="store_true")
    parser.add_argument("--nla", action="store_true")
    parser.add_argument("--key-reduction", type=_key_tolerance, default=None, metavar="DEG,CM")
    root_motion = parser.add_mutually_exclusive_group()
    root_motion.add_argument("--in-place", action="store_true")
    root_motion.add_argument("--root-bone", action="store_true")
    parser.add_argument(
        "--rig-controls", choices=("fk", "ik", "both"), default="fk", help="a Rigify rig's controls to key"
    )
    parser.add_argument("--out")
    parser.add_argument("--bvh")
    parser.add_argument("--render")
    parser.add_argument("--preview")
    parser.add_argument("--resolution", default="640x360", type=_resolution)
    parser.add_argument("--blend")
    return parser.parse_args(argv)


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


def parse_unison_range(text: str) -> tuple[float, float]:
    """``START-END`` in song seconds as (start, end); argparse.ArgumentTypeError saying what is wrong."""
    try:
        start, end = (float(v) for v in text.split("-"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not START-END in song seconds, e.g. 4-8") from None
    if not end > start:
        raise argparse.ArgumentTypeError(f"'{text}': the range ends before it starts")
    return start, end


def dancer_bvh_path(base: Path, k: int, dancers: int) -> Path:
    """Where dancer ``k`` (from 0) of ``dancers`` goes for ``--bvh base``: the file itself for one
    dancer; for a crowd each its own, dance_1.bvh, dance_2.bvh, ..."""
    return base if dancers == 1 else base.with_name(f"{base.stem}_{k + 1}{base.suffix}")


def load_addon():
    """The PC-Dance package this file belongs to, registered: the installed extension when Blender
    knows it, else this folder loaded as a package (a source checkout under the bpy module)."""
    import addon_utils

    for module in addon_utils.modules():
        if Path(module.__file__).resolve().parent == HERE:
            addon_utils.enable(module.__name__, default_set=False)
            return sys.modules[module.__name__]
    name = "pc_dance"
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, HERE / "__init__.py", submodule_search_locations=[str(HERE)])
    package = importlib.util.module_from_spec(spec)
    sys.modules[name] = package
    spec.loader.exec_module(package)
    package.register()
    return package


def _choose_armature(bpy, names):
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
    import bpy

    args = _arguments(argv)
    started = time.perf_counter()
    addon = load_addon()
    pkg = addon.__name__
    errors = importlib.import_module(f"{pkg}.pcdance_addon.errors")
    cli = importlib.import_module(f"{pkg}.pcdance_addon.__main__")
    generate_ops = importlib.import_module(f"{pkg}.operators.generate_ops")
    song_ops = importlib.import_module(f"{pkg}.operators.song_ops")
    if args.build_db:
        return build_database(bpy, pkg, args, started)
    if not args.audio:
        print("error: --audio SONG is required (or --build-db OUT.npz FILES...)", file=sys.stderr)
        return EXIT_ERROR
    if args.files:
        print(f"error: {args.files[0]}: files are only for --build-db", file=sys.stderr)
        return EXIT_ERROR
    try:
        files = importlib.import_module(f"{pkg}.pcdance_addon.files")
        for flag in ("out", "bvh", "render", "preview"):
            value = getattr(args, flag)
            if value:
                files.check_output(Path(value).resolve(), f"--{flag}")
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
            rigs, created = _crowd_armatures(bpy, args.armature, args.crowd)
        else:
            rigs = [_choose_armature(bpy, args.armature)]
        obj = rigs[0]
        context.view_layer.objects.active = obj
        for rig in rigs:
            if args.bone_map:
                rig_binding = importlib.import_module(f"{pkg}.scene.rig_binding")
                try:
                    rig_binding.store_map(rig, rig_binding.load_map_file(Path(args.bone_map).resolve(), rig))
                except rig_binding.RigError as exc:
                    raise ValueError(f"--bone-map {args.bone_map}: {exc}") from None
            if args.anchors:
                anchor_file = importlib.import_module(f"{pkg}.pcdance_addon.formats.anchor_file")
                timeline = importlib.import_module(f"{pkg}.scene.timeline")
                start = timeline.song_start(context.scene)
                _load_anchors(anchor_file, args.anchors, rig, timeline.scene_fps(context.scene), start)
        if args.beat_tracker:
            beats = importlib.import_module(f"{pkg}.pcdance_addon.music.beats")
            beats.check_tracker(args.beat_tracker)
            importlib.import_module(f"{pkg}.scene.tracker_choice").use_tracker_for_session(args.beat_tracker)
        settings = context.scene.pcdance
        settings.song = str(song)
        if settings.song_error:
            raise ValueError(settings.song_error)
        print(f"PC-Dance: beats by {settings.song_tracker}", file=sys.stderr)
        if settings.song_style:
            print(f"PC-Dance: {settings.song_style}, of the training data's 4 ballroom styles", file=sys.stderr)
        settings.database = str(Path(args.db).resolve()) if args.db else ""
        if args.seed < 0:
            raise ValueError(f"--seed {args.seed}: must be 0 (the best dance) or more")
        settings.seed = args.seed
        if not 0.0 <= args.variation <= 2.0:
            raise ValueError(f"--variation {args.variation}: must be between 0 and 2")
        settings.variation = args.variation
        presets = importlib.import_module(f"{pkg}.pcdance_addon.synthesis.presets").PRESETS
        if args.preset not in presets:
            raise ValueError(f"--preset {args.preset}: not a preset (choose from {', '.join(presets)})")
        settings.preset = args.preset
        # The scene's enum would raise a bare TypeError on an unknown name: the core's rule names it first.
        importlib.import_module(f"{pkg}.pcdance_addon.synthesis.song_style").check_style_choice(args.style)
        settings.dance_style = args.style
        settings.leave_out = args.leave_out
        settings.beat_sync = not args.no_beat_sync
        settings.foot_lock = not args.no_foot_lock
        if args.speed_range is not None:
            # The scene's property would clamp a value outside its range without a word: the core's
            # rule refuses it first, by name.
            synthesize = importlib.import_module(f"{pkg}.pcdance_addon.synthesis.synthesize")
            synthesize.SynthesisSettings(rate_limit=args.speed_range).check()
            settings.speed_range = args.speed_range
        settings.beat_markers, settings.push_to_nla = args.beat_markers, args.nla
        settings.root_motion = "IN_PLACE" if args.in_place else "ROOT_BONE" if args.root_bone else "TRAVEL"
        settings.rig_controls = args.rig_controls.upper()
        if args.key_reduction is not None:
            # Refused by the core's rule before the scene's property could clamp a negative one to 0.
            tolerance = importlib.import_module(f"{pkg}.pcdance_addon.rig.key_reduction").KeyTolerance(
                *args.key_reduction
            )
            tolerance.check()
            settings.key_reduction = True
            settings.key_angle_tolerance, settings.key_distance_tolerance = args.key_reduction
        settings.song_to_sequencer = False  # placed below in any case, replacing an earlier song's strip
        settings.scene_timing = "ALWAYS"  # a render covers the whole dance, whatever range the file had
        if args.unison:
            _set_unison(pkg, context.scene, args.unison)
        if args.crowd:
            dances, db, report = _crowd(bpy, pkg, rigs, created, args.formation, cli._progress_bar(), started)
        else:
            request = generate_ops.gather(context)
            print(f"PC-Dance: {song.name} onto '{obj.name}'", file=sys.stderr)
            dance, db = generate_ops.run_core(request, progress=cli._progress_bar())
            report = generate_ops.apply_result(context, request, dance, time.perf_counter() - started)
            dances = [dance]
        print(f"PC-Dance: {report}", file=sys.stderr)
        if song_ops.add_song_strip(context.scene, str(song)) is None:
            print(f"warning: {song_ops.NO_AUDIO}; the dance is written without it", file=sys.stderr)
        _outputs(bpy, args, pkg, context.scene, rigs, dances, db)
    except (errors.PCDanceError, ValueError, RuntimeError, OSError, generate_ops.UserError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_ERROR
    print(f"PC-Dance: done in {time.perf_counter() - started:.1f} s", file=sys.stderr)
    return 0


def build_database(bpy, pkg, args, started) -> int:
    """--build-db: every file through Blender's importer, sampled, mapped and built into one database.

    A file that fails to import or map is listed at the end and the rest still builds; with none
    left, nothing is written and the exit code is 2.
    """
    errors = importlib.import_module(f"{pkg}.pcdance_addon.errors")
    files = importlib.import_module(f"{pkg}.pcdance_addon.files")
    sampling = importlib.import_module(f"{pkg}.scene.armature_sampling")
    database_ops = importlib.import_module(f"{pkg}.operators.database_ops")
    canonicalize = importlib.import_module(f"{pkg}.pcdance_addon.rig.canonicalize").canonicalize
    progress = importlib.import_module(f"{pkg}.pcdance_addon.__main__")._progress_bar()
    try:
        out = files.check_output(Path(args.build_db).resolve(), "--build-db")
        if out.suffix != ".npz":
            raise ValueError(f"--build-db {args.build_db}: the database file must end in .npz")
        if not args.files:
            raise ValueError("--build-db: give the motion files to build from")
    except (errors.PCDanceError, ValueError) as exc:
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
            with sampling.imported_motion(path) as (obj, action, fps):
                source = sampling.sample_action(scene, obj, action, fps)
            source.path = path
            clip = canonicalize(source)  # maps, or says why not, before the build
            if clip.motion.duration < 2.0:
                raise ValueError(f"{name}: {clip.motion.duration:.1f} s of motion, shorter than one 2-s unit")
            sources.append(source)
        except (errors.PCDanceError, ValueError, RuntimeError, OSError) as exc:
            failed.append(str(exc))
        progress("import", (k + 1) / len(args.files))
    if not sources:
        print("error: no file could be read:\n  " + "\n  ".join(failed), file=sys.stderr)
        return EXIT_ERROR
    try:
        text = database_ops.build_and_save(
            bpy.context, sources, str(out), lambda f: progress("build", f), mirror=args.mirror
        )
    except (errors.PCDanceError, ValueError, RuntimeError, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_ERROR
    print(f"PC-Dance: {out}: {text}, in {time.perf_counter() - started:.1f} s", file=sys.stderr)
    if failed:
        print(f"PC-Dance: {len(failed)} file(s) left out:\n  " + "\n  ".join(failed), file=sys.stderr)
    return 0


def _crowd_armatures(bpy, patterns, count: int):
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


def _crowd(bpy, pkg, rigs, created: bool, shape: str, progress, started):
    """Every armature's dance from one analysis; new dancers placed in formation. (dances, db, report)"""
    generate_ops = importlib.import_module(f"{pkg}.operators.generate_ops")
    crowd_ops = importlib.import_module(f"{pkg}.operators.crowd_ops")
    crowd_core = importlib.import_module(f"{pkg}.pcdance_addon.synthesis.crowd")
    context = bpy.context
    crowd = crowd_ops.CrowdRequest(
        [generate_ops.gather(context, rig) for rig in rigs], crowd_ops.unison_of(context.scene)
    )
    print(f"PC-Dance: a crowd of {len(rigs)} for {Path(crowd.song).name}", file=sys.stderr)
    result = crowd_ops.run_crowd(crowd, progress=progress)
    report = crowd_ops.apply_crowd(context, crowd, result, time.perf_counter() - started)
    if created:
        tracks = [crowd_core.root_track(d) for d in result.dances]
        slots = crowd_core.formation(tracks, shape)
        for rig, slot, dance in zip(rigs, slots, result.dances, strict=True):
            start = dance.result.motion.root_pos[0]
            # Canonical (x, z) on the floor is Blender's (x, -y): the root starts on its slot.
            rig.location = (float(slot[0] - start[0]), float(-(slot[1] - start[2])), 0.0)
        report += f"; placed on a {shape}, no two roots closer than {crowd_core.closest_approach(tracks, slots):.2f} m"
    return result.dances, result.db, report


def _set_unison(pkg, scene, ranges):
    """Replace the scene's unison ranges with ``ranges`` (song seconds), as scene frames."""
    timing = importlib.import_module(f"{pkg}.pcdance_addon.timing")
    timeline = importlib.import_module(f"{pkg}.scene.timeline")
    fps, first = timeline.scene_fps(scene), timeline.song_start(scene)
    scene.pcdance.unison_ranges.clear()
    for start, end in ranges:
        item = scene.pcdance.unison_ranges.add()
        item.start, item.end = timing.song_frame(start, fps, first), timing.song_frame(end, fps, first)


def _load_anchors(anchor_file, path, obj, fps, start):
    """Replace the armature's anchors with those of the file (checked against its bones first).

    An anchor given by time goes onto the scene frame nearest to it, since the armature keeps frames.
    """
    anchors = anchor_file.load_anchor_file(path, [b.name for b in obj.data.bones])
    obj.pcdance_anchors.clear()
    for anchor in anchors:
        item = obj.pcdance_anchors.add()
        item.frame, item.enabled = anchor.scene_frame(fps, start), anchor.enabled
        for pose_bone in obj.pose.bones:
            bone = item.bones.add()
            bone.name = pose_bone.name
            bone.rotation = anchor.bones.get(pose_bone.name, (1.0, 0.0, 0.0, 0.0))


def _outputs(bpy, args, pkg, scene, rigs, dances, db):
    import numpy as np

    obj = rigs[0]
    preview = importlib.import_module(f"{pkg}.scene.preview")
    generate_ops = importlib.import_module(f"{pkg}.operators.generate_ops")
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


def main() -> None:
    code = run(sys.argv[1:])
    exit_past_bpy_42_teardown(code)
    sys.exit(code)


def exit_past_bpy_42_teardown(code: int) -> None:
    """End the process now with ``code`` under the bpy module of Blender 4.2 and 4.3.

    That module crashes (SIGSEGV) while Python shuts down once any property with a Python callback
    has been registered, even after it is unregistered, so the exit code of finished work would be
    lost. Every output is already written and flushed (atomic writes fsync) when this is called.
    Blender itself (``blender -b -P``), 4.4 and later are left to exit normally.
    """
    import os

    import bpy

    if not bpy.app.binary_path and bpy.app.version < (4, 4, 0):
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)


if __name__ == "__main__":
    main()
