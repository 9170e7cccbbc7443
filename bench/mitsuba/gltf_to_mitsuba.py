#!/usr/bin/env python3
"""Exports a Lambertian glTF 2.0 scene (.gltf with data-URI or external
buffers, or .glb) to an equivalent Mitsuba 3 scene: one binary PLY per mesh
primitive and a scene.xml that names them.

Only what the Cornell box and the Lambertian scenes of the suite use is
translated, with Tessera's own reading of it:
  - node hierarchy with TRS or matrix transforms, baked into world-space PLYs;
  - pbrMetallicRoughness -> Tessera's Phong mapping (gltf_material.h); only its
    diffuse part kd = B (1 - m)(1 - 0.04 (1 - r)) has a Mitsuba equivalent
    ('diffuse'), so a material with specular (ks > 0) or extras.phong is refused
    unless --allow-approximations drops the specular lobe with a warning;
  - every BSDF is wrapped in 'twosided': Tessera shades both sides of a surface;
  - emissiveFactor x KHR_materials_emissive_strength -> an 'area' emitter with
    that radiance, one-sided on the counter-clockwise (front) side as in Tessera;
    a doubleSided emitter becomes two one-sided copies back to back, 1e-5 of
    the triangle's size apart (Mitsuba's area emitter has one side);
  - a uniform probe (--probe, .pfm) -> a 'constant' emitter of its radiance;
    any other latlong probe (2:1, .pfm, .hdr or .exr) -> an 'envmap' of a copy
    turned half a revolution (Mitsuba's u = atan2(x, -z) / 2 pi puts -Z at the
    left edge, CONTRACT's latlong at the centre column) and upsampled 8x by
    repetition (Mitsuba interpolates texels bilinearly, Tessera's are
    constant: the copy keeps each texel's value but within an eighth of its
    edges). Reading and writing that copy needs the mitsuba module;
  - the first camera of the default scene -> 'perspective' with the same
    position, direction, up and vertical field of view (fov_axis 'y');
  - film: hdrfilm, box reconstruction filter (Tessera jitters uniformly in the
    pixel and weighs every sample alike), the sampler a parameter ($sampler, default independent);
  - integrator 'path' with max_depth = -1 (unbounded: Tessera's only limit is a
    256-vertex safety net) and rr_depth = 4: Russian roulette from the fourth
    vertex on, as Tessera's --rr-depth 3 default. (The two count differently:
    Tessera's depth of a vertex starts at 0 for the first hit, while Mitsuba
    has counted the first hit as 1 when it decides, in its 'path' plugin,
    which is the one exported; Mitsuba's rr_depth is Tessera's plus one, and
    --rr-depth here takes Tessera's count.)
    Mitsuba's survival probability
    is min(max throughput, 0.95) where Tessera's is the surface's reflectance,
    and Mitsuba's MIS uses the power heuristic where Tessera's default is the
    balance heuristic: all are unbiased, so the converged images agree, but
    their noise differs.

The XML has <default> parameters spp, width, height, seed (mi.load_file(path,
spp=...)).  Standard library + numpy only.

usage: gltf_to_mitsuba.py SCENE.gltf|SCENE.glb OUT_DIR [--width W] [--height H] [--spp N]
                          [--max-depth D] [--rr-depth D] [--allow-approximations] [--probe P.pfm]
"""
import argparse
import base64
import json
import math
import os
import struct
import sys
import urllib.parse

import numpy as np

COMPONENT = {5120: np.int8, 5121: np.uint8, 5122: np.int16, 5123: np.uint16, 5125: np.uint32, 5126: np.float32}
WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}


class ExportError(Exception):
    pass


# -- reading glTF -------------------------------------------------------------
def read_gltf(path):
    """The JSON document and its buffers (bytes), for .gltf and .glb."""
    with open(path, "rb") as f:
        data = f.read()
    base = os.path.dirname(os.path.abspath(path))
    glb_bin = None
    if data[:4] == b"glTF":
        magic, version, length = struct.unpack_from("<4sII", data, 0)
        if version != 2:
            raise ExportError("%s: glTF binary version %d, expected 2" % (path, version))
        offset, doc = 12, None
        while offset < min(length, len(data)):
            chunk_len, chunk_type = struct.unpack_from("<I4s", data, offset)
            chunk = data[offset + 8:offset + 8 + chunk_len]
            if chunk_type == b"JSON":
                doc = json.loads(chunk.decode("utf-8"))
            elif chunk_type == b"BIN\0" and glb_bin is None:
                glb_bin = chunk
            offset += 8 + chunk_len
        if doc is None:
            raise ExportError("%s: no JSON chunk" % path)
    else:
        doc = json.loads(data.decode("utf-8"))
    buffers = []
    for i, b in enumerate(doc.get("buffers", [])):
        uri = b.get("uri")
        if uri is None:
            if glb_bin is None:
                raise ExportError("%s: buffer %d has no uri and there is no GLB BIN chunk" % (path, i))
            blob = glb_bin
        elif uri.startswith("data:"):
            header, _, payload = uri.partition(",")
            if not header.endswith(";base64"):
                raise ExportError("%s: buffer %d: only base64 data URIs are supported" % (path, i))
            blob = base64.b64decode(payload)
        else:
            with open(os.path.join(base, urllib.parse.unquote(uri)), "rb") as f:
                blob = f.read()
        if len(blob) < b.get("byteLength", 0):
            raise ExportError("%s: buffer %d is shorter than its byteLength" % (path, i))
        buffers.append(blob)
    return doc, buffers


def accessor(doc, buffers, index):
    """An accessor as a numpy array of shape (count, width) (or (count,) for SCALAR)."""
    acc = doc["accessors"][index]
    if "sparse" in acc:
        raise ExportError("sparse accessors are not supported")
    dtype = np.dtype(COMPONENT[acc["componentType"]]).newbyteorder("<")
    width, count = WIDTH[acc["type"]], acc["count"]
    if "bufferView" not in acc:
        out = np.zeros((count, width), dtype=dtype)
    else:
        view = doc["bufferViews"][acc["bufferView"]]
        blob = buffers[view["buffer"]]
        start = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
        element = dtype.itemsize * width
        stride = view.get("byteStride", element)
        if stride == element:
            out = np.frombuffer(blob, dtype=dtype, count=count * width, offset=start).reshape(count, width)
        else:
            rows = [np.frombuffer(blob, dtype=dtype, count=width, offset=start + k * stride) for k in range(count)]
            out = np.stack(rows) if rows else np.zeros((0, width), dtype=dtype)
        if acc.get("normalized") and dtype.kind in "iu":
            out = out.astype(np.float64) / np.iinfo(dtype).max
    return out[:, 0] if acc["type"] == "SCALAR" else out


def quat_matrix(q):
    x, y, z, w = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def node_matrix(node):
    if "matrix" in node:
        return np.array(node["matrix"], dtype=np.float64).reshape(4, 4).T  # glTF is column-major
    m = np.eye(4)
    s = np.diag(node.get("scale", [1, 1, 1]))
    m[:3, :3] = quat_matrix(node.get("rotation", [0, 0, 0, 1])) @ s
    m[:3, 3] = node.get("translation", [0, 0, 0])
    return m


def walk(doc):
    """(node, world matrix) for every node of the default scene, depth first."""
    scene = doc["scenes"][doc.get("scene", 0)] if doc.get("scenes") else {"nodes": []}
    stack = [(n, np.eye(4)) for n in reversed(scene.get("nodes", []))]
    while stack:
        index, parent = stack.pop()
        node = doc["nodes"][index]
        world = parent @ node_matrix(node)
        yield node, world
        for child in reversed(node.get("children", [])):
            stack.append((child, world))


def tessera_material(m, allow_approximations, warnings):
    """(diffuse albedo, emitted radiance) the way Tessera reads the material."""
    name = m.get("name", "?")
    pbr = m.get("pbrMetallicRoughness", {})
    base = np.array((pbr.get("baseColorFactor", [1, 1, 1, 1]))[:3], dtype=np.float64)
    metallic = min(max(pbr.get("metallicFactor", 1.0), 0.0), 1.0)
    roughness = min(max(pbr.get("roughnessFactor", 1.0), 0.0), 1.0)
    f = 0.04 * (1.0 - roughness)
    kd = np.clip(base, 0, 1) * (1 - metallic) * (1 - f)
    ks = f * (1 - metallic) + metallic * np.clip(base, 0, 1)
    if "phong" in m.get("extras", {}):
        ph = m["extras"]["phong"]
        kd = np.array(ph.get("kd", [0, 0, 0]), dtype=np.float64)
        ks = np.array(ph.get("ks", [0, 0, 0]), dtype=np.float64)
    if np.max(ks) > 0:
        msg = "material '%s' has a specular lobe (ks %s) that Mitsuba's 'diffuse' cannot express" % (name, rgb(ks))
        if not allow_approximations:
            raise ExportError(msg + " (use --allow-approximations to drop it)")
        warnings.append(msg + ": dropped")
    for key in ("baseColorTexture", "metallicRoughnessTexture"):
        if key in pbr:
            warnings.append("material '%s': %s ignored" % (name, key))
    emission = np.array(m.get("emissiveFactor", [0, 0, 0]), dtype=np.float64)
    strength = m.get("extensions", {}).get("KHR_materials_emissive_strength", {}).get("emissiveStrength")
    if strength is not None:
        emission = emission * strength
    # Mitsuba's area emitter has one side: a double-sided emitter becomes two
    # shapes back to back (see export).
    return kd, emission, bool(m.get("doubleSided")) and np.max(emission) > 0


def read_pfm(path):
    """A PFM as float64 (height, width, 3), rows top first."""
    with open(path, "rb") as f:
        data = f.read()
    parts = data.split(b"\n", 3)
    if len(parts) < 4 or parts[0].strip() not in (b"PF", b"Pf"):
        raise ExportError("%s: not a PFM file" % path)
    channels = 3 if parts[0].strip() == b"PF" else 1
    width, height = (int(v) for v in parts[1].split())
    scale = float(parts[2])
    dtype = "<f4" if scale < 0 else ">f4"
    if len(parts[3]) < width * height * channels * 4:
        raise ExportError("%s: truncated" % path)
    img = np.frombuffer(parts[3], dtype=dtype, count=width * height * channels).astype(np.float64)
    img = img.reshape(height, width, channels)[::-1] * abs(scale)
    return np.repeat(img, 3, axis=2) if channels == 1 else img


ENVMAP_UPSAMPLE = 8


def probe_emitter(path, out_dir):
    """The Mitsuba emitter of a probe (read as Tessera reads it, latlong, no
    rotation, intensity 1): ('constant', rgb) for a uniform .pfm, else
    ('envmap', file name in out_dir)."""
    if path.lower().endswith(".pfm"):
        img = read_pfm(path)
        flat = img.reshape(-1, 3)
        if np.all(flat == flat[0]):
            return "constant", flat[0]
    else:
        try:
            import mitsuba as mi
        except ImportError:
            raise ExportError("probe %s: a probe other than a uniform .pfm needs the mitsuba module" %
                              os.path.basename(path))
        if not mi.variant():
            mi.set_variant("scalar_rgb")
        img = np.array(mi.Bitmap(path), dtype=np.float64)[:, :, :3]
    height, width = img.shape[:2]
    if width != 2 * height:
        raise ExportError("probe %s is %dx%d: only latlong (2:1) probes are exported" %
                          (os.path.basename(path), width, height))
    try:
        import mitsuba as mi
    except ImportError:
        raise ExportError("probe %s: writing its envmap needs the mitsuba module" % os.path.basename(path))
    if not mi.variant():
        mi.set_variant("scalar_rgb")
    turned = np.roll(img, -(width // 2), axis=1)  # column j: Tessera's s = (j + W/2) / W
    fine = np.repeat(np.repeat(turned, ENVMAP_UPSAMPLE, axis=0), ENVMAP_UPSAMPLE, axis=1)
    name = "probe_envmap.exr"
    mi.Bitmap(np.ascontiguousarray(fine, dtype=np.float32)).write(os.path.join(out_dir, name))
    return "envmap", name


def sides(positions, normals, indices, double_sided, offset=1e-5):
    """The shapes one glTF primitive becomes: itself, or for a double-sided
    emitter two copies back to back, each pushed off the plane along its own
    facing by `offset` times the triangle's size, so that a ray meets the copy
    that faces it first."""
    if not double_sided:
        return [(positions, normals, indices)]
    tri = np.asarray(indices, dtype=np.int64).reshape(-1, 3)
    p = positions[tri]  # (n, 3 corners, xyz)
    cross = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    length = np.linalg.norm(cross, axis=1, keepdims=True)
    facing = cross / np.maximum(length, 1e-300)
    push = offset * np.sqrt(length)[:, :, None] * facing[:, None, :]
    flat = np.arange(3 * len(tri), dtype=np.uint32)
    front = ((p + push).reshape(-1, 3), None, flat)
    back = ((p - push).reshape(-1, 3), None, flat.reshape(-1, 3)[:, ::-1].reshape(-1))
    return [front, back]


# -- writing Mitsuba ----------------------------------------------------------
def write_ply(path, positions, normals, indices):
    """Binary little-endian PLY: float x y z [nx ny nz], uchar/uint vertex_indices."""
    positions = np.ascontiguousarray(positions, dtype="<f4")
    header = ["ply", "format binary_little_endian 1.0", "element vertex %d" % len(positions),
              "property float x", "property float y", "property float z"]
    if normals is not None:
        header += ["property float nx", "property float ny", "property float nz"]
    header += ["element face %d" % (len(indices) // 3), "property list uchar uint vertex_indices", "end_header"]
    verts = positions if normals is None else np.hstack([positions, np.asarray(normals, dtype="<f4")])
    faces = np.zeros(len(indices) // 3, dtype=[("n", "u1"), ("v", "<u4", 3)])
    faces["n"] = 3
    faces["v"] = np.asarray(indices, dtype="<u4").reshape(-1, 3)
    with open(path, "wb") as f:
        f.write(("\n".join(header) + "\n").encode("ascii"))
        f.write(np.ascontiguousarray(verts, dtype="<f4").tobytes())
        f.write(faces.tobytes())


def rgb(v):
    return "%.9g, %.9g, %.9g" % tuple(float(c) for c in v)


def export(gltf_path, out_dir, width=256, height=256, spp=256, max_depth=-1, tessera_rr_depth=3,
           allow_approximations=False, probe=None):
    """Writes OUT_DIR/scene.xml and its PLYs; returns a summary dict (camera, materials, warnings).
    tessera_rr_depth: Tessera's --rr-depth, the number of vertices that always survive."""
    doc, buffers = read_gltf(gltf_path)
    os.makedirs(out_dir, exist_ok=True)
    warnings, shapes, camera = [], [], None
    materials = [tessera_material(m, allow_approximations, warnings) for m in doc.get("materials", [])]
    environment = probe_emitter(probe, out_dir) if probe else None
    default_material = tessera_material({"name": "default"}, True, [])
    for node, world in walk(doc):
        if "camera" in node and camera is None:
            cam = doc["cameras"][node["camera"]]
            if cam.get("type") != "perspective":
                raise ExportError("camera '%s' is not perspective" % node.get("name", "?"))
            eye = world[:3, 3]
            forward = -world[:3, 2] / np.linalg.norm(world[:3, 2])
            up = world[:3, 1] / np.linalg.norm(world[:3, 1])
            camera = {"origin": eye, "target": eye + forward, "up": up,
                      "yfov_deg": math.degrees(cam["perspective"]["yfov"])}
        if "mesh" not in node:
            continue
        mesh = doc["meshes"][node["mesh"]]
        normal_matrix = np.linalg.inv(world[:3, :3]).T
        for k, prim in enumerate(mesh["primitives"]):
            if prim.get("mode", 4) != 4:
                warnings.append("mesh '%s': non-triangle primitive skipped" % mesh.get("name", "?"))
                continue
            p = accessor(doc, buffers, prim["attributes"]["POSITION"]).astype(np.float64)
            p = p @ world[:3, :3].T + world[:3, 3]
            n = None
            if "NORMAL" in prim["attributes"]:
                n = accessor(doc, buffers, prim["attributes"]["NORMAL"]).astype(np.float64) @ normal_matrix.T
                n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-30)
            if "indices" in prim:
                idx = accessor(doc, buffers, prim["indices"]).astype(np.uint32)
            else:
                idx = np.arange(len(p), dtype=np.uint32)
            if np.linalg.det(world[:3, :3]) < 0:  # a mirroring transform flips the winding
                idx = idx.reshape(-1, 3)[:, ::-1].reshape(-1)
            mat = materials[prim["material"]] if "material" in prim else default_material
            for side, (sp, sn, sidx) in enumerate(sides(p, n, idx, mat[2])):
                filename = "mesh_%03d.ply" % len(shapes)
                write_ply(os.path.join(out_dir, filename), sp, sn, sidx)
                shapes.append({"file": filename, "name": "%s/%d%s" % (mesh.get("name", "mesh"), k, "/back" if side else ""),
                               "kd": mat[0], "emission": mat[1], "triangles": len(sidx) // 3})
    if camera is None:
        raise ExportError("%s: no camera in the default scene (Tessera would frame the bounds)" % gltf_path)
    for w in warnings:
        print("warning: %s" % w, file=sys.stderr)

    xml = ['<?xml version="1.0" encoding="utf-8"?>',
           '<!-- Exported from %s by bench/mitsuba/gltf_to_mitsuba.py -->' % os.path.basename(gltf_path),
           '<scene version="3.0.0">',
           '  <default name="spp" value="%d"/>' % spp,
           '  <default name="width" value="%d"/>' % width,
           '  <default name="height" value="%d"/>' % height,
           '  <default name="seed" value="0"/>',
           '  <default name="sampler" value="independent"/>',
           '  <integrator type="path">',
           '    <integer name="max_depth" value="%d"/>' % max_depth,
           '    <integer name="rr_depth" value="%d"/>' % (tessera_rr_depth + 1),
           '  </integrator>',
           '  <sensor type="perspective">',
           '    <string name="fov_axis" value="y"/>',
           '    <float name="fov" value="%.9g"/>' % camera["yfov_deg"],
           '    <float name="near_clip" value="0.001"/>',
           '    <float name="far_clip" value="100000"/>',
           '    <transform name="to_world">',
           '      <lookat origin="%s" target="%s" up="%s"/>' % (rgb(camera["origin"]), rgb(camera["target"]),
                                                                  rgb(camera["up"])),
           '    </transform>',
           '    <sampler type="$sampler">',
           '      <integer name="sample_count" value="$spp"/>',
           '      <integer name="seed" value="$seed"/>',
           '    </sampler>',
           '    <film type="hdrfilm">',
           '      <integer name="width" value="$width"/>',
           '      <integer name="height" value="$height"/>',
           '      <string name="pixel_format" value="rgb"/>',
           '      <string name="component_format" value="float32"/>',
           '      <rfilter type="box"/>',
           '    </film>',
           '  </sensor>']
    for s in shapes:
        xml += ['  <shape type="ply" id="%s">' % s["file"][:-4],
                '    <string name="filename" value="%s"/>' % s["file"],
                '    <bsdf type="twosided">',
                '      <bsdf type="diffuse">',
                '        <rgb name="reflectance" value="%s"/>' % rgb(s["kd"]),
                '      </bsdf>',
                '    </bsdf>']
        if np.max(s["emission"]) > 0:
            xml += ['    <emitter type="area">',
                    '      <rgb name="radiance" value="%s"/>' % rgb(s["emission"]),
                    '    </emitter>']
        xml += ['  </shape>']
    if environment is not None and environment[0] == "constant":
        xml += ['  <emitter type="constant">',
                '    <rgb name="radiance" value="%s"/>' % rgb(environment[1]),
                '  </emitter>']
    elif environment is not None:
        xml += ['  <emitter type="envmap">',
                '    <string name="filename" value="%s"/>' % environment[1],
                '  </emitter>']
    xml += ['</scene>', '']
    with open(os.path.join(out_dir, "scene.xml"), "w") as f:
        f.write("\n".join(xml))
    return {"camera": camera, "shapes": shapes, "warnings": warnings, "environment": environment}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("scene")
    ap.add_argument("out_dir")
    ap.add_argument("--width", type=int, default=256)
    ap.add_argument("--height", type=int, default=256)
    ap.add_argument("--spp", type=int, default=256)
    ap.add_argument("--max-depth", type=int, default=-1)
    ap.add_argument("--rr-depth", type=int, default=3, help="in Tessera's count (Mitsuba's rr_depth is one more)")
    ap.add_argument("--allow-approximations", action="store_true")
    ap.add_argument("--probe", help="a latlong probe: uniform .pfm -> 'constant', else 'envmap'")
    a = ap.parse_args()
    try:
        info = export(a.scene, a.out_dir, a.width, a.height, a.spp, a.max_depth, a.rr_depth, a.allow_approximations,
                      a.probe)
    except (ExportError, OSError, KeyError, ValueError) as e:
        print("gltf_to_mitsuba: %s" % e, file=sys.stderr)
        return 1
    emitters = sum(1 for s in info["shapes"] if np.max(s["emission"]) > 0)
    print("wrote %s: %d shapes (%d emitting), camera at %s, yfov %.3f deg" % (
        os.path.join(a.out_dir, "scene.xml"), len(info["shapes"]), emitters, rgb(info["camera"]["origin"]),
        info["camera"]["yfov_deg"]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
