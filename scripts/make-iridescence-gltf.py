#!/usr/bin/env python3
# Generates the glTF 2.0 test scenes for KHR_materials_iridescence (thin-film
# interference) in scenes/iridescence/:
#
#   spheres.gltf        showcase: grey ground quad, three r = 0.6 spheres
#                       (thin-walled soap bubble with a thickness texture,
#                       coated metal, coated solid glass with an iridescence
#                       mask texture), a camera and two KHR_lights_punctual
#                       point lights
#   required.gltf       one coated metal sphere, KHR_materials_iridescence in
#                       extensionsRequired, no camera or lights
#   zero-thickness.gltf two copper-coloured metal spheres, the right one with a
#                       film 0 nm thick (must render the same as no film), a
#                       camera, no lights
#
# All geometry and the two 64x64 PNG textures are generated here (nothing is
# copied from elsewhere); each file is a self-contained .gltf with its one
# buffer embedded as a base64 data URI and the PNGs in bufferViews
# (mimeType image/png). The output is deterministic: same bytes on every run.
# Every written file is then read back and checked (JSON, buffer and accessor
# bounds, index range, POSITION min/max, winding, PNG decoding).
#
# Re-run from the repository root with:
#
#   python3 scripts/make-iridescence-gltf.py
#
# The generic helpers (geometry, PNG encoding, the buffer builder, cameras and
# the read-back checks) are shared with the other generators in scripts/gltfgen.py.
#
# Python 3 standard library only.

import math
import os
import sys

sys.dont_write_bytecode = True  # no scripts/__pycache__
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from gltfgen import (  # noqa: E402
    LINEAR,
    REPEAT,
    Builder,
    asset,
    byte,
    camera_node,
    ground_quad,
    perspective,
    pbr,
    png_rgb,
    primitive,
    uv_sphere,
    write_and_check,
)

OUT_DIR = os.path.join("scenes", "iridescence")


# ---------------------------------------------------------------------- PNG


def thickness_png(size=64):
    """G channel: a smooth swirl, 0.5 + 0.5 sin(...) of sine waves of (u, v) with
    whole periods in u and v, so it tiles with repeat wrapping (no seam on the
    sphere). R = B = 0, so only G carries the film thickness."""
    tau = 2.0 * math.pi

    def pixel(x, y):
        u = (x + 0.5) / size
        v = (y + 0.5) / size
        phase = (
            tau * (2.0 * u + 3.0 * v)
            + 1.2 * math.sin(tau * (3.0 * u - v))
            + 0.8 * math.sin(tau * (u + 2.0 * v))
        )
        return (0, byte(0.5 + 0.5 * math.sin(phase)), 0)

    return png_rgb(size, size, pixel)


def stripes_png(size=64, bands=8):
    """R channel (and G, B, so it looks grey): hard horizontal stripes, 1 and 0
    alternately, `bands` of them down v (latitude bands on the sphere)."""

    def pixel(x, y):
        on = (y * bands // size) % 2 == 0
        c = 255 if on else 0
        return (c, c, c)

    return png_rgb(size, size, pixel)


# ------------------------------------------------------------------- scenes


def spheres_gltf():
    b = Builder()
    sphere = b.geometry(uv_sphere(0.6))
    ground = b.geometry(ground_quad(8.0))
    images = [
        b.image(thickness_png(), "film thickness swirl (G channel)"),
        b.image(stripes_png(), "iridescence stripes (R channel)"),
    ]
    materials = [
        {
            "name": "ground",
            "pbrMetallicRoughness": pbr([0.6, 0.6, 0.6, 1.0], 0.0, 0.8),
        },
        {
            "name": "soap bubble",
            "pbrMetallicRoughness": pbr([1.0, 1.0, 1.0, 1.0], 0.0, 0.0),
            "extensions": {
                "KHR_materials_transmission": {"transmissionFactor": 1.0},
                # The sheet itself has the index of air: the film of water is the
                # bubble (air / water / air), not a layer on a sheet of water.
                "KHR_materials_ior": {"ior": 1.0},
                "KHR_materials_iridescence": {
                    "iridescenceFactor": 1.0,
                    "iridescenceIor": 1.33,
                    "iridescenceThicknessMinimum": 200.0,
                    "iridescenceThicknessMaximum": 800.0,
                    "iridescenceThicknessTexture": {"index": 0},
                },
            },
        },
        {
            "name": "coated metal",
            # A metal of F0 0.55 under a film of n = 2.0, like an oxide on steel or
            # titanium: the film's reflection is strong enough against the metal's
            # to colour it.
            "pbrMetallicRoughness": pbr([0.55, 0.55, 0.55, 1.0], 1.0, 0.0),
            "extensions": {
                "KHR_materials_iridescence": {
                    "iridescenceFactor": 1.0,
                    "iridescenceIor": 2.0,
                    "iridescenceThicknessMinimum": 100.0,
                    "iridescenceThicknessMaximum": 450.0,
                },
            },
        },
        {
            "name": "coated glass",
            "pbrMetallicRoughness": pbr([1.0, 1.0, 1.0, 1.0], 0.0, 0.0),
            "extensions": {
                "KHR_materials_transmission": {"transmissionFactor": 1.0},
                "KHR_materials_ior": {"ior": 1.5},
                "KHR_materials_volume": {"thicknessFactor": 1.2},
                "KHR_materials_iridescence": {
                    "iridescenceFactor": 0.8,
                    "iridescenceTexture": {"index": 1},
                    "iridescenceIor": 1.3,
                    "iridescenceThicknessMinimum": 100.0,
                    "iridescenceThicknessMaximum": 300.0,
                },
            },
        },
    ]
    meshes = [
        {"name": "ground", "primitives": [primitive(ground, 0)]},
        {"name": "soap bubble sphere", "primitives": [primitive(sphere, 1)]},
        {"name": "coated metal sphere", "primitives": [primitive(sphere, 2)]},
        {"name": "coated glass sphere", "primitives": [primitive(sphere, 3)]},
    ]
    nodes = [
        {"name": "ground", "mesh": 0},
        {"name": "soap bubble", "mesh": 1, "translation": [-1.5, 0.6, 0.0]},
        {"name": "coated metal", "mesh": 2, "translation": [0.0, 0.6, 0.0]},
        {"name": "coated glass", "mesh": 3, "translation": [1.5, 0.6, 0.0]},
        camera_node("camera", (0.0, 1.6, 5.2), (0.0, 0.5, 0.0)),
        {"name": "key light", "translation": [2.5, 4.0, 3.0], "extensions": {"KHR_lights_punctual": {"light": 0}}},
        {"name": "fill light", "translation": [-3.0, 3.0, 2.0], "extensions": {"KHR_lights_punctual": {"light": 1}}},
    ]
    doc = {
        "asset": asset("make-iridescence-gltf.py"),
        "extensionsUsed": [
            "KHR_materials_iridescence",
            "KHR_materials_transmission",
            "KHR_materials_ior",
            "KHR_materials_volume",
            "KHR_lights_punctual",
        ],
        "extensions": {
            "KHR_lights_punctual": {
                "lights": [
                    {"name": "key", "type": "point", "color": [1.0, 1.0, 1.0], "intensity": 60.0},
                    {"name": "fill", "type": "point", "color": [1.0, 1.0, 1.0], "intensity": 20.0},
                ]
            }
        },
        "scene": 0,
        "scenes": [{"name": "iridescent spheres", "nodes": list(range(len(nodes)))}],
        "nodes": nodes,
        "cameras": [perspective("camera")],
        "meshes": meshes,
        "materials": materials,
        "samplers": [{"magFilter": LINEAR, "minFilter": LINEAR, "wrapS": REPEAT, "wrapT": REPEAT}],
        "textures": [{"sampler": 0, "source": 0}, {"sampler": 0, "source": 1}],
        "images": images,
    }
    return b.finish(doc)


def required_gltf():
    b = Builder()
    sphere = b.geometry(uv_sphere(1.0))
    ground = b.geometry(ground_quad(3.0))
    doc = {
        "asset": asset("make-iridescence-gltf.py"),
        "extensionsUsed": ["KHR_materials_iridescence"],
        "extensionsRequired": ["KHR_materials_iridescence"],
        "scene": 0,
        "scenes": [{"name": "required iridescence", "nodes": [0, 1]}],
        # A lit ground for the polished sphere to reflect.
        "nodes": [{"name": "coated metal", "mesh": 0, "translation": [0.0, 1.0, 0.0]}, {"name": "ground", "mesh": 1}],
        "meshes": [
            {"name": "coated metal sphere", "primitives": [primitive(sphere, 0)]},
            {"name": "ground", "primitives": [primitive(ground, 1)]},
        ],
        "materials": [
            {
                "name": "coated metal",
                "pbrMetallicRoughness": pbr([0.55, 0.55, 0.55, 1.0], 1.0, 0.0),
                "extensions": {
                    "KHR_materials_iridescence": {
                        "iridescenceFactor": 1.0,
                        "iridescenceIor": 2.0,
                        "iridescenceThicknessMinimum": 100.0,
                        "iridescenceThicknessMaximum": 380.0,
                    }
                },
            },
            {"name": "ground", "pbrMetallicRoughness": pbr([0.6, 0.6, 0.6, 1.0], 0.0, 0.8)},
        ],
    }
    return b.finish(doc)


def zero_thickness_gltf():
    b = Builder()
    sphere = b.geometry(uv_sphere(0.6))
    ground = b.geometry(ground_quad(8.0))
    base = [0.9, 0.6, 0.3, 1.0]
    doc = {
        "asset": asset("make-iridescence-gltf.py"),
        "extensionsUsed": ["KHR_materials_iridescence"],
        "scene": 0,
        "scenes": [{"name": "zero-thickness film", "nodes": [0, 1, 2, 3]}],
        "nodes": [
            {"name": "bare metal", "mesh": 0, "translation": [-0.7, 0.0, 0.0]},
            {"name": "metal with 0 nm film", "mesh": 1, "translation": [0.7, 0.0, 0.0]},
            camera_node("camera", (0.0, 0.5, 4.0), (0.0, 0.0, 0.0)),
            # A lit ground for the polished spheres to reflect.
            {"name": "ground", "mesh": 2, "translation": [0.0, -0.6, 0.0]},
        ],
        "cameras": [perspective("camera")],
        "meshes": [
            {"name": "bare metal sphere", "primitives": [primitive(sphere, 0)]},
            {"name": "zero-film metal sphere", "primitives": [primitive(sphere, 1)]},
            {"name": "ground", "primitives": [primitive(ground, 2)]},
        ],
        "materials": [
            {"name": "bare metal", "pbrMetallicRoughness": pbr(base, 1.0, 0.0)},
            {
                "name": "metal with 0 nm film",
                "pbrMetallicRoughness": pbr(base, 1.0, 0.0),
                "extensions": {
                    "KHR_materials_iridescence": {
                        "iridescenceFactor": 1.0,
                        "iridescenceIor": 1.6,
                        "iridescenceThicknessMinimum": 0.0,
                        "iridescenceThicknessMaximum": 0.0,
                    }
                },
            },
            {"name": "ground", "pbrMetallicRoughness": pbr([0.6, 0.6, 0.6, 1.0], 0.0, 0.8)},
        ],
    }
    return b.finish(doc)


def main():
    files = {
        "spheres.gltf": spheres_gltf(),
        "required.gltf": required_gltf(),
        "zero-thickness.gltf": zero_thickness_gltf(),
    }
    write_and_check(OUT_DIR, files, 120 * 1024)


if __name__ == "__main__":
    sys.exit(main())
