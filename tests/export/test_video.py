"""Video writers: lengths and sync with PyAV, every format, bad paths, atomic failure."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ttvs import timebase
from ttvs.errors import OutputError
from ttvs.export import read_video_info, video_format, write_video

SR = 24000


def _audio(duration_s: float) -> np.ndarray:
    t = np.arange(timebase.seconds_to_samples(duration_s, SR)) / SR
    return (0.3 * np.sin(2 * np.pi * 220 * t)).astype(np.float32)


def _frames(n: int, size: int = 64):
    for k in range(n):
        f = np.zeros((size, size, 3), np.uint8)
        f[:, : (k * 3) % size] = (200, 80, 40)
        yield f


def _leftovers(d):
    return sorted(p.name for p in d.iterdir())


@pytest.mark.parametrize("fps", [25.0, 29.97, 60.0])
def test_mp4_frame_count_and_duration_match_the_audio(tmp_path, fps):
    dur = 1.23
    n = timebase.n_frames(dur, fps)
    out = write_video(
        tmp_path / "a.mp4", _frames(n), fps=fps, n_frames=n, audio=_audio(dur), sample_rate=SR
    )
    info = read_video_info(out)
    assert info["n_frames"] == n
    assert info["fps"] == pytest.approx(fps, rel=1e-3)
    assert info["audio_duration_s"] == pytest.approx(dur, abs=1.0 / SR)
    assert abs(info["duration_s"] - info["audio_duration_s"]) <= 1.0 / fps + 1e-6
    assert (info["width"], info["height"]) == (64, 64)
    assert _leftovers(tmp_path) == ["a.mp4"]


def test_mp4_audio_starts_at_zero_and_frames_at_k_over_fps(tmp_path):
    import av

    fps = 25.0
    n = timebase.n_frames(0.5, fps)
    out = write_video(tmp_path / "s.mp4", _frames(n), fps=fps, audio=_audio(0.5), sample_rate=SR)
    with av.open(str(out)) as c:
        pts = [float(f.pts * f.time_base) for f in c.decode(video=0)]
    with av.open(str(out)) as c:
        first_audio = next(iter(c.decode(audio=0)))
        assert float(first_audio.pts * first_audio.time_base) == pytest.approx(0.0, abs=1e-3)
    np.testing.assert_allclose(pts, timebase.frame_times(n, fps), atol=1e-3)


def test_short_frames_are_held_to_cover_the_audio(tmp_path):
    fps = 25.0
    out = write_video(tmp_path / "h.mp4", _frames(10), fps=fps, audio=_audio(1.0), sample_rate=SR)
    info = read_video_info(out)
    assert info["n_frames"] == timebase.n_frames(1.0, fps)
    assert abs(info["duration_s"] - info["audio_duration_s"]) <= 1.0 / fps + 1e-6


def test_webm_vp9_opus(tmp_path):
    import av

    fps, dur = 30.0, 0.8
    n = timebase.n_frames(dur, fps)
    out = write_video(tmp_path / "a.webm", _frames(n), fps=fps, audio=_audio(dur), sample_rate=SR)
    info = read_video_info(out)
    assert info["n_frames"] == n
    assert abs(info["duration_s"] - info["audio_duration_s"]) <= 1.0 / fps + 1e-6
    with av.open(str(out)) as c:
        assert c.streams.video[0].codec_context.name in ("vp9", "libvpx-vp9")
        assert c.streams.audio[0].codec_context.name in ("opus", "libopus")
        assert c.streams.audio[0].codec_context.sample_rate == 48000


def test_gif(tmp_path):
    n = 12
    out = write_video(tmp_path / "a.gif", _frames(n), fps=25.0, audio=_audio(0.3), sample_rate=SR)
    info = read_video_info(out)
    assert info["n_frames"] == n and info["audio_duration_s"] is None
    assert info["fps"] == pytest.approx(25.0, rel=0.02)


@pytest.mark.parametrize("name", ["frames/", "frames"])
def test_png_folder(tmp_path, name):
    target = tmp_path / name
    out = write_video(target, _frames(7), fps=25.0, audio=_audio(0.25), sample_rate=SR)
    files = sorted(p.name for p in out.iterdir())
    assert files == [f"frame_{k:05d}.png" for k in range(7)] + ["audio.wav"] or files == [
        "audio.wav"
    ] + [f"frame_{k:05d}.png" for k in range(7)]
    info = read_video_info(out)
    assert info["n_frames"] == 7 and info["width"] == 64
    assert _leftovers(tmp_path) == ["frames"]


def test_png_into_existing_folder_replaces_old_frames(tmp_path):
    d = tmp_path / "out"
    d.mkdir()
    (d / "frame_00099.png").write_bytes(b"old")
    (d / "notes.txt").write_text("keep me")
    write_video(d, _frames(3), fps=10.0)
    names = sorted(p.name for p in d.iterdir())
    assert names == ["frame_00000.png", "frame_00001.png", "frame_00002.png", "notes.txt"]


def _untouchable():
    raise AssertionError("frames were rendered before the path was checked")
    yield  # pragma: no cover


@pytest.mark.parametrize("name", ["a.avi", "a.mp3", "a.txt", "a.mov"])
def test_unsupported_extension_fails_before_any_work(tmp_path, name):
    with pytest.raises(OutputError, match="unsupported video format"):
        write_video(tmp_path / name, _untouchable(), fps=25.0)
    assert _leftovers(tmp_path) == []
    with pytest.raises(OutputError):
        video_format(name)


@pytest.mark.parametrize("name", ["nope/a.mp4", "nope/frames/", "nope/frames"])
def test_missing_directory_fails_before_any_work(tmp_path, name):
    with pytest.raises(OutputError, match="does not exist"):
        write_video(tmp_path / name, _untouchable(), fps=25.0)
    assert _leftovers(tmp_path) == []


def test_extensionless_existing_file_is_refused(tmp_path):
    (tmp_path / "video").write_bytes(b"x")
    with pytest.raises(OutputError, match="without extension"):
        write_video(tmp_path / "video", _untouchable(), fps=25.0)


def _failing(n_ok: int, exc: BaseException):
    yield from _frames(n_ok)
    raise exc


@pytest.mark.parametrize("ext", ["mp4", "webm", "gif", "dir"])
@pytest.mark.parametrize("exc", [RuntimeError("renderer broke"), KeyboardInterrupt()])
def test_exception_mid_stream_leaves_nothing(tmp_path, ext, exc):
    target = tmp_path / ("frames" if ext == "dir" else f"a.{ext}")
    with pytest.raises(type(exc)):
        write_video(target, _failing(5, exc), fps=25.0, audio=_audio(1.0), sample_rate=SR)
    assert _leftovers(tmp_path) == []


def test_failure_keeps_the_previous_file(tmp_path):
    target = tmp_path / "a.mp4"
    write_video(target, _frames(5), fps=25.0)
    before = target.read_bytes()
    with pytest.raises(RuntimeError):
        write_video(target, _failing(3, RuntimeError("x")), fps=25.0)
    assert target.read_bytes() == before and _leftovers(tmp_path) == ["a.mp4"]


def test_odd_frame_size_is_padded_for_h264(tmp_path):
    frames = (np.full((63, 65, 3), 120, np.uint8) for _ in range(3))
    info = read_video_info(write_video(tmp_path / "odd.mp4", frames, fps=25.0))
    assert (info["width"], info["height"]) == (66, 64) and info["n_frames"] == 3


def test_bad_frames_and_fps(tmp_path):
    with pytest.raises(ValueError, match="shape"):
        write_video(tmp_path / "a.mp4", iter([np.zeros((8, 8), np.uint8)]), fps=25.0)
    with pytest.raises(Exception, match="fps"):
        write_video(tmp_path / "a.mp4", _frames(2), fps=0.0)
    with pytest.raises(Exception, match="sample_rate"):
        write_video(tmp_path / "a.mp4", _frames(2), fps=25.0, audio=_audio(0.1))
    assert _leftovers(tmp_path) == []


def _reused_buffer_frames(n: int, size: int = 64):
    """Frames written into one array, as a renderer reusing its output buffer does."""
    buf = np.zeros((size, size, 3), np.uint8)
    for f in _frames(n, size):
        buf[:] = f
        yield buf


def _packets(path) -> list[bytes]:
    """The streams' packets (the Matroska muxer writes random UIDs: WebM files always differ)."""
    import av

    with av.open(str(path)) as c:
        return [bytes(p) for p in c.demux() if p.size]


@pytest.mark.parametrize("ext", ["mp4", "webm", "gif"])
def test_the_encoder_thread_writes_the_same_bytes_as_inline(tmp_path, ext, monkeypatch):
    """Converting and encoding on a second thread changes nothing the encoders get, also when
    the producer reuses one buffer for every frame: the same frames in the same order and the
    same bytes (MP4: its inputs are compared too, GIF), the same packets (WebM)."""
    from ttvs.export import video

    real = video.rgb_to_yuv420p
    runs = []
    for threaded in (True, False):
        monkeypatch.setattr(video, "ENCODE_THREAD", threaded)
        seen: list[bytes] = []

        def recording(rgb, seen=seen, **kw):
            out = real(rgb, **kw)
            seen.append(out.tobytes())
            return out

        monkeypatch.setattr(video, "rgb_to_yuv420p", recording)
        out = tmp_path / f"{threaded}.{ext}"
        audio = _audio(1.5) if ext != "gif" else None
        write_video(out, _reused_buffer_frames(40), fps=25.0, audio=audio, sample_rate=SR)
        if ext == "gif":
            runs.append(out.read_bytes())
        elif ext == "webm":
            runs.append(_packets(out))
        else:
            runs.append((seen, out.read_bytes()))
    assert runs[0] == runs[1]
    if ext == "mp4":  # every frame its own (a shared buffer would repeat the last one)
        assert len(runs[0][0]) == 40 and len(set(runs[0][0])) > 20


def test_the_same_frames_give_the_same_mp4_bytes_every_time(tmp_path):
    """Encodes of the same frames in one process are byte-identical (batch outputs are compared
    with single commands' byte for byte). With B-frames and mbtree x264 read memory it had not
    written: 64 px frames gave 2-4 different files in 10 encodes (1 in 40 at 144 x 64)."""
    from ttvs.export import video

    frames = list(_frames(40))
    files = set()
    for k in range(10):
        video.ENCODE_THREAD = bool(k % 2)  # threaded or not: the same bytes
        try:
            out = write_video(tmp_path / f"{k}.mp4", frames, fps=25.0, audio=_audio(1.5),
                              sample_rate=SR, progress=False)  # fmt: skip
        finally:
            video.ENCODE_THREAD = True
        files.add(out.read_bytes())
    assert len(files) == 1


@pytest.mark.skipif(not hasattr(os, "sched_setaffinity"), reason="needs sched_setaffinity")
def test_the_mp4_bytes_do_not_depend_on_the_cpus_the_process_may_use(tmp_path):
    """x264's default thread count follows the CPUs: pinned to one CPU it wrote other bytes
    than on two (a batch worker elsewhere would too); the writer fixes it."""
    code = (
        "import os, sys; os.sched_setaffinity(0, {min(os.sched_getaffinity(0))}); "
        "sys.path.insert(0, sys.argv[2]); import test_video as t; "
        "t.write_video(sys.argv[1], list(t._frames(40, 128)), fps=25.0, audio=t._audio(1.5), "
        "sample_rate=t.SR, progress=False)"
    )
    one = tmp_path / "one_cpu.mp4"
    subprocess.run([sys.executable, "-c", code, str(one), str(Path(__file__).parent)], check=True)
    here = write_video(tmp_path / "here.mp4", list(_frames(40, 128)), fps=25.0,
                       audio=_audio(1.5), sample_rate=SR, progress=False)  # fmt: skip
    assert one.read_bytes() == here.read_bytes()


def test_an_encoder_thread_error_stops_the_writer_and_leaves_nothing(tmp_path, monkeypatch):
    from ttvs.export import video

    calls = []

    def broken(rgb, **kw):
        calls.append(1)
        if len(calls) == 3:
            raise RuntimeError("conversion broke")
        return real(rgb, **kw)

    real = video.rgb_to_yuv420p
    monkeypatch.setattr(video, "rgb_to_yuv420p", broken)
    produced = []

    def frames():
        for f in _frames(500):
            produced.append(1)
            yield f

    with pytest.raises(RuntimeError, match="conversion broke"):
        write_video(tmp_path / "a.mp4", frames(), fps=25.0, audio=_audio(20.0), sample_rate=SR)
    assert _leftovers(tmp_path) == []
    assert len(produced) < 3 + 8 + 3  # the producer stopped soon after (queue of 8 frames)
