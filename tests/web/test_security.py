"""Security: unguessable ids, headers on every response, the Host check, slow clients, ports."""

from __future__ import annotations

import asyncio
import hashlib
import hmac
import json
import socket
import subprocess
import sys
import threading
import time

import pytest

from ttvs import pipeline
from ttvs.web import create_app
from ttvs.web.ids import ID_VERSION, Ids
from ttvs.web.security import PAGE_CSP, host_allowed, host_of

HELLO = {"text": "你好，世界。", "engine": "silent"}


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


# --------------------------------------------------------------------------------------------
# ids


def test_ids_are_keyed_not_content_hashes(make_client):
    a, b = make_client(), make_client()
    ra = a.post("/api/v1/speak", json=HELLO).json()
    rb = b.post("/api/v1/speak", json=HELLO).json()
    # the same request on the same server: the same id (the cache works) ...
    assert a.post("/api/v1/speak", json=HELLO).json()["id"] == ra["id"]
    # ... but another server (another secret) gives another id, and no plain hash of the
    # request content is the id: nobody can compute it offline
    assert ra["id"] != rb["id"]
    body = a.app.state.models.speak(**HELLO).key_body()
    for blob in (
        json.dumps(body, sort_keys=True, ensure_ascii=False),
        json.dumps([1, "speak", body], sort_keys=True, ensure_ascii=False),
        json.dumps([ID_VERSION, "speak", body], sort_keys=True, ensure_ascii=False),
        HELLO["text"],
    ):
        for algo in ("sha256", "sha1", "md5", "blake2b"):
            assert hashlib.new(algo, blob.encode()).hexdigest()[:24] != ra["id"]
    # with the secret it is an HMAC-SHA256 (the documented construction)
    secret = b"s" * 32
    c = make_client(secret=secret)
    rc = c.post("/api/v1/speak", json=HELLO).json()
    blob = json.dumps([ID_VERSION, "speak", body], sort_keys=True, ensure_ascii=False).encode()
    mac = hmac.new(secret, f"ttvs:{ID_VERSION}:speak:".encode() + blob, hashlib.sha256)
    assert rc["id"] == mac.hexdigest()[:24]
    # an id of one server is unknown to another
    assert b.get(ra["fap_url"]).status_code == 404


def test_face_ids_are_keyed(make_client, monkeypatch):
    from pathlib import Path

    def fake_fit(photo, output, **kw):
        Path(output).write_text("{}")
        return pipeline.load_face(None)

    monkeypatch.setattr(pipeline, "fit_face", fake_fit)
    import cv2
    import numpy as np

    ok, buf = cv2.imencode(".png", np.full((24, 32, 3), 128, np.uint8))
    data = buf.tobytes()
    ids = []
    for c in (make_client(fit_available=True), make_client(fit_available=True)):
        r = c.post("/api/v1/faces", files={"photo": ("a.png", data, "image/png")})
        assert r.status_code == 201, r.text
        ids.append(r.json()["face_id"])
        again = c.post("/api/v1/faces", files={"photo": ("b.png", data, "image/png")})
        assert again.json()["face_id"] == ids[-1]  # the same photo, the same face
    assert ids[0] != ids[1]
    assert hashlib.sha256(data).hexdigest()[:24] not in ids


def test_ids_unit():
    with pytest.raises(ValueError):
        Ids(b"short")
    ids = Ids()
    assert ids.of("speak", {"a": 1, "b": 2}) == ids.of("speak", {"b": 2, "a": 1})
    assert ids.of("speak", {"a": 1}) != ids.of("video", {"a": 1})


# --------------------------------------------------------------------------------------------
# headers


def _assert_security_headers(r) -> None:
    h = r.headers
    assert h["x-content-type-options"] == "nosniff", (r.request.url, dict(h))
    assert h["referrer-policy"] == "no-referrer"
    assert h["x-frame-options"] == "DENY"
    csp = h["content-security-policy"]
    assert "frame-ancestors 'none'" in csp and "default-src 'none'" in csp


def test_security_headers_on_every_response(client, monkeypatch):
    d = client.post("/api/v1/speak", json=HELLO).json()
    responses = [
        client.get("/"),
        client.get("/docs"),
        client.get("/static/app.js"),
        client.get("/openapi.json"),
        client.get("/api/v1/info"),
        client.get("/api/v1/face"),
        client.get("/api/v1/face/photo"),
        client.get(d["fap_url"]),
        client.post("/api/v1/speak", json=HELLO),
        client.post("/api/v1/speak/stream", json=HELLO),
        client.get("/api/v1/nothing"),  # 404
        client.get("/api/v1/speak"),  # 405
        client.post("/api/v1/speak", json={"text": "你好", "fps": 0}),  # 422
        client.post("/api/v1/speak", content=b"{", headers={"content-type": "application/json"}),
        client.post("/api/v1/speak", content=b"x", headers={"content-type": "text/plain"}),  # 415
    ]
    for r in responses:
        _assert_security_headers(r)
    assert client.get("/").headers["content-security-policy"] == PAGE_CSP
    # script and style only from this server: no inline code, no other origin
    assert "script-src 'self';" in PAGE_CSP and "unsafe" not in PAGE_CSP
    # Swagger UI loads from its CDN: a policy of its own, still not frameable
    sw = client.get("/swagger").headers["content-security-policy"]
    assert "cdn.jsdelivr.net" in sw and "frame-ancestors 'none'" in sw

    def bug(*a, **k):
        raise ZeroDivisionError("internals")

    monkeypatch.setattr(pipeline, "speak", bug)
    r = client.post("/api/v1/speak", json={**HELLO, "text": "谢谢"})
    assert r.status_code == 500
    _assert_security_headers(r)


# --------------------------------------------------------------------------------------------
# Host check


def test_allowed_hosts(make_client):
    c = make_client(allowed_hosts=["ttvs.example.org", "localhost", "*.lan"])
    for host in ("ttvs.example.org", "TTVS.example.org:8443", "localhost:8000", "pi.lan"):
        r = c.get("/api/v1/info", headers={"host": host})
        assert r.status_code == 200, (host, r.text)
    for host in ("evil.example.org", "127.0.0.1:8000", "lan", "ttvs.example.org.evil.com", ""):
        r = c.get("/api/v1/info", headers={"host": host})
        assert r.status_code == 400, host
        assert "not allowed" in r.json()["error"]
        _assert_security_headers(r)
    r = c.post("/api/v1/speak", json=HELLO, headers={"host": "evil.org"})
    assert r.status_code == 400
    # no list: any host (the default)
    assert make_client().get("/api/v1/info", headers={"host": "x.y"}).status_code == 200


def test_host_helpers():
    assert host_of("[::1]:8000") == "::1" and host_of("::1") == "::1"
    assert host_of("Example.ORG") == "example.org"
    assert host_allowed("a.b.lan", ["*.lan"]) and not host_allowed("lan", ["*.lan"])
    assert host_allowed("anything", ["*"])


# --------------------------------------------------------------------------------------------
# slow clients


def test_a_slow_body_gets_408(make_client):
    c = make_client(body_timeout_s=0.3)
    app = c.app
    sent: list[dict] = []

    async def run() -> None:
        parts = [b'{"text": "', "你好".encode()]

        async def receive() -> dict:
            if parts:
                return {"type": "http.request", "body": parts.pop(0), "more_body": True}
            await asyncio.sleep(30)  # the rest never comes
            return {"type": "http.disconnect"}

        async def send(msg: dict) -> None:
            sent.append(msg)

        scope = {
            "type": "http",
            "asgi": {"version": "3.0"},
            "http_version": "1.1",
            "method": "POST",
            "scheme": "http",
            "path": "/api/v1/speak",
            "raw_path": b"/api/v1/speak",
            "query_string": b"",
            "root_path": "",
            "headers": [(b"host", b"testserver"), (b"content-type", b"application/json")],
            "client": ("127.0.0.1", 1),
            "server": ("testserver", 80),
        }
        await asyncio.wait_for(app(scope, receive, send), 20)

    asyncio.run(run())
    start = next(m for m in sent if m["type"] == "http.response.start")
    assert start["status"] == 408
    body = b"".join(m.get("body", b"") for m in sent if m["type"] == "http.response.body")
    assert "did not arrive" in json.loads(body)["error"]
    # streams are not cut by the body deadline: their body arrived long before they end
    r = c.post("/api/v1/speak/stream", json={**HELLO, "text": "你好。" * 40})
    assert r.status_code == 200 and r.text.splitlines()[-1].startswith('{"done":true')


@pytest.fixture
def live_server(tmp_path):
    """uvicorn on a free loopback port with the server's slow-client settings."""
    import uvicorn

    from ttvs.web.timeouts import uvicorn_options

    port = _free_port()
    app = create_app(cache_dir=tmp_path / "cache")
    config = uvicorn.Config(
        app, host="127.0.0.1", port=port, log_level="warning", **uvicorn_options(0.5)
    )
    srv = uvicorn.Server(config)
    th = threading.Thread(target=srv.run, daemon=True)
    th.start()
    for _ in range(400):  # bounded wait for start-up
        if srv.started:
            break
        time.sleep(0.05)
    assert srv.started
    yield port
    srv.should_exit = True
    th.join(timeout=10)


def _closed_by_server(sock: socket.socket) -> bool:
    """Read until the server closes (True) or 15 s pass without it (False)."""
    sock.settimeout(15)
    try:
        while True:
            data = sock.recv(4096)
            if not data:
                return True
    except TimeoutError:
        return False
    except ConnectionResetError:
        return True


def test_a_slow_request_head_is_cut_off(live_server):
    port = live_server
    # a client that sends half a request line and then nothing
    slow = socket.create_connection(("127.0.0.1", port))
    slow.sendall(b"GET /api/v1/info HTTP/1.1\r\nHost: 127")
    # and one that connects and sends nothing at all
    idle = socket.create_connection(("127.0.0.1", port))
    assert _closed_by_server(slow) and _closed_by_server(idle)
    slow.close()
    idle.close()
    # a normal client on a kept-alive connection is served (twice)
    import httpx

    with httpx.Client(base_url=f"http://127.0.0.1:{port}", timeout=30) as c:
        assert c.get("/api/v1/info").status_code == 200
        r = c.get("/api/v1/info")
        assert r.status_code == 200 and "server" not in r.headers
    # a head growing past 16 KiB without ending: 400 from h11, the server keeps serving
    big = socket.create_connection(("127.0.0.1", port))
    big.sendall(b"GET / HTTP/1.1\r\nHost: x\r\nX-Big: " + b"a" * 40_000)
    big.settimeout(15)
    assert big.recv(100).startswith(b"HTTP/1.1 400")
    big.close()
    assert httpx.get(f"http://127.0.0.1:{port}/api/v1/info", timeout=30).status_code == 200


# --------------------------------------------------------------------------------------------
# ports


@pytest.mark.parametrize("port", ["70000", "-1", "65536"])
def test_serve_rejects_a_bad_port(port):
    proc = subprocess.run(
        [sys.executable, "-m", "ttvs.cli", "serve", "--port", port],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "0 to 65535" in lines[0] and "Traceback" not in proc.stderr


def test_serve_function_checks_the_port():
    from ttvs.errors import UsageError
    from ttvs.web import serve

    for port in (70000, -5, True, "80"):
        with pytest.raises(UsageError, match="port"):
            serve(port=port)
