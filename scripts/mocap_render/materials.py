"""Procedural Principled-BSDF materials: skin, cloth weaves, leather, rubber, paint, foliage, ground.

In: a kind, an sRGB colour and a few sizes in metres. Out: a Blender material whose base colour varies with a
noise (so no surface is a flat colour) and whose normal carries a weave or grain bump. Textures are looked up in
metres: on a skinned body through the ``rest`` point attribute (the rest-pose position, so the pattern sticks to
the cloth while it deforms), on props through Object coordinates (props are built at unit scale).
"""
from __future__ import annotations

import bpy

#: Name of the mesh attribute that holds a skinned body's rest-pose positions.
REST_ATTRIBUTE = "rest"


def linear(rgb) -> tuple:
    """sRGB (0-1) to the linear values Blender's colour sockets take."""
    def one(c):
        return c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4
    return tuple(one(float(c)) for c in rgb) + (1.0,)


def _socket(sockets, identifier):
    return next(s for s in sockets if s.identifier == identifier)


def _coords(nt, source: str):
    if source == "rest":
        a = nt.nodes.new("ShaderNodeAttribute")
        a.attribute_type = "GEOMETRY"
        a.attribute_name = REST_ATTRIBUTE
        return a.outputs["Vector"]
    tc = nt.nodes.new("ShaderNodeTexCoord")
    return tc.outputs["Object"]


def _noise(nt, vec, scale, detail=4.0, roughness=0.55):
    n = nt.nodes.new("ShaderNodeTexNoise")
    n.inputs["Scale"].default_value = scale
    n.inputs["Detail"].default_value = detail
    n.inputs["Roughness"].default_value = roughness
    nt.links.new(vec, n.inputs["Vector"])
    return n.outputs["Fac"]


def _mix_colour(nt, fac, a, b):
    m = nt.nodes.new("ShaderNodeMix")
    m.data_type = "RGBA"
    nt.links.new(fac, _socket(m.inputs, "Factor_Float"))
    for ident, val in (("A_Color", a), ("B_Color", b)):
        _socket(m.inputs, ident).default_value = val
    return _socket(m.outputs, "Result_Color")


def _shade(rgb, k: float) -> tuple:
    return tuple(min(1.0, max(0.0, c * k)) for c in rgb)


#: Per kind: roughness, sheen, colour variation (fraction), variation scale (1/m), pattern, pattern scale (1/m),
#: bump strength.
KINDS = {
    "skin": (0.5, 0.0, 0.10, 25.0, "noise", 400.0, 0.05),
    "hair": (0.38, 0.2, 0.25, 60.0, "strands", 900.0, 0.3),
    "cotton": (0.85, 0.35, 0.10, 7.0, "weave", 450.0, 0.12),
    "denim": (0.85, 0.2, 0.14, 6.0, "twill", 260.0, 0.2),
    "chino": (0.8, 0.25, 0.09, 7.0, "twill", 420.0, 0.1),
    "wool": (0.9, 0.45, 0.10, 5.0, "noise", 300.0, 0.15),
    "leather": (0.35, 0.0, 0.10, 30.0, "noise", 250.0, 0.1),
    "rubber": (0.7, 0.0, 0.08, 40.0, "noise", 500.0, 0.1),
    "paint": (0.55, 0.0, 0.06, 3.0, "noise", 80.0, 0.05),
    "wood": (0.7, 0.0, 0.22, 2.5, "grain", 40.0, 0.25),
    "foliage": (0.75, 0.1, 0.45, 3.0, "cells", 18.0, 0.5),
    "bark": (0.85, 0.0, 0.35, 4.0, "grain", 12.0, 0.6),
    "asphalt": (0.85, 0.0, 0.30, 0.8, "noise", 220.0, 0.35),
    "gravel": (0.9, 0.0, 0.35, 1.5, "cells", 60.0, 0.4),
    "grass": (0.85, 0.1, 0.40, 1.2, "cells", 90.0, 0.5),
    "lino": (0.45, 0.0, 0.06, 1.5, "noise", 40.0, 0.03),
    "wall": (0.85, 0.0, 0.05, 1.2, "noise", 120.0, 0.04),
    "metal": (0.4, 0.0, 0.12, 6.0, "noise", 60.0, 0.05),
}


def material(name: str, kind: str, rgb, *, coords: str = "object", metallic: float = 0.0):
    """A Principled material of ``kind`` (a key of :data:`KINDS`) around the sRGB colour ``rgb``.

    Parameters
    ----------
    name : str
        Material name.
    kind : str
        Surface kind: sets roughness, sheen, the colour variation and the bump pattern.
    rgb : tuple of float
        sRGB colour, 0-1.
    coords : str
        ``"rest"`` for a skinned body (the ``rest`` attribute), ``"object"`` for props.
    metallic : float
        Principled metallic.

    Returns
    -------
    bpy.types.Material
        The material.
    """
    rough, sheen, var, var_scale, pattern, pat_scale, bump_strength = KINDS[kind]
    m = bpy.data.materials.new(name)
    nt = m.node_tree
    bsdf = nt.nodes.get("Principled BSDF")
    vec = _coords(nt, coords)
    fac = _noise(nt, vec, var_scale)
    colour = _mix_colour(nt, fac, linear(_shade(rgb, 1 - var)), linear(_shade(rgb, 1 + var)))
    height = _pattern(nt, vec, pattern, pat_scale)
    if pattern in ("twill", "weave"):
        # The weave also shows in the colour: the weft a lighter shade of the warp's own colour.
        colour_w = _mix_colour(nt, height, linear(_shade(rgb, 0.85)), linear(_shade(rgb, 1.15)))
        mix = nt.nodes.new("ShaderNodeMix")
        mix.data_type = "RGBA"
        mix.blend_type = "MIX"
        _socket(mix.inputs, "Factor_Float").default_value = 0.5
        nt.links.new(colour, _socket(mix.inputs, "A_Color"))
        nt.links.new(colour_w, _socket(mix.inputs, "B_Color"))
        colour = _socket(mix.outputs, "Result_Color")
    nt.links.new(colour, bsdf.inputs["Base Color"])
    bump = nt.nodes.new("ShaderNodeBump")
    bump.inputs["Strength"].default_value = bump_strength
    bump.inputs["Distance"].default_value = 0.002
    nt.links.new(height, bump.inputs["Height"])
    nt.links.new(bump.outputs["Normal"], bsdf.inputs["Normal"])
    bsdf.inputs["Roughness"].default_value = rough
    bsdf.inputs["Metallic"].default_value = metallic
    bsdf.inputs["Sheen Weight"].default_value = sheen
    # Sheen in the cloth's own colour, so dark cloth does not turn grey at grazing angles.
    bsdf.inputs["Sheen Tint"].default_value = linear(_shade(rgb, 1.4))
    bsdf.inputs["Specular IOR Level"].default_value = 0.35 if kind == "skin" else 0.5
    m.diffuse_color = linear(rgb)
    return m


def _pattern(nt, vec, pattern: str, scale: float):
    """A height field for the bump (and the weave's colour): one output socket in 0-1."""
    if pattern in ("twill", "weave", "strands", "grain"):
        w = nt.nodes.new("ShaderNodeTexWave")
        w.wave_type = "BANDS"
        w.bands_direction = {"twill": "DIAGONAL", "weave": "X", "strands": "Z", "grain": "Z"}[pattern]
        w.inputs["Scale"].default_value = scale
        w.inputs["Distortion"].default_value = 2.0 if pattern in ("grain", "strands") else 0.5
        w.inputs["Detail"].default_value = 2.0
        nt.links.new(vec, w.inputs["Vector"])
        return w.outputs["Fac"]
    if pattern == "cells":
        v = nt.nodes.new("ShaderNodeTexVoronoi")
        v.inputs["Scale"].default_value = scale
        nt.links.new(vec, v.inputs["Vector"])
        return v.outputs["Distance"]
    return _noise(nt, vec, scale, detail=6.0)


def outfit_materials(outfit, name: str) -> list:
    """The body's material slots (``body.SLOTS`` order) for an outfit."""
    trouser_kind = {"jeans": "denim", "chinos": "chino", "wide": "chino", "shorts": "chino", "coat": "denim", "skirt": "cotton"}
    garment_kind = "wool" if outfit.clothing == "coat" else "cotton"
    spec = [("skin", "skin", outfit.skin), ("hair", "hair", outfit.hair), ("shirt", "cotton", outfit.shirt),
            ("trousers", trouser_kind.get(outfit.clothing, "denim"), outfit.trousers),
            ("shoe_upper", "leather", outfit.shoe_upper), ("shoe_sole", "rubber", outfit.shoe_sole),
            ("socks", "cotton", outfit.socks), ("garment", garment_kind, outfit.garment),
            ("eye_white", "paint", (0.85, 0.84, 0.80)), ("eye_dark", "paint", (0.06, 0.04, 0.03)),
            ("lips", "skin", tuple(c * f for c, f in zip(outfit.skin, (0.85, 0.62, 0.62))))]
    return [material(f"{name}_{slot}", kind, rgb, coords="rest") for slot, kind, rgb in spec]
