"""CONTRACT "REST API" priority: higher priority first, then first come first
served, with one worker."""
import time

import tessera_e2e as t


def test_later_high_priority_job_finishes_first(start_server):
    s = start_server(workers=1)
    c = s.client
    scene = c.scene_id()
    long_spec = dict(scene=scene, priority=0, **t.LONG)
    small = dict(scene=scene, **t.SMALL)
    low = c.submit(long_spec)["id"]
    c.wait_samples(low, 1)
    lower = c.submit(dict(small, priority=-5))["id"]   # before `high`, but lower priority than `low`
    high = c.submit(dict(small, priority=10))["id"]

    finished = {}
    deadline = time.time() + 180
    while len(finished) < 3:
        for j in (low, lower, high):
            if j not in finished:
                st = c.job(j)
                if st["state"] in t.TERMINAL:
                    assert st["state"] == "done", st
                    finished[j] = (time.time(), len(finished), dict(
                        (k, c.job(k)["state"]) for k in (low, lower, high)))
        assert time.time() < deadline, "jobs not done: %s" % [c.job(j) for j in (low, lower, high)]
        time.sleep(0.01)
    order = sorted(finished, key=lambda j: finished[j][1])
    assert order == [high, low, lower], "finish order %s, expected high, low, lower (states when each ended: %s)" % (
        order, finished)
    assert finished[high][2][low] == "running", "the long job was still running when the high-priority one ended"
    t.assert_same_bits(c.rgb(high), t.reference_for(small, "cornell.glb"), "high-priority job")
    t.assert_same_bits(c.rgb(lower), t.reference_for(small, "cornell.glb"), "low-priority job")
    t.assert_same_bits(c.rgb(low), t.reference_for(long_spec, "cornell.glb"), "interrupted-by-priority job")
