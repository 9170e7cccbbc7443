"""Jobs that stop at a target error (worker/render/adaptive_sampling.h): the
job fields, the events that carry the estimate, the target and an ETA, the
heat map of where the samples went, and the guarantee that a target-error
job's EXR is the same bits on one worker, on two, after a server SIGKILL and
offline (with the same tile size, where the decisions are made)."""
import struct
import time
import zlib

import numpy as np

import tessera_e2e as t

# Cornell box, 6 tiles of 16 px: at this target its tiles stop between 16 and
# 256 spp (measured), 63 on average.
TARGET = dict(width=48, height=32, spp=256, tile=16, target_error=3e-3)


def exr_channel(data, name):
    pixels, names = t.exr_pixels(data)
    return pixels[:, :, names.index(name)]


def exr_attribute(data, key):
    """A string attribute tessera:<key> of the EXR header."""
    marker = ("tessera:" + key).encode() + b"\0string\0"
    at = data.index(marker) + len(marker)
    (size,) = struct.unpack_from("<i", data, at)
    return data[at + 4:at + 4 + size].decode()


def test_one_and_two_workers_match_offline_and_tiles_stop_apart(start_server):
    images, samples = {}, {}
    for workers in (1, 2):
        s = start_server(workers=workers)
        c = s.client
        spec = dict(TARGET, scene=c.scene_id("cornell.glb"))
        job = c.submit(spec)["id"]
        st = c.wait_job(job, timeout=180)
        assert st["state"] == "done", st
        assert st["stop_reason"] == "target_error", st
        assert 0 < st["error_estimate"] <= TARGET["target_error"] * 1.5, st
        assert st["target_error"] == TARGET["target_error"], st
        exr = c.exr_bytes(job)
        images[workers] = t.rgb(exr)
        samples[workers] = exr_channel(exr, "samples")
        assert exr_attribute(exr, "stop_reason") == "target_error"
        assert abs(st["samples_mean"] - samples[workers].astype(np.float64).mean()) < 1e-9, st
        s.stop()
    t.assert_same_bits(images[1], images[2], "1 worker vs 2 workers")
    assert np.array_equal(samples[1], samples[2])
    t.assert_same_bits(images[1], t.reference_for(dict(TARGET), "cornell.glb"), "service vs offline render")
    counts = set(np.unique(samples[1]).tolist())
    # Tiles (and halves of tiles) stopped at different passes, none before the rule's 16 samples.
    assert len(counts) >= 3 and max(counts) <= TARGET["spp"] and min(counts) >= 16, counts


def test_events_carry_the_estimate_the_target_and_an_eta(start_server):
    s = start_server(workers=1)
    c = s.client
    job = c.submit(dict(TARGET, scene=c.scene_id("cornell.glb")))["id"]
    events = t.sse_events(c, job, timeout=180)
    progress = [e for kind, e in events if kind == "progress"]
    assert progress and all(p["target_error"] == TARGET["target_error"] for p in progress)
    assert progress[0]["error_estimate"] is None  # one sample: nothing to compare yet
    later = progress[1:]
    assert later and all(p["error_estimate"] > 0 for p in later), later
    assert all(p["eta_s"] is not None and p["eta_s"] >= 0 for p in later), later
    active = [p["tiles_active"] for p in progress]
    assert active == sorted(active, reverse=True) and active[0] == 6, active
    assert progress[-1]["tiles_active"] == 0 or events[-1][1]["stop_reason"] == "target_error"
    kind, end = events[-1]
    assert kind == "done" and end["stop_reason"] == "target_error", end
    assert end["error_estimate"] == c.job(job)["error_estimate"]
    # The estimate falls as the passes come.
    errors = [p["error_estimate"] for p in later]
    assert errors[-1] < errors[0] / 4, errors


def png_pixels(data):
    """RGB rows of an 8-bit non-interlaced PNG (what the server writes)."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, idat, width = 8, b"", 0
    while pos < len(data):
        (length,) = struct.unpack_from(">I", data, pos)
        kind = data[pos + 4:pos + 8]
        body = data[pos + 8:pos + 8 + length]
        if kind == b"IHDR":
            width, height, depth, colour = struct.unpack_from(">IIBB", body)
            assert depth == 8 and colour == 2, (depth, colour)
        elif kind == b"IDAT":
            idat += body
        pos += 12 + length
    raw = zlib.decompress(idat)
    stride = width * 3
    rows, prev = [], bytearray(stride)
    for y in range(len(raw) // (stride + 1)):
        f, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - 3] if i >= 3 else 0
            b, cc = prev[i], prev[i - 3] if i >= 3 else 0
            if f == 1:
                line[i] = (line[i] + a) & 255
            elif f == 2:
                line[i] = (line[i] + b) & 255
            elif f == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif f == 4:
                pa, pb, pc = abs(b - cc), abs(a - cc), abs(a + b - 2 * cc)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else cc)) & 255
        rows.append(bytes(line))
        prev = line
    return np.frombuffer(b"".join(rows), np.uint8).reshape(len(rows), width, 3)


def test_samples_png_maps_where_the_samples_went(start_server):
    s = start_server(workers=1)
    c = s.client
    job = c.submit(dict(TARGET, scene=c.scene_id("cornell.glb")))["id"]
    assert c.wait_job(job, timeout=180)["state"] == "done"
    r = c.get("/api/v1/jobs/%s/samples.png" % job)
    assert r.status == 200 and r.header("Content-Type") == "image/png"
    heat = png_pixels(r.body)
    assert heat.shape == (TARGET["height"], TARGET["width"], 3)
    samples = exr_channel(c.exr_bytes(job), "samples")
    # One colour per sample count, and more samples are brighter in green (the ramp rises).
    for count in np.unique(samples):
        colours = {tuple(p) for p in heat[samples == count]}
        assert len(colours) == 1, (count, colours)
    order = sorted(np.unique(samples))
    greens = [int(heat[samples == n][0][1]) for n in order]
    assert greens == sorted(greens) and greens[0] < greens[-1], (order, greens)
    assert c.get("/api/v1/jobs/nosuchjob/samples.png").status == 404


def test_fields_out_of_range_are_refused(start_server):
    s = start_server(workers=1)
    c = s.client
    scene = c.scene_id("cornell.glb")
    for field, value in (("target_error", 0), ("target_error", -1e-3), ("target_error", 2.0),
                         ("target_error", "1e-3"), ("time_limit_s", 0), ("time_limit_s", -5),
                         ("time_limit_s", 1e9)):
        r = c.post_json("/api/v1/jobs", dict(TARGET, scene=scene, **{field: value}))
        assert r.status in (400, 422), (field, value, r)
        assert field in r.json()["error"]["message"], r.json()


def test_time_limit_ends_the_job_done_with_what_it_has(start_server):
    s = start_server(workers=1)
    c = s.client
    spec = dict(scene=c.scene_id("cornell.glb"), width=64, height=64, spp=65536, tile=16, time_limit_s=1.5)
    job = c.submit(spec)["id"]
    st = c.wait_job(job, timeout=60)
    assert st["state"] == "done" and st["stop_reason"] == "time_limit", st
    assert 0 < st["samples_mean"] < 65536 and st["elapsed_s"] < 30, st
    exr = c.exr_bytes(job)
    assert exr_attribute(exr, "stop_reason") == "time_limit"
    samples = exr_channel(exr, "samples")
    rgb = t.rgb(exr)
    assert samples.min() >= 1 and np.isfinite(rgb).all() and rgb.max() > 0


def test_server_kill9_mid_job_resumes_to_the_same_bits(start_server):
    first = start_server(workers=1)
    c = first.client
    spec = dict(TARGET, scene=c.scene_id("cornell.glb"))
    job = c.submit(spec)["id"]
    c.wait_saved(job, 8)
    first.kill()
    first.reap_workers()
    second = start_server(workers=2, data_dir=first.data_dir)
    c = second.client
    st = c.wait_job(job, timeout=180)
    assert st["state"] == "done" and st["stop_reason"] == "target_error", st
    t.assert_same_bits(c.rgb(job), t.reference_for(dict(TARGET), "cornell.glb"), "resumed target-error job vs offline")
