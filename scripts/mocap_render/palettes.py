"""Named colour sets for the walkers (sRGB, 0-1), including the low-contrast pairs of issue 18.

A palette fills the colour fields of :class:`body.Outfit`; a sequence may override any of them.
"""
from __future__ import annotations

SKIN = {"light": (0.82, 0.62, 0.50), "medium": (0.60, 0.42, 0.30), "dark": (0.38, 0.25, 0.18)}
HAIR = {"black": (0.05, 0.04, 0.04), "brown": (0.22, 0.14, 0.09), "blond": (0.62, 0.50, 0.32),
        "grey": (0.45, 0.44, 0.42)}

PALETTES = {
    # Black trousers and black shoes (a dark grey sole), meant for a dark path: the low-contrast outdoor case.
    "black": {"shirt": (0.36, 0.40, 0.36), "trousers": (0.035, 0.035, 0.04), "shoe_upper": (0.03, 0.03, 0.035),
              "shoe_sole": (0.15, 0.15, 0.15), "socks": (0.05, 0.05, 0.05)},
    # Beige chinos and dark brown shoes, meant for a light grey-green wall: the low-contrast lab case.
    "beige": {"shirt": (0.55, 0.62, 0.74), "trousers": (0.80, 0.72, 0.57), "shoe_upper": (0.15, 0.10, 0.07),
              "shoe_sole": (0.30, 0.22, 0.15), "socks": (0.3, 0.25, 0.2)},
    "denim": {"shirt": (0.86, 0.86, 0.83), "trousers": (0.17, 0.24, 0.42), "shoe_upper": (0.90, 0.90, 0.88),
              "shoe_sole": (0.62, 0.44, 0.26), "socks": (0.9, 0.9, 0.9)},
    "khaki": {"shirt": (0.18, 0.24, 0.36), "trousers": (0.52, 0.48, 0.35), "shoe_upper": (0.32, 0.20, 0.12),
              "shoe_sole": (0.12, 0.1, 0.08), "socks": (0.2, 0.2, 0.2)},
    "olive_shorts": {"shirt": (0.86, 0.52, 0.16), "trousers": (0.33, 0.36, 0.22), "shoe_upper": (0.45, 0.47, 0.50),
                     "shoe_sole": (0.92, 0.92, 0.90), "socks": (0.93, 0.93, 0.92)},
    "navy_skirt": {"shirt": (0.86, 0.82, 0.76), "garment": (0.20, 0.22, 0.36), "trousers": (0.20, 0.22, 0.36),
                   "shoe_upper": (0.05, 0.05, 0.05), "shoe_sole": (0.22, 0.2, 0.18), "socks": (0.75, 0.6, 0.5)},
    "beige_skirt": {"shirt": (0.30, 0.34, 0.45), "garment": (0.78, 0.71, 0.58), "trousers": (0.78, 0.71, 0.58),
                    "shoe_upper": (0.06, 0.05, 0.05), "shoe_sole": (0.25, 0.2, 0.16), "socks": (0.72, 0.58, 0.48)},
    "camel_coat": {"shirt": (0.7, 0.7, 0.7), "garment": (0.55, 0.41, 0.27), "trousers": (0.12, 0.12, 0.14),
                   "shoe_upper": (0.06, 0.05, 0.05), "shoe_sole": (0.18, 0.16, 0.14), "socks": (0.1, 0.1, 0.1)},
    "charcoal_coat": {"shirt": (0.8, 0.8, 0.8), "garment": (0.22, 0.23, 0.25), "trousers": (0.30, 0.27, 0.22),
                      "shoe_upper": (0.30, 0.18, 0.1), "shoe_sole": (0.1, 0.08, 0.07), "socks": (0.1, 0.1, 0.1)},
    "red_grey": {"shirt": (0.62, 0.12, 0.10), "trousers": (0.38, 0.38, 0.40), "shoe_upper": (0.2, 0.2, 0.22),
                 "shoe_sole": (0.85, 0.85, 0.83), "socks": (0.2, 0.2, 0.2)},
    "white_black": {"shirt": (0.88, 0.88, 0.86), "trousers": (0.06, 0.06, 0.07), "shoe_upper": (0.9, 0.9, 0.9),
                    "shoe_sole": (0.35, 0.35, 0.35), "socks": (0.9, 0.9, 0.9)},
    "green_blue": {"shirt": (0.2, 0.45, 0.3), "trousers": (0.22, 0.28, 0.45), "shoe_upper": (0.15, 0.15, 0.15),
                   "shoe_sole": (0.8, 0.8, 0.78), "socks": (0.2, 0.2, 0.2)},
}


def outfit_colours(palette: str, skin: str, hair: str, overrides: dict | None = None) -> dict:
    """The colour fields of an Outfit: a palette, a skin tone and a hair colour, then any overrides."""
    if palette not in PALETTES:
        raise ValueError(f"unknown palette `{palette}` ({', '.join(sorted(PALETTES))})")
    if skin not in SKIN:
        raise ValueError(f"unknown skin tone `{skin}` ({', '.join(SKIN)})")
    if hair not in HAIR:
        raise ValueError(f"unknown hair colour `{hair}` ({', '.join(HAIR)})")
    out = dict(PALETTES[palette])
    out.setdefault("garment", out["trousers"])
    out["skin"], out["hair"] = SKIN[skin], HAIR[hair]
    for k, v in (overrides or {}).items():
        out[k] = tuple(v)
    return out
