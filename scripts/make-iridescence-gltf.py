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
# Python 3 standard library only.

import base64
import json
import math
import os
import struct
import sys
import zlib

OUT_DIR = os.path.join("scenes", "iridescence")

FLOAT = 5126
UNSIGNED_SHORT = 5123
UNSIGNED_INT = 5125
ARRAY_BUFFER = 34962
ELEMENT_ARRAY_BUFFER = 34963
LINEAR = 9729
REPEAT = 10497

DATA_URI = "data:application/octet-stream;base64,"


def f32(x):
    """x rounded to the float32 that is stored in the buffer."""
    return struct.unpack("<f", struct.pack("<f", x))[0]


# ----------------------------------------------------------------- geometry


def uv_sphere(radius, segments=48, rings=24):
    """A UV sphere centred on the origin.

    Returns (positions, normals, uvs, indices). u runs around the sphere (seam at
    -Z, u = 0.5 faces +Z) and increases to the right seen from outside with y up;
    v runs from the north pole (v = 0, +Y) to the south pole (v = 1). Triangles are
    counter-clockwise seen from outside; the degenerate pole triangles are left out.
    """
    positions, normals, uvs = [], [], []
    for i in range(rings + 1):
        v = i / rings
        theta = math.pi * v
        if i == 0:
            st, ct = 0.0, 1.0
        elif i == rings:
            st, ct = 0.0, -1.0
        else:
            st, ct = math.sin(theta), math.cos(theta)
        for j in range(segments + 1):
            u = j / segments
            phi = 2.0 * math.pi * u
            if j == segments:  # close the seam on exactly the same positions
                sp, cp = 0.0, 1.0
            else:
                sp, cp = math.sin(phi), math.cos(phi)
            n = (-st * sp, ct, -st * cp)
            normals.append(n)
            positions.append(tuple(radius * c for c in n))
            uvs.append((u, v))
    indices = []
    row = segments + 1
    for i in range(rings):
        for j in range(segments):
            a = i * row + j  # top left (seen from outside)
            b = a + 1  # top right
            c = a + row  # bottom left
            d = c + 1  # bottom right
            if i != 0:
                indices += [a, c, b]
            if i != rings - 1:
                indices += [b, c, d]
    return positions, normals, uvs, indices


def ground_quad(size):
    """A size x size quad at y = 0, normals +Y, two counter-clockwise triangles
    seen from above; u along +x, v along +z (v = 0 at the far edge, -z)."""
    h = size / 2.0
    positions = [(-h, 0.0, h), (h, 0.0, h), (h, 0.0, -h), (-h, 0.0, -h)]
    normals = [(0.0, 1.0, 0.0)] * 4
    uvs = [(0.0, 1.0), (1.0, 1.0), (1.0, 0.0), (0.0, 0.0)]
    indices = [0, 1, 2, 0, 2, 3]
    return positions, normals, uvs, indices


# ---------------------------------------------------------------------- PNG


def png_chunk(kind, data):
    body = kind + data
    return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body) & 0xFFFFFFFF)


def png_rgb(width, height, pixel):
    """An 8-bit RGB PNG; pixel(x, y) returns (r, g, b) in 0..255. Filter 0 on every row."""
    raw = bytearray()
    for y in range(height):
        raw.append(0)
        for x in range(width):
            raw += bytes(pixel(x, y))
    ihdr = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    return (
        b"\x89PNG\r\n\x1a\n"
        + png_chunk(b"IHDR", ihdr)
        + png_chunk(b"IDAT", zlib.compress(bytes(raw), 9))
        + png_chunk(b"IEND", b"")
    )


def byte(x):
    return max(0, min(255, int(round(x * 255.0))))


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


# ---------------------------------------------------------------- glTF build


class Builder:
    """Collects the binary buffer, bufferViews and accessors of one glTF file."""

    def __init__(self):
        self.data = bytearray()
        self.views = []
        self.accessors = []

    def _view(self, payload, target=None):
        while len(self.data) % 4:
            self.data.append(0)
        view = {"buffer": 0, "byteOffset": len(self.data), "byteLength": len(payload)}
        if target is not None:
            view["target"] = target
        self.data += payload
        self.views.append(view)
        return len(self.views) - 1

    def _accessor(self, acc):
        self.accessors.append(acc)
        return len(self.accessors) - 1

    def vec(self, values, kind, bounds=False):
        n = len(values[0])
        payload = b"".join(struct.pack("<%df" % n, *v) for v in values)
        acc = {
            "bufferView": self._view(payload, ARRAY_BUFFER),
            "componentType": FLOAT,
            "count": len(values),
            "type": kind,
        }
        if bounds:
            stored = [[f32(c) for c in v] for v in values]
            acc["min"] = [min(v[k] for v in stored) for k in range(n)]
            acc["max"] = [max(v[k] for v in stored) for k in range(n)]
        return self._accessor(acc)

    def indices(self, idx):
        big = max(idx) >= 65535
        fmt, ctype = ("<%dI", UNSIGNED_INT) if big else ("<%dH", UNSIGNED_SHORT)
        acc = {
            "bufferView": self._view(struct.pack(fmt % len(idx), *idx), ELEMENT_ARRAY_BUFFER),
            "componentType": ctype,
            "count": len(idx),
            "type": "SCALAR",
            "min": [min(idx)],
            "max": [max(idx)],
        }
        return self._accessor(acc)

    def geometry(self, geo):
        """Accessors of one primitive: {"attributes": ..., "indices": ...}."""
        positions, normals, uvs, idx = geo
        return {
            "attributes": {
                "POSITION": self.vec(positions, "VEC3", bounds=True),
                "NORMAL": self.vec(normals, "VEC3"),
                "TEXCOORD_0": self.vec(uvs, "VEC2"),
            },
            "indices": self.indices(idx),
        }

    def image(self, png, name):
        return {"name": name, "bufferView": self._view(png), "mimeType": "image/png"}

    def finish(self, doc):
        while len(self.data) % 4:
            self.data.append(0)
        doc["buffers"] = [
            {
                "byteLength": len(self.data),
                "uri": DATA_URI + base64.b64encode(bytes(self.data)).decode("ascii"),
            }
        ]
        doc["bufferViews"] = self.views
        doc["accessors"] = self.accessors
        return doc


def primitive(geo_accessors, material):
    prim = {"attributes": dict(geo_accessors["attributes"]), "indices": geo_accessors["indices"], "mode": 4}
    prim["material"] = material
    return prim


def look_at_quaternion(eye, target, up=(0.0, 1.0, 0.0)):
    """Unit quaternion [x, y, z, w] of a node at `eye` whose local -Z points at
    `target` and whose local +Y is as close to `up` as it can be."""

    def sub(a, b):
        return [a[i] - b[i] for i in range(3)]

    def norm(a):
        length = math.sqrt(sum(c * c for c in a))
        return [c / length for c in a]

    def cross(a, b):
        return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]

    z = norm(sub(eye, target))  # local +Z points back, away from the target
    x = norm(cross(up, z))
    y = cross(z, x)
    # rotation matrix with columns x, y, z -> quaternion
    m00, m01, m02 = x[0], y[0], z[0]
    m10, m11, m12 = x[1], y[1], z[1]
    m20, m21, m22 = x[2], y[2], z[2]
    tr = m00 + m11 + m22
    if tr > 0.0:
        s = math.sqrt(tr + 1.0) * 2.0
        q = [(m21 - m12) / s, (m02 - m20) / s, (m10 - m01) / s, 0.25 * s]
    elif m00 > m11 and m00 > m22:
        s = math.sqrt(1.0 + m00 - m11 - m22) * 2.0
        q = [0.25 * s, (m01 + m10) / s, (m02 + m20) / s, (m21 - m12) / s]
    elif m11 > m22:
        s = math.sqrt(1.0 + m11 - m00 - m22) * 2.0
        q = [(m01 + m10) / s, 0.25 * s, (m12 + m21) / s, (m02 - m20) / s]
    else:
        s = math.sqrt(1.0 + m22 - m00 - m11) * 2.0
        q = [(m02 + m20) / s, (m12 + m21) / s, 0.25 * s, (m10 - m01) / s]
    length = math.sqrt(sum(c * c for c in q))
    return [c / length for c in q]


def camera_node(name, eye, target, camera=0):
    return {
        "name": name,
        "camera": camera,
        "translation": list(eye),
        "rotation": look_at_quaternion(eye, target),
    }


def perspective(name):
    return {
        "name": name,
        "type": "perspective",
        "perspective": {"yfov": 0.6, "aspectRatio": 1.5, "znear": 0.05},
    }


def asset():
    return {"version": "2.0", "generator": "snell scripts/make-iridescence-gltf.py"}


def pbr(base, metallic, roughness):
    return {"baseColorFactor": list(base), "metallicFactor": metallic, "roughnessFactor": roughness}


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
        "asset": asset(),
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
        "asset": asset(),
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
        "asset": asset(),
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


# ------------------------------------------------------------------ checks


COMPONENTS = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}
COMPONENT_FORMAT = {5120: "b", 5121: "B", 5122: "h", 5123: "H", 5125: "I", 5126: "f"}


def check_png(png, where):
    assert png[:8] == b"\x89PNG\r\n\x1a\n", where + ": no PNG signature"
    pos, idat, width, height = 8, b"", None, None
    kinds = []
    while pos < len(png):
        (length,) = struct.unpack(">I", png[pos : pos + 4])
        kind = png[pos + 4 : pos + 8]
        data = png[pos + 8 : pos + 8 + length]
        (crc,) = struct.unpack(">I", png[pos + 8 + length : pos + 12 + length])
        assert crc == zlib.crc32(kind + data) & 0xFFFFFFFF, "%s: bad CRC on %r" % (where, kind)
        kinds.append(kind)
        if kind == b"IHDR":
            width, height, depth, ctype, comp, filt, lace = struct.unpack(">IIBBBBB", data)
            assert (depth, ctype, comp, filt, lace) == (8, 2, 0, 0, 0), where + ": not 8-bit RGB"
        elif kind == b"IDAT":
            idat += data
        pos += 12 + length
    assert kinds[0] == b"IHDR" and kinds[-1] == b"IEND", where + ": bad chunk order"
    raw = zlib.decompress(idat)
    assert len(raw) == height * (1 + width * 3), where + ": IDAT holds %d bytes" % len(raw)
    assert all(raw[y * (1 + width * 3)] == 0 for y in range(height)), where + ": unexpected filter"
    return width, height, raw


def check_gltf(path):
    """Reads `path` back and checks what glTF requires of it; returns a summary."""
    with open(path, "rb") as f:
        text = f.read()
    doc = json.loads(text)
    assert doc["asset"]["version"] == "2.0"
    used = doc.get("extensionsUsed", [])
    for ext in doc.get("extensionsRequired", []):
        assert ext in used, "%s: %s required but not used" % (path, ext)

    (buf,) = doc["buffers"]
    assert buf["uri"].startswith(DATA_URI)
    data = base64.b64decode(buf["uri"][len(DATA_URI) :], validate=True)
    assert len(data) == buf["byteLength"], "%s: byteLength %d, data %d" % (path, buf["byteLength"], len(data))

    views = doc["bufferViews"]
    for i, v in enumerate(views):
        assert v["buffer"] == 0
        assert v.get("byteOffset", 0) + v["byteLength"] <= len(data), "%s: bufferView %d overruns" % (path, i)

    def read(acc_index):
        acc = doc["accessors"][acc_index]
        view = views[acc["bufferView"]]
        fmt = COMPONENT_FORMAT[acc["componentType"]]
        size = struct.calcsize(fmt)
        n = COMPONENTS[acc["type"]]
        offset = acc.get("byteOffset", 0)
        stride = view.get("byteStride", size * n)
        assert (view.get("byteOffset", 0) + offset) % size == 0, "%s: accessor %d misaligned" % (path, acc_index)
        need = offset + stride * (acc["count"] - 1) + size * n
        assert need <= view["byteLength"], "%s: accessor %d overruns its bufferView" % (path, acc_index)
        start = view.get("byteOffset", 0) + offset
        return [
            struct.unpack_from("<%d%s" % (n, fmt), data, start + k * stride) for k in range(acc["count"])
        ]

    for i in range(len(doc["accessors"])):
        read(i)

    triangles = 0
    for mesh in doc["meshes"]:
        for prim in mesh["primitives"]:
            attrs = prim["attributes"]
            pos_acc = doc["accessors"][attrs["POSITION"]]
            pos = read(attrs["POSITION"])
            count = len(pos)
            for k in range(3):
                assert pos_acc["min"][k] == min(p[k] for p in pos), "%s: POSITION min" % path
                assert pos_acc["max"][k] == max(p[k] for p in pos), "%s: POSITION max" % path
            nrm = read(attrs["NORMAL"])
            uv = read(attrs["TEXCOORD_0"])
            assert len(nrm) == count and len(uv) == count
            for n in nrm:
                assert abs(math.sqrt(sum(c * c for c in n)) - 1.0) < 1e-6, "%s: normal not unit" % path
            idx_acc = doc["accessors"][prim["indices"]]
            assert idx_acc["componentType"] in (UNSIGNED_SHORT, UNSIGNED_INT)
            idx = [t[0] for t in read(prim["indices"])]
            assert len(idx) % 3 == 0
            assert max(idx) < count, "%s: index %d >= vertex count %d" % (path, max(idx), count)
            assert idx_acc["min"] == [min(idx)] and idx_acc["max"] == [max(idx)]
            # winding: every triangle's geometric normal agrees with its vertex normals
            for t in range(0, len(idx), 3):
                a, b, c = (pos[idx[t + k]] for k in range(3))
                e1 = [b[k] - a[k] for k in range(3)]
                e2 = [c[k] - a[k] for k in range(3)]
                g = [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]]
                ns = [sum(nrm[idx[t + k]][j] for k in range(3)) for j in range(3)]
                assert sum(g[j] * ns[j] for j in range(3)) > 0.0, "%s: triangle %d winds clockwise" % (path, t // 3)
            triangles += len(idx) // 3

    images = []
    for i, img in enumerate(doc.get("images", [])):
        if "bufferView" in img:
            assert img["mimeType"] == "image/png"
            v = views[img["bufferView"]]
            png = data[v.get("byteOffset", 0) : v.get("byteOffset", 0) + v["byteLength"]]
        else:
            assert img["uri"].startswith("data:image/png;base64,")
            png = base64.b64decode(img["uri"].split(",", 1)[1])
        w, h, _ = check_png(png, "%s image %d" % (path, i))
        images.append("%dx%d" % (w, h))

    for mat in doc.get("materials", []):
        for ext_name in mat.get("extensions", {}):
            assert ext_name in used, "%s: %s not in extensionsUsed" % (path, ext_name)
        ir = mat.get("extensions", {}).get("KHR_materials_iridescence")
        if ir:
            for key in ("iridescenceTexture", "iridescenceThicknessTexture"):
                if key in ir:
                    assert ir[key]["index"] < len(doc["textures"])

    for node in doc["nodes"]:
        if "rotation" in node:
            x, y, z, w = node["rotation"]
            assert abs(x * x + y * y + z * z + w * w - 1.0) < 1e-9
        if "extensions" in node:
            for ext_name in node["extensions"]:
                assert ext_name in used
    return len(text), triangles, images


def camera_forward(q):
    """World direction of a node's local -Z under rotation q = [x, y, z, w]."""
    x, y, z, w = q
    # third column of the rotation matrix, negated
    return [-(2 * (x * z + w * y)), -(2 * (y * z - w * x)), -(1 - 2 * (x * x + y * y))]


def main():
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    os.chdir(root)
    os.makedirs(OUT_DIR, exist_ok=True)
    files = {
        "spheres.gltf": spheres_gltf(),
        "required.gltf": required_gltf(),
        "zero-thickness.gltf": zero_thickness_gltf(),
    }
    for name, doc in files.items():
        path = os.path.join(OUT_DIR, name)
        text = json.dumps(doc, indent=1, ensure_ascii=True) + "\n"
        with open(path, "w", encoding="ascii", newline="\n") as f:
            f.write(text)
    for name, doc in files.items():
        path = os.path.join(OUT_DIR, name)
        size, triangles, images = check_gltf(path)
        assert size < 120 * 1024, "%s is %d bytes" % (path, size)
        for node in doc["nodes"]:
            if "camera" in node:
                fwd = camera_forward(node["rotation"])
                print("  %s camera at %s looks along %s" % (name, node["translation"], [round(c, 4) for c in fwd]))
        print("%s: %d bytes, %d triangles, images %s" % (path, size, triangles, images or "none"))


if __name__ == "__main__":
    sys.exit(main())
