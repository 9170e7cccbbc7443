"""Issue 16, item 1: the event-driven HTTP layer holds under slow, huge and
ambiguous requests (README "Service", HTTP limits). Each test is an attack
that the thread-per-connection server of before failed: it ran out of
threads, buffered unbounded headers, answered multi-range requests with the
body many times over, and took ambiguous framing."""
import os
import socket
import threading
import time

import tessera_e2e as t
from tessera_e2e import assert_error
import raw_http


def rss_mb(pid):
    with open("/proc/%d/status" % pid) as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    raise AssertionError("no VmRSS")


def threads_of(pid):
    with open("/proc/%d/status" % pid) as f:
        for line in f:
            if line.startswith("Threads:"):
                return int(line.split()[1])
    raise AssertionError("no Threads")


def metric(client, name):
    text = client.get("/metrics").body.decode()
    for line in text.splitlines():
        if line.startswith(name + " "):
            return float(line.split()[-1])
    raise AssertionError("no metric %s in /metrics" % name)


class SlowClients:
    """`count` connections that send a request's headers one line at a time, slowly."""

    def __init__(self, server, count, interval=0.5):
        self.socks = [raw_http.connect(server) for _ in range(count)]
        for s in self.socks:
            s.sendall(b"GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\n")
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._drip, args=(interval,), daemon=True)
        self.thread.start()

    def _drip(self, interval):
        n = 0
        while not self.stop.wait(interval):
            n += 1
            for s in self.socks:
                raw_http.send_quietly(s, b"X-Slow-%d: 1\r\n" % n)

    def close(self):
        self.stop.set()
        self.thread.join(5)
        for s in self.socks:
            s.close()


def test_slow_clients_do_not_stop_the_service(start_server):
    # 64 clients sending a header line every few seconds held all 64 threads
    # of the old server: /healthz and every request waited for as long as
    # they held on. Here 150 of them cost 150 sockets.
    s = start_server(workers=0)
    c = s.client
    slow = SlowClients(s, 150)
    try:
        time.sleep(1.0)
        for _ in range(5):
            assert c.get("/healthz", timeout=5).status == 200
            assert c.get("/api/v1/jobs", timeout=5).status == 200
    finally:
        slow.close()


def test_a_client_too_slow_with_its_headers_is_dropped(start_server):
    s = start_server(workers=0, extra_args=["--header-timeout-ms", "300", "--idle-timeout-ms", "500"])
    sock = raw_http.connect(s)
    sock.sendall(b"GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\n")  # and never the end of the headers
    raw, closed = raw_http.read_until_closed(sock, timeout=10)
    assert closed, "the server kept a client whose headers never ended"
    status, body = raw_http.status_of(raw)
    assert status == 408 and body["error"]["code"] == "timeout", raw
    # A connection that never sends a byte goes too, after --idle-timeout-ms.
    idle = raw_http.connect(s)
    raw, closed = raw_http.read_until_closed(idle, timeout=10)
    assert closed and raw == b"", raw
    assert metric(s.client, 'tessera_http_dropped_total{reason="slow"}') >= 1


def test_header_count_and_size_are_limited_before_anything_else(start_server):
    s = start_server(workers=0, token="e2e-secret-token-0123456789abcdef")
    many = b"GET /api/v1/jobs HTTP/1.1\r\nHost: 127.0.0.1\r\n" + b"".join(
        b"X-H%d: v\r\n" % i for i in range(200)) + b"Connection: close\r\n\r\n"
    status, body, raw = raw_http.request(s, many)
    assert status == 431 and body["error"]["code"] == "headers_too_large", raw[:300]
    assert "100" in body["error"]["message"]

    # 64 MB of headers, no token: read and dropped as they come, not held.
    before = rss_mb(s.proc.pid)
    sock = raw_http.connect(s, timeout=30)
    raw_http.send_quietly(sock, b"GET /api/v1/jobs HTTP/1.1\r\nHost: 127.0.0.1\r\n")
    line = b"X-Big: " + b"a" * 8000 + b"\r\n"
    for _ in range(8192):
        if not raw_http.send_quietly(sock, line):
            break
    raw, _ = raw_http.read_until_closed(sock, timeout=10)
    sock.close()
    status, body = raw_http.status_of(raw)
    assert status == 431, raw[:300]
    assert rss_mb(s.proc.pid) < before + 32, "the server held the headers: %.0f MB -> %.0f MB" % (
        before, rss_mb(s.proc.pid))
    assert s.client.healthy()


def test_a_list_of_ranges_is_answered_with_the_body_once(client):
    data = t.read_bytes(t.scene_path("sky.hdr"))
    probe = client.upload_probe(data)["id"]
    path = "/api/v1/probes/%s/data" % probe
    many = "bytes=" + ",".join(["0-"] * 1000)
    r = client.get(path, headers={"Range": many})
    assert r.status == 200 and r.body == data, (r.status, len(r.body), len(data))
    one = client.get(path, headers={"Range": "bytes=10-109"})
    assert one.status == 206 and one.body == data[10:110], (one.status, len(one.body))
    assert one.header("Content-Range") == "bytes 10-109/%d" % len(data)
    tail = client.get(path, headers={"Range": "bytes=-5"})
    assert tail.status == 206 and tail.body == data[-5:]
    assert_error(client.get(path, headers={"Range": "bytes=%d-" % (len(data) + 10)}), 416)


def test_ambiguous_framing_is_refused(server):
    glb = t.read_bytes(t.scene_path("cornell.glb"))
    head = b"POST /api/v1/scenes HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: model/gltf-binary\r\nConnection: close\r\n"
    chunked = b"%x\r\n" % len(glb) + glb + b"\r\n0\r\n\r\n"
    cases = {
        "content-length and chunked": head + b"Content-Length: %d\r\nTransfer-Encoding: chunked\r\n\r\n" % len(chunked) + chunked,
        "chunked and content-length": head + b"Transfer-Encoding: chunked\r\nContent-Length: %d\r\n\r\n" % len(glb) + chunked,
        "two lengths": head + b"Content-Length: %d\r\nContent-Length: 5\r\n\r\n" % len(glb) + glb,
        "gzip then length": head + b"Transfer-Encoding: gzip\r\nContent-Length: %d\r\n\r\n" % len(glb) + glb,
        "gzip alone": head + b"Transfer-Encoding: gzip\r\n\r\n" + glb,
    }
    for name, text in cases.items():
        status, body, raw = raw_http.request(server, text)
        assert status == 400, "%s: %r" % (name, raw[:300])
        assert body["error"]["code"] == "bad_request" and body["error"]["message"], (name, body)
    assert os.listdir(os.path.join(server.data_dir, "scenes")) == [], "an ambiguous request stored a scene"
    # Plain chunked framing is fine.
    status, body, raw = raw_http.request(server, head + b"Transfer-Encoding: chunked\r\n\r\n" + chunked)
    assert status == 201, raw[:300]


def test_connections_are_limited_per_client_address(start_server):
    s = start_server(workers=0, extra_args=["--max-connections-per-client", "8"])
    held = [raw_http.connect(s) for _ in range(8)]
    try:
        time.sleep(0.2)
        status, body, raw = raw_http.request(s, b"GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n")
        assert status == 503 and "connections" in body["error"]["message"], raw[:300]
        # Another address is not held back by this one.
        status, _, raw = raw_http.request(s, b"GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n",
                                          source="127.0.0.2")
        assert status == 200, raw[:300]
    finally:
        for h in held:
            h.close()
    deadline = time.time() + 10
    while s.client.get("/healthz").status != 200:
        assert time.time() < deadline, "closed connections were not given back"
        time.sleep(0.05)


def open_stream(server, job, source="127.0.0.1", rcvbuf=None):
    sock = raw_http.connect(server, source=source, rcvbuf=rcvbuf)
    sock.sendall(b"GET /api/v1/jobs/%s/events HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n" % job.encode())
    return sock


def first_status(sock):
    data = b""
    while b"\r\n" not in data:
        chunk = sock.recv(4096)
        assert chunk, "closed before an answer"
        data += chunk
    return int(data.split(b" ", 2)[1])


def test_event_streams_cost_no_thread_and_one_client_cannot_take_them_all(start_server):
    s = start_server(workers=0, extra_args=["--max-event-streams-per-client", "300",
                                                 "--max-connections-per-client", "400"])
    c = s.client
    job = c.submit(dict(scene=c.scene_id(), **t.SMALL))["id"]  # stays queued: its streams stay open
    threads_before = threads_of(s.proc.pid)
    streams = [open_stream(s, job) for _ in range(300)]
    try:
        assert all(first_status(x) == 200 for x in streams)
        assert threads_of(s.proc.pid) <= threads_before + 2, "event streams took threads"
        assert metric(c, "tessera_http_event_streams") == 300
        assert c.healthy() and c.job(job)["state"] == "queued"
        # This address has used its share; another still gets a stream.
        extra = open_stream(s, job)
        assert first_status(extra) == 503
        extra.close()
        other = open_stream(s, job, source="127.0.0.2")
        assert first_status(other) == 200
        other.close()
    finally:
        for x in streams:
            x.close()
    deadline = time.time() + 10
    while metric(c, "tessera_http_event_streams") != 0:
        assert time.time() < deadline, "closed streams were not released"
        time.sleep(0.05)


def test_a_stream_whose_client_does_not_read_is_dropped(start_server):
    # A keep-alive line every millisecond fills what the client does not read.
    s = start_server(workers=0, extra_args=["--stream-buffer-kb", "8", "--event-keepalive-ms", "1"])
    c = s.client
    job = c.submit(dict(scene=c.scene_id(), **t.SMALL))["id"]
    sock = open_stream(s, job, rcvbuf=4096)
    try:
        deadline = time.time() + 30
        while metric(c, 'tessera_http_dropped_total{reason="stream_unread"}') < 1:
            assert time.time() < deadline, "a stream nobody reads was kept"
            time.sleep(0.1)
        assert metric(c, "tessera_http_event_streams") == 0
        # What was sent is there to read, then the end.
        _, closed = raw_http.read_until_closed(sock, timeout=10, limit=64 << 20)
        assert closed, "the dropped stream's connection is still open"
    finally:
        sock.close()
    # A client that reads keeps its stream.
    reader = open_stream(s, job)
    assert first_status(reader) == 200
    reader.settimeout(1)
    got = 0
    t0 = time.time()
    while time.time() - t0 < 1.5:
        try:
            got += len(reader.recv(65536))
        except socket.timeout:
            break
    assert got > 0 and metric(c, "tessera_http_event_streams") == 1
    reader.close()
