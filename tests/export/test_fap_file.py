"""MPEG-4 .fap writer and reader: golden file, exact header, round trips, real files, dialects."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ttvs.errors import DataFileError
from ttvs.export import read_fap, write_fap
from ttvs.export.fap_file import format_fps, header_name, round_fap
from ttvs.types import N_FAPS, VISEME_COLUMNS, FapTrack

from .builders import make_track

GOLDEN = Path(__file__).resolve().parents[1] / "data" / "export"


def _mask(*faps: int) -> np.ndarray:
    m = np.zeros(N_FAPS, dtype=bool)
    m[np.array(faps, dtype=int) - 1] = True
    return m


def _mask_line(*faps: int, n: int = N_FAPS) -> str:
    return " ".join("1" if k in faps else "0" for k in range(1, n + 1))


def test_golden_tiny(tmp_path):
    values = np.zeros((3, N_FAPS))
    values[:, 18] = 999.0  # FAP 19 is not masked: never written
    values[1, [2, 3, 4, 43]] = [255.5, -2.5, -0.49, 100.0]
    values[2, [2, 3, 4, 43]] = [510.0, -100.0, -690.2, -400.0]
    values[:, 0] = 7.0  # FAP 1 masked below but must be dropped
    track = FapTrack(25.0, values, _mask(1, 3, 4, 5, 44), name="tiny track")
    out = tmp_path / "tiny.fap"
    write_fap(track, out)
    assert out.read_bytes() == (GOLDEN / "tiny.fap").read_bytes()


def test_golden_reads_back(tmp_path):
    t = read_fap(GOLDEN / "tiny.fap")
    assert (t.n_frames, t.fps, t.name) == (3, 25.0, "tiny_track")
    assert np.flatnonzero(t.mask).tolist() == [2, 3, 4, 43]
    assert t.values[1, [2, 3, 4, 43]].tolist() == [256, -3, 0, 100]
    assert t.values[2, [2, 3, 4, 43]].tolist() == [510, -100, -690, -400]
    assert np.count_nonzero(t.values[0]) == 0


@pytest.mark.parametrize(
    ("fps", "name", "n", "header"),
    [
        (25.0, "nihao", 23, "2.1 nihao 25 23"),
        (30, "a b\tc", 5, "2.1 a_b_c 30 5"),
        (60.0, "", 1, "2.1 ttvs 60 1"),
        (29.97, "x", 2, "2.1 x 29.97 2"),
    ],
)
def test_header_exact(tmp_path, fps, name, n, header):
    track = make_track(n=n, fps=fps)
    out = tmp_path / "h.fap"
    write_fap(FapTrack(fps, track.values, track.mask, name=name), out)
    lines = out.read_text().split("\n")
    assert lines[0] == header
    assert len(lines[0].split()) == 4
    assert lines[-1] == ""  # ends with a newline
    assert len(lines) == 1 + 2 * n + 1


def test_layout_every_frame(tmp_path, track):
    out = tmp_path / "t.fap"
    write_fap(track, out)
    lines = out.read_text().splitlines()
    assert len(lines) == 1 + 2 * track.n_frames
    mask_lines = lines[1::2]
    value_lines = lines[2::2]
    assert len(set(mask_lines)) == 1  # constant mask
    flags = mask_lines[0].split()
    assert len(flags) == 68 and flags[0] == flags[1] == "0"
    assert [i for i, f in enumerate(flags) if f == "1"] == VISEME_COLUMNS.tolist()
    for k, line in enumerate(value_lines):
        toks = line.split()
        assert toks[0] == str(k)
        assert len(toks) == 1 + 28
        assert all(t.lstrip("-").isdigit() for t in toks)  # integers only
    assert "#" not in out.read_text()


@pytest.mark.parametrize("seed", range(5))
def test_round_trip_random_integers(tmp_path, seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 200))
    mask = rng.random(N_FAPS) < 0.5
    mask[:2] = False
    values = np.where(mask, rng.integers(-2000, 2000, (n, N_FAPS)), 0).astype(float)
    fps = float(rng.choice([12.0, 25.0, 30.0, 60.0]))
    track = FapTrack(fps, values, mask, name=f"seed{seed}")
    out = tmp_path / "r.fap"
    write_fap(track, out)
    back = read_fap(out)
    assert back.n_frames == n
    assert back.fps == fps
    assert back.name == f"seed{seed}"
    np.testing.assert_array_equal(back.mask, mask)
    np.testing.assert_array_equal(back.values, values)
    # and a second generation is byte-identical
    out2 = tmp_path / "r2.fap"
    write_fap(back, out2)
    assert out2.read_bytes() == out.read_bytes()


def test_round_trip_float_track_is_rounded(tmp_path, track):
    out = tmp_path / "f.fap"
    write_fap(track, out)
    back = read_fap(out)
    expected = np.zeros_like(track.values)
    expected[:, track.mask] = round_fap(track.values[:, track.mask])
    np.testing.assert_array_equal(back.values, expected)
    np.testing.assert_array_equal(back.mask, track.mask)


def test_round_half_away_from_zero():
    assert round_fap(np.array([0.5, 1.5, 2.5, -0.5, -1.5, -2.5, 0.49999, -0.49999])).tolist() == [
        1, 2, 3, -1, -2, -3, 0, 0,
    ]  # fmt: skip


def test_format_helpers():
    assert format_fps(25.0) == "25" and format_fps(12.5) == "12.5"
    assert header_name("  ") == "ttvs" and header_name("a  b") == "a_b"


def test_writer_rejects_nan_and_leaves_nothing(tmp_path, track):
    values = track.values.copy()
    values[3, 2] = np.nan
    out = tmp_path / "nan.fap"
    with pytest.raises(ValueError, match="FAP 3 at frame 3"):
        write_fap(FapTrack(25.0, values, track.mask), out)
    assert list(tmp_path.iterdir()) == []


def test_writer_rejects_bad_shapes(tmp_path):
    with pytest.raises(ValueError, match="shape|mask"):
        write_fap(FapTrack(25.0, np.zeros((3, 28)), np.ones(28, bool)), tmp_path / "x.fap")


# --- real files -----------------------------------------------------------------------------------


def test_xface_sample(shared):
    t = read_fap(shared / "data" / "fap-samples" / "xface_test.fap")
    assert (t.n_frames, t.fps) == (43, 25.0)
    masked = set(np.flatnonzero(t.mask) + 1)
    expected = {*range(3, 21), *range(23, 27), *range(31, 43), *range(48, 61), 63}
    assert masked == expected
    # frame 1: "1 0 8 10 1 1 8 8 10 10 ..." (FAP 3, 4, 5, 6, 7, 8, 9, 10, 11)
    assert t.values[1, 2:11].tolist() == [0, 8, 10, 1, 1, 8, 8, 10, 10]
    # frame 22: "22 25 -80 61 57 57 ..."
    assert t.values[22, 2:7].tolist() == [25, -80, 61, 57, 57]
    # frame 42 (last): "42 80 -90 -103 69 69 ..."
    assert t.values[42, 2:7].tolist() == [80, -90, -103, 69, 69]
    assert t.values[:, 2].max() == 315.0  # open_jaw 0 -> 315 (data README)


def test_crystal_sample(shared):
    t = read_fap(shared / "data" / "fap-samples" / "crystal_basic_emotion.fap")
    assert (t.n_frames, t.fps, t.name) == (13, 25.0, "Xface::FapFile")
    # frame 0 masks FAPs 4 5 8 9 10 11 51 52 55 56 57 58, all 10; FAP 6 unmasked -> 0
    assert t.values[0, [3, 4, 7, 8, 9, 10, 50, 51, 54, 55, 56, 57]].tolist() == [10.0] * 12
    assert t.values[0, 5] == 0.0
    # frame 1: "1 -154.8 -44.8 80 80 ..." for FAPs 4, 5, 6, 7 (floats kept)
    assert t.values[1, 3:7].tolist() == [-154.8, -44.8, 80.0, 80.0]
    # frame 3 has its own mask: FAP 8 = -184.8, FAP 39 = -29.1255, FAP 60 = 83.2, FAP 9 off
    assert t.values[3, 7] == -184.8
    assert t.values[3, 38] == -29.1255
    assert t.values[3, 59] == 83.2
    assert t.values[3, 8] == 0.0
    assert t.mask[8]  # FAP 9 is masked in other frames: the union


# --- dialects other tools write ------------------------------------------------------------------


def test_tolerant_whitespace_comments_floats_changing_mask(tmp_path):
    text = (
        "# written by hand\r\n"
        "2.0\tmessy\t25\t3\r\n"
        f"{_mask_line(3, 5)}\r\n"
        "0\t1.5\t-2\r\n"
        "\r\n"
        "# a comment between frames (Crystal's own files do this)\r\n"
        f"  {_mask_line(3, 44)}  \r\n"
        "1 3 4.25\r\n"
        f"{_mask_line()}\r\n"
        "2\r\n"
    )
    p = tmp_path / "messy.fap"
    p.write_bytes(text.encode())
    t = read_fap(p)
    assert (t.n_frames, t.fps, t.name) == (3, 25.0, "messy")
    assert np.flatnonzero(t.mask).tolist() == [2, 4, 43]
    assert t.values[0, [2, 4, 43]].tolist() == [1.5, -2.0, 0.0]
    assert t.values[1, [2, 4, 43]].tolist() == [3.0, 0.0, 4.25]
    assert np.count_nonzero(t.values[2]) == 0


def test_greta_69_flags_and_name_with_space(tmp_path):
    # Greta: the header name has a space, 69 mask flags (the last is a spare slot),
    # and a masked spare slot puts one more value at the end of the line.
    text = (
        "2.1 AU Interpolation_2 25 2\n"
        f"{_mask_line(3, 4, 69, n=69)}\n"
        "0 100 -20 5\n"
        f"{_mask_line(3, n=69)}\n"
        "1 50\n"
    )
    p = tmp_path / "AU Interpolation_2.fap"
    p.write_text(text)
    t = read_fap(p)
    assert (t.n_frames, t.name) == (2, "AU Interpolation_2")
    assert np.flatnonzero(t.mask).tolist() == [2, 3]
    assert t.values[0, [2, 3]].tolist() == [100, -20]
    assert t.values[1, [2, 3]].tolist() == [50, 0]


def test_fap1_fap2_fields_are_skipped(tmp_path):
    text = (
        "2.1 hl 25 3\n"
        # Xface / reference encoder: FAP 1 = 4 tokens, FAP 2 = 6 tokens
        f"{_mask_line(1, 2, 3)}\n"
        "0 10 1 40 0 1 63 0 0 0 0 255\n"
        f"{_mask_line(1, 3)}\n"
        "1 10 1 40 0 300\n"
        # Greta: FAP 1 and FAP 2 take one token each
        f"{_mask_line(1, 2, 3)}\n"
        "2 10 1 123\n"
    )
    p = tmp_path / "hl.fap"
    p.write_text(text)
    t = read_fap(p)
    assert np.flatnonzero(t.mask).tolist() == [2]  # FAPs 1 and 2 are not kept
    assert t.values[:, 2].tolist() == [255, 300, 123]
    assert np.count_nonzero(t.values[:, :2]) == 0


def test_missing_frame_numbers_hold_previous(tmp_path):
    m = _mask_line(3)
    p = tmp_path / "gap.fap"
    p.write_text(f"2.1 g 25 4\n{m}\n0 5\n{m}\n1 6\n{m}\n3 8\n")
    t = read_fap(p)
    assert t.values[:, 2].tolist() == [5, 6, 6, 8]


@pytest.mark.parametrize(
    ("text", "line", "what"),
    [
        ("", None, "empty"),
        ("# only a comment\n", None, "empty"),
        ("2.1 x\n", 1, "header"),
        ("two x 25 1\n", 1, "version"),
        ("2.1 x fast 1\n", 1, "fps"),
        ("2.1 x 0 1\n", 1, "positive"),
        ("2.1 x 25 many\n", 1, "frame count"),
        ("2.1 x 25 1\n", None, "no frames"),
        ("2.1 x 25 1\n" + " ".join(["0"] * 67) + "\n0\n", 2, "67 flags"),
        ("2.1 x 25 1\n" + _mask_line(3).replace("0", "2", 1) + "\n0 1\n", 2, "'2'"),
        ("2.1 x 25 1\n" + _mask_line(3) + "\n", 2, "without a value line"),
        ("2.1 x 25 1\n" + _mask_line(3) + "\n0 1 2\n", 3, "3 tokens"),
        ("2.1 x 25 1\n" + _mask_line(3) + "\n0\n", 3, "1 tokens"),
        ("2.1 x 25 1\n" + _mask_line(3) + "\n0 abc\n", 3, "'abc'"),
        ("2.1 x 25 1\n" + _mask_line(3) + "\n0 nan\n", 3, "finite"),
        ("2.1 x 25 1\n" + _mask_line(3) + "\nzero 1\n", 3, "frame number"),
        ("2.1 x 25 2\n" + _mask_line(3) + "\n1 1\n" + _mask_line(3) + "\n0 1\n", 5, "order"),
        ("2.1 x 25 2\n" + _mask_line(3) + "\n-1 1\n", 3, "order"),
        ("2.1 x 25 2\n" + _mask_line(3) + "\n0 1\n" + _mask_line(3) + "\n99999 1\n", 5, "beyond"),
    ],
)
def test_malformed(tmp_path, text, line, what):
    p = tmp_path / "bad.fap"
    p.write_text(text)
    with pytest.raises(DataFileError, match=what) as info:
        read_fap(p)
    assert info.value.row == line
    assert str(p) in str(info.value)
    assert "\n" not in str(info.value)


def test_missing_and_binary_files(tmp_path):
    with pytest.raises(DataFileError, match="not found"):
        read_fap(tmp_path / "nope.fap")
    (tmp_path / "b.fap").write_bytes(b"\x00\x01\x02binary")
    with pytest.raises(DataFileError, match="binary"):
        read_fap(tmp_path / "b.fap")
    with pytest.raises(DataFileError, match="directory"):
        read_fap(tmp_path)


def test_the_masks_the_readme_lists(tmp_path):
    # README's .fap row said "the 28 viseme FAPs plus the eyelids 19-22", but the default mode
    # also writes the motion stage's FAPs (QA): the row now lists them; this keeps it true.
    from ttvs import pipeline

    sp = pipeline.speak("你好世界", engine="silent")
    viseme = set(range(3, 15)) | {16, 17} | set(range(44, 48)) | set(range(51, 61))
    assert len(viseme) == 28
    cases = {
        "default": (
            pipeline.AnimationParams(),
            viseme | set(range(19, 27)) | set(range(31, 43)) | {48, 49, 50},
        ),  # fmt: skip
        "still": (pipeline.AnimationParams(still=True), viseme | set(range(19, 23))),
        "paper": (pipeline.AnimationParams(paper=True), viseme | set(range(19, 23))),
        "still, no blink": (pipeline.AnimationParams(still=True, blink=False), viseme),
    }
    for what, (params, want) in cases.items():
        out = tmp_path / "m.fap"
        pipeline.write_outputs(pipeline.animate(sp, params), fap=out)
        flags = out.read_text().splitlines()[1].split()
        assert {i + 1 for i, f in enumerate(flags) if f == "1"} == want, what
