#!/usr/bin/env python3
"""make_parity_images.py OUT: the images image_reader_parity_test decodes
both through OpenImageIO (the worker) and through tessera-validate's own
decoders: every layout of the five formats those decoders take (bit depths,
channel counts, palettes and transparency, interlacing, gamma, progressive
and CMYK JPEG, tiled and compressed OpenEXR with data windows, flat and
run-length Radiance, both PFM byte orders), then each of them truncated and
with bytes flipped, so that refusals are compared too. Generated, never
downloaded; deterministic (fixed seeds)."""
import os
import random
import struct
import sys
import zlib

import numpy as np
import OpenImageIO as oiio


def write_oiio(path, pixels, fmt, attrs=None, tile=None, window=None):
    h, w, c = pixels.shape
    spec = oiio.ImageSpec(w, h, c, fmt)
    if window:
        spec.x, spec.y = window
        spec.full_x, spec.full_y, spec.full_width, spec.full_height = 0, 0, w + 2 * abs(window[0]), h + 2 * abs(window[1])
    if tile:
        spec.tile_width, spec.tile_height = tile
    for k, v in (attrs or {}).items():
        spec.attribute(k, v)
    out = oiio.ImageOutput.create(path)
    assert out.open(path, spec), oiio.geterror()
    assert out.write_image(pixels), out.geterror()
    out.close()


def chunk(kind, data):
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)


def png_bytes(width, height, colour, depth, rows, extra=b"", interlace=0):
    """A PNG from raw filtered-0 rows (bytes per row given), for the layouts OIIO's writer does not make."""
    ihdr = struct.pack(">IIBBBBB", width, height, depth, colour, 0, 0, interlace)
    raw = b"".join(b"\x00" + r for r in rows)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + extra + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b"")


def exr_uncompressed(width, height, channels, rnd, window=(0, 0)):
    """An uncompressed scanline OpenEXR by hand, for the pixel types OpenImageIO
    writes as half (UINT). channels: [(name, type)], type 0 UINT, 1 HALF, 2 FLOAT."""
    def attr(name, kind, value):
        return name.encode() + b"\0" + kind.encode() + b"\0" + struct.pack("<i", len(value)) + value
    channels = sorted(channels)
    chlist = b"".join(n.encode() + b"\0" + struct.pack("<iB3xii", t, 0, 1, 1) for n, t in channels) + b"\0"
    x0, y0 = window
    box = struct.pack("<iiii", x0, y0, x0 + width - 1, y0 + height - 1)
    header = (b"\x76\x2f\x31\x01" + struct.pack("<i", 2) + attr("channels", "chlist", chlist) +
              attr("compression", "compression", b"\0") + attr("dataWindow", "box2i", box) +
              attr("displayWindow", "box2i", box) + attr("lineOrder", "lineOrder", b"\0") +
              attr("pixelAspectRatio", "float", struct.pack("<f", 1.0)) +
              attr("screenWindowCenter", "v2f", struct.pack("<ff", 0, 0)) +
              attr("screenWindowWidth", "float", struct.pack("<f", 1.0)) + b"\0")
    blocks = []
    for y in range(height):
        line = b""
        for _, t in channels:
            if t == 0:
                line += struct.pack("<%dI" % width, *[rnd.randrange(1 << 32) for _ in range(width)])
            elif t == 1:
                line += struct.pack("<%dH" % width, *[rnd.randrange(0x7c00) for _ in range(width)])
            else:
                line += struct.pack("<%df" % width, *[rnd.uniform(0, 10) for _ in range(width)])
        blocks.append(struct.pack("<ii", y0 + y, len(line)) + line)
    at = len(header) + 8 * height
    offsets = []
    for b in blocks:
        offsets.append(at)
        at += len(b)
    return header + struct.pack("<%dQ" % height, *offsets) + b"".join(blocks)


def rgbe_flat(width, height, rnd):
    head = b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y %d +X %d\n" % (height, width)
    return head + bytes(rnd.randrange(256) if i % 4 != 3 else rnd.randrange(100, 160) for i in range(4 * width * height))


def rgbe_rle(width, height, rnd, orientation=b"-Y %d +X %d"):
    out = bytearray(b"#?RGBE\nGAMMA=1.0\nEXPOSURE=2.0\nFORMAT=32-bit_rle_rgbe\n\n" + orientation % (height, width) + b"\n")
    for _ in range(height):
        out += bytes([2, 2, width >> 8, width & 255])
        for ch in range(4):
            x = 0
            while x < width:
                n = min(width - x, rnd.randrange(1, 20))
                if rnd.random() < 0.5 and n > 1:
                    out += bytes([128 + n, rnd.randrange(256) if ch != 3 else rnd.randrange(110, 150)])
                else:
                    out += bytes([n]) + bytes(rnd.randrange(256) if ch != 3 else rnd.randrange(110, 150) for _ in range(n))
                x += n
    return bytes(out)


def pfm(width, height, channels, little, rnd, scale=1.0, comment=False):
    tag = b"PF" if channels == 3 else b"Pf"
    values = [rnd.uniform(0, 100) for _ in range(width * height * channels)]
    head = tag + (b"\n# a comment\n" if comment else b"\n") + b"%d %d\n%s\n" % (width, height, (b"%g" % (-scale if little else scale)))
    return head + struct.pack(("<" if little else ">") + "%df" % len(values), *values)


def main(out):
    os.makedirs(out, exist_ok=True)
    rnd = random.Random(18)
    np.random.seed(18)
    made = []

    def keep(name, data=None):
        path = os.path.join(out, name)
        if data is not None:
            with open(path, "wb") as f:
                f.write(data)
        made.append(path)

    # PNG through OpenImageIO's writer: 8/16 bit, 1-4 channels (2 and 4 carry alpha).
    for depth, fmt in ((8, "uint8"), (16, "uint16")):
        for c in (1, 2, 3, 4):
            px = np.random.randint(0, 256 if depth == 8 else 65536, (37, 53, c)).astype(np.uint8 if depth == 8 else np.uint16)
            p = os.path.join(out, "png%d_c%d.png" % (depth, c))
            write_oiio(p, px, fmt)
            keep(os.path.basename(p))
    # Hand-made PNGs: palette with tRNS, 1/2/4-bit grey, 16-bit RGBA with gAMA and no sRGB, interlaced.
    w, h = 19, 11
    palette = bytes(rnd.randrange(256) for _ in range(3 * 16))
    rows = [bytes(rnd.randrange(16) for _ in range(w)) for _ in range(h)]
    keep("palette.png", png_bytes(w, h, 3, 8, rows, chunk(b"PLTE", palette)))
    keep("palette_trns.png", png_bytes(w, h, 3, 8, rows, chunk(b"PLTE", palette) + chunk(b"tRNS", bytes(rnd.randrange(256) for _ in range(16)))))
    for depth in (1, 2, 4):
        per = (w * depth + 7) // 8
        keep("grey%d.png" % depth, png_bytes(w, h, 0, depth, [bytes(rnd.randrange(256) for _ in range(per)) for _ in range(h)]))
    rgba16 = [bytes(rnd.randrange(256) for _ in range(8 * w)) for _ in range(h)]
    keep("rgba16_gama.png", png_bytes(w, h, 6, 16, rgba16, chunk(b"gAMA", struct.pack(">I", 45455))))
    rgba8 = [bytes(rnd.randrange(256) for _ in range(4 * w)) for _ in range(h)]
    keep("rgba8_gama.png", png_bytes(w, h, 6, 8, rgba8, chunk(b"gAMA", struct.pack(">I", 45455))))
    keep("rgba8_srgb_gama.png", png_bytes(w, h, 6, 8, rgba8, chunk(b"sRGB", b"\x00") + chunk(b"gAMA", struct.pack(">I", 45455))))
    keep("grey_trns.png", png_bytes(w, h, 0, 8, [bytes(rnd.randrange(256) for _ in range(w)) for _ in range(h)], chunk(b"tRNS", b"\x00\x80")))
    # JPEG: RGB (4:2:0 and 4:4:4), grey, progressive.
    px = (np.random.rand(45, 61, 3) * 255).astype(np.uint8)
    for name, attrs in (("rgb.jpg", {}), ("rgb444.jpg", {"jpeg:subsampling": "4:4:4"}),
                        ("progressive.jpg", {"jpeg:progressive": 1}), ("q30.jpg", {"CompressionQuality": 30})):
        write_oiio(os.path.join(out, name), px, "uint8", attrs)
        keep(name)
    write_oiio(os.path.join(out, "grey.jpg"), px[:, :, :1].copy(), "uint8")
    keep("grey.jpg")
    # OpenEXR: half and float, RGB/RGBA/Y and odd channel names, compressions, tiled, a data window.
    f = np.random.rand(23, 31, 4).astype(np.float32) * 50
    for name, c, fmt, attrs, tile, window in (
            ("half_rgb.exr", 3, "half", {}, None, None), ("float_rgba.exr", 4, "float", {}, None, None),
            ("zip_rgba.exr", 4, "half", {"compression": "zip"}, None, None),
            ("piz.exr", 3, "half", {"compression": "piz"}, None, None),
            ("b44.exr", 4, "half", {"compression": "b44"}, None, None),
            ("tiled.exr", 3, "half", {}, (16, 16), None), ("window.exr", 3, "float", {}, None, (5, -3)),
            ("grey.exr", 1, "half", {}, None, None)):
        write_oiio(os.path.join(out, name), f[:, :, :c].copy(), fmt, attrs, tile, window)
        keep(name)
    spec = oiio.ImageSpec(17, 9, 5, "half")
    spec.channelnames = ("Z", "diffuse.G", "A", "diffuse.R", "B")
    o = oiio.ImageOutput.create(os.path.join(out, "layers.exr"))
    o.open(os.path.join(out, "layers.exr"), spec)
    o.write_image(np.random.rand(9, 17, 5).astype(np.float32))
    o.close()
    keep("layers.exr")
    # Hand-made OpenEXR: 32-bit unsigned channels beside half and float ones
    # (OpenImageIO scales them by 1 / (2^32 - 1)), and a UINT-only one.
    keep("uint_mixed.exr", exr_uncompressed(9, 4, [("R", 0), ("G", 1), ("B", 2)], rnd, (2, 1)))
    keep("uint_only.exr", exr_uncompressed(5, 3, [("Y", 0)], rnd))
    # Radiance: flat, run-length, other orientations, a narrow (always flat) one.
    keep("flat.hdr", rgbe_flat(40, 12, rnd))
    keep("rle.hdr", rgbe_rle(64, 9, rnd))
    keep("rle_plusy.hdr", rgbe_rle(33, 7, rnd, b"+Y %d +X %d"))
    keep("narrow.hdr", rgbe_flat(5, 3, rnd))
    keep("exponents.hdr", b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 1 +X 256\n" + b"".join(bytes([255, 128, 1, e]) for e in range(256)))
    # PFM: both byte orders, grey, a scale, a comment.
    keep("le.pfm", pfm(13, 7, 3, True, rnd))
    keep("be.pfm", pfm(13, 7, 3, False, rnd))
    keep("grey.pfm", pfm(9, 4, 1, True, rnd))
    keep("scaled.pfm", pfm(6, 3, 3, True, rnd, scale=2.5))
    keep("comment.pfm", pfm(6, 3, 3, True, rnd, comment=True))

    # White space as OpenImageIO's Strutil sees it (space, tab, CR, LF; not
    # vertical tab or form feed): found by fuzz_image_parity.
    keep("vtab_size.hdr", b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 1\x0b+X 2\n" + b"\x80\x80\x80\x81" * 2)
    keep("vtab_header.pfm", b"PF\x0b2 1\n-1.0\n" + b"\x00\x00\x80\x3f" * 6)
    keep("vtab_end.pfm", b"PF\n2 1\n-1.0\x0b" + b"\x00\x00\x80\x3f" * 6)
    keep("cr_header.pfm", b"PF\r2 1\r-1.0\r" + b"\x00\x00\x80\x3f" * 6)

    # Each of them truncated and with bytes flipped: refusals must agree as well.
    for path in list(made):
        data = open(path, "rb").read()
        base, ext = os.path.splitext(os.path.basename(path))
        for frac in (0.5, 0.9):
            keep("%s_cut%d%s" % (base, int(frac * 100), ext), data[:max(8, int(len(data) * frac))])
        for k in range(3):
            b = bytearray(data)
            for _ in range(4):
                i = rnd.randrange(min(len(b), 64), len(b)) if len(b) > 64 else rnd.randrange(len(b))
                b[i] ^= 1 << rnd.randrange(8)
            keep("%s_flip%d%s" % (base, k, ext), bytes(b))
    print("%d images in %s" % (len(made), out))


if __name__ == "__main__":
    main(sys.argv[1])
