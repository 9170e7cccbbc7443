#!/usr/bin/env python3
"""Generates the scenes and probes that Tessera's demo, tests and benchmarks
use. Everything is made here from code; nothing is downloaded.

usage: make_scenes.py OUT_DIR
"""
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from gltf_writer import GltfWriter, box, quad, sphere  # noqa: E402
from probe_writer import sky_with_sun, write_hdr, write_pfm  # noqa: E402
from suite import write_suite  # noqa: E402


def cornell(w, glossy=False):
    """The Cornell box, 2 m on a side, open towards +Z, light under the ceiling."""
    white = w.material("white", base=(0.73, 0.73, 0.73))
    red = w.material("red", base=(0.63, 0.065, 0.05))
    green = w.material("green", base=(0.14, 0.45, 0.091))
    light = w.material("light", base=(0.78, 0.78, 0.78), emissive=(1.0, 0.85, 0.6), strength=15.0)
    for name, (c, eu, ev), m in [
            ("floor", ((-1, 0, 1), (2, 0, 0), (0, 0, -2)), white),
            ("ceiling", ((-1, 2, -1), (2, 0, 0), (0, 0, 2)), white),
            ("back", ((-1, 0, -1), (2, 0, 0), (0, 2, 0)), white),
            ("left", ((-1, 0, 1), (0, 0, -2), (0, 2, 0)), red),
            ("right", ((1, 0, -1), (0, 0, 2), (0, 2, 0)), green)]:
        p, i, n = quad(c, eu, ev)
        w.mesh(name, p, i, m, normals=n)
    p, i, n = quad((-0.25, 1.98, -0.2), (0.5, 0, 0), (0, 0, 0.4))  # normal -Y: faces down
    w.mesh("light", p, i, light, normals=n)
    p, i, n = box((-0.65, 0.0, -0.55), (-0.05, 1.2, 0.05), rotate_y=0.3)
    w.mesh("tall box", p, i, white, normals=n)
    if glossy:
        metal = w.material("glossy", phong={"kd": [0.1, 0.1, 0.1], "ks": [0.8, 0.8, 0.8], "exponent": 200})
        p, i, n = sphere((0.45, 0.4, 0.3), 0.4)
        w.mesh("glossy sphere", p, i, metal, normals=n)
    else:
        p, i, n = box((0.1, 0.0, 0.0), (0.7, 0.6, 0.6), rotate_y=-0.3)
        w.mesh("short box", p, i, white, normals=n)
    w.camera((0, 1, 3.4), (0, 1, 0), yfov=0.75)


def probe_scene(w):
    """Objects on a plate lit by the environment only."""
    plate = w.material("plate", base=(0.6, 0.6, 0.6))
    p, i, n = quad((-3, 0, 3), (6, 0, 0), (0, 0, -6))
    w.mesh("plate", p, i, plate, normals=n)
    diffuse = w.material("diffuse", base=(0.8, 0.3, 0.2))
    p, i, n = sphere((-0.7, 0.5, 0), 0.5)
    w.mesh("diffuse sphere", p, i, diffuse, normals=n)
    shiny = w.material("shiny", phong={"kd": [0.05, 0.05, 0.05], "ks": [0.9, 0.9, 0.9], "exponent": 1000})
    p, i, n = sphere((0.7, 0.5, 0), 0.5)
    w.mesh("shiny sphere", p, i, shiny, normals=n)
    w.camera((0, 1.3, 3.6), (0, 0.45, 0), yfov=0.6)


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "."
    os.makedirs(out, exist_ok=True)
    w = GltfWriter()
    cornell(w)
    w.write_gltf(os.path.join(out, "cornell.gltf"))
    w.write_glb(os.path.join(out, "cornell.glb"))
    w = GltfWriter()
    cornell(w, glossy=True)
    w.write_glb(os.path.join(out, "cornell_glossy.glb"))
    w = GltfWriter()
    probe_scene(w)
    w.write_glb(os.path.join(out, "probe_scene.glb"))
    sky = sky_with_sun()
    write_hdr(os.path.join(out, "sky.hdr"), 256, 128, sky)
    write_pfm(os.path.join(out, "sky.pfm"), 256, 128, sky)
    # The speed-against-accuracy suite (bench/accuracy, tests/render/stability_test.cpp).
    write_suite(out)


if __name__ == "__main__":
    main()
