"""CSV track, PNG plot and WAV writers; the EXPORTERS registry."""

from __future__ import annotations

import csv
import struct

import numpy as np
import pytest
import soundfile

from ttvs import timebase
from ttvs.errors import DataFileError, OutputError
from ttvs.export import (
    EXPORTERS,
    exporter_for_path,
    read_audio,
    write_csv,
    write_plot,
    write_wav,
)
from ttvs.export.plot import MAX_PLOT_S, SIZE_PX
from ttvs.types import N_FAPS, VISEME_FAPS, FapTrack, Keyframe

from .builders import make_track

# --- CSV ------------------------------------------------------------------------------------------


def test_csv_columns_and_rows(tmp_path, track):
    out = tmp_path / "t.csv"
    write_csv(out, track)
    with open(out, newline="") as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["frame", "t_s", *(f"FAP{k}" for k in VISEME_FAPS)]
    body = np.array(rows[1:], dtype=float)
    assert body.shape == (track.n_frames, 2 + 28)
    np.testing.assert_array_equal(body[:, 0], np.arange(track.n_frames))
    np.testing.assert_allclose(body[:, 1], timebase.frame_times(track.n_frames, 25.0), atol=1e-6)
    np.testing.assert_allclose(body[:, 2:], track.values[:, np.array(VISEME_FAPS) - 1], atol=0.005)


def test_csv_only_masked_and_never_fap1_2(tmp_path):
    mask = np.zeros(N_FAPS, bool)
    mask[[0, 1, 18, 2]] = True  # FAPs 1, 2, 19, 3
    values = np.full((2, N_FAPS), -0.001)
    out = tmp_path / "m.csv"
    write_csv(out, FapTrack(30.0, values, mask))
    assert out.read_text().splitlines() == [
        "frame,t_s,FAP3,FAP19",
        "0,0.000000,0.00,0.00",
        "1,0.033333,0.00,0.00",
    ]


# --- plot -----------------------------------------------------------------------------------------


def _png_size(path) -> tuple[int, int]:
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    assert data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


def test_plot_png(tmp_path, track, keyframes, timeline):
    out = tmp_path / "p.png"
    write_plot(out, track, keyframes, timeline)
    assert _png_size(out) == SIZE_PX
    assert out.stat().st_size > 20_000  # curves and labels, not a blank canvas
    assert [p.name for p in tmp_path.iterdir()] == ["p.png"]


def test_plot_without_keyframes_or_timeline_and_custom_size(tmp_path, track):
    out = tmp_path / "p.png"
    write_plot(out, track, size_px=(800, 400))
    assert _png_size(out) == (800, 400)


def test_plot_long_input_is_capped(tmp_path):
    # one hour at 25 fps with a keyframe every 0.1 s
    n = timebase.n_frames(3600.0, 25.0)
    track = make_track(n=n, fps=25.0)
    kfs = [Keyframe(t, "F_a", "final", None, np.zeros(28)) for t in np.arange(0.0, 3600.0, 0.1)]
    out = tmp_path / "long.png"
    write_plot(out, track, kfs, None)
    assert _png_size(out) == SIZE_PX
    assert MAX_PLOT_S < 3600.0


def test_plot_single_frame(tmp_path):
    mask = np.zeros(N_FAPS, bool)
    mask[2] = True
    out = tmp_path / "one.png"
    write_plot(out, FapTrack(25.0, np.zeros((1, N_FAPS)), mask))
    assert _png_size(out) == SIZE_PX


# --- WAV ------------------------------------------------------------------------------------------


def test_wav_16bit_round_trip(tmp_path):
    sr = 24000
    t = np.arange(sr // 10) / sr
    audio = (0.5 * np.sin(2 * np.pi * 440 * t)).astype(np.float32)
    audio[0], audio[1] = 1.7, -3.0  # clipped
    out = tmp_path / "a.wav"
    write_wav(out, audio, sr)
    info = soundfile.info(str(out))
    assert (info.samplerate, info.channels, info.subtype, info.frames) == (
        sr,
        1,
        "PCM_16",
        sr // 10,
    )
    back, sr2 = read_audio(out)
    assert sr2 == sr and back.dtype == np.float32 and back.shape == audio.shape
    assert back[0] == pytest.approx(32767 / 32768) and back[1] == -1.0
    np.testing.assert_allclose(back[2:], audio[2:], atol=1 / 32768 + 1e-7)


def test_wav_rejects_bad_input(tmp_path):
    with pytest.raises(ValueError, match="NaN"):
        write_wav(tmp_path / "a.wav", np.array([0.0, np.nan], np.float32), 16000)
    with pytest.raises(ValueError, match="sample_rate"):
        write_wav(tmp_path / "a.wav", np.zeros(4, np.float32), 0)
    assert list(tmp_path.iterdir()) == []


def test_read_audio_stereo_mixes_down(tmp_path):
    p = tmp_path / "s.wav"
    soundfile.write(str(p), np.array([[0.5, -0.5], [0.25, 0.25]]), 8000, subtype="FLOAT")
    samples, sr = read_audio(p)
    assert sr == 8000 and samples.tolist() == [0.0, 0.25]


def test_read_audio_errors(tmp_path):
    with pytest.raises(DataFileError, match="not found"):
        read_audio(tmp_path / "none.wav")
    (tmp_path / "x.wav").write_text("not audio")
    with pytest.raises(DataFileError, match="cannot read"):
        read_audio(tmp_path / "x.wav")


# --- registry -------------------------------------------------------------------------------------


def test_registry_by_name_and_extension():
    assert {"fap", "json", "textgrid", "csv", "plot", "wav"} <= set(EXPORTERS.names())
    assert exporter_for_path("a/b.FAP").name == "fap"
    assert exporter_for_path("x.TextGrid").write is EXPORTERS.get("textgrid").write
    with pytest.raises(OutputError, match="'.xyz'"):
        exporter_for_path("out.xyz")
    with pytest.raises(OutputError, match="no extension"):
        exporter_for_path("out", choices=("fap", "csv"))
