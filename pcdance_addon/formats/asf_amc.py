# SPDX-License-Identifier: GPL-3.0-or-later
"""Acclaim ASF (skeleton) and AMC (motion) reader, the CMU motion-capture database's own format.

ASF bones point from their start along ``direction`` (global rest frame) for ``length``; a bone's
rotation in the rest frame is ``C @ M @ C.T``, with ``C`` from its ``axis`` and ``M`` from the
AMC degrees of freedom (the convention of CMU's own amc viewer). Joints of the resulting
:class:`SourceMotion` sit at bone starts; a leaf bone's far end becomes a joint '<bone>_end'.
"""

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from ..errors import InputFileError
from ..motion.source import SourceMotion

INCH = 0.0254


@dataclass
class AsfBone:
    name: str
    direction: np.ndarray = field(default_factory=lambda: np.zeros(3))
    length: float = 0.0
    axis: np.ndarray = field(default_factory=lambda: np.zeros(3))
    axis_order: str = "XYZ"
    dof: list[str] = field(default_factory=list)


@dataclass
class AsfSkeleton:
    path: str
    bones: dict[str, AsfBone]
    children: dict[str, list[str]]
    length_unit: float
    angles_in_degrees: bool
    root_order: list[str]
    root_axis: str
    root_orientation: np.ndarray


def _read_text(path: Path, what: str) -> list[str]:
    try:
        return path.read_text(encoding="latin-1").splitlines()
    except FileNotFoundError:
        raise InputFileError(path, "file not found") from None
    except OSError as exc:
        raise InputFileError(path, f"cannot be read as {what} ({exc.strerror})") from None


def _floats(path, line_no, values, count, what):
    if len(values) < count:
        raise InputFileError(path, f"line {line_no}: {what} needs {count} numbers")
    try:
        return np.array([float(v) for v in values[:count]])
    except ValueError:
        raise InputFileError(path, f"line {line_no}: {what} is not numeric") from None


def load_asf(path) -> AsfSkeleton:
    """Parse an ASF skeleton file."""
    path = Path(path)
    lines = _read_text(path, "an ASF skeleton")
    section = None
    bones: dict[str, AsfBone] = {}
    children: dict[str, list[str]] = {}
    length_unit, degrees = 1.0, True
    root_order, root_axis, root_orientation = ["TX", "TY", "TZ", "RX", "RY", "RZ"], "XYZ", np.zeros(3)
    bone = None
    for n, raw in enumerate(lines, start=1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        words = line.split()
        if words[0].startswith(":"):
            section = words[0][1:].lower()
            continue
        key = words[0].lower()
        if section == "units":
            if key == "length":
                length_unit = float(_floats(path, n, words[1:], 1, "length unit")[0])
            elif key == "angle":
                degrees = words[1].lower().startswith("deg")
        elif section == "root":
            if key == "order":
                root_order = [w.upper() for w in words[1:]]
            elif key == "axis":
                root_axis = words[1].upper()
            elif key == "orientation":
                root_orientation = _floats(path, n, words[1:], 3, "root orientation")
        elif section == "bonedata":
            if key == "begin":
                bone = AsfBone(name="")
            elif key == "end":
                if bone is None or not bone.name:
                    raise InputFileError(path, f"line {n}: a bone block has no name")
                bones[bone.name] = bone
                bone = None
            elif bone is not None:
                _read_bone_line(path, n, bone, key, words)
        elif section == "hierarchy":
            if key in ("begin", "end"):
                continue
            children.setdefault(words[0], []).extend(words[1:])
    _check_hierarchy(path, bones, children)
    return AsfSkeleton(str(path), bones, children, length_unit, degrees, root_order, root_axis, root_orientation)


def _read_bone_line(path, n: int, bone: AsfBone, key: str, words: list[str]) -> None:
    """One line of a :bonedata block into ``bone`` (line ``n`` of ``path`` for messages)."""
    if key == "name":
        bone.name = words[1]
    elif key == "direction":
        bone.direction = _floats(path, n, words[1:], 3, f"direction of '{bone.name}'")
    elif key == "length":
        bone.length = float(_floats(path, n, words[1:], 1, f"length of '{bone.name}'")[0])
    elif key == "axis":
        bone.axis = _floats(path, n, words[1:], 3, f"axis of '{bone.name}'")
        bone.axis_order = words[4].upper() if len(words) > 4 else "XYZ"
    elif key == "dof":
        bone.dof = [w.lower() for w in words[1:]]


def _check_hierarchy(path, bones: dict, children: dict) -> None:
    """Raise InputFileError unless the file has bones, a root line, and defines every bone it links."""
    if not bones:
        raise InputFileError(path, "no :bonedata bones: not an ASF skeleton file")
    if "root" not in children:
        raise InputFileError(path, "the :hierarchy section has no 'root' line")
    for parent, kids in children.items():
        for name in [parent, *kids]:
            if name != "root" and name not in bones:
                raise InputFileError(path, f"the hierarchy names bone '{name}', which :bonedata does not define")


def load_amc(asf, path) -> SourceMotion:
    """Read an AMC motion for the skeleton ``asf`` (an :class:`AsfSkeleton` or a path to one)."""
    if not isinstance(asf, AsfSkeleton):
        asf = load_asf(asf)
    path = Path(path)
    frames = _read_amc_frames(path, _read_text(path, "an AMC motion"))
    names, parents, offsets, bone_of_joint = _joint_tree(asf)
    n_frames = len(frames)
    local_rot = np.broadcast_to(np.eye(3), (n_frames, len(names), 3, 3)).copy()
    to_rad = np.pi / 180.0 if asf.angles_in_degrees else 1.0

    root_values = _bone_values(path, frames, "root", len(asf.root_order))
    trans = np.zeros((n_frames, 3))
    rot_axes, rot_cols = [], []
    for k, channel in enumerate(asf.root_order):
        if channel.startswith("T"):
            trans[:, "XYZ".index(channel[1])] = root_values[:, k]
        else:
            rot_axes.append(channel[1].lower())
            rot_cols.append(k)
    c_root = Rotation.from_euler(asf.root_axis.lower(), asf.root_orientation * to_rad).as_matrix()
    if rot_axes:
        m_root = Rotation.from_euler("".join(rot_axes), root_values[:, rot_cols] * to_rad).as_matrix()
        local_rot[:, 0] = c_root @ m_root @ c_root.T

    for j, bone_name in enumerate(bone_of_joint):
        bone = asf.bones.get(bone_name) if bone_name else None
        if bone is None or not bone.dof:
            continue
        values = _bone_values(path, frames, bone.name, len(bone.dof))
        angles = np.zeros((n_frames, len(bone.dof)))
        axes = ""
        for k, dof in enumerate(bone.dof):
            if dof[0] != "r":
                raise InputFileError(
                    asf.path, f"bone '{bone.name}' has translation dof '{dof}', which is not supported"
                )
            axes += dof[1]
            angles[:, k] = values[:, k] * to_rad
        c = Rotation.from_euler(bone.axis_order.lower(), bone.axis * to_rad).as_matrix()
        m = Rotation.from_euler(axes, angles).as_matrix()
        local_rot[:, j] = c @ m @ c.T

    motion = SourceMotion(
        path=str(path),
        names=names,
        parents=parents,
        offsets=offsets,
        local_rot=local_rot,
        root_pos=trans,
        fps=120.0,
        unit_to_metres=INCH / asf.length_unit,
        meta={"skeleton": asf.path},
    )
    motion.check_finite()
    return motion


def _joint_tree(asf: AsfSkeleton):
    """Joints at bone starts, depth first from the root, plus an end joint per leaf bone."""
    names, parents, offsets, bone_of_joint = ["root"], [-1], [np.zeros(3)], [None]

    def visit(bone_name, parent_joint, parent_bone):
        offset = np.zeros(3) if parent_bone is None else parent_bone.direction * parent_bone.length
        bone = asf.bones[bone_name]
        names.append(bone_name)
        parents.append(parent_joint)
        offsets.append(offset)
        bone_of_joint.append(bone_name)
        index = len(names) - 1
        kids = asf.children.get(bone_name, [])
        for kid in kids:
            visit(kid, index, bone)
        if not kids:
            names.append(f"{bone_name}_end")
            parents.append(index)
            offsets.append(bone.direction * bone.length)
            bone_of_joint.append(None)

    for kid in asf.children["root"]:
        visit(kid, 0, None)
    return names, parents, np.array(offsets, dtype=np.float64), bone_of_joint


def _read_amc_frames(path: Path, lines: list[str]) -> list[dict[str, list[str]]]:
    frames: list[dict[str, list[str]]] = []
    for n, raw in enumerate(lines, start=1):
        line = raw.strip()
        if not line or line.startswith("#") or line.startswith(":"):
            continue
        words = line.split()
        if len(words) == 1 and words[0].isdigit():
            frames.append({})
            continue
        if not frames:
            raise InputFileError(path, f"line {n}: bone values before the first frame number: not an AMC file")
        frames[-1][words[0]] = words[1:]
    if not frames:
        raise InputFileError(path, "no frames: the AMC file is empty or not an AMC file")
    return frames


def _bone_values(path: Path, frames, bone: str, count: int) -> np.ndarray:
    out = np.empty((len(frames), count))
    for i, frame in enumerate(frames):
        values = frame.get(bone)
        if values is None or len(values) != count:
            found = "missing" if values is None else f"{len(values)} values"
            raise InputFileError(path, f"frame {i + 1}: bone '{bone}' needs {count} values, {found} (truncated?)")
        try:
            out[i] = [float(v) for v in values]
        except ValueError:
            raise InputFileError(path, f"frame {i + 1}: bone '{bone}' has a value that is not a number") from None
    return out
