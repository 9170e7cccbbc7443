"""CONTRACT "Guarantees": a job's final EXR is bit-identical whatever the
number of workers and the tiling, and equal to the offline renderer's."""
import numpy as np
import pytest

import tessera_e2e as t

CASES = [
    # (scene, probe, job settings beyond the size); no strategy/seed: the defaults.
    ("cornell.glb", None, {}),
    ("cornell_glossy.glb", None, {"strategy": "bsdf", "seed": 7}),
    ("probe_scene.glb", "sky.hdr", {"strategy": "light", "seed": 3}),
    ("probe_scene.glb", "sky.pfm", {"strategy": "mis"}),
    ("suite/near_lights.gltf", None, {"light_sampler": "tree"}),
    ("probe_scene.glb", "sky.hdr", {"strategy": "mis", "mis_compensation": False}),
    # Blocks of 8 px decide the allocation: the 16 and 8 px tiles below and
    # the offline render's 32 px see the same blocks.
    ("suite/overcast.gltf", None, {"mis_allocation": "adaptive"}),
]


@pytest.mark.parametrize("scene,probe,settings", CASES, ids=["cornell-defaults", "glossy-bsdf-seed7",
                                                            "probe-hdr-light-seed3", "probe-pfm-mis",
                                                            "near-lights-tree", "probe-hdr-mis-no-compensation",
                                                            "overcast-adaptive-allocation"])
def test_one_and_two_workers_match_offline(start_server, scene, probe, settings):
    spec_base = dict(width=40, height=30, spp=16, **settings)
    images = {}
    for workers, tile in ((1, 16), (2, 8)):
        s = start_server(workers=workers)
        c = s.client
        spec = dict(spec_base, scene=c.scene_id(scene), tile=tile)
        if probe:
            spec["probe"] = c.upload_probe(t.read_bytes(t.scene_path(probe)))["id"]
        job = c.submit(spec)["id"]
        st = c.wait_job(job, timeout=120)
        assert st["state"] == "done", st
        assert st["nonfinite_samples"] == 0, st
        if workers == 2:
            busy = [w for w in c.workers() if w["tasks_done"] > 0]
            assert len(busy) == 2, "both workers must have rendered tiles: %s" % c.workers()
        images[workers] = c.rgb(job)
        s.stop()
    reference = t.reference_for(spec_base, scene, probe)
    assert reference.max() > 0
    t.assert_same_bits(images[1], images[2], "1 worker (16 px tiles) vs 2 workers (8 px tiles)")
    t.assert_same_bits(images[1], reference, "service vs offline render")


def test_light_units_reach_the_renderer(start_server):
    """`light_units: "watts"` reads KHR_lights_punctual intensities as written,
    the default as candela and lux at 683 lm/W; the service matches offline."""
    s = start_server(workers=1)
    c = s.client
    base = dict(width=24, height=16, spp=4, strategy="light", seed=1)
    scene = c.scene_id("suite/punctual.gltf")
    images = {}
    for units in ("photometric", "watts"):
        job = c.submit(dict(base, scene=scene, light_units=units))["id"]
        st = c.wait_job(job, timeout=120)
        assert st["state"] == "done", st
        images[units] = c.rgb(job)
    reference = t.offline_render(t.scene_path("suite/punctual.gltf"), 24, 16, 4, strategy="light", seed=1,
                                 extra=["--light-units", "watts"])
    t.assert_same_bits(images["watts"], reference, "service vs offline, watts")
    # Radiance is linear in the lights' intensity (roulette does not look at it).
    ratio = float(images["watts"].astype(np.float64).sum() / images["photometric"].astype(np.float64).sum())
    assert abs(ratio - 683.0) < 683.0 * 1e-4, ratio


def test_seed_and_strategy_change_the_pixels(start_server):
    """The bit comparisons above mean something only if settings reach the renderer."""
    s = start_server(workers=1)
    c = s.client
    scene = c.scene_id("cornell_glossy.glb")
    base = dict(scene=scene, width=24, height=16, spp=8, tile=16)
    out = {}
    for name, extra in (("base", {}), ("seed", {"seed": 1}), ("bsdf", {"strategy": "bsdf"}),
                        ("independent", {"sampler": "independent"})):
        job = c.submit(dict(base, **extra))["id"]
        assert c.wait_job(job)["state"] == "done"
        out[name] = c.rgb(job)
    for name in ("seed", "bsdf", "independent"):
        assert not np.array_equal(out["base"], out[name]), name
