"""``ttvs batch`` throughput: video minutes per core-hour and per-job overhead.

Runs the same jobs (short lesson sentences, neural voice, MP4 at 512 px plus .fap and timeline
JSON) with 1 and 2 local workers and, when the ``[ray]`` extra is installed, on a local Ray
cluster of 2 CPUs. Prints, for each: wall time, video minutes per core-hour (video seconds / 60
over wall hours x cores used), the speed-up over one worker, and the per-job overhead (wall time
of a batch of tiny ``.fap``-only jobs on the silent engine, per job). Aim on the 2-core machine:
2 workers at least 1.6x one.

    .venv/bin/python bench/bench_batch.py [N_JOBS]
"""

from __future__ import annotations

import importlib.util
import json
import sys
import tempfile
import time
from pathlib import Path

from ttvs import batch

SENTENCES = [
    "你好，欢迎学习普通话。",
    "今天天气很好，我们一起去公园散步吧。",
    "请把那本红色的书放在桌子上。",
    "北京是中国的首都，也是一座历史悠久的城市。",
    "我每天早上七点起床，然后去学校上课。",
    "周末我们常常和朋友一起去看电影。",
]


def write_jobs(path: Path, n: int, *, tiny: bool = False) -> Path:
    rows = []
    for k in range(n):
        text = SENTENCES[k % len(SENTENCES)]
        if tiny:
            rows.append({"id": f"t{k}", "text": text, "outputs": ["fap"], "engine": "silent"})
        else:
            rows.append({"id": f"j{k}", "text": text, "outputs": ["mp4", "fap", "json"],
                         "seed": k})  # fmt: skip
    path.write_text("".join(json.dumps(r, ensure_ascii=False) + "\n" for r in rows), "utf-8")
    return path


def video_seconds(out: Path) -> float:
    total = 0.0
    for p in out.glob("*.json"):
        if p.name != batch.RESULTS:
            total += float(json.loads(p.read_text(encoding="utf-8"))["duration_s"])
    return total


def run(label: str, jobs: Path, workers: int, ray: str | None, cores: int) -> float:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "out"
        t0 = time.perf_counter()
        s = batch.batch(jobs, out, workers=workers, ray=ray, progress=False)
        wall = time.perf_counter() - t0
        assert s.failed == 0, s.results
        vid = video_seconds(out)
    per_core_hour = (vid / 60.0) / (wall / 3600.0 * cores)
    print(f"  {label:22s} wall {wall:6.1f} s   {vid:5.1f} s of video   "
          f"{per_core_hour:6.1f} video min per core-hour")  # fmt: skip
    return wall


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 12
    with tempfile.TemporaryDirectory() as tmp:
        jobs = write_jobs(Path(tmp) / "jobs.jsonl", n)
        tiny = write_jobs(Path(tmp) / "tiny.jsonl", 40, tiny=True)
        print(f"{n} jobs (MP4 512 px + .fap + JSON, neural voice), walls include worker start-up:")
        one = run("1 local worker", jobs, 1, None, 1)
        two = run("2 local workers", jobs, 2, None, 2)
        print(f"  speed-up of 2 workers over 1: {one / two:.2f}x (aim >= 1.6)")
        if importlib.util.find_spec("ray") is not None:
            ray_wall = run("Ray, 2 CPUs (local)", jobs, 2, "local", 2)
            print(f"  Ray over 1 local worker: {one / ray_wall:.2f}x")
        else:
            print("  Ray: not installed (pip install 'ttvs[ray]')")
        with tempfile.TemporaryDirectory() as t2:
            t0 = time.perf_counter()
            batch.batch(tiny, Path(t2) / "o", workers=1, progress=False)
            wall = time.perf_counter() - t0
        print(f"per-job overhead (40 tiny silent .fap jobs, 1 worker, start-up included): "
              f"{1000 * wall / 40:.0f} ms per job")  # fmt: skip


if __name__ == "__main__":
    main()
