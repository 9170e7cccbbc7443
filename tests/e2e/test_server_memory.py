"""The server holds a job's film (52 bytes a pixel: 870 MB at 4096x4096) only
while the job runs or an image of it is being made: queued and ended jobs cost
no memory, before and after a restart, and an ended job's image is the same
bits from the checkpoint as it was from memory. A queued job costs a few kB
whatever its size: its tiles and passes are made when it is dispatched."""
import time

import tessera_e2e as t

BIG = {"width": 4096, "height": 4096, "spp": 1}
FILM_MB = 4096 * 4096 * 52 / 2**20


def rss_mb(pid):
    return t.status_mb(pid, "VmRSS")


def test_queued_and_ended_jobs_hold_no_film(start_server):
    first = start_server(workers=0)  # nothing runs: the jobs stay queued
    c = first.client
    scene = c.scene_id()
    base = rss_mb(first.proc.pid)
    jobs = [c.submit(dict(scene=scene, **BIG))["id"] for _ in range(3)]
    # Three films would be 2.6 GB; a quarter of one film is the allowance.
    assert rss_mb(first.proc.pid) < base + FILM_MB / 4, "queued jobs hold films"
    # An image of a job without results is black, made for the request only.
    png = c.get("/api/v1/jobs/%s/image.png" % jobs[0])
    assert png.status == 200 and t.png_size(png.body) == (4096, 4096)
    assert rss_mb(first.proc.pid) < base + FILM_MB / 4, "a preview kept the queued job's film"
    for j in jobs:
        assert c.delete("/api/v1/jobs/" + j).status == 200
        assert c.get("/api/v1/jobs/%s/image.png" % j).status == 200
    assert rss_mb(first.proc.pid) < base + FILM_MB / 4, "canceled jobs hold films"
    first.kill()

    second = start_server(workers=0, data_dir=first.data_dir)
    c = second.client
    assert [c.job(j)["state"] for j in jobs] == ["canceled"] * 3
    assert rss_mb(second.proc.pid) < base + FILM_MB / 4, "the restart loaded the films of ended jobs"


def test_a_thousand_queued_8k_jobs_cost_a_few_kb_each(start_server):
    # Tiles and per-tile pass counts made at submit were 1.3 MB a job at
    # 8192x8192 in 32-pixel tiles: 1.3 GB for these.
    server = start_server(workers=0, extra_args=["--max-queued-jobs", "2000"])
    c = server.client
    scene = c.scene_id()
    c.submit(dict(scene=scene, width=64, height=64, spp=1))  # the first job's one-time allocations
    base = rss_mb(server.proc.pid)
    for _ in range(1000):
        c.submit(dict(scene=scene, width=8192, height=8192, spp=1024))
    grown = rss_mb(server.proc.pid) - base
    assert grown < 20, "1000 queued 8192x8192 jobs added %.1f MB" % grown


def test_ended_job_image_is_the_same_from_the_checkpoint(start_server):
    first = start_server(workers=1)
    c = first.client
    spec = dict(scene=c.scene_id(), **t.LONG)
    job = c.submit(spec)["id"]
    c.wait_samples(job, 4)
    assert c.delete("/api/v1/jobs/" + job).status == 200
    assert c.wait_job(job)["state"] == "canceled"
    # The film left memory when the job ended; this image is made from the
    # checkpoint written then, which keeps the tiles of the unfinished pass.
    canceled = c.rgb(job)
    assert canceled.max() > 0, "the canceled job's image is black"
    # A done job: its preview PNG and EXR come back after its film was released.
    done = c.submit(dict(scene=c.scene_id(), **t.SMALL))["id"]
    assert c.wait_job(done)["state"] == "done"
    t.assert_same_bits(c.rgb(done), t.reference_for(t.SMALL, "cornell.glb"), "done job")
    png = c.get("/api/v1/jobs/%s/image.png" % done)
    assert png.status == 200 and t.png_size(png.body) == (t.SMALL["width"], t.SMALL["height"])
    first.kill()

    second = start_server(workers=0, data_dir=first.data_dir)
    c = second.client
    t.assert_same_bits(c.rgb(job), canceled, "the canceled job's image after a restart")
    assert c.job(job)["samples_done"] >= 4
