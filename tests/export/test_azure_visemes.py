"""Azure viseme events against Azure's own zh-CN table (``data/export/azure.toml``, copied from
MicrosoftDocs/azure-docs): every phone of our inventory is covered, whole syllables and example
words reproduce Azure's sequences, each id is one event spread over its phone, and a held-out
sentence set is checked syllable by syllable."""

from __future__ import annotations

import json

import pytest

from ttvs import pipeline
from ttvs.export.azure import azure_table, phone_visemes, viseme_events
from ttvs.kernel.pinyin import FINALS, INITIALS, split
from ttvs.types import Timeline

from .builders import HELD_OUT_SENTENCES as HELD_OUT

ZERO_INITIAL_19 = ("a", "ai", "an", "ang", "ao", "e", "ei", "en", "o", "ou")


def _azure() -> dict:
    return azure_table()["azure"]


def _expected(initial: str, final: str) -> tuple[int, ...]:
    """A syllable's ids from Azure's table directly (no writer code): initial + final lines."""
    doc = azure_table()
    az = _azure()
    ini = tuple(az["initials"][initial]) if initial else ()
    key = doc["finals_as"].get(final, final)
    if not initial and key in az["zero_initial"]:
        return tuple(az["zero_initial"][key])
    table = az["finals"] if key in az["finals"] else doc["derived"]
    return ini + tuple(table[key])


def _events_by_syllable(tl: Timeline) -> dict[int, list[tuple[int, int]]]:
    """Each syllable's events: those from its first phone's start to its last phone's end."""
    events = viseme_events(tl)
    out = {}
    for i in range(len(tl.syllables)):
        ph = [p for p in tl.phones if p.syllable == i]
        a, b = round(ph[0].start_s * 1e7), round(ph[-1].end_s * 1e7)
        out[i] = [(v, t) for v, t in events if a <= t < b]
    return out


def _check_invariants(events: list[tuple[int, int]], tl: Timeline) -> None:
    assert events[0] == (0, 0) and events[-1][0] == 0
    ticks = [t for _, t in events]
    assert all(b > a for a, b in zip(ticks, ticks[1:], strict=False))
    assert ticks[-1] <= round(tl.duration_s * 1e7)
    assert all(0 <= v <= 21 for v, _ in events)


def test_every_initial_and_final_has_an_entry():
    az, doc = _azure(), azure_table()
    assert set(INITIALS) <= set(az["initials"])
    for f in FINALS:
        key = doc["finals_as"].get(f, f)
        assert key in az["finals"] or key in doc["derived"], f
    # our readings of Azure's keys are Azure keys; derived lines are only for what it lacks
    assert set(doc["finals_as"].values()) <= set(az["finals"])
    assert not set(doc["derived"]) & (set(az["finals"]) | set(az["zero_initial"]))
    assert set(az["zero_initial"]) == set(ZERO_INITIAL_19)
    assert all(v[0] == 19 for v in az["zero_initial"].values())


def test_whole_syllables_compose_from_initials_and_finals():
    """Azure's whole-syllable lines equal the writer's initial + final (our split of each)."""
    for syl, want in _azure()["syllables"].items():
        ini, fin = split(syl)
        got = (phone_visemes("initial", ini) if ini else ()) + phone_visemes(
            "final", fin, zero_initial=not ini
        )
        assert got == tuple(want), syl
    # the derived apical vowel is every zh/ch/sh/r/z/c/s whole syllable minus its initial
    for syl in ("zhi", "chi", "shi", "ri", "zi", "ci", "si"):
        ini, _ = split(syl)
        n = len(_azure()["initials"][ini])
        assert tuple(_azure()["syllables"][syl][n:]) == phone_visemes("final", "-i")


def test_zu_zhi_guan_xi_reproduces_azure():
    """组织关系 = zu 3 - zhi 1 - guan 1 - xi 5 (Azure's example): one event per id."""
    tl = pipeline.speak(pinyin="zu3 zhi1 guan1 xi5", engine="silent").timeline
    events = viseme_events(tl)
    _check_invariants(events, tl)
    ids = [v for v, _ in events]
    assert ids == [0, 15, 7, 7, 7, 19, 15, 6, 6, 20, 7, 2, 19, 16, 6, 6, 6, 0]
    # each phone's n ids split its span into n equal parts, in 100-ns ticks
    k = 1
    for p in tl.phones[1:-1]:
        seq = phone_visemes(p.kind, p.label)
        t0, t1 = round(p.start_s * 1e7), round(p.end_s * 1e7)
        for j, vid in enumerate(seq):
            assert events[k] == (vid, t0 + j * (t1 - t0) // len(seq)), (p.label, j)
            k += 1
    assert events[-1] == (0, round(tl.phones[-1].start_s * 1e7))  # the closing pause


@pytest.mark.parametrize("final", ZERO_INITIAL_19)
def test_zero_initial_syllables_get_the_leading_19(final):
    tl = pipeline.speak(pinyin=f"{final}1", engine="silent").timeline
    events = viseme_events(tl)
    _check_invariants(events, tl)
    ids = tuple(v for v, _ in events[1:-1])
    assert ids == tuple(_azure()["syllables"][final]) and ids[0] == 19
    # after an initial the same final has no 19 (bai 21,2,4; gou 20,8,7)
    assert phone_visemes("final", final)[0] != 19


def test_first_event_and_pauses_are_zero():
    tl = pipeline.speak("不怕，你好。", engine="silent").timeline
    events = viseme_events(tl)
    at = dict((t, v) for v, t in events)
    assert events[0] == (0, 0)
    for p in tl.phones:
        if p.kind == "pause" and p.start_s > 0:
            assert at[round(p.start_s * 1e7)] == 0, p
    # a run of id 0 is one event
    assert all(not (a == 0 and b == 0) for (a, _), (b, _) in zip(events, events[1:], strict=False))


@pytest.mark.parametrize("text", HELD_OUT)
def test_held_out_sentences(text, tmp_path):
    anim = pipeline.animate(pipeline.speak(text, engine="silent"))
    tl = anim.speech.timeline
    events = viseme_events(tl)
    _check_invariants(events, tl)
    at = dict((t, v) for v, t in events)
    by_syl = _events_by_syllable(tl)
    closures = fs = 0
    for i, s in enumerate(tl.syllables):
        ids = tuple(v for v, _ in by_syl[i])
        assert ids == _expected(s.initial, s.final), (s.pinyin, ids)
        toneless = s.pinyin.rstrip("12345")
        if toneless in _azure()["syllables"]:
            assert ids == tuple(_azure()["syllables"][toneless]), s.pinyin
        if not s.initial and s.final in ZERO_INITIAL_19:
            assert ids[0] == 19, s.pinyin
    for p in tl.phones:
        t = round(p.start_s * 1e7)
        if p.kind == "initial" and p.label in ("b", "p", "m"):
            assert at[t] == 21, (p.label, p.start_s)
            closures += 1
        if p.kind == "initial" and p.label == "f":
            assert at[t] == 18, p.start_s
            fs += 1
    out = tmp_path / "z.json"
    pipeline.write_outputs(anim, azure=out)
    assert json.loads(out.read_text(encoding="utf-8")) == [
        {"VisemeId": v, "AudioOffset": t} for v, t in events
    ]
    if text.startswith("分发"):
        assert fs == 4 and closures == 1
