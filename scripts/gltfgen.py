# Shared helpers of the glTF scene generators in scripts/ (make-iridescence-gltf.py,
# make-emissive-gltf.py): glTF constants, procedural geometry (UV sphere, quads,
# cuboid), an 8-bit RGB PNG encoder, a builder of one embedded buffer with its
# bufferViews and accessors, camera nodes, and the read-back checks every
# generator runs on what it wrote (JSON, buffer and accessor bounds, index range,
# POSITION min/max, winding, PNG decoding, texture references).
#
# Everything here is deterministic: the same inputs give the same bytes.
# Python 3 standard library only.

import base64
import json
import math
import os
import struct
import zlib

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


def rect(center, right, up, uv_rect=(0.0, 0.0, 1.0, 1.0), cells=(1, 1)):
    """A rectangle centre +- right +- up (half-extent vectors), facing
    right x up, as cells = (across, down) quads of two counter-clockwise
    triangles each, seen from that side (finer cells let a renderer that picks
    emitting triangles by their power find a texture's lit details).

    Seen from the front, u runs from uv_rect's u0 at the left edge to u1 at the
    right, v from v0 at the top edge to v1 at the bottom (glTF's v = 0 is an
    image's top row), so a texture region appears upright.
    """
    u0, v0, u1, v1 = uv_rect
    n = [right[1] * up[2] - right[2] * up[1], right[2] * up[0] - right[0] * up[2], right[0] * up[1] - right[1] * up[0]]
    length = math.sqrt(sum(c * c for c in n))
    normal = tuple(c / length + 0.0 for c in n)  # + 0.0: no negative zeros
    nx, ny = cells
    # Grid points row by row from the bottom, every other row right to left, so
    # one cell's vertices are bottom left, bottom right, top right, top left.
    positions, uvs, slot = [], [], {}
    for j in range(ny + 1):
        for i in range(nx + 1) if j % 2 == 0 else range(nx, -1, -1):
            fa, fb = i / nx, j / ny
            a, b = 2.0 * fa - 1.0, 2.0 * fb - 1.0
            slot[i, j] = len(positions)
            positions.append(tuple(center[k] + a * right[k] + b * up[k] + 0.0 for k in range(3)))
            uvs.append(((1.0 - fa) * u0 + fa * u1, fb * v0 + (1.0 - fb) * v1))
    indices = []
    for j in range(ny):
        for i in range(nx):
            bl, br, tr, tl = slot[i, j], slot[i + 1, j], slot[i + 1, j + 1], slot[i, j + 1]
            indices += [bl, br, tr, bl, tr, tl]
    return positions, [normal] * len(positions), uvs, indices


def ground_quad(size):
    """A size x size quad at y = 0, normals +Y, two counter-clockwise triangles
    seen from above; u along +x, v along +z (v = 0 at the far edge, -z)."""
    h = size / 2.0
    return rect((0.0, 0.0, 0.0), (h, 0.0, 0.0), (0.0, 0.0, -h))


def merge(*geos):
    """One primitive's (positions, normals, uvs, indices) from several."""
    positions, normals, uvs, indices = [], [], [], []
    for p, n, t, idx in geos:
        indices += [len(positions) + i for i in idx]
        positions += p
        normals += n
        uvs += t
    return positions, normals, uvs, indices


CUBOID_FACES = ("front", "back", "right", "left", "top", "bottom")


def cuboid(width, height, depth, uv_rects=None, cells=None, base=(0.0, 0.0, 0.0)):
    """A width (x) x height (y) x depth (z) box standing on `base` (the centre of
    its bottom face), with outward normals and vertices of its own per face.

    uv_rects maps a face ("front" +Z, "back" -Z, "right" +X, "left" -X, "top" +Y,
    "bottom" -Y) to its (u0, v0, u1, v1) region of the texture, the whole image
    by default; cells maps a face to its (across, down) quads, (1, 1) by default.
    Seen from outside each face is upright: the sides with +Y up, the top with
    the back edge (-Z) up, the bottom with the front edge (+Z) up.
    """
    uv_rects = uv_rects or {}
    cells = cells or {}
    x, y, z = width / 2.0, height / 2.0, depth / 2.0
    c = (base[0], base[1] + y, base[2])

    def at(dx, dy, dz):
        return (c[0] + dx, c[1] + dy, c[2] + dz)

    faces = {
        "front": (at(0.0, 0.0, z), (x, 0.0, 0.0), (0.0, y, 0.0)),
        "back": (at(0.0, 0.0, -z), (-x, 0.0, 0.0), (0.0, y, 0.0)),
        "right": (at(x, 0.0, 0.0), (0.0, 0.0, -z), (0.0, y, 0.0)),
        "left": (at(-x, 0.0, 0.0), (0.0, 0.0, z), (0.0, y, 0.0)),
        "top": (at(0.0, y, 0.0), (x, 0.0, 0.0), (0.0, 0.0, -z)),
        "bottom": (at(0.0, -y, 0.0), (x, 0.0, 0.0), (0.0, 0.0, z)),
    }
    return merge(*(rect(*faces[f], uv_rects.get(f, (0.0, 0.0, 1.0, 1.0)), cells.get(f, (1, 1))) for f in CUBOID_FACES))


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


def perspective(name, yfov=0.6, aspect_ratio=1.5, znear=0.05):
    return {
        "name": name,
        "type": "perspective",
        "perspective": {"yfov": yfov, "aspectRatio": aspect_ratio, "znear": znear},
    }


def asset(script):
    """The glTF asset block; `script` names the generator, e.g. "make-emissive-gltf.py"."""
    return {"version": "2.0", "generator": "snell scripts/" + script}


def pbr(base, metallic, roughness):
    return {"baseColorFactor": list(base), "metallicFactor": metallic, "roughnessFactor": roughness}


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
        for ref in texture_refs(mat):
            assert ref["index"] < len(doc["textures"]), "%s: material %r texture %d" % (path, mat.get("name"), ref["index"])
            assert ref.get("texCoord", 0) == 0, "%s: only TEXCOORD_0 is written" % path

    for tex in doc.get("textures", []):
        assert tex["source"] < len(doc["images"]), "%s: texture source %d" % (path, tex["source"])
        if "sampler" in tex:
            assert tex["sampler"] < len(doc["samplers"])

    for node in doc["nodes"]:
        if "rotation" in node:
            x, y, z, w = node["rotation"]
            assert abs(x * x + y * y + z * z + w * w - 1.0) < 1e-9
        if "extensions" in node:
            for ext_name in node["extensions"]:
                assert ext_name in used
    return len(text), triangles, images


def texture_refs(obj):
    """Every textureInfo ({"index": ...}) under a material's keys that end in "Texture"."""
    if isinstance(obj, dict):
        for key, value in obj.items():
            if key.endswith("Texture") and isinstance(value, dict):
                yield value
            else:
                yield from texture_refs(value)
    elif isinstance(obj, list):
        for value in obj:
            yield from texture_refs(value)


def camera_forward(q):
    """World direction of a node's local -Z under rotation q = [x, y, z, w]."""
    x, y, z, w = q
    # third column of the rotation matrix, negated
    return [-(2 * (x * z + w * y)), -(2 * (y * z - w * x)), -(1 - 2 * (x * x + y * y))]




def repo_root():
    """The repository: the parent of this scripts/ folder."""
    return os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def write_and_check(out_dir, files, max_bytes):
    """Writes each {name: glTF document} to out_dir (relative to the repository
    root) as indented ASCII JSON, then reads every file back, checks it and
    prints its size, triangles, images and where its cameras look."""
    os.chdir(repo_root())
    os.makedirs(out_dir, exist_ok=True)
    for name, doc in files.items():
        path = os.path.join(out_dir, name)
        text = json.dumps(doc, indent=1, ensure_ascii=True) + "\n"
        with open(path, "w", encoding="ascii", newline="\n") as f:
            f.write(text)
    for name, doc in files.items():
        path = os.path.join(out_dir, name)
        size, triangles, images = check_gltf(path)
        assert size < max_bytes, "%s is %d bytes" % (path, size)
        for node in doc["nodes"]:
            if "camera" in node:
                fwd = camera_forward(node["rotation"])
                print("  %s camera at %s looks along %s" % (name, node["translation"], [round(c, 4) for c in fwd]))
        print("%s: %d bytes, %d triangles, images %s" % (path, size, triangles, images or "none"))
