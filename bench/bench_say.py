"""End-to-end real-time factor of ``ttvs say`` (text -> speech -> face video MP4), by stage.

RTF = seconds of processing / seconds of speech. Printed:

- **cold**: ``ttvs say`` as a new process (interpreter start, imports, the voice and the face
  loaded, then the work), wall clock and CPU time of the child;
- **warm**: a second ``ttvs.say`` call in this process (what a batch worker or the server pays);
- **stages** (warm, each run alone and inline): CPU seconds per second of speech of the text
  front end + voice, the animation, the rendering, the RGB -> YUV conversion and the H.264/AAC
  encoder (its own threads included);
- **start-up**: ``ttvs pinyin 你好``, ``ttvs --help`` and ``ttvs say --help`` as new processes;
- **overlap**: in the real ``say`` the conversion and the encoder run on a second thread: the
  main thread's CPU time, the whole process's, and the RTF a quiet 2-core machine would give,
  ``max(main thread, all threads / 2)``.

On a shared, loaded machine the wall-clock figures are meaningless; the CPU-time ones hold.
``--encoders`` measures libx264 presets instead (CPU per frame, size, PSNR / SSIM of the decoded
luma against the encoder's input).

Run: ``.venv/bin/python bench/bench_say.py [--encoders]``.
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import threading
import time
from fractions import Fraction
from pathlib import Path

import numpy as np

import ttvs
from ttvs import pipeline
from ttvs.export import video

TEXT = (
    "语音可视化系统把文字变成会说话的人脸。学习普通话的人可以看到每个音节的口型，"
    "老师可以用它准备课程，听力不好的人在嘈杂的环境里也更容易听懂。"
)


def _cpu_children() -> float:
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def cold(text: str, out: Path, duration_s: float) -> None:
    code = "import sys; from ttvs.cli import main; sys.exit(main(sys.argv[1:]))"
    c0, t0 = _cpu_children(), time.perf_counter()
    subprocess.run([sys.executable, "-c", code, "say", text, "-o", str(out)], check=True)
    wall, cpu = time.perf_counter() - t0, _cpu_children() - c0
    print(
        f"cold  `ttvs say` (new process): wall {wall:.2f} s = RTF {wall / duration_s:.3f}; "
        f"CPU {cpu:.2f} s = {cpu / duration_s:.3f} CPU s per speech s"
    )


def startup() -> None:
    """Short commands as new processes: wall clock and CPU time (the best of 3)."""
    code = "import sys; from ttvs.cli import main; sys.exit(main(sys.argv[1:]))"
    for args in (["pinyin", "你好"], ["--help"], ["say", "--help"]):
        best = None
        for _ in range(3):
            c0, t0 = _cpu_children(), time.perf_counter()
            subprocess.run([sys.executable, "-c", code, *args], check=True, capture_output=True)
            r = (time.perf_counter() - t0, _cpu_children() - c0)
            best = r if best is None or r[1] < best[1] else best
        print(f"start `ttvs {' '.join(args)}`: wall {best[0]:.2f} s, CPU {best[1]:.2f} s")


def warm(text: str, out: Path, face) -> float:
    ttvs.say(text, out, face=face)  # loads the voice and the text models
    main0, c0, t0 = time.thread_time(), time.process_time(), time.perf_counter()
    anim = ttvs.say(text, out, face=face)
    wall = time.perf_counter() - t0
    cpu, main = time.process_time() - c0, time.thread_time() - main0
    d = anim.speech.timeline.duration_s
    print(
        f"warm  ttvs.say ({d:.2f} s of speech, {anim.track.n_frames} frames, 512 px, 25 fps): "
        f"wall {wall:.2f} s = RTF {wall / d:.3f}"
    )
    print(
        f"      CPU s per speech s: all threads {cpu / d:.3f}, main thread {main / d:.3f}; "
        f"quiet 2-core RTF would be max(main, all / 2) = {max(main, cpu / 2) / d:.3f}"
    )
    return d


def stages(text: str, out: Path, face) -> None:
    def cpu(fn):
        c0 = time.process_time()
        r = fn()
        return r, time.process_time() - c0

    sp, t_speak = cpu(lambda: pipeline.speak(text))
    anim, t_anim = cpu(lambda: pipeline.animate(sp))
    frames, t_render = cpu(lambda: list(pipeline.view_frames(anim, face, size=512)))
    _, t_yuv = cpu(lambda: [video.rgb_to_yuv420p(f) for f in frames])
    video.ENCODE_THREAD = False
    try:
        _, t_enc = cpu(
            lambda: video.write_video(
                out, frames, fps=anim.track.fps, audio=sp.audio, sample_rate=sp.sample_rate,
                progress=False,
            )
        )  # fmt: skip
    finally:
        video.ENCODE_THREAD = True
    d = sp.timeline.duration_s
    n = len(frames)
    rows = [
        ("text + voice", t_speak),
        ("animation", t_anim),
        ("render", t_render),
        ("RGB -> YUV", t_yuv),
        ("x264 + AAC + mux", t_enc - t_yuv),
    ]
    print("stages (warm, inline), CPU s per speech s [ms per frame]:")
    for name, t in rows:
        print(f"      {name:18s} {t / d:.3f}  [{1e3 * t / n:.2f}]")
    total = sum(t for _, t in rows)
    print(f"      {'sum':18s} {total / d:.3f}")


# --- encoder settings ---------------------------------------------------------------------


def _ssim(a: np.ndarray, b: np.ndarray) -> float:
    import cv2

    c1, c2 = (0.01 * 255) ** 2, (0.03 * 255) ** 2

    def blur(x):
        return cv2.GaussianBlur(x, (11, 11), 1.5)

    ma, mb = blur(a), blur(b)
    va, vb, cab = blur(a * a) - ma**2, blur(b * b) - mb**2, blur(a * b) - ma * mb
    s = ((2 * ma * mb + c1) * (2 * cab + c2)) / ((ma**2 + mb**2 + c1) * (va + vb + c2))
    return float(s.mean())


def encoders(text: str, out: Path, face) -> None:
    import av

    anim = pipeline.animate(pipeline.speak(text))
    frames = list(pipeline.view_frames(anim, face, size=512))[:200]
    yuv = [video.rgb_to_yuv420p(f) for f in frames]
    h, w = frames[0].shape[:2]
    q = "chroma-qp-offset=-4"
    configs = [
        ("veryfast (the old default)", {"preset": "veryfast", "x264-params": q}),
        ("superfast", {"preset": "superfast", "x264-params": q}),
        ("superfast + mbtree (default)", dict(video._X264_OPTIONS)),
        ("ultrafast", {"preset": "ultrafast", "x264-params": q}),
        ("ultrafast + mbtree", {"preset": "ultrafast", "x264-params": q + ":mbtree=1"}),
        ("faster", {"preset": "faster", "x264-params": q}),
        ("medium", {"preset": "medium", "x264-params": q}),
        ("veryfast tune=animation", {"preset": "veryfast", "tune": "animation", "x264-params": q}),
    ]
    print(f"libx264 on {len(yuv)} frames of {w} x {h} (CRF 20), decoded luma vs the input:")
    for name, opts in configs:
        opts = {"crf": "20", **opts}
        with av.open(str(out), "w", format="mp4") as c:
            vs = c.add_stream("libx264", rate=25)
            vs.pix_fmt, vs.width, vs.height, vs.options = "yuv420p", w, h, opts
            c0 = time.process_time()
            for k, y in enumerate(yuv):
                vf = av.VideoFrame.from_ndarray(y, format="yuv420p")
                vf.pts, vf.time_base = k, Fraction(1, 25)
                c.mux(vs.encode(vf))
            c.mux(vs.encode(None))
            t = time.process_time() - c0
        kbps = os.path.getsize(out) * 8 / 1000 / (len(yuv) / 25)
        with av.open(str(out)) as c:
            dec = [f.to_ndarray()[:h].astype(np.float64) for f in c.decode(video=0)]
        ref = [y[:h].astype(np.float64) for y in yuv]
        idx = range(0, len(dec), 10)
        psnr = np.mean([10 * np.log10(255**2 / np.mean((dec[k] - ref[k]) ** 2)) for k in idx])
        ssim = np.mean([_ssim(dec[k], ref[k]) for k in idx])
        print(
            f"      {name:30s} {1e3 * t / len(yuv):5.2f} ms CPU/frame  {kbps:5.0f} kbit/s  "
            f"PSNR-Y {psnr:.2f} dB  SSIM-Y {ssim:.4f}"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--text", default=TEXT)
    ap.add_argument("--encoders", action="store_true", help="compare libx264 settings only")
    ap.add_argument("--no-cold", action="store_true", help="skip the new-process run")
    args = ap.parse_args()
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs")
    face = ttvs.load_face()
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "say.mp4"
        if args.encoders:
            encoders(args.text, out, face)
            return
        d = warm(args.text, out, face)
        stages(args.text, out, face)
        if not args.no_cold:
            cold(args.text, Path(tmp) / "cold.mp4", d)
            startup()
    left = [t.name for t in threading.enumerate() if t.name == "ttvs-encode"]
    assert not left, "an encoder thread was left running"


if __name__ == "__main__":
    main()
