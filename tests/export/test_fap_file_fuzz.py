"""Fuzzing the ``.fap`` reader: any bytes give a FapTrack or one DataFileError line.

Bounded by the "ttvs" hypothesis profile of tests/conftest.py (a fixed, derandomized set of
examples, no deadline; ``TTVS_FUZZ_EXAMPLES=5000 TTVS_FUZZ_RANDOM=1`` for a long hunt). The
examples are raw bytes, and near-valid files: a real header, mask and value lines with tokens
replaced, dropped or repeated, so the fuzzer reaches the value parser and not only the header
check.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from ttvs.export import read_fap
from ttvs.types import FapTrack

MASK = " ".join(["0", "0"] + ["1"] * 20 + ["0"] * 46)
_TOKENS = st.sampled_from(
    ["0", "1", "-1", "2.1", "nan", "inf", "-inf", "1e400", "9" * 500, "x", "", "#", "٣", "1,5",
     "0x10", "+7", "-0", "1e-400", "\t", "\x00", "\u00a0", "25", "-25", "2147483648", MASK]
)  # fmt: skip
_LINE = st.lists(_TOKENS, max_size=72).map(" ".join)


def _valid(n: int = 3) -> list[str]:
    lines = [f"2.1 fuzz 25 {n}"]
    for k in range(n):
        lines += [MASK, " ".join([str(k)] + [str(v) for v in range(20)])]
    return lines


@st.composite
def near_valid(draw) -> bytes:
    lines = _valid(draw(st.integers(1, 4)))
    for _ in range(draw(st.integers(1, 4))):
        i = draw(st.integers(0, len(lines) - 1))
        action = draw(st.sampled_from(["replace", "drop", "dup", "token", "insert"]))
        if action == "replace":
            lines[i] = draw(_LINE)
        elif action == "drop":
            del lines[i]
            if not lines:
                break
        elif action == "dup":
            lines.insert(i, lines[i])
        elif action == "insert":
            lines.insert(i, draw(_LINE))
        else:
            toks = lines[i].split(" ")
            toks[draw(st.integers(0, len(toks) - 1))] = draw(_TOKENS)
            lines[i] = " ".join(toks)
    sep = draw(st.sampled_from(["\n", "\r\n", "\r"]))
    return sep.join(lines).encode(draw(st.sampled_from(["utf-8", "latin-1"])), "replace")


def _check(tmp_path, run, data: bytes) -> None:
    p = tmp_path / "f.fap"
    p.write_bytes(data)
    track = run(lambda: read_fap(p))
    if track is None:  # a one-line ttvs error
        return
    assert isinstance(track, FapTrack)
    assert track.values.ndim == 2 and track.values.shape[1] == 68
    assert np.isfinite(track.values).all() and track.fps > 0


@given(data=st.binary(max_size=600))
def test_any_bytes(tmp_path, value_or_one_line, data):
    _check(tmp_path, value_or_one_line, data)


@given(data=near_valid())
def test_near_valid_files(tmp_path, value_or_one_line, data):
    _check(tmp_path, value_or_one_line, data)


def test_the_valid_seed_reads(tmp_path):
    p = tmp_path / "ok.fap"
    p.write_text("\n".join(_valid(3)))
    track = read_fap(p)
    assert track.n_frames == 3 and track.values[2, 2 + 19] == 19.0
