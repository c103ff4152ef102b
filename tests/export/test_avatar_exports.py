"""Avatar exports (ARKit / Live Link Face CSV, OVR visemes, Rhubarb cues, Azure viseme events)
measured against the timeline they come from, and the one exporter registry behind the CLI flags,
``write_outputs`` and the web downloads."""

from __future__ import annotations

import csv
import json
import re

import numpy as np
import pytest
from fastapi.testclient import TestClient

from ttvs import export, pipeline
from ttvs.cli import get_parser, main
from ttvs.errors import OutputError, UsageError
from ttvs.export import ExportInput
from ttvs.export.arkit import arkit_table, arkit_values, write_arkit
from ttvs.export.azure import viseme_events
from ttvs.export.ovr import ovr_table, ovr_weights
from ttvs.export.rhubarb import mouth_cues
from ttvs.types import FapTrack
from ttvs.web import create_app

from .builders import HELD_OUT_SENTENCES

#: A paragraph with every closure kind: b/p/m, f, l, rounded u/o/ü, wide a, pauses.
PARAGRAPH = (
    "爸爸妈妈不怕风雨，每天早上跑步。 福建的朋友喜欢喝绿茶，"
    "我们一起去公园看看蝴蝶和花朵。 明年夏天，老师要带我们坐飞机去北京旅游。"
)
ARKIT_COLUMNS = 2 + 52 + 9


@pytest.fixture(scope="module")
def anim() -> pipeline.Animation:
    return pipeline.animate(pipeline.speak(PARAGRAPH, engine="silent"))


def _frame(t_s: float, fps: float, n: int) -> int:
    return int(np.clip(round(t_s * fps), 0, n - 1))


class _Target:
    """One viseme the face shows: a keyframe, or a closure hold's two keyframes (their middle)."""

    def __init__(self, t_s: float, viseme: str) -> None:
        self.t_s, self.viseme = t_s, viseme


def _shown(anim, visemes: tuple[str, ...]) -> list[_Target]:
    """The targets of ``visemes``: runs of keyframes of one viseme and syllable (a hold) as one,
    at the run's middle, so the frame checked is inside the closure."""
    out, run = [], []
    for k in [*anim.visual_keyframes, None]:
        if run and (k is None or (k.viseme, k.syllable) != (run[0].viseme, run[0].syllable)):
            if run[0].viseme in visemes:
                out.append(_Target((run[0].t_s + run[-1].t_s) / 2, run[0].viseme))
            run = []
        if k is not None:
            run.append(k)
    return out


def _cue_at(cues, t_s: float) -> str:
    for a, b, s in cues:
        if a <= t_s < b or (t_s >= b and (a, b, s) == cues[-1]):
            return s
    raise AssertionError(f"no cue at {t_s}")


# --- ARKit -----------------------------------------------------------------------------------


def test_jaw_open_follows_open_jaw(anim):
    shapes, *_ = arkit_table()
    weights, _ = arkit_values(anim.track)
    jaw = weights[:, shapes.index("JawOpen")]
    r = np.corrcoef(jaw, anim.track.values[:, 2])[0, 1]
    assert r >= 0.9, r
    assert 0.3 < jaw.max() <= 1.0


def test_arkit_closures_f_and_rounding(anim):
    shapes, *_ = arkit_table()
    w, _ = arkit_values(anim.track)
    col = {s: w[:, shapes.index(s)] for s in shapes}
    n, fps = anim.track.n_frames, anim.track.fps
    bpm = _shown(anim, ("I_bpm",))
    assert len(bpm) >= 10
    for k in bpm:
        f = _frame(k.t_s, fps, n)
        press = min(col["MouthPressLeft"][f], col["MouthPressRight"][f])
        # pressed lips, or lips closed over an open jaw (ARKit's mouthClose cancels jawOpen)
        closed = col["MouthClose"][f] >= col["JawOpen"][f] - 0.02
        assert press >= 0.5 or closed, (k.t_s, press)
    for k in _shown(anim, ("I_f",)):
        assert col["MouthRollLower"][_frame(k.t_s, fps, n)] >= 0.5, k.t_s
    for k in _shown(anim, ("F_u", "F_o")):
        f = _frame(k.t_s, fps, n)
        assert max(col["MouthFunnel"][f], col["MouthPucker"][f]) >= 0.5, (k.t_s, k.viseme)
    # a wide a is open: JawOpen above every closure's
    for k in _shown(anim, ("F_a",)):
        assert col["JawOpen"][_frame(k.t_s, fps, n)] >= 0.3
    assert ((w >= 0) & (w <= 1)).all()
    blink = col["EyeBlinkLeft"]
    assert blink.max() >= 0.8  # the blinks close the lids


def test_arkit_csv_parses_as_live_link_face(anim, tmp_path):
    out = tmp_path / "face.csv"
    pipeline.write_outputs(anim, arkit=out)
    rows = list(csv.reader(out.open(encoding="utf-8")))
    header, body = rows[0], rows[1:]
    shapes, rots, *_ = arkit_table()
    assert len(header) == ARKIT_COLUMNS
    assert header[:3] == ["Timecode", "BlendShapeCount", "EyeBlinkLeft"]
    assert header[-9:] == list(rots) == [
        "HeadYaw", "HeadPitch", "HeadRoll", "LeftEyeYaw", "LeftEyePitch", "LeftEyeRoll",
        "RightEyeYaw", "RightEyePitch", "RightEyeRoll",
    ]  # fmt: skip
    assert header[2 + 17] == "JawOpen" and header[2 + 51] == "TongueOut"
    assert len(set(header)) == ARKIT_COLUMNS
    assert len(body) == anim.track.n_frames
    assert all(r[1] == "61" and len(r) == ARKIT_COLUMNS for r in body)
    tc = re.compile(r"^\d\d:\d\d:\d\d:\d\d\.\d\d\d$")
    assert all(tc.match(r[0]) for r in body)
    assert body[25][0] == "00:00:01:00.000" and body[26][0] == "00:00:01:01.000"  # 25 fps
    vals = np.array([[float(x) for x in r[2:54]] for r in body])
    assert vals.min() >= 0.0 and vals.max() <= 1.0
    heads = np.array([[float(x) for x in r[54:57]] for r in body])
    # radians: the motion stage's few degrees of head motion
    assert 0.005 < np.abs(heads).max() < 0.2


def _rotations_from_csv(path) -> dict[str, np.ndarray]:
    rows = list(csv.DictReader(open(path, encoding="utf-8")))
    names = arkit_table()[1]
    return {n: np.array([float(r[n]) for r in rows]) for n in names}


def test_arkit_rotation_signs_and_radians(tmp_path):
    """Live Link Face's signs (arkit.toml [rotation_weights]): HeadPitch + = nod down, HeadYaw +
    = a turn to the face's own right, HeadRoll + = the top of the head to the face's own left;
    eyes as the head; |value| = the FAP angle in radians (1 AU = 1e-5 rad)."""
    v = np.zeros((6, 68))
    v[1, 47] = 3000  # FAP 48 head_pitch: nod down 0.03 rad
    v[2, 48] = 5000  # FAP 49 head_yaw: to the face's own left 0.05 rad
    v[3, 49] = 2000  # FAP 50 head_roll: top of the head to the face's own right 0.02 rad
    v[4, 22:24] = 10000  # FAPs 23/24: both eyes to the face's own left 0.1 rad
    v[5, 24:26] = 8000  # FAPs 25/26: both eyes down 0.08 rad
    track = FapTrack(25.0, v, np.ones(68, bool))
    out = tmp_path / "rot.csv"
    write_arkit(out, ExportInput(track, pipeline.Timeline((), (), 0.2, "file")))
    r = _rotations_from_csv(out)
    want = {n: np.zeros(6) for n in r}
    want["HeadPitch"][1] = 0.03  # down: positive, as ARKit's right-handed pitch
    want["HeadYaw"][2] = -0.05  # to the face's left: negative (LLF's left-handed yaw)
    want["HeadRoll"][3] = -0.02  # to the face's right: negative
    want["LeftEyeYaw"][4] = want["RightEyeYaw"][4] = -0.1
    want["LeftEyePitch"][5] = want["RightEyePitch"][5] = 0.08
    for n in r:
        assert r[n] == pytest.approx(want[n], abs=1e-6), n


def test_arkit_eyes_pair_rotations_and_shapes_as_a_live_link_face_take():
    """In a real Live Link Face take (arkit.toml: S07-001.csv, 12:27:55:57.102) a look up gives
    EyeLookUp 0.38 with EyePitch -0.166 rad, and a gaze toward the face's Left (EyeLookOutLeft,
    EyeLookInRight) negative EyeYaw on both eyes: ours pairs them the same way, at a similar
    shape-per-radian scale (0.38 / 0.166 = 2.3 per rad there)."""
    v = np.zeros((3, 68))
    v[1, 24:26] = -16600  # FAPs 25/26: both eyes up 0.166 rad
    v[2, 22:24] = 9000  # FAPs 23/24: both eyes toward the face's own left 0.09 rad
    w, rot = arkit_values(FapTrack(25.0, v, np.ones(68, bool)))
    shapes, rots, *_ = arkit_table()
    s = {n: w[:, shapes.index(n)] for n in shapes}
    r = {n: rot[:, rots.index(n)] for n in rots}
    assert r["LeftEyePitch"][1] < 0 and r["RightEyePitch"][1] < 0
    assert s["EyeLookUpLeft"][1] > 0 and s["EyeLookUpRight"][1] > 0
    per_rad = s["EyeLookUpLeft"][1] / -r["LeftEyePitch"][1]
    assert 2.3 / 1.5 < per_rad < 2.3 * 1.5, per_rad
    assert s["EyeLookOutLeft"][2] > 0 and s["EyeLookInRight"][2] > 0
    assert s["EyeLookInLeft"][2] == 0 and s["EyeLookOutRight"][2] == 0
    assert r["LeftEyeYaw"][2] < 0 and r["RightEyeYaw"][2] < 0


def test_arkit_head_follows_the_nods(anim, tmp_path):
    """On the motion stage's own nods (head down, FAP 48 rising): HeadPitch rises, in radians."""
    out = tmp_path / "face.csv"
    pipeline.write_outputs(anim, arkit=out)
    r = _rotations_from_csv(out)
    fap = anim.track.values
    for name, col, sign in (("HeadPitch", 47, 1), ("HeadYaw", 48, -1), ("HeadRoll", 49, -1)):
        assert r[name] == pytest.approx(sign * fap[:, col] * 1e-5, abs=1e-6), name
    for name, col, sign in (("LeftEyeYaw", 22, -1), ("RightEyePitch", 25, 1)):
        assert r[name] == pytest.approx(sign * fap[:, col] * 1e-5, abs=1e-6), name
    nods = [g for g in anim.gestures if g.kind == "nod"]
    assert len(nods) >= 5
    fps = anim.track.fps
    for g in nods:
        a, b = _frame(g.start_s, fps, len(fap)), _frame(g.end_s, fps, len(fap))
        peak = a + int(np.argmax(fap[a : b + 1, 47]))
        assert r["HeadPitch"][peak] - r["HeadPitch"][a] > np.radians(0.5), g.start_s


# --- OVR -------------------------------------------------------------------------------------


def test_ovr_weights_follow_the_visemes(anim, tmp_path):
    names, _ = ovr_table()
    assert names == tuple("sil PP FF TH DD kk CH SS nn RR aa E ih oh ou".split())
    n, fps = anim.track.n_frames, anim.track.fps
    w = ovr_weights(anim.visual_keyframes, n, fps)
    assert w.shape == (n, 15)
    assert np.abs(w.sum(axis=1) - 1.0).max() <= 1e-6
    assert w.min() >= 0.0

    def top(t_s):
        return names[int(np.argmax(w[_frame(t_s, fps, n)]))]

    for k in _shown(anim, ("I_bpm",)):
        assert top(k.t_s) == "PP", k.t_s
    for k in _shown(anim, ("I_f",)):
        assert top(k.t_s) == "FF", k.t_s
    for k in _shown(anim, ("F_u", "F_o")):
        assert top(k.t_s) in ("ou", "oh"), (k.t_s, k.viseme)
    assert top(0.0) == "sil" and top(anim.track.duration_s) == "sil"
    out = tmp_path / "ovr.csv"
    pipeline.write_outputs(anim, ovr=out)
    rows = list(csv.reader(out.open(encoding="utf-8")))
    assert rows[0] == ["frame", "t_s", *names]
    file_w = np.array([[float(x) for x in r[2:]] for r in rows[1:]])
    assert file_w.shape == (n, 15)
    assert np.abs(file_w.sum(axis=1) - 1.0).max() <= 1e-6
    assert np.abs(file_w - w).max() <= 2e-6


# --- Rhubarb ---------------------------------------------------------------------------------


def test_rhubarb_cues(anim, tmp_path):
    dur = anim.speech.timeline.duration_s
    cues = mouth_cues(anim.visual_keyframes, dur)
    assert cues[0][0] == 0.0 and cues[-1][1] == pytest.approx(round(dur, 2))
    for (a0, b0, s0), (a1, _, s1) in zip(cues, cues[1:], strict=False):
        assert b0 == a1 and s0 != s1 and b0 > a0  # contiguous, merged, never empty
    assert {s for *_, s in cues} <= set("ABCDEFGHX")
    for k in _shown(anim, ("I_bpm",)):
        assert _cue_at(cues, k.t_s) == "A", k.t_s
    for k in _shown(anim, ("I_f",)):
        assert _cue_at(cues, k.t_s) == "G", k.t_s
    for k in _shown(anim, ("I_l",)):
        assert _cue_at(cues, k.t_s) == "H", k.t_s
    for k in _shown(anim, ("F_u", "F_o", "F_v")):
        assert _cue_at(cues, k.t_s) == "F", k.t_s
    for k in _shown(anim, ("F_a",)):
        assert _cue_at(cues, k.t_s) == "D", k.t_s
    assert cues[0][2] == "X" and cues[-1][2] == "X"

    out = tmp_path / "cues.json"
    pipeline.write_outputs(anim, rhubarb=out, sound_file="speech.wav")
    doc = json.loads(out.read_text(encoding="utf-8"))
    assert set(doc) == {"metadata", "mouthCues"}
    assert doc["metadata"] == {"soundFile": "speech.wav", "duration": round(dur, 2)}
    assert all(set(c) == {"start", "end", "value"} for c in doc["mouthCues"])
    assert [(c["start"], c["end"], c["value"]) for c in doc["mouthCues"]] == cues
    assert re.search(r'"start": \d+\.\d\d, "end": \d+\.\d\d', out.read_text())  # 0.01 s

    tsv = tmp_path / "cues.tsv"
    pipeline.write_outputs(anim, rhubarb=tsv)
    lines = tsv.read_text(encoding="utf-8").splitlines()
    assert all(re.fullmatch(r"\d+\.\d\d\t[A-HX]", ln) for ln in lines)
    assert [ln.split("\t") for ln in lines] == [[f"{a:.2f}", s] for a, _, s in cues]


# --- Azure -----------------------------------------------------------------------------------


def test_azure_viseme_events(anim, tmp_path):
    tl = anim.speech.timeline
    out = tmp_path / "visemes.json"
    pipeline.write_outputs(anim, azure=out)
    events = json.loads(out.read_text(encoding="utf-8"))
    assert events == [{"VisemeId": v, "AudioOffset": t} for v, t in viseme_events(tl)]
    assert all(set(e) == {"VisemeId", "AudioOffset"} for e in events)
    assert all(isinstance(e["AudioOffset"], int) for e in events)
    ticks = [e["AudioOffset"] for e in events]
    assert ticks[0] == 0 and all(b > a for a, b in zip(ticks, ticks[1:], strict=False))
    assert ticks[-1] < tl.duration_s * 1e7  # ticks of 100 ns
    assert all(0 <= e["VisemeId"] <= 21 for e in events)
    by_tick = {e["AudioOffset"]: e["VisemeId"] for e in events}
    want = {"b": 21, "p": 21, "m": 21, "f": 18, "l": 14}
    checked = 0
    for p in tl.phones:
        if p.kind == "initial" and p.label in want:
            assert by_tick.get(round(p.start_s * 1e7)) == want[p.label], (p.label, p.start_s)
            checked += 1
        if p.kind == "pause" and p.end_s - p.start_s > 0.05:
            assert by_tick.get(round(p.start_s * 1e7), 0) == 0
    assert checked >= 15
    assert events[-1]["VisemeId"] == 0  # ends at rest


def test_neural_voice_sentence(tmp_path):
    """One sentence of the neural voice: closures, f and rounding in every format."""
    anim = pipeline.animate(pipeline.speak("爸爸不怕风，我们去旅游。", engine="fastspeech2"))
    names, _ = ovr_table()
    n, fps = anim.track.n_frames, anim.track.fps
    w = ovr_weights(anim.visual_keyframes, n, fps)
    cues = mouth_cues(anim.visual_keyframes, anim.speech.timeline.duration_s)
    shapes, *_ = arkit_table()
    ak, _ = arkit_values(anim.track)
    for k in _shown(anim, ("I_bpm",)):
        f = _frame(k.t_s, fps, n)
        assert names[int(np.argmax(w[f]))] == "PP" and _cue_at(cues, k.t_s) == "A"
        assert ak[f, shapes.index("MouthPressLeft")] >= 0.5
    for k in _shown(anim, ("I_f",)):
        assert names[int(np.argmax(w[_frame(k.t_s, fps, n)]))] == "FF"
        assert _cue_at(cues, k.t_s) == "G"
    r = np.corrcoef(ak[:, shapes.index("JawOpen")], anim.track.values[:, 2])[0, 1]
    assert r >= 0.9
    events = viseme_events(anim.speech.timeline)
    assert 21 in {v for v, _ in events} and 18 in {v for v, _ in events}


# --- at rest, and held-out sentences ---------------------------------------------------------


def _check_every_format(anim, tmp_path) -> dict[str, int]:
    """The issue's checks on one animation, every format; returns how many of each were seen."""
    n, fps = anim.track.n_frames, anim.track.fps
    shapes, *_ = arkit_table()
    ak, _ = arkit_values(anim.track)
    col = {s: ak[:, shapes.index(s)] for s in shapes}
    names, _ = ovr_table()
    w = ovr_weights(anim.visual_keyframes, n, fps)
    dur = anim.speech.timeline.duration_s
    cues = mouth_cues(anim.visual_keyframes, dur)
    seen = {}

    def top(t_s):
        return names[int(np.argmax(w[_frame(t_s, fps, n)]))]

    assert np.corrcoef(col["JawOpen"], anim.track.values[:, 2])[0, 1] >= 0.9
    assert ((ak >= 0) & (ak <= 1)).all()
    assert np.abs(w.sum(axis=1) - 1.0).max() <= 1e-6 and w.min() >= 0.0
    checks = {
        "I_bpm": lambda f, t: (
            (min(col["MouthPressLeft"][f], col["MouthPressRight"][f]) >= 0.5
             or col["MouthClose"][f] >= col["JawOpen"][f] - 0.02)
            and top(t) == "PP" and _cue_at(cues, t) == "A"
        ),
        "I_f": lambda f, t: (
            col["MouthRollLower"][f] >= 0.5 and top(t) == "FF" and _cue_at(cues, t) == "G"
        ),
        "I_l": lambda f, t: _cue_at(cues, t) == "H",
        "F_u": lambda f, t: (
            max(col["MouthFunnel"][f], col["MouthPucker"][f]) >= 0.5
            and top(t) in ("ou", "oh") and _cue_at(cues, t) == "F"
        ),
        "F_a": lambda f, t: col["JawOpen"][f] >= 0.3 and _cue_at(cues, t) == "D",
        "REST": lambda f, t: (
            col["JawOpen"][f] <= 0.05 and top(t) == "sil" and _cue_at(cues, t) == "X"
        ),
    }  # fmt: skip
    checks["F_o"] = checks["F_u"]
    checks["F_v"] = lambda f, t: _cue_at(cues, t) == "F"
    for k in _shown(anim, tuple(checks)):
        assert checks[k.viseme](_frame(k.t_s, fps, n), k.t_s), (k.viseme, k.t_s)
        seen[k.viseme] = seen.get(k.viseme, 0) + 1
    assert cues[0][2] == "X" and cues[-1][2] == "X"
    # the files, in their own terms
    out = {f: tmp_path / f"o.{f}.{x}" for f, x in
           (("arkit", "csv"), ("ovr", "csv"), ("rhubarb", "json"), ("azure", "json"))}  # fmt: skip
    pipeline.write_outputs(anim, **out)
    rows = list(csv.reader(out["arkit"].open(encoding="utf-8")))
    assert len(rows) == n + 1 and all(len(r) == ARKIT_COLUMNS and r[1] == "61" for r in rows[1:])
    rows = list(csv.reader(out["ovr"].open(encoding="utf-8")))
    assert rows[0] == ["frame", "t_s", *names] and len(rows) == n + 1
    doc = json.loads(out["rhubarb"].read_text(encoding="utf-8"))
    assert [(c["start"], c["end"], c["value"]) for c in doc["mouthCues"]] == cues
    events = json.loads(out["azure"].read_text(encoding="utf-8"))
    assert events[0] == {"VisemeId": 0, "AudioOffset": 0} and events[-1]["VisemeId"] == 0
    return seen


def test_paragraph_every_format_and_rest(anim, tmp_path):
    seen = _check_every_format(anim, tmp_path)
    assert seen["REST"] >= 6 and seen["I_bpm"] >= 10 and seen["I_f"] >= 3


@pytest.mark.parametrize("engine", ["silent", "fastspeech2"])
@pytest.mark.parametrize("text", HELD_OUT_SENTENCES)
def test_held_out_sentences_every_format(text, engine, tmp_path):
    anim = pipeline.animate(pipeline.speak(text, engine=engine))
    seen = _check_every_format(anim, tmp_path)
    assert seen["REST"] >= 2


def test_held_out_sentences_cover_the_checks(tmp_path):
    """Together the held-out set exercises every check (so none passes vacuously)."""
    total: dict[str, int] = {}
    for text in HELD_OUT_SENTENCES:
        anim = pipeline.animate(pipeline.speak(text, engine="silent"))
        for k, v in _check_every_format(anim, tmp_path).items():
            total[k] = total.get(k, 0) + v
    assert {"I_bpm", "I_f", "I_l", "F_u", "F_o", "F_v", "F_a", "REST"} <= set(total), total
    assert total["I_bpm"] >= 8 and total["I_f"] >= 4, total


# --- the registry ----------------------------------------------------------------------------


def test_cli_writes_every_avatar_format(tmp_path, capsys):
    outs = {
        "--arkit": tmp_path / "a.csv",
        "--ovr": tmp_path / "o.csv",
        "--rhubarb": tmp_path / "r.tsv",
        "--azure": tmp_path / "z.json",
    }
    argv = ["fap", "不怕", "-o", str(tmp_path / "x.fap"), "--engine", "silent"]
    for flag, p in outs.items():
        argv += [flag, str(p)]
    assert main(argv) == 0
    assert all(p.stat().st_size > 0 for p in outs.values())
    # two outputs on one file: refused before anything is written
    argv = ["fap", "不怕", "-o", str(tmp_path / "y.fap"), "--engine", "silent"]
    argv += ["--arkit", str(tmp_path / "same.csv"), "--ovr", str(tmp_path / "same.csv")]
    code = main(argv)
    err = capsys.readouterr().err
    assert code == 2 and "--ovr" in err and "--arkit" in err and "Traceback" not in err
    assert not (tmp_path / "same.csv").exists() and not (tmp_path / "y.fap").exists()
    # Rhubarb writes by extension: another is a usage error before any synthesis
    argv = ["fap", "不怕", "-o", str(tmp_path / "z.fap"), "--engine", "silent"]
    code = main([*argv, "--rhubarb", str(tmp_path / "cues.txt")])
    err = capsys.readouterr().err
    assert code == 2 and ".tsv" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "z.fap").exists() and not (tmp_path / "cues.txt").exists()


def test_output_over_input_is_refused(tmp_path, capsys):
    profile = tmp_path / "p.toml"
    profile.write_text("[visemes.F_a]\n", encoding="utf-8")
    before = profile.read_bytes()
    argv = ["fap", "你好", "-o", str(tmp_path / "x.fap"), "--engine", "silent"]
    code = main([*argv, "--profile", str(profile), "--rhubarb", str(profile)])
    err = capsys.readouterr().err
    assert code == 2 and "--rhubarb" in err and "Traceback" not in err
    assert profile.read_bytes() == before


def test_unwritable_output_leaves_nothing(anim, tmp_path):
    with pytest.raises(OutputError):
        pipeline.write_outputs(anim, arkit=tmp_path / "missing" / "a.csv")
    assert not (tmp_path / "missing").exists()
    # a .fap input has no phones: --azure is refused before anything is written
    track_only = pipeline.Animation(
        pipeline.Speech(pipeline.Timeline((), (), 1.0, "file")), (), anim.track
    )
    with pytest.raises(UsageError, match="Azure"):
        pipeline.write_outputs(track_only, arkit=tmp_path / "ok.csv", azure=tmp_path / "z.json")
    assert not (tmp_path / "ok.csv").exists()


def _dummy_writer(path, rec):
    with export.atomic_output(path) as tmp:
        tmp.write_text(f"frames {rec.track.n_frames}\n", encoding="utf-8")


def test_a_registered_format_is_everywhere(monkeypatch, tmp_path):
    dummy = export.Exporter(
        "dummy", (".txt",), _dummy_writer, "track", "dummy", "OUT.txt", "frame count",
        ("dummy.txt",), label="Dummy",
    )  # fmt: skip
    monkeypatch.setitem(export.EXPORTERS._items, "dummy", dummy)
    # the CLI has a flag for it and writes it
    sub = get_parser()._subparsers._group_actions[0].choices  # noqa: SLF001
    assert any("--dummy" in a.option_strings for a in sub["fap"]._actions)
    assert any("--dummy" in a.option_strings for a in sub["say"]._actions)
    out = tmp_path / "n.txt"
    assert main(["fap", "你好", "-o", str(tmp_path / "x.fap"), "--engine", "silent",
                 "--dummy", str(out)]) == 0  # fmt: skip
    assert out.read_text().startswith("frames ")
    # write_outputs takes it
    anim = pipeline.animate(pipeline.speak("你好", engine="silent"))
    pipeline.write_outputs(anim, dummy=tmp_path / "m.txt")
    assert (tmp_path / "m.txt").read_text() == f"frames {anim.track.n_frames}\n"
    # the web lists it and serves it
    client = TestClient(create_app(cache_dir=tmp_path / "cache"), raise_server_exceptions=False)
    d = client.post("/api/v1/speak", json={"text": "你好", "engine": "silent"}).json()
    links = {x["ext"]: x for x in d["downloads"]}
    assert links["dummy.txt"]["url"] == f"/api/v1/results/{d['id']}.dummy.txt"
    assert {"arkit.csv", "ovr.csv", "rhubarb.json", "rhubarb.tsv", "azure.json"} <= set(links)
    r = client.get(links["dummy.txt"]["url"])
    assert r.status_code == 200 and r.text.startswith("frames ")
    for ext in ("arkit.csv", "ovr.csv", "rhubarb.json", "rhubarb.tsv", "azure.json"):
        r = client.get(f"/api/v1/results/{d['id']}.{ext}?download=true")
        assert r.status_code == 200, (ext, r.text)
        assert f"ttvs-{d['id']}.{ext}" in r.headers["content-disposition"]
    assert client.get(f"/api/v1/results/{d['id']}.arkit.csv").text.startswith("Timecode,")
    assert json.loads(client.get(f"/api/v1/results/{d['id']}.rhubarb.json").text)["mouthCues"]
    assert client.get(f"/api/v1/results/{d['id']}.nope.txt").status_code == 404
    client.app.state.service.close()
