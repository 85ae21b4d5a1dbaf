# SPDX-License-Identifier: GPL-3.0-or-later
"""Operator: generate a dance for the scene's song onto the active armature (the canonical dancer)."""

import time
from pathlib import Path

import bpy


class PCDANCE_OT_generate(bpy.types.Operator):
    """Analyse the song, search the motion database and write the dance into a new action on the active armature"""

    bl_idname = "pcdance.generate"
    bl_label = "Generate Dance"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return context.active_object is not None and context.active_object.type == "ARMATURE"

    def execute(self, context):
        from ..pcdance_addon import errors, skeleton
        from ..pcdance_addon.generate import generate
        from ..pcdance_addon.synthesize import SynthesisSettings
        from .action_writer import write_action

        settings = context.scene.pcdance
        obj = context.active_object
        if not settings.song:
            self.report({"ERROR"}, "Choose a song first (PC-Dance panel, Song)")
            return {"CANCELLED"}
        song = bpy.path.abspath(settings.song)
        db_path = bpy.path.abspath(settings.database) if settings.database else None
        missing = [n for n in skeleton.JOINT_NAMES if n not in obj.data.bones]
        if missing:
            self.report(
                {"ERROR"},
                f"'{obj.name}' lacks the canonical bones {', '.join(missing[:4])}...: "
                "use Create Dancer (other rigs come with retargeting)",
            )
            return {"CANCELLED"}
        start = time.perf_counter()
        wm = context.window_manager
        wm.progress_begin(0, 100)
        try:
            dance, _db = generate(
                song,
                db_path,
                settings=SynthesisSettings(seed=settings.seed),
                progress=lambda stage, fraction: wm.progress_update(int(100 * fraction)),
            )
        except (errors.PCDanceError, ValueError) as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        finally:
            wm.progress_end()
        scene = context.scene
        fps = scene.render.fps / scene.render.fps_base
        motion = dance.result.motion
        write_action(
            obj,
            motion.local_rot,
            motion.root_pos,
            fps,
            motion.fps,
            f"Dance {Path(song).stem}",
            skeleton.JOINT_NAMES,
            frame_start=1,
        )
        scene.frame_start = 1
        scene.frame_end = 1 + int(round((motion.n_frames - 1) * fps / motion.fps))
        r = dance.result
        self.report(
            {"INFO"}, f"Danced {len(r.path)} units with {len(r.cuts)} cuts in {time.perf_counter() - start:.1f} s"
        )
        return {"FINISHED"}


classes = (PCDANCE_OT_generate,)
