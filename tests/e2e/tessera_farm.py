"""Helpers for the farm-mode tests: a real redis-server (Debian's 7.0) on a
free port with its own --dir, a minimal RESP client to look into the streams,
farm workers (`tessera-worker --server URL --queue redis://...`), and a
counting HTTP proxy to see what workers download.

Everything listens on loopback unless a test passes its own namespace address.
"""
import http.server
import os
import shutil
import signal
import socket
import subprocess
import threading
import time
import urllib.error
import urllib.request

import tessera_e2e as t

REDIS_SERVER = shutil.which("redis-server") or "/usr/bin/redis-server"
REDIS_CLI = shutil.which("redis-cli") or "/usr/bin/redis-cli"

TASKS = "tessera:tasks"
RESULTS = "tessera:results"
TASK_GROUP = "workers"
RESULT_GROUP = "server"

# Jobs for the farm. FARM_SHORT: a couple of hundred small tasks (tile 8).
# FARM_LONG: long enough to break things while it runs (about seven seconds on
# two cores, so a faster machine still leaves several); its last passes are
# long tasks (a second or so), its early ones short.
FARM_SHORT = {"width": 48, "height": 32, "spp": 256, "tile": 8}
FARM_LONG = {"width": 48, "height": 32, "spp": 8192, "tile": 16}


class RespError(Exception):
    pass


class Resp:
    """A blocking RESP2 client for one Redis (enough for XPENDING, XLEN, ...)."""

    def __init__(self, host, port, timeout=5.0):
        self.sock = socket.create_connection((host, port), timeout=timeout)
        self.buf = b""

    def close(self):
        try:
            self.sock.close()
        except OSError:
            pass

    def _line(self):
        while b"\r\n" not in self.buf:
            chunk = self.sock.recv(65536)
            if not chunk:
                raise ConnectionError("Redis closed the connection")
            self.buf += chunk
        line, self.buf = self.buf.split(b"\r\n", 1)
        return line

    def _exact(self, n):
        while len(self.buf) < n + 2:
            chunk = self.sock.recv(65536)
            if not chunk:
                raise ConnectionError("Redis closed the connection")
            self.buf += chunk
        data, self.buf = self.buf[:n], self.buf[n + 2:]
        return data

    def _reply(self):
        line = self._line()
        kind, rest = line[:1], line[1:]
        if kind == b"+":
            return rest.decode()
        if kind == b"-":
            return RespError(rest.decode())
        if kind == b":":
            return int(rest)
        if kind == b"$":
            n = int(rest)
            return None if n < 0 else self._exact(n)
        if kind == b"*":
            n = int(rest)
            return None if n < 0 else [self._reply() for _ in range(n)]
        raise ConnectionError("bad RESP reply %r" % line)

    def command(self, *args):
        out = b"*%d\r\n" % len(args)
        for a in args:
            a = a if isinstance(a, bytes) else str(a).encode()
            out += b"$%d\r\n%s\r\n" % (len(a), a)
        self.sock.sendall(out)
        r = self._reply()
        if isinstance(r, RespError):
            raise r
        return r


class Redis:
    """One redis-server process: own port, own --dir, AOF on (`fsync`: the
    --appendfsync policy; "always" costs a few ms per write on this disk)."""

    def __init__(self, directory, host="127.0.0.1", port=None, prefix=(), fsync="everysec", bind=None):
        """host: where the test reaches it; bind: the addresses it listens on
        (default: host)."""
        self.fsync = fsync
        self.bind = bind or host
        self.dir = directory
        os.makedirs(directory, exist_ok=True)
        self.host = host
        self.port = port
        self.prefix = list(prefix)
        self.proc = None
        self.log_path = os.path.join(directory, "redis.log")

    @property
    def url(self):
        return "redis://%s:%d" % (self.host, self.port)

    def start(self, timeout=20.0):
        for _ in range(5 if self.port is None else 1):
            port = self.port or t.free_port()
            args = self.prefix + [REDIS_SERVER, "--port", str(port), "--bind", self.bind, "--dir", self.dir,
                                  "--appendonly", "yes", "--appendfsync", self.fsync, "--save", "",
                                  "--protected-mode", "no", "--daemonize", "no", "--logfile", self.log_path]
            self.proc = subprocess.Popen(args, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                         stderr=subprocess.DEVNULL)
            deadline = time.time() + timeout
            while time.time() < deadline and self.proc.poll() is None:
                try:
                    c = Resp(self.host, port, timeout=1.0)
                    try:
                        if c.command("PING") == "PONG":
                            self.port = port
                            return self
                    finally:
                        c.close()
                except (OSError, RespError):
                    time.sleep(0.02)
            if self.proc.poll() is None:
                self.kill()
                raise AssertionError("redis-server not answering after %.0f s:\n%s" % (timeout, self.log()))
            if self.port is not None:
                break
        raise AssertionError("redis-server exited (%s):\n%s" % (self.proc.returncode, self.log()))

    def log(self):
        try:
            return t.read_bytes(self.log_path).decode(errors="replace")[-4000:]
        except OSError:
            return ""

    def kill(self):
        """SIGKILL, as a crash would."""
        if self.proc and self.proc.poll() is None:
            self.proc.send_signal(signal.SIGKILL)
            self.proc.wait(timeout=10)

    def stop(self):
        if self.proc and self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.kill()

    def command(self, *args):
        c = Resp(self.host, self.port)
        try:
            return c.command(*args)
        finally:
            c.close()

    def cli(self, *args):
        """redis-cli -h HOST -p PORT ARGS... -> stdout, stripped."""
        p = subprocess.run([REDIS_CLI, "-h", self.host, "-p", str(self.port)] + [str(a) for a in args],
                           capture_output=True, timeout=20)
        assert p.returncode == 0, "redis-cli %s: %s" % (args, p.stderr.decode(errors="replace"))
        return p.stdout.decode().strip()

    def pending(self):
        """Entries of the task stream delivered and not acknowledged: {entry id: consumer}."""
        try:
            rows = self.command("XPENDING", TASKS, TASK_GROUP, "-", "+", "1000")
        except RespError:  # no stream or group (yet)
            return {}
        return {row[0].decode(): row[1].decode() for row in rows or []}

    def held(self, entry, consumer):
        """Seconds since `consumer` last claimed or renewed `entry`, or None when
        it does not hold it, or when a result for it has reached Redis already
        (the server is storing it and will acknowledge the entry any moment)."""
        try:
            rows = self.command("XPENDING", TASKS, TASK_GROUP, entry, entry, "1")
            results = self.command("XRANGE", RESULTS, "-", "+")
        except RespError:
            return None
        if not rows or rows[0][1].decode() != consumer:
            return None
        for _, fields in results or []:
            if entry.encode() in fields[1::2]:
                return None
        return rows[0][2] / 1000.0

    def assert_streams_empty(self, timeout=5.0):
        """Acknowledged entries are deleted: both streams end up empty (XLEN 0)."""
        deadline = time.time() + timeout
        while True:
            lengths = {s: self.cli("XLEN", s) for s in (TASKS, RESULTS)}
            if all(v == "0" for v in lengths.values()):
                return
            assert time.time() < deadline, "streams not trimmed after the job: %s, pending %s" % (
                lengths, self.pending())
            time.sleep(0.05)


class FarmWorker:
    """One `tessera-worker --server URL --queue redis://...` process (no
    --queue when redis_url is None: the worker asks the server)."""

    def __init__(self, worker_id, server_url, redis_url, cache_dir, threads=1, lease=2.0, token_file=None,
                 prefix=(), log_dir=None, extra_args=()):
        self.id = worker_id
        self.server_url = server_url
        self.redis_url = redis_url
        self.cache_dir = cache_dir
        self.threads = threads
        self.lease = lease
        self.token_file = token_file
        self.prefix = list(prefix)
        self.extra_args = list(extra_args)
        self.log_path = os.path.join(log_dir or os.path.dirname(cache_dir.rstrip("/")), "worker-%s.log" % worker_id)
        self.proc = None
        self._logs = []

    def args(self):
        a = [t.WORKER_BIN, "--server", self.server_url] + (["--queue", self.redis_url] if self.redis_url else []) + [
            "--threads", str(self.threads), "--cache", self.cache_dir, "--worker-id", self.id]
        if self.lease is not None:
            a += ["--lease-seconds", str(self.lease)]
        if self.token_file:
            a += ["--token-file", self.token_file]
        return self.prefix + a + self.extra_args

    def start(self):
        path = "%s.%d" % (self.log_path, len(self._logs))
        self._logs.append(path)
        with open(path, "wb") as log:
            self.proc = subprocess.Popen(self.args(), stdin=subprocess.DEVNULL, stdout=log, stderr=subprocess.STDOUT)
        return self

    @property
    def pid(self):
        return self.proc.pid

    def alive(self):
        return self.proc is not None and self.proc.poll() is None

    def signal(self, sig):
        if self.alive():
            self.proc.send_signal(sig)

    def kill(self):
        if self.alive():
            self.proc.send_signal(signal.SIGKILL)  # stopped or not
            self.proc.wait(timeout=10)

    def stop(self, timeout=10.0):
        if self.alive():
            self.proc.send_signal(signal.SIGTERM)
            self.proc.send_signal(signal.SIGCONT)  # a SIGSTOPped one acts on SIGTERM once continued
            try:
                self.proc.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                self.kill()

    def log(self):
        out = []
        for p in self._logs:
            try:
                out.append(t.read_bytes(p).decode(errors="replace")[-3000:])
            except OSError:
                pass
        return "\n".join(out)


def metric(client, name):
    """A metric's value from GET /metrics (None if absent); `name` may carry
    its labels as the server writes them: 'm{outcome="written"}'."""
    for line in client.get("/metrics").body.decode().splitlines():
        if line.startswith(name + " "):
            return float(line.split()[1])
    return None


def wait_for(what, predicate, timeout, interval=0.02):
    deadline = time.time() + timeout
    while True:
        value = predicate()
        if value:
            return value
        if time.time() > deadline:
            raise AssertionError("timed out after %.1f s waiting for %s" % (timeout, what))
        time.sleep(interval)


class CountingProxy:
    """An HTTP proxy on loopback in front of the server that counts the GETs
    (path -> count) it forwards: what workers download, seen from outside."""

    def __init__(self, target_url):
        self.target = target_url.rstrip("/")
        self.counts = {}
        self.lock = threading.Lock()
        proxy = self

        class Handler(http.server.BaseHTTPRequestHandler):
            protocol_version = "HTTP/1.1"

            def log_message(self, *args):  # quiet
                pass

            def do_GET(self):
                with proxy.lock:
                    proxy.counts[self.path] = proxy.counts.get(self.path, 0) + 1
                headers = {k: v for k, v in self.headers.items() if k.lower() in ("authorization", "accept")}
                req = urllib.request.Request(proxy.target + self.path, headers=headers)
                try:
                    with urllib.request.urlopen(req, timeout=30) as r:
                        status, body, ctype = r.status, r.read(), r.headers.get("Content-Type")
                except urllib.error.HTTPError as e:
                    status, body, ctype = e.code, e.read(), e.headers.get("Content-Type")
                self.send_response(status)
                if ctype:
                    self.send_header("Content-Type", ctype)
                self.send_header("Content-Length", str(len(body)))
                self.end_headers()
                self.wfile.write(body)

        self.httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.httpd.daemon_threads = True
        self.url = "http://127.0.0.1:%d" % self.httpd.server_address[1]
        self.thread = threading.Thread(target=self.httpd.serve_forever, daemon=True)
        self.thread.start()

    def gets(self, prefix):
        with self.lock:
            return {p: n for p, n in self.counts.items() if p.startswith(prefix)}

    def close(self):
        self.httpd.shutdown()
        self.httpd.server_close()
