"""Jobs that stop at a target error (worker/render/adaptive_sampling.h): the
job fields, the events that carry the estimate, the target and an ETA, the
heat map of where the samples went, and the guarantee that a target-error
job's EXR is the same bits on one worker, on two, after a server SIGKILL and
offline, with any tile size of whole 8x8 blocks (where the decisions are made)."""
import os
import struct
import subprocess
import time
import zlib

import numpy as np

import tessera_e2e as t

# Cornell box, 6 tiles of 16 px (24 blocks of 8): its blocks stop apart.
TARGET = dict(width=48, height=32, spp=256, tile=16, target_error=3e-3)
# 24 tiles (96 blocks), a few seconds of one worker: long enough to break
# things after the first blocks have stopped.
LONG_TARGET = dict(width=96, height=64, spp=1024, tile=16, target_error=1e-3)


def offline_samples(spec, tile=None):
    """The `samples` channel of the offline render of a target-error spec
    (in tiles of `tile`, default the spec's)."""
    out = os.path.join(t.new_tmp_dir("offline-samples"), "out.exr")
    p = subprocess.run([t.WORKER_BIN, "render", t.scene_path("cornell.glb"), "--width", str(spec["width"]),
                        "--height", str(spec["height"]), "--spp", str(spec["spp"]),
                        "--tile", str(tile or spec["tile"]),
                        "--target-error", repr(spec["target_error"]), "--quiet", "-o", out],
                       capture_output=True, timeout=300)
    assert p.returncode == 0, p.stderr
    pixels, names = t.exr_file_pixels(out)
    return pixels[:, :, names.index("samples")]


def some_block_has_halves_apart(samples):
    """Whether the two checkerboard halves of some 8x8 block hold different sample counts."""
    for ty in range(0, samples.shape[0], 8):
        for tx in range(0, samples.shape[1], 8):
            block = samples[ty:ty + 8, tx:tx + 8]
            parity = np.add.outer(np.arange(ty, ty + block.shape[0]), np.arange(tx, tx + block.shape[1])) & 1
            if set(np.unique(block[parity == 0])) != set(np.unique(block[parity == 1])):
                return True
    return False


def some_tile_has_blocks_apart(samples, tile):
    """Whether the 8x8 blocks of some tile hold different sample counts."""
    for ty in range(0, samples.shape[0], tile):
        for tx in range(0, samples.shape[1], tile):
            blocks = {tuple(np.unique(samples[y:y + 8, x:x + 8]).tolist())
                      for y in range(ty, min(ty + tile, samples.shape[0]), 8)
                      for x in range(tx, min(tx + tile, samples.shape[1]), 8)}
            if len(blocks) > 1:
                return True
    return False


def wait_some_tiles_stopped(c, job, total):
    """Until a checkpoint holds tiles the rule stopped; the status then.
    (The status is the job in memory: a checkpoint is written when every tile
    still rendering has finished a pass, so it holds the tiles that had
    stopped when the slowest one finished the pass after them.)"""
    deadline = time.time() + 60
    first_stopped = None
    while True:
        st = c.job(job)
        if st["tiles_active"] < total and first_stopped is None:
            first_stopped = st["samples_done"]
        # Two pass boundaries after tiles first stopped: both saved.
        if first_stopped is not None and st["samples_saved"] > first_stopped * 1.4:
            return st
        assert st["state"] == "running" and time.time() < deadline, st
        time.sleep(0.005)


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
    assert np.array_equal(samples[1], offline_samples(TARGET)), "samples per pixel: service vs offline"
    assert np.array_equal(samples[1], offline_samples(TARGET, tile=8)), "samples per pixel: 16-px tiles vs 8"
    counts = set(np.unique(samples[1]).tolist())
    # Blocks stopped at different passes, none before the rule's 16 samples,
    # and some apart within a tile.
    assert len(counts) >= 2 and max(counts) <= TARGET["spp"] and min(counts) >= 16, counts
    assert some_tile_has_blocks_apart(samples[1], TARGET["tile"]), "some tile's blocks should stop apart"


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
    # On time (the clock checks ten times a second), whatever the pass in flight.
    assert 1.5 <= st["elapsed_s"] < 2.5 and 0 < st["samples_mean"] < 65536, st
    # Its tasks were canceled: the worker is free for the next job at once, and nothing came back as a duplicate.
    small = c.submit(dict(scene=spec["scene"], width=16, height=16, spp=4, tile=16))["id"]
    assert c.wait_job(small, timeout=10)["state"] == "done"
    assert c.job(job)["duplicates_dropped"] == 0
    exr = c.exr_bytes(job)
    assert exr_attribute(exr, "stop_reason") == "time_limit"
    samples = exr_channel(exr, "samples")
    rgb = t.rgb(exr)
    assert samples.min() >= 1 and np.isfinite(rgb).all() and rgb.max() > 0


def test_server_kill9_after_tiles_stopped_resumes_to_the_same_bits(start_server):
    first = start_server(workers=1)
    c = first.client
    spec = dict(LONG_TARGET, scene=c.scene_id("cornell.glb"))
    job = c.submit(spec)["id"]
    before = wait_some_tiles_stopped(c, job, 24)
    first.kill()
    first.reap_workers()
    second = start_server(workers=2, data_dir=first.data_dir)
    c = second.client
    resumed = c.job(job)
    # From the checkpoint (tiles that stopped after it render again, to the
    # same bits), which already held stopped tiles.
    assert resumed["samples_done"] >= before["samples_saved"], (before, resumed)
    assert resumed["tiles_active"] < 24 or resumed["state"] == "done", (before, resumed)
    st = c.wait_job(job, timeout=180)
    assert st["state"] == "done" and st["stop_reason"] == "target_error", st
    t.assert_same_bits(c.rgb(job), t.reference_for(dict(LONG_TARGET), "cornell.glb"), "resumed job vs offline")
    samples = exr_channel(c.exr_bytes(job), "samples")
    assert np.array_equal(samples, offline_samples(LONG_TARGET)), "samples per pixel: resumed job vs offline"
    # The restart fell among blocks whose halves stopped apart.
    assert some_block_has_halves_apart(samples)


def test_worker_kill9_mid_job_changes_no_bit(start_server):
    s = start_server(workers=2)
    c = s.client
    spec = dict(LONG_TARGET, scene=c.scene_id("cornell.glb"))
    job = c.submit(spec)["id"]
    wait_some_tiles_stopped(c, job, 24)
    c.kill_a_busy_worker()
    st = c.wait_job(job, timeout=180)
    assert st["state"] == "done" and st["stop_reason"] == "target_error", st
    t.assert_same_bits(c.rgb(job), t.reference_for(dict(LONG_TARGET), "cornell.glb"), "job with a killed worker vs offline")
    s.known_worker_pids.update(w["pid"] for w in c.workers())
