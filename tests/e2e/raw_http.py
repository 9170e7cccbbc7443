"""Raw HTTP over a socket, for the tests that send what no client library
would: slow headers, ambiguous framing, huge headers, unread streams."""
import json
import socket
import time


def connect(server, source="127.0.0.1", timeout=10.0, rcvbuf=None):
    s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    if rcvbuf:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, rcvbuf)
    s.settimeout(timeout)
    s.bind((source, 0))
    s.connect(("127.0.0.1", server.port))
    return s


def read_until_closed(s, timeout=10.0, limit=1 << 20):
    """Everything the server sends until it closes (or `timeout` passes:
    then the second value is False)."""
    out = bytearray()
    deadline = time.time() + timeout
    while time.time() < deadline:
        s.settimeout(max(0.05, deadline - time.time()))
        try:
            chunk = s.recv(65536)
        except socket.timeout:
            break
        except (ConnectionResetError, BrokenPipeError):
            return bytes(out), True
        if not chunk:
            return bytes(out), True
        out += chunk
        if len(out) > limit:
            break
    return bytes(out), False


def send_quietly(s, data):
    """sendall that tolerates the server closing first (it may answer early)."""
    try:
        s.sendall(data)
        return True
    except (BrokenPipeError, ConnectionResetError):
        return False


def status_of(raw):
    """(status, json body or None) of the first answer in `raw`."""
    head, _, body = raw.partition(b"\r\n\r\n")
    if not head.startswith(b"HTTP/1."):
        return None, None
    status = int(head.split(b" ", 2)[1])
    length = None
    for line in head.split(b"\r\n")[1:]:
        name, _, value = line.partition(b":")
        if name.strip().lower() == b"content-length":
            length = int(value.strip())
    if length is not None:
        body = body[:length]
    try:
        return status, json.loads(body.decode())
    except ValueError:
        return status, None


def request(server, text, source="127.0.0.1", timeout=10.0):
    """Sends `text` (bytes), returns (status, json body, raw answer)."""
    s = connect(server, source=source, timeout=timeout)
    try:
        send_quietly(s, text)
        raw, _ = read_until_closed(s, timeout=timeout)
    finally:
        s.close()
    status, body = status_of(raw)
    return status, body, raw
