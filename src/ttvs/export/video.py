"""Video files through PyAV (no system ffmpeg): MP4, WebM, GIF, or a folder of PNG frames.

The format comes from the path:

======================  ==================================================================
``OUT.mp4``             H.264 High (libx264, yuv420p BT.709 limited range, preset superfast
                        with macroblock-tree rate control, no B-frames, CRF 20, chroma QP
                        offset -4, 2 threads) + AAC (FFmpeg's "fast" coder)
``OUT.webm``            VP9 (libvpx-vp9, realtime, yuv420p BT.709) + Opus audio (48 kHz)
``OUT.gif``             animated GIF (no audio)
``OUT/``, ``OUT``       a folder of ``frame_00000.png`` ... (a directory, a path ending in
                        ``/`` or without extension); the audio, if any, as ``audio.wav``
======================  ==================================================================

Colour: MP4 and WebM stay 4:2:0 (``yuv420p``), the only chroma format every browser and phone
plays (H.264 High 4:4:4 and VP9 profile 1 are refused by Firefox and Safari and by most hardware
decoders). Subsampled chroma tints a sharp red/white or red/dark edge (the lips against the
teeth and the cavity): a lip pixel shares its chroma with its neighbours in a 2 x 2 block and
turns grey-green. :func:`rgb_to_yuv420p` does the conversion itself instead of swscale's
default (BT.601 matrix, untagged): BT.709 coefficients, tagged in the stream, and a "sharp YUV"
refinement (as libwebp's): the 2 x 2 chroma is corrected for what a decoder's bilinear upsampling
will spread back, and each pixel's luma is chosen so its decoded RGB is closest to the frame's.
With x264's chroma quantizer 4 steps finer than luma's, the decoded lip edge's shift toward green
is about 40 % lower than with the default path (p99 of ``G - (R + B) / 2``, measured on F_a in
``tests/export/test_video.py``).

Frame ``k`` is shown at ``k / fps`` (any positive fps, non-integer rates as a Fraction time base);
the audio starts at 0. When the frames run out before the audio, the last frame is held so the
video is exactly as long as the audio within one frame. Every output is written to a temporary
name beside the target and renamed on success; on any error, KeyboardInterrupt included, nothing
is left behind.

The RGB -> YUV conversion and the encoder run on a second thread while the caller's thread
produces the next frames (a queue of at most 8 frames between them); the file is the same, byte
for byte, as when everything runs on one thread, and the same frames always give the same file.

>>> video_format("out/demo.MP4"), video_format("out/frames/"), video_format("out/frames")
('mp4', 'png', 'png')
"""

from __future__ import annotations

import contextlib
import logging
import os
import queue
import sys
import threading
from collections.abc import Iterable, Iterator
from fractions import Fraction
from pathlib import Path

import numpy as np

from ttvs import timebase
from ttvs.errors import OutputError, UsageError
from ttvs.kernel.audio import resample

from .atomic import atomic_folder, atomic_output, check_writable, is_special

log = logging.getLogger(__name__)

__all__ = ["VIDEO_FORMATS", "video_format", "write_video", "read_video_info", "rgb_to_yuv420p"]

#: Output formats by suffix (``""``: a folder of PNG frames).
VIDEO_FORMATS: dict[str, str] = {".mp4": "mp4", ".webm": "webm", ".gif": "gif", "": "png"}

_AUDIO_CHUNK_S = 0.1  # audio is fed to the encoder in pieces interleaved with the video


def video_format(path: str | os.PathLike[str]) -> str:
    """The format name (``mp4``, ``webm``, ``gif``, ``png``) for an output path.

    A special file (``/dev/null``, a FIFO) without a video extension gets MP4.

    Raises
    ------
    OutputError
        For an unsupported extension, naming the ones supported.
    """
    raw = os.fspath(path)
    p = Path(raw).expanduser()
    if is_special(p):  # /dev/null, a FIFO: written through, MP4 unless the name says otherwise
        return VIDEO_FORMATS.get(p.suffix.lower(), "mp4") if p.suffix else "mp4"
    if raw.endswith(("/", os.sep)) or p.is_dir() or p.suffix == "":
        return "png"
    fmt = VIDEO_FORMATS.get(p.suffix.lower())
    if fmt is None:
        raise OutputError(
            f"unsupported video format {p.suffix!r} for {raw!r}; use .mp4, .webm, .gif or a "
            "folder for PNG frames (a path ending in '/', or with no extension)"
        )
    return fmt


def _fps_fraction(fps: float) -> Fraction:
    if not (np.isfinite(fps) and fps > 0):
        raise UsageError(f"fps={fps!r} must be a positive number")
    return Fraction(float(fps)).limit_denominator(100_000)


def _progress(total: int | None, enabled: bool, desc: str):
    from tqdm import tqdm

    show = enabled and sys.stderr is not None and sys.stderr.isatty()
    return tqdm(
        total=total, file=sys.stderr, disable=not show, unit="frame", desc=desc, leave=False
    )


# BT.709 luma coefficients (HD video; what browsers assume for untagged HD and what we tag)
_KR, _KB = 0.2126, 0.0722
_KG = 1.0 - _KR - _KB
_SHARP_ITERATIONS = 3
# limited ("tv") range: Y 16-235, chroma 16-240 around 128 (full range is ignored by some
# players, which then show crushed blacks and washed-out whites)
_Y_SCALE, _C_SCALE = 219.0 / 255.0, 224.0 / 255.0
_CB = np.array([-_KR, -_KG, 1.0 - _KB]) * (0.5 / (1.0 - _KB))
_CR = np.array([1.0 - _KR, -_KG, -_KB]) * (0.5 / (1.0 - _KR))
#: RGB -> (scaled Cb, scaled Cr, 0): a 3 x 3 matrix (cv2.transform's fast path; 3 -> 2 is slow)
_CHROMA_M = (np.stack([_CB, _CR, 0.0 * _CR]) * _C_SCALE).astype(np.float32)
# decoded RGB = Y + (chroma part); the Y closest to the frame's RGB (least squares) is the mean
# of R, G and B minus k_b Cb + k_r Cr of the upsampled chroma
_K_B = (2.0 * (1.0 - _KB) - 2.0 * _KB * (1.0 - _KB) / _KG) / 3.0
_K_R = (2.0 * (1.0 - _KR) - 2.0 * _KR * (1.0 - _KR) / _KG) / 3.0
_LUMA_MEAN = np.array([[_Y_SCALE / 3.0] * 3 + [16.0]], np.float32)  # (1, 4): weights + offset
_K_SCALE = _Y_SCALE / _C_SCALE  # cb, cr are in chroma units, the correction in luma units
_LUMA_PLAIN = np.array([[_KR * _Y_SCALE, _KG * _Y_SCALE, _KB * _Y_SCALE, 16.0]], np.float32)
# a decoder's centre-sited bilinear 2x chroma upsampling followed by the 2 x 2 mean is, per axis,
# the filter [1/8, 3/4, 1/8] with the edge pixel repeated (cv2's INTER_LINEAR clamps the same
# way); one sharp-YUV step c <- c + (box - K c) is then c <- box + (I - K) c at half resolution
_BLUR = np.array([0.125, 0.75, 0.125])
_I_MINUS_K = (np.eye(3)[1][:, None] * np.eye(3)[1][None] - np.outer(_BLUR, _BLUR)).astype(
    np.float32
)
_scratch = threading.local()  # per-thread float frame buffers (fresh 3 MB arrays page-fault)


def _buffers(h: int, w: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    bufs = getattr(_scratch, "bufs", None)
    if bufs is None or bufs[0].shape[:2] != (h, w):
        f32 = np.float32
        bufs = (np.empty((h, w, 3), f32), np.empty((h, w), f32), np.empty((h, w), f32))
        _scratch.bufs = bufs
    return bufs


def rgb_to_yuv420p(rgb: np.ndarray, *, iterations: int = _SHARP_ITERATIONS) -> np.ndarray:
    """RGB -> planar 4:2:0 YUV, BT.709 limited range, with sharp-YUV chroma and luma.

    One compiled pass (:mod:`ttvs.export.yuv`, numba, the GIL released), the refinement at
    half resolution: about 0.3 ms per 512 x 512 frame (the OpenCV float32 passes it replaced
    took 2.0-2.4 ms; the results differ by at most one level, from rounding).

    Parameters
    ----------
    rgb : ndarray, uint8, shape (H, W, 3)
        H and W even.
    iterations : int
        Refinements of the 2 x 2 chroma against the bilinear upsampling a decoder applies
        (0: plain box average and plain BT.709 luma).

    Returns
    -------
    ndarray, uint8, shape (H * 3 // 2, W)
        The Y plane, then U and V (each (H/2, W/2), row-major), as ``av.VideoFrame`` wants it.

    Examples
    --------
    >>> grey = np.full((4, 4, 3), 128, np.uint8)
    >>> out = rgb_to_yuv420p(grey)
    >>> out.shape, int(out[0, 0]), int(out[4, 0]), int(out[5, 0])
    ((6, 4), 126, 128, 128)
    """
    from . import yuv

    x = np.ascontiguousarray(rgb, dtype=np.uint8)
    h, w = x.shape[:2]
    if x.ndim != 3 or x.shape[2] != 3 or h % 2 or w % 2:
        raise ValueError(f"rgb has shape {x.shape}; expected (even height, even width, 3)")
    bufs = getattr(_scratch, "half", None)
    if bufs is None or bufs.shape[1:] != (h // 2, w // 2):
        bufs = _scratch.half = np.empty((6, h // 2, w // 2), np.float32)
    it = int(iterations)
    luma = _LUMA_MEAN if it > 0 else _LUMA_PLAIN
    return yuv.convert(x, _CHROMA_M[:2], luma[0], _K_B * _K_SCALE, _K_R * _K_SCALE, it, bufs)


def _rgb_to_yuv420p_cv(rgb: np.ndarray, *, iterations: int = _SHARP_ITERATIONS) -> np.ndarray:
    """The OpenCV float32 passes :func:`rgb_to_yuv420p` replaced (2.0-2.4 ms per 512 px
    frame): the same arithmetic, for the benchmark and the tests."""
    import cv2

    x = np.asarray(rgb)
    h, w = x.shape[:2]
    half = (w // 2, h // 2)
    xf, luma, corr = _buffers(h, w)
    np.copyto(xf, x, casting="unsafe")
    # an exact 2x linear downsampling samples between the pixels: the 2 x 2 means (INTER_AREA's
    # result, 3x faster); chroma is linear in RGB, so the means' chroma is the chroma's mean
    box_rgb = cv2.resize(xf, half, interpolation=cv2.INTER_LINEAR)
    sharp = []
    for c_box in cv2.split(cv2.transform(box_rgb, _CHROMA_M))[:2]:
        c = c_box
        for _ in range(int(iterations)):  # push each block by what the upsampling still misses
            c = cv2.add(c_box, cv2.filter2D(c, -1, _I_MINUS_K, borderType=cv2.BORDER_REPLICATE))
        sharp.append(c)
    cb, cr = sharp
    out = np.empty((h * 3 // 2, w), dtype=np.uint8)
    # the dtype=CV_8U outputs round and saturate (astype would wrap, convertScaleAbs fold)
    if iterations > 0:
        cv2.transform(xf, _LUMA_MEAN, dst=luma)
        k = _Y_SCALE / _C_SCALE  # cb, cr are in chroma units, the correction in luma units
        c_luma = cv2.addWeighted(cb, _K_B * k, cr, _K_R * k, 0.0)
        cv2.resize(c_luma, (w, h), dst=corr, interpolation=cv2.INTER_LINEAR)
        cv2.subtract(luma, corr, dst=out[:h], dtype=cv2.CV_8U)
    else:
        cv2.transform(xf, _LUMA_PLAIN, dst=luma)
        cv2.add(luma, 0.0, dst=out[:h], dtype=cv2.CV_8U)
    planes = out[h:].reshape(2, h // 2, w // 2)
    cv2.add(cb, 128.0, dst=planes[0], dtype=cv2.CV_8U)
    cv2.add(cr, 128.0, dst=planes[1], dtype=cv2.CV_8U)
    return out


def _check_frame(frame: np.ndarray, k: int, shape: tuple[int, ...] | None) -> np.ndarray:
    a = np.asarray(frame)
    if a.ndim != 3 or a.shape[2] != 3:
        raise ValueError(f"frame {k} has shape {a.shape}; expected (height, width, 3) RGB")
    if shape is not None and a.shape != shape:
        raise ValueError(f"frame {k} has shape {a.shape}, frame 0 had {shape}")
    if a.dtype != np.uint8:
        a = np.clip(a, 0, 255).astype(np.uint8)
    return np.ascontiguousarray(a)


def _frames_to_cover(
    frames: Iterable[np.ndarray], fps: float, audio_s: float | None
) -> Iterator[np.ndarray]:
    """The frames, then the last one repeated until the video covers ``audio_s`` seconds."""
    count = 0
    last = None
    for last in frames:
        count += 1
        yield last
    if audio_s is None or last is None:
        return
    need = timebase.n_frames(audio_s, fps)
    k = count - 1
    if k + 1 < need:
        log.warning(
            "%d frames for %.3f s of audio at %g fps: holding the last frame", k + 1, audio_s, fps
        )
        for _ in range(need - k - 1):
            yield last


def write_video(
    path: str | os.PathLike[str],
    frames: Iterable[np.ndarray],
    *,
    fps: float,
    n_frames: int | None = None,
    audio: np.ndarray | None = None,
    sample_rate: int | None = None,
    progress: bool = True,
) -> Path:
    """Encode RGB frames (and mono audio) to ``path``, atomically.

    Parameters
    ----------
    path : str or PathLike
        Output; its extension picks the format (see the module docstring).
    frames : iterable of ndarray, uint8, shape (H, W, 3)
        RGB frames; frame ``k`` is shown from ``k / fps``. Consumed lazily.
    fps : float
        Frames per second, > 0 (non-integer rates are fine).
    n_frames : int, optional
        Number of frames, for the progress bar only.
    audio : ndarray, float32, shape (n_samples,), optional
        Mono samples in [-1, 1], starting at t = 0. Ignored for GIF.
    sample_rate : int, optional
        Hz; required with ``audio``.
    progress : bool
        Show a progress bar on stderr (only when stderr is a terminal).

    Returns
    -------
    Path
        The written file or folder.

    Raises
    ------
    OutputError
        Unsupported extension or unwritable path (before any frame is rendered), or an encoder
        failure.
    UsageError
        A bad fps, or audio without a sample rate.
    """
    fmt = video_format(path)  # first: a bad extension costs nothing
    rate = _fps_fraction(fps)
    if audio is not None:
        if not sample_rate or int(sample_rate) <= 0:
            raise UsageError("audio needs a positive sample_rate")
        audio = np.asarray(audio, dtype=np.float32)
        if audio.ndim == 2:
            audio = audio.mean(axis=1)
        if audio.ndim != 1:
            raise ValueError(f"audio has shape {audio.shape}; expected (n_samples,)")
        audio = np.clip(np.nan_to_num(audio), -1.0, 1.0)
        if fmt == "mp4":
            audio, sample_rate = _to_aac_rate(audio, int(sample_rate))
    audio_s = (
        None if audio is None else float(timebase.samples_to_seconds(audio.size, int(sample_rate)))
    )
    frames = _frames_to_cover(frames, float(fps), audio_s if fmt != "gif" else None)
    if fmt == "png":
        return _write_png_folder(path, frames, n_frames, audio, sample_rate, progress)
    target = check_writable(path)
    bar = _progress(n_frames, progress, target.name)
    try:
        with atomic_output(target) as tmp:
            _encode(tmp, fmt, frames, rate, audio if fmt != "gif" else None, sample_rate, bar)
    finally:
        bar.close()
    return target


def _encode(
    tmp: Path,
    fmt: str,
    frames: Iterable[np.ndarray],
    rate: Fraction,
    audio: np.ndarray | None,
    sample_rate: int | None,
    bar,
) -> None:
    import av

    options = {"movflags": "+faststart"} if fmt == "mp4" else {}
    try:
        container = av.open(str(tmp), mode="w", format=fmt, options=options)
    except (av.FFmpegError, OSError) as e:  # pragma: no cover - depends on the file system
        raise OutputError(f"cannot open {tmp.name!r} for writing: {e}") from e
    ok = False
    try:
        it = iter(frames)
        first = next(it, None)
        if first is None:
            raise OutputError("no frames to write")
        first = _check_frame(first, 0, None)
        h, w = first.shape[:2]
        pad_h, pad_w = (h % 2, w % 2) if fmt != "gif" else (0, 0)  # yuv420p needs even sizes
        vs = _video_stream(container, fmt, rate, w + pad_w, h + pad_h)
        astream = resampler = None
        a_pos = 0
        if audio is not None and audio.size:
            astream, resampler = _audio_stream(container, fmt, int(sample_rate))
        chunk = max(int(round(_AUDIO_CHUNK_S * (sample_rate or 1))), 1)

        def feed_audio(until_s: float | None) -> None:
            nonlocal a_pos
            if astream is None:
                return
            end = audio.size
            if until_s is not None:
                end = min(end, timebase.seconds_to_samples(until_s, int(sample_rate)))
            while a_pos < end:
                stop = min(a_pos + chunk, end)
                af = av.AudioFrame.from_ndarray(
                    audio[None, a_pos:stop], format="flt", layout="mono"
                )
                af.sample_rate = int(sample_rate)
                af.pts = a_pos
                af.time_base = Fraction(1, int(sample_rate))
                for out in resampler.resample(af):
                    container.mux(astream.encode(out))
                a_pos = stop

        def encode_one(k: int, arr: np.ndarray) -> None:
            if fmt == "gif":
                vf = av.VideoFrame.from_ndarray(arr, format="rgb24").reformat(format="rgb8")
            else:
                vf = av.VideoFrame.from_ndarray(rgb_to_yuv420p(arr), format="yuv420p")
                _tag_bt709(vf)
            vf.pts = k
            vf.time_base = 1 / rate
            container.mux(vs.encode(vf))
            feed_audio(float((k + 1) / rate))

        # the conversion and the encoder's calls run on their own thread (OpenCV and PyAV
        # release the GIL) while this one renders the next frames; the same calls in the same
        # order as inline, so the file is byte for byte the same
        worker = _Worker(encode_one) if ENCODE_THREAD else None
        k = 0
        try:
            for k, arr in enumerate(_chain(first, it)):
                arr = first if k == 0 else _check_frame(arr, k, first.shape)
                if pad_h or pad_w:
                    arr = np.pad(arr, ((0, pad_h), (0, pad_w), (0, 0)), mode="edge")
                elif worker is not None:  # the renderer may reuse its buffer for the next frame
                    arr = arr.copy()
                if worker is None:
                    encode_one(k, arr)
                else:
                    worker.put((k, arr))
                bar.update(1)
            if worker is not None:
                worker.finish()
        finally:
            if worker is not None:
                worker.cancel()  # after an error here: stop it before the container is closed
        feed_audio(None)
        container.mux(vs.encode(None))
        if astream is not None:
            for out in resampler.resample(None):
                container.mux(astream.encode(out))
            container.mux(astream.encode(None))
        # the trailer is written here: a full disk often shows only now, so this close raises
        container.close()
        ok = True
        log.debug("encoded %d frames (%s)", k + 1, fmt)
    except av.FFmpegError as e:
        if isinstance(e, OSError) and e.errno:  # ENOSPC, EIO...: the reason, not the temp name
            raise OutputError(f"encoding {fmt} failed: {os.strerror(e.errno)}") from e
        raise OutputError(f"encoding {fmt} failed: {e}") from e
    finally:
        if not ok:
            with contextlib.suppress(Exception):
                container.close()
            with contextlib.suppress(OSError):
                tmp.unlink()


#: Encode on a second thread while the frames are produced (False: inline, for tests).
ENCODE_THREAD = True
#: Frames waiting for the encoder thread at most (memory: 0.8 MB each at 512 px).
_QUEUE_FRAMES = 8


class _Worker:
    """One thread calling ``work(*item)`` on the items put, in order, from a bounded queue.

    An exception in ``work`` stops the thread and is raised by the next :meth:`put` or by
    :meth:`finish`, so the producer stops too.
    """

    def __init__(self, work) -> None:
        self._queue: queue.Queue = queue.Queue(maxsize=_QUEUE_FRAMES)
        self._error: BaseException | None = None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, args=(work,), name="ttvs-encode")
        self._thread.daemon = True
        self._thread.start()

    def _run(self, work) -> None:
        try:
            while not self._stop.is_set():
                item = self._queue.get()
                if item is None or self._stop.is_set():
                    return
                work(*item)
        except BaseException as e:  # handed to the producer's thread
            self._error = e

    def _raise(self) -> None:
        if self._error is not None:
            raise self._error
        if not self._thread.is_alive():
            raise OutputError("the encoder thread stopped")

    def put(self, item) -> None:
        while True:
            self._raise()
            try:
                self._queue.put(item, timeout=0.05)
                return
            except queue.Full:
                continue

    def finish(self) -> None:
        """Wait until every item is done; raise the thread's exception, if any."""
        self.put(None)
        self._thread.join()
        if self._error is not None:
            raise self._error

    def cancel(self) -> None:
        """Stop after the current item (a no-op once finished)."""
        self._stop.set()
        with contextlib.suppress(queue.Empty):
            while True:
                self._queue.get_nowait()
        with contextlib.suppress(queue.Full):
            self._queue.put_nowait(None)
        self._thread.join()


def _chain(first: np.ndarray, rest: Iterator[np.ndarray]) -> Iterator[np.ndarray]:
    yield first
    yield from rest


def _tag_bt709(obj) -> None:
    """Mark a frame or codec context as BT.709, limited range (what rgb_to_yuv420p makes)."""
    # libavutil enum values: AVCOL_PRI_BT709 = AVCOL_TRC_BT709 = AVCOL_SPC_BT709 = 1, MPEG = 1
    obj.colorspace = 1
    obj.color_range = 1
    obj.color_primaries = 1
    obj.color_trc = 1


#: libx264 settings (measured in the README with ``bench_say.py --encoders``): superfast with
#: veryfast's macroblock-tree rate control is as small and as good as veryfast for these mostly
#: still frames at 40 % less CPU; no B-frames: with them x264 reads memory it has not written
#: (with mbtree), so two encodes of the same frames in one process could differ in a few bits
#: (about 1 in 4 at 64 px, 1 in 40 at 144 x 64; never in 40 runs without B-frames, nor with
#: glibc's MALLOC_PERTURB_ set); chroma quantized 4 steps finer than luma: the red lips' edge
#: keeps its hue; two x264 threads whatever the machine (its default follows the CPUs the process
#: may use, and its output follows its thread count: a batch worker on another machine, or one
#: pinned to one CPU, would write other bytes; two is what the default was on the 2-core machine
#: the tables were measured on, and one thread costs more CPU time, not less)
_X264_OPTIONS = {
    "crf": "20",
    "preset": "superfast",
    "x264-params": "chroma-qp-offset=-4:mbtree=1:rc-lookahead=10:bframes=0:threads=2",
}
#: FFmpeg's AAC encoder: the "fast" coder takes a third of the default's ("twoloop") CPU time
#: for speech (0.06 against 0.18 s for 13.6 s at 24 kHz) with a closer waveform (27.5 against
#: 24.6 dB SNR) at the same bit rate
_AAC_OPTIONS = {"aac_coder": "fast"}


def _video_stream(container, fmt: str, rate: Fraction, width: int, height: int):
    if fmt == "mp4":
        vs = container.add_stream("libx264", rate=rate)
        vs.pix_fmt = "yuv420p"
        vs.options = dict(_X264_OPTIONS)
    elif fmt == "webm":
        vs = container.add_stream("libvpx-vp9", rate=rate)
        vs.pix_fmt = "yuv420p"
        vs.options = {
            "crf": "32", "b": "0", "deadline": "realtime", "cpu-used": "8", "row-mt": "1",
        }  # fmt: skip
    else:  # gif
        vs = container.add_stream("gif", rate=rate)
        vs.pix_fmt = "rgb8"
    vs.width, vs.height = width, height
    vs.time_base = 1 / rate
    if fmt != "gif":
        _tag_bt709(vs.codec_context)
    return vs


#: The sampling rates AAC has (ISO/IEC 14496-3 sampling_frequency_index), Hz.
AAC_RATES = (96000, 88200, 64000, 48000, 44100, 32000, 24000, 22050, 16000, 12000, 11025, 8000)


def aac_rate(sample_rate: int) -> int:
    """The AAC rate audio at ``sample_rate`` Hz is encoded at: its own when AAC has it, else
    the lowest AAC rate at or above it, at most 48 kHz (192 and 384 kHz recordings are
    resampled to 48 kHz, a 5 Hz test tone to 8 kHz).

    >>> aac_rate(24000), aac_rate(22050), aac_rate(5), aac_rate(100), aac_rate(25000)
    (24000, 22050, 8000, 8000, 32000)
    >>> aac_rate(192000), aac_rate(384000), aac_rate(96000)
    (48000, 48000, 96000)
    """
    if sample_rate in AAC_RATES:
        return int(sample_rate)
    above = [r for r in AAC_RATES if sample_rate <= r <= 48000]
    return min(above) if above else 48000


def _to_aac_rate(audio: np.ndarray, sample_rate: int) -> tuple[np.ndarray, int]:
    """``audio`` resampled to :func:`aac_rate` (polyphase, scipy); unchanged at an AAC rate.

    FFmpeg's AAC encoder refuses other rates (``avcodec_open2`` error 22), and its resampler
    gives no samples at all from a 1 or 5 Hz input, so the resampling is done here.
    """
    rate = aac_rate(sample_rate)
    if rate == sample_rate or audio.size == 0:
        return audio, sample_rate
    out = resample(audio, sample_rate, rate)
    log.info("audio at %d Hz resampled to %d Hz for AAC", sample_rate, rate)
    return np.clip(out, -1.0, 1.0), rate


def _audio_stream(container, fmt: str, sample_rate: int):
    import av

    if fmt == "mp4":
        astream = container.add_stream("aac", rate=sample_rate, layout="mono")
        astream.options = dict(_AAC_OPTIONS)
        resampler = av.AudioResampler(format="fltp", layout="mono", rate=sample_rate)
    else:  # webm: Opus runs at 48 kHz
        astream = container.add_stream("libopus", rate=48000, layout="mono")
        resampler = av.AudioResampler(format="flt", layout="mono", rate=48000)
    return astream, resampler


def _write_png_folder(
    path: str | os.PathLike[str],
    frames: Iterable[np.ndarray],
    n_frames: int | None,
    audio: np.ndarray | None,
    sample_rate: int | None,
    progress: bool,
) -> Path:
    """Frames as ``frame_00000.png`` ... in a folder, built in a temporary folder and moved."""
    import cv2

    target = Path(os.fspath(path)).expanduser()
    if target.exists() and not target.is_dir():
        raise OutputError(
            f"output path {str(target)!r} is a file without extension; give .mp4, .webm, .gif or "
            "a folder for PNG frames"
        )
    parent = target.parent
    if not parent.is_dir():
        raise OutputError(
            f"cannot write {str(target)!r}: directory {str(parent)!r} does not exist; "
            "create it first"
        )
    if not os.access(parent, os.W_OK | os.X_OK) or (
        target.is_dir() and not os.access(target, os.W_OK | os.X_OK)
    ):
        raise OutputError(f"cannot write {str(target)!r}: the folder is not writable")
    bar = _progress(n_frames, progress, target.name)
    try:
        # an existing folder: its old frames are replaced, anything else the user put there stays
        with atomic_folder(target, stale="frame_*.png") as tmp:
            shape = None
            count = 0
            for k, arr in enumerate(frames):
                arr = _check_frame(arr, k, shape)
                shape = arr.shape
                bgr = cv2.cvtColor(arr, cv2.COLOR_RGB2BGR)
                ok, png = cv2.imencode(".png", bgr, [cv2.IMWRITE_PNG_COMPRESSION, 3])
                if not ok:
                    raise OutputError(f"cannot encode frame {k} for {str(target)!r}")
                # written by Python: a full disk is an OSError naming the reason
                (tmp / f"frame_{k:05d}.png").write_bytes(png.tobytes())
                count += 1
                bar.update(1)
            if count == 0:
                raise OutputError("no frames to write")
            if audio is not None and audio.size:
                import soundfile

                soundfile.write(str(tmp / "audio.wav"), audio, int(sample_rate), subtype="PCM_16")
    finally:
        bar.close()
    return target


def read_video_info(path: str | os.PathLike[str]) -> dict:
    """Frame count, rate and durations of a written video (for tests and checks).

    Returns
    -------
    dict
        ``n_frames``, ``fps`` (float, None for a PNG folder), ``duration_s`` (video: the last
        frame's end, ``n_frames / fps``), ``audio_duration_s`` (the audio track's length as the
        container states it, else decoded samples / rate; None without audio), ``width``,
        ``height``.
    """
    p = Path(os.fspath(path))
    if p.is_dir():
        import cv2

        files = sorted(p.glob("frame_*.png"))
        h = w = None
        if files:
            h, w = cv2.imread(str(files[0])).shape[:2]
        audio_s = None
        if (p / "audio.wav").exists():
            import soundfile

            audio_s = float(soundfile.info(str(p / "audio.wav")).duration)
        return dict(
            n_frames=len(files),
            fps=None,
            duration_s=None,
            audio_duration_s=audio_s,
            width=w,
            height=h,
        )
    import av

    with av.open(str(p)) as c:
        vs = c.streams.video[0]
        rate = vs.average_rate or vs.guessed_rate or vs.base_rate
        pts = []
        for frame in c.decode(video=0):
            pts.append(float(frame.pts * frame.time_base) if frame.pts is not None else None)
        n = len(pts)
        fps = float(rate) if rate else None
        audio_s = None
        if c.streams.audio:
            ast = c.streams.audio[0]
            if ast.duration is not None and ast.time_base is not None:
                # the container's own length of the track (MP4 edit list: no AAC padding)
                audio_s = float(ast.duration * ast.time_base)
            else:
                with av.open(str(p)) as c2:
                    samples, sr = 0, None
                    for af in c2.decode(audio=0):
                        samples += af.samples
                        sr = af.sample_rate
                    audio_s = samples / sr if sr else 0.0
        first = pts[0] if pts and pts[0] is not None else 0.0
        last = pts[-1] if pts and pts[-1] is not None else 0.0
        if fps and n > 1 and last > first:
            fps = (n - 1) / (last - first)  # the rate the frames are really shown at
        duration = (last - first) + (1.0 / fps if fps else 0.0)
        return dict(
            n_frames=n, fps=fps, duration_s=duration, audio_duration_s=audio_s,
            width=vs.codec_context.width, height=vs.codec_context.height,
        )  # fmt: skip


def _register() -> None:
    from . import EXPORTERS, Exporter

    if "video" not in EXPORTERS.names():
        EXPORTERS.add(
            "video",
            Exporter(
                "video", (".mp4", ".webm", ".gif"), write_video, "frames, fps, audio, sample_rate"
            ),
        )


_register()
