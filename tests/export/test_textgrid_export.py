"""TextGrid export: three interval tiers covering [0, duration], read back with praatio."""

from __future__ import annotations

import pytest
from praatio import textgrid

from ttvs.export import write_textgrid
from ttvs.types import Keyframe


def _open(path):
    return textgrid.openTextgrid(str(path), includeEmptyIntervals=True)


def _entries(tg, name):
    return [(round(e.start, 6), round(e.end, 6), e.label) for e in tg.getTier(name).entries]


def test_round_trip(tmp_path, timeline, keyframes):
    out = tmp_path / "t.TextGrid"
    write_textgrid(out, timeline, keyframes)
    tg = _open(out)
    assert tg.tierNames == ("syllables", "phones", "visemes")
    assert (tg.minTimestamp, tg.maxTimestamp) == (0.0, 0.9)
    assert _entries(tg, "syllables") == [
        (0.0, 0.1, ""), (0.1, 0.35, "ni3"), (0.35, 0.7, "hao3"), (0.7, 0.9, ""),
    ]  # fmt: skip
    assert _entries(tg, "phones") == [
        (0.0, 0.1, "sil"), (0.1, 0.18, "n"), (0.18, 0.35, "i"),
        (0.35, 0.43, "h"), (0.43, 0.7, "ao"), (0.7, 0.9, "sil"),
    ]  # fmt: skip
    assert _entries(tg, "visemes") == [
        (0.0, 0.14, "REST"), (0.14, 0.265, "I_dtn"), (0.265, 0.39, "F_i"), (0.39, 0.5, "I_gkh"),
        (0.5, 0.62, "F_a"), (0.62, 0.8, "F_u"), (0.8, 0.9, "REST"),
    ]  # fmt: skip


def test_unsorted_and_coincident_keyframes(tmp_path, timeline, keyframes):
    extra = Keyframe(0.5, "F_o", "final", 1, keyframes[0].faps)  # same instant as F_a
    kfs = [*reversed(keyframes), extra]
    out = tmp_path / "t.TextGrid"
    write_textgrid(out, timeline, kfs)
    vis = _entries(_open(out), "visemes")
    assert vis[0][0] == 0.0 and vis[-1][1] == 0.9
    assert all(a[1] == b[0] for a, b in zip(vis, vis[1:], strict=False))  # contiguous
    assert all(e > s for s, e, _ in vis)
    assert [label for *_, label in vis].count("F_a") + [label for *_, label in vis].count(
        "F_o"
    ) == 1


def test_no_keyframes(tmp_path, timeline):
    out = tmp_path / "t.TextGrid"
    write_textgrid(out, timeline, [])
    tg = _open(out)
    assert _entries(tg, "visemes") == [(0.0, 0.9, "")]


def test_unwritable(tmp_path, timeline, keyframes):
    from ttvs.errors import OutputError

    with pytest.raises(OutputError):
        write_textgrid(tmp_path / "no" / "t.TextGrid", timeline, keyframes)
