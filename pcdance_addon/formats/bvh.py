# SPDX-License-Identifier: GPL-3.0-or-later
"""BVH reader: any hierarchy, any channel order per joint, End Sites kept as joints named '<parent>_end'.

Position channels on a joint other than the root (some exporters write six channels on every
joint) give that joint's offset from its parent frame by frame, as Blender's BVH importer reads
them: the channel values replace the OFFSET line. Dummy joints above the hips and joints with
zero-length offsets are read as they are; mapping them is the joint matcher's job.
"""

from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from ..errors import InputFileError
from ..motion.source import SourceMotion

_ROT_AXES = {"Xrotation": "X", "Yrotation": "Y", "Zrotation": "Z"}
_POS_AXES = {"Xposition": 0, "Yposition": 1, "Zposition": 2}


class _Tokens:
    """Whitespace tokens of the hierarchy part with line numbers, for precise messages."""

    def __init__(self, path, lines):
        self.path = path
        self.items = [(tok, n + 1) for n, line in enumerate(lines) for tok in line.split()]
        self.pos = 0

    def next(self, what: str) -> tuple[str, int]:
        if self.pos >= len(self.items):
            raise InputFileError(self.path, f"file ends inside the HIERARCHY while expecting {what}")
        item = self.items[self.pos]
        self.pos += 1
        return item

    def expect(self, word: str) -> int:
        tok, line = self.next(f"'{word}'")
        if tok != word:
            raise InputFileError(self.path, f"line {line}: expected '{word}', found '{tok}'")
        return line

    def number(self, what: str) -> float:
        tok, line = self.next(what)
        try:
            return float(tok)
        except ValueError:
            raise InputFileError(self.path, f"line {line}: {what} should be a number, found '{tok}'") from None


def load_bvh(path) -> SourceMotion:
    """Read a BVH file into a :class:`SourceMotion` (lengths in the file's unit, see ``guess_unit``)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8", errors="strict")
    except FileNotFoundError:
        raise InputFileError(path, "file not found") from None
    except UnicodeDecodeError:
        raise InputFileError(path, "not a BVH file (not text)") from None
    except OSError as exc:
        raise InputFileError(path, f"cannot be read ({exc.strerror})") from None
    lines = text.splitlines()
    if not lines or not lines[0].strip().upper().startswith("HIERARCHY"):
        raise InputFileError(path, "not a BVH file (it must start with HIERARCHY)")
    try:
        motion_line = next(i for i, line in enumerate(lines) if line.strip().upper().startswith("MOTION"))
    except StopIteration:
        raise InputFileError(path, "no MOTION section: the file is truncated or not a BVH file") from None

    tokens = _Tokens(path, lines[1:motion_line])
    names, parents, offsets, channels = [], [], [], []
    tok, line = tokens.next("ROOT")
    if tok != "ROOT":
        raise InputFileError(path, f"line {line + 1}: expected ROOT, found '{tok}'")
    _read_joint(tokens, names, parents, offsets, channels, parent=-1)
    if tokens.pos != len(tokens.items):
        tok, line = tokens.items[tokens.pos]
        raise InputFileError(path, f"line {line + 1}: unexpected '{tok}' after the hierarchy")

    n_frames, (frame_time, decimals), data = _read_motion(path, lines, motion_line, sum(len(c) for c in channels))
    local_rot, root_pos, frame_offsets = _channels_to_motion(path, names, offsets, channels, data)
    motion = SourceMotion(
        path=str(path),
        names=names,
        parents=parents,
        offsets=np.array(offsets, dtype=np.float64),
        local_rot=local_rot,
        root_pos=root_pos,
        fps=frame_rate(frame_time, decimals),
        frame_offsets=frame_offsets,
    )
    motion.unit_to_metres = guess_unit(motion)
    motion.check_finite()
    return motion


def _read_joint(tokens, names, parents, offsets, channels, parent):
    tok, line = tokens.next("a joint name")
    name = tok
    if name in names:
        raise InputFileError(tokens.path, f"line {line + 1}: joint name '{name}' is used twice")
    index = len(names)
    names.append(name)
    parents.append(parent)
    tokens.expect("{")
    tokens.expect("OFFSET")
    offsets.append([tokens.number(f"OFFSET of joint '{name}'") for _ in range(3)])
    tokens.expect("CHANNELS")
    count_tok, count_line = tokens.next("a channel count")
    if not count_tok.isdigit():
        raise InputFileError(tokens.path, f"line {count_line + 1}: channel count of '{name}' is '{count_tok}'")
    chans = []
    for _ in range(int(count_tok)):
        ch, ch_line = tokens.next(f"a channel name of joint '{name}'")
        if ch not in _ROT_AXES and ch not in _POS_AXES:
            raise InputFileError(tokens.path, f"line {ch_line + 1}: unknown channel '{ch}' in joint '{name}'")
        chans.append(ch)
    channels.append(chans)
    while True:
        tok, line = tokens.next(f"'}}' closing joint '{name}'")
        if tok == "}":
            return
        if tok == "JOINT":
            _read_joint(tokens, names, parents, offsets, channels, parent=index)
        elif tok == "End":
            tokens.expect("Site")
            tokens.expect("{")
            tokens.expect("OFFSET")
            end_name = f"{name}_end"
            names.append(end_name)
            parents.append(index)
            offsets.append([tokens.number(f"End Site OFFSET of '{name}'") for _ in range(3)])
            channels.append([])
            tokens.expect("}")
        else:
            raise InputFileError(tokens.path, f"line {line + 1}: unexpected '{tok}' inside joint '{name}'")


def _read_motion(path, lines, motion_line, n_channels):
    def header(offset, key):
        """The header value and the number of decimals it was written with."""
        idx = motion_line + offset
        if idx >= len(lines) or not lines[idx].strip().startswith(key):
            raise InputFileError(path, f"line {idx + 1}: expected '{key}' in the MOTION header")
        try:
            text = lines[idx].split(":", 1)[1].strip()
            return float(text), len(text.split(".", 1)[1]) if "." in text and "e" not in text.lower() else None
        except (IndexError, ValueError):
            raise InputFileError(path, f"line {idx + 1}: '{key}' has no number") from None

    n_frames = int(header(1, "Frames")[0])
    frame_time, decimals = header(2, "Frame Time")
    if n_frames <= 0:
        raise InputFileError(path, "the MOTION section has no frames")
    if not (frame_time > 0 and np.isfinite(frame_time)):
        raise InputFileError(path, f"Frame Time must be positive, found {frame_time}")
    rows = [line for line in lines[motion_line + 3 :] if line.strip()]
    if len(rows) < n_frames:
        raise InputFileError(path, f"truncated: the header declares {n_frames} frames but only {len(rows)} follow")
    data = np.empty((n_frames, n_channels))
    for i, row in enumerate(rows[:n_frames]):
        values = row.split()
        if len(values) != n_channels:
            raise InputFileError(
                path,
                f"line {motion_line + 4 + i}: frame {i} has {len(values)} values, the hierarchy needs {n_channels}",
            )
        try:
            data[i] = [float(v) for v in values]
        except ValueError:
            raise InputFileError(
                path, f"line {motion_line + 4 + i}: frame {i} holds a value that is not a number"
            ) from None
    return n_frames, (frame_time, decimals), data


def _channels_to_motion(path, names, offsets, channels, data):
    n_frames, n_joints = data.shape[0], len(names)
    local_rot = np.broadcast_to(np.eye(3), (n_frames, n_joints, 3, 3)).copy()
    root_pos = np.zeros((n_frames, 3))
    frame_offsets = None  # [T, J, 3] once a joint other than the root moves
    col = 0
    for j, chans in enumerate(channels):
        cols = {ch: col + k for k, ch in enumerate(chans)}
        col += len(chans)
        rot_chans = [ch for ch in chans if ch in _ROT_AXES]
        pos_chans = [ch for ch in chans if ch in _POS_AXES]
        if pos_chans:
            trans = np.zeros((n_frames, 3))
            for ch in pos_chans:
                trans[:, _POS_AXES[ch]] = data[:, cols[ch]]
            if j == 0:
                root_pos = trans
            else:
                if not np.isfinite(trans).all():
                    frame = int(np.nonzero(~np.isfinite(trans).all(axis=1))[0][0])
                    raise InputFileError(path, f"non-finite position at frame {frame}, joint '{names[j]}'")
                if frame_offsets is None:
                    frame_offsets = np.broadcast_to(np.array(offsets, dtype=np.float64), (n_frames, n_joints, 3)).copy()
                # A channel left out keeps that axis of the OFFSET line.
                for ch in pos_chans:
                    frame_offsets[:, j, _POS_AXES[ch]] = trans[:, _POS_AXES[ch]]
        if rot_chans:
            order = "".join(_ROT_AXES[ch] for ch in rot_chans)
            angles = np.stack([data[:, cols[ch]] for ch in rot_chans], axis=1)
            if not np.isfinite(angles).all():
                frame = int(np.nonzero(~np.isfinite(angles).all(axis=1))[0][0])
                raise InputFileError(
                    path, f"non-finite rotation (NaN or infinity) at frame {frame}, joint '{names[j]}'"
                )
            # Upper-case axes are intrinsic: R = R_first @ R_second @ R_third, BVH's convention.
            local_rot[:, j] = Rotation.from_euler(order, angles, degrees=True).as_matrix()
    if not np.isfinite(root_pos).all():
        frame = int(np.nonzero(~np.isfinite(root_pos).all(axis=1))[0][0])
        raise InputFileError(path, f"non-finite root position (NaN or infinity) at frame {frame}")
    return local_rot, root_pos, frame_offsets


def frame_rate(frame_time: float, decimals: int | None = None) -> float:
    """The frame rate a written ``Frame Time`` means: the whole rate whose frame time rounds to it.

    Exporters round the frame time (0.008333 for 120 fps, 0.0333 or 0.033 for 30): a whole rate
    whose exact frame time is within half a unit of the last written decimal is taken; otherwise
    the rate is 1 / frame time as it stands.
    """
    fps = 1.0 / frame_time
    nearest = round(fps)
    if nearest <= 0:
        return fps
    tolerance = 0.5 * 10.0**-decimals if decimals else 1e-3 * frame_time
    return float(nearest) if abs(1.0 / nearest - frame_time) <= tolerance + 1e-12 else fps


def guess_unit(motion: SourceMotion) -> float:
    """Metres per file unit, judged from the rest skeleton's height (metres, centimetres or inches)."""
    rest = motion.rest_positions()
    height = float(np.ptp(rest[:, 1]))
    if height <= 0:
        return 1.0
    if height < 3.0:
        return 1.0
    if height < 100.0:
        return 0.0254 if height < 90.0 else 0.01
    return 0.01 if height < 300.0 else 0.001
