"""Helpers for Tessera's end-to-end tests: a real tessera-server on a free
loopback port, a small urllib client, an SSE reader, EXR/PNG readers and
cached offline reference renders.

Only the standard library, numpy and OpenImageIO (Debian's python3-*).
"""
import base64
import hashlib
import json
import os
import signal
import socket
import struct
import subprocess
import tempfile
import time
import urllib.error
import urllib.request
import uuid

import numpy as np
import OpenImageIO as oiio

BIN_DIR = os.environ.get("TESSERA_BIN_DIR", "")
SCENES_DIR = os.environ.get("TESSERA_SCENES_DIR", "")
TMP_ROOT = os.environ.get("TESSERA_TEST_TMP") or os.path.join(tempfile.gettempdir(), "tessera-e2e")

SERVER_BIN = os.path.join(BIN_DIR, "tessera-server")
WORKER_BIN = os.path.join(BIN_DIR, "tessera-worker")

TERMINAL = ("done", "failed", "canceled")

# A job small enough to render in well under a second, and one that runs long
# enough (with 2 or 1 workers on a slow machine) to act on while it runs.
SMALL = {"width": 32, "height": 24, "spp": 16, "tile": 16}
LONG = {"width": 48, "height": 32, "spp": 128, "tile": 16}


def scene_path(name):
    return os.path.join(SCENES_DIR, name)


def read_bytes(path):
    with open(path, "rb") as f:
        return f.read()


def new_tmp_dir(prefix):
    os.makedirs(TMP_ROOT, exist_ok=True)
    return tempfile.mkdtemp(prefix=prefix + "-", dir=TMP_ROOT)


def free_port():
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def status_mb(pid, field):
    """A /proc/PID/status memory line in MiB: VmRSS (resident now), VmHWM (its peak)."""
    with open("/proc/%d/status" % pid) as f:
        for line in f:
            if line.startswith(field + ":"):
                return int(line.split()[1]) / 1024.0
    raise AssertionError("no %s for pid %d" % (field, pid))


def pid_alive(pid):
    """True while `pid` exists and is not a zombie."""
    try:
        with open("/proc/%d/stat" % pid) as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except (FileNotFoundError, ProcessLookupError, IndexError):
        return False


# ---------------------------------------------------------------- HTTP


class Response:
    def __init__(self, status, headers, body):
        self.status = status
        self.headers = headers
        self.body = body

    def json(self):
        return json.loads(self.body.decode("utf-8"))

    def header(self, name):
        return self.headers.get(name)

    def __repr__(self):
        return "<HTTP %d %r>" % (self.status, self.body[:300])


class Client:
    """Talks to one server. Never raises for HTTP error statuses."""

    def __init__(self, base_url, token=None, timeout=30.0):
        self.base_url = base_url.rstrip("/")
        self.token = token
        self.timeout = timeout

    def url(self, path):
        return self.base_url + path

    def request(self, method, path, body=None, content_type=None, headers=None, token=None, timeout=None):
        h = dict(headers or {})
        tok = self.token if token is None else token
        if tok:
            h["Authorization"] = "Bearer " + tok
        if body is not None:
            # urllib would otherwise send application/x-www-form-urlencoded.
            h["Content-Type"] = content_type or "application/octet-stream"
        req = urllib.request.Request(self.url(path), data=body, method=method, headers=h)
        try:
            with urllib.request.urlopen(req, timeout=timeout or self.timeout) as r:
                return Response(r.status, r.headers, r.read())
        except urllib.error.HTTPError as e:
            return Response(e.code, e.headers, e.read())

    def get(self, path, **kw):
        return self.request("GET", path, **kw)

    def delete(self, path, **kw):
        return self.request("DELETE", path, **kw)

    def post(self, path, body, content_type, **kw):
        return self.request("POST", path, body=body, content_type=content_type, **kw)

    def post_json(self, path, obj, **kw):
        return self.post(path, json.dumps(obj).encode(), "application/json", **kw)

    def get_json(self, path, expect=200):
        r = self.get(path)
        assert r.status == expect, "GET %s: %r" % (path, r)
        return r.json()

    # ---- assets
    def upload_scene(self, data, content_type="model/gltf-binary", expect=201):
        r = self.post("/api/v1/scenes", data, content_type)
        assert r.status == expect, "POST /scenes: %r" % r
        return r.json()

    def upload_scene_multipart(self, files, expect=201):
        body, ctype = multipart(files)
        r = self.post("/api/v1/scenes", body, ctype)
        assert r.status == expect, "POST /scenes (multipart): %r" % r
        return r.json()

    def upload_probe(self, data, expect=201):
        r = self.post("/api/v1/probes", data, "application/octet-stream")
        assert r.status == expect, "POST /probes: %r" % r
        return r.json()

    def scene_id(self, name="cornell.glb"):
        return self.upload_scene(read_bytes(scene_path(name)))["id"]

    # ---- jobs
    def submit(self, spec, expect=201):
        r = self.post_json("/api/v1/jobs", spec)
        assert r.status == expect, "POST /jobs %s: %r" % (spec, r)
        return r.json()

    def job(self, job_id):
        return self.get_json("/api/v1/jobs/" + job_id)

    def wait_job(self, job_id, timeout=120.0, states=TERMINAL):
        deadline = time.time() + timeout
        while True:
            st = self.job(job_id)
            if st["state"] in states:
                return st
            if time.time() > deadline:
                raise AssertionError("job %s still %s after %.0f s: %s" % (job_id, st["state"], timeout, st))
            time.sleep(0.05)

    def wait_samples(self, job_id, at_least, timeout=120.0):
        """Waits until the job has `at_least` samples per pixel and is still running."""
        deadline = time.time() + timeout
        while True:
            st = self.job(job_id)
            if st["samples_done"] >= at_least:
                return st
            assert st["state"] in ("queued", "running"), "job ended before it got %d spp: %s" % (at_least, st)
            if time.time() > deadline:
                raise AssertionError("job %s has %d spp after %.0f s" % (job_id, st["samples_done"], timeout))
            time.sleep(0.005)

    def wait_saved(self, job_id, at_least, timeout=60.0):
        """Waits until the job's checkpoint on disk holds `at_least` spp
        (checkpoints are written behind the film); returns the job status."""
        deadline = time.time() + timeout
        while True:
            st = self.job(job_id)
            if st["samples_saved"] >= at_least:
                return st
            if time.time() > deadline:
                raise AssertionError("no checkpoint of %d spp after %.0f s: %s" % (at_least, timeout, st))
            time.sleep(0.005)

    def exr_bytes(self, job_id):
        r = self.get("/api/v1/jobs/%s/image.exr" % job_id)
        assert r.status == 200, r
        assert r.header("Content-Type") == "image/x-exr", r.header("Content-Type")
        return r.body

    def rgb(self, job_id):
        """The job's current image.exr as float32 RGB (height, width, 3)."""
        return rgb(self.exr_bytes(job_id))

    def workers(self):
        return self.get_json("/api/v1/workers")["workers"]

    def kill_a_busy_worker(self, timeout=30):
        """SIGKILLs a worker that holds a task (found through GET /workers); returns it."""
        victim = None
        deadline = time.time() + timeout
        while victim is None:
            victim = next((w for w in self.workers() if w["alive"] and w["tasks_held"] > 0), None)
            assert time.time() < deadline, "no worker holds a task: %s" % self.workers()
        os.kill(victim["pid"], signal.SIGKILL)
        return victim

    def healthy(self):
        try:
            r = self.get("/healthz", timeout=5)
        except OSError:
            return False
        return r.status == 200 and r.body.strip() == b"ok"


def assert_error(r, status, code=None):
    """A JSON error of CONTRACT "REST API": {"error": {"code", "message"}}."""
    assert r.status == status, "expected HTTP %d, got %r" % (status, r)
    ctype = r.header("Content-Type") or ""
    assert ctype.startswith("application/json"), "error is not JSON: %s %r" % (ctype, r)
    body = r.json()
    assert isinstance(body.get("error"), dict), body
    err = body["error"]
    assert isinstance(err.get("code"), str) and err["code"], body
    assert isinstance(err.get("message"), str) and len(err["message"]) >= 5, body
    if code is not None:
        assert err["code"] == code, body
    return err


def multipart(files):
    """files: [(field, filename, bytes)] -> (body, content type)."""
    boundary = "tessera-" + uuid.uuid4().hex
    out = bytearray()
    for field, filename, data in files:
        out += b"--" + boundary.encode() + b"\r\n"
        out += ('Content-Disposition: form-data; name="%s"; filename="%s"\r\n' % (field, filename)).encode()
        out += b"Content-Type: application/octet-stream\r\n\r\n"
        out += data + b"\r\n"
    out += b"--" + boundary.encode() + b"--\r\n"
    return bytes(out), "multipart/form-data; boundary=" + boundary


def split_gltf(gltf_bytes, bin_name):
    """A self-contained .gltf (one base64 data-URI buffer) -> (.gltf referencing bin_name, .bin bytes)."""
    doc = json.loads(gltf_bytes)
    assert len(doc["buffers"]) == 1
    uri = doc["buffers"][0]["uri"]
    assert uri.startswith("data:")
    blob = base64.b64decode(uri.split(",", 1)[1])
    doc["buffers"][0]["uri"] = bin_name
    return json.dumps(doc).encode(), blob


def gltf_with_buffer_uri(uri):
    doc = json.loads(read_bytes(scene_path("cornell.gltf")))
    doc["buffers"][0]["uri"] = uri
    return json.dumps(doc).encode()


# ---------------------------------------------------------------- SSE


def sse_events(client, job_id, timeout=120.0, read_timeout=10.0, token=None, query="", headers=None, with_ids=False):
    """Reads GET /jobs/{id}/events until the stream ends; returns [(event, data)],
    or [(event, data, id)] with_ids."""
    h = dict(headers or {})
    tok = client.token if token is None else token
    if tok:
        h["Authorization"] = "Bearer " + tok
    req = urllib.request.Request(client.url("/api/v1/jobs/%s/events%s" % (job_id, query)), headers=h)
    events = []
    deadline = time.time() + timeout
    with urllib.request.urlopen(req, timeout=read_timeout) as r:
        assert r.status == 200
        assert r.headers.get("Content-Type", "").startswith("text/event-stream")
        name, data, event_id = None, [], None
        while True:
            assert time.time() < deadline, "SSE stream still open after %.0f s: %s" % (timeout, events)
            line = r.readline()
            if not line:
                break
            line = line.decode("utf-8").rstrip("\r\n")
            if line == "":
                if name is not None or data:
                    event = (name or "message", json.loads("\n".join(data)) if data else None)
                    events.append(event + (event_id,) if with_ids else event)
                name, data, event_id = None, [], None
            elif line.startswith(":"):
                continue
            elif line.startswith("event:"):
                name = line[6:].strip()
            elif line.startswith("id:"):
                event_id = line[3:].strip()
            elif line.startswith("data:"):
                data.append(line[5:].lstrip(" "))
    return events


# ---------------------------------------------------------------- images


def exr_pixels(data):
    """EXR bytes -> float32 array (height, width, channels), channel names."""
    fd, path = tempfile.mkstemp(suffix=".exr", dir=TMP_ROOT if os.path.isdir(TMP_ROOT) else None)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        return exr_file_pixels(path)
    finally:
        os.remove(path)


def exr_file_pixels(path):
    inp = oiio.ImageInput.open(path)
    assert inp is not None, "cannot open EXR %s: %s" % (path, oiio.geterror())
    try:
        spec = inp.spec()
        assert spec.format.basetype == oiio.FLOAT, "EXR is not float32: %s" % spec.format
        pixels = inp.read_image(0, 0, 0, spec.nchannels, oiio.FLOAT)
        assert pixels is not None, oiio.geterror()
        return np.asarray(pixels, dtype=np.float32).reshape(spec.height, spec.width, spec.nchannels), list(
            spec.channelnames)
    finally:
        inp.close()


def rgb(data):
    """The R, G, B channels of EXR bytes as float32 (height, width, 3)."""
    pixels, names = exr_pixels(data)
    idx = [names.index(c) for c in ("R", "G", "B")]
    return pixels[:, :, idx]


def assert_same_bits(a, b, what=""):
    assert a.shape == b.shape, "%s: shapes %s vs %s" % (what, a.shape, b.shape)
    assert a.dtype == np.float32 and b.dtype == np.float32
    if not np.array_equal(a.view(np.uint32), b.view(np.uint32)):
        diff = np.argwhere(a.view(np.uint32) != b.view(np.uint32))
        raise AssertionError("%s: %d of %d values differ, first at %s: %r vs %r" % (
            what, len(diff), a.size, tuple(diff[0]), a[tuple(diff[0])], b[tuple(diff[0])]))


def png_size(data):
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG: %r" % data[:16]
    assert data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


# ---------------------------------------------------------------- offline renders


def _file_digest(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def offline_render(scene, width, height, spp, strategy=None, seed=None, probe=None, extra=()):
    """RGB float32 pixels of `tessera-worker render` with these settings; cached
    on disk (keyed by the worker binary, the inputs and the arguments) so test
    files that share a reference render it once."""
    args = [scene, "--width", str(width), "--height", str(height), "--spp", str(spp)]
    if strategy is not None:
        args += ["--strategy", strategy]
    if seed is not None:
        args += ["--seed", str(seed)]
    if probe is not None:
        args += ["--probe", probe]
    args += list(extra)
    key = hashlib.sha256()
    key.update(_file_digest(WORKER_BIN).encode())
    for path in (scene, probe):
        if path:
            key.update(_file_digest(path).encode())
    key.update(json.dumps(args).encode())
    cache = os.path.join(TMP_ROOT, "e2e-reference")
    os.makedirs(cache, exist_ok=True)
    out = os.path.join(cache, key.hexdigest()[:32] + ".exr")
    if not os.path.exists(out):
        tmp = out + ".%d.tmp.exr" % os.getpid()
        p = subprocess.run([WORKER_BIN, "render"] + args + ["--quiet", "-o", tmp], capture_output=True, timeout=300)
        assert p.returncode == 0, "offline render failed (%d): %s" % (p.returncode, p.stderr.decode(errors="replace"))
        os.replace(tmp, out)
    pixels, names = exr_file_pixels(out)
    return pixels[:, :, [names.index(c) for c in ("R", "G", "B")]]


def reference_for(spec, scene_file, probe_file=None):
    """The offline render that a job spec must match bit for bit."""
    extra = []
    for field, flag in (("light_sampler", "--light-sampler"), ("light_units", "--light-units")):
        if field in spec:
            extra += [flag, spec[field]]
    if "mis_allocation" in spec:
        extra += ["--mis-allocation", spec["mis_allocation"]]
    if "mis_compensation" in spec:
        extra += ["--mis-compensation", "on" if spec["mis_compensation"] else "off"]
    if "target_error" in spec:
        # The same tile size (any multiple of 8 would give the same bits).
        extra += ["--target-error", repr(spec["target_error"]), "--tile", str(spec.get("tile", 32))]
    return offline_render(scene_path(scene_file), spec["width"], spec["height"], spec["spp"],
                          strategy=spec.get("strategy"), seed=spec.get("seed"),
                          probe=scene_path(probe_file) if probe_file else None, extra=extra)


# ---------------------------------------------------------------- the server


class Server:
    """One tessera-server process with its own --data dir and port."""

    def __init__(self, workers=1, data_dir=None, token=None, extra_args=(), name="server", host="127.0.0.1",
                 port=None, prefix=()):
        """host: the --listen address; port: a fixed port (default: a free one);
        prefix: a command the server runs under (e.g. ["ip", "netns", "exec", NS])."""
        self.workers_count = workers
        self.data_dir = data_dir or os.path.join(new_tmp_dir(name), "data")
        self.token = token
        self.extra_args = list(extra_args)
        self.host = host
        self.fixed_port = port
        self.prefix = list(prefix)
        self.proc = None
        self.port = None
        self.log_path = None
        self.known_worker_pids = set()
        self._logs = []

    # The port is free when we pick it; another process could take it before
    # the server binds, so a bind failure is retried on a new port.
    def start(self, timeout=30.0):
        for attempt in range(5 if self.fixed_port is None else 1):
            self.port = self.fixed_port or free_port()
            self.log_path = "%s.%d.log" % (self.data_dir.rstrip("/"), len(self._logs))
            self._logs.append(self.log_path)
            args = self.prefix + [SERVER_BIN, "--listen", "%s:%d" % (self.host, self.port), "--data", self.data_dir,
                                  "--workers", str(self.workers_count)] + self.extra_args
            if self.token:
                token_file = os.path.join(os.path.dirname(self.data_dir), "token")
                with open(token_file, "w") as f:
                    f.write(self.token + "\n")
                args += ["--token-file", token_file]
            log = open(self.log_path, "wb")
            self.proc = subprocess.Popen(args, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
            log.close()
            self.client = Client(self.url, token=self.token)
            deadline = time.time() + timeout
            while time.time() < deadline:
                if self.proc.poll() is not None:
                    break
                if self.client.healthy():
                    self._remember_workers()
                    return self
                time.sleep(0.02)
            if self.proc.poll() is None:
                self.kill()
                raise AssertionError("tessera-server not healthy after %.0f s:\n%s" % (timeout, self.log()))
            if "cannot listen" not in self.log():
                raise AssertionError("tessera-server exited with %d:\n%s" % (self.proc.returncode, self.log()))
        raise AssertionError("tessera-server could not bind a port:\n" + self.log())

    @property
    def url(self):
        return "http://%s:%d" % (self.host, self.port)

    def _remember_workers(self):
        try:
            for w in self.client.workers():
                if w.get("pid"):
                    self.known_worker_pids.add(int(w["pid"]))
        except Exception:  # noqa: BLE001 - only bookkeeping for the clean-up
            pass

    def worker_pids(self, wait_for=None, timeout=20.0):
        """Pids of the alive workers (waits until `wait_for` of them are alive)."""
        deadline = time.time() + timeout
        while True:
            ws = self.client.workers()
            pids = [int(w["pid"]) for w in ws if w["alive"] and w["pid"] > 0]
            self.known_worker_pids.update(pids)
            if wait_for is None or len(pids) >= wait_for:
                return pids
            assert time.time() < deadline, "only %d worker(s) alive: %s" % (len(pids), ws)
            time.sleep(0.05)

    def log(self):
        out = []
        for p in self._logs:
            try:
                out.append(read_bytes(p).decode(errors="replace"))
            except OSError:
                pass
        return "\n".join(out)

    def kill(self):
        """SIGKILL, as a crash would."""
        if self.proc and self.proc.poll() is None:
            self._remember_workers()
            self.proc.send_signal(signal.SIGKILL)
            self.proc.wait(timeout=10)

    def stop(self):
        if self.proc and self.proc.poll() is None:
            self._remember_workers()
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout=15)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout=10)
        self.reap_workers()

    def reap_workers(self, grace=5.0):
        """Workers of a dead server exit by themselves (their pipe closes);
        kill the ones we know of that do not, so no test leaves CPU hogs."""
        deadline = time.time() + grace
        for pid in sorted(self.known_worker_pids):
            while pid_alive(pid) and time.time() < deadline:
                time.sleep(0.05)
            if pid_alive(pid) and _is_tessera_worker(pid):
                try:
                    os.kill(pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass


def _is_tessera_worker(pid):
    try:
        return os.path.basename(os.readlink("/proc/%d/exe" % pid)) == "tessera-worker"
    except OSError:
        return False
