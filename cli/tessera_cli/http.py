"""A small HTTP client for the Tessera API: the server URL, the bearer token,
JSON errors turned into ApiError."""
import json
import os
import urllib.error
import urllib.parse
import urllib.request

DEFAULT_SERVER = "http://127.0.0.1:8080"
API = "/api/v1"


class ApiError(Exception):
    """An error answer ({"error": {"code", "message"}}) or no answer at all."""

    def __init__(self, status, code, message):
        super().__init__("%s (HTTP %s %s)" % (message, status, code) if status else message)
        self.status = status
        self.code = code


def read_token(token_file=None):
    """--token-file FILE, else $TESSERA_TOKEN, else none. The file has the
    format of the server's and the worker's (proto/token_file.h): a token a
    line, maybe a scope after it, `#` comments; the first token is used."""
    if token_file:
        try:
            with open(token_file, encoding="utf-8") as f:
                text = f.read()
        except OSError as e:
            raise ApiError(None, "token", "cannot read the token file %s: %s" % (token_file, e.strerror)) from None
        for line in text.splitlines():
            words = line.split("#", 1)[0].split()
            if words:
                return words[0]
        raise ApiError(None, "token", "the token file %s holds no token" % token_file)
    return os.environ.get("TESSERA_TOKEN", "").strip() or None


class Client:
    def __init__(self, server=None, token=None, timeout=60.0):
        self.server = (server or os.environ.get("TESSERA_SERVER") or DEFAULT_SERVER).rstrip("/")
        self.token = token
        self.timeout = timeout

    def url(self, path):
        return self.server + API + path

    def headers(self, extra=None):
        h = dict(extra or {})
        if self.token:
            h["Authorization"] = "Bearer " + self.token
        return h

    def open(self, method, path, body=None, content_type=None, headers=None, timeout=None):
        """The raw response (the caller closes it); raises ApiError for error statuses."""
        h = self.headers(headers)
        if body is not None:
            h["Content-Type"] = content_type or "application/octet-stream"
        req = urllib.request.Request(self.url(path), data=body, method=method, headers=h)
        try:
            return urllib.request.urlopen(req, timeout=timeout or self.timeout)
        except urllib.error.HTTPError as e:
            raise error_of(e) from None
        except urllib.error.URLError as e:
            raise ApiError(None, "unreachable", "cannot reach %s: %s" % (self.server, e.reason)) from None
        except OSError as e:
            raise ApiError(None, "unreachable", "cannot reach %s: %s" % (self.server, e)) from None

    def bytes(self, method, path, **kw):
        with self.open(method, path, **kw) as r:
            return r.read()

    def json(self, method, path, obj=None, **kw):
        if obj is not None:
            kw.update(body=json.dumps(obj).encode(), content_type="application/json")
        data = self.bytes(method, path, **kw)
        return json.loads(data.decode("utf-8")) if data else None

    def exists(self, path):
        """True for 200, False for 404; other errors raise."""
        try:
            self.bytes("GET", path)
            return True
        except ApiError as e:
            if e.status == 404:
                return False
            raise


def error_of(http_error):
    body = http_error.read()
    try:
        err = json.loads(body.decode("utf-8"))["error"]
        return ApiError(http_error.code, err.get("code", "error"), err.get("message", ""))
    except (ValueError, KeyError, TypeError, UnicodeDecodeError):
        text = body.decode("utf-8", "replace").strip()[:200]
        return ApiError(http_error.code, "error", text or http_error.reason)


def quote(segment):
    return urllib.parse.quote(segment, safe="")
