#!/usr/bin/env python3
"""Render reference cases (`reyes-case/1`, ../shared/cases/README.md) with Blender's Cycles.

Run with Blender as a Python module (see the README's "Reference images" set-up):

    .venv-blender/bin/python tools/blender_reference.py tests/cases/*.json --out-dir tests/reference

Each case becomes NAME.exr (linear Rec.709 RGBA, half float, ZIP) and NAME.png (sRGB, for
looking at) in the output folder. The script follows the case format's conventions, which are
also the traps of a naive Blender set-up:

- Cycles on the CPU, fixed seed, no denoiser, no adaptive sampling, no light threshold (its
  default 0.01 darkens dim lights), `max_bounces` = the case's `bounces` (default 0: direct
  light only), transparent bounces kept so alpha blending works;
- view transform Standard, look None, exposure 0, no dithering (the EXR is linear anyway);
- pixel filter Blackman-Harris 1.5 px (our width 3) or box 1 px;
- lights in Blender's units with radius 0 and sun angle 0 (hard shadows), soft falloff off;
- the world frame is glTF's (+Y up); Blender's Z-up world is (x, -z, y) of it;
- glTF animation time t is Blender frame t * 24 (the importer's mapping), so case frame f is
  Blender frame f - 1; the case's `animation` (default the first) is made the active action of
  what it moves (the importer stashes every animation in a muted NLA track); glTF LINEAR
  rotations, of objects and of pose bones, are resampled densely with slerp, since Blender
  interpolates quaternion channels one by one;
- motion blur: a box shutter curve, and every mesh, camera and empty blurred with 4 motion
  steps (a skinned or mesh-cached mesh deforms over the shutter: Cycles' deformation blur);
  Blender's shutter is made 0.8 % longer and its frame moved by a few thousandths of a frame,
  so that the times Cycles' shutter table gives rays cover the case's shutter (cycles_shutter);
- the background is seen by camera rays only and lights nothing;
- USD gprims bound to no material that author displayColor get the default surface with
  its base colour read from the colour attribute Blender's importer makes of it (constant or
  varying as authored); others the default grey 0.8;
- USD subdivision meshes' holeIndices (which Blender's importer does not read; they are read
  with the checkout's `.venv-usd`, or `$REYES_PYTHON`) are cut after subdividing: those faces
  stay in the cage, so their neighbours keep the limit shape, and a transparent material is
  what their subdivided surface shows;
- the auto camera frames the meshes as posed at the frame (skins, shape keys, mesh caches),
  by their cage points;
- native scene files (`reyes-scene/1`) are rebuilt here: bicubic patches (every RenderMan
  basis, 32 quads a side at 320x240 and as many more as the frame is larger: 192 at
  1920x1080) and bilinear patches tessellated with analytic normals, polygon meshes, the
  native materials and `include`s.
"""

import argparse
import json
import math
import os
import struct
import subprocess
import sys
from pathlib import Path

import bpy
import numpy as np
from mathutils import Matrix, Quaternion, Vector

FPS = 24
# glTF / reyes world (x, y, z) -> Blender world (x, -z, y).
Y_UP_TO_Z_UP = Matrix(((1, 0, 0, 0), (0, 0, -1, 0), (0, 1, 0, 0), (0, 0, 0, 1)))
# How reyes turns a patch file on its own (Newell's Z-up teapot) into the Y-up world:
# (x, y, z) -> (x, z, -y).
Z_UP_TO_Y_UP = np.array([[1, 0, 0, 0], [0, 0, 1, 0], [0, -1, 0, 0], [0, 0, 0, 1]], float)
# Quads per patch side when tessellating bicubic patches in a 320x240 frame (the cases' size):
# the teapot's facets are about a pixel wide there (median 1.2, at most 4). Larger frames scale
# it (patch_tessellation).
PATCH_TESSELLATION = 32
PATCH_TESSELLATION_FRAME = (320, 240)
# Cycles' motion steps (2^(n - 1) transform samples over the shutter, moved between in straight
# lines): 4 (8 samples) for objects, whose deforming meshes keep a copy of their points per
# sample; 7 (64) for the camera, which costs nothing. An orbiting camera sampled 8 times over a
# 30 degree shutter cuts its arc by chords 3.75 degrees long, which darkens and shortens the
# streaks (0.018 in FLIP on the turntable's silhouettes at 1080p); reyes keys an orbit at most
# 1 degree apart.
MOTION_STEPS = 4
CAMERA_MOTION_STEPS = 7
# Entries of Cycles' shutter table (SHUTTER_TABLE_SIZE): see cycles_shutter.
SHUTTER_TABLE_SIZE = 256
# Catmull-Clark level standing in for the limit surface (the case format says 4).
SUBDIVISION_LEVEL = 4


class CaseError(Exception):
    """A case or scene file this script cannot render, with the file named."""


def to_blender_point(p):
    return Vector((p[0], -p[2], p[1]))


# ---------------------------------------------------------------------------------------------
# Scene set-up


def reset_scene():
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.engine = "CYCLES"
    scene.render.fps = FPS
    scene.render.fps_base = 1.0
    return scene


def configure_render(scene, case, samples):
    cycles = scene.cycles
    cycles.device = "CPU"
    cycles.samples = samples
    cycles.use_denoising = False
    cycles.use_adaptive_sampling = False
    cycles.light_sampling_threshold = 0.0
    cycles.seed = 0
    cycles.use_animated_seed = False
    cycles.sample_clamp_direct = 0.0
    cycles.sample_clamp_indirect = 0.0
    bounces = int(case.get("bounces") or 0)
    cycles.max_bounces = bounces
    cycles.diffuse_bounces = bounces
    cycles.glossy_bounces = bounces
    cycles.transmission_bounces = bounces
    cycles.volume_bounces = bounces
    cycles.transparent_max_bounces = 64
    cycles.caustics_reflective = bounces > 0
    cycles.caustics_refractive = bounces > 0
    if case.get("filter") == "box":
        cycles.pixel_filter_type = "BOX"
        cycles.filter_width = 1.0
    else:
        cycles.pixel_filter_type = "BLACKMAN_HARRIS"
        cycles.filter_width = 1.5
    cycles.film_exposure = 1.0
    render = scene.render
    width, height = case["resolution"]
    render.resolution_x = int(width)
    render.resolution_y = int(height)
    render.resolution_percentage = 100
    render.pixel_aspect_x = 1.0
    render.pixel_aspect_y = 1.0
    render.film_transparent = False
    render.dither_intensity = 0.0
    render.use_persistent_data = False
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.look = "None"
    scene.view_settings.exposure = 0.0
    scene.view_settings.gamma = 1.0
    scene.display_settings.display_device = "sRGB"
    scene.sequencer_colorspace_settings.name = "sRGB"


def set_background(scene, color):
    """A world seen by camera rays only: constant radiance that lights nothing."""
    world = bpy.data.worlds.new("case-background")
    scene.world = world
    nodes = world.node_tree.nodes
    links = world.node_tree.links
    nodes.clear()
    out = nodes.new("ShaderNodeOutputWorld")
    seen = nodes.new("ShaderNodeBackground")
    seen.inputs["Color"].default_value = (*color, 1.0)
    seen.inputs["Strength"].default_value = 1.0
    dark = nodes.new("ShaderNodeBackground")
    dark.inputs["Color"].default_value = (0, 0, 0, 1)
    path = nodes.new("ShaderNodeLightPath")
    mix = nodes.new("ShaderNodeMixShader")
    links.new(path.outputs["Is Camera Ray"], mix.inputs["Fac"])
    links.new(dark.outputs["Background"], mix.inputs[1])
    links.new(seen.outputs["Background"], mix.inputs[2])
    links.new(mix.outputs["Shader"], out.inputs["Surface"])
    world.cycles_visibility.diffuse = False
    world.cycles_visibility.glossy = False
    world.cycles_visibility.transmission = False
    world.cycles_visibility.scatter = False
    try:
        world.cycles.sampling_method = "NONE"
    except (AttributeError, TypeError):
        pass


# ---------------------------------------------------------------------------------------------
# Materials


def new_material(name):
    mat = bpy.data.materials.new(name)
    mat.node_tree.nodes.clear()
    out = mat.node_tree.nodes.new("ShaderNodeOutputMaterial")
    return mat, out


def lambert_material(name, color, texture_socket=None):
    """A Lambert (Diffuse BSDF, roughness 0) of `color`, or of the node socket given."""
    mat, out = new_material(name)
    diffuse = mat.node_tree.nodes.new("ShaderNodeBsdfDiffuse")
    diffuse.inputs["Color"].default_value = (*color, 1.0)
    diffuse.inputs["Roughness"].default_value = 0.0
    mat.node_tree.links.new(diffuse.outputs["BSDF"], out.inputs["Surface"])
    return mat


def principled_material(name, base_color, metallic, roughness, emissive=(0, 0, 0)):
    mat, out = new_material(name)
    bsdf = mat.node_tree.nodes.new("ShaderNodeBsdfPrincipled")
    bsdf.inputs["Base Color"].default_value = (*base_color, 1.0)
    bsdf.inputs["Metallic"].default_value = metallic
    bsdf.inputs["Roughness"].default_value = roughness
    bsdf.inputs["IOR"].default_value = 1.5
    bsdf.inputs["Emission Color"].default_value = (*emissive, 1.0)
    bsdf.inputs["Emission Strength"].default_value = 1.0 if any(emissive) else 0.0
    mat.node_tree.links.new(bsdf.outputs["BSDF"], out.inputs["Surface"])
    return mat


def default_surface():
    """The default surface of objects without a material: Blender's (and reyes') Principled
    BSDF with base colour 0.8, metallic 0, roughness 0.5. Cycles' own fallback for an object
    without material is a diffuse 0.8, which is not the same."""
    mat = bpy.data.materials.get("case-default-surface")
    return mat or principled_material("case-default-surface", (0.8, 0.8, 0.8), 0.0, 0.5)


def with_opacity(mat, opacity):
    """Mixes the material's surface with a transparent BSDF by the opacity (as reyes'
    `opacity`: 1 opaque)."""
    if all(o >= 1.0 for o in opacity):
        return mat
    tree = mat.node_tree
    out = next(n for n in tree.nodes if n.type == "OUTPUT_MATERIAL")
    link = out.inputs["Surface"].links[0]
    surface = link.from_socket
    transparent = tree.nodes.new("ShaderNodeBsdfTransparent")
    mix = tree.nodes.new("ShaderNodeMixShader")
    mix.inputs["Fac"].default_value = sum(opacity) / 3.0
    tree.links.new(transparent.outputs["BSDF"], mix.inputs[1])
    tree.links.new(surface, mix.inputs[2])
    tree.links.new(mix.outputs["Shader"], out.inputs["Surface"])
    return mat


def texture_node(mat, ref, base_dir):
    """An image texture node for a native texture reference (sRGB colour by default), on the
    first UV map, with the reference's wrap mode."""
    node = mat.node_tree.nodes.new("ShaderNodeTexImage")
    node.image = bpy.data.images.load(str((Path(base_dir) / ref["path"]).resolve()))
    node.image.colorspace_settings.name = "Non-Color" if ref.get("color_space") == "linear" else "sRGB"
    node.extension = {"repeat": "REPEAT", "clamp": "EXTEND", "mirror": "MIRROR"}[ref.get("wrap_s", "repeat")]
    node.interpolation = "Linear"
    return node


def native_material(spec, where, base_dir):
    kind = spec.get("type")
    name = spec.get("name", "material")
    texture = spec.get("color_texture") or spec.get("base_color_texture")
    if texture and kind not in ("matte", "metallic_roughness", "plastic"):
        raise CaseError(f"{where}: a colour texture on {kind!r} is not supported by this script")
    if kind == "matte":
        mat = lambert_material(name, spec.get("color", [0.8, 0.8, 0.8]))
    elif kind == "constant":
        mat, out = new_material(name)
        emission = mat.node_tree.nodes.new("ShaderNodeEmission")
        emission.inputs["Color"].default_value = (*spec.get("color", [1, 1, 1]), 1.0)
        emission.inputs["Strength"].default_value = 1.0
        mat.node_tree.links.new(emission.outputs["Emission"], out.inputs["Surface"])
    elif kind == "metallic_roughness":
        mat = principled_material(
            name,
            spec.get("base_color", [0.8, 0.8, 0.8]),
            spec.get("metallic", 0.0),
            spec.get("roughness", 0.5),
            spec.get("emissive", [0, 0, 0]),
        )
    elif kind == "plastic":
        # RenderMan plastic has no exact Cycles twin: kd * colour Lambert plus ks * specular
        # colour GGX. Cases comparing against Cycles use `materials: "diffuse"` for it.
        print(f"{where}: plastic is approximated (Lambert + GGX)", file=sys.stderr)
        mat, out = new_material(name)
        tree = mat.node_tree
        kd = spec.get("kd", 0.5)
        ks = spec.get("ks", 0.5)
        color = spec.get("color", [0.8, 0.8, 0.8])
        diffuse = tree.nodes.new("ShaderNodeBsdfDiffuse")
        diffuse.inputs["Color"].default_value = (*[kd * c for c in color], 1.0)
        glossy = tree.nodes.new("ShaderNodeBsdfAnisotropic")
        glossy.inputs["Color"].default_value = (*[ks * c for c in spec.get("specular_color", [1, 1, 1])], 1.0)
        glossy.inputs["Roughness"].default_value = spec.get("roughness", 0.1)
        add = tree.nodes.new("ShaderNodeAddShader")
        tree.links.new(diffuse.outputs[0], add.inputs[0])
        tree.links.new(glossy.outputs[0], add.inputs[1])
        tree.links.new(add.outputs[0], out.inputs["Surface"])
        # `materials: "diffuse"` takes the plastic's colour, not kd times it.
        mat["case_base_color"] = list(color)
    else:
        raise CaseError(f"{where}: material type {kind!r} is not known")
    if texture:
        # The texture multiplies the colour factor, as glTF's base colour does.
        tree = mat.node_tree
        shader = next(n for n in tree.nodes if n.type in ("BSDF_DIFFUSE", "BSDF_PRINCIPLED"))
        socket = shader.inputs["Base Color" if shader.type == "BSDF_PRINCIPLED" else "Color"]
        image = texture_node(mat, texture, base_dir)
        multiply = tree.nodes.new("ShaderNodeMix")
        multiply.data_type = "RGBA"
        multiply.blend_type = "MULTIPLY"
        multiply.inputs["Factor"].default_value = 1.0
        multiply.inputs["A"].default_value = socket.default_value
        tree.links.new(image.outputs["Color"], multiply.inputs["B"])
        tree.links.new(multiply.outputs["Result"], socket)
    opacity = spec.get("opacity", 1.0)
    if isinstance(opacity, (int, float)):
        opacity = [opacity] * 3
    return with_opacity(mat, opacity)


def base_color_of(mat):
    """(colour, socket feeding the base colour or None) of a material built by an importer."""
    if mat and "case_base_color" in mat:
        return tuple(mat["case_base_color"]), None
    if not mat or not mat.node_tree:
        color = tuple(mat.diffuse_color[:3]) if mat else (0.8, 0.8, 0.8)
        return color, None
    for node in mat.node_tree.nodes:
        for input_name in ("Base Color", "Color"):
            if node.type in ("BSDF_PRINCIPLED", "BSDF_DIFFUSE") and input_name in node.inputs:
                socket = node.inputs[input_name]
                color = tuple(socket.default_value[:3])
                feed = socket.links[0].from_socket if socket.links else None
                return color, feed
        if node.type == "EMISSION":
            return tuple(node.inputs["Color"].default_value[:3]), None
    return (0.8, 0.8, 0.8), None


def make_diffuse(mat):
    """Replaces the surface of `mat` by a Lambert of its base colour (and whatever feeds it:
    the base-colour texture), dropping opacity: the case's `materials: "diffuse"`."""
    color, feed = base_color_of(mat)
    tree = mat.node_tree
    for node in list(tree.nodes):
        if node.type == "OUTPUT_MATERIAL":
            tree.nodes.remove(node)
    out = tree.nodes.new("ShaderNodeOutputMaterial")
    diffuse = tree.nodes.new("ShaderNodeBsdfDiffuse")
    diffuse.inputs["Color"].default_value = (*color, 1.0)
    diffuse.inputs["Roughness"].default_value = 0.0
    if feed is not None:
        tree.links.new(feed, diffuse.inputs["Color"])
    tree.links.new(diffuse.outputs["BSDF"], out.inputs["Surface"])
    out.is_active_output = True


# The colour attribute Blender's USD importer makes of a gprim's displayColor primvar.
DISPLAY_COLOR = "displayColor"


def display_color_material(mode):
    """The surface of a USD gprim bound to no material that authors displayColor: the default
    surface (Lambert in `materials: "diffuse"`) with its base colour read from the colour
    attribute, constant or varying as authored (the case format's `materials`)."""
    name = f"case-display-color-{mode}"
    mat = bpy.data.materials.get(name)
    if mat:
        return mat
    if mode == "diffuse":
        mat = lambert_material(name, (0.8, 0.8, 0.8))
    else:
        mat = principled_material(name, (0.8, 0.8, 0.8), 0.0, 0.5)
    tree = mat.node_tree
    shader = next(n for n in tree.nodes if n.type in ("BSDF_DIFFUSE", "BSDF_PRINCIPLED"))
    attribute = tree.nodes.new("ShaderNodeAttribute")
    attribute.attribute_type = "GEOMETRY"
    attribute.attribute_name = DISPLAY_COLOR
    socket = shader.inputs["Base Color" if shader.type == "BSDF_PRINCIPLED" else "Color"]
    tree.links.new(attribute.outputs["Color"], socket)
    return mat


def apply_materials_mode(case):
    mode = case.get("materials", "file")
    meshes = [o for o in bpy.data.objects if o.type == "MESH"]
    if mode == "diffuse":
        for mat in bpy.data.materials:
            if mat.name != "case-default-surface":
                make_diffuse(mat)
        fallback = lambert_material("case-default-diffuse", (0.8, 0.8, 0.8))
    elif mode == "file":
        fallback = default_surface()
    else:
        raise CaseError(f"materials {mode!r} is not known")
    for ob in meshes:
        if not ob.material_slots or all(s.material is None for s in ob.material_slots):
            ob.data.materials.clear()
            has_color = DISPLAY_COLOR in ob.data.color_attributes
            ob.data.materials.append(display_color_material(mode) if has_color else fallback)
        elif mode == "diffuse":
            for slot in ob.material_slots:
                if slot.material is None:
                    slot.material = fallback


# ---------------------------------------------------------------------------------------------
# Native scenes (reyes-scene/1)

BASES = {
    "bezier": (np.array([[-1, 3, -3, 1], [3, -6, 3, 0], [-3, 3, 0, 0], [1, 0, 0, 0]], float), 3),
    "b-spline": (np.array([[-1, 3, -3, 1], [3, -6, 3, 0], [-3, 0, 3, 0], [1, 4, 1, 0]], float) / 6, 1),
    "catmull-rom": (np.array([[-1, 3, -3, 1], [2, -5, 4, -1], [-1, 0, 1, 0], [0, 2, 0, 0]], float) / 2, 1),
    "hermite": (np.array([[2, 1, -2, 1], [-3, -2, 3, -1], [0, 1, 0, 0], [1, 0, 0, 0]], float), 2),
    "power": (np.eye(4), 4),
}


def read_array(value, base_dir, kind, where):
    """A native geometry array, inline or a buffer reference, as a numpy array."""
    if isinstance(value, dict):
        width = {"vec3": 3, "vec2": 2, "u32": 1}[kind]
        data = (Path(base_dir) / value["buffer"]).read_bytes()
        offset = int(value.get("byte_offset", 0))
        count = int(value["count"])
        dtype = "<u4" if kind == "u32" else "<f4"
        end = offset + 4 * width * count
        if end > len(data):
            raise CaseError(f"{where}: buffer {value['buffer']} is too short")
        arr = np.frombuffer(data[offset:end], dtype=dtype)
        return arr.reshape(count, width) if width > 1 else arr
    return np.array(value, dtype=np.uint32 if kind == "u32" else float)


def read_transform(spec):
    """A native transform (column-major matrix, or T·R·S) as a numpy 4x4 in the glTF frame."""
    if not spec:
        return np.eye(4)
    if "matrix" in spec:
        return np.array(spec["matrix"], float).reshape(4, 4).T
    t = np.eye(4)
    t[:3, 3] = spec.get("translation", [0, 0, 0])
    r = np.eye(4)
    if "rotation" in spec:
        x, y, z, w = spec["rotation"]
        r[:3, :3] = np.array(Quaternion((w, x, y, z)).normalized().to_matrix())
    elif "rotate_deg" in spec:
        axis = Vector(spec["rotate_deg"]["axis"]).normalized()
        r[:3, :3] = np.array(Matrix.Rotation(math.radians(spec["rotate_deg"]["angle"]), 3, axis))
    s = np.diag([*spec.get("scale", [1, 1, 1]), 1.0])
    return t @ r @ s


def bicubic_grid(geometry, mu, mv, n):
    """Points and normals of a bicubic patch (16 x 3 control values, u fastest) on an
    (n+1) x (n+1) grid, with analytic normals dP/du x dP/dv (nudged inwards where a patch
    corner is degenerate)."""
    g = geometry.reshape(4, 4, 3)  # [v][u]
    t = np.linspace(0.0, 1.0, n + 1)

    def powers(t):
        return np.stack([t**3, t**2, t, np.ones_like(t)], axis=-1)

    def dpowers(t):
        return np.stack([3 * t**2, 2 * t, np.ones_like(t), np.zeros_like(t)], axis=-1)

    # Coefficient tensor: C[a][b] = (Mu^T... ) so that P(u, v) = U Mu G_u,v Mv^T V^T.
    gu = np.transpose(g, (1, 0, 2))  # [u][v]
    coeff = np.einsum("ia,abk,jb->ijk", mu, gu, mv)  # U-power i, V-power j

    def evaluate(uu, vv, du=False, dv=False):
        pu = dpowers(uu) if du else powers(uu)
        pv = dpowers(vv) if dv else powers(vv)
        return (pv[..., :, None] * np.tensordot(pu, coeff, axes=(-1, 0))).sum(axis=-2)

    uu, vv = np.meshgrid(t, t, indexing="xy")  # [v][u]
    points = evaluate(uu, vv)
    normals = np.cross(evaluate(uu, vv, du=True), evaluate(uu, vv, dv=True))
    length = np.linalg.norm(normals, axis=-1)
    scale = max(np.abs(points).max(), 1e-12)
    bad = length < 1e-7 * scale * scale
    if bad.any():
        eps = 1e-3
        ub = np.clip(uu[bad], eps, 1 - eps)
        vb = np.clip(vv[bad], eps, 1 - eps)
        normals[bad] = np.cross(evaluate(ub, vb, du=True), evaluate(ub, vb, dv=True))
        length = np.linalg.norm(normals, axis=-1)
    normals = normals / np.maximum(length, 1e-30)[..., None]
    return points.reshape(-1, 3), normals.reshape(-1, 3)


def grid_faces(n, offset):
    """The n x n quads of an (n+1) x (n+1) grid of points numbered from offset, u fastest: an
    (n*n, 4) array."""
    a = offset + (np.arange(n)[:, None] * (n + 1) + np.arange(n)[None, :]).ravel()
    return np.stack([a, a + 1, a + n + 2, a + n + 1], axis=-1)


def patch_tessellation(width, height):
    """Quads per patch side for a width x height frame: PATCH_TESSELLATION at 320x240 (so the
    cases' references keep their geometry), and in proportion to the frame beyond it (the larger
    ratio, whichever way the camera fits its field of view), so a patch's facets stay as many
    pixels wide. Cycles shades a facet with normals interpolated linearly and draws its
    silhouette as chords: at 1920x1080, 32 quads left the teapot's front-facing facets 5.5
    pixels wide at the median and up to 18 (192 quads: 0.9 and 3), and its still differed from
    one at 128 quads by more than reyes' does (README, "bench_vs_cycles")."""
    w, h = PATCH_TESSELLATION_FRAME
    return math.ceil(PATCH_TESSELLATION * max(width / w, height / h, 1.0))


def patches_mesh(patches, mu, mv, n=None):
    """One mesh of the patches, n quads a side each (default: patch_tessellation() of the
    scene's frame)."""
    render = bpy.context.scene.render
    n = n or patch_tessellation(render.resolution_x, render.resolution_y)
    points, normals, faces = [], [], []
    for geometry in patches:
        p, nrm = bicubic_grid(geometry, mu, mv, n)
        faces.append(grid_faces(n, sum(len(x) for x in points)))
        points.append(p)
        normals.append(nrm)
    return np.concatenate(points), np.concatenate(normals), np.concatenate(faces)


def bases_of(spec, where):
    u = spec.get("u_basis", spec.get("basis", "bezier"))
    v = spec.get("v_basis", spec.get("basis", "bezier"))
    if u not in BASES or v not in BASES:
        raise CaseError(f"{where}: basis {u!r}/{v!r} is not known")
    return BASES[u], BASES[v]


def patch_mesh_patches(spec, points, where):
    """The 16-point patches of a RenderMan bicubic patch mesh."""
    (mu, su), (mv, sv) = bases_of(spec, where)
    nu, nv = int(spec["nu"]), int(spec["nv"])
    grid = points.reshape(nv, nu, 3)

    def starts(n, step, wrap):
        return list(range(0, n, step)) if wrap else list(range(0, n - 3, step))

    patches = []
    for j0 in starts(nv, sv, spec.get("v_wrap", False)):
        for i0 in starts(nu, su, spec.get("u_wrap", False)):
            rows = [grid[(j0 + b) % nv][[(i0 + a) % nu for a in range(4)]] for b in range(4)]
            patches.append(np.concatenate(rows))
    return patches, mu, mv


def read_patch_file(path):
    """Bezier patches of a .bpt or Newell teaset file, as arrays of 16 points."""
    lines = [line.strip() for line in Path(path).read_text().splitlines() if line.strip()]
    tokens = lambda line: [t for t in line.replace(",", " ").split() if t]  # noqa: E731
    n = int(lines[0])
    if len(tokens(lines[1])) == 2:  # .bpt: "3 3" then 16 points per patch
        patches = []
        at = 1
        for _ in range(n):
            at += 1
            patches.append(np.array([[float(x) for x in tokens(lines[at + k])] for k in range(16)]))
            at += 16
        return patches
    indices = [[int(t) - 1 for t in tokens(lines[1 + i])] for i in range(n)]
    count = int(lines[1 + n])
    verts = np.array([[float(t) for t in tokens(lines[2 + n + i])] for i in range(count)])
    return [verts[idx] for idx in indices]


def mesh_object(name, points, counts, indices, normals=None, st=None, matrix=np.eye(4)):
    """A Blender mesh object from glTF-frame object-space data (faces as vertex counts and the
    concatenated vertex indices) and object-to-world matrix. Built with foreach_set from arrays,
    not from_pydata's tuples: a finely tessellated patch mesh has millions of loops."""
    counts = np.asarray(counts, np.int64)
    indices = np.asarray(indices, np.int64)
    if counts.sum() != len(indices) or (counts < 3).any() or (len(indices) and not 0 <= indices.min() <= indices.max() < len(points)):
        raise CaseError(f"{name}: the faces' vertex counts and indices do not agree with each other or the {len(points)} points")
    mesh = bpy.data.meshes.new(name)
    mesh.vertices.add(len(points))
    mesh.vertices.foreach_set("co", np.asarray(points, np.float32).ravel())
    mesh.loops.add(len(indices))
    mesh.polygons.add(len(counts))
    mesh.polygons.foreach_set("loop_start", (np.cumsum(counts) - counts).astype(np.int32))
    mesh.polygons.foreach_set("vertices", indices.astype(np.int32))
    mesh.update(calc_edges=True)
    mesh.validate()
    if normals is not None:
        mesh.shade_smooth()
        mesh.normals_split_custom_set_from_vertices(np.asarray(normals, np.float32).reshape(-1, 3))
    else:
        mesh.shade_flat()
    if st is not None:
        uv = mesh.uv_layers.new(name="st")
        loop_vertices = np.empty(len(mesh.loops), np.int32)
        mesh.loops.foreach_get("vertex_index", loop_vertices)
        uvs = np.asarray(st, np.float32)[loop_vertices] * (1, -1) + (0, 1)
        uv.data.foreach_set("uv", uvs.astype(np.float32).ravel())
    ob = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(ob)
    ob.matrix_world = Y_UP_TO_Z_UP @ Matrix(matrix.tolist())
    return ob


def native_primitive(name, spec, base_dir, matrix, where):
    kind = spec.get("type")
    tessellation = None  # patch_tessellation()'s
    if kind == "patch_file":
        patches = read_patch_file(Path(base_dir) / spec["path"])
        mu = mv = BASES["bezier"][0]
        control = np.concatenate(patches)
    elif kind == "bicubic_patches":
        (mu, _), (mv, _) = bases_of(spec, where)
        control = read_array(spec["points"], base_dir, "vec3", where)
        patches = list(control.reshape(-1, 16, 3))
    elif kind == "bicubic_patch_mesh":
        control = read_array(spec["points"], base_dir, "vec3", where)
        patches, mu, mv = patch_mesh_patches(spec, control, where)
    elif kind == "bilinear_patches":
        control = read_array(spec["points"], base_dir, "vec3", where)
        # A bilinear patch is a bicubic Bezier patch with its edges' thirds on the lines.
        patches = []
        for c in control.reshape(-1, 4, 3):
            w = np.linspace(0, 1, 4)
            rows = [(1 - b) * ((1 - w)[:, None] * c[0] + w[:, None] * c[1]) + b * ((1 - w)[:, None] * c[2] + w[:, None] * c[3]) for b in w]
            patches.append(np.concatenate(rows))
        mu = mv = BASES["bezier"][0]
        # Flat but for a twist: a few quads do.
        tessellation = 8
    elif kind == "polygon_mesh":
        points = read_array(spec["points"], base_dir, "vec3", where)
        counts = read_array(spec["face_vertex_counts"], base_dir, "u32", where)
        indices = read_array(spec["face_vertex_indices"], base_dir, "u32", where)
        normals = read_array(spec["normals"], base_dir, "vec3", where) if "normals" in spec else None
        st = read_array(spec["st"], base_dir, "vec2", where) if "st" in spec else None
        return mesh_object(name, points, counts, indices, normals, st, matrix)
    else:
        raise CaseError(f"{where}: primitive type {kind!r} is not supported by this script")
    points, normals, quads = patches_mesh(patches, mu, mv, tessellation)
    ob = mesh_object(name, points, np.full(len(quads), 4), quads.ravel(), normals, matrix=matrix)
    # The auto camera frames control points, as reyes does.
    ob["control_points"] = np.asarray(control).flatten().tolist()
    return ob


def import_native(path, matrix=np.eye(4), prefix="", material_override=None, depth=0):
    if depth > 16:
        raise CaseError(f"{path}: includes nested too deep")
    path = Path(path)
    doc = json.loads(path.read_text())
    if doc.get("format") != "reyes-scene/1":
        raise CaseError(f"{path}: format is not reyes-scene/1")
    base_dir = path.parent
    if depth == 0 and "camera" in doc:
        native_camera(doc["camera"])
    materials = {m["name"]: native_material(m, f"{path}: materials[{i}]", base_dir) for i, m in enumerate(doc.get("materials", []))}
    for i, entry in enumerate(doc.get("objects", [])):
        where = f"{path}: objects[{i}]"
        name = prefix + entry.get("name", f"object{i}")
        if "transform_samples" in entry:
            local = read_transform(entry["transform_samples"][0])
        else:
            local = read_transform(entry.get("transform"))
        world = matrix @ local
        mat = material_override or materials.get(entry.get("material"))
        if "include" in entry:
            override = materials.get(entry.get("material")) or material_override
            import_asset(base_dir / entry["include"], world, name + "/", override, depth + 1)
            continue
        ob = native_primitive(name, entry["primitive"], base_dir, world, where)
        if mat is not None:
            ob.data.materials.append(mat)
    return doc


def native_camera(spec):
    """The native scene's camera (perspective only), so a case's `camera: "file"` finds it."""
    if spec.get("type", "perspective") != "perspective":
        raise CaseError("native orthographic cameras are not supported by this script")
    if "look_at" in spec:
        la = spec["look_at"]
        matrix = look_at_matrix(la["eye"], la["target"], la.get("up", [0, 1, 0]))
    elif "transform_samples" in spec:
        matrix = read_transform(spec["transform_samples"][0])
    else:
        matrix = read_transform(spec.get("transform"))
    data = bpy.data.cameras.new("native-camera")
    data.sensor_fit = "VERTICAL"
    data.sensor_height = 24.0
    if "focal_length_mm" in spec:
        film_h = spec.get("film_back_mm", [36, 24])[1]
        yfov = 2 * math.atan(0.5 * film_h / spec["focal_length_mm"])
    else:
        yfov = math.radians(spec.get("yfov_deg", 40.0))
    data.lens = 12.0 / math.tan(yfov / 2)
    ob = bpy.data.objects.new("native-camera", data)
    bpy.context.scene.collection.objects.link(ob)
    ob.matrix_world = Y_UP_TO_Z_UP @ Matrix(matrix.tolist())


def import_asset(path, matrix, prefix, material_override, depth):
    """An included asset: its objects placed by `matrix` (glTF frame)."""
    suffix = Path(path).suffix.lower()
    if suffix == ".json":
        import_native(path, matrix, prefix, material_override, depth)
        return
    before = set(bpy.data.objects)
    if suffix == ".bpt" or suffix == "":
        spec = {"type": "patch_file", "path": Path(path).name}
        ob = native_primitive(prefix + Path(path).stem, spec, Path(path).parent, matrix @ Z_UP_TO_Y_UP, str(path))
        if material_override:
            ob.data.materials.append(material_override)
        return
    import_file(path)
    added = [o for o in bpy.data.objects if o not in before]
    # Imported objects sit in Blender's frame already: wrap the glTF-frame placement.
    place = Y_UP_TO_Z_UP @ Matrix(matrix.tolist()) @ Y_UP_TO_Z_UP.inverted()
    for ob in added:
        if ob.type in ("CAMERA", "LIGHT"):
            bpy.data.objects.remove(ob)
            continue
        if ob.parent is None:
            ob.matrix_world = place @ ob.matrix_world
        if material_override and ob.type == "MESH":
            ob.data.materials.clear()
            ob.data.materials.append(material_override)


# ---------------------------------------------------------------------------------------------
# Asset files


def import_file(path):
    suffix = Path(path).suffix.lower()
    if suffix in (".gltf", ".glb"):
        bpy.ops.import_scene.gltf(filepath=str(path), export_import_convert_lighting_mode="SPEC", import_shading="NORMALS")
    elif suffix == ".obj":
        bpy.ops.wm.obj_import(filepath=str(path), forward_axis="NEGATIVE_Z", up_axis="Y")
        apply_obj_creases(path, bpy.context.selected_objects)
        # OBJ faces without normals are flat-shaded (the case format's convention).
        for ob in bpy.context.selected_objects:
            if ob.type == "MESH" and not ob.data.has_custom_normals:
                for poly in ob.data.polygons:
                    poly.use_smooth = False
    elif suffix in (".usd", ".usda", ".usdc", ".usdz"):
        bpy.ops.wm.usd_import(filepath=str(path), import_subdivision=True, apply_unit_conversion_scale=True, import_all_materials=False, set_frame_range=False, create_world_material=False)
    elif suffix == ".json":
        import_native(path)
    elif suffix == ".bpt" or suffix == "":
        # A patch file on its own: Z-up, turned to Y-up as reyes loads it.
        native_primitive(Path(path).stem, {"type": "patch_file", "path": Path(path).name}, Path(path).parent, Z_UP_TO_Y_UP, str(path))
    else:
        raise CaseError(f"{path}: scene format not recognised")


def apply_obj_creases(path, objects):
    """OpenSubdiv `t crease 2/1/0 a b sharpness` tags (0-based vertex indices), which Blender's
    OBJ importer ignores, as edge creases (Blender's crease c is sharpness 10 c). Only for an
    OBJ that imports as one mesh, whose vertex order is the file's."""
    tags = []
    for line in Path(path).read_text(errors="replace").splitlines():
        words = line.split()
        if len(words) >= 6 and words[0] == "t" and words[1] == "crease":
            ints = [int(w) for w in words[3:-1]]
            tags.append((ints, float(words[-1])))
    meshes = [o for o in objects if o.type == "MESH"]
    if not tags:
        return
    if len(meshes) != 1:
        raise CaseError(f"{path}: crease tags on an OBJ of {len(meshes)} meshes are not supported")
    mesh = meshes[0].data
    edges = {tuple(sorted(e.vertices)): e.index for e in mesh.edges}
    crease = mesh.attributes.get("crease_edge") or mesh.attributes.new("crease_edge", "FLOAT", "EDGE")
    for chain, sharpness in tags:
        for a, b in zip(chain, chain[1:]):
            index = edges.get(tuple(sorted((a, b))))
            if index is None:
                raise CaseError(f"{path}: crease edge {a}-{b} is not an edge of the mesh")
            crease.data[index].value = min(sharpness / 10.0, 1.0)


def gltf_animation_names(path):
    """The names of a .gltf/.glb file's animations in file order (`animation<i>` for one
    without a name, as reyes lists them)."""
    data = Path(path).read_bytes()
    if data[:4] == b"glTF":
        length, kind = struct.unpack_from("<I4s", data, 12)
        if kind != b"JSON":
            raise CaseError(f"{path}: the first GLB chunk is not JSON")
        doc = json.loads(data[20 : 20 + length])
    else:
        doc = json.loads(data)
    return [a.get("name") or f"animation{i}" for i, a in enumerate(doc.get("animations", []))]


def select_animation(case, path):
    """Makes the case's `animation` (an index or a name; default 0, the first) the active
    action of every object it moves. Blender's importer makes the first animation active and
    stashes each in a muted NLA track named after it, which is where the chosen one is found."""
    names = gltf_animation_names(path)
    choice = case.get("animation")
    if choice is None:
        return
    if isinstance(choice, str):
        if choice not in names:
            raise CaseError(f"{path}: no animation named {choice!r} (it has {names})")
        name = choice
    else:
        if not 0 <= int(choice) < len(names):
            raise CaseError(f"{path}: animation {choice} asked for, the file has {len(names)}")
        name = names[int(choice)]
    found = False
    for ob in bpy.data.objects:
        ad = ob.animation_data
        if not ad:
            continue
        strips = [s for t in ad.nla_tracks if t.name == name for s in t.strips if s.action]
        if not strips:
            if ad.action is not None:
                print(f"{path}: {ob.name} is not moved by animation {name!r}: its action is kept", file=sys.stderr)
            continue
        ad.action = strips[0].action
        if ad.action_slot is None and ad.action_suitable_slots:
            ad.action_slot = ad.action_suitable_slots[0]
        found = True
    if not found:
        raise CaseError(f"{path}: the imported scene has no NLA track for animation {name!r}")


def resample_quaternion_actions(step=0.25):
    """Blender lerps quaternion channels one by one; glTF LINEAR means slerp. Replaces each
    rotation_quaternion channel group (an object's, or a pose bone's) by dense keys on the
    slerp path."""
    for ob in bpy.data.objects:
        ad = ob.animation_data
        if not ad or not ad.action:
            continue
        for layer in ad.action.layers:
            for strip in layer.strips:
                bag = strip.channelbag(ad.action_slot)
                if bag is None:
                    continue
                paths = sorted({fc.data_path for fc in bag.fcurves if fc.data_path.endswith("rotation_quaternion")})
                for path in paths:
                    curves = sorted((fc for fc in bag.fcurves if fc.data_path == path), key=lambda fc: fc.array_index)
                    resample_slerp(curves, step)


def resample_slerp(curves, step):
    """The four channels of one quaternion, LINEAR keys, resampled on the slerp path."""
    if len(curves) != 4 or any(kp.interpolation != "LINEAR" for fc in curves for kp in fc.keyframe_points):
        return
    frames = sorted({kp.co[0] for fc in curves for kp in fc.keyframe_points})
    keys = [Quaternion([fc.evaluate(f) for fc in curves]) for f in frames]
    dense = []
    for (f0, q0), (f1, q1) in zip(zip(frames, keys), zip(frames[1:], keys[1:])):
        count = max(1, int(math.ceil((f1 - f0) / step)))
        for k in range(count):
            a = k / count
            dense.append((f0 + a * (f1 - f0), q0.slerp(q1, a)))
    dense.append((frames[-1], keys[-1]))
    for c, fc in enumerate(curves):
        fc.keyframe_points.clear()
        fc.keyframe_points.add(len(dense))
        for kp, (f, q) in zip(fc.keyframe_points, dense):
            kp.co = (f, q[c])
            kp.interpolation = "LINEAR"
        fc.update()


# ---------------------------------------------------------------------------------------------
# Camera, lights, motion


def to_numpy(matrix):
    return np.array([list(row) for row in matrix], float)


def posed_points():
    """{mesh object name: its vertices as posed at the current frame} (skins, shape keys and
    mesh caches applied, in object space), of the cage: subdivision modifiers are held off
    while the scene is evaluated, as reyes frames a cage by its points."""
    held = [m for ob in bpy.data.objects if ob.type == "MESH" for m in ob.modifiers if m.type == "SUBSURF" and m.show_viewport]
    for m in held:
        m.show_viewport = False
    depsgraph = bpy.context.evaluated_depsgraph_get()
    depsgraph.update()
    posed = {}
    for ob in bpy.data.objects:
        if ob.type == "MESH":
            mesh = ob.evaluated_get(depsgraph).data
            posed[ob.name] = np.array([v.co[:] for v in mesh.vertices], float).reshape(-1, 3)
    for m in held:
        m.show_viewport = True
    return posed


def world_bound():
    """Bounding box (glTF frame) of every mesh's points as posed at the current frame (patch
    control points, cage vertices before subdivision), as reyes' auto camera takes it."""
    lo = np.full(3, np.inf)
    hi = np.full(3, -np.inf)
    to_y_up = Y_UP_TO_Z_UP.inverted()
    posed = posed_points()
    for ob in bpy.data.objects:
        if ob.type != "MESH":
            continue
        # Mesh vertices and control points are both in the object's (glTF-frame) space.
        m = to_numpy(to_y_up @ ob.matrix_world)
        if "control_points" in ob:
            pts = np.array(ob["control_points"], float).reshape(-1, 3)
        else:
            pts = posed[ob.name]
        if len(pts) == 0:
            continue
        w = pts @ m[:3, :3].T + m[:3, 3]
        lo = np.minimum(lo, w.min(axis=0))
        hi = np.maximum(hi, w.max(axis=0))
    if not np.isfinite(lo).all():
        return np.full(3, -0.5), np.full(3, 0.5)
    return lo, hi


def look_at_matrix(eye, target, up):
    """Camera-to-world (glTF frame) of a camera at eye looking at target, as glam's
    right-handed look-at inverted."""
    eye, target, up = (np.array(v, float) for v in (eye, target, up))
    f = target - eye
    f /= np.linalg.norm(f)
    s = np.cross(f, up)
    s /= np.linalg.norm(s)
    u = np.cross(s, f)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = s, u, -f, eye
    return m


def auto_camera(aspect):
    lo, hi = world_bound()
    centre = 0.5 * (lo + hi)
    radius = 0.5 * np.linalg.norm(hi - lo)
    if not radius > 0:
        radius = 1.0
    half_v = math.radians(20.0)
    half_fov = min(half_v, math.atan(math.tan(half_v) * aspect))
    distance = radius / math.sin(half_fov)
    d = np.array([math.sin(math.radians(45)) * math.cos(math.radians(30)), 0.5, math.cos(math.radians(45)) * math.cos(math.radians(30))])
    return centre + distance * d, centre, np.array([0.0, 1.0, 0.0]), 40.0


def setup_camera(scene, case, frame_offset):
    spec = case["camera"]
    width, height = case["resolution"]
    aspect = width / height
    cams = [o for o in bpy.data.objects if o.type == "CAMERA"]
    focal = None
    sensor_h = 24.0
    if spec == "file" and cams:
        cam = sorted(cams, key=lambda o: o.name)[0]
        target = np.array((Y_UP_TO_Z_UP.inverted() @ cam.matrix_world.translation)[:])
        data = cam.data
        if data.type == "PERSP":
            # Keep the file's vertical field of view whatever the image aspect.
            yfov = 2 * math.atan(0.5 * data.sensor_height / data.lens) if data.sensor_fit == "VERTICAL" else None
            if yfov is None:
                yfov = data.angle_y if data.sensor_fit != "HORIZONTAL" else 2 * math.atan(math.tan(data.angle_x / 2) / max(aspect, 1e-9))
            data.sensor_fit = "VERTICAL"
            data.sensor_height = 24.0
            data.lens = 12.0 / math.tan(yfov / 2)
        scene.camera = cam
        pivot = np.array(world_centre())
    else:
        for c in cams:
            bpy.data.objects.remove(c)
        if spec in ("auto", "file"):
            eye, target, up, yfov = auto_camera(aspect)
        else:
            eye, target, up = spec["eye"], spec["target"], spec["up"]
            sensor_h = spec.get("sensor_height_mm", 24.0)
            focal = spec.get("focal_length_mm")
            if "yfov_deg" in spec:
                yfov = spec["yfov_deg"]
            else:
                yfov = math.degrees(2 * math.atan(0.5 * sensor_h / focal))
        data = bpy.data.cameras.new("case-camera")
        data.type = "PERSP"
        data.sensor_fit = "VERTICAL"
        lens = focal if focal else 0.5 * sensor_h / math.tan(math.radians(yfov) / 2)
        data.lens = lens
        # A film height that gives exactly the case's field of view with that focal length.
        data.sensor_height = 2 * lens * math.tan(math.radians(yfov) / 2)
        data.clip_start = 1e-3 * float(np.linalg.norm(np.array(eye, float) - np.array(target, float)))
        data.clip_end = 1e6
        cam = bpy.data.objects.new("case-camera", data)
        scene.collection.objects.link(cam)
        cam.matrix_world = Y_UP_TO_Z_UP @ Matrix(look_at_matrix(eye, target, up).tolist())
        scene.camera = cam
        pivot = np.array(target, float)
    dof = case.get("depth_of_field")
    if dof:
        cam.data.dof.use_dof = True
        cam.data.dof.focus_distance = dof["focus_distance"]
        cam.data.dof.aperture_fstop = dof["fstop"]
        cam.data.dof.aperture_blades = 0
        cam.data.dof.aperture_ratio = 1.0
    turntable = case.get("turntable")
    if turntable:
        frames = int(turntable["frames"])
        pivot_b = to_blender_point(pivot)
        empty = bpy.data.objects.new("case-turntable", None)
        scene.collection.objects.link(empty)
        empty.location = pivot_b
        world = cam.matrix_world.copy()
        cam.parent = empty
        cam.matrix_parent_inverse = Matrix.Identity(4)
        cam.matrix_basis = Matrix.Translation(-pivot_b) @ world
        # Case frame f = Blender frame + offset; angle 2*pi*(f - 1)/frames, +Z towards +X
        # about +Y, which is +Z (Blender) by the same angle.
        start = 1 - frame_offset
        empty.rotation_mode = "XYZ"
        empty.rotation_euler = (0, 0, 0)
        empty.keyframe_insert("rotation_euler", index=2, frame=start)
        empty.rotation_euler = (0, 0, 2 * math.pi)
        empty.keyframe_insert("rotation_euler", index=2, frame=start + frames)
        set_linear(empty)
    return cam


def world_centre():
    lo, hi = world_bound()
    return 0.5 * (lo + hi)


def set_linear(ob):
    """Linear keys and linear extrapolation on every channel of the object's action (Blender
    5.0's slotted actions: channels live in the strip's channel bag)."""
    ad = ob.animation_data
    for layer in ad.action.layers:
        for strip in layer.strips:
            bag = strip.channelbag(ad.action_slot)
            for fc in bag.fcurves:
                for kp in fc.keyframe_points:
                    kp.interpolation = "LINEAR"
                fc.extrapolation = "LINEAR"


def aim_minus_z(ob, direction_gltf):
    """Turns a light so its -Z points along the glTF-frame direction."""
    d = to_blender_point(direction_gltf).normalized()
    ob.rotation_mode = "QUATERNION"
    ob.rotation_quaternion = d.to_track_quat("-Z", "Y")


def add_light(scene, spec, i):
    kind = spec["type"]
    color = spec.get("color", [1, 1, 1])
    if kind in ("point", "sphere"):
        data = bpy.data.lights.new(f"case-light{i}", "POINT")
        data.energy = spec.get("power_w", 100.0)
        data.shadow_soft_size = spec.get("radius", 0.1 if kind == "sphere" else 0.0)
    elif kind == "spot":
        data = bpy.data.lights.new(f"case-light{i}", "SPOT")
        data.energy = spec["power_w"]
        outer = spec["outer_deg"]
        data.spot_size = math.radians(2 * outer)
        # The case format's blend is Blender's spot_blend; older cases give inner_deg instead.
        data.spot_blend = spec["blend"] if "blend" in spec else 1.0 - spec["inner_deg"] / outer
        data.shadow_soft_size = spec.get("radius", 0.0)
        data.show_cone = False
    elif kind == "distant":
        data = bpy.data.lights.new(f"case-light{i}", "SUN")
        data.energy = spec["irradiance"]
        data.angle = 0.0
    elif kind in ("rect", "disk"):
        data = bpy.data.lights.new(f"case-light{i}", "AREA")
        data.energy = spec.get("power_w", 100.0)
        if kind == "rect":
            data.shape = "RECTANGLE"
            data.size = spec.get("width", 1.0)
            data.size_y = spec.get("height", 1.0)
        else:
            data.shape = "DISK"
            data.size = 2 * spec.get("radius", 0.5)
        data.spread = math.pi
    else:
        raise CaseError(f"lights[{i}]: light type {kind!r} is not supported by this script")
    data.color = color
    data.use_shadow = bool(spec.get("shadows", True))
    if hasattr(data, "use_soft_falloff"):
        data.use_soft_falloff = False
    if hasattr(data, "normalize"):
        data.normalize = True
    ob = bpy.data.objects.new(f"case-light{i}", data)
    scene.collection.objects.link(ob)
    if kind in ("rect", "disk"):
        ob.matrix_world = Y_UP_TO_Z_UP @ Matrix(read_transform(spec.get("transform")).tolist())
    else:
        if "position" in spec:
            ob.location = to_blender_point(spec["position"])
        if "direction" in spec:
            aim_minus_z(ob, spec["direction"])


def cycles_shutter(shutter, position):
    """(Blender's motion_blur_shutter, the frame's offset in frames) that make Cycles sample the
    case's shutter: `shutter` frames long, opening at the frame (`start`), around it (`center`)
    or closing at it (`end`).

    Cycles takes a ray's time from a table of n = SHUTTER_TABLE_SIZE entries inverting the
    shutter curve's CDF (scene/camera.cpp, util/math_cdf.cpp: entry i is (n-1)(i+1/2)/n^2 for a
    box curve, read with linear interpolation at u(n-1)), so a uniform sample u becomes the
    shutter fraction ((n-1)^2 u + (n-1)/2) / n^2: [0.0019, 0.9942] for n = 256, a shutter 0.78 %
    short and shifted towards its opening (measured: a bar moving across a view over a box
    shutter streaks from 0.0020 to 0.9940 of its path). On the turntable that made the reference
    integrate a different interval than the case's and reyes': it put most of the masked FLIP
    between them (docs/benchmarks.md, sixth session). Blender's shutter is therefore n^2/(n-1)^2
    as long and opens (n-1)/(2n^2) of it before the case's opening."""
    n = SHUTTER_TABLE_SIZE
    contracted = (n - 1) ** 2 / n**2
    opening = (n - 1) / (2 * n**2)
    longer = shutter / contracted
    # Blender's shutter opens at the frame (start), half its length before (center) or all of it.
    before = {"start": 0.0, "center": 0.5, "end": 1.0}[position]
    return longer, before * (longer - shutter) - opening * longer


def setup_motion_blur(scene, case):
    """Turns Cycles' motion blur on as the case says and returns how many frames after the
    case's frame Blender's frame must be (cycles_shutter; 0 without blur)."""
    blur = case.get("motion_blur")
    render = scene.render
    render.use_motion_blur = bool(blur)
    if not blur:
        return 0.0
    position = blur.get("position", "center")
    render.motion_blur_shutter, frame_shift = cycles_shutter(float(blur["shutter"]), position)
    render.motion_blur_position = {"start": "START", "center": "CENTER", "end": "END"}[position]
    curve = render.motion_blur_shutter_curve
    # A box shutter: the curve is flat at 1.
    for point in curve.curves[0].points:
        point.location = (point.location[0], 1.0)
    curve.update()
    for ob in bpy.data.objects:
        if ob.type in ("MESH", "CAMERA", "EMPTY"):
            ob.cycles.use_motion_blur = True
            ob.cycles.motion_steps = CAMERA_MOTION_STEPS if ob.type == "CAMERA" else MOTION_STEPS
    return frame_shift


def apply_subdivision(case):
    mode = case.get("subdivision", "auto")
    for ob in bpy.data.objects:
        if ob.type != "MESH":
            continue
        existing = [m for m in ob.modifiers if m.type == "SUBSURF"]
        if mode == "off":
            for m in existing:
                ob.modifiers.remove(m)
        elif mode == "catmullClark" and not existing:
            m = ob.modifiers.new("case-subdivision", "SUBSURF")
            m.boundary_smooth = "PRESERVE_CORNERS"
            m.use_creases = True
            # USD's default face-varying rule, corners-plus1 (OpenSubdiv's CORNERS_PLUS1).
            m.uv_smooth = "PRESERVE_CORNERS_AND_JUNCTIONS"
            existing = [m]
            ob.data.shade_smooth()
            custom = ob.data.attributes.get("custom_normal")
            if custom is not None:
                ob.data.attributes.remove(custom)
        for m in existing:
            m.subdivision_type = "CATMULL_CLARK"
            m.levels = SUBDIVISION_LEVEL
            m.render_levels = SUBDIVISION_LEVEL
            m.use_limit_surface = True
            m.quality = 6


# Lists the subdivision meshes' holeIndices of a USD stage at a time code as JSON {prim path:
# [face, ...]}; run by the USD venv's Python, since Blender's importer does not read them.
USD_HOLES_SCRIPT = """
import json, sys
from pxr import Usd, UsdGeom
stage = Usd.Stage.Open(sys.argv[1])
holes = {}
for prim in stage.Traverse():
    if prim.IsA(UsdGeom.Mesh):
        mesh = UsdGeom.Mesh(prim)
        if mesh.GetSubdivisionSchemeAttr().Get() == "none":
            continue
        faces = mesh.GetHoleIndicesAttr().Get(float(sys.argv[2]))
        if faces:
            holes[str(prim.GetPath())] = [int(f) for f in faces]
print(json.dumps(holes))
"""


def usd_python():
    """The Python with usd-core: $REYES_PYTHON, else the checkout's .venv-usd (as reyes runs
    tools/usd2reyes.py)."""
    chosen = os.environ.get("REYES_PYTHON")
    if chosen:
        return chosen
    venv = Path(__file__).resolve().parent.parent / ".venv-usd" / "bin" / "python"
    if not venv.is_file():
        raise CaseError(f"{venv}: no USD venv to read holeIndices with (see the README's set-up)")
    return str(venv)


def usd_hole_faces(path, time_code):
    """{prim path: hole face indices} of the stage's subdivision meshes at the time code."""
    run = subprocess.run(
        [usd_python(), "-c", USD_HOLES_SCRIPT, str(path), repr(float(time_code))],
        capture_output=True,
        text=True,
        check=False,
    )
    if run.returncode != 0:
        raise CaseError(f"{path}: reading holeIndices failed: {run.stderr.strip()}")
    return json.loads(run.stdout)


def hole_material():
    """What a hole face shows: nothing (a transparent BSDF lets camera and shadow rays
    through)."""
    mat = bpy.data.materials.get("case-hole")
    if mat:
        return mat
    mat, out = new_material("case-hole")
    transparent = mat.node_tree.nodes.new("ShaderNodeBsdfTransparent")
    mat.node_tree.links.new(transparent.outputs["BSDF"], out.inputs["Surface"])
    return mat


def apply_usd_holes(path, time_code):
    """Cuts the hole faces (USD holeIndices) of the stage's subdivision meshes, as OpenSubdiv
    does and the case format says: the cage keeps those faces, so their neighbours keep the
    limit shape, and the surface subdivided from them takes the hole material (material
    indices pass to the subdivided faces). Run after the materials are settled."""
    for prim_path, faces in usd_hole_faces(path, time_code).items():
        name = prim_path.rsplit("/", 1)[-1]
        obs = [o for o in bpy.data.objects if o.type == "MESH" and o.name == name]
        if len(obs) != 1:
            raise CaseError(f"{path}: {prim_path} has holes, but {len(obs)} imported meshes are named {name!r}")
        mesh = obs[0].data
        faces = [f for f in faces if 0 <= f < len(mesh.polygons)]
        if not faces:
            continue
        mesh.materials.append(hole_material())
        slot = len(mesh.materials) - 1
        for f in faces:
            mesh.polygons[f].material_index = slot


# ---------------------------------------------------------------------------------------------


def build(case_path, samples_override=None):
    case_path = Path(case_path)
    case = json.loads(case_path.read_text())
    if case.get("format") != "reyes-case/1":
        raise CaseError(f"{case_path}: format is not reyes-case/1")
    scene_file = (case_path.parent / case["scene"]).resolve()
    if not scene_file.is_file():
        raise CaseError(f"{case_path}: scene {scene_file}: no such file")
    scene = reset_scene()
    samples = samples_override or int(case.get("reference_samples") or 256)
    configure_render(scene, case, samples)
    suffix = scene_file.suffix.lower()
    is_gltf = suffix in (".gltf", ".glb")
    is_usd = suffix.startswith(".usd")
    # Blender frame = case frame - offset (glTF time (f-1)/24 is Blender frame 24 t; a USD
    # time code is the Blender frame).
    frame_offset = 0 if is_usd else 1
    import_file(scene_file)
    if is_gltf:
        select_animation(case, scene_file)
        resample_quaternion_actions()
    if not case.get("file_lights", True):
        for ob in [o for o in bpy.data.objects if o.type == "LIGHT"]:
            bpy.data.objects.remove(ob)
    apply_subdivision(case)
    apply_materials_mode(case)
    frame = float(case.get("frame") or 1.0) - frame_offset
    if is_usd:
        apply_usd_holes(scene_file, frame)
    set_background(scene, case.get("background", [0, 0, 0]))
    whole = math.floor(frame)
    scene.frame_set(int(whole), subframe=frame - whole)
    setup_camera(scene, case, frame_offset)
    for i, light in enumerate(case.get("lights", [])):
        add_light(scene, light, i)
    frame += setup_motion_blur(scene, case)
    whole = math.floor(frame)
    scene.frame_set(int(whole), subframe=frame - whole)
    return case, scene


def drop_textures():
    """Unlinks every image texture, so each material falls back to its factors: the picture a
    renderer that ignores textures makes (for the test that tolerances catch that)."""
    for mat in bpy.data.materials:
        if not mat.node_tree:
            continue
        for node in mat.node_tree.nodes:
            if node.type == "TEX_IMAGE":
                for output in node.outputs:
                    for link in list(output.links):
                        mat.node_tree.links.remove(link)


def render(case_path, out_dir, samples=None, blend=None, untextured=False):
    case, scene = build(case_path, samples)
    name = case.get("name") or Path(case_path).stem
    if untextured:
        drop_textures()
        name += "-untextured"
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    exr = out_dir / f"{name}.exr"
    settings = scene.render.image_settings
    settings.file_format = "OPEN_EXR"
    settings.color_mode = "RGBA"
    settings.color_depth = "16"
    settings.exr_codec = "ZIP"
    scene.render.filepath = str(exr)
    if blend:
        bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    bpy.ops.render.render(write_still=True)
    settings.file_format = "PNG"
    settings.color_mode = "RGB"
    settings.color_depth = "8"
    bpy.data.images["Render Result"].save_render(str(out_dir / f"{name}.png"), scene=scene)
    print(f"{case_path}: wrote {exr} ({scene.cycles.samples} samples)")


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("cases", nargs="+", help="case files (reyes-case/1)")
    parser.add_argument("--out-dir", default="tests/reference", help="where NAME.exr and NAME.png go")
    parser.add_argument("--samples", type=int, help="override each case's reference_samples")
    parser.add_argument("--blend", help="also save the built scene as this .blend (one case)")
    parser.add_argument("--untextured", action="store_true", help="render NAME-untextured: every image texture unlinked")
    args = parser.parse_args(argv)
    failed = 0
    for case_path in args.cases:
        try:
            render(case_path, args.out_dir, args.samples, args.blend, args.untextured)
        except (CaseError, KeyError, OSError, ValueError, RuntimeError) as e:
            print(f"{case_path}: {type(e).__name__}: {e}", file=sys.stderr)
            failed += 1
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
