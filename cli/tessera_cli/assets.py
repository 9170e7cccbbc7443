"""Scenes and probes: what a file is made of, its content id, and an upload
only when the server does not have that id yet."""
import json
import os
import re
import urllib.parse
import uuid

from .content_id import content_id
from .http import ApiError

ID = re.compile(r"^[0-9a-f]{64}$")


def scene_files(path):
    """[(name, bytes)] of a scene: a .glb alone, a .gltf and the files its
    buffers and images name (data: URIs need none)."""
    with open(path, "rb") as f:
        main = f.read()
    files = [(os.path.basename(path), main)]
    if not path.lower().endswith(".gltf"):
        return files
    try:
        doc = json.loads(main.decode("utf-8"))
    except (ValueError, UnicodeDecodeError) as e:
        raise ApiError(None, "scene", "%s is not a JSON glTF: %s" % (path, e)) from None
    folder = os.path.dirname(os.path.abspath(path))
    names = []
    for item in list(doc.get("buffers", [])) + list(doc.get("images", [])):
        uri = item.get("uri") if isinstance(item, dict) else None
        if not uri or uri.startswith("data:"):
            continue
        name = urllib.parse.unquote(uri)
        if "/" in name or "\\" in name or name.startswith("."):
            raise ApiError(None, "scene", "%s names %r: the server takes files beside the .gltf only" % (path, uri))
        if name not in names:
            names.append(name)
    for name in names:
        try:
            with open(os.path.join(folder, name), "rb") as f:
                files.append((name, f.read()))
        except OSError as e:
            raise ApiError(None, "scene", "%s names %s, which cannot be read: %s" % (path, name, e.strerror)) from None
    return files


def multipart(files):
    boundary = "tessera-" + uuid.uuid4().hex
    out = bytearray()
    for i, (name, data) in enumerate(files):
        out += b"--" + boundary.encode() + b"\r\n"
        out += ('Content-Disposition: form-data; name="file%d"; filename="%s"\r\n' % (i, name)).encode("utf-8")
        out += b"Content-Type: application/octet-stream\r\n\r\n" + data + b"\r\n"
    out += b"--" + boundary.encode() + b"--\r\n"
    return bytes(out), "multipart/form-data; boundary=" + boundary


def ensure_scene(client, path, say):
    """The id of the scene at `path` (or `path` itself, an id the server has),
    uploading it only if the server lacks it."""
    if not os.path.exists(path) and ID.match(path):
        if not client.exists("/scenes/" + path):
            raise ApiError(404, "not_found", "the server has no scene %s" % path)
        return path
    files = scene_files(path)
    sid = content_id(files)
    if client.exists("/scenes/" + sid):
        say("scene %s: already on the server" % sid[:12])
        return sid
    if len(files) > 1:
        body, ctype = multipart(files)
    else:
        body, ctype = files[0][1], "model/gltf-binary" if files[0][1][:4] == b"glTF" else "model/gltf+json"
    info = client.json("POST", "/scenes", body=body, content_type=ctype)
    say("scene %s: uploaded (%d triangles, %d emitters, %d cameras)" % (
        info["id"][:12], info["triangles"], info["emitters"], info["cameras"]))
    for w in info.get("warnings", []):
        say("  warning: " + w)
    return info["id"]


def ensure_probe(client, path, say):
    if not os.path.exists(path) and ID.match(path):
        if not client.exists("/probes/" + path):
            raise ApiError(404, "not_found", "the server has no probe %s" % path)
        return path
    with open(path, "rb") as f:
        data = f.read()
    pid = content_id([(os.path.basename(path), data)])
    if client.exists("/probes/" + pid):
        say("probe %s: already on the server" % pid[:12])
        return pid
    info = client.json("POST", "/probes", body=data, content_type="application/octet-stream")
    say("probe %s: uploaded (%dx%d %s)" % (info["id"][:12], info["width"], info["height"], info["mapping"]))
    return info["id"]
