"""Issue 16, item 5 (and a Low finding): decoded-size limits. A 1 MB scene
whose PNG decodes to gigabytes, or a probe whose header declares a huge
image, is refused before anything is decoded (README "The service"); a
negative bufferView.byteOffset is refused."""
import base64
import json
import os
import struct
import zlib

import tessera_e2e as t
from tessera_e2e import assert_error


def png_chunk(kind, data):
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)


def black_png(width, height):
    """A valid 1-bit grayscale PNG: tiny on disk, width*height pixels decoded."""
    row = b"\x00" * (1 + (width + 7) // 8)
    z = zlib.compressobj(9)
    data = b"".join(z.compress(row) for _ in range(height)) + z.flush()
    ihdr = struct.pack(">IIBBBBB", width, height, 1, 0, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + png_chunk(b"IHDR", ihdr) + png_chunk(b"IDAT", data) + png_chunk(b"IEND", b"")


def gltf_with_image(png):
    doc = json.loads(t.read_bytes(t.scene_path("cornell.gltf")))
    doc["images"] = [{"uri": "data:image/png;base64," + base64.b64encode(png).decode()}]
    doc["textures"] = [{"source": 0}]
    doc["materials"][0].setdefault("pbrMetallicRoughness", {})["baseColorTexture"] = {"index": 0}
    return json.dumps(doc).encode()


def stored(server, kind):
    return os.listdir(os.path.join(server.data_dir, kind))


def test_a_texture_bomb_is_refused_before_it_is_decoded(server, client):
    bomb = gltf_with_image(black_png(16384, 16384))  # 268 Mpx: 1 GB as RGBA8, from a small upload
    assert len(bomb) < 8 << 20
    err = assert_error(client.post("/api/v1/scenes", bomb, "model/gltf+json"), 422)
    assert "megapixels" in err["message"] and "--max-texture-megapixels" in err["message"], err
    assert stored(server, "scenes") == [] and client.healthy()


def test_the_texture_limit_is_a_flag(start_server):
    s = start_server(workers=0, extra_args=["--max-texture-megapixels", "3"])
    scene = gltf_with_image(black_png(2048, 2048))  # 4.2 Mpx
    err = assert_error(s.client.post("/api/v1/scenes", scene, "model/gltf+json"), 422)
    assert "4 megapixels" in err["message"] and "limit of 3" in err["message"], err
    small = gltf_with_image(black_png(1024, 1024))
    assert s.client.post("/api/v1/scenes", small, "model/gltf+json").status == 201


def test_a_probe_declaring_too_many_pixels_is_refused_unread(server, client):
    for body in (b"PF\n9000 8000\n-1.0\n" + b"\x00" * 4096,
                 b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 10000 +X 10000\n" + b"\x00" * 4096):
        err = assert_error(client.post("/api/v1/probes", body, "application/octet-stream"), 422)
        assert "megapixels" in err["message"] and "--max-probe-megapixels" in err["message"], err
    assert stored(server, "probes") == []
    assert client.upload_probe(t.read_bytes(t.scene_path("sky.hdr")))["width"] == 256


def test_a_negative_byte_offset_is_refused(server, client):
    doc = json.loads(t.read_bytes(t.scene_path("cornell.gltf")))
    doc["bufferViews"][0]["byteOffset"] = -4
    err = assert_error(client.post("/api/v1/scenes", json.dumps(doc).encode(), "model/gltf+json"), 422)
    assert "negative" in err["message"] and "bufferViews[0].byteOffset" in err["message"], err
    assert stored(server, "scenes") == []
