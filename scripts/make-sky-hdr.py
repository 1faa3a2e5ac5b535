#!/usr/bin/env python3
# Writes scenes/sky.hdr: a small synthetic equirectangular sky (256 x 128, Radiance RGBE,
# uncompressed scanlines) for environment-map scenes and tests. +Y is up: the top row
# looks straight up; the centre column faces -Z (snell's mapping). A blue gradient
# from the horizon (radiance 1.0) to the zenith (0.35, bluer), a sun of radiance 2000
# and 1.5 degrees radius at azimuth 40 degrees right of -Z and 35 degrees up, and below
# the horizon a brown ground of radiance 0.25 that darkens toward the nadir.
#
# Re-run from the repository root: python3 scripts/make-sky-hdr.py
# Python 3 standard library only; the output is the same bytes on every run.

import math
import os

W, H = 256, 128
SUN_AZIMUTH = math.radians(40.0)  # from -Z toward +X
SUN_ELEVATION = math.radians(35.0)
SUN_RADIUS = math.radians(1.5)
SUN = 2000.0


def direction(x, y):
    u = (x + 0.5) / W
    v = (y + 0.5) / H
    phi = (u - 0.5) * 2.0 * math.pi  # atan2(dx, -dz)
    theta = v * math.pi  # from +Y
    s = math.sin(theta)
    return (s * math.sin(phi), math.cos(theta), -s * math.cos(phi))


def radiance(d):
    sun = (
        math.cos(SUN_ELEVATION) * math.sin(SUN_AZIMUTH),
        math.sin(SUN_ELEVATION),
        -math.cos(SUN_ELEVATION) * math.cos(SUN_AZIMUTH),
    )
    cos_sun = sum(a * b for a, b in zip(d, sun))
    if cos_sun > math.cos(SUN_RADIUS):
        return (SUN, SUN * 0.95, SUN * 0.85)
    up = d[1]
    if up >= 0.0:
        t = up ** 0.5
        horizon, zenith = (1.0, 1.0, 1.05), (0.12, 0.22, 0.45)
        return tuple(h + (z - h) * t for h, z in zip(horizon, zenith))
    t = min(1.0, -up * 3.0)
    return tuple(c * (1.0 - 0.6 * t) for c in (0.25, 0.19, 0.13))


def rgbe(c):
    m = max(c)
    if m < 1e-32:
        return bytes(4)
    e = math.frexp(m)[1]
    scale = 256.0 / (2.0 ** e)
    return bytes([int(c[0] * scale), int(c[1] * scale), int(c[2] * scale), e + 128])


def main():
    root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
    out = os.path.join(root, "scenes", "sky.hdr")
    header = b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y %d +X %d\n" % (H, W)
    pixels = bytearray()
    for y in range(H):
        for x in range(W):
            pixels += rgbe(radiance(direction(x, y)))
    with open(out, "wb") as f:
        f.write(header + bytes(pixels))
    print("%s: %d bytes" % (out, len(header) + len(pixels)))


if __name__ == "__main__":
    main()
