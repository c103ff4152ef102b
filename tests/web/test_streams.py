"""Streams: errors are JSON (a 4xx before streaming, an error line after), never a cut
connection; long streams do not hold up other requests; the issue's web repros."""

from __future__ import annotations

import json
import socket
import threading
import time

import pytest

from ttvs import pipeline
from ttvs.web import create_app

HELLO = {"text": "你好，世界。", "engine": "silent"}


def _lines(r) -> list[dict]:
    assert r.headers["content-type"].startswith("application/x-ndjson")
    return [json.loads(line) for line in r.text.splitlines() if line.strip()]


def test_arabic_indic_digits_over_the_web(client):
    # the repro: a 500 from /speak, and /speak/stream answered 200 then cut the connection
    for text in ("我有٣个", "我有३个苹果。", "我有๓个。你好。"):
        r = client.post("/api/v1/speak", json={**HELLO, "text": text})
        assert r.status_code == 200, r.text[:300]
        assert r.json()["syllables"][2]["pinyin"] == "san1"
        r = client.post("/api/v1/speak/stream", json={**HELLO, "text": text})
        assert r.status_code == 200
        lines = _lines(r)
        assert lines[-1]["done"] is True and not [x for x in lines if "error" in x]


def test_an_error_in_the_first_chunk_is_json_before_streaming(client, monkeypatch):
    def bug(*a, **k):
        raise ValueError("invalid literal for int() with base 10: '٣'")

    monkeypatch.setattr(pipeline, "speak", bug)
    r = client.post("/api/v1/speak/stream", json={**HELLO, "text": "你好。谢谢。"})
    assert r.status_code == 500 and r.headers["content-type"] == "application/json"
    assert "ValueError" in r.json()["error"] and "literal" not in r.json()["error"]


@pytest.mark.parametrize(
    "exc",
    [ValueError("bad digit"), UnicodeEncodeError("utf-8", "\ud800", 0, 1, "surrogate")],
)
def test_an_error_later_in_a_stream_is_a_json_line_not_a_cut(client, monkeypatch, exc):
    real = pipeline.speak

    def flaky(text, *a, **k):
        if text and text.startswith("谢谢"):
            raise exc
        return real(text, *a, **k)

    monkeypatch.setattr(pipeline, "speak", flaky)
    r = client.post("/api/v1/speak/stream", json={**HELLO, "text": "你好。谢谢。再见。"})
    assert r.status_code == 200
    lines = _lines(r)  # every line is whole JSON: the stream was ended, not cut
    assert lines[0]["index"] == 0 and lines[0]["timeline"]["syllables"]
    assert lines[-1] == {
        "index": 1,
        "error": f"internal error ({type(exc).__name__}); see the server log",
        "status": 500,
    }
    monkeypatch.undo()
    assert client.get("/api/v1/info").status_code == 200  # still serving


def test_profile_repros_are_4xx(client):
    for profile in (
        {"F_a": {"3": 10**400}},  # a 400-digit integer (was a 500)
        '[F_a]\n"3" = ' + "9" * 400 + "\n",  # the same in TOML text
        {"F_a": {"3": 1e308 * 10}},  # inf is not JSON: sent as a huge float
    ):
        body = {**HELLO, "profile": profile}
        try:
            r = client.post("/api/v1/speak", json=body)
        except ValueError:  # the client refuses to send inf: send it as text
            raw = json.dumps(body).replace("Infinity", "1e999")
            r = client.post(
                "/api/v1/speak", content=raw, headers={"content-type": "application/json"}
            )
        assert 400 <= r.status_code < 500, r.text[:300]
        assert "profile" in r.json()["error"]
    deep: dict = {}
    node = deep
    for _ in range(40):
        node["t"] = {}
        node = node["t"]
    r = client.post("/api/v1/speak", json={**HELLO, "profile": deep})
    assert r.status_code == 422 and "nested" in r.json()["error"]
    toml_deep = "x = " + "[" * 40 + "]" * 40 + "\n"
    r = client.post("/api/v1/speak", json={**HELLO, "profile": toml_deep})
    assert r.status_code == 422 and "nested" in r.json()["error"]
    r = client.post("/api/v1/speak", json={**HELLO, "profile": {"F_a": {"3": 300}}})
    assert r.status_code == 200  # an ordinary profile still works


# --------------------------------------------------------------------------------------------
# concurrency: four long cached streams and an /info request on a real server


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def live(tmp_path):
    import uvicorn

    port = _free_port()
    app = create_app(cache_dir=tmp_path / "cache")
    srv = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=port, log_level="warning"))
    th = threading.Thread(target=srv.run, daemon=True)
    th.start()
    for _ in range(400):
        if srv.started:
            break
        time.sleep(0.05)
    assert srv.started
    yield f"http://127.0.0.1:{port}"
    srv.should_exit = True
    th.join(timeout=10)


def test_long_streams_do_not_block_other_requests(live):
    import httpx

    # 20,000 characters (the stream limit) of 1,177 sentences; computed once, then cached
    text = ("我们一起学习普通话，今天天气很好。" * 1200)[:20_000]
    body = {**HELLO, "text": text}
    with httpx.Client(base_url=live, timeout=300) as c:
        warm = c.post("/api/v1/speak/stream", json=body)
        n_lines = len(warm.text.splitlines())
        assert warm.status_code == 200 and n_lines > 1000

    events: list[tuple[str, int]] = []  # in the order they happened
    lock = threading.Lock()
    first_lines = threading.Barrier(5)

    def stream(k: int) -> None:
        with (
            httpx.Client(base_url=live, timeout=300) as c,
            c.stream("POST", "/api/v1/speak/stream", json=body) as r,
        ):
            n = 0
            for _line in r.iter_lines():
                n += 1
                if n == 1:
                    first_lines.wait(60)
            with lock:
                events.append(("stream done", n))

    threads = [threading.Thread(target=stream, args=(k,)) for k in range(4)]
    for t in threads:
        t.start()
    first_lines.wait(120)  # all four streams are under way
    with httpx.Client(base_url=live, timeout=300) as c:
        r = c.get("/api/v1/info")
    with lock:
        events.append(("info done", r.status_code))
    for t in threads:
        t.join(300)
    kinds = [e[0] for e in events]
    assert kinds.count("stream done") == 4 and r.status_code == 200
    assert all(n == n_lines for kind, n in events if kind == "stream done")
    # /info was answered while the four streams were still running
    assert kinds.index("info done") == 0, events
