#!/usr/bin/env python3
# Generates scenes/emissive/console.gltf, a glTF 2.0 test scene for emission
# painted by a texture (emissiveTexture with KHR_materials_emissive_strength):
#
#   console.gltf  a 1.2 x 0.7 x 0.5 console box standing on a grey ground quad
#                 in front of a grey back wall, with a base colour texture
#                 (dark brushed panels, lighter seams, a speaker grille of dots,
#                 two knobs, vents on top) and an emissive texture that is
#                 black but for a cyan display strip and three LEDs (amber,
#                 amber, red) on its front; beside it a small fabric-covered
#                 speaker ball, textured too, with two green status dots. A
#                 camera, and no KHR_lights_punctual lights: emission painted by
#                 a texture counts as details, so the renderer keeps its default
#                 key and fill lights, and the details light the ground in
#                 front of the console and the ball as area lights.
#
# All geometry and the four 256x256 PNG textures are generated here (nothing
# is copied from elsewhere); the file is a self-contained .gltf with its one
# buffer embedded as a base64 data URI and the PNGs in bufferViews (mimeType
# image/png). The output is deterministic: same bytes on every run. The written
# file is then read back and checked (JSON, buffer and accessor bounds, index
# range, POSITION min/max, winding, PNG decoding, texture references). The
# generic helpers are shared with the other generators in scripts/gltfgen.py.
#
# Re-run from the repository root with:
#
#   python3 scripts/make-emissive-gltf.py
#
# Python 3 standard library only.

import math
import os
import sys

sys.dont_write_bytecode = True  # no scripts/__pycache__
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import gltfgen as gg  # noqa: E402

OUT_DIR = os.path.join("scenes", "emissive")

SIZE = 256  # every texture is SIZE x SIZE
EMISSIVE_STRENGTH = 14.0

# The console's box and its texture atlas, in pixels of the SIZE x SIZE images
# (x to the right, y down): the front face gets the top 144 rows, the top face
# the 112 below; the back and bottom show the top's region, the two sides a
# plain part of it (no seams or vents).
WIDTH, HEIGHT, DEPTH = 1.2, 0.7, 0.5
FRONT = (0, 0, 256, 144)
TOP = (0, 144, 256, 256)
SIDE = (10, 152, 90, 248)

# Front panel details, in pixels of FRONT.
DISPLAY_WINDOW = (18, 14, 238, 54)
DISPLAY_STRIP = (26, 22, 230, 46)
LEDS = [((30.0, 86.0), (1.0, 0.22, 0.0)), ((52.0, 86.0), (1.0, 0.22, 0.0)), ((74.0, 86.0), (1.0, 0.02, 0.01))]
LED_RADIUS = 5.0
KNOBS = [(118.0, 104.0), (158.0, 104.0)]
KNOB_RADIUS = 15.0
GRILLE = (192, 74, 244, 132)
GRILLE_PITCH = 6.5

# The speaker ball: its radius, its place and its two status dots (u, v on the
# UV sphere, u = 0.5 faces +Z).
BALL_RADIUS = 0.17
BALL_AT = (0.75, BALL_RADIUS, 0.55)
BALL_DOTS = [(0.455, 0.5), (0.545, 0.5)]
BALL_DOT_RADIUS = 0.012  # in u (the v radius is twice it, for round dots at the equator)


def uv_of(region):
    """A pixel rectangle (x0, y0, x1, y1) as a (u0, v0, u1, v1) UV rectangle."""
    x0, y0, x1, y1 = region
    return (x0 / SIZE, y0 / SIZE, x1 / SIZE, y1 / SIZE)


# ---------------------------------------------------------------------- PNG


def hash01(*ints):
    """A deterministic pseudo-random number in [0, 1) from integers."""
    h = 2166136261
    for i in ints:
        h = ((h ^ (i & 0xFFFFFFFF)) * 16777619) & 0xFFFFFFFF
        h ^= h >> 13
        h = (h * 1274126177) & 0xFFFFFFFF
    return (h >> 8) / float(1 << 24)


def brushed(x, y):
    """Horizontal brushing: a streak per row, its strength drifting slowly along x."""
    cell = x / 24.0
    i = int(math.floor(cell))
    t = cell - i
    t = t * t * (3.0 - 2.0 * t)
    drift = (1.0 - t) * hash01(y, i, 7) + t * hash01(y, i + 1, 7)
    return 0.6 * (hash01(y, 3) - 0.5) + 0.4 * (drift - 0.5)


def inside(x, y, box, pad=0.0):
    x0, y0, x1, y1 = box
    return x0 - pad <= x < x1 + pad and y0 - pad <= y < y1 + pad


def on_border(x, y, box, width):
    """Whether pixel (x, y) is on the `width` pixels wide outline of `box`."""
    x0, y0, x1, y1 = box
    return inside(x, y, box) and not inside(x, y, (x0 + width, y0 + width, x1 - width, y1 - width))


def mix(a, b, t):
    return tuple((1.0 - t) * p + t * q for p, q in zip(a, b))


def front_color(x, y):
    """Base colour (0..1, sRGB) at pixel (x, y) of the front panel."""
    grey = 0.32 + 0.09 * brushed(x, y)
    c = (grey, grey, grey * 1.03)
    # the bezel: a lighter seam around the face and one across it
    if on_border(x, y, (5, 5, 251, 139), 2) or (inside(x, y, (5, 63, 251, 65))) or inside(x, y, (182, 65, 184, 139)):
        c = (0.58, 0.58, 0.6)
    elif inside(x, y, (5, 65, 251, 67)) or inside(x, y, (184, 65, 186, 139)):
        c = (0.12, 0.12, 0.13)  # the seam's shadowed side
    # the display: a dark glass window with a thin light rim
    if on_border(x, y, DISPLAY_WINDOW, 2):
        c = (0.5, 0.52, 0.54)
    elif inside(x, y, DISPLAY_WINDOW):
        c = (0.03, 0.07, 0.08)
        if inside(x, y, DISPLAY_STRIP):
            c = (0.55, 0.85, 0.9)
    # LEDs in light bezels, with a small label under each
    for (cx, cy), colour in LEDS:
        r = math.hypot(x + 0.5 - cx, y + 0.5 - cy)
        if r < LED_RADIUS:
            c = mix((1.0, 1.0, 1.0), colour, 0.5)
        elif r < LED_RADIUS + 2.5:
            c = (0.62, 0.62, 0.64)
        if inside(x, y, (cx - 8, cy + 11, cx + 8, cy + 14)):
            c = (0.75, 0.75, 0.72)
    # knobs: a light disk shaded from the upper left, a dark pointer line
    for cx, cy in KNOBS:
        dx, dy = x + 0.5 - cx, y + 0.5 - cy
        r = math.hypot(dx, dy)
        if r < KNOB_RADIUS:
            shade = 0.5 - 0.18 * (dx + dy) / (2.0 * KNOB_RADIUS) + 0.04 * math.cos(r * 1.3)
            c = (shade, shade, shade * 1.02)
            if abs(dx + dy) < 1.6 and dx - dy > 0.0 and r > 3.0:  # the pointer, toward the upper right
                c = (0.1, 0.1, 0.1)
        elif r < KNOB_RADIUS + 2.0:
            c = (0.1, 0.1, 0.11)  # its shadow ring
    # a speaker grille: rows of dark holes with a light lower lip
    if inside(x, y, GRILLE):
        gx = (x + 0.5 - GRILLE[0]) / GRILLE_PITCH
        gy = (y + 0.5 - GRILLE[1]) / GRILLE_PITCH
        fx, fy = gx - math.floor(gx) - 0.5, gy - math.floor(gy) - 0.5
        r = math.hypot(fx, fy) * GRILLE_PITCH
        if r < 2.1:
            c = (0.03, 0.03, 0.03)
        elif r < 2.9 and fy > 0.0:
            c = (0.45, 0.45, 0.46)
    return c


def top_color(x, y):
    """Base colour at pixel (x, y) of the top face's region (y from its first row)."""
    grey = 0.34 + 0.09 * brushed(x, y + 500)
    c = (grey, grey, grey * 1.03)
    if on_border(x, y, (3, 3, 253, 109), 2):
        c = (0.58, 0.58, 0.6)
    # vents: rounded slots toward the back right
    for k in range(7):
        x0 = 120 + 17 * k
        if inside(x, y, (x0, 22, x0 + 9, 64)):
            edge = min(x - x0, x0 + 8 - x)
            c = (0.04, 0.04, 0.04) if edge >= 1 else (0.16, 0.16, 0.17)
    # a maker's plate toward the front left
    if on_border(x, y, (20, 78, 84, 96), 1):
        c = (0.7, 0.7, 0.68)
    elif inside(x, y, (20, 78, 84, 96)):
        c = (0.46, 0.46, 0.44)
    return c


def console_color_png():
    def pixel(x, y):
        if y < FRONT[3]:
            c = front_color(x, y)
        else:
            c = top_color(x, y - TOP[1])
        return tuple(gg.byte(v) for v in c)

    return gg.png_rgb(SIZE, SIZE, pixel)


def console_emissive_png():
    """Black but for the display strip (cyan, in segments 10 texels wide) and the
    three LEDs (soft-edged dots)."""
    cyan = (0.0, 0.78, 1.0)

    def pixel(x, y):
        if y >= FRONT[3]:
            return (0, 0, 0)
        if inside(x, y, DISPLAY_STRIP):
            seg = (x - DISPLAY_STRIP[0]) % 12
            k = 0.0 if seg >= 10 else 1.0
            return tuple(gg.byte(k * c) for c in cyan)
        for (cx, cy), colour in LEDS:
            r = math.hypot(x + 0.5 - cx, y + 0.5 - cy)
            if r < LED_RADIUS:
                k = min(1.0, (LED_RADIUS - r) / 1.2)
                return tuple(gg.byte(k * c) for c in colour)
        return (0, 0, 0)

    return gg.png_rgb(SIZE, SIZE, pixel)


def ball_uv(x, y):
    return (x + 0.5) / SIZE, (y + 0.5) / SIZE


def ball_dot(u, v):
    """How much of a status dot covers (u, v), 0..1, soft at its edge."""
    best = 0.0
    for du, dv in BALL_DOTS:
        r = math.hypot((u - du) / BALL_DOT_RADIUS, (v - dv) / (2.0 * BALL_DOT_RADIUS))
        best = max(best, min(1.0, max(0.0, (1.0 - r) / 0.25)))
    return best


def ball_color_png():
    """A woven fabric (warm light grey, a weave that tiles in u and v) with
    light rings round the status dots."""

    def pixel(x, y):
        u, v = ball_uv(x, y)
        warp = 0.5 + 0.5 * math.sin(2.0 * math.pi * 64.0 * u)
        weft = 0.5 + 0.5 * math.sin(2.0 * math.pi * 32.0 * v)
        over = warp if (x // 4 + y // 8) % 2 == 0 else weft
        k = 0.78 + 0.22 * over
        c = (0.8 * k, 0.78 * k, 0.72 * k)
        dot = ball_dot(u, v)
        for du, dv in BALL_DOTS:
            r = math.hypot((u - du) / BALL_DOT_RADIUS, (v - dv) / (2.0 * BALL_DOT_RADIUS))
            if 1.0 <= r < 1.6:
                c = (0.25, 0.25, 0.26)
        c = mix(c, (0.8, 1.0, 0.8), dot)
        return tuple(gg.byte(s) for s in c)

    return gg.png_rgb(SIZE, SIZE, pixel)


def ball_emissive_png():
    green = (0.1, 1.0, 0.25)

    def pixel(x, y):
        dot = ball_dot(*ball_uv(x, y))
        return tuple(gg.byte(dot * c) for c in green)

    return gg.png_rgb(SIZE, SIZE, pixel)


# ------------------------------------------------------------------- scenes


def emissive_material(name, base_texture, emissive_texture, roughness):
    return {
        "name": name,
        "pbrMetallicRoughness": dict(gg.pbr([1.0, 1.0, 1.0, 1.0], 0.0, roughness), baseColorTexture={"index": base_texture}),
        "emissiveTexture": {"index": emissive_texture},
        "emissiveFactor": [1.0, 1.0, 1.0],
        "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": EMISSIVE_STRENGTH}},
    }


def console_gltf():
    b = gg.Builder()
    # The front face in 32 x 16 cells (8 x 9 texels each), so that the display
    # strip and the LEDs are triangles of their own for a light that picks
    # triangles by their emitted power.
    body = b.geometry(
        gg.cuboid(
            WIDTH,
            HEIGHT,
            DEPTH,
            uv_rects={
                "front": uv_of(FRONT),
                "back": uv_of(TOP),
                "top": uv_of(TOP),
                "bottom": uv_of(TOP),
                "left": uv_of(SIDE),
                "right": uv_of(SIDE),
            },
            cells={"front": (32, 16)},
        )
    )
    ball = b.geometry(gg.uv_sphere(BALL_RADIUS))
    wall_z = -0.7
    ground = b.geometry(gg.rect((0.0, 0.0, 1.3), (3.5, 0.0, 0.0), (0.0, 0.0, -2.0)))
    wall = b.geometry(gg.rect((0.0, 1.4, wall_z), (3.5, 0.0, 0.0), (0.0, 1.4, 0.0)))
    images = [
        b.image(console_color_png(), "console base colour"),
        b.image(console_emissive_png(), "console emission: display strip and LEDs"),
        b.image(ball_color_png(), "speaker ball fabric"),
        b.image(ball_emissive_png(), "speaker ball status dots"),
    ]
    materials = [
        {"name": "ground", "pbrMetallicRoughness": gg.pbr([0.6, 0.6, 0.6, 1.0], 0.0, 1.0)},
        {"name": "wall", "pbrMetallicRoughness": gg.pbr([0.6, 0.6, 0.6, 1.0], 0.0, 1.0)},
        emissive_material("console", 0, 1, 0.6),
        emissive_material("speaker ball", 2, 3, 0.9),
    ]
    meshes = [
        {"name": "ground", "primitives": [gg.primitive(ground, 0)]},
        {"name": "wall", "primitives": [gg.primitive(wall, 1)]},
        {"name": "console", "primitives": [gg.primitive(body, 2)]},
        {"name": "speaker ball", "primitives": [gg.primitive(ball, 3)]},
    ]
    nodes = [
        {"name": "ground", "mesh": 0},
        {"name": "wall", "mesh": 1},
        {"name": "console", "mesh": 2, "translation": [-0.15, 0.0, 0.0]},
        {"name": "speaker ball", "mesh": 3, "translation": list(BALL_AT)},
        gg.camera_node("camera", (-0.2, 0.9, 2.6), (0.1, 0.3, 0.1)),
    ]
    doc = {
        "asset": gg.asset("make-emissive-gltf.py"),
        "extensionsUsed": ["KHR_materials_emissive_strength"],
        "scene": 0,
        "scenes": [{"name": "emissive console", "nodes": list(range(len(nodes)))}],
        "nodes": nodes,
        "cameras": [gg.perspective("camera", yfov=0.55, aspect_ratio=16.0 / 9.0)],
        "meshes": meshes,
        "materials": materials,
        "samplers": [{"magFilter": gg.LINEAR, "minFilter": gg.LINEAR, "wrapS": gg.REPEAT, "wrapT": gg.REPEAT}],
        "textures": [{"sampler": 0, "source": i} for i in range(len(images))],
        "images": images,
    }
    return b.finish(doc)


def main():
    gg.write_and_check(OUT_DIR, {"console.gltf": console_gltf()}, 300 * 1024)


if __name__ == "__main__":
    sys.exit(main())
