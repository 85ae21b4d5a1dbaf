# SPDX-License-Identifier: GPL-3.0-or-later
"""Takes: every Generate's action, listed on the armature it was made for, to play, keep or delete.

A take holds its action (an ID pointer, so Blender counts it as a user and never drops the action
on save), with the song, seed, preset, style and beat grid it was made with and when. Deleting a
take removes its action too, unless something else uses it (an NLA strip, another object): nothing
is left orphaned, and nothing still in use is lost. An action the user had before, which is no take,
is kept with a fake user when a dance replaces it.
"""

import time
from pathlib import Path

import bpy


def take_index(obj, action) -> int | None:
    """The index of the take holding ``action`` on ``obj``, or None."""
    return next((k for k, take in enumerate(obj.pcdance_takes) if take.action == action), None)


def keep_previous_action(obj) -> None:
    """Before a new dance replaces ``obj``'s action: keep the user's own action with a fake user (a
    take is kept by its take)."""
    previous = obj.animation_data.action if obj.animation_data else None
    if previous is not None and take_index(obj, previous) is None:
        previous.use_fake_user = True


def add_take(obj, action, song: str, synthesis, preset: str):
    """List ``action`` as the newest take of ``obj`` and select it, with the seed, style and beat
    grid of ``synthesis`` (the core's SynthesisSettings it was made with) and the ``preset`` name."""
    take = obj.pcdance_takes.add()
    take.name = action.name
    take.action = action
    take.song = Path(song).name
    take.seed, take.preset, take.style, take.beat_grid = synthesis.seed, preset, synthesis.style, synthesis.beat_grid
    take.made = time.strftime("%Y-%m-%d %H:%M:%S")
    obj.pcdance_take_index = len(obj.pcdance_takes) - 1
    return take


def play_take(obj, index: int) -> None:
    """Make take ``index``'s action the one ``obj`` plays, with its slot (Blender 4.4+)."""
    action = obj.pcdance_takes[index].action
    if obj.animation_data is None:
        obj.animation_data_create()
    obj.animation_data.action = action
    slotted = hasattr(obj.animation_data, "action_slot") and action is not None
    if slotted and obj.animation_data.action_slot is None and len(action.slots):
        obj.animation_data.action_slot = action.slots[0]
    obj.pcdance_take_index = index


def delete_take(obj, index: int) -> str:
    """Remove take ``index`` and, when nothing else uses it, its action. When it was playing, the
    take before it plays instead (none when it was the only one). Returns what was done, for a report."""
    takes = obj.pcdance_takes
    take = takes[index]
    action, name = take.action, take.name
    playing = obj.animation_data is not None and action is not None and obj.animation_data.action == action
    if playing:
        obj.animation_data.action = None
    takes.remove(index)
    removed = ""
    if action is not None:
        if action.users == 0 or (action.users == 1 and action.use_fake_user):
            bpy.data.actions.remove(action)
            removed = " and its action"
        else:
            removed = f" (its action stays: {action.users} other user{'s' if action.users > 1 else ''})"
    if len(takes):
        index = min(index, len(takes) - 1)
        if playing:
            play_take(obj, max(index - 1, 0) if index else 0)
        else:
            obj.pcdance_take_index = index
    return f"deleted take '{name}'{removed}"


def keep_take(obj, index: int) -> str:
    """Play take ``index`` and delete every other take (and their actions, where nothing else uses them)."""
    keep = obj.pcdance_takes[index].action
    play_take(obj, index)
    deleted = 0
    for k in reversed(range(len(obj.pcdance_takes))):
        if obj.pcdance_takes[k].action != keep:
            delete_take(obj, k)
            deleted += 1
    play_take(obj, take_index(obj, keep) or 0)
    return f"kept '{obj.pcdance_takes[obj.pcdance_take_index].name}', deleted {deleted} other take(s)"
