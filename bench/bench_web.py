"""Bounded load test of the web API on loopback: latency, errors and server memory.

Starts ``ttvs serve`` in a child process on a free 127.0.0.1 port, then, for each scenario, sends
a fixed number of ``POST /api/v1/speak`` requests from a fixed number of client threads and prints
the error count, p50/p95 latency, throughput and the server's resident memory (RSS, from
``/proc``) before and after. Traffic goes to 127.0.0.1 only; every loop is bounded in count and
every request in time; the server is stopped at the end.

    .venv/bin/python bench/bench_web.py [--requests 200] [--clients 8] [--quick]
"""

from __future__ import annotations

import argparse
import json
import os
import random
import signal
import socket
import statistics
import subprocess
import sys
import threading
import time
from pathlib import Path

import httpx

ROOT = Path(__file__).resolve().parents[1]
HOST = "127.0.0.1"
# A pool of common characters for distinct (uncached) sentences.
POOL = (
    "我你他她们的是在有不了人这中大为上个国和地到以说时要就出会可也你对生能而子那得于着"
    "下自之年过发后作里用道行所然家种事成方多经么去法学如都同现当没动面起看定天分还进好小"
    "部其些主样理心她本前开但因只从想实日军者意无力它与长把机十民第公此已工使情明性知全三又"
    "关点正业外将两高间由问很最重并物手应战向头文体政美相见被利什二等产或新己制身果加西斯月"
)
SENTENCES = [
    "你好，欢迎学习普通话。",
    "今天天气很好。",
    "我们一起去公园吧！",
    "谢谢你的帮助。",
    "这是一个测试。",
]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind((HOST, 0))
        return s.getsockname()[1]


def rss_mb(pid: int) -> float:
    """Resident set size of process ``pid`` in MiB (Linux /proc)."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    return float("nan")


def start_server(port: int) -> subprocess.Popen:
    code = f"from ttvs.web import serve; serve({HOST!r}, {port})"
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen(
        [sys.executable, "-c", code],
        cwd=ROOT,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    url = f"http://{HOST}:{port}/api/v1/info"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        try:
            if httpx.get(url, timeout=1).status_code == 200:
                return proc
        except httpx.HTTPError:
            time.sleep(0.2)
    proc.kill()
    raise SystemExit("the server did not start within 60 s")


def run_scenario(base: str, bodies: list[dict], clients: int) -> dict:
    """Send every body once, from ``clients`` threads; returns latencies and error counts."""
    lat: list[float] = []
    errors: dict[str, int] = {}
    lock = threading.Lock()
    it = iter(bodies)

    def worker() -> None:
        with httpx.Client(base_url=base, timeout=60) as c:
            while True:
                with lock:
                    body = next(it, None)
                if body is None:
                    return
                t0 = time.perf_counter()
                try:
                    r = c.post("/api/v1/speak", json=body)
                    ok = r.status_code == 200
                    key = str(r.status_code)
                except httpx.HTTPError as exc:
                    ok, key = False, type(exc).__name__
                dt = time.perf_counter() - t0
                with lock:
                    lat.append(dt)
                    if not ok:
                        errors[key] = errors.get(key, 0) + 1

    t0 = time.perf_counter()
    ths = [threading.Thread(target=worker) for _ in range(clients)]
    for t in ths:
        t.start()
    for t in ths:
        t.join()
    wall = time.perf_counter() - t0
    lat.sort()
    q = statistics.quantiles(lat, n=100) if len(lat) > 1 else lat * 99
    return {
        "n": len(lat),
        "errors": errors,
        "p50_ms": 1000 * q[49],
        "p95_ms": 1000 * q[94],
        "max_ms": 1000 * lat[-1],
        "rps": len(lat) / wall,
        "wall_s": wall,
    }


def first_chunk_s(base: str, text: str, engine: str) -> tuple[float, float, int]:
    """(seconds to the first NDJSON line, to the last, number of chunks) of /speak/stream."""
    t0 = time.perf_counter()
    first = None
    n = 0
    with httpx.stream(
        "POST", base + "/api/v1/speak/stream", json={"text": text, "engine": engine}, timeout=120
    ) as r:
        for line in r.iter_lines():
            if not line.strip():
                continue
            if first is None:
                first = time.perf_counter() - t0
            doc = json.loads(line)
            if doc.get("done"):
                break
            if "error" in doc:
                raise SystemExit(f"stream error: {doc}")
            n += 1
    return first or float("nan"), time.perf_counter() - t0, n


def info_while_streaming(base: str, streams: int = 4, probes: int = 20) -> dict:
    """/info latency alone, then while ``streams`` clients read a cached 20,000-character
    stream (silent engine); the streams' wall time too."""
    text = ("我们一起学习普通话，今天天气很好。" * 1200)[:20_000]
    body = {"text": text, "engine": "silent"}
    with httpx.Client(base_url=base, timeout=600) as c:
        c.post("/api/v1/speak/stream", json=body)  # compute once: the streams below are cached
        alone = []
        for _ in range(probes):
            t0 = time.perf_counter()
            c.get("/api/v1/info")
            alone.append(time.perf_counter() - t0)
    started = threading.Barrier(streams + 1)
    walls: list[float] = []

    def reader() -> None:
        t0 = time.perf_counter()
        with (
            httpx.Client(base_url=base, timeout=600) as c,
            c.stream("POST", "/api/v1/speak/stream", json=body) as r,
        ):
            first = True
            for _line in r.iter_lines():
                if first:
                    started.wait(60)
                    first = False
        walls.append(time.perf_counter() - t0)

    ths = [threading.Thread(target=reader) for _ in range(streams)]
    for t in ths:
        t.start()
    started.wait(120)
    during = []
    with httpx.Client(base_url=base, timeout=600) as c:
        for _ in range(probes):
            if len(walls) == streams:
                break
            t0 = time.perf_counter()
            c.get("/api/v1/info")
            during.append(time.perf_counter() - t0)
    for t in ths:
        t.join()
    return {
        "alone_p50_ms": 1000 * statistics.median(alone),
        "during_p50_ms": 1000 * statistics.median(during) if during else float("nan"),
        "during_max_ms": 1000 * max(during) if during else float("nan"),
        "n_during": len(during),
        "stream_s": max(walls),
    }


def distinct_texts(n: int, seed: int) -> list[str]:
    rng = random.Random(seed)
    return ["".join(rng.choice(POOL) for _ in range(rng.randint(8, 16))) + "。" for _ in range(n)]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--requests", type=int, default=200, help="requests per scenario")
    ap.add_argument("--clients", type=int, default=8, help="concurrent client threads")
    ap.add_argument("--quick", action="store_true", help="60 requests, skip uncached fastspeech2")
    args = ap.parse_args(argv)
    n = 60 if args.quick else max(1, min(args.requests, 1000))
    clients = max(1, min(args.clients, 32))
    port = _free_port()
    proc = start_server(port)
    base = f"http://{HOST}:{port}"
    try:
        rss0 = rss_mb(proc.pid)
        print(
            f"server pid {proc.pid} on {base}; RSS at start {rss0:.0f} MiB; "
            f"{n} requests x {clients} clients per scenario"
        )
        scenarios = [
            (
                "silent, cached (5 texts)",
                [{"text": SENTENCES[i % 5], "engine": "silent"} for i in range(n)],
            ),
            ("silent, uncached", [{"text": t, "engine": "silent"} for t in distinct_texts(n, 1)]),
            ("fastspeech2, cached (5 texts)", [{"text": SENTENCES[i % 5]} for i in range(n)]),
        ]
        if not args.quick:
            scenarios.append(("fastspeech2, uncached", [{"text": t} for t in distinct_texts(n, 2)]))
        scenarios.append(
            (
                "silent, uncached (again)",
                [{"text": t, "engine": "silent"} for t in distinct_texts(n, 3)],
            )
        )
        scenarios.append(("silent, cached (again)", scenarios[0][1]))
        print(
            f"{'scenario':32s} {'n':>4s} {'errors':>7s} {'p50 ms':>8s} {'p95 ms':>8s} "
            f"{'max ms':>8s} {'req/s':>7s} {'RSS MiB before->after':>22s}"
        )
        total_errors = 0
        for name, bodies in scenarios:
            before = rss_mb(proc.pid)
            res = run_scenario(base, bodies, clients)
            after = rss_mb(proc.pid)
            errs = sum(res["errors"].values())
            total_errors += errs
            detail = "" if not errs else " " + json.dumps(res["errors"])
            print(
                f"{name:32s} {res['n']:4d} {errs:7d} {res['p50_ms']:8.1f} {res['p95_ms']:8.1f} "
                f"{res['max_ms']:8.1f} {res['rps']:7.1f} {before:10.0f} -> {after:6.0f}{detail}"
            )
        long_text = "".join(distinct_texts(16, 4))  # ~16 sentences, none cached
        first, last, chunks = first_chunk_s(base, long_text, "fastspeech2")
        print(
            f"stream, fastspeech2, {len(long_text)} chars: first chunk after {first:.2f} s, "
            f"all {chunks} chunks after {last:.2f} s"
        )
        inf = info_while_streaming(base)
        print(
            f"/info alone p50 {inf['alone_p50_ms']:.1f} ms; while 4 clients stream a cached "
            f"20,000-character text: p50 {inf['during_p50_ms']:.1f} ms, max "
            f"{inf['during_max_ms']:.1f} ms ({inf['n_during']} probes; streams took "
            f"{inf['stream_s']:.1f} s)"
        )
        n_long = 6 if args.quick else 30
        before = rss_mb(proc.pid)
        long_bodies = [
            {"text": "".join(distinct_texts(160, 100 + k))[:2000], "engine": "silent"}
            for k in range(n_long)
        ]
        res = run_scenario(base, long_bodies, 2)
        total_errors += sum(res["errors"].values())
        print(
            f"{n_long} distinct 2,000-character texts (silent): p50 {res['p50_ms'] / 1000:.1f} s; "
            f"RSS {before:.0f} -> {rss_mb(proc.pid):.0f} MiB (memory budget 256 MiB)"
        )
        rss1 = rss_mb(proc.pid)
        print(f"RSS at end {rss1:.0f} MiB (start {rss0:.0f}); errors in all: {total_errors}")
        return 1 if total_errors else 0
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            proc.kill()


if __name__ == "__main__":
    sys.exit(main())
