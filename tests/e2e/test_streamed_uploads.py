"""Issue 16, item 4: uploads are streamed to disk, so what one costs the
server in memory does not grow with its size (it was about 5x the upload),
and a scene's files that its glTF never names are refused rather than
stored. Every upload's temporary files go, whatever its answer."""
import hashlib
import json
import os
import struct
import time

import raw_http
import tessera_e2e as t
from tessera_e2e import assert_error, read_bytes, scene_path

UPLOAD_MB = 400
# The server's peak resident memory may grow by this much over the upload:
# a fixed read buffer and the multipart window (1 MiB each) plus the
# allocator's slack. Held in memory, a 400 MB upload passes it many times.
PEAK_ALLOWANCE_MB = 64


def peak_rss_mb(pid):
    return t.status_mb(pid, "VmHWM")


def post_streamed(server, path, content_type, pieces, length, chunked=False):
    """POSTs `length` bytes made by the generator `pieces` (the test never
    holds the body either); returns (status, json body)."""
    s = raw_http.connect(server, timeout=120.0)
    head = "POST %s HTTP/1.1\r\nHost: 127.0.0.1:%d\r\nContent-Type: %s\r\nConnection: close\r\n" % (
        path, server.port, content_type)
    head += "Transfer-Encoding: chunked\r\n\r\n" if chunked else "Content-Length: %d\r\n\r\n" % length
    s.sendall(head.encode())
    for piece in pieces:
        if chunked:
            s.sendall(b"%x\r\n" % len(piece) + piece + b"\r\n")
        elif not raw_http.send_quietly(s, piece):
            break
    if chunked:
        s.sendall(b"0\r\n\r\n")
    raw, _ = raw_http.read_until_closed(s, timeout=120.0)
    s.close()
    return raw_http.status_of(raw)


def zeros(total, piece=1 << 20):
    block = b"\0" * piece
    for at in range(0, total, piece):
        yield block[: min(piece, total - at)]


def leftovers(server):
    tmp = os.path.join(server.data_dir, "tmp")
    return [os.path.join(d, f) for d, _, files in os.walk(tmp) for f in files]


def flat_hdr(width, height, seed):
    """A Radiance .hdr with flat (not run-length) RGBE scanlines: its size is
    known in advance, so a test can place its bytes around buffer edges."""
    head = b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y %d +X %d\n" % (height, width)
    pixels = bytearray()
    for i in range(width * height):
        v = (i * 2654435761 + seed) & 0xFFFFFF
        pixels += bytes([1 + (v & 0x7F), 1 + ((v >> 8) & 0x7F), 1 + ((v >> 16) & 0x7F), 128])
    return head + bytes(pixels)


def test_a_large_upload_costs_the_server_a_fixed_buffer(start_server):
    server = start_server(workers=0)
    before = peak_rss_mb(server.proc.pid)
    total = UPLOAD_MB << 20
    # A raw body that is no probe: read to the end, stored, then refused.
    status, body = post_streamed(server, "/api/v1/probes", "application/octet-stream", zeros(total), total)
    assert status == 422 and "not a Radiance" in body["error"]["message"], (status, body)
    # The same size as multipart: a .gltf and a file it does not name.
    gltf = read_bytes(scene_path("cornell.gltf"))
    boundary = "tessera-streamed"
    start = (b"--%s\r\nContent-Disposition: form-data; name=\"scene\"; filename=\"scene.gltf\"\r\n\r\n" % boundary.encode()
             + gltf + b"\r\n--%s\r\nContent-Disposition: form-data; name=\"x\"; filename=\"padding.bin\"\r\n\r\n"
             % boundary.encode())
    end = b"\r\n--%s--\r\n" % boundary.encode()

    def parts():
        yield start
        yield from zeros(total)
        yield end

    status, body = post_streamed(server, "/api/v1/scenes", "multipart/form-data; boundary=" + boundary, parts(),
                                 len(start) + total + len(end))
    assert status == 422 and "'padding.bin'" in body["error"]["message"], (status, body)
    grew = peak_rss_mb(server.proc.pid) - before
    assert grew < PEAK_ALLOWANCE_MB, "two %d MB uploads raised the server's peak memory by %.0f MB" % (UPLOAD_MB, grew)
    assert leftovers(server) == [], "refused uploads left files behind"
    assert t.Client(server.url).healthy()


def test_an_upload_cut_off_by_a_crash_is_removed_at_the_next_start(start_server):
    first = start_server(workers=0)
    s = raw_http.connect(first, timeout=30.0)
    s.sendall(b"POST /api/v1/probes HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/octet-stream\r\n"
              b"Content-Length: %d\r\n\r\n" % (64 << 20) + b"\0" * (8 << 20))
    deadline = time.time() + 20
    while not leftovers(first) and time.time() < deadline:
        time.sleep(0.05)
    assert leftovers(first), "the upload's first bytes never reached the disk"
    first.kill()
    s.close()
    second = start_server(workers=0, data_dir=first.data_dir)
    assert leftovers(second) == []


def test_a_chunked_probe_upload_is_stored_with_its_content_id(start_server):
    server = start_server(workers=0)
    probe = flat_hdr(1024, 512, seed=7)  # 2 MiB: past the server's read window
    pieces = [probe[i:i + 65521] for i in range(0, len(probe), 65521)]
    status, body = post_streamed(server, "/api/v1/probes", "image/vnd.radiance", iter(pieces), len(probe), chunked=True)
    assert status == 201, (status, body)
    assert body["id"] == hashlib.sha256(probe).hexdigest() and (body["width"], body["height"]) == (1024, 512)
    r = t.Client(server.url).get("/api/v1/probes/%s/data" % body["id"])
    assert r.status == 200 and r.body == probe
    assert leftovers(server) == []


def test_multipart_parts_are_cut_exactly_at_every_window_edge(start_server):
    # The splitter reads the body 1 MiB at a time and holds back what could
    # begin a boundary. A padding header moves the part's end, and with it
    # the boundary after it, across the first window's edge byte by byte.
    server = start_server(workers=0)
    c = t.Client(server.url)
    probe = flat_hdr(720, 360, seed=3)  # a little under 1 MiB
    boundary = b"tessera-edge"
    ids = set()
    for shift in range(-20, 21, 3):
        head = (b"--" + boundary + b"\r\nContent-Disposition: form-data; name=\"probe\"; filename=\"p.hdr\"\r\nX-Pad: ")
        pad = (1 << 20) + shift - len(probe) - len(head) - len(b"\r\n\r\n")
        body = head + b"x" * pad + b"\r\n\r\n" + probe + b"\r\n--" + boundary + b"--\r\n"
        assert body.index(b"\r\n--" + boundary) == (1 << 20) + shift
        r = c.post("/api/v1/probes", body, "multipart/form-data; boundary=" + boundary.decode())
        assert r.status == 201, (shift, r)
        ids.add(r.json()["id"])
    assert ids == {hashlib.sha256(probe).hexdigest()}
    assert leftovers(server) == []


def test_scene_files_the_gltf_does_not_name_are_refused(client):
    gltf, blob = t.split_gltf(read_bytes(scene_path("cornell.gltf")), "buffer.bin")
    files = [("scene", "scene.gltf", gltf), ("buffer", "buffer.bin", blob)]
    r = client.post("/api/v1/scenes", *t.multipart(files + [("notes", "notes.txt", b"not a scene file")]))
    assert_error(r, 422, "invalid")
    assert "'notes.txt'" in r.json()["error"]["message"]
    # A glb with a file beside it: the glb names no file at all.
    glb = read_bytes(scene_path("cornell.glb"))
    r = client.post("/api/v1/scenes", *t.multipart([("scene", "scene.glb", glb), ("tex", "unused.png", b"\x89PNG")]))
    assert_error(r, 422, "invalid")
    assert "'unused.png'" in r.json()["error"]["message"]
    # Percent-encoded names count as the file they name.
    doc = json.loads(gltf)
    doc["buffers"][0]["uri"] = "my%20buffer.bin"
    info = client.upload_scene_multipart([("scene", "scene.gltf", json.dumps(doc).encode()),
                                          ("buffer", "my buffer.bin", blob)])
    assert sorted(info["files"]) == ["my buffer.bin", "scene.gltf"]
    info = client.upload_scene_multipart(files)
    assert sorted(info["files"]) == ["buffer.bin", "scene.gltf"]


def padded_glb(glb, extra):
    """The .glb with `extra` zero bytes appended to its BIN chunk (and its
    buffer's byteLength): a valid scene of any size."""
    json_len = struct.unpack_from("<I", glb, 12)[0]
    doc = json.loads(glb[20:20 + json_len])
    bin_at = 20 + json_len
    bin_len = struct.unpack_from("<I", glb, bin_at)[0]
    doc["buffers"][0]["byteLength"] = bin_len + extra
    text = json.dumps(doc).encode()
    text += b" " * (-len(text) % 4)
    body_bin = glb[bin_at + 8:bin_at + 8 + bin_len] + b"\0" * extra
    chunks = struct.pack("<II", len(text), 0x4E4F534A) + text + struct.pack("<II", len(body_bin), 0x004E4942) + body_bin
    return b"glTF" + struct.pack("<II", 2, 12 + len(chunks)) + chunks


def test_a_large_download_is_sent_from_disk(start_server):
    server = start_server(workers=0)
    c = t.Client(server.url, timeout=120)
    glb = padded_glb(read_bytes(scene_path("cornell.glb")), 300 << 20)
    info = c.upload_scene(glb)
    del glb
    before = peak_rss_mb(server.proc.pid)
    # Read it as a farm worker does, without holding it here either.
    s = raw_http.connect(server, timeout=120.0)
    s.sendall(b"GET /api/v1/scenes/%s/data HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n" % info["id"].encode())
    digest, head, length = hashlib.sha256(), b"", None
    while True:
        chunk = s.recv(1 << 20)
        if not chunk:
            break
        if length is None:
            head += chunk
            if b"\r\n\r\n" not in head:
                continue
            head, _, chunk = head.partition(b"\r\n\r\n")
            assert head.startswith(b"HTTP/1.1 200"), head
            length = int([l.split(b":")[1] for l in head.split(b"\r\n") if l.lower().startswith(b"content-length")][0])
        digest.update(chunk)
    s.close()
    assert digest.hexdigest() == info["id"], "the download is not the upload"
    grew = peak_rss_mb(server.proc.pid) - before
    assert grew < PEAK_ALLOWANCE_MB, "a 300 MB download raised the server's peak memory by %.0f MB" % grew
    # One range, and HEAD, from the same file.
    r = c.get("/api/v1/scenes/%s/data" % info["id"], headers={"Range": "bytes=0-11"})
    assert r.status == 206 and r.body[:4] == b"glTF" and len(r.body) == 12
    assert r.header("Content-Range") == "bytes 0-11/%d" % length
    r = c.request("HEAD", "/api/v1/scenes/%s/data" % info["id"])
    assert r.status == 200 and r.body == b"" and int(r.header("Content-Length")) == length


def test_a_multipart_body_of_too_many_or_oversized_parts_is_refused(client):
    # Each part becomes a file: their count and their header lines are bounded
    # (256 parts, 16 KiB of headers a part), whatever the body's size.
    body, ctype = t.multipart([("f%d" % i, "f%d.bin" % i, b"") for i in range(257)])
    r = client.post("/api/v1/scenes", body, ctype)
    assert_error(r, 400, "bad_request")
    assert "more than 256 parts" in r.json()["error"]["message"]
    boundary = "tessera-long-header"
    body = ("--%s\r\nContent-Disposition: form-data; name=\"s\"; filename=\"scene.glb\"\r\nX-Pad: %s\r\n\r\nglTF\r\n"
            "--%s--\r\n" % (boundary, "x" * (17 << 10), boundary)).encode()
    r = client.post("/api/v1/scenes", body, "multipart/form-data; boundary=" + boundary)
    assert_error(r, 400, "bad_request")
    assert "16384 bytes" in r.json()["error"]["message"]


def test_gltf_json_past_what_the_server_parses_is_refused(client):
    # The server reads a .gltf's JSON itself (image headers, referenced
    # files): past 64 MiB that is refused unread, not parsed into memory.
    doc = json.loads(read_bytes(scene_path("cornell.gltf")))
    text = json.dumps(doc).encode()
    padded = text[:-1] + b" " * ((65 << 20) - len(text)) + b"}"
    r = client.post("/api/v1/scenes", padded, "model/gltf+json")
    assert_error(r, 422, "invalid")
    assert "more than the 64 MiB" in r.json()["error"]["message"]
