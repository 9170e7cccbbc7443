"""CONTRACT "Guarantees": bad input of any kind gets a clear 4xx and changes
nothing else: the server stays healthy, stores nothing, and a job rendering
at the same time finishes with the right bits."""
import json
import os
import random
import struct

import pytest

import tessera_e2e as t
from tessera_e2e import assert_error, read_bytes, scene_path


def glb():
    return read_bytes(scene_path("cornell.glb"))


def random_bytes(n, seed):
    return bytes(random.Random(seed).getrandbits(8) for _ in range(n))


def pfm(width, height, values):
    assert len(values) == width * height * 3
    return b"PF\n%d %d\n-1.0\n" % (width, height) + struct.pack("<%df" % len(values), *values)


def scene_upload(body, ctype="model/gltf-binary"):
    return lambda c, ids: c.post("/api/v1/scenes", body() if callable(body) else body, ctype)


def gltf_pointing_to(uri):
    return scene_upload(lambda: t.gltf_with_buffer_uri(uri), "model/gltf+json")


def multipart_named(bin_name):
    def send(c, ids):
        gltf, blob = t.split_gltf(read_bytes(scene_path("cornell.gltf")), bin_name)
        return c.post("/api/v1/scenes", *t.multipart([("scene", "scene.gltf", gltf), ("buffer", bin_name, blob)]))
    return send


def probe_upload(body):
    return lambda c, ids: c.post("/api/v1/probes", body, "application/octet-stream")


def job(patch):
    def send(c, ids):
        spec = dict(scene=ids["scene"], width=32, height=24, spp=8)
        spec.update(patch)
        if spec.get("probe") == "from setup":
            spec["probe"] = ids["probe"]
        return c.post_json("/api/v1/jobs", spec)
    return send


def job_with_probe(patch):
    """A job on the probe the test uploads first (for names starting probe_setting)."""
    return job(dict(patch, probe="from setup"))


def raw_job(body):
    return lambda c, ids: c.post("/api/v1/jobs", body() if callable(body) else body, "application/json", timeout=120)


# (name, send(client, ids) -> Response, expected status[, a word the message must hold])
CASES = [
    ("glb_truncated_half", scene_upload(lambda: glb()[:len(glb()) // 2]), 422),
    ("glb_truncated_header", scene_upload(lambda: glb()[:12]), 422),
    ("glb_missing_last_byte", scene_upload(lambda: glb()[:-1]), 422),
    ("glb_random_bytes", scene_upload(lambda: random_bytes(4096, 1)), 422),
    ("glb_magic_then_random", scene_upload(lambda: b"glTF" + random_bytes(4092, 2)), 422),
    ("glb_huge_chunk_length", scene_upload(lambda: glb()[:12] + struct.pack("<I", 0xFFFFFFF0) + glb()[16:]), 422),
    ("gltf_buffer_dotdot", gltf_pointing_to("../../etc/passwd"), 422, "outside"),
    ("gltf_buffer_absolute", gltf_pointing_to("/etc/passwd"), 422, "absolute"),
    ("gltf_buffer_file_uri", gltf_pointing_to("file:///etc/passwd"), 422, "file:"),
    ("gltf_buffer_encoded_dotdot", gltf_pointing_to("..%2F..%2Fetc%2Fpasswd"), 422),
    ("gltf_not_json", scene_upload(b'{"asset": {"version": "2.0"', "model/gltf+json"), 422),
    ("multipart_name_dotdot", multipart_named("../x.bin"), 400, "../x.bin"),
    ("multipart_name_subdir", multipart_named("a/b.bin"), 400, "a/b.bin"),
    ("multipart_name_backslash", multipart_named("..\\x.bin"), 400),
    ("probe_nan_texel", probe_upload(pfm(2, 1, [1.0, 1.0, float("nan"), 1.0, 1.0, 1.0])), 422, "nan"),
    ("probe_inf_texel", probe_upload(pfm(2, 1, [1.0, float("inf"), 1.0, 1.0, 1.0, 1.0])), 422, "inf"),
    ("probe_negative_texel", probe_upload(pfm(2, 1, [1.0, 1.0, 1.0, -0.5, 1.0, 1.0])), 422, "negative"),
    ("probe_truncated_pfm", probe_upload(pfm(2, 1, [1.0] * 6)[:-5]), 422),
    ("probe_random_bytes", probe_upload(random_bytes(2048, 3)), 422),
    # A PFM header of 4x2 pixels (what the server sizes it by) over a 256x128
    # Radiance body, which OpenImageIO would fall back to reading (fuzz_probe_reader).
    ("probe_pfm_header_over_an_hdr_body",
     lambda c, ids: c.post("/api/v1/probes", b"PF\n4 2\n-1.0x\n" + read_bytes(scene_path("sky.hdr")),
                           "application/octet-stream"), 422, "not a valid"),
    ("json_100_mb", raw_job(lambda: b'{"scene": "' + b"x" * (100 << 20) + b'"}'), 413),
    ("json_nested_deeply", raw_job(b"[" * 100000 + b"]" * 100000), 400),
    ("width_1e9", job({"width": 1e9}), 422, "width"),
    ("spp_minus_one", job({"spp": -1}), 422, "spp"),
    ("unknown_strategy", job({"strategy": "path-guiding"}), 422, "path-guiding"),
    ("unknown_triangle_sampling", job({"triangle_sampling": "solid-angle"}), 422, "triangle_sampling"),
    ("unknown_scene_id", job({"scene": "1" * 64}), 404, "scene"),
    ("unknown_probe_id", job({"probe": "2" * 64}), 404, "probe"),
    ("unknown_job_delete", lambda c, ids: c.delete("/api/v1/jobs/jnotajobnotajob0"), 404),
    ("json_number_past_double", raw_job(b'{"scene": "x", "width": 1e400}'), 400, "json"),
    # Distinct as doubles, one point as floats (what workers use): a NaN view direction.
    ("camera_points_coincide_in_float",
     job({"camera": {"position": [1, 1, 1], "look_at": [1, 1, 1.000000000001]}}), 422, "look_at"),
    ("probe_setting_intensity_past_float", job_with_probe({"probe_intensity": 1e300}), 422, "single precision"),
    ("probe_setting_rotation_past_float", job_with_probe({"probe_rotation_deg": -1e300}), 422, "single precision"),
    ("probe_setting_angular_mapping_of_a_2to1_probe", job_with_probe({"probe_mapping": "angular"}), 422, "square"),
    # Finite floats that no worker could render with this probe (sky.hdr:
    # brightest texel 4000, luminance integral 17.8): known at submit from
    # the upload's statistics, not from a failed job.
    ("probe_setting_intensity_too_bright", job_with_probe({"probe_intensity": 1e31}), 422, "too bright"),
    ("probe_setting_intensity_overflows_a_texel", job_with_probe({"probe_intensity": 1e38}), 422, "overflows"),
    ("probe_too_bright_for_float", probe_upload(pfm(2, 1, [3.4e38] * 6)), 422, "too bright"),
]


def snapshot(server):
    d = server.data_dir
    return {k: sorted(os.listdir(os.path.join(d, k))) for k in ("scenes", "probes", "jobs", "tmp")}


@pytest.mark.parametrize("name,send,status,word", [c if len(c) == 4 else c + (None,) for c in CASES],
                         ids=[c[0] for c in CASES])
def test_hostile_input(start_server, name, send, status, word):
    s = start_server(workers=1)
    c = s.client
    ids = {"scene": c.scene_id()}
    if name.startswith("probe_setting"):
        ids["probe"] = c.upload_probe(read_bytes(scene_path("sky.hdr")))["id"]
    spec = dict(scene=ids["scene"], **t.LONG)
    bystander = c.submit(spec)["id"]
    c.wait_samples(bystander, 1)
    before = snapshot(s)
    jobs_before = [j["id"] for j in c.get_json("/api/v1/jobs")["jobs"]]

    r = send(c, ids)
    err = assert_error(r, status)
    if word:
        assert word in err["message"].lower(), "the message must say what is wrong: %s" % err
    during = c.job(bystander)["state"]
    print("%s: HTTP %d %s; the other job was %s" % (name, r.status, err, during))

    assert c.healthy(), "the server must stay healthy after %s" % name
    assert snapshot(s) == before, "bad input must store nothing (%s)" % name
    assert [j["id"] for j in c.get_json("/api/v1/jobs")["jobs"]] == jobs_before
    st = c.wait_job(bystander, timeout=180)
    assert st["state"] == "done", st
    t.assert_same_bits(c.rgb(bystander), t.reference_for(spec, "cornell.glb"),
                       "job running during %s (state then: %s)" % (name, during))
    # Good input still works afterwards.
    assert c.upload_probe(read_bytes(scene_path("sky.pfm")))["width"] == 256


def test_upload_file_names_that_the_validator_once_used_are_kept(client):
    # The validator wrote its output beside the upload as <main>.validate.out
    # and deleted it afterwards, taking a user's file of that name with it.
    gltf, blob = t.split_gltf(read_bytes(scene_path("cornell.gltf")), "buffer.bin")
    extra = b"a user's notes"
    doc = json.loads(gltf)  # the scene names them (an unreferenced file is refused)
    doc["buffers"] += [{"uri": "scene.gltf.validate.out", "byteLength": len(extra)},
                       {"uri": "scene.gltf.validate.err", "byteLength": len(extra)}]
    gltf = json.dumps(doc).encode()
    files = [("scene", "scene.gltf", gltf), ("buffer", "buffer.bin", blob),
             ("notes", "scene.gltf.validate.out", extra), ("log", "scene.gltf.validate.err", extra)]
    info = client.upload_scene_multipart(files)
    assert sorted(info["files"]) == sorted(f[1] for f in files), info
    for name in ("scene.gltf.validate.out", "scene.gltf.validate.err"):
        r = client.get("/api/v1/scenes/%s/files/%s" % (info["id"], name))
        assert r.status == 200 and r.body == extra, (name, r)


def test_scene_with_a_zero_scale_camera_renders_with_a_warning(client):
    # Its camera has no view direction: skipped with a warning at upload (it
    # used to pass, then abort every worker on NaN rays), and the job renders
    # with the default framing camera.
    text = read_bytes(scene_path("cornell.gltf")).decode()
    key = '"camera": 0,'
    assert key in text
    body = text.replace(key, key + ' "scale": [0, 0, 0],', 1).encode()
    r = client.post("/api/v1/scenes", body, "model/gltf+json")
    assert r.status == 201, r
    info = r.json()
    assert any("camera" in w for w in info["warnings"]), info
    job = client.submit(dict(scene=info["id"], width=16, height=16, spp=2))["id"]
    st = client.wait_job(job)
    assert st["state"] == "done", st
    assert client.rgb(job).max() > 0


def test_a_job_error_names_the_asset_not_the_servers_folders(server, client):
    # Finite in single precision, so the server takes it; times the sky's
    # texels it overflows. The server knows that from the upload's statistics,
    # except for a probe stored by an older server, without them: then only
    # the worker finds out.
    probe = client.upload_probe(read_bytes(scene_path("sky.hdr")))["id"]
    meta_path = os.path.join(server.data_dir, "probes", probe, "meta.json")
    with open(meta_path) as f:
        meta = json.load(f)
    assert meta["brightest_texel"] == 4000.0 and set(meta["luminance_integral"]) == {"latlong"}, meta
    for key in ("brightest_texel", "luminance_integral"):
        del meta[key]
    with open(meta_path, "w") as f:
        json.dump(meta, f)
    job = client.submit(dict(scene=client.scene_id(), probe=probe, width=16, height=16, spp=1,
                             probe_intensity=3e38))["id"]
    st = client.wait_job(job)
    assert st["state"] == "failed", st
    assert "probe " + probe in st["error"] and "overflows" in st["error"], st["error"]
    assert server.data_dir not in st["error"] and "/probes/" not in st["error"], st["error"]
