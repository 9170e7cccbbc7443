"""The speed-against-accuracy suite: one small scene per way a sampling
strategy can fail (bench/accuracy/ renders them; tests/render/stability_test.cpp
checks them). Each scene models no more than its point needs.

    veach          four glossy plates (Phong exponents 10 .. 10000) under four
                   spherical lights of radius 0.03 .. 0.9 and equal power, over
                   a dark diffuse floor and wall: tiny bright lights defeat BRDF
                   sampling, huge lights seen in sharp lobes defeat light sampling
    sun_sky        a latlong sky with a small sun (~1e-3 sr) that gives the ground
                   15-25x the sky's irradiance: environment sampling against
                   BRDF sampling
    furnace        a diffuse sphere (albedo 0.8) in a uniform probe of radiance 1:
                   the answer is known (0.8 on the sphere, 1 around it)
    punctual       a point light and a spot light only: BRDF sampling is black
    many_lights    400 emissive triangles whose powers span 1e4, over a floor
    indirect_gap   a room lit only through a 6 cm slit from the lit room next door
    caustic        a small bright light, a sharp glossy reflector, a diffuse floor:
                   the glossy-to-diffuse path light sampling cannot shortcut
    bad_geometry   degenerate, sliver and zero-area emissive triangles, flipped and
                   zero normals, normals pointing below the surface, a light whose
                   edge touches a wall and a spherical light touching the floor
    light_leak     a closed box with lights just OUTSIDE it (an area light 0.1 mm
                   above its lid, a point light 0.5 mm off a corner, a spot and a
                   directional light, and the sun_sky probe): black inside
    big_near_light a 2.4 m x 1.3 m panel light leaning over a floor, its lower
                   edge 3 cm above it, a glossy plate under it and a wall beside
                   it that sees it edge-on: area sampling's d^2 / cos_y explodes
                   (solid-angle sampling of triangles, --triangle-sampling)
    overcast       a 40 m panel light 1.2 m above a glossy floor and three glossy
                   spheres: light sampling by area fails, BRDF sampling is the
                   technique MIS must keep up with (--mis-allocation)

write_suite(out_dir) writes OUT/suite/<name>.gltf, the probes and
OUT/suite/manifest.json (what the bench harness reads).
"""
import json
import math
import os
import random

from gltf_writer import GltfWriter, box, normalize, quad, sphere
from probe_writer import latlong_direction, sky_with_sun, write_hdr, write_pfm

# Lights are black (roughness 1, base 0): a path ends on them.
BLACK = (0.0, 0.0, 0.0)


def emitter(w, name, radiance, color=(1.0, 1.0, 1.0), double_sided=False):
    """An emissive, non-reflecting material of the given radiance (KHR_materials_emissive_strength)."""
    return w.material(name, base=BLACK, emissive=color, strength=radiance, double_sided=double_sided)


def mesh(w, name, shape, material):
    p, i, n = shape
    w.mesh(name, p, i, material, normals=n)


# -- (a) + (b): Veach & Guibas' four plates ------------------------------------
def veach(w):
    cam = (0.0, 3.2, 8.0)
    light_centre = (0.0, 2.4, -3.2)
    floor = w.material("floor", base=(0.25, 0.25, 0.25))
    mesh(w, "floor", quad((-6, -0.5, 4), (12, 0, 0), (0, 0, -10)), floor)
    mesh(w, "back wall", quad((-6, -0.5, -6), (12, 0, 0), (0, 7, 0)), floor)
    # Equal power: radiance ~ 1 / r^2 (radius 0.1 -> 100).
    for k, (x, r) in enumerate([(-2.25, 0.03), (-0.75, 0.1), (0.75, 0.3), (2.25, 0.9)]):
        m = emitter(w, "light r=%g" % r, 1.0 / (r * r), color=[(1.0, 0.6, 0.4), (1.0, 1.0, 0.5),
                                                                  (0.5, 1.0, 0.6), (0.5, 0.7, 1.0)][k])
        mesh(w, "light r=%g" % r, sphere((x, light_centre[1], light_centre[2]), r, rings=12 if r < 0.2 else 24), m)
    # Plates from near (roughest) to far (sharpest), each tilted so that it
    # mirrors the row of lights towards the camera.
    for k, ((z, y), e) in enumerate(zip([(2.2, 0.0), (1.1, 0.32), (0.0, 0.68), (-1.1, 1.08)], [10, 100, 1000, 10000])):
        c = (0.0, y, z)
        to_cam = normalize([cam[i] - c[i] for i in range(3)])
        to_light = normalize([light_centre[i] - c[i] for i in range(3)])
        n = normalize([to_cam[i] + to_light[i] for i in range(3)])
        # Tangent along the plate's depth: perpendicular to x and n.
        t = normalize([0.0, -n[2], n[1]])
        depth, width = 0.9, 6.0
        corner = [c[0] - width / 2 - t[0] * depth / 2, c[1] - t[1] * depth / 2, c[2] - t[2] * depth / 2]
        ev = [t[i] * depth for i in range(3)]
        eu = [width, 0.0, 0.0]
        # front side cross(eu, ev) must be n: (width,0,0) x t = width * (0, -t2, t1) = width * n.
        m = w.material("plate e=%d" % e, phong={"kd": [0.03, 0.03, 0.03], "ks": [0.77, 0.77, 0.77], "exponent": e})
        mesh(w, "plate e=%d" % e, quad(corner, eu, ev), m)
    w.camera(cam, (0, 0.75, 0.2), yfov=0.62)


# -- (c): small very bright sun plus a sky -----------------------------------
def sun_sky_probe(width=256, height=128, sun_dir=(0.5, 0.55, -0.67), sun_radiance=50000.0, sun_cos=0.9998):
    return sky_with_sun(width, height, sun_dir, sun_radiance, sun_cos, ground=(0.15, 0.13, 0.11), sun_tint=(1.0, 0.92, 0.8))


def sun_sky(w):
    plate = w.material("ground", base=(0.5, 0.5, 0.5))
    mesh(w, "ground", quad((-4, 0, 4), (8, 0, 0), (0, 0, -8)), plate)
    diffuse = w.material("diffuse", base=(0.8, 0.5, 0.3))
    mesh(w, "diffuse sphere", sphere((-0.65, 0.5, 0), 0.5), diffuse)
    glossy = w.material("glossy", phong={"kd": [0.1, 0.1, 0.1], "ks": [0.8, 0.8, 0.8], "exponent": 100})
    mesh(w, "glossy sphere", sphere((0.65, 0.5, 0), 0.5), glossy)
    w.camera((0, 1.4, 3.4), (0, 0.4, 0), yfov=0.62)


# -- (d): furnace ---------------------------------------------------------------
def furnace(w):
    white = w.material("albedo 0.8", base=(0.8, 0.8, 0.8))
    mesh(w, "sphere", sphere((0, 0, 0), 1.0, rings=48), white)
    w.camera((0, 0, 3.2), (0, 0, 0), yfov=0.8)


# -- (e): point and spot lights only -------------------------------------------
def punctual(w):
    white = w.material("white", base=(0.7, 0.7, 0.7))
    mesh(w, "floor", quad((-2, 0, 2), (4, 0, 0), (0, 0, -4)), white)
    mesh(w, "back wall", quad((-2, 0, -2), (4, 0, 0), (0, 3, 0)), white)
    red = w.material("red", base=(0.7, 0.2, 0.15))
    mesh(w, "box", box((-0.9, 0, -0.6), (-0.2, 0.8, 0.1), rotate_y=0.4), red)
    # A broad lobe: a sharp one would add a caustic, which is another scene's point.
    glossy = w.material("glossy", phong={"kd": [0.4, 0.4, 0.4], "ks": [0.3, 0.3, 0.3], "exponent": 8})
    mesh(w, "sphere", sphere((0.6, 0.45, 0.2), 0.45), glossy)
    w.light("point", position=(-0.3, 1.8, 1.0), color=(1.0, 0.9, 0.8), intensity=4.0)
    w.light("spot", position=(0.9, 2.4, 0.6), color=(0.7, 0.8, 1.0), intensity=25.0,
            direction=(-0.25, -1.0, -0.2), inner=0.25, outer=0.45)
    w.camera((0, 1.3, 4.0), (0, 0.6, 0), yfov=0.7)


# -- (f): many lights -----------------------------------------------------------
def many_lights(w, count=400, seed=7):
    rng = random.Random(seed)
    white = w.material("floor", base=(0.6, 0.6, 0.6))
    mesh(w, "floor", quad((-3, 0, 3), (6, 0, 0), (0, 0, -6)), white)
    grey = w.material("boxes", base=(0.5, 0.5, 0.45))
    for k, (x, z, h) in enumerate([(-1.0, -0.5, 0.7), (0.6, 0.3, 0.4), (0.2, -1.2, 1.0)]):
        mesh(w, "box %d" % k, box((x - 0.3, 0, z - 0.3), (x + 0.3, h, z + 0.3), rotate_y=0.3 * k), grey)
    # Emissive triangles scattered in a slab above the floor, random orientation,
    # double-sided; radiance log-uniform over 1e4 (powers span about 1e4).
    positions, indices = [], []
    per_light = []
    for k in range(count):
        c = [rng.uniform(-2.5, 2.5), rng.uniform(1.8, 2.6), rng.uniform(-2.5, 2.0)]
        a = normalize([rng.gauss(0, 1) for _ in range(3)])
        b = normalize([rng.gauss(0, 1) for _ in range(3)])
        size = 0.06
        tri = [[c[i] + size * a[i] for i in range(3)], [c[i] + size * b[i] for i in range(3)],
               [c[i] - size * (a[i] + b[i]) / 2 for i in range(3)]]
        radiance = 0.1 * 10.0 ** rng.uniform(0.0, 4.0)
        hue = [rng.uniform(0.4, 1.0) for _ in range(3)]
        per_light.append((tri, radiance, hue))
    # One material per decade keeps the file small: 16 brightness classes.
    classes = {}
    for tri, radiance, hue in per_light:
        level = min(15, int(math.log10(radiance / 0.1) * 4))
        classes.setdefault(level, []).append(tri)
    for level, tris in sorted(classes.items()):
        radiance = 0.1 * 10.0 ** ((level + 0.5) / 4)
        m = emitter(w, "lights %.3g" % radiance, radiance, color=(1.0, 0.85 + 0.01 * level, 0.7 + 0.02 * level),
                    double_sided=True)
        pos, idx = [], []
        for tri in tris:
            base = len(pos)
            pos += tri
            idx += [base, base + 1, base + 2]
        w.mesh("lights %.3g" % radiance, pos, idx, m)
    # Below the lights, looking down: the lights light the view but are not in it.
    w.camera((0, 1.2, 3.2), (0, 0.0, -0.5), yfov=0.8)


def near_lights(w, count=200, seed=11):
    """Many small lights near the camera and one bright light far away. By
    power, almost every light sample goes to the far light, which lights the
    view evenly; the small lights, each dim but close, make the image."""
    rng = random.Random(seed)
    floor = w.material("floor", base=(0.6, 0.6, 0.6))
    mesh(w, "floor", quad((-20, 0, 20), (40, 0, 0), (0, 0, -40)), floor)
    near = emitter(w, "near lights", 30.0, color=(1.0, 0.8, 0.6), double_sided=True)
    pos, idx = [], []
    for k in range(count):
        c = [rng.uniform(-1.2, 1.2), rng.uniform(0.05, 0.35), rng.uniform(-2.2, 0.2)]
        a = normalize([rng.gauss(0, 1) for _ in range(3)])
        b = normalize([rng.gauss(0, 1) for _ in range(3)])
        size = 0.02
        base = len(pos)
        pos += [[c[i] + size * a[i] for i in range(3)], [c[i] + size * b[i] for i in range(3)],
                [c[i] - size * (a[i] + b[i]) / 2 for i in range(3)]]
        idx += [base, base + 1, base + 2]
    w.mesh("near lights", pos, idx, near)
    # The far light: 30 m away, 10 m up, facing the scene, some 40x the small lights' power together.
    far = emitter(w, "far light", 400.0, color=(0.7, 0.8, 1.0))
    mesh(w, "far light", quad((-2, 8, -30), (4, 0, 0), (0, 4, 1)), far)
    w.camera((0, 0.9, 1.6), (0, 0.0, -1.2), yfov=0.9)


# -- (g): indirect-heavy ---------------------------------------------------------
def indirect_gap(w):
    """Two rooms side by side (x < 0 and x > 0) under one roof; the divider at
    x = 0 has a 6 cm vertical slit. The light is in the right room; the camera
    stands in the left one, so nearly everything it sees is lit indirectly."""
    white = w.material("walls", base=(0.75, 0.75, 0.75))
    x0, x1, y1, z0, z1 = -2.0, 2.0, 2.0, -1.5, 1.5
    mesh(w, "floor", quad((x0, 0, z1), (x1 - x0, 0, 0), (0, 0, z0 - z1)), white)
    mesh(w, "ceiling", quad((x0, y1, z0), (x1 - x0, 0, 0), (0, 0, z1 - z0)), white)
    mesh(w, "back", quad((x0, 0, z0), (x1 - x0, 0, 0), (0, y1, 0)), white)
    mesh(w, "front", quad((x1, 0, z1), (x0 - x1, 0, 0), (0, y1, 0)), white)
    mesh(w, "left", quad((x0, 0, z1), (0, 0, z0 - z1), (0, y1, 0)), white)
    mesh(w, "right", quad((x1, 0, z0), (0, 0, z1 - z0), (0, y1, 0)), white)
    gap = 0.03
    mesh(w, "divider back", quad((0, 0, z0), (0, 0, -gap - z0), (0, y1, 0)), white)
    mesh(w, "divider front", quad((0, 0, gap), (0, 0, z1 - gap), (0, y1, 0)), white)
    light = emitter(w, "light", 40.0, color=(1.0, 0.9, 0.75))
    mesh(w, "light", quad((0.9, y1 - 0.01, -0.3), (0.6, 0, 0), (0, 0, 0.6)), light)  # faces -Y
    w.camera((-1.9, 1.1, 1.4), (0, 0.8, -0.1), yfov=0.9)


def caustic(w):
    """A small bright light sits low in an open-topped cup whose walls hide it
    from the floor; a sharp glossy panel above the cup throws its light down
    onto the floor in front. The floor there is lit only along
    floor (diffuse) -> panel (glossy) -> light paths."""
    white = w.material("floor", base=(0.7, 0.7, 0.7))
    mesh(w, "floor", quad((-3, 0, 3), (6, 0, 0), (0, 0, -6)), white)
    cup = w.material("cup", base=(0.4, 0.4, 0.4))
    h, r = 0.5, 0.2
    for name, corner, eu in [("cup +z", (-r, 0, r), (2 * r, 0, 0)), ("cup -z", (r, 0, -r), (-2 * r, 0, 0)),
                             ("cup +x", (r, 0, r), (0, 0, -2 * r)), ("cup -x", (-r, 0, -r), (0, 0, 2 * r))]:
        mesh(w, name, quad(corner, eu, (0, h, 0)), cup)
    light_pos, target, centre = (0.0, 0.3, 0.0), (0.0, 0.0, 1.3), (0.0, 1.6, 0.35)
    light = emitter(w, "light", 100.0, color=(1.0, 0.9, 0.7))
    mesh(w, "light", sphere(light_pos, 0.12, rings=12), light)
    to_light = normalize([light_pos[i] - centre[i] for i in range(3)])
    to_target = normalize([target[i] - centre[i] for i in range(3)])
    n = normalize([to_light[i] + to_target[i] for i in range(3)])
    t = normalize([0.0, -n[2], n[1]])
    size = 0.9
    corner = [centre[0] - size / 2 - t[0] * size / 2, centre[1] - t[1] * size / 2, centre[2] - t[2] * size / 2]
    mirror = w.material("panel", phong={"kd": [0.0, 0.0, 0.0], "ks": [0.9, 0.9, 0.9], "exponent": 100})
    mesh(w, "glossy panel", quad(corner, (size, 0, 0), [t[i] * size for i in range(3)]), mirror)
    w.camera((0, 1.3, 3.4), (0, 0.4, 0.5), yfov=0.75)


# -- (h): bad geometry -----------------------------------------------------------
def bad_geometry(w):
    white = w.material("white", base=(0.7, 0.7, 0.7))
    mesh(w, "floor", quad((-2, 0, 2), (4, 0, 0), (0, 0, -4)), white)
    mesh(w, "back wall", quad((-2, 0, -1), (4, 0, 0), (0, 2.5, 0)), white)
    # A light whose edge lies on the back wall (z = -1), facing down.
    light = emitter(w, "wall light", 20.0, color=(1.0, 0.9, 0.8))
    mesh(w, "light touching the wall", quad((-0.6, 1.6, -1.0), (1.2, 0, 0), (0, 0, 0.25)), light)
    # A spherical light resting on the floor (touching it at one point).
    ball = emitter(w, "ball light", 8.0, color=(0.6, 0.8, 1.0))
    mesh(w, "light touching the floor", sphere((1.3, 0.12, 0.4), 0.12, rings=12), ball)

    # Degenerate triangles: collinear, repeated vertices, one of them emissive
    # (zero area: must never be chosen for light sampling), and slivers.
    bad_emitter = emitter(w, "degenerate emitter", 1000.0)
    w.mesh("degenerate emitters", [[0.0, 1.0, 0.0], [0.5, 1.0, 0.0], [1.0, 1.0, 0.0],
                                   [0.2, 1.2, 0.1], [0.2, 1.2, 0.1], [0.2, 1.2, 0.1]],
           [0, 1, 2, 3, 4, 5, 0, 0, 1], bad_emitter)
    w.mesh("degenerate", [[-1.5, 0.5, 0.0], [-1.0, 0.5, 0.0], [-0.5, 0.5, 0.0], [-1.0, 0.8, 0.2]],
           [0, 1, 2, 3, 3, 3, 1, 1, 0], white)
    # A fan of 400 slivers (each 1e-3 rad wide at its apex, 1 m long), and
    # needles 1e-7 m wide: a nearly solid disk quarter standing on the floor.
    pos = [[-1.6, 0.0, 0.6]]
    idx = []
    for k in range(401):
        a = 0.5 * math.pi * k / 400
        pos.append([-1.6 + math.cos(a), math.sin(a), 0.6])
    for k in range(400):
        idx += [0, k + 1, k + 2]
    glossy = w.material("glossy", phong={"kd": [0.3, 0.3, 0.3], "ks": [0.5, 0.5, 0.5], "exponent": 80})
    w.mesh("sliver fan", pos, idx, glossy)
    needles = []
    for k in range(50):
        x = -0.3 + 0.01 * k
        needles += [[x, 0.0, 0.8], [x + 1e-7, 0.0, 0.8], [x, 0.9, 0.8]]
    w.mesh("needles", needles, list(range(len(needles))), white)

    # Flipped normals: a box whose vertex normals all point inwards, and a quad
    # wound clockwise (its winding normal faces away from its normals).
    p, i, n = box((0.3, 0.0, -0.6), (0.9, 0.6, 0.0), rotate_y=0.5)
    w.mesh("box with flipped normals", p, i, glossy, normals=[[-c for c in v] for v in n])
    p, i, n = quad((-0.9, 0.0, -0.8), (0.0, 1.0, 0.0), (0.6, 0.0, 0.0))  # winding faces -Z, normals +Z below
    w.mesh("clockwise quad", p, i, white, normals=[[0, 0, 1]] * 4)
    # Interpolated normals that point below the surface at some vertices and
    # are zero at another: a quad on the floor whose normals tilt by 60..120
    # degrees, so the interpolated normal sweeps through the tangent plane.
    p, i, n = quad((0.6, 0.001, 1.4), (0.8, 0, 0), (0, 0, -0.8))
    tilted = [[math.sin(2.1), math.cos(2.1), 0.0], [math.sin(-1.0), math.cos(-1.0), 0.0],
              [0.0, 0.0, 0.0], [0.0, math.cos(1.9), math.sin(1.9)]]
    w.mesh("normals below the surface", p, i, glossy, normals=tilted)
    w.camera((0.0, 1.3, 3.6), (0.0, 0.7, 0.0), yfov=0.75)


# -- (i): light leak ----------------------------------------------------------------
def light_leak(w):
    """A closed 2 m box, camera inside; every light is outside. Must be black."""
    walls = w.material("walls", base=(0.8, 0.8, 0.8))
    px = w.material("leak_wall_px", base=(0.8, 0.8, 0.8))  # its own material, so a test can remove it
    glossy = w.material("glossy floor", phong={"kd": [0.3, 0.3, 0.3], "ks": [0.6, 0.6, 0.6], "exponent": 50})
    p, i, n = box((-1, -1, -1), (1, 1, 1))
    # box() faces: +z, -z, +x, -x, +y, -y; 4 vertices and 6 indices each.
    for face, (name, m) in enumerate([("wall +z", walls), ("wall -z", walls), ("wall +x", px), ("wall -x", walls),
                                      ("lid +y", walls), ("floor -y", glossy)]):
        fp = p[4 * face:4 * face + 4]
        fi = [k - 4 * face for k in i[6 * face:6 * face + 6]]
        w.mesh(name, fp, fi, m, normals=n[4 * face:4 * face + 4])
    # An area light 0.1 mm above the lid, facing down onto it, larger than the box.
    light = emitter(w, "light above the lid", 500.0, double_sided=True)
    mesh(w, "light above the lid", quad((-1.5, 1.0001, -1.5), (3, 0, 0), (0, 0, 3)), light)
    # A point light 0.5 mm outside the +x wall, next to the (+x, +y, -z) corner,
    # inside the half-spaces of the lid and the -z wall.
    w.light("point", position=(1.0005, 0.9995, -0.9995), intensity=1000.0)
    w.light("spot", position=(-1.3, 0.0, 0.0), intensity=1000.0, direction=(1.0, 0.0, 0.0), outer=1.2)
    w.light("directional", intensity=100.0, direction=(-0.3, -1.0, 0.2))
    w.camera((0.0, 0.0, 0.9), (0.0, -0.1, -1.0), yfov=1.3)


# -- (j): a big light up close --------------------------------------------------
def big_near_light(w):
    """A large one-sided panel leans over the floor, facing forward and down;
    its lower edge hovers 3 cm above the floor, so the floor in front of it
    and the glossy plate beneath it see it from centimetres away and at
    grazing angles, and the wall 10 cm past its right edge sees it almost
    edge-on. Area sampling's pdf d^2 / (A cos_y) varies by orders of
    magnitude over the panel from any of those points."""
    floor = w.material("floor", base=(0.6, 0.6, 0.6))
    mesh(w, "floor", quad((-2.5, 0, 2.5), (5, 0, 0), (0, 0, -5)), floor)
    wall = w.material("wall", base=(0.7, 0.65, 0.6))
    mesh(w, "side wall", quad((1.3, 0, -1.0), (0, 0, 1.8), (0, 1.5, 0)), wall)  # faces -X
    glossy = w.material("glossy plate", phong={"kd": [0.08, 0.08, 0.08], "ks": [0.7, 0.7, 0.7], "exponent": 40})
    mesh(w, "glossy plate", quad((-1.0, 0.001, 0.6), (1.0, 0, 0), (0, 0, -1.1)), glossy)
    # Normal cross((2.4, 0, 0), (0, 1.2, 0.5)) ~ (0, -0.38, 0.92): forward and down.
    light = emitter(w, "panel", 4.0, color=(1.0, 0.92, 0.8))
    mesh(w, "panel light", quad((-1.2, 0.03, -0.6), (2.4, 0, 0), (0, 1.2, 0.5)), light)
    # From the front left, low: mostly floor, plate and wall; the panel's lower part at the top.
    w.camera((-1.0, 0.55, 2.2), (0.35, 0.05, -0.35), yfov=0.7)


# -- (k): a huge light over glossy surfaces ------------------------------------
def overcast(w):
    """An overcast sky made of one emitter: a 40 m x 40 m panel 1.2 m above a
    glossy floor and three glossy spheres (Phong exponents 20, 60, 200).
    Area sampling of the panel spends most samples on its far, grazing parts
    (huge d^2 / cos_y): light sampling alone fails, and BRDF sampling, which
    finds the panel in every lobe, is the technique MIS must not fall behind
    (mis_allocation adaptive, technique_allocation.h)."""
    floor = w.material("glossy floor", phong={"kd": [0.05, 0.05, 0.05], "ks": [0.6, 0.6, 0.6], "exponent": 30})
    mesh(w, "floor", quad((-3, 0, 3), (6, 0, 0), (0, 0, -6)), floor)
    for i, (x, e) in enumerate([(-1.1, 20), (0.0, 60), (1.1, 200)]):
        m = w.material("sphere %d" % i, phong={"kd": [0.02, 0.02, 0.02], "ks": [0.8, 0.8, 0.8], "exponent": e})
        mesh(w, "sphere %d" % i, sphere((x, 0.5, 0.0), 0.5, rings=48), m)
    light = emitter(w, "overcast panel", 2.0)
    mesh(w, "overcast panel", quad((-20, 1.2, -20), (40, 0, 0), (0, 0, 40)), light)
    w.camera((0.0, 1.0, 4.0), (0.0, 0.5, 0.0), yfov=0.7)


SCENES = [
    # name, builder, probe, what it tests
    ("veach", veach, None, "four plates, Phong exponents 10..10000, lights of radius 0.03..0.9"),
    ("sun_sky", sun_sky, "sun_sky.hdr", "a small sun (~1e-3 sr) with 15-25x the sky's irradiance"),
    ("furnace", furnace, "uniform.pfm", "diffuse sphere in a uniform probe (exact answer 0.8)"),
    ("punctual", punctual, None, "a point and a spot light only (bsdf is black)"),
    ("many_lights", many_lights, None, "400 emissive triangles, powers spanning 1e4"),
    ("near_lights", near_lights, None, "200 small lights near the camera and one bright light far away"),
    ("indirect_gap", indirect_gap, None, "a room lit through a slit from the next room"),
    ("caustic", caustic, None, "hidden small light -> sharp glossy panel -> diffuse floor"),
    ("bad_geometry", bad_geometry, None, "degenerate/sliver triangles, bad normals, lights touching walls"),
    ("light_leak", light_leak, "sun_sky.hdr", "closed box, every light outside: must be black"),
    ("big_near_light", big_near_light, None, "a big panel light centimetres from the floor, a plate and a wall"),
    ("overcast", overcast, None, "a 40 m panel light 1.2 m above glossy spheres and floor"),
]


def write_suite(out):
    suite = os.path.join(out, "suite")
    os.makedirs(suite, exist_ok=True)
    write_hdr(os.path.join(suite, "sun_sky.hdr"), 256, 128, sun_sky_probe())
    write_pfm(os.path.join(suite, "uniform.pfm"), 64, 32, [[(1.0, 1.0, 1.0)] * 64 for _ in range(32)])
    manifest = []
    for name, build, probe, what in SCENES:
        w = GltfWriter()
        build(w)
        w.write_gltf(os.path.join(suite, name + ".gltf"))
        manifest.append({"name": name, "scene": name + ".gltf", "probe": probe, "description": what,
                         "delta_lights_only": name == "punctual", "expect_black": name == "light_leak"})
    with open(os.path.join(suite, "manifest.json"), "w") as f:
        json.dump({"scenes": manifest}, f, indent=1)
