"""The server validates uploads with tessera-validate, a binary without
Embree or OpenImageIO; the workers that render them read them with
`tessera-worker validate`'s code and OpenImageIO. Both must agree on every
file: the same statistics (JSON), the same exit status, the same message
(image decoders word their own failures, so for those only that it is an
image failure). Every scene and probe the tests have, the fuzzers' seeds and
regressions, and the generated image layouts as probes."""
import glob
import os
import shutil
import subprocess

import pytest

BIN = os.environ.get("TESSERA_BIN_DIR", "")
SCENES = os.environ.get("TESSERA_SCENES_DIR", "")
SHARED = os.environ.get("TESSERA_SHARED_DATA", "")
SOURCE = os.environ.get("TESSERA_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
PARITY = os.environ.get("TESSERA_PARITY_IMAGES_DIR", "")
TMP = os.environ.get("TESSERA_TEST_TMP", "/tmp")


def files(*patterns):
    out = []
    for p in patterns:
        out += sorted(glob.glob(p, recursive=True))
    return [f for f in out if os.path.isfile(f)]


def probe_extension(data):
    """server/storage/declared_size.cpp's probeExtension: what the server stores a probe as."""
    if data.startswith(b"#?RADIANCE") or data.startswith(b"#?RGBE"):
        return ".hdr"
    if data.startswith(b"\x76\x2f\x31\x01"):
        return ".exr"
    if data.startswith(b"PF") or data.startswith(b"Pf"):
        return ".pfm"
    return ""


def run(argv):
    p = subprocess.run(argv, capture_output=True, timeout=300)
    lines = [l for l in p.stderr.decode(errors="replace").splitlines() if l.startswith(os.path.basename(argv[0]) + ": ")]
    message = lines[-1].split(": ", 1)[1] if lines else ""
    return p.returncode, p.stdout.decode(), message


def compare(kind, path):
    ours = run([os.path.join(BIN, "tessera-validate"), kind, path])
    theirs = run([os.path.join(BIN, "tessera-worker"), "validate", kind, path])
    assert ours[0] == theirs[0], (path, ours, theirs)
    assert ours[1] == theirs[1], (path, ours, theirs)
    image_failure = ("cannot open image", "cannot decode image", "image too large", "image has no pixels")
    if any(w in theirs[2] for w in image_failure):
        assert any(w in ours[2] for w in image_failure), (path, ours, theirs)
    else:
        assert ours[2] == theirs[2], (path, ours, theirs)
    return ours[0]


def scene_files():
    return files(SCENES + "/*.glb", SCENES + "/*.gltf", SCENES + "/suite/*.gltf", SHARED + "/scenes/**/*.gltf",
                 SHARED + "/scenes/**/*.glb", SOURCE + "/tests/fuzz/corpus/fuzz_gltf_loader/*",
                 SOURCE + "/tests/fuzz/regressions/fuzz_gltf_loader/*")


def probe_files():
    return files(SCENES + "/*.hdr", SCENES + "/*.pfm", SCENES + "/suite/*.hdr", SCENES + "/suite/*.pfm",
                 SHARED + "/probes/*", SOURCE + "/tests/fuzz/corpus/fuzz_probe_reader/*",
                 SOURCE + "/tests/fuzz/regressions/fuzz_probe_reader/*", PARITY + "/*")


def test_scenes_validate_the_same_with_either_binary():
    found = scene_files()
    assert len(found) > 20
    statuses = [compare("scene", f) for f in found]
    assert 0 in statuses and 2 in statuses


def test_probes_validate_the_same_with_either_binary():
    tmp = os.path.join(TMP, "validator-parity")
    shutil.rmtree(tmp, ignore_errors=True)
    os.makedirs(tmp)
    statuses = []
    for i, f in enumerate(probe_files()):
        with open(f, "rb") as fh:
            data = fh.read()
        ext = probe_extension(data)
        if not ext:
            continue  # the server refuses it before any validator runs
        stored = os.path.join(tmp, "%d%s" % (i, ext))
        shutil.copyfile(f, stored)
        statuses.append(compare("probe", stored))
    assert len(statuses) > 50
    assert 0 in statuses and 2 in statuses


def test_a_pfm_header_that_claims_the_largest_image_is_refused_without_allocating_it(tmp_path):
    """Attack: 30 bytes declaring 16384 x 16384 RGB floats (2^28 pixels, the
    most imageSizeProblem allows: 3 GiB). The rows must be in the file before
    the image is allocated, so under a 512 MiB address-space limit the
    validator still answers "truncated" (exit 2). Before the check it zeroed
    the 3 GiB first and, under the limit, died out of memory (exit 1)."""
    import resource

    path = tmp_path / "claims_3_gib.pfm"
    path.write_bytes(b"PF\n16384 16384\n-1.0\n" + b"\0" * 16)
    limit = 512 << 20
    p = subprocess.run([os.path.join(BIN, "tessera-validate"), "probe", str(path)], capture_output=True, timeout=60,
                       preexec_fn=lambda: resource.setrlimit(resource.RLIMIT_AS, (limit, limit)))
    assert p.returncode == 2, p.stderr
    assert b"truncated or corrupt" in p.stderr, p.stderr
