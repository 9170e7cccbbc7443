"""Writers for light probes (standard library only): Radiance .hdr (flat
RGBE scanlines) and little-endian .pfm."""
import math
import struct


def write_hdr(path, width, height, pixels):
    """pixels: list of rows (top first) of (r, g, b) floats."""
    out = bytearray(b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y %d +X %d\n" % (height, width))
    for row in pixels:
        for r, g, b in row:
            v = max(r, g, b)
            if v < 1e-32:
                out += b"\0\0\0\0"
                continue
            m, e = math.frexp(v)
            scale = m * 256.0 / v
            out += bytes([min(255, int(r * scale)), min(255, int(g * scale)), min(255, int(b * scale)), e + 128])
    with open(path, "wb") as f:
        f.write(out)


def write_pfm(path, width, height, pixels):
    """pixels: rows top first; PFM stores the bottom row first."""
    out = bytearray(b"PF\n%d %d\n-1.0\n" % (width, height))
    for row in reversed(pixels):
        for r, g, b in row:
            out += struct.pack("<3f", r, g, b)
    with open(path, "wb") as f:
        f.write(out)


def latlong_direction(s, t):
    """CONTRACT latlong: s = 0.5 + atan2(x, -z) / 2pi, t = acos(y) / pi."""
    phi = (s - 0.5) * 2 * math.pi
    theta = t * math.pi
    return (math.sin(theta) * math.sin(phi), math.cos(theta), -math.sin(theta) * math.cos(phi))


def sky_with_sun(width=256, height=128, sun_dir=(0.4, 0.6, -0.69), sun_radiance=4000.0, sun_cos=0.9995,
                 ground=(0.18, 0.16, 0.14), sun_tint=(1.0, 0.9, 0.75)):
    """A blue-to-white sky over a dark ground, with a small bright sun."""
    n = math.sqrt(sum(c * c for c in sun_dir))
    sun = [c / n for c in sun_dir]
    rows = []
    for y in range(height):
        row = []
        for x in range(width):
            d = latlong_direction((x + 0.5) / width, (y + 0.5) / height)
            if d[1] > 0:
                h = d[1]
                c = (0.35 + 0.45 * (1 - h), 0.55 + 0.35 * (1 - h), 1.0)
            else:
                c = tuple(ground)
            if sum(d[i] * sun[i] for i in range(3)) > sun_cos:
                c = tuple(sun_radiance * t for t in sun_tint)
            row.append(c)
        rows.append(row)
    return rows
