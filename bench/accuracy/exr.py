"""A small OpenEXR reader (numpy and the standard library only) for the files
tessera-worker writes: single-part scanline images, FLOAT or HALF channels,
NONE, ZIPS or ZIP compression, and their string attributes
(tessera:nonfinite_samples, ...). It lets the harness run in any Python with
numpy, without OpenImageIO's or Mitsuba's bindings."""
import struct
import zlib

import numpy as np

_MAGIC = 20000630
_LINES_PER_BLOCK = {0: 1, 2: 1, 3: 16}  # NONE, ZIPS, ZIP
_DTYPES = {1: np.dtype("<f2"), 2: np.dtype("<f4"), 0: np.dtype("<u4")}


class ExrError(ValueError):
    pass


def _cstring(data, pos):
    end = data.index(b"\0", pos)
    return data[pos:end].decode("latin-1"), end + 1


def _parse_header(data):
    magic, version = struct.unpack_from("<iI", data, 0)
    if magic != _MAGIC:
        raise ExrError("not an OpenEXR file")
    if version & (0x200 | 0x800 | 0x1000):
        raise ExrError("tiled, deep or multi-part EXR is not supported")
    pos, attrs = 8, {}
    while data[pos] != 0:
        name, pos = _cstring(data, pos)
        kind, pos = _cstring(data, pos)
        (size,) = struct.unpack_from("<i", data, pos)
        pos += 4
        attrs[name] = (kind, data[pos:pos + size])
        pos += size
    return attrs, pos + 1


def _channels(raw):
    out, pos = [], 0
    while raw[pos] != 0:
        name, pos = _cstring(raw, pos)
        ptype, _linear, xs, ys = struct.unpack_from("<iB3xii", raw, pos)
        pos += 16
        if xs != 1 or ys != 1:
            raise ExrError("subsampled channels are not supported")
        out.append((name, ptype))
    return out


def _unpredict(buf):
    """Undo the ZIP predictor (t[i] = t[i-1] + d[i] - 128 mod 256) and the byte interleaving."""
    d = np.frombuffer(buf, dtype=np.uint8).astype(np.int64)
    if len(d):
        d = d - 128
        d[0] += 128
    t = (np.cumsum(d) & 0xFF).astype(np.uint8)
    half = (len(t) + 1) // 2
    out = np.empty(len(t), dtype=np.uint8)
    out[0::2] = t[:half]
    out[1::2] = t[half:]
    return out.tobytes()


def read_exr(path):
    """Returns (channels, attributes): channels maps a name to a float32
    array of shape (height, width); attributes maps string attributes to str."""
    with open(path, "rb") as f:
        data = f.read()
    attrs, pos = _parse_header(data)
    chans = _channels(attrs["channels"][1])
    compression = attrs["compression"][1][0]
    if compression not in _LINES_PER_BLOCK:
        raise ExrError("%s: compression %d is not supported (NONE, ZIPS, ZIP are)" % (path, compression))
    x0, y0, x1, y1 = struct.unpack("<4i", attrs["dataWindow"][1])
    width, height = x1 - x0 + 1, y1 - y0 + 1
    lines = _LINES_PER_BLOCK[compression]
    blocks = (height + lines - 1) // lines
    offsets = struct.unpack_from("<%dQ" % blocks, data, pos)
    planes = {name: np.zeros((height, width), dtype=np.float32) for name, _ in chans}
    row_bytes = [width * _DTYPES[t].itemsize for _, t in chans]
    for off in offsets:
        y, size = struct.unpack_from("<ii", data, off)
        raw = data[off + 8:off + 8 + size]
        n = min(lines, y1 + 1 - y)
        expected = n * sum(row_bytes)
        if compression != 0 and size < expected:
            raw = _unpredict(zlib.decompress(raw))
        if len(raw) != expected:
            raise ExrError("%s: block at line %d has %d bytes, expected %d" % (path, y, len(raw), expected))
        p = 0
        for line in range(n):
            for (name, t), nb in zip(chans, row_bytes):
                planes[name][y - y0 + line] = np.frombuffer(raw, dtype=_DTYPES[t], count=width, offset=p)
                p += nb
    strings = {k: v.decode("utf-8", "replace") for k, (kind, v) in attrs.items() if kind == "string"}
    return planes, strings


def read_tessera(path):
    """rgb (H, W, 3), variance of the mean (H, W, 3) or None, attributes."""
    planes, attrs = read_exr(path)
    rgb = np.stack([planes["R"], planes["G"], planes["B"]], axis=-1)
    var = None
    if "variance.R" in planes:
        var = np.stack([planes["variance.R"], planes["variance.G"], planes["variance.B"]], axis=-1)
    return rgb, var, attrs
