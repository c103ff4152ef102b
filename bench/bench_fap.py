"""Long input: time per 1,000 characters of ``ttvs fap`` with the silent engine.

Text -> .fap plus the timeline JSON, TextGrid and CSV (the plot draws at most 30 s).

Prints the seconds per 1,000 characters at several lengths (flat = linear time) and the peak
Python memory. Run: ``.venv/bin/python bench/bench_fap.py``.
"""

from __future__ import annotations

import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

from ttvs.cli import main

PARAGRAPH = (
    "语音可视化系统把文字变成会说话的人脸。学习普通话的人可以看到每个音节的口型，"
    "老师可以用它准备课程，听力不好的人在嘈杂的环境里也更容易听懂。今天是2024年3月5日，"
    "气温是25摄氏度，我们一起去长城看看吧！"
)


def text_of(n_chars: int) -> str:
    reps = n_chars // len(PARAGRAPH) + 1
    return (PARAGRAPH * reps)[:n_chars]


def run(n_chars: int, out_dir: Path) -> tuple[float, float]:
    """(seconds, peak MiB of Python allocations); timed and traced in separate runs, since
    tracemalloc slows Python several times over."""
    stem = out_dir / f"long{n_chars}"
    argv = ["fap", text_of(n_chars), "-o", f"{stem}.fap", "--engine", "silent"]
    argv += ["--visemes", f"{stem}.json", "--textgrid", f"{stem}.TextGrid", "--csv", f"{stem}.csv"]
    t0 = time.perf_counter()
    assert main(argv) == 0
    elapsed = time.perf_counter() - t0
    tracemalloc.start()
    assert main(argv) == 0
    peak = tracemalloc.get_traced_memory()[1] / 2**20
    tracemalloc.stop()
    return elapsed, peak


def main_bench() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        run(200, Path(tmp))  # warm-up: dictionaries and models load once
        print("chars   seconds   s/1000 chars   peak MiB (tracemalloc)")
        for n in (1_000, 5_000, 20_000):
            s, peak = run(n, Path(tmp))
            print(f"{n:6d} {s:9.2f} {s / n * 1000:14.3f} {peak:12.1f}")


if __name__ == "__main__":
    sys.exit(main_bench())
