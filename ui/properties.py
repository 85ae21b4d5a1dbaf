# SPDX-License-Identifier: GPL-3.0-or-later
"""The add-on's data: scene settings at ``scene.pcdance`` (Rigify's pattern) and anchors on armatures.

Anchors and the bone map live on the armature object (``object.pcdance_anchors``,
``object.pcdance_bone_map``), so they are saved with the rig and travel with it between files. An
anchor stores the pose as the bones' own rotations, by bone name.
"""

import bpy

from ..pcdance_addon.command_line import leave_out_tags
from ..pcdance_addon.music.beat_grid import BEAT_GRIDS
from ..pcdance_addon.rig.key_reduction import KeyTolerance
from ..pcdance_addon.synthesis.settings import BOUNDS, CostWeights, SearchWeights, SynthesisSettings, default_of

KEYS = KeyTolerance()  # Key Reduction's defaults, defined once in the core


# Each property built on a core setting, by the setting's path in SynthesisSettings: its default,
# min and max are the core's (synthesis/settings.py), and synthesis_settings() hands it back there.
PROPERTY_SETTINGS = {
    "seed": "seed",
    "variation": "variation",
    "speed_range": "rate_limit",
    "theta": "theta",
    "general_fraction": "general_fraction",
    "delta": "delta",
    "lambda_style": "cost.lambda1",
    "lambda_rhythm": "cost.lambda2",
    "lambda_carry": "search.lambda3",
    "lambda_transition": "search.lambda4",
    "lambda_consistency": "cost.lambda5",
    "lambda_range": "search.lambda6",
    "lambda_repetition": "search.lambda7",
    "repetition_alpha": "search.alpha",
    "repetition_window": "search.window",
    "mirror_repeat": "search.mirror_repeat",
    "song_repeat": "search.song_repeat",
    "lambda_stretch": "cost.lambda8",
    "stretch_beta": "cost.beta",
    "lambda_anchor": "cost.lambda9",
    "lambda_tempo": "cost.tempo",
    "lambda_energy": "cost.energy",
    "blend_frames": "blend_frames",
    "alternative": "alternative",
}


def _core_limits(prop: str) -> dict:
    """Property ``prop``'s default, min and max: those of its core setting (PROPERTY_SETTINGS), so the
    panel offers exactly what the core accepts."""
    path = PROPERTY_SETTINGS[prop]
    default, bound = default_of(path), BOUNDS[path]
    kind = type(default)
    limits = {"default": default, "min": kind(bound.low)}
    if bound.high != float("inf"):
        limits["max"] = kind(bound.high)
    return limits


# The Advanced panel's weights, in the order it shows them, and what a user preset saves: those and
# the material settings (not the seed or the alternative: each take's own choice).
ADVANCED_WEIGHTS = (
    "lambda_consistency",
    "lambda_style",
    "lambda_rhythm",
    "lambda_tempo",
    "lambda_energy",
    "lambda_transition",
    "lambda_carry",
    "lambda_range",
    "lambda_repetition",
    "repetition_alpha",
    "repetition_window",
    "mirror_repeat",
    "song_repeat",
    "lambda_stretch",
    "stretch_beta",
    "lambda_anchor",
)
PRESET_SETTINGS = ("variation", "theta", "general_fraction", "delta", "blend_frames", "speed_range", *ADVANCED_WEIGHTS)
PRESET_SUBDIR = "pc_dance"  # the user's presets: Blender's scripts/presets/pc_dance


def _song_changed(self, context):
    """Choosing a song analyses it, so its duration, tempo and beats show in the panel.

    In the UI the analysis runs on a worker and control returns at once; in background mode it
    runs here. The core remembers it, so Generate does not decode the song again (and waits for a
    running analysis rather than starting a second).
    """
    from ..scene import song_analysis

    self.song_strip = ""  # a song chosen by hand is no longer the strip's (Use Active Sound Strip sets it after)
    if song_analysis.analyse_on_worker():
        song_analysis.start_song_analysis(context.scene)
    else:
        song_analysis.refresh_song_info(self)


def _anchors_changed(self, context):
    from ..scene.anchors import sync_markers

    sync_markers(context.scene, context.active_object)


class PCDanceBoneMapItem(bpy.types.PropertyGroup):
    """One canonical joint (``name``) and the armature bone that plays it."""

    bone: bpy.props.StringProperty(
        name="Bone", description="The armature's bone for this joint; empty when the rig has none"
    )


class PCDanceAnchorBone(bpy.types.PropertyGroup):
    """One bone's rotation in an anchor pose (``name`` is the bone's name)."""

    rotation: bpy.props.FloatVectorProperty(name="Rotation", size=4, subtype="QUATERNION", default=(1.0, 0.0, 0.0, 0.0))


class PCDanceAnchor(bpy.types.PropertyGroup):
    """A pose the dance must pass through at a frame."""

    frame: bpy.props.IntProperty(
        name="Frame", description="The scene frame where the dance takes this pose", update=_anchors_changed
    )
    enabled: bpy.props.BoolProperty(
        name="Enabled", description="Use this anchor when generating", default=True, update=_anchors_changed
    )
    bones: bpy.props.CollectionProperty(type=PCDanceAnchorBone)


class PCDanceTake(bpy.types.PropertyGroup):
    """One Generate's dance on this armature: its action and what it was made with (scene/takes.py)."""

    action: bpy.props.PointerProperty(type=bpy.types.Action, name="Action", description="The take's dance")
    song: bpy.props.StringProperty(name="Song", description="The song it was danced to")
    seed: bpy.props.IntProperty(name="Seed", description="0: the best dance; another seed: a variation near it")
    preset: bpy.props.StringProperty(name="Preset", description="The weight preset it was made with")
    style: bpy.props.StringProperty(name="Dance Style", description="The dance style it was searched for")
    beat_grid: bpy.props.StringProperty(name="Beat Grid", description="The beats it stepped on (empty: as tracked)")
    made: bpy.props.StringProperty(name="Made", description="When it was generated")


class PCDanceUnisonRange(bpy.types.PropertyGroup):
    """A stretch of the song (scene frames, end not included) where a crowd dances in unison."""

    enabled: bpy.props.BoolProperty(name="Enabled", description="Dance this range in unison", default=True)
    start: bpy.props.IntProperty(
        name="Start", description="First scene frame where every dancer dances the first dancer's dance", default=1
    )
    end: bpy.props.IntProperty(name="End", description="The scene frame where the unison ends", default=121)


_PRESET_ITEMS = []  # Blender needs the enum items kept alive while they are shown


def _preset_items():
    from ..pcdance_addon.synthesis.presets import PRESETS

    if not _PRESET_ITEMS:
        _PRESET_ITEMS.extend((key, p["label"], p["about"]) for key, p in PRESETS.items())
    return _PRESET_ITEMS


class PCDanceSettings(bpy.types.PropertyGroup):
    song: bpy.props.StringProperty(
        name="Song",
        description="The music to dance to (WAV, FLAC, Ogg Vorbis or MP3); it is analysed when chosen",
        subtype="FILE_PATH",
        default="",
        update=_song_changed,
    )
    song_duration: bpy.props.FloatProperty(name="Duration", unit="TIME_ABSOLUTE", default=0.0)
    song_tempo: bpy.props.FloatProperty(name="Tempo", default=0.0)
    song_beats: bpy.props.IntProperty(name="Beats", default=0)
    song_beats_per_bar: bpy.props.IntProperty(
        name="Beats a Bar",
        description="3 or 4, as the beat tracker's bar decoder hears the song; 0: unknown",
        default=0,
    )
    song_tracker: bpy.props.StringProperty(name="Beat tracker", default="")
    song_style: bpy.props.StringProperty(
        name="Style",
        description="The song's style among the training data's four ballroom styles (cha-cha, rumba, tango, "
        "waltz), or unknown; with the classifier's confidence",
        default="",
    )
    dance_style: bpy.props.EnumProperty(
        name="Dance Style",
        description="The style the dance is searched for: the style the music sounds like, or one you choose "
        "(for a song the classifier names wrongly, or a waltz to a song in 4/4)",
        items=[
            ("music", "From the Music", "The style the music sounds like (the paper's method)"),
            ("cha-cha", "Cha-cha", "Search for cha-cha material, whatever the music sounds like"),
            ("rumba", "Rumba", "Search for rumba material, whatever the music sounds like"),
            ("tango", "Tango", "Search for tango material, whatever the music sounds like"),
            ("waltz", "Waltz", "Search for waltz material, whatever the music sounds like"),
        ],
        default="music",
    )
    beat_grid: bpy.props.EnumProperty(
        name="Beat Grid",
        description="The beats the dance steps on: the beat tracker's, or moved for a song it hears wrongly "
        "(turn on Beat Markers to see them on the timeline)",
        items=[(name, label, what[0].upper() + what[1:]) for name, (label, what) in BEAT_GRIDS.items()],
        default=default_of("beat_grid"),
    )
    song_error: bpy.props.StringProperty(name="Song problem", default="")
    song_analysing: bpy.props.BoolProperty(default=False, options={"SKIP_SAVE"})
    song_progress: bpy.props.FloatProperty(
        name="Analysis", subtype="PERCENTAGE", min=0.0, max=100.0, default=0.0, options={"SKIP_SAVE"}
    )
    database: bpy.props.StringProperty(
        name="Database",
        description="Motion database (.npz); empty for the one that ships with the add-on",
        subtype="FILE_PATH",
        default="",
    )
    leave_out: bpy.props.StringProperty(
        name="Leave Out",
        description=(
            "Sources the dance may not use, by tag or source name, comma-separated. The default database's "
            "tags: salsa, ballet, modern, folk, animal, novelty (the Macarena and the chicken dance). The "
            "default leaves out the novelty clips, which otherwise fill most of a dance. Empty: every source"
        ),
        default=",".join(default_of("leave_out")),
    )
    seed: bpy.props.IntProperty(
        name="Seed",
        description=(
            "0 gives the best dance for the song; any other seed a variation near it (PC-Dance's own, beyond "
            "the paper): the search runs on costs with seeded noise, and the report says how far its cost is "
            "from the best"
        ),
        **_core_limits("seed"),
    )
    variation: bpy.props.FloatProperty(
        name="Variation",
        description=(
            "How far a seed's dance may stray from the best: the noise on the search's costs, in their spread "
            "over the units (PC-Dance's own; 0.25 kept ten seeds 0.9 to 10.1 % above the best cost on the demo song)"
        ),
        **_core_limits("variation"),
    )
    beat_sync: bpy.props.BoolProperty(
        name="Beat Sync",
        description=(
            "Time-warp the dance so its steps land on the song's beats (PC-Dance's own, beyond the paper). "
            "Off gives the paper's plain 2-second units"
        ),
        default=True,
    )
    foot_lock: bpy.props.BoolProperty(
        name="Foot Lock",
        description=(
            "Hold a planted foot where it landed, with two-bone IK on the legs (PC-Dance's own, beyond the "
            "paper). It changes where a foot is, never when a step lands. Off leaves the feet as the cut "
            "material has them, sliding"
        ),
        default=True,
    )
    speed_range: bpy.props.FloatProperty(
        name="Speed Range",
        description=(
            "Beat sync plays the dance at most this many times faster or slower than it was captured. "
            "1.41 (sqrt 2, the default) is the narrowest range from which every tempo can be reached; "
            "lower keeps more of the capture's own timing and puts fewer steps on the beat"
        ),
        **_core_limits("speed_range"),
    )
    # Advanced: the paper's parameters, defaults as in the paper (see SynthesisSettings).
    theta: bpy.props.FloatProperty(
        name="Material Filter",
        description="theta (eq. 10; paper 0.95): a database unit stays in the graph when its style is at "
        "least this similar to the song's (cosine). Lower keeps more units: more variety, less style",
        **_core_limits("theta"),
    )
    general_fraction: bpy.props.FloatProperty(
        name="Always-Usable Share",
        description="The general set I^0 (eq. 10): share of the best-connected units always kept in the "
        "graph, so it never falls apart",
        **_core_limits("general_fraction"),
        subtype="FACTOR",
    )
    delta: bpy.props.FloatProperty(
        name="Largest Cut Jump (cm)",
        description="delta (eq. 2; paper 20 cm): two units may follow each other when the pose gap between "
        "them is at most this. Higher gives more choices and rougher cuts",
        **_core_limits("delta"),
        soft_max=100.0,
    )
    preset: bpy.props.EnumProperty(
        name="Preset",
        description="Sets every weight below: the paper's, or a set chosen on the validation split (README)",
        items=lambda self, context: _preset_items(),
        update=lambda self, context: self.apply_preset(),
    )
    # The weights of eq. 17, defaults the paper's (section 5.1). Every term with a unit of its own is
    # divided by its spread first (a departure from the paper, see synthesis/costs.py).
    lambda_style: bpy.props.FloatProperty(
        name="Match Song Style",
        description="lambda1 (eq. 12; paper 1): weight of the style distance to the song",
        **_core_limits("lambda_style"),
    )
    lambda_rhythm: bpy.props.FloatProperty(
        name="Match Song Rhythm",
        description="lambda2 (eq. 12; paper 10): weight of the rhythm distance to the song",
        **_core_limits("lambda_rhythm"),
    )
    lambda_carry: bpy.props.FloatProperty(
        name="Memory of Earlier Steps",
        description="lambda3 (eq. 17; paper 1): how much of the cost so far each step carries on",
        **_core_limits("lambda_carry"),
    )
    lambda_transition: bpy.props.FloatProperty(
        name="Smooth Cuts",
        description="lambda4 (eq. 17; paper 2): weight of the pose gap at each cut",
        **_core_limits("lambda_transition"),
    )
    lambda_consistency: bpy.props.FloatProperty(
        name="Match the Song",
        description="lambda5 (eq. 17; paper 1): weight of the style and rhythm distances together",
        **_core_limits("lambda_consistency"),
    )
    lambda_range: bpy.props.FloatProperty(
        name="Stay Near the Start",
        description="lambda6 (eq. 17; paper 10): keeps the dancer near where it started",
        **_core_limits("lambda_range"),
    )
    lambda_repetition: bpy.props.FloatProperty(
        name="Avoid Repeats",
        description="lambda7 (eq. 17; paper 1): weight against using a unit again within the window",
        **_core_limits("lambda_repetition"),
    )
    repetition_alpha: bpy.props.FloatProperty(
        name="Repeat Penalty",
        description="alpha (eq. 15; paper 100): the cost of each repeat within the window",
        **_core_limits("repetition_alpha"),
    )
    repetition_window: bpy.props.IntProperty(
        name="Repeat Memory (units)",
        description=(
            "p (eq. 15), in 2-s units: how far back a unit played again counts as a repeat. PC-Dance's own 8, "
            "the paper gives no value; 0: the whole song"
        ),
        **_core_limits("repetition_window"),
    )
    mirror_repeat: bpy.props.FloatProperty(
        name="Mirror Counts as Repeat",
        description=(
            "How much of a repeat it is to play a unit's mirror image (the database's mirrored clips): "
            "0 as in the paper, 1 (the default) the same as the unit itself"
        ),
        **_core_limits("mirror_repeat"),
    )
    song_repeat: bpy.props.FloatProperty(
        name="Song-Wide Repeat",
        description=(
            "PC-Dance's own, beyond the paper: how much of a repeat each earlier use of a unit anywhere in the "
            "song is, on top of the window's count, so nothing comes back often. 1 (the default, not tuned): "
            "an old repeat counts like one in the window; 0: the paper's term alone"
        ),
        **_core_limits("song_repeat"),
    )
    lambda_stretch: bpy.props.FloatProperty(
        name="Open, Extended Poses",
        description="lambda8 (eq. 17; paper 10): favours units with lively, extended limbs",
        **_core_limits("lambda_stretch"),
    )
    stretch_beta: bpy.props.FloatProperty(
        name="Open Pose Scale",
        description="beta (eq. 16; paper 100): scales the stretch term (it cancels once the term is in spreads)",
        **_core_limits("stretch_beta"),
    )
    lambda_anchor: bpy.props.FloatProperty(
        name="Reach Anchor Poses",
        description="lambda9 (eq. 17; paper 100): how strongly the search picks units that hold the anchor poses",
        **_core_limits("lambda_anchor"),
    )
    lambda_tempo: bpy.props.FloatProperty(
        name="Tempo Fit",
        description=(
            "Beat Sync's own weight (PC-Dance's, beyond the paper): how strongly the search picks units whose "
            "pulse the warp can put on the song's beats. 10 (the paper's rhythm weight) makes a unit at the warp's "
            "rate limit cost as much as one spread of rhythm distance"
        ),
        **_core_limits("lambda_tempo"),
    )
    lambda_energy: bpy.props.FloatProperty(
        name="Energy Fit",
        description=(
            "PC-Dance's own weight, beyond the paper: how strongly loud passages get lively material and quiet "
            "ones calm material (the song's loudness rank against the units' motion rank). 10, the paper's "
            "rhythm weight, is not tuned"
        ),
        **_core_limits("lambda_energy"),
    )
    blend_frames: bpy.props.IntProperty(
        name="Cut Smoothing (frames)",
        description=(
            "Frames on each side of a cut over which the jump in pose and speed is blended away (0: no "
            "smoothing). 10 was the narrowest width whose cuts were as smooth as the rest of the dance on the "
            "validation songs"
        ),
        **_core_limits("blend_frames"),
    )
    alternative: bpy.props.IntProperty(
        name="Alternative",
        description="0 takes the best dance; 1, 2, ... take the next best distinct dances",
        **_core_limits("alternative"),
    )
    database_out: bpy.props.StringProperty(
        name="New Database",
        description="Where Build Database writes the motion database it builds (.npz)",
        subtype="FILE_PATH",
        default="//pcdance_motion_db.npz",
    )
    database_mirror: bpy.props.BoolProperty(
        name="Add Mirrored",
        description="Build Database adds every clip's left-right mirror image too: twice the material to dance from",
        default=False,
    )
    song_to_sequencer: bpy.props.BoolProperty(
        name="Song in Sequencer",
        description="Generate puts the song in the sequencer when the scene has no PC-Dance strip, so Play is heard",
        default=True,
    )
    beat_markers: bpy.props.BoolProperty(
        name="Beat Markers",
        description="Generate puts the song's beats on the timeline as markers 'PC-Dance beat N' (anchor markers stay)",
        default=False,
    )
    regenerate_start: bpy.props.IntProperty(
        name="From", description="First frame Regenerate Range dances anew", default=1
    )
    regenerate_end: bpy.props.IntProperty(name="To", description="Last frame Regenerate Range dances anew", default=120)
    regenerate_use_preview: bpy.props.BoolProperty(
        name="Use Preview Range",
        description="Regenerate the timeline's preview range (where one is set) instead of From and To",
        default=False,
    )
    song_strip: bpy.props.StringProperty(
        name="Song Strip",
        description="The sequencer's sound strip the song was taken from (Use Active Sound Strip); Generate "
        "leaves it as it is rather than adding the PC-Dance strip",
        default="",
    )
    song_start_frame: bpy.props.IntProperty(
        name="Song Start",
        description="The scene frame the song, and so the dance, starts at: the dance, its song strip, beat "
        "markers and NLA strip all start here, and anchors count from it",
        default=1,
        min=0,
    )
    scene_timing: bpy.props.EnumProperty(
        name="Scene Timing",
        description="Whether Generate sets the scene's frame range to the dance and its sync mode to audio sync",
        items=(
            (
                "AUTO",
                "Auto",
                "Set them on a new scene, or where PC-Dance set them before; keep a frame range the user set",
            ),
            ("ALWAYS", "Always", "Fit the frame range to the dance and sync to the audio on every Generate"),
            ("NEVER", "Never", "Leave the frame range and sync mode as they are"),
        ),
        default="AUTO",
    )
    root_motion: bpy.props.EnumProperty(
        name="Root Motion",
        description="Where the dance's travel goes in the action (and the BVH in batch mode)",
        items=(
            ("TRAVEL", "Travel", "The dancer travels and turns over the floor as the dance does"),
            (
                "IN_PLACE",
                "In Place",
                "The pelvis keeps its first spot and facing (its height and sway stay), as game engines such as "
                "Unreal and Unity expect of an animation they move themselves",
            ),
            (
                "ROOT_BONE",
                "Root Bone",
                "The pelvis dances in place and the rig's top bone above it carries the travel and the turning "
                "(the Unreal and Unity root-motion convention); needs a rig whose pelvis has a parent bone",
            ),
        ),
        default="TRAVEL",
    )
    rig_controls: bpy.props.EnumProperty(
        name="Rig Controls",
        description="Which controls of a Rigify rig the dance is keyed on (other rigs: their bones, FK)",
        items=(
            ("FK", "FK", "The FK controls, with the arms and legs switched to FK"),
            (
                "IK",
                "IK",
                "The FK controls, then the IK controls from them: IK feet and hands where the FK ones are (the "
                "planted feet), pole targets off the knees and elbows; the limbs switched to IK, poles on",
            ),
            (
                "BOTH",
                "FK and IK",
                "Both sets keyed to play the same dance; the IK/FK switches stay as they are (poles on)",
            ),
        ),
        default="FK",
    )
    key_reduction: bpy.props.BoolProperty(
        name="Key Reduction",
        description=(
            "Key each bone only where the dance needs it, with Bezier curves that stay within the tolerances "
            "below, instead of a LINEAR key on every frame. Every beat's and every anchor's frame keeps its key"
        ),
        default=False,
    )
    key_angle_tolerance: bpy.props.FloatProperty(
        name="Angle Tolerance",
        description="How far (degrees) a bone's rotation may stray from the dance between keys (0 keys every frame)",
        default=KEYS.angle_degrees,
        min=0.0,
        soft_max=10.0,
    )
    key_distance_tolerance: bpy.props.FloatProperty(
        name="Distance Tolerance",
        description="How far (cm) the root may stray from the dance between keys (0 keys every frame)",
        default=KEYS.distance_cm,
        min=0.0,
        soft_max=10.0,
    )
    push_to_nla: bpy.props.BoolProperty(
        name="Push to NLA",
        description="Generate moves the new action into an NLA track named after the song, to layer with others",
        default=False,
    )
    crowd_anchors: bpy.props.EnumProperty(
        name="Crowd Anchors",
        description="Generate for Selected Armatures: whose anchor poses each dancer passes through",
        items=(
            ("OWN", "Each Its Own", "Every armature passes through its own anchors"),
            ("SHARED", "Active's for All", "Every dancer passes through the active armature's anchors"),
        ),
        default="OWN",
    )
    unison_ranges: bpy.props.CollectionProperty(
        type=PCDanceUnisonRange,
        name="Unison",
        description="Generate for Selected Armatures: where every dancer dances the active armature's dance",
    )
    # State for the panel: a generation running, what the last one did.
    running: bpy.props.BoolProperty(default=False, options={"SKIP_SAVE"})
    running_progress: bpy.props.FloatProperty(
        name="Generating", subtype="FACTOR", min=0.0, max=1.0, default=0.0, options={"SKIP_SAVE"}
    )
    running_stage: bpy.props.StringProperty(default="", options={"SKIP_SAVE"})
    last_report: bpy.props.StringProperty(name="Last Result", default="")

    def apply_preset(self):
        """Set every weight property from the chosen preset."""
        from ..pcdance_addon.synthesis.presets import preset_settings

        s = preset_settings(self.preset)
        c, w = s.cost, s.search
        self.lambda_style, self.lambda_rhythm, self.lambda_consistency = c.lambda1, c.lambda2, c.lambda5
        self.lambda_stretch, self.stretch_beta, self.lambda_anchor, self.lambda_tempo = (
            c.lambda8,
            c.beta,
            c.lambda9,
            c.tempo,
        )
        self.lambda_energy = c.energy
        self.lambda_carry, self.lambda_transition, self.lambda_range = w.lambda3, w.lambda4, w.lambda6
        self.lambda_repetition, self.repetition_alpha, self.repetition_window = w.lambda7, w.alpha, w.window
        self.mirror_repeat, self.song_repeat = w.mirror_repeat, w.song_repeat

    def key_tolerance(self):
        """Key Reduction's tolerances as the core's KeyTolerance, or None when it is off."""
        if not self.key_reduction:
            return None
        return KeyTolerance(self.key_angle_tolerance, self.key_distance_tolerance)

    def synthesis_settings(self):
        """These settings as the core's SynthesisSettings."""
        return SynthesisSettings(
            theta=self.theta,
            general_fraction=self.general_fraction,
            delta=self.delta,
            cost=CostWeights(
                lambda1=self.lambda_style,
                lambda2=self.lambda_rhythm,
                lambda5=self.lambda_consistency,
                lambda8=self.lambda_stretch,
                lambda9=self.lambda_anchor,
                beta=self.stretch_beta,
                tempo=self.lambda_tempo,
                energy=self.lambda_energy,
            ),
            search=SearchWeights(
                lambda3=self.lambda_carry,
                lambda4=self.lambda_transition,
                lambda6=self.lambda_range,
                lambda7=self.lambda_repetition,
                alpha=self.repetition_alpha,
                window=self.repetition_window,
                mirror_repeat=self.mirror_repeat,
                song_repeat=self.song_repeat,
            ),
            blend_frames=self.blend_frames,
            seed=self.seed,
            variation=self.variation,
            alternative=self.alternative,
            beat_sync=self.beat_sync,
            foot_lock=self.foot_lock,
            rate_limit=self.speed_range,
            leave_out=leave_out_tags(self.leave_out),
            style=self.dance_style,
            beat_grid=self.beat_grid,
        )


classes = (PCDanceBoneMapItem, PCDanceAnchorBone, PCDanceAnchor, PCDanceTake, PCDanceUnisonRange, PCDanceSettings)


def register():
    for cls in classes:
        bpy.utils.register_class(cls)
    bpy.types.Scene.pcdance = bpy.props.PointerProperty(type=PCDanceSettings)
    bpy.types.Object.pcdance_anchors = bpy.props.CollectionProperty(type=PCDanceAnchor)
    bpy.types.Object.pcdance_anchor_index = bpy.props.IntProperty(name="Active Anchor", default=0)
    bpy.types.Object.pcdance_bone_map = bpy.props.CollectionProperty(type=PCDanceBoneMapItem)
    bpy.types.Object.pcdance_bone_map_index = bpy.props.IntProperty(name="Active Joint", default=0)
    bpy.types.Object.pcdance_takes = bpy.props.CollectionProperty(type=PCDanceTake)
    bpy.types.Object.pcdance_take_index = bpy.props.IntProperty(name="Active Take", default=0)


def unregister():
    del bpy.types.Object.pcdance_take_index
    del bpy.types.Object.pcdance_takes
    del bpy.types.Object.pcdance_bone_map_index
    del bpy.types.Object.pcdance_bone_map
    del bpy.types.Object.pcdance_anchor_index
    del bpy.types.Object.pcdance_anchors
    del bpy.types.Scene.pcdance
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
