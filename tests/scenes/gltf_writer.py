"""A minimal glTF 2.0 writer (standard library only) for the scenes Tessera
generates itself: the demo, the tests and the benchmark suite."""
import base64
import json
import math
import struct

# Photometric to radiometric, as Blender's glTF importer (and Tessera) convert.
LUMENS_PER_WATT = 683.0


class GltfWriter:
    def __init__(self):
        self.doc = {"asset": {"version": "2.0", "generator": "tessera scene generator"},
                    "scenes": [{"nodes": []}], "scene": 0, "nodes": [], "meshes": [],
                    "materials": [], "accessors": [], "bufferViews": [], "buffers": []}
        self.blob = bytearray()
        self.extensions = set()

    # -- buffers -------------------------------------------------------------
    def _view(self, data, target):
        while len(self.blob) % 4:
            self.blob.append(0)
        offset = len(self.blob)
        self.blob += data
        self.doc["bufferViews"].append({"buffer": 0, "byteOffset": offset, "byteLength": len(data), "target": target})
        return len(self.doc["bufferViews"]) - 1

    def _accessor(self, values, kind):
        flat = [c for v in values for c in (v if isinstance(v, (list, tuple)) else [v])]
        if kind == "SCALAR":
            data = struct.pack("<%dI" % len(flat), *flat)
            view = self._view(data, 34963)
            acc = {"bufferView": view, "componentType": 5125, "count": len(values), "type": "SCALAR"}
        else:
            data = struct.pack("<%df" % len(flat), *flat)
            view = self._view(data, 34962)
            acc = {"bufferView": view, "componentType": 5126, "count": len(values), "type": kind}
            if kind == "VEC3":
                acc["min"] = [min(v[i] for v in values) for i in range(3)]
                acc["max"] = [max(v[i] for v in values) for i in range(3)]
        self.doc["accessors"].append(acc)
        return len(self.doc["accessors"]) - 1

    # -- content -------------------------------------------------------------
    def material(self, name, base=(0.8, 0.8, 0.8), metallic=0.0, roughness=1.0, emissive=None,
                 strength=None, phong=None, double_sided=False):
        m = {"name": name, "pbrMetallicRoughness": {"baseColorFactor": list(base) + [1.0],
                                                    "metallicFactor": metallic, "roughnessFactor": roughness}}
        if emissive is not None:
            m["emissiveFactor"] = list(emissive)
        if strength is not None:
            m.setdefault("extensions", {})["KHR_materials_emissive_strength"] = {"emissiveStrength": strength}
            self.extensions.add("KHR_materials_emissive_strength")
        if phong is not None:
            m["extras"] = {"phong": phong}
        if double_sided:
            m["doubleSided"] = True
        self.doc["materials"].append(m)
        return len(self.doc["materials"]) - 1

    def mesh(self, name, positions, indices, material, normals=None, uvs=None):
        attrs = {"POSITION": self._accessor(positions, "VEC3")}
        if normals:
            attrs["NORMAL"] = self._accessor(normals, "VEC3")
        if uvs:
            attrs["TEXCOORD_0"] = self._accessor(uvs, "VEC2")
        prim = {"attributes": attrs, "indices": self._accessor(indices, "SCALAR"), "material": material}
        self.doc["meshes"].append({"name": name, "primitives": [prim]})
        return self.node({"mesh": len(self.doc["meshes"]) - 1, "name": name})

    def node(self, fields, root=True):
        self.doc["nodes"].append(fields)
        index = len(self.doc["nodes"]) - 1
        if root:
            self.doc["scenes"][0]["nodes"].append(index)
        return index

    def camera(self, eye, target, yfov=0.7, up=(0, 1, 0)):
        self.doc.setdefault("cameras", []).append(
            {"type": "perspective", "perspective": {"yfov": yfov, "znear": 0.01, "aspectRatio": 1.0}})
        self.node({"camera": len(self.doc["cameras"]) - 1, "name": "camera",
                   "rotation": look_rotation(eye, target, up), "translation": list(eye)})

    def light(self, kind, position=(0, 0, 0), color=(1, 1, 1), intensity=1.0, direction=None,
              inner=0.0, outer=math.pi / 4):
        """`intensity` in W/sr (point, spot) or W/m^2 (directional); the file
        gets candela or lux, as KHR_lights_punctual says, at 683 lm/W."""
        intensity = intensity * LUMENS_PER_WATT
        ext = self.doc.setdefault("extensions", {}).setdefault("KHR_lights_punctual", {"lights": []})
        self.extensions.add("KHR_lights_punctual")
        light = {"type": kind, "color": list(color), "intensity": intensity}
        if kind == "spot":
            light["spot"] = {"innerConeAngle": inner, "outerConeAngle": outer}
        ext["lights"].append(light)
        node = {"name": "%s light" % kind, "translation": list(position),
                "extensions": {"KHR_lights_punctual": {"light": len(ext["lights"]) - 1}}}
        if direction is not None:
            node["rotation"] = look_rotation((0, 0, 0), direction, (0, 1, 0) if abs(direction[1]) < 0.99 else (1, 0, 0))
        self.node(node)

    # -- output --------------------------------------------------------------
    def to_json(self):
        doc = dict(self.doc)
        if not doc.get("cameras"):
            doc.pop("cameras", None)
        doc["buffers"] = [{"byteLength": len(self.blob),
                           "uri": "data:application/octet-stream;base64," + base64.b64encode(bytes(self.blob)).decode()}]
        if self.extensions:
            doc["extensionsUsed"] = sorted(self.extensions)
        return json.dumps(doc, indent=1)

    def write_gltf(self, path):
        with open(path, "w") as f:
            f.write(self.to_json())

    def write_glb(self, path):
        doc = json.loads(self.to_json())
        doc["buffers"] = [{"byteLength": len(self.blob)}]
        js = json.dumps(doc).encode()
        js += b" " * ((4 - len(js) % 4) % 4)
        binary = bytes(self.blob) + b"\0" * ((4 - len(self.blob) % 4) % 4)
        total = 12 + 8 + len(js) + 8 + len(binary)
        with open(path, "wb") as f:
            f.write(struct.pack("<4sII", b"glTF", 2, total))
            f.write(struct.pack("<I4s", len(js), b"JSON") + js)
            f.write(struct.pack("<I4s", len(binary), b"BIN\0") + binary)


def look_rotation(eye, target, up):
    """Quaternion (x, y, z, w) turning -Z towards target - eye with +Y near up."""
    f = normalize(sub(target, eye))
    r = normalize(cross(f, up))
    u = cross(r, f)
    # Rotation matrix columns: right, up, back (= -forward).
    m = [[r[0], u[0], -f[0]], [r[1], u[1], -f[1]], [r[2], u[2], -f[2]]]
    trace = m[0][0] + m[1][1] + m[2][2]
    if trace > 0:
        s = 0.5 / math.sqrt(trace + 1.0)
        return [(m[2][1] - m[1][2]) * s, (m[0][2] - m[2][0]) * s, (m[1][0] - m[0][1]) * s, 0.25 / s]
    if m[0][0] > m[1][1] and m[0][0] > m[2][2]:
        s = 2.0 * math.sqrt(1.0 + m[0][0] - m[1][1] - m[2][2])
        return [0.25 * s, (m[0][1] + m[1][0]) / s, (m[0][2] + m[2][0]) / s, (m[2][1] - m[1][2]) / s]
    if m[1][1] > m[2][2]:
        s = 2.0 * math.sqrt(1.0 + m[1][1] - m[0][0] - m[2][2])
        return [(m[0][1] + m[1][0]) / s, 0.25 * s, (m[1][2] + m[2][1]) / s, (m[0][2] - m[2][0]) / s]
    s = 2.0 * math.sqrt(1.0 + m[2][2] - m[0][0] - m[1][1])
    return [(m[0][2] + m[2][0]) / s, (m[1][2] + m[2][1]) / s, 0.25 * s, (m[1][0] - m[0][1]) / s]


def sub(a, b):
    return [a[i] - b[i] for i in range(3)]


def cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def normalize(a):
    n = math.sqrt(sum(c * c for c in a))
    return [c / n for c in a]


# -- shapes ------------------------------------------------------------------
def quad(corner, eu, ev):
    """Parallelogram; front side (CCW) faces cross(eu, ev)."""
    p0 = list(corner)
    p1 = [corner[i] + eu[i] for i in range(3)]
    p2 = [corner[i] + eu[i] + ev[i] for i in range(3)]
    p3 = [corner[i] + ev[i] for i in range(3)]
    n = normalize(cross(eu, ev))
    return [p0, p1, p2, p3], [0, 1, 2, 0, 2, 3], [n] * 4


def box(lo, hi, rotate_y=0.0):
    """Axis-aligned box (optionally turned about +Y around its centre), faces outward."""
    c = [(lo[i] + hi[i]) / 2 for i in range(3)]
    pos, idx, nrm = [], [], []
    x0, y0, z0 = lo
    x1, y1, z1 = hi
    faces = [((x0, y0, z1), (x1 - x0, 0, 0), (0, y1 - y0, 0)),   # +z
             ((x1, y0, z0), (x0 - x1, 0, 0), (0, y1 - y0, 0)),   # -z
             ((x1, y0, z1), (0, 0, z0 - z1), (0, y1 - y0, 0)),   # +x
             ((x0, y0, z0), (0, 0, z1 - z0), (0, y1 - y0, 0)),   # -x
             ((x0, y1, z1), (x1 - x0, 0, 0), (0, 0, z0 - z1)),   # +y
             ((x0, y0, z0), (x1 - x0, 0, 0), (0, 0, z1 - z0))]   # -y
    for corner, eu, ev in faces:
        p, i, n = quad(corner, eu, ev)
        base = len(pos)
        pos += p
        nrm += n
        idx += [base + k for k in i]
    if rotate_y:
        cs, sn = math.cos(rotate_y), math.sin(rotate_y)
        def rot(v, centre):
            x, z = v[0] - centre[0], v[2] - centre[2]
            return [centre[0] + cs * x + sn * z, v[1], centre[2] - sn * x + cs * z]
        pos = [rot(p, c) for p in pos]
        nrm = [rot(n, (0, 0, 0)) for n in nrm]
    return pos, idx, nrm


def sphere(centre, radius, rings=32):
    pos, nrm, idx = [], [], []
    seg = 2 * rings
    for r in range(rings + 1):
        th = math.pi * r / rings
        for s in range(seg + 1):
            ph = 2 * math.pi * s / seg
            d = [math.sin(th) * math.cos(ph), math.cos(th), math.sin(th) * math.sin(ph)]
            pos.append([centre[i] + radius * d[i] for i in range(3)])
            nrm.append(d)
    row = seg + 1
    for r in range(rings):
        for s in range(seg):
            a = r * row + s
            b = a + row
            idx += [a, a + 1, b + 1, a, b + 1, b]
    return pos, idx, nrm
