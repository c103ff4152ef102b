"""The motion reaches every output: .fap masks, timeline JSON gestures, TextGrid tier, CLI flags."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ttvs import export, pipeline
from ttvs.cli import main

TEXT = "今天天气很好，我们去公园散步吧。你觉得怎么样？"


@pytest.fixture(scope="module")
def anim():
    sp = pipeline.speak("[joy]" + TEXT, engine="silent")
    return pipeline.animate(sp)


def test_fap_file_carries_the_motion_faps(anim, tmp_path):
    out = tmp_path / "m.fap"
    pipeline.write_outputs(anim, fap=out)
    back = export.read_fap(out)
    for fap_no in (23, 24, 25, 26, 31, 32, 41, 42, 48, 49, 50, 59, 60):
        assert back.mask[fap_no - 1], fap_no
    assert not back.mask[0] and not back.mask[1]  # high-level FAPs 1 and 2 stay off
    np.testing.assert_allclose(back.values[:, 47:50], anim.track.values[:, 47:50], atol=0.51)
    mask_line = out.read_text().splitlines()[1].split()
    assert len(mask_line) == 68 and mask_line[:2] == ["0", "0"]


def test_timeline_json_lists_the_gestures(anim, tmp_path):
    out = tmp_path / "m.json"
    pipeline.write_outputs(anim, visemes=out)
    doc = json.loads(out.read_text())
    kinds = {g["kind"] for g in doc["gestures"]}
    assert {"nod", "brow_raise", "head_tilt", "blink", "expression"} <= kinds
    assert doc == pipeline.timeline_dict(anim)
    expr = [g for g in doc["gestures"] if g["kind"] == "expression"]
    assert expr[0]["label"] == "joy:1" and expr[0]["start_s"] == 0.0
    # a timeline JSON with gestures is still a valid input (re-animated from its syllables)
    again = pipeline.animation_from_file(out)
    assert again.track.n_frames == anim.track.n_frames
    assert np.abs(again.track.values[:, 47]).max() > 0


def test_textgrid_gets_a_gesture_tier(anim, tmp_path):
    textgrid = pytest.importorskip("praatio.textgrid")
    out = tmp_path / "m.TextGrid"
    pipeline.write_outputs(anim, textgrid=out)
    tg = textgrid.openTextgrid(str(out), includeEmptyIntervals=True)
    assert tg.tierNames[:3] == ("syllables", "phones", "visemes")
    tier = tg.getTier("gestures")
    marks = [e.label for e in tier.entries]
    assert any(m.startswith("nod ") for m in marks) and "expression joy:1" in marks
    assert len(marks) == len(anim.gestures)


def test_cli_still_and_expression(tmp_path, capsys):
    still, moving = tmp_path / "s.fap", tmp_path / "m.fap"
    assert main(["fap", TEXT, "-o", str(still), "--engine", "silent", "--still"]) == 0
    assert main(["fap", TEXT, "-o", str(moving), "--engine", "silent", "--seed", "3",
                 "--expression", "surprise:0.5"]) == 0  # fmt: skip
    s, m = export.read_fap(still), export.read_fap(moving)
    assert not s.mask[47:50].any() and not s.values[:, 30:42].any()
    assert m.mask[47:50].all() and m.values[:, 30].max() > 100  # surprise raises the brows
    assert main(["fap", TEXT, "-o", str(moving), "--expression", "happy"]) == 2
    assert "unknown expression" in capsys.readouterr().err
