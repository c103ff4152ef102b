"""End-to-end real-time factor of ``ttvs say`` (text -> speech -> face video MP4), by stage.

RTF = seconds of processing / seconds of speech. Printed:

- **cold**: ``ttvs say`` as a new process (interpreter start, imports, the voice and the face
  loaded, then the work), wall clock and CPU time of the child, with and without the warm-up
  thread (``pipeline.VideoWarmup``); then a new process by stage, CPU of the whole process and of
  its main thread (the difference ran on the voice's, the warm-up's and the encoder's threads);
- **warm**: a second ``ttvs.say`` call in this process (what a batch worker or the server pays);
- **stages** (warm, each run alone and inline): CPU seconds per second of speech of the text
  front end + voice, the animation, the rendering, the RGB -> YUV conversion (and the OpenCV
  passes it replaced), x264 and AAC (their own threads included), and the 2-core critical path
  they give;
- **start-up**: ``ttvs pinyin 你好``, ``ttvs --help`` and ``ttvs say --help`` as new processes;
- **overlap**: in the real ``say`` the conversion and the encoder run on a second thread: the
  main thread's CPU time, the whole process's, and the RTF a quiet 2-core machine would give,
  ``max(main thread, all threads / 2)``.

On a shared, loaded machine the wall-clock figures are meaningless; the CPU-time ones hold.
``--encoders`` measures libx264 settings instead (CPU per frame, size, PSNR / SSIM of the decoded
planes against the encoder's input, also on the mouth, and whether two encodes in one process
give the same bytes) and the AAC encoder's CPU.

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


_CLI = "import sys; from ttvs.cli import main; sys.exit(main(sys.argv[1:]))"
_NO_WARMUP = "from ttvs import pipeline; pipeline.VideoWarmup._done = True; "

#: A new process doing what ``ttvs say`` does, printing CPU seconds per stage: the whole process
#: and its main thread (the rest ran on other threads: the voice's, the warm-up, the encoder)
_COLD_STAGES = """
import sys, time
marks = [(time.process_time(), time.thread_time(), time.perf_counter())]
def mark(name):
    marks.append((time.process_time(), time.thread_time(), time.perf_counter()))
    (p0, t0, w0), (p1, t1, w1) = marks[-2:]
    print(f"      {name:34s} {p1 - p0:6.3f} {t1 - t0:6.3f}   {w1 - w0:6.2f}")
from ttvs import pipeline
mark("imports")
face = pipeline.load_face(None)
mark("face")
warm = pipeline.VideoWarmup(face, size=512, framing="portrait", view="front")
sp = pipeline.speak(sys.argv[1])
mark("text + voice (+ warm-up thread)")
anim = pipeline.animate(sp)
warm.wait()
mark("animation (+ warm-up's end)")
pipeline.write_video(anim, face, sys.argv[2], progress=False)
mark("render + encode")
"""


def cold(text: str, out: Path, duration_s: float) -> None:
    """``ttvs say`` as a new process, with and without the warm-up thread; then by stage."""
    for name, pre in (("", ""), (" without the warm-up", _NO_WARMUP)):
        c0, t0 = _cpu_children(), time.perf_counter()
        subprocess.run([sys.executable, "-c", pre + _CLI, "say", text, "-o", str(out)], check=True)
        wall, cpu = time.perf_counter() - t0, _cpu_children() - c0
        print(
            f"cold  `ttvs say` (new process){name}: wall {wall:.2f} s = RTF "
            f"{wall / duration_s:.3f}; CPU {cpu:.2f} s = {cpu / duration_s:.3f} CPU s per speech s"
        )
    print("      a new process by stage:           CPU s: process, main thread; wall s")
    sys.stdout.flush()
    subprocess.run([sys.executable, "-c", _COLD_STAGES, text, str(out)], check=True)


def startup() -> None:
    """Short commands as new processes: wall clock and CPU time (the best of 3)."""
    for args in (["pinyin", "你好"], ["--help"], ["say", "--help"]):
        best = None
        for _ in range(3):
            c0, t0 = _cpu_children(), time.perf_counter()
            subprocess.run([sys.executable, "-c", _CLI, *args], check=True, capture_output=True)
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

    main0 = time.thread_time()
    sp, t_speak = cpu(lambda: pipeline.speak(text))
    t_speak_main = time.thread_time() - main0  # the voice's second thread does 30 % of it
    anim, t_anim = cpu(lambda: pipeline.animate(sp))
    frames, t_render = cpu(lambda: list(pipeline.view_frames(anim, face, size=512)))
    _, t_yuv = cpu(lambda: [video.rgb_to_yuv420p(f) for f in frames])
    _, t_yuv_cv = cpu(lambda: [video._rgb_to_yuv420p_cv(f) for f in frames])
    fps = anim.track.fps
    d = sp.timeline.duration_s
    n = len(frames)
    video.ENCODE_THREAD = False
    try:
        _, t_video = cpu(lambda: video.write_video(out, frames, fps=fps, progress=False))
        tiny = [np.zeros((16, 16, 3), np.uint8)] * n  # the audio alone, beside 16 px frames
        _, t_aac = cpu(
            lambda: video.write_video(
                out, tiny, fps=fps, audio=sp.audio, sample_rate=sp.sample_rate, progress=False
            )
        )
    finally:
        video.ENCODE_THREAD = True
    rows = [
        ("text + voice", t_speak),
        ("animation", t_anim),
        ("render", t_render),
        ("RGB -> YUV", t_yuv),
        ("x264 + mux", t_video - t_yuv),
        ("AAC (+ 16 px video)", t_aac),
    ]
    print("stages (warm, inline), CPU s per speech s [ms per frame]:")
    for name, t in rows:
        print(f"      {name:20s} {t / d:.3f}  [{1e3 * t / n:.2f}]")
    total = sum(t for _, t in rows)
    print(f"      {'sum':20s} {total / d:.3f}  [{1e3 * total / n:.2f}]")
    print(f"      (RGB -> YUV with the OpenCV passes before: [{1e3 * t_yuv_cv / n:.2f}])")
    # a quiet 2-core machine: the voice first (its main thread is the longest part), then the
    # renderer on this thread and the conversion + encoders on the other
    enc = t_video + t_aac
    video_s = max(t_render, enc, (t_render + enc) / 2)
    print(
        f"      2-core critical path: text + voice (main thread) + animation, then "
        f"max(render, convert + encode, both / 2) = {t_speak_main + t_anim:.2f} + "
        f"{video_s:.2f} s = RTF {(t_speak_main + t_anim + video_s) / d:.3f}"
    )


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


def _mouth_box(face, size: int) -> tuple[slice, slice]:
    """Rows and columns of the lips' box (+ 24 px: the head moves) in the portrait frame."""
    from ttvs import face as face_mod
    from ttvs import render

    r = render.Renderer(face, size=size, crop=pipeline.framing_crop(face, "portrait"))
    v = r.to_output(face_mod.deformer(face)(np.zeros(68)))
    lips = v[np.concatenate([r.mouth.lips.upper, r.mouth.lips.lower])]
    (x0, y0), (x1, y1) = lips.min(axis=0) - 24, lips.max(axis=0) + 24
    y0, x0 = max(int(y0) // 2 * 2, 0), max(int(x0) // 2 * 2, 0)
    return slice(y0, int(y1) // 2 * 2 + 2), slice(x0, int(x1) // 2 * 2 + 2)


def _psnr(a: np.ndarray, b: np.ndarray) -> float:
    mse = np.mean((a.astype(np.float64) - b.astype(np.float64)) ** 2)
    return float(10 * np.log10(255**2 / max(mse, 1e-10)))


#: libx264 settings compared: name, preset, ``x264-params`` after the shared chroma offset, CRF
ENCODER_CONFIGS = (
    ("superfast + mbtree (before)", "superfast", "mbtree=1:rc-lookahead=10", 20),
    ("superfast + mbtree, no B (default)", "superfast", "mbtree=1:rc-lookahead=10:bframes=0", 20),
    ("the same, CRF 21", "superfast", "mbtree=1:rc-lookahead=10:bframes=0", 21),
    ("the same, 1 thread", "superfast", "mbtree=1:rc-lookahead=10:bframes=0:threads=1", 20),
    ("superfast", "superfast", "", 20),
    ("ultrafast + mbtree", "ultrafast", "mbtree=1:rc-lookahead=10", 20),
    ("ultrafast", "ultrafast", "", 20),
    ("veryfast", "veryfast", "", 20),
    ("veryfast, no B", "veryfast", "bframes=0", 20),
    ("superfast + mbtree, no B, fastdecode", "superfast",
     "mbtree=1:rc-lookahead=10:bframes=0:no-cabac=1:no-deblock=1", 20),
)  # fmt: skip


def _encode_yuv(path: Path, yuv: list[np.ndarray], preset: str, params: str, crf: int) -> float:
    """CPU seconds (all threads) to encode ``yuv`` with libx264."""
    import av

    h, w = yuv[0].shape[0] * 2 // 3, yuv[0].shape[1]
    with av.open(str(path), "w", format="mp4") as c:
        vs = c.add_stream("libx264", rate=25)
        vs.pix_fmt, vs.width, vs.height = "yuv420p", w, h
        x264 = ":".join(p for p in ("chroma-qp-offset=-4", params) if p)
        vs.options = {"crf": str(crf), "preset": preset, "x264-params": x264}
        c0 = time.process_time()
        for k, y in enumerate(yuv):
            vf = av.VideoFrame.from_ndarray(y, format="yuv420p")
            vf.pts, vf.time_base = k, Fraction(1, 25)
            c.mux(vs.encode(vf))
        c.mux(vs.encode(None))
        return time.process_time() - c0


def encoders(text: str, out: Path, face) -> None:
    """libx264 settings on the paragraph's frames: CPU, size, quality (whole frame and mouth),
    and whether two encodes of the same frames in this process give the same bytes."""
    import av

    anim = pipeline.animate(pipeline.speak(text))
    frames = list(pipeline.view_frames(anim, face, size=512))
    yuv = [video.rgb_to_yuv420p(f) for f in frames]
    h, w = frames[0].shape[:2]
    rows, cols = _mouth_box(face, 512)
    tiny = [video.rgb_to_yuv420p(np.ascontiguousarray(f[rows, cols][:64, :64])) for f in frames]
    print(
        f"libx264 on {len(yuv)} frames of {w} x {h}, CRF 20 unless said, chroma QP offset -4; "
        f"quality of the decoded planes against the encoder's input, over every 5th frame; "
        f"mouth: rows {rows.start}-{rows.stop}, columns {cols.start}-{cols.stop}; "
        f"same bytes: 6 encodes of 64 x 64 mouth crops in one process"
    )
    print(
        f"      {'':36s} {'CPU ms/frame':>12s} {'kbit/s':>7s} {'PSNR-Y':>7s} {'SSIM-Y':>7s} "
        f"{'mouth Y':>7s} {'mouth UV':>8s} {'same bytes':>10s}"
    )
    for name, preset, params, crf in ENCODER_CONFIGS:
        t = min(_encode_yuv(out, yuv, preset, params, crf) for _ in range(2))
        kbps = os.path.getsize(out) * 8 / 1000 / (len(yuv) / 25)
        with av.open(str(out)) as c:
            dec = [f.to_ndarray() for f in c.decode(video=0)]
        idx = range(0, len(dec), 5)
        y_ = [(dec[k][:h], yuv[k][:h]) for k in idx]
        psnr = np.mean([_psnr(a, b) for a, b in y_])
        ssim = np.mean([_ssim(a.astype(np.float64), b.astype(np.float64)) for a, b in y_])
        m_y = np.mean([_psnr(a[rows, cols], b[rows, cols]) for a, b in y_])
        cr, cc = slice(rows.start // 2, rows.stop // 2), slice(cols.start // 2, cols.stop // 2)

        def uv(a, cr=cr, cc=cc):
            p = a[h:].reshape(2, h // 2, w // 2)
            return p[:, cr, cc]

        m_uv = np.mean([_psnr(uv(dec[k]), uv(yuv[k])) for k in idx])
        tiny_out = out.with_suffix(".tiny.mp4")
        digests = set()
        for _ in range(6):
            _encode_yuv(tiny_out, tiny, preset, params, crf)
            digests.add(tiny_out.read_bytes())
        print(
            f"      {name:36s} {1e3 * t / len(yuv):12.2f} {kbps:7.0f} {psnr:7.2f} {ssim:7.4f} "
            f"{m_y:7.2f} {m_uv:8.2f} {'yes' if len(digests) == 1 else f'no ({len(digests)})':>10s}"
        )


def aac(text: str, out: Path) -> None:
    """CPU of the AAC encoder alone (the audio of the paragraph)."""
    sp = pipeline.speak(text)
    c0 = time.process_time()
    video.write_video(out.with_suffix(".wav.mp4"), [np.zeros((16, 16, 3), np.uint8)], fps=25,
                      audio=sp.audio, sample_rate=sp.sample_rate, progress=False)  # fmt: skip
    print(f"AAC + one tiny frame: {time.process_time() - c0:.3f} CPU s for "
          f"{sp.timeline.duration_s:.2f} s of audio")  # fmt: skip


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
            aac(args.text, out)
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
