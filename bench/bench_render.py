"""Frames per second of the face renderer (deform + warp + mouth) and of the video encoders.

Drives the default face (``ttvs.face``) with a FAP track that sweeps between rest, the paper's
table-4 ``F_a``, a rounded and a spread shape and blinks, with the motion stage's head turn
(FAPs 48-50, a few degrees), brows and gaze (``--still``: without them), at 512 x 512, without
encoding; then
encodes the same frames to MP4 (H.264 + AAC) and WebM separately. The machine is shared, so each
measurement is repeated and the best and median runs are printed.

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

import numpy as np

from ttvs import face as face_mod
from ttvs.export import write_video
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
    for framing in args.framing:
        renderer = Renderer(face, size=args.size, head=head, framing=framing)
        for v in values[:20]:  # warm-up
            renderer.frame(deform(v), v)
        runs, cpu_runs = [], []
        for _ in range(args.repeats):
            t0, c0 = time.perf_counter(), time.process_time()
            for v in values:
                renderer.frame(deform(v), v)
            runs.append(args.frames / (time.perf_counter() - t0))
            cpu_runs.append(args.frames / max(time.process_time() - c0, 1e-9))
        best, med = max(runs), statistics.median(runs)
        # CPU time of this process: less disturbed by other load than wall time (but cv2's
        # threads count in it too, so on an idle machine wall time can be the faster)
        print(
            f"render (deform + warp + mouth{'' if args.still else ' + head turn'}) "
            f"{args.size}x{args.size}, {framing} framing, {face.name!r} face "
            f"({len(face.vertices)} vertices, {len(face.triangles)} triangles): "
            f"best {best:.0f} frames/s, median {med:.0f} frames/s, "
            f"by CPU time best {max(cpu_runs):.0f} frames/s "
            f"(goal {GOAL_FPS:.0f}: {'met' if best >= GOAL_FPS else 'NOT met'})"
        )
    renderer = Renderer(face, size=args.size, head=head, framing=args.framing[0])
    # parts, best of the repeats, on the full-F_a frame
    v = F_A
    verts = deform(v)
    v_out = renderer.to_output(verts)
    tris = renderer.moving_triangles(verts)
    out = renderer.neutral_frame()
    parts = {
        "deform": lambda: deform(v),
        "warp": lambda: renderer._warper.warp(v_out, out, tris),
        "mouth": lambda: renderer.mouth.draw(out, v_out, v) if renderer.mouth else None,
    }
    if head is not None:
        turned = add_motion(v[None])[0]
        parts["head turn"] = lambda: renderer._head.warp(out, turned)
    line = []
    for name, fn in parts.items():
        best_us = min(_time(fn, 200) for _ in range(args.repeats))
        line.append(f"{name} {best_us:.0f} us")
    print(f"  per frame at F_a ({tris.size} moving triangles): " + ", ".join(line))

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


def _time(fn, n: int) -> float:
    t0 = time.perf_counter()
    for _ in range(n):
        fn()
    return (time.perf_counter() - t0) / n * 1e6


if __name__ == "__main__":
    sys.exit(main())
