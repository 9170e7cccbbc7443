"""Content ids as the server derives them (proto/content_id.h): the hex
SHA-256 of a file's bytes, or for a scene of several files the SHA-256 of
(name, NUL, decimal size, NUL, bytes) over the files sorted by name."""
import hashlib


def content_id(files):
    """files: [(name, bytes)]."""
    h = hashlib.sha256()
    ordered = sorted(files, key=lambda f: f[0].encode("utf-8"))
    for name, data in ordered:
        if len(ordered) > 1:
            h.update(name.encode("utf-8") + b"\0" + str(len(data)).encode() + b"\0")
        h.update(data)
    return h.hexdigest()
