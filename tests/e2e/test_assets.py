"""CONTRACT "REST API": scene and probe uploads (.glb, self-contained .gltf,
multipart .gltf + .bin, .hdr, .pfm), content-derived ids, GET .../data."""
import json
import os
import struct

import pytest

import tessera_e2e as t
from tessera_e2e import assert_error, read_bytes, scene_path


def stored_ids(server, kind):
    return sorted(os.listdir(os.path.join(server.data_dir, kind)))


def test_glb_upload_info_same_id_and_data(server, client):
    glb = read_bytes(scene_path("cornell.glb"))
    r = client.post("/api/v1/scenes", glb, "model/gltf-binary")
    assert r.status == 201, r
    info = r.json()
    assert len(info["id"]) == 64 and all(c in "0123456789abcdef" for c in info["id"]), info
    assert r.header("Location") == "/api/v1/scenes/" + info["id"]
    # The Cornell box of tests/scenes/make_scenes.py: 5 walls + light + 2 boxes.
    assert info["triangles"] == 5 * 2 + 2 + 2 * 12, info
    assert info["emitters"] == 2, info  # the light quad's two triangles
    assert info["cameras"] == 1, info
    assert info["warnings"] == [], info

    again = client.upload_scene(glb)
    assert again == info, "the same upload must give the same id and info"
    assert stored_ids(server, "scenes") == [info["id"]], "a second identical upload must not store a copy"

    assert client.get_json("/api/v1/scenes/" + info["id"]) == info
    data = client.get("/api/v1/scenes/%s/data" % info["id"])
    assert data.status == 200
    assert data.body == glb, "GET /scenes/{id}/data must return the uploaded bytes"
    assert data.header("Content-Type").startswith("model/gltf-binary")

    other = client.upload_scene(read_bytes(scene_path("cornell_glossy.glb")))
    assert other["id"] != info["id"], "different content must give a different id"
    assert other["triangles"] != info["triangles"]
    assert stored_ids(server, "scenes") == sorted([info["id"], other["id"]])


def test_self_contained_gltf_upload(client):
    gltf = read_bytes(scene_path("cornell.gltf"))
    info = client.upload_scene(gltf, content_type="model/gltf+json")
    glb_info = client.upload_scene(read_bytes(scene_path("cornell.glb")))
    assert info["id"] != glb_info["id"]
    for k in ("triangles", "emitters", "cameras"):
        assert info[k] == glb_info[k], (k, info, glb_info)
    assert client.upload_scene(gltf, content_type="application/json")["id"] == info["id"]
    data = client.get("/api/v1/scenes/%s/data" % info["id"])
    assert data.status == 200 and data.body == gltf
    assert data.header("Content-Type").startswith("model/gltf+json")


def test_multipart_gltf_with_separate_bin_renders_like_offline(server, client):
    gltf, blob = t.split_gltf(read_bytes(scene_path("cornell.gltf")), "cornell.bin")
    files = [("scene", "cornell.gltf", gltf), ("buffer", "cornell.bin", blob)]
    info = client.upload_scene_multipart(files)
    assert info["triangles"] == 36 and info["emitters"] == 2 and info["cameras"] == 1, info
    # Same files in another order, under one field name (<input multiple>): the same id.
    same = [("files", name, data) for _, name, data in reversed(files)]
    assert client.upload_scene_multipart(same)["id"] == info["id"]
    assert stored_ids(server, "scenes") == [info["id"]]
    # Both files are stored under the content address (workers read them there).
    folder = os.path.join(server.data_dir, "scenes", info["id"])
    assert read_bytes(os.path.join(folder, "cornell.bin")) == blob
    assert client.get("/api/v1/scenes/%s/data" % info["id"]).body == gltf

    # A different .bin is a different scene.
    other = client.upload_scene_multipart([("scene", "cornell.gltf", gltf), ("buffer", "cornell.bin", blob[:-4] + b"\0\0\0\0")])
    assert other["id"] != info["id"]

    spec = dict(scene=info["id"], **t.SMALL)
    job = client.submit(spec)
    assert client.wait_job(job["id"])["state"] == "done"
    t.assert_same_bits(client.rgb(job["id"]), t.reference_for(spec, "cornell.gltf"),
                       "multipart scene job vs offline render of cornell.gltf")


def test_multipart_without_its_bin_is_rejected(server, client):
    gltf, _ = t.split_gltf(read_bytes(scene_path("cornell.gltf")), "cornell.bin")
    body, ctype = t.multipart([("scene", "cornell.gltf", gltf)])
    err = assert_error(client.post("/api/v1/scenes", body, ctype), 422)
    assert "cornell" in err["message"], err
    body, ctype = t.multipart([("buffer", "cornell.bin", b"\0" * 64)])
    assert_error(client.post("/api/v1/scenes", body, ctype), 400)  # no .gltf at all
    two = [("a", "a.gltf", gltf), ("b", "b.gltf", gltf)]
    assert_error(client.post("/api/v1/scenes", *t.multipart(two)), 400)  # two main files
    assert_error(client.post("/api/v1/scenes", b"", "model/gltf-binary"), 400)  # empty body
    assert stored_ids(server, "scenes") == []
    assert os.listdir(os.path.join(server.data_dir, "tmp")) == [], "failed uploads must leave no temp files"


def test_probe_uploads_hdr_and_pfm(server, client):
    ids = {}
    for name in ("sky.hdr", "sky.pfm"):
        data = read_bytes(scene_path(name))
        r = client.post("/api/v1/probes", data, "application/octet-stream")
        assert r.status == 201, r
        info = r.json()
        assert r.header("Location") == "/api/v1/probes/" + info["id"]
        assert (info["width"], info["height"], info["mapping"]) == (256, 128, "latlong"), info
        assert client.upload_probe(data) == info, "the same probe twice must give the same id"
        assert client.get_json("/api/v1/probes/" + info["id"]) == info
        got = client.get("/api/v1/probes/%s/data" % info["id"])
        assert got.status == 200 and got.body == data
        ids[name] = info["id"]
    assert ids["sky.hdr"] != ids["sky.pfm"]
    assert stored_ids(server, "probes") == sorted(ids.values())

    # A square probe defaults to the angular mapping (CONTRACT "Environment").
    square = b"PF\n2 2\n-1.0\n" + struct.pack("<12f", *([0.5] * 12))
    assert client.upload_probe(square)["mapping"] == "angular"


def test_bad_probes(server, client):
    assert_error(client.post("/api/v1/probes", b"", "application/octet-stream"), 400)
    assert_error(client.post("/api/v1/probes", b"GIF89a not a probe", "application/octet-stream"), 422)
    assert_error(client.post("/api/v1/probes", read_bytes(scene_path("sky.hdr"))[:200], "application/octet-stream"), 422)
    assert stored_ids(server, "probes") == []


def test_unknown_asset_ids_404(client):
    missing = "0" * 64
    for path in ("/api/v1/scenes/" + missing, "/api/v1/scenes/%s/data" % missing, "/api/v1/probes/" + missing,
                 "/api/v1/probes/%s/data" % missing, "/api/v1/scenes/not-an-id", "/api/v1/probes/..%2f..%2fetc"):
        assert_error(client.get(path), 404, "not_found")


def test_upload_over_the_size_limit_is_413(start_server):
    s = start_server(workers=0, extra_args=["--max-upload-mb", "1"])
    big = b"glTF" + b"\0" * (2 << 20)
    err = assert_error(s.client.post("/api/v1/scenes", big, "model/gltf-binary"), 413)
    assert "max-upload-mb" in err["message"], err
    assert s.client.healthy()
    # Under the limit still works.
    assert s.client.upload_scene(read_bytes(scene_path("cornell.glb")))["triangles"] == 36
    assert json.loads(s.client.get("/api/v1/jobs").body) == {"jobs": []}


@pytest.mark.parametrize("validator,logged", [
    # It runs and says its installation is broken (exit 3, as tessera-worker does without its image module).
    ("#!/bin/sh\necho 'tessera-validate: broken installation: cannot load libpng16.so.16' >&2\nexit 3\n",
     "cannot load libpng16.so.16"),
    # It cannot start at all (the dynamic loader lacks a library, or no interpreter): exit 127.
    ("#!/nonexistent/interpreter\n", "did not start (exit 127)"),
], ids=["says_broken", "cannot_start"])
def test_upload_on_a_broken_validator_is_a_server_error(start_server, monkeypatch, tmp_path, validator, logged):
    """tessera-server beside a tessera-validate that is broken: an upload is
    the server's fault (500, told so, details in its log), not a rejected file
    (422), and nothing is stored."""
    import shutil
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    for name in ("tessera-server", "tessera-worker"):
        shutil.copy2(os.path.join(t.BIN_DIR, name), bin_dir / name)
    (bin_dir / "tessera-validate").write_text(validator)
    (bin_dir / "tessera-validate").chmod(0o755)
    monkeypatch.setattr(t, "SERVER_BIN", str(bin_dir / "tessera-server"))
    s = start_server(workers=0)
    for path, body, ctype in (("/api/v1/probes", read_bytes(scene_path("sky.hdr")), "application/octet-stream"),
                              ("/api/v1/scenes", read_bytes(scene_path("cornell.glb")), "model/gltf-binary")):
        err = assert_error(s.client.post(path, body, ctype), 500, "internal")
        assert "installation is incomplete" in err["message"], err
        assert str(tmp_path) not in err["message"], "the client is not shown the server's paths: %s" % err
    assert logged in s.log()
    assert stored_ids(s, "probes") == [] and stored_ids(s, "scenes") == []
