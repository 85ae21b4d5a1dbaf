# SPDX-License-Identifier: GPL-3.0-or-later
"""A simple visible body for the dancer: a capsule-like tube per bone and a head, skinned to the bones.

One mesh object, parented to the armature with an Armature modifier and one vertex group per bone
(weight 1), so any renderer shows the dance without a character model.
"""

import bmesh
import bpy
from mathutils import Matrix, Vector

RADIUS = {"spine": 0.075, "neck": 0.045, "collar": 0.045, "shoulder": 0.045, "elbow": 0.04, "hip": 0.065}
DEFAULT_RADIUS = 0.045
HEAD_RADIUS = 0.1
SKIN = (0.85, 0.55, 0.35, 1.0)


def _radius(bone_name: str) -> float:
    return next((r for key, r in RADIUS.items() if key in bone_name), DEFAULT_RADIUS)


def _tube(bm, deform, group: int, head: Vector, tail: Vector, radius: float) -> None:
    """A tapered 8-sided tube from ``head`` to ``tail``, all of it weighted to vertex group ``group``."""
    # create_cone builds along +z around the origin: rotate z onto the bone, centre on it.
    align = Vector((0, 0, 1)).rotation_difference(tail - head).to_matrix().to_4x4()
    where = Matrix.Translation((head + tail) / 2) @ align
    made = bmesh.ops.create_cone(
        bm, cap_ends=True, segments=8, radius1=radius, radius2=radius * 0.85, depth=(tail - head).length, matrix=where
    )
    for v in made["verts"]:
        v[deform][group] = 1.0


def add_body(context, armature, name: str = "PC-Dance Body"):
    """Add the body mesh for ``armature`` (rest pose) and bind it; returns the mesh object."""
    bm = bmesh.new()
    deform = bm.verts.layers.deform.verify()
    groups = {}
    for k, bone in enumerate(armature.data.bones):
        groups[bone.name] = k
        head, tail = Vector(bone.head_local), Vector(bone.tail_local)
        length = (tail - head).length
        if length < 1e-4:
            continue
        if bone.name == "pelvis" and {"l_hip", "r_hip"} <= set(armature.data.bones.keys()):
            # The hips: a bar between the hip joints, so the legs meet the body.
            left = Vector(armature.data.bones["l_hip"].head_local)
            right = Vector(armature.data.bones["r_hip"].head_local)
            _tube(bm, deform, k, left, right, RADIUS["hip"])
        if bone.name == "head":
            made = bmesh.ops.create_uvsphere(
                bm, u_segments=12, v_segments=8, radius=HEAD_RADIUS, matrix=Matrix.Translation(tail)
            )
            for v in made["verts"]:
                v[deform][k] = 1.0
        else:
            _tube(bm, deform, k, head, tail, _radius(bone.name))
    mesh = bpy.data.meshes.new(name)
    bm.to_mesh(mesh)
    bm.free()
    material = bpy.data.materials.new(f"{name} Skin")
    material.diffuse_color = SKIN
    mesh.materials.append(material)
    body = bpy.data.objects.new(name, mesh)
    for bone_name in groups:
        body.vertex_groups.new(name=bone_name)
    context.collection.objects.link(body)
    body.parent = armature
    modifier = body.modifiers.new("Armature", "ARMATURE")
    modifier.object = armature
    return body
