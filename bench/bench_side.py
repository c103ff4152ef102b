"""Frames per second of the side view (``ttvs.render.side``) on a sentence's articulator track.

The machine is shared, so the measurement is repeated and the best and median runs are printed,
by wall clock and by CPU time (``time.process_time``: what a frame costs, whatever the load); the
CSV's measured gaps (:func:`ttvs.kernel.sagittal.gaps`) are timed too.

Run: ``.venv/bin/python bench/bench_side.py [--size 512] [--repeats 5]``
"""

from __future__ import annotations

import argparse
import statistics
import time

from ttvs import pipeline
from ttvs.kernel import sagittal
from ttvs.render import SideView


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    sp = pipeline.speak("山上找早，你好世界。", engine="silent")
    values = pipeline.animate(sp).articulators.values
    view = SideView(args.size)
    rates, cpu = [], []
    for _ in range(args.repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        for row in values:
            view.frame(row)
        rates.append(len(values) / (time.perf_counter() - t0))
        cpu.append(len(values) / (time.process_time() - c0))
    print(f"side view {args.size} px, {len(values)} frames: best {max(rates):.0f} fps, "
          f"median {statistics.median(rates):.0f} fps; by CPU time best {max(cpu):.0f}, "
          f"median {statistics.median(cpu):.0f} frames/s")  # fmt: skip
    c0 = time.process_time()
    sagittal.gaps(values)
    ms = 1000 * (time.process_time() - c0) / len(values)
    print(f"measured gaps (CSV): {ms:.2f} ms CPU a frame")


if __name__ == "__main__":
    main()
