# SPDX-License-Identifier: GPL-3.0-or-later
"""Rendering a dance headless: a camera that frames it, a contact sheet of frames, a video with the song.

All with Blender's own renderer (Workbench by default: fast, needs no lights) in background mode.
"""

import math
import tempfile
from pathlib import Path

import bpy
import numpy as np

CAMERA_NAME = "PC-Dance Preview Camera"


def dance_bounds(scene, obj, samples: int = 24) -> tuple[np.ndarray, np.ndarray]:
    """Lowest and highest world positions of the armature's bones over the scene's frame range."""
    current = scene.frame_current
    points = []
    for frame in np.linspace(scene.frame_start, scene.frame_end, samples).round().astype(int):
        scene.frame_set(int(frame))
        world = obj.matrix_world
        points += [np.array(world @ pb.head) for pb in obj.pose.bones]
    scene.frame_set(current)
    points = np.array(points)
    return points.min(axis=0), points.max(axis=0)


def ensure_camera(scene, obj, resolution=(640, 360)):
    """The scene's camera, or a new one in front of the dancer (which faces -Y) that sees the whole dance."""
    if scene.camera is not None:
        return scene.camera
    low, high = dance_bounds(scene, obj)
    centre = (low + high) / 2
    data = bpy.data.cameras.new(CAMERA_NAME)
    data.lens = 35.0
    camera = bpy.data.objects.new(CAMERA_NAME, data)
    scene.collection.objects.link(camera)
    aspect = resolution[0] / resolution[1]
    # Fit the width (x extent) and the height (z extent, feet to head) with a margin.
    half_fov = math.atan(data.sensor_width / (2 * data.lens))
    width, height = high[0] - low[0] + 1.0, high[2] - low[2] + 0.6
    distance = max(width / 2, height * aspect / 2) / math.tan(half_fov) + (high[1] - low[1]) / 2
    # A little above the dancer, looking 10 degrees down, so the floor (and the feet on it) shows.
    tilt = math.radians(10.0)
    camera.location = (centre[0], low[1] - distance, centre[2] + distance * math.tan(tilt))
    camera.rotation_euler = (math.pi / 2 - tilt, 0.0, 0.0)
    scene.camera = camera
    _add_floor(scene, centre, max(width, high[1] - low[1]) + 2 * distance)
    scene.render.resolution_x, scene.render.resolution_y = resolution
    scene.render.resolution_percentage = 100
    return camera


def _add_floor(scene, centre, size: float) -> None:
    """A floor plane under the dance, so the feet are seen to stay on the ground."""
    import bmesh

    mesh = bpy.data.meshes.new("PC-Dance Floor")
    bm = bmesh.new()
    bmesh.ops.create_grid(bm, x_segments=1, y_segments=1, size=size / 2)
    bm.to_mesh(mesh)
    bm.free()
    floor = bpy.data.objects.new("PC-Dance Floor", mesh)
    floor.location = (centre[0], centre[1], 0.0)
    scene.collection.objects.link(floor)


def use_workbench(scene) -> None:
    scene.render.engine = "BLENDER_WORKBENCH"
    scene.display.shading.light = "STUDIO"
    scene.display.shading.color_type = "MATERIAL"
    scene.display.shading.show_shadows = True


def render_contact_sheet(scene, frames, path, columns: int = 4) -> Path:
    """Render ``frames`` and tile them, left to right and top to bottom, into one PNG at ``path``."""
    path = Path(path)
    width, height = scene.render.resolution_x, scene.render.resolution_y
    rows = math.ceil(len(frames) / columns)
    sheet = np.ones((rows * height, columns * width, 4), dtype=np.float32)
    settings = scene.render.image_settings
    old = (scene.render.filepath, scene.frame_current, settings.file_format)
    settings.file_format = "PNG"
    with tempfile.TemporaryDirectory() as tmp:
        for k, frame in enumerate(frames):
            scene.frame_set(int(frame))
            scene.render.filepath = str(Path(tmp) / f"frame_{k:03d}.png")
            bpy.ops.render.render(write_still=True)
            image = bpy.data.images.load(scene.render.filepath)
            pixels = np.empty(width * height * 4, dtype=np.float32)
            image.pixels.foreach_get(pixels)
            bpy.data.images.remove(image)
            r, c = divmod(k, columns)
            # Blender's pixels start at the bottom row; the sheet's first row is at the top.
            y0 = (rows - 1 - r) * height
            sheet[y0 : y0 + height, c * width : (c + 1) * width] = pixels.reshape(height, width, 4)
    scene.render.filepath, settings.file_format = old[0], old[2]
    scene.frame_set(old[1])
    out = bpy.data.images.new("PC-Dance Contact Sheet", columns * width, rows * height, alpha=True)
    out.pixels.foreach_set(sheet.ravel())
    out.filepath_raw = str(path)
    out.file_format = "PNG"
    path.parent.mkdir(parents=True, exist_ok=True)
    out.save()
    bpy.data.images.remove(out)
    return path


def render_video(scene, path) -> Path:
    """Render the scene's frame range to an MP4 (H.264) with the sequencer's sound (the song) as AAC."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    render = scene.render
    if hasattr(render.image_settings, "media_type"):  # Blender 5.0 splits images from videos
        render.image_settings.media_type = "VIDEO"
    render.image_settings.file_format = "FFMPEG"
    render.ffmpeg.format = "MPEG4"
    render.ffmpeg.codec = "H264"
    render.ffmpeg.audio_codec = "AAC"
    render.ffmpeg.audio_channels = "STEREO"
    with tempfile.TemporaryDirectory(dir=path.parent) as tmp:
        # Blender adds the frame range to a movie's name; render into a folder of its own, then move.
        render.filepath = str(Path(tmp) / "render")
        bpy.ops.render.render(animation=True)
        made = sorted(Path(tmp).iterdir())
        if not made:
            raise RuntimeError(f"{path}: Blender rendered no video file")
        made[0].replace(path)
    return path
