"""The sets the walkers walk through, their lights and the moving distractors.

In: a scene spec (kind, colours, options), the camera's :class:`camera.View` (to size the backdrop to the field
of view) and a seed. Out: Blender objects in *scene space*: the walking line is the X axis at Y = 0 on the floor
Z = 0, the camera stands at Y < 0 looking towards +Y, so "behind the walker" is Y > 0.

- ``lab``: a plain indoor gait lab: a back wall with a skirting board, a floor with two force plates, large soft
  area lights in front and above, a dim grey world.
- ``outdoor``: a cluttered park path: a textured (asphalt or gravel) path on grass, a wooden fence, a hedge,
  trees, lamp posts, a bench and a bin, a low sun and a canopy of leaves above the path (out of the camera's
  view) whose shadows dapple the path and the walker; sky light from a blue gradient world.
- ``hedge``: a pavement in front of a tall hedge with utility poles and their guy wires (the phone clip).

Distractors are keyed in scene time: Blender frame ``i`` is output frame ``i`` (see :mod:`take`).
"""
from __future__ import annotations

import math

import numpy as np

import bpy

from . import materials as mats


def _link(obj):
    bpy.context.scene.collection.objects.link(obj)
    return obj


def box(name: str, size, location, material, *, rotation=(0.0, 0.0, 0.0)):
    """An axis-aligned box of ``size`` (x, y, z metres) centred at ``location``."""
    import bmesh

    mesh = bpy.data.meshes.new(name)
    bm = bmesh.new()
    bmesh.ops.create_cube(bm, size=1.0)
    bmesh.ops.scale(bm, vec=size, verts=bm.verts)
    bm.to_mesh(mesh)
    bm.free()
    mesh.materials.append(material)
    obj = _link(bpy.data.objects.new(name, mesh))
    obj.location = location
    obj.rotation_euler = rotation
    return obj


def plane(name: str, x0, x1, y0, y1, z, material, *, cuts: int = 0):
    """A horizontal rectangle from (x0, y0) to (x1, y1) at height z, optionally subdivided."""
    import bmesh

    mesh = bpy.data.meshes.new(name)
    bm = bmesh.new()
    bmesh.ops.create_grid(bm, x_segments=cuts + 1, y_segments=cuts + 1, size=0.5)
    bmesh.ops.scale(bm, vec=(x1 - x0, y1 - y0, 1.0), verts=bm.verts)
    bmesh.ops.translate(bm, vec=((x0 + x1) / 2, (y0 + y1) / 2, z), verts=bm.verts)
    bm.to_mesh(mesh)
    bm.free()
    mesh.materials.append(material)
    return _link(bpy.data.objects.new(name, mesh))


def cylinder(name: str, p0, p1, radius: float, material, *, segments: int = 12):
    """A cylinder from point ``p0`` to ``p1``."""
    import bmesh

    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    length = float(np.linalg.norm(p1 - p0))
    mesh = bpy.data.meshes.new(name)
    bm = bmesh.new()
    bmesh.ops.create_cone(bm, cap_ends=True, segments=segments, radius1=radius, radius2=radius, depth=length)
    bm.to_mesh(mesh)
    bm.free()
    mesh.materials.append(material)
    # Smooth sides, flat caps (the caps are the two n-gons).
    for poly in mesh.polygons:
        poly.use_smooth = len(poly.vertices) == 4
    obj = _link(bpy.data.objects.new(name, mesh))
    d = (p1 - p0) / length
    obj.rotation_mode = "QUATERNION"
    import mathutils

    obj.rotation_quaternion = mathutils.Vector((0, 0, 1)).rotation_difference(mathutils.Vector(d))
    obj.location = (p0 + p1) / 2
    return obj


def blob(name: str, centre, radii, material, *, roughness: float = 0.35, subdiv: int = 4):
    """A lumpy ellipsoid (a tree crown, a bush): an icosphere displaced by cloud noise."""
    import bmesh

    mesh = bpy.data.meshes.new(name)
    bm = bmesh.new()
    bmesh.ops.create_icosphere(bm, subdivisions=subdiv, radius=1.0)
    bm.to_mesh(mesh)
    bm.free()
    mesh.materials.append(material)
    for poly in mesh.polygons:
        poly.use_smooth = True
    obj = _link(bpy.data.objects.new(name, mesh))
    obj.location = centre
    obj.scale = radii
    tex = bpy.data.textures.new(f"{name}_noise", "CLOUDS")
    tex.noise_scale = 0.45
    mod = obj.modifiers.new("lumps", "DISPLACE")
    mod.texture = tex
    mod.strength = roughness
    mod.mid_level = 0.5
    # Global texture space: crowns in different places get different lumps.
    mod.texture_coords = "GLOBAL"
    return obj


# --- lights and world ------------------------------------------------------------------------------------------

def world(rgb_horizon, rgb_zenith, strength: float):
    """A sky-like world: a vertical gradient from horizon to zenith colour."""
    w = bpy.data.worlds.new("world")
    bpy.context.scene.world = w
    nt = w.node_tree
    bg = nt.nodes["Background"]
    tc = nt.nodes.new("ShaderNodeTexCoord")
    sep = nt.nodes.new("ShaderNodeSeparateXYZ")
    nt.links.new(tc.outputs["Generated"], sep.inputs["Vector"])
    ramp = nt.nodes.new("ShaderNodeValToRGB")
    ramp.color_ramp.elements[0].color = mats.linear(rgb_horizon)
    ramp.color_ramp.elements[1].color = mats.linear(rgb_zenith)
    nt.links.new(sep.outputs["Z"], ramp.inputs["Fac"])
    nt.links.new(ramp.outputs["Color"], bg.inputs["Color"])
    bg.inputs["Strength"].default_value = strength
    return w


def area_light(name, location, target, size: float, power: float, rgb=(1.0, 0.97, 0.92)):
    """A square area light at ``location`` aimed at ``target``."""
    light = bpy.data.lights.new(name, "AREA")
    light.size = size
    light.energy = power
    light.color = rgb
    obj = _link(bpy.data.objects.new(name, light))
    obj.location = location
    _aim(obj, target)
    return obj


def _aim(obj, target):
    import mathutils

    d = mathutils.Vector(target) - mathutils.Vector(obj.location)
    obj.rotation_euler = d.to_track_quat("-Z", "Y").to_euler()


def sun(direction_to_sun, strength: float, angle_deg: float, rgb=(1.0, 0.95, 0.86)):
    """A sun lamp shining from ``direction_to_sun`` (a unit vector from the scene towards the sun)."""
    import mathutils

    light = bpy.data.lights.new("sun", "SUN")
    light.energy = strength
    light.angle = math.radians(angle_deg)
    light.color = rgb
    obj = _link(bpy.data.objects.new("sun", light))
    d = mathutils.Vector(direction_to_sun).normalized()
    obj.rotation_euler = (-d).to_track_quat("-Z", "Y").to_euler()
    return obj


def leaf_canopy(centre, size, material_seed: int, *, coverage: float = 0.5):
    """A sheet of leaves that only casts shadows (invisible to the camera): the dapple of a tree over the path."""
    m = bpy.data.materials.new("canopy")
    nt = m.node_tree
    out = nt.nodes["Material Output"]
    for n in list(nt.nodes):
        if n != out:
            nt.nodes.remove(n)
    tc = nt.nodes.new("ShaderNodeTexCoord")
    mapping = nt.nodes.new("ShaderNodeMapping")
    mapping.inputs["Location"].default_value = (material_seed * 7.31, material_seed * 3.17, 0.0)
    nt.links.new(tc.outputs["Object"], mapping.inputs["Vector"])
    noise = nt.nodes.new("ShaderNodeTexNoise")
    noise.inputs["Scale"].default_value = 0.9
    noise.inputs["Detail"].default_value = 8.0
    noise.inputs["Roughness"].default_value = 0.62
    nt.links.new(mapping.outputs["Vector"], noise.inputs["Vector"])
    ramp = nt.nodes.new("ShaderNodeValToRGB")
    ramp.color_ramp.interpolation = "CONSTANT"
    ramp.color_ramp.elements[1].position = 1.0 - coverage * 0.62 - 0.19
    ramp.color_ramp.elements[0].color = (0, 0, 0, 1)
    ramp.color_ramp.elements[1].color = (1, 1, 1, 1)
    nt.links.new(noise.outputs["Fac"], ramp.inputs["Fac"])
    leaf = nt.nodes.new("ShaderNodeBsdfDiffuse")
    leaf.inputs["Color"].default_value = mats.linear((0.2, 0.35, 0.12))
    hole = nt.nodes.new("ShaderNodeBsdfTransparent")
    mix = nt.nodes.new("ShaderNodeMixShader")
    nt.links.new(ramp.outputs["Color"], mix.inputs["Fac"])
    nt.links.new(hole.outputs["BSDF"], mix.inputs[1])
    nt.links.new(leaf.outputs["BSDF"], mix.inputs[2])
    nt.links.new(mix.outputs["Shader"], out.inputs["Surface"])
    obj = plane("canopy", centre[0] - size[0] / 2, centre[0] + size[0] / 2, centre[1] - size[1] / 2,
                centre[1] + size[1] / 2, centre[2], m)
    obj.visible_camera = False
    obj.visible_glossy = False
    return obj


# --- sets ------------------------------------------------------------------------------------------------------

def build(spec: dict, view, *, seed: int) -> dict:
    """Builds the set named by ``spec["scene"]``; returns a description for meta.json."""
    kind = spec["scene"]
    if kind == "lab":
        return _lab(spec, view)
    if kind in ("outdoor", "hedge"):
        return _outdoor(spec, view, seed=seed, hedge_only=kind == "hedge")
    raise ValueError(f"unknown scene `{kind}` (lab, outdoor, hedge)")


def _lab(spec: dict, view) -> dict:
    wall_rgb = spec.get("wall", (0.80, 0.80, 0.78))
    floor_rgb = spec.get("floor", (0.55, 0.55, 0.56))
    wall_y = spec.get("wall_distance", 3.0)
    half = view.half_width_at(wall_y) + 1.0
    wall = mats.material("wall", "wall", wall_rgb)
    floor = mats.material("floor", "lino", floor_rgb)
    plate = mats.material("plate", "metal", tuple(0.85 * c for c in floor_rgb), metallic=0.3)
    skirting = mats.material("skirting", "paint", tuple(0.75 * c for c in wall_rgb))
    # The wall: a vertical plane facing the camera, 4 m tall.
    w = plane("wall", -half, half, -3.5, 3.5, 0.0, wall)
    w.rotation_euler = (math.radians(90), 0, 0)
    w.location = (0.0, wall_y, 3.5)
    near = -view.distance - 1.0
    plane("floor", -half, half, near, wall_y, 0.0, floor)
    box("skirting", (2 * half, 0.02, 0.10), (0.0, wall_y - 0.01, 0.05), skirting)
    for x in (-0.45, 0.45):
        box(f"force_plate_{x:+.1f}", (0.6, 0.4, 0.004), (x, 0.05, 0.0), plate)
    world((0.5, 0.5, 0.5), (0.6, 0.6, 0.6), 0.35)
    d = view.distance
    area_light("key", (-2.5, -d * 0.6, 3.2), (0.0, 0.0, 0.9), 2.5, 260.0)
    area_light("fill", (3.0, -d * 0.7, 2.6), (0.0, 0.0, 0.9), 3.0, 140.0)
    area_light("top", (0.0, 0.5, 3.8), (0.0, 0.5, 0.0), 4.0, 200.0)
    return {"kind": "lab", "wall_rgb": list(wall_rgb), "floor_rgb": list(floor_rgb), "wall_distance_m": wall_y}


def _outdoor(spec: dict, view, *, seed: int, hedge_only: bool) -> dict:
    rng = np.random.default_rng(seed)
    path_rgb = spec.get("path", (0.30, 0.29, 0.28))
    path_kind = spec.get("path_kind", "asphalt")
    half = view.half_width_at(14.0) + 2.0
    grass = mats.material("grass", "grass", spec.get("grass", (0.30, 0.42, 0.18)))
    path = mats.material("path", path_kind, path_rgb)
    wood = mats.material("wood", "wood", (0.45, 0.32, 0.2))
    foliage = [mats.material(f"foliage{i}", "foliage", c)
               for i, c in enumerate([(0.18, 0.32, 0.12), (0.24, 0.38, 0.14), (0.15, 0.27, 0.13)])]
    bark = mats.material("bark", "bark", (0.30, 0.24, 0.19))
    metal = mats.material("metal", "metal", (0.42, 0.43, 0.45), metallic=0.6)
    near = -view.distance - 2.0
    plane("path", -half, half, -1.3, 1.3, 0.0, path, cuts=0)
    plane("grass_front", -half, half, near, -1.3, -0.01, grass)
    plane("grass_back", -half, half, 1.3, 40.0, -0.01, grass)
    box("kerb_back", (2 * half, 0.12, 0.05), (0.0, 1.36, 0.0), mats.material("kerb", "paint", (0.6, 0.6, 0.58)))
    info = {"kind": "hedge" if hedge_only else "outdoor", "path_rgb": list(path_rgb), "path_kind": path_kind}
    if hedge_only:
        hedge_y = spec.get("hedge_distance", 2.2)
        _hedge(half, hedge_y, 2.4, foliage[0], rng)
        _poles(spec, hedge_y - 0.5, wood, metal, rng, view)
        trees = 3
    else:
        _fence(half, 2.2, wood)
        _hedge(half, 4.0, 1.6, foliage[1], rng)
        _lamp_posts(half, 2.7, metal, rng)
        box("bench_seat", (1.6, 0.45, 0.06), (rng.uniform(-3, 3), 3.2, 0.45), wood)
        box("bin", (0.45, 0.45, 0.8), (rng.uniform(-4, 4), 2.9, 0.4), metal)
        trees = 9
    for k in range(trees):
        x = rng.uniform(-half, half)
        y = rng.uniform(6.0, 14.0)
        h = rng.uniform(3.5, 6.0)
        r = rng.uniform(0.15, 0.3)
        cylinder(f"trunk{k}", (x, y, -0.05), (x, y, h * 0.75), r, bark)
        blob(f"crown{k}", (x, y, h), (rng.uniform(1.6, 2.8), rng.uniform(1.6, 2.8), rng.uniform(1.4, 2.2)),
             foliage[k % 3], roughness=0.6)
    world(spec.get("horizon", (0.78, 0.84, 0.92)), spec.get("zenith", (0.36, 0.52, 0.82)), 0.9)
    az = math.radians(spec.get("sun_azimuth_deg", -35.0))
    el = math.radians(spec.get("sun_elevation_deg", 48.0))
    to_sun = np.array([math.sin(az) * math.cos(el), -math.cos(az) * math.cos(el), math.sin(el)])
    sun(to_sun, spec.get("sun_strength", 3.2), 1.2)
    # The leaf canopy hangs 6 m up, shifted towards the sun so its shadow falls on the path in view.
    lift = 6.0
    shift = to_sun * (lift / to_sun[2])
    leaf_canopy((shift[0], shift[1], lift), (2 * view.half_width_at(0.0) + 8.0, 9.0), seed,
                coverage=spec.get("dapple", 0.45))
    info.update({"sun_azimuth_deg": math.degrees(az), "sun_elevation_deg": math.degrees(el),
                 "dapple_coverage": spec.get("dapple", 0.45)})
    return info


def _fence(half: float, y: float, wood):
    for k, x in enumerate(np.arange(-half, half, 2.4)):
        box(f"post{k}", (0.09, 0.09, 1.15), (x, y, 0.57), wood)
    for z in (0.45, 0.95):
        box(f"rail{z}", (2 * half, 0.04, 0.1), (0.0, y, z), wood)


def _hedge(half: float, y: float, height: float, foliage, rng):
    import bmesh

    mesh = bpy.data.meshes.new("hedge")
    bm = bmesh.new()
    bmesh.ops.create_cube(bm, size=1.0)
    bmesh.ops.scale(bm, vec=(2 * half, 1.0, height), verts=bm.verts)
    bmesh.ops.subdivide_edges(bm, edges=bm.edges, cuts=12, use_grid_fill=True)
    bmesh.ops.translate(bm, vec=(0.0, y + 0.5, height / 2), verts=bm.verts)
    bm.to_mesh(mesh)
    bm.free()
    mesh.materials.append(foliage)
    obj = _link(bpy.data.objects.new("hedge", mesh))
    sub = obj.modifiers.new("subdiv", "SUBSURF")
    sub.levels = sub.render_levels = 2
    tex = bpy.data.textures.new("hedge_noise", "CLOUDS")
    tex.noise_scale = 0.25
    mod = obj.modifiers.new("leaves", "DISPLACE")
    mod.texture = tex
    mod.strength = 0.18
    mod.texture_coords = "GLOBAL"
    return obj


def _lamp_posts(half: float, y: float, metal, rng):
    for k, x in enumerate(np.arange(-half + rng.uniform(0, 4), half, 7.5)):
        cylinder(f"lamp{k}", (x, y, 0.0), (x, y, 4.2), 0.06, metal)
        box(f"lamp_head{k}", (0.4, 0.25, 0.12), (x, y - 0.1, 4.2), metal)


def _poles(spec: dict, y: float, wood, metal, rng, view):
    wire = mats.material("wire", "metal", (0.15, 0.15, 0.16), metallic=0.8)
    xs = spec.get("pole_x", [-1.8, 2.6])
    for k, x in enumerate(xs):
        top = (x, y, 7.0)
        cylinder(f"pole{k}", (x, y, -0.1), top, 0.12, wood, segments=16)
        # Two guy wires from near the top to anchors on the ground, sideways and back.
        for j, (dx, dy) in enumerate(((2.6, 1.4), (-2.2, 1.8))):
            cylinder(f"guy{k}_{j}", (x, y, 6.6), (x + dx, y + dy, 0.0), 0.008, wire, segments=6)
        cylinder(f"crossarm{k}", (x - 0.8, y, 6.6), (x + 0.8, y, 6.6), 0.05, wood)


# --- distractors -----------------------------------------------------------------------------------------------

def striped_cart(name: str, track: list):
    """A hand-cart with a red and white striped box on four wheels, keyed along ``track`` ((frame, x, y) rows)."""
    import mathutils

    stripes = bpy.data.materials.new(f"{name}_stripes")
    nt = stripes.node_tree
    bsdf = nt.nodes["Principled BSDF"]
    tc = nt.nodes.new("ShaderNodeTexCoord")
    wave = nt.nodes.new("ShaderNodeTexWave")
    wave.wave_type = "BANDS"
    wave.bands_direction = "X"
    wave.inputs["Scale"].default_value = 1.6
    nt.links.new(tc.outputs["Object"], wave.inputs["Vector"])
    ramp = nt.nodes.new("ShaderNodeValToRGB")
    ramp.color_ramp.interpolation = "CONSTANT"
    ramp.color_ramp.elements[0].color = mats.linear((0.75, 0.1, 0.08))
    ramp.color_ramp.elements[1].color = mats.linear((0.92, 0.9, 0.86))
    ramp.color_ramp.elements[1].position = 0.5
    nt.links.new(wave.outputs["Fac"], ramp.inputs["Fac"])
    nt.links.new(ramp.outputs["Color"], bsdf.inputs["Base Color"])
    bsdf.inputs["Roughness"].default_value = 0.5
    dark = mats.material(f"{name}_metal", "metal", (0.12, 0.12, 0.13), metallic=0.5)
    rubber = mats.material(f"{name}_tyre", "rubber", (0.05, 0.05, 0.05))
    root = _link(bpy.data.objects.new(name, None))
    body = box(f"{name}_box", (1.1, 0.65, 0.55), (0, 0, 0.62), stripes)
    body.parent = root
    for k, (x, y) in enumerate(((-0.42, -0.36), (0.42, -0.36), (-0.42, 0.36), (0.42, 0.36))):
        w = cylinder(f"{name}_wheel{k}", (x, y - 0.03, 0.17), (x, y + 0.03, 0.17), 0.17, rubber, segments=16)
        w.parent = root
    for side in (-0.3, 0.3):
        h = cylinder(f"{name}_handle{side}", (0.55, side, 0.85), (0.95, side, 1.05), 0.018, dark)
        h.parent = root
    _key_track(root, track)
    return root, [o for o in bpy.data.objects if o.parent == root]


def board(name: str, track: list, *, size=(1.25, 0.04, 0.85), rgb=(0.72, 0.62, 0.45)):
    """An upright board (a panel on a low dolly) keyed along ``track``."""
    wood = mats.material(f"{name}_wood", "wood", rgb)
    root = _link(bpy.data.objects.new(name, None))
    panel = box(f"{name}_panel", size, (0, 0, 0.12 + size[2] / 2), wood)
    panel.parent = root
    dolly = box(f"{name}_dolly", (size[0] * 0.8, 0.35, 0.06), (0, 0, 0.08),
                mats.material(f"{name}_dolly", "metal", (0.2, 0.2, 0.22)))
    dolly.parent = root
    _key_track(root, track)
    return root, [panel, dolly]


def _key_track(obj, track):
    for frame, x, y in track:
        obj.location = (x, y, 0.0)
        obj.keyframe_insert("location", frame=frame)
    ad = obj.animation_data
    if ad and ad.action:
        from bpy_extras import anim_utils

        bag = anim_utils.action_get_channelbag_for_slot(ad.action, ad.action_slot)
        for fc in bag.fcurves:
            for kp in fc.keyframe_points:
                kp.interpolation = "LINEAR"
