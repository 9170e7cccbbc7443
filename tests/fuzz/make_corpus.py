#!/usr/bin/python3
"""Writes the fuzz targets' seed corpora (tests/fuzz/corpus/<target>/): small
inputs of every kind each parser takes, from the repo's own scene and probe
writers, and hostile ones (truncated, sizes declared far past the bytes).
The output is committed; run it again after changing it:
    /usr/bin/python3 tests/fuzz/make_corpus.py tests/fuzz/corpus  (Debian python3-openimageio writes the .exr seeds)
"""
import base64
import json
import os
import struct
import sys
import tempfile
import zlib

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scenes"))
import gltf_writer  # noqa: E402
import probe_writer  # noqa: E402

SCENE_ID = "a" * 64  # the ids fuzz_job_spec's asset store holds
PROBE_ID = "b" * 64


def put(root, target, name, data):
    folder = os.path.join(root, target)
    os.makedirs(folder, exist_ok=True)
    with open(os.path.join(folder, name), "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())


def tiny_png(width=2, height=2):
    rows = b"".join(b"\0" + bytes([200, 40 * y, 90, 255] * width) for y in range(height))
    def chunk(kind, body):
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 6, 0, 0, 0)) +
            chunk(b"IDAT", zlib.compress(rows)) + chunk(b"IEND", b""))


def small_scene(textured=False):
    w = gltf_writer.GltfWriter()
    floor = w.material("floor", base=(0.7, 0.7, 0.7))
    lamp = w.material("lamp", emissive=(1, 1, 1), strength=5.0)
    positions, indices, normals = gltf_writer.quad((-1, 0, 1), (2, 0, 0), (0, 0, -2))
    uvs = [(0, 0), (1, 0), (1, 1), (0, 1)] if textured else None
    w.mesh("floor", positions, indices, floor, normals=normals, uvs=uvs)
    positions, indices, _ = gltf_writer.quad((-0.2, 1.9, -0.2), (0.4, 0, 0), (0, 0, 0.4))
    w.mesh("lamp", positions, indices, lamp)
    w.camera((0, 1, 3), (0, 0.5, 0))
    w.light("point", position=(0, 1.5, 0), intensity=100.0)
    if textured:
        w.doc["images"] = [{"uri": "data:image/png;base64," + base64.b64encode(tiny_png()).decode()}]
        w.doc["textures"] = [{"source": 0}]
        w.doc["materials"][floor]["pbrMetallicRoughness"]["baseColorTexture"] = {"index": 0}
    return w


def glb_bytes(w):
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "s.glb")
        w.write_glb(path)
        return open(path, "rb").read()


def gltf_seeds(root):
    t = "fuzz_gltf_loader"
    glb = glb_bytes(small_scene())
    put(root, t, "scene.glb", glb)
    put(root, t, "scene.gltf", small_scene().to_json())
    put(root, t, "textured.gltf", small_scene(textured=True).to_json())
    put(root, t, "truncated.glb", glb[:len(glb) // 2])
    # A JSON chunk that claims 4 GB; a total length past the file.
    put(root, t, "huge_chunk.glb", glb[:12] + struct.pack("<I", 0xFFFFFFF0) + glb[16:])
    put(root, t, "huge_total.glb", glb[:8] + struct.pack("<I", 0x7FFFFFFF) + glb[12:])
    doc = json.loads(small_scene().to_json())
    doc["accessors"][0]["count"] = 1 << 31
    put(root, t, "huge_accessor.gltf", json.dumps(doc))
    doc = json.loads(small_scene().to_json())
    doc["bufferViews"][0]["byteLength"] = 1 << 40
    doc["bufferViews"][1]["byteOffset"] = -4
    put(root, t, "bad_view.gltf", json.dumps(doc))
    doc = json.loads(small_scene().to_json())
    doc["nodes"][0]["children"] = [0]  # a cycle
    doc["buffers"][0]["uri"] = "../../etc/passwd"
    put(root, t, "cycle_and_escape.gltf", json.dumps(doc))


def hdr_bytes(width, height):
    pixels = [[(0.1 * x, 0.2, 0.05 * y + 0.01) for x in range(width)] for y in range(height)]
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "p.hdr")
        probe_writer.write_hdr(path, width, height, pixels)
        return open(path, "rb").read()


def exr_bytes(width, height, compression, tiled=False):
    try:
        import numpy
        import OpenImageIO as oiio
    except ImportError:
        return None
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "p.exr")
        spec = oiio.ImageSpec(width, height, 3, "half")
        spec.attribute("compression", compression)
        if tiled:
            spec.tile_width = spec.tile_height = 16
        out = oiio.ImageOutput.create(path)
        out.open(path, spec)
        out.write_image(numpy.array([[[0.5 * x / width, 0.25, y / height] for x in range(width)] for y in range(height)],
                                    dtype=numpy.float32))
        out.close()
        return open(path, "rb").read()


def probe_seeds(root):
    t = "fuzz_probe_reader"
    hdr = hdr_bytes(8, 4)
    put(root, t, "latlong.hdr", hdr)
    put(root, t, "angular.hdr", hdr_bytes(4, 4))
    put(root, t, "truncated.hdr", hdr[:len(hdr) - 40])
    put(root, t, "huge.hdr", b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 100000 +X 200000\n" + hdr[-64:])
    put(root, t, "rle.hdr", b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 2 +X 16\n" +
        (b"\x02\x02\x00\x10" + b"\x90\x40" + b"\x90\x20" + b"\x90\x10" + b"\x90\x81") * 2)
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "p.pfm")
        probe_writer.write_pfm(path, 4, 2, [[(1.0, 0.5, 0.25)] * 4] * 2)
        put(root, t, "latlong.pfm", open(path, "rb").read())
    for name, compression, tiled in [("zip", "zip", False), ("piz", "piz", False), ("rle_tiled", "rle", True)]:
        exr = exr_bytes(32, 16, compression, tiled)
        if exr is None:
            continue
        put(root, t, name + ".exr", exr)
        if name == "zip":
            put(root, t, "truncated.exr", exr[:len(exr) * 2 // 3])
            # dataWindow's box2i widened to 1e9 wide: the header declares far more than the bytes hold.
            at = exr.find(b"dataWindow\0box2i\0")
            if at > 0:
                off = at + len(b"dataWindow\0box2i\0") + 4
                huge = exr[:off + 8] + struct.pack("<i", 1000000000) + exr[off + 12:]
                put(root, t, "huge_window.exr", huge)


def job_seeds(root):
    t = "fuzz_job_spec"
    put(root, t, "minimal.json", json.dumps({"scene": SCENE_ID, "width": 64, "height": 32, "spp": 4}))
    put(root, t, "full.json", json.dumps({
        "scene": SCENE_ID, "probe": PROBE_ID, "width": 320, "height": 240, "spp": 16, "strategy": "mis",
        "mis_heuristic": "power", "sampler": "independent", "seed": 7, "tile": 16, "probe_mapping": "latlong",
        "probe_rotation_deg": 90.5, "probe_intensity": 2.0, "priority": -3, "max_depth": 8, "rr_depth": 2,
        "camera": {"position": [0, 1, 3], "look_at": [0, 0, 0], "up": [0, 1, 0], "yfov_deg": 40},
        "light_units": "watts", "light_sampler": "tree", "mis_compensation": False,
        "triangle_sampling": "solid_angle", "mis_allocation": "adaptive"}))
    put(root, t, "huge_numbers.json", '{"scene": "%s", "width": 1e308, "height": -9223372036854775809, '
        '"spp": 18446744073709551616, "seed": 4.5, "probe_intensity": 1e39}' % SCENE_ID)
    put(root, t, "wrong_types.json", json.dumps({"scene": [SCENE_ID], "width": "64", "height": None, "spp": True,
                                                 "camera": {"position": [0, 1], "look_at": "x"}}))
    put(root, t, "angular_on_latlong.json", json.dumps({"scene": SCENE_ID, "probe": PROBE_ID, "width": 8,
                                                        "height": 8, "spp": 1, "probe_mapping": "angular"}))
    put(root, t, "nested.json", "[" * 200 + "]" * 200)
    put(root, t, "truncated.json", '{"scene": "%s", "width": 6' % SCENE_ID)


def varint(n):
    out = bytearray()
    while True:
        b = n & 0x7F
        n >>= 7
        out.append(b | (0x80 if n else 0))
        if not n:
            return bytes(out)


def field(number, value):
    if isinstance(value, int):
        return varint(number << 3) + varint(value)
    value = value.encode() if isinstance(value, str) else value
    return varint(number << 3 | 2) + varint(len(value)) + value


def frame(message):
    return struct.pack("<I", len(message)) + message


def framing_seeds(root):
    t = "fuzz_pipe_framing"
    task = (field(1, "job1/0/0") + field(2, "job1") + field(3, field(2, "a" * 64) + field(3, "scene.glb")) +
            field(6, 64) + field(7, 32) + field(8, 7) + field(9, "mis") + field(16, 32) + field(17, 32) +
            field(19, 4) + field(23, field(1, struct.pack("<3f", 0, 1, 3)) + field(4, struct.pack("<f", 45)[0:0])))
    to_worker = frame(field(1, task)) + frame(field(2, field(1, "job1")))
    put(root, t, "to_worker.bin", b"\x01" + to_worker)
    result = (field(1, "job1/0/0") + field(2, "job1") + field(3, "w1") + field(6, struct.pack("<6d", *[0.5] * 6)) +
              field(9, 2))
    to_server = frame(field(1, field(1, "w1") + field(2, 4) + field(3, 99))) + frame(field(2, result)) + \
        frame(field(4, field(1, "w1") + field(2, 4)))
    put(root, t, "to_server.bin", b"\x00" + to_server)
    put(root, t, "truncated.bin", b"\x00" + to_server[:len(to_server) - 5])
    put(root, t, "huge_length.bin", b"\x01" + struct.pack("<I", 0xFFFFFFFF) + task)
    put(root, t, "limit_length.bin", b"\x01" + struct.pack("<I", 256 << 20) + task)
    put(root, t, "empty_frames.bin", b"\x00" + b"\0\0\0\0" * 3)


def redis_seeds(root):
    t = "fuzz_redis_wire"
    put(root, t, "status.resp", "+OK\r\n:42\r\n-ERR no such key\r\n$-1\r\n*-1\r\n")
    entry = "*2\r\n$15\r\n1700000000000-0\r\n*4\r\n$4\r\ntask\r\n$5\r\nbytes\r\n$5\r\nentry\r\n$3\r\n1-0\r\n"
    put(root, t, "xreadgroup.resp", "*1\r\n*2\r\n$13\r\ntessera:tasks\r\n*1\r\n" + entry)
    put(root, t, "xautoclaim.resp", "*3\r\n$3\r\n0-0\r\n*1\r\n" + entry + "*0\r\n")
    put(root, t, "binary.resp", b"$6\r\n\x00\x01\r\n\xff\xfe\r\n")
    put(root, t, "huge_bulk.resp", "$2147483647\r\nabc\r\n")
    put(root, t, "huge_array.resp", "*99999999\r\n:1\r\n")
    put(root, t, "deep.resp", "*1\r\n" * 12 + ":1\r\n")
    put(root, t, "url.txt", "redis://[::1]:6390/3")
    put(root, t, "url_host.txt", "redis://redis-host")


def http(method, target, headers=(), body=b""):
    head = "%s %s HTTP/1.1\r\n" % (method, target) + "".join("%s: %s\r\n" % h for h in headers) + "\r\n"
    return head.encode() + body


def http_seeds(root):
    t = "fuzz_http_request"
    token = ("Authorization", "Bearer fuzz-token")
    put(root, t, "healthz.http", http("GET", "/healthz", [("Host", "127.0.0.1:8080")]))
    body = json.dumps({"scene": SCENE_ID, "width": 8, "height": 8, "spp": 1}).encode()
    put(root, t, "submit.http", http("POST", "/api/v1/jobs", [("Host", "localhost:8080"), token,
                                                             ("Origin", "http://localhost:8080"),
                                                             ("Content-Type", "application/json; charset=utf-8"),
                                                             ("Content-Length", str(len(body)))], body))
    put(root, t, "chunked.http", http("POST", "/api/v1/scenes?name=a%20b&x=%zz+y", [("Host", "[::1]:8080"), token,
                                                                                 ("Transfer-Encoding", "chunked")],
                                      b"5\r\nhello\r\n0\r\n\r\n"))
    put(root, t, "range.http", http("GET", "/api/v1/jobs/0123abcd/image.png",
                                    [("Host", "render.example.org"), ("Cookie", "tessera_session=abc"),
                                     ("Range", "bytes=10-20")]) +
        http("GET", "/api/v1/jobs/0123abcd/image.png", [token, ("Range", "bytes=-5000")]) +
        http("HEAD", "/api/v1/jobs/0123abcd/image.png", [token, ("Range", "bytes=0-,5-1,99999999999999999999-")]))
    put(root, t, "rebinding.http", http("POST", "/api/v1/jobs", [("Host", "evil.example:8080"),
                                                                ("Origin", "http://evil.example"),
                                                                ("Content-Length", "2")], b"{}"))
    put(root, t, "te_and_cl.http", http("POST", "/api/v1/jobs", [("Transfer-Encoding", "gzip, chunked"),
                                                                ("Content-Length", "5")], b"hello"))
    put(root, t, "huge_length.http", http("POST", "/api/v1/scenes", [token, ("Content-Length", "18446744073709551615")]))
    put(root, t, "many_headers.http", http("GET", "/healthz", [("X-%d" % i, "v") for i in range(120)]))
    put(root, t, "absolute_target.http", http("GET", "http://localhost/healthz", [("Host", "localhost")]))


def main():
    root = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(os.path.abspath(__file__)), "corpus")
    gltf_seeds(root)
    probe_seeds(root)
    job_seeds(root)
    framing_seeds(root)
    redis_seeds(root)
    http_seeds(root)


if __name__ == "__main__":
    main()
