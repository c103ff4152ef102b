"""Viseme timeline JSON: exact layout and types, rounding, round trip, validation errors."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from ttvs.errors import DataFileError
from ttvs.export import (
    keyframes_from_dict,
    read_timeline_json,
    timeline_from_dict,
    timeline_to_dict,
    write_timeline_json,
)
from ttvs.types import VISEME_FAPS

PARAMS = {"fps": 25.0, "interp": "quadratic", "beta0": 0.5, "alpha": 0.3, "profile": None}


def _doc(timeline, keyframes, **kw):
    return timeline_to_dict(timeline, keyframes, fps=kw.get("fps", 25.0), params=PARAMS)


def test_exact_keys_and_types(timeline, keyframes):
    d = _doc(timeline, keyframes)
    assert list(d) == ["fps", "duration_s", "engine", "params", "syllables", "phones", "keyframes"]
    assert d["fps"] == 25 and isinstance(d["fps"], int)
    assert d["duration_s"] == 0.9 and d["engine"] == "silent"
    assert d["params"] == PARAMS
    assert [list(s) for s in d["syllables"]] == [
        ["text", "pinyin", "initial", "final", "tone", "start_s", "end_s"]
    ] * 2
    assert d["syllables"][0] == {
        "text": "你", "pinyin": "ni3", "initial": "n", "final": "i", "tone": 3,
        "start_s": 0.1, "end_s": 0.35,
    }  # fmt: skip
    assert (d["syllables"][1]["start_s"], d["syllables"][1]["end_s"]) == (0.35, 0.7)
    assert [list(p) for p in d["phones"]] == [["kind", "label", "start_s", "end_s"]] * 6
    assert [p["kind"] for p in d["phones"]] == [
        "pause", "initial", "final", "initial", "final", "pause",
    ]  # fmt: skip
    assert [p["label"] for p in d["phones"]] == ["sil", "n", "i", "h", "ao", "pau"]
    for k in d["keyframes"]:
        assert list(k) == ["t_s", "viseme", "part", "syllable", "faps"]
        assert list(k["faps"]) == [str(f) for f in VISEME_FAPS]
        assert all(isinstance(v, float) for v in k["faps"].values())
        assert k["part"] in ("initial", "final", "rest")
        assert k["syllable"] is None or isinstance(k["syllable"], int)
    assert [k["syllable"] for k in d["keyframes"]] == [None, 0, 0, 1, 1, 1, None]
    # the JSON survives a strict dump
    json.dumps(d, allow_nan=False)


def test_keyframes_sorted_and_rounded(timeline, keyframes):
    d = _doc(timeline, list(reversed(keyframes)))
    assert [k["t_s"] for k in d["keyframes"]] == [0.05, 0.14, 0.265, 0.39, 0.5, 0.62, 0.8]
    kf = keyframes[1]
    got = np.array(list(d["keyframes"][1]["faps"].values()))
    np.testing.assert_array_equal(got, np.round(kf.faps, 2))
    # times to 1e-6 s
    tl = timeline
    d2 = timeline_to_dict(
        tl, [type(kf)(0.123456789, "F_a", "final", 0, kf.faps)], fps=30, params={}
    )
    assert d2["keyframes"][0]["t_s"] == 0.123457


def test_params_become_json_values(timeline, keyframes):
    params = {
        "profile": Path("/tmp/p.toml"),
        "shape": (1, 2),
        "a": np.float32(0.5),
        "n": np.int64(3),
    }
    d = timeline_to_dict(timeline, keyframes, fps=12.5, params=params)
    assert d["params"] == {"profile": "/tmp/p.toml", "shape": [1, 2], "a": 0.5, "n": 3}
    assert d["fps"] == 12.5


def test_file_is_utf8_not_escaped(tmp_path, timeline, keyframes):
    out = tmp_path / "t.json"
    write_timeline_json(out, timeline, keyframes, fps=25.0, params=PARAMS)
    raw = out.read_bytes()
    assert "你好"[0].encode("utf-8") in raw and b"\\u" not in raw
    assert json.loads(raw.decode("utf-8")) == _doc(timeline, keyframes)


def test_round_trip(tmp_path, timeline, keyframes):
    out = tmp_path / "t.json"
    write_timeline_json(out, timeline, keyframes, fps=25.0, params=PARAMS)
    d = read_timeline_json(out)
    assert d == _doc(timeline, keyframes)
    back = keyframes_from_dict(d)
    assert len(back) == len(keyframes)
    for a, b in zip(back, keyframes, strict=True):
        assert (a.t_s, a.viseme, a.part, a.syllable) == (b.t_s, b.viseme, b.part, b.syllable)
        assert a.faps.dtype == np.float64 and a.faps.shape == (28,)
        np.testing.assert_allclose(a.faps, b.faps, atol=0.005 + 1e-9)
    tl = timeline_from_dict(d)
    assert [p.syllable for p in tl.phones] == [p.syllable for p in timeline.phones]
    assert [s.pinyin for s in tl.syllables] == ["ni3", "hao3"]
    assert tl.syllable_span(1) == timeline.syllable_span(1)
    assert (tl.duration_s, tl.engine) == (0.9, "silent")


def _write(tmp_path, d) -> Path:
    p = tmp_path / "bad.json"
    p.write_text(json.dumps(d, ensure_ascii=False), encoding="utf-8")
    return p


@pytest.mark.parametrize(
    ("mutate", "where", "what"),
    [
        (lambda d: d.pop("engine"), "top level", "'engine'"),
        (lambda d: d.update(fps="25"), "fps", "number"),
        (lambda d: d.update(fps=0), "fps", "positive"),
        (lambda d: d.update(params=[]), "params", "object"),
        (lambda d: d.update(syllables={}), "syllables", "array"),
        (lambda d: d["syllables"][1].pop("tone"), "syllables[1]", "'tone'"),
        (lambda d: d["syllables"][0].update(tone=7), "syllables[0].tone", "1-5"),
        (lambda d: d["phones"][2].update(kind="vowel"), "phones[2].kind", "'vowel'"),
        (lambda d: d["phones"][2].update(end_s=0.0), "phones[2]", "before start_s"),
        (lambda d: d["keyframes"][3].update(part="middle"), "keyframes[3].part", "'middle'"),
        (lambda d: d["keyframes"][3].update(syllable=5), "keyframes[3].syllable", "5"),
        (lambda d: d["keyframes"][3].update(syllable=True), "keyframes[3].syllable", "True"),
        (lambda d: d["keyframes"][2].update(t_s=0.0), "keyframes[2].t_s", "not after"),
        (
            lambda d: d["keyframes"][2].update(t_s=d["keyframes"][1]["t_s"]),
            "keyframes[2].t_s",
            "not after",
        ),
        (lambda d: d.update(duration_s=1e7), "duration_s", "limit"),
        (lambda d: d["keyframes"][1]["faps"].pop("44"), "keyframes[1].faps", "'44'"),
        (lambda d: d["keyframes"][1]["faps"].update({"2": 1.0}), "keyframes[1].faps", "2"),
        (lambda d: d["keyframes"][1]["faps"].update({"3": "a"}), "keyframes[1].faps.3", "number"),
        (lambda d: d["keyframes"].__setitem__(0, 5), "keyframes[0]", "object"),
    ],
)
def test_validation_errors(tmp_path, timeline, keyframes, mutate, where, what):
    d = _doc(timeline, keyframes)
    mutate(d)
    with pytest.raises(DataFileError, match=what) as info:
        read_timeline_json(_write(tmp_path, d))
    assert info.value.row == where


def test_not_json_and_missing(tmp_path):
    p = tmp_path / "x.json"
    p.write_text('{\n "fps": 25,\n oops\n}')
    with pytest.raises(DataFileError, match="not valid JSON") as info:
        read_timeline_json(p)
    assert info.value.row == "line 3"
    with pytest.raises(DataFileError, match="not found"):
        read_timeline_json(tmp_path / "none.json")
    p.write_text("[1, 2]")
    with pytest.raises(DataFileError, match="object"):
        read_timeline_json(p)


def test_golden_file(tmp_path, timeline, keyframes):
    """Byte-exact layout: one line per syllable, phone and keyframe (reviewed by eye once)."""
    golden = Path(__file__).resolve().parents[1] / "data" / "export" / "nihao.json"
    out = tmp_path / "nihao.json"
    write_timeline_json(
        out, timeline, keyframes, fps=25.0, params={"interp": "quadratic", "alpha": 0.3}
    )
    assert out.read_bytes() == golden.read_bytes()
    assert json.loads(golden.read_text(encoding="utf-8"))["keyframes"][4]["faps"]["3"] == 537.68
