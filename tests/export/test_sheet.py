"""Contact sheets: layout, labels, atomic output."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from ttvs.errors import OutputError
from ttvs.export import compose_sheet, write_sheet


def _imgs(n, h=40, w=50):
    return [np.full((h, w, 3), (10 * k, 100, 200), np.uint8) for k in range(n)]


def test_grid_layout_and_cells(tmp_path):
    imgs = _imgs(26)
    labels = [f"V{k}" for k in range(26)]
    out = write_sheet(tmp_path / "s.png", imgs, labels, columns=7, title="26 visemes")
    sheet = cv2.cvtColor(cv2.imread(str(out)), cv2.COLOR_BGR2RGB)
    assert sheet.shape[1] == 7 * 50 + 8 * 6
    assert sheet.shape == compose_sheet(imgs, labels, columns=7, title="26 visemes").shape
    # each image is placed intact; the first cell sits under the title
    ys, xs = np.nonzero((sheet == (0, 100, 200)).all(axis=2))
    assert ys.size == 40 * 50  # image 0 appears once, whole
    assert xs.min() == 6


def test_labels_are_drawn_under_each_image():
    imgs = _imgs(3)
    plain = compose_sheet(imgs, ["", "", ""], columns=3)
    labelled = compose_sheet(imgs, ["F_a", "I_bpm", "REST"], columns=3)
    diff = np.any(plain != labelled, axis=2)
    ys, xs = np.nonzero(diff)
    assert ys.min() >= 6 + 40  # below the images
    for c in range(3):
        x0 = 6 + c * 56
        assert diff[:, x0 : x0 + 50].any()


def test_bad_input_and_paths(tmp_path):
    with pytest.raises(OutputError):
        write_sheet(tmp_path / "s.jpg", _imgs(2), ["a", "b"])
    with pytest.raises(OutputError):
        write_sheet(tmp_path / "missing" / "s.png", _imgs(2), ["a", "b"])
    with pytest.raises(ValueError):
        write_sheet(tmp_path / "s.png", _imgs(2), ["a"])
    assert list(tmp_path.iterdir()) == []


def test_hanzi_labels_with_and_without_a_cjk_font(monkeypatch):
    from ttvs.export import sheet as sheet_mod

    imgs = [np.full((64, 64, 3), 200, np.uint8)] * 2
    labels = ["你 ni3 I_dtn", "好 hao3 F_ao"]
    monkeypatch.setattr(sheet_mod, "_cjk_font", lambda: None)
    plain = sheet_mod.compose_sheet(imgs, labels, columns=2)
    ascii_only = sheet_mod.compose_sheet(imgs, ["ni3 I_dtn", "hao3 F_ao"], columns=2)
    np.testing.assert_array_equal(plain, ascii_only)  # the hanzi are left out, nothing else
    monkeypatch.undo()
    if sheet_mod._cjk_font() is not None:
        drawn = sheet_mod.compose_sheet(imgs, labels, columns=2)
        assert drawn.shape == plain.shape and not np.array_equal(drawn, plain)


@pytest.mark.parametrize("hanzi", [False, True])
def test_long_labels_stay_inside_their_cells(hanzi):
    """A label wider than its 256 px cell (a side view sheet's ``chang2 chang2 I_zhchshr``, drawn
    about 310 px wide before) is drawn smaller: no ink beyond its cell, none over the next."""
    from ttvs.export import sheet as sheet_mod

    if hanzi and sheet_mod._cjk_font() is None:
        pytest.skip("no CJK font installed")
    w = 256
    imgs = [np.full((64, w, 3), 255, np.uint8)] * 3
    text = "长 chang2 I_zhchshr" if hanzi else "chang2 chang2 I_zhchshr"
    labels = [text, "wu3 F_u", text + " -ng"]
    sheet = compose_sheet(imgs, labels, columns=3)
    ink = np.any(sheet < 128, axis=2)[6 + 64 :]  # the label band, below the images
    ys, xs = np.nonzero(ink)
    assert xs.size > 0
    for c in range(3):
        x0 = 6 + c * (w + 6)
        cell = (xs >= x0 - 6) & (xs < x0 + w + 6)
        inside = (xs[cell] >= x0) & (xs[cell] < x0 + w)
        assert cell.any() and inside.all(), f"cell {c}: ink outside [{x0}, {x0 + w})"
    # the margins between the cells stay blank
    for c in range(1, 3):
        x0 = 6 + c * (w + 6)
        assert not ink[:, x0 - 6 : x0].any()
