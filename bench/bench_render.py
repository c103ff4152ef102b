"""Frames per second of the face renderer (deform + warp + mouth) and of the video encoders.

Drives the default face (``ttvs.face``) with a FAP track that sweeps between rest, the paper's
table-4 ``F_a``, a rounded and a spread shape and blinks, with the motion stage's head turn
(FAPs 48-50, a few degrees), brows and gaze (``--still``: without them), at 512 x 512, without
encoding; then
encodes the same frames to MP4 (H.264 + AAC) and WebM separately. The machine is shared, so each
measurement is repeated and the best and median runs are printed, in wall time with OpenCV's
default threads and in CPU time (this process) with one thread, which other load disturbs less;
the stages of a frame are timed in CPU time with one thread.

Run: ``.venv/bin/python bench/bench_render.py [--size 512] [--frames 250] [--repeats 5]
[--framing portrait photo]``: the render is measured per framing (``portrait``, the default, first),
the parts and the encoders on the first.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

from ttvs import face as face_mod
from ttvs.export import write_video
from ttvs.kernel.headpose import HEAD_COLUMNS
from ttvs.render import Renderer
from ttvs.types import N_FAPS, VISEME_COLUMNS
from ttvs.viseme import load_visemes

GOAL_FPS = 400.0


def _faps(**kw: float) -> np.ndarray:
    out = np.zeros(N_FAPS)
    for k, v in kw.items():
        out[int(k[1:]) - 1] = v
    return out


def _viseme(name: str) -> np.ndarray:
    out = np.zeros(N_FAPS)
    out[VISEME_COLUMNS] = load_visemes()[name]
    return out


F_A = _viseme("F_a")  # the paper's table 4
ROUND = _faps(f3=150, f4=-60, f5=-120, f6=-250, f7=-250, f16=300, f17=300, f53=-200, f54=-200)
SPREAD = _faps(f3=120, f4=-60, f5=-100, f6=200, f7=200, f53=200, f54=200, f46=300)
BLINK = _faps(f19=1024, f20=1024, f21=200, f22=200)


def track(n: int) -> np.ndarray:
    """(n, 68) FAP values: smooth sweeps through the shapes above, a blink every 60 frames."""
    shapes = [np.zeros(N_FAPS), F_A, ROUND, F_A * 0.5, SPREAD]
    out = np.empty((n, N_FAPS))
    for k in range(n):
        seg, t = divmod(k / 6.0, 1.0)
        a, b = shapes[int(seg) % len(shapes)], shapes[(int(seg) + 1) % len(shapes)]
        w = 3 * t**2 - 2 * t**3
        out[k] = a + w * (b - a)
        if k % 60 in (1, 2, 3):
            out[k] += BLINK * (1.0 - abs(k % 60 - 2) / 2.0)
    return out


DEG = np.pi / 180.0 * 1e5  # MPEG-4 angle units per degree


def add_motion(values: np.ndarray) -> np.ndarray:
    """Head pitch/yaw/roll of +-2/2.5/1.5 degrees, brow raises and gaze (as the motion makes)."""
    k = np.arange(len(values))
    out = values.copy()
    out[:, 47] += 2.0 * DEG * np.sin(k / 9.0)
    out[:, 48] += 2.5 * DEG * np.sin(k / 23.0 + 1.0)
    out[:, 49] += 1.5 * DEG * np.sin(k / 31.0 + 2.0)
    out[:, 30:36] += 80.0 * np.clip(np.sin(k / 13.0), 0, None)[:, None]
    out[:, 22:24] += 4.0 * DEG * np.sign(np.sin(k / 17.0))[:, None]
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--frames", type=int, default=250)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--still", action="store_true", help="no head, brow or gaze motion")
    ap.add_argument(
        "--framing", nargs="+", default=["portrait", "photo"], help="framings to measure"
    )
    args = ap.parse_args(argv)

    face = face_mod.load_face()
    deform = face_mod.deformer(face)
    head = None if args.still else face_mod.head_rig(face)
    values = track(args.frames)
    if not args.still:
        values = add_motion(values)
    threads = cv2.getNumThreads()
    for framing in args.framing:
        renderer = Renderer(face, size=args.size, head=head, framing=framing)
        for v in values[:20]:  # warm-up (and the compiled loops' first call)
            renderer.frame(deform(v), v)
        # OpenCV's default threads (the remap may use both cores), then one thread: the CPU time
        # of the single-threaded run is what a frame costs whatever else the machine does
        runs, cpu_runs, cpu_1 = [], [], []
        for n_threads, cpu in ((threads, cpu_runs), (1, cpu_1)):
            cv2.setNumThreads(n_threads)
            for _ in range(args.repeats):
                t0, c0 = time.perf_counter(), time.process_time()
                for v in values:
                    renderer.frame(deform(v), v)
                if n_threads == threads:
                    runs.append(args.frames / (time.perf_counter() - t0))
                cpu.append(args.frames / max(time.process_time() - c0, 1e-9))
        cv2.setNumThreads(threads)
        best, med = max(runs), statistics.median(runs)
        print(
            f"render (deform + warp + mouth{'' if args.still else ' + head turn'}) "
            f"{args.size}x{args.size}, {framing} framing, {face.name!r} face "
            f"({len(face.vertices)} vertices, {len(face.triangles)} triangles): "
            f"best {best:.0f} frames/s, median {med:.0f} frames/s "
            f"(goal {GOAL_FPS:.0f}: {'met' if best >= GOAL_FPS else 'NOT met'}); "
            f"by CPU time: {threads} OpenCV threads best {max(cpu_runs):.0f}, "
            f"1 thread best {max(cpu_1):.0f} median {statistics.median(cpu_1):.0f} frames/s"
        )
    renderer = Renderer(face, size=args.size, head=head, framing=args.framing[0])
    # the stages of one frame at full F_a, CPU time, one thread, best of the repeats
    cv2.setNumThreads(1)
    v = F_A if args.still else add_motion(F_A[None])[0]
    verts = deform(v)
    renderer.frame(verts, v)
    v_out = renderer.to_output(verts)
    tris = renderer.moving_triangles(verts)
    out = renderer.neutral_frame()
    parts: dict[str, object] = {"deform": lambda: deform(v)}
    if head is None:
        parts["warp (map + remap)"] = lambda: renderer._warper.warp(v_out, out, tris)
        parts["mouth"] = lambda: renderer.mouth.draw(out, v_out, v) if renderer.mouth else None
    else:
        hw, warper = renderer._head, renderer._warper
        angles = v[HEAD_COLUMNS]
        v_fin = v_out + hw.vertex_shift(v_out, angles)
        draw = (v_fin, warper.neutral, warper.triangles, tris)
        m1, m2, (x0, y0, x1, y1) = hw.source_map(angles, draw)
        parts["head field"] = lambda: hw.field(angles)
        parts["field + triangles map"] = lambda: hw.source_map(angles, draw)
        parts["remap"] = lambda: cv2.remap(
            renderer.image, m1, m2, cv2.INTER_LINEAR, dst=out[y0:y1, x0:x1],
            borderMode=cv2.BORDER_REPLICATE,
        )  # fmt: skip
        parts["mouth"] = lambda: renderer.mouth.draw(out, v_fin, v) if renderer.mouth else None
    parts["whole frame"] = lambda: renderer.frame(verts, v)
    line = []
    for name, fn in parts.items():
        best_us = min(_cpu_us(fn, 50) for _ in range(args.repeats * 4))
        line.append(f"{name} {best_us:.0f} us")
    print(
        f"  per frame at F_a{'' if head is None else ' with a head turn'} "
        f"({tris.size} moving triangles; CPU time, 1 thread): " + ", ".join(line)
    )
    cv2.setNumThreads(threads)

    frames = [renderer.frame(deform(v), v) for v in values]
    sr = 24000
    n_samples = int((args.frames - 1) / 25.0 * sr)  # the frames cover the audio exactly
    audio = (0.1 * np.sin(np.arange(n_samples) * 0.05)).astype(np.float32)
    with tempfile.TemporaryDirectory() as d:
        for ext in ("mp4", "webm"):
            t0 = time.perf_counter()
            write_video(
                Path(d) / f"bench.{ext}", iter(frames), fps=25.0, audio=audio, sample_rate=sr,
                progress=False,
            )  # fmt: skip
            fps = args.frames / (time.perf_counter() - t0)
            print(f"encode {ext} {args.size}x{args.size} with audio: {fps:.0f} frames/s")
    return 0


def _cpu_us(fn, n: int) -> float:
    c0 = time.process_time()
    for _ in range(n):
        fn()
    return (time.process_time() - c0) / n * 1e6


if __name__ == "__main__":
    sys.exit(main())
