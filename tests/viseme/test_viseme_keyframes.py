"""Timeline -> keyframes: placement inside phone spans, compound split, pauses, -i, hidden."""

from __future__ import annotations

import numpy as np
import pytest

from ttvs.types import Phone, Syllable, Timeline
from ttvs.viseme import keyframes, load_visemes


def timeline(items, lead=0.0, tail=0.0):
    """items: (pinyin, initial, final, tone, initial_s, final_s); optional pauses around/between."""
    sylls, phones, t = [], [], 0.0
    if lead:
        phones.append(Phone("pause", "sil", 0.0, lead))
        t = lead
    for item in items:
        if item == "pause":
            phones.append(Phone("pause", "pau", t, t + 0.4))
            t += 0.4
            continue
        py, ini, fin, tone, di, df = item
        sylls.append(Syllable(py, py, ini, fin, tone))
        s = len(sylls) - 1
        if ini and di:
            phones.append(Phone("initial", ini, t, t + di, s))
            t += di
        phones.append(Phone("final", fin, t, t + df, s))
        t += df
    if tail:
        phones.append(Phone("pause", "sil", t, t + tail))
        t += tail
    return Timeline(tuple(sylls), tuple(phones), t, "test")


def summary(kfs):
    return [(round(k.t_s, 6), k.viseme, k.part, k.syllable) for k in kfs]


def test_single_final_and_initial_placement():
    tl = timeline([("da4", "d", "a", 4, 0.1, 0.2)])
    assert summary(keyframes(tl, load_visemes())) == [
        (0.05, "I_dtn", "initial", 0),  # middle of [0, 0.1]
        (0.19, "F_a", "final", 0),  # 0.1 + 0.45 * 0.2
        (0.3, "REST", "rest", None),  # the end
    ]


def test_compound_final_splits_span_glide_shorter():
    tl = timeline([("xian1", "x", "ian", 1, 0.1, 0.3)])
    k = summary(keyframes(tl, load_visemes()))
    # glide F_i takes 0.35 of [0.1, 0.4] = [0.1, 0.205]: keyframe at its middle 0.1525;
    # F_ai at 0.205 + 0.45 * 0.195 = 0.29275
    assert k[1] == (0.1525, "F_i", "final", 0)
    assert k[2] == (0.29275, "F_ai", "final", 0)
    # in ong the first shape is the main vowel: it takes 0.65
    tl = timeline([("dong1", "d", "ong", 1, 0.1, 0.2)])
    k = summary(keyframes(tl, load_visemes()))
    assert k[1][:2] == (0.165, "F_u") and k[2][:2] == (
        pytest.approx(0.1 + 0.13 + 0.45 * 0.07),
        "F_e",
    )


def test_keyframes_lie_inside_their_phone_spans():
    tl = timeline(
        [("ni3", "n", "i", 3, 0.08, 0.2), ("hao3", "h", "ao", 3, 0.1, 0.25), "pause",
         ("shi4", "sh", "-i", 4, 0.12, 0.18), ("jie4", "j", "ie", 4, 0.09, 0.22),
         ("wo3", "", "uo", 3, 0, 0.3)],
        lead=0.5, tail=0.6,
    )  # fmt: skip
    kfs = keyframes(tl, load_visemes())
    t = np.array([k.t_s for k in kfs])
    assert np.all(np.diff(t) > 0)
    spans = {}
    for ph in tl.phones:
        if ph.syllable is not None:
            spans.setdefault((ph.syllable, ph.kind), (ph.start_s, ph.end_s))
    for k in kfs:
        if k.part == "rest":
            continue
        s, e = spans[(k.syllable, k.part)]
        assert s < k.t_s < e, (k.viseme, k.t_s, s, e)


def test_pauses_rest_at_start_and_end_and_ramps():
    tl = timeline([("ba1", "b", "a", 1, 0.1, 0.2), "pause", ("ba1", "b", "a", 1, 0.1, 0.2)],
                  lead=0.5, tail=0.5)  # fmt: skip
    k = summary(keyframes(tl, load_visemes()))
    rests = [x[0] for x in k if x[1] == "REST"]
    # leading silence: REST at 0 and 0.12 s before speech; middle pause [0.8, 1.2]: two RESTs
    # 0.12 s inside; trailing silence [1.5, 2.0]: 0.12 s after speech ends and at the end
    assert rests == pytest.approx([0.0, 0.38, 0.92, 1.08, 1.62, 2.0])
    assert all(x[2] == "rest" and x[3] is None for x in k if x[1] == "REST")


@pytest.mark.parametrize("pause_s", [0.2, 0.3])
def test_short_pause_one_rest_in_the_middle(pause_s):
    sylls = (Syllable("八", "ba1", "b", "a", 1), Syllable("八", "ba1", "b", "a", 1))
    phones = (
        Phone("initial", "b", 0.0, 0.1, 0), Phone("final", "a", 0.1, 0.3, 0),
        Phone("pause", "pau", 0.3, 0.3 + pause_s),
        Phone("initial", "b", 0.3 + pause_s, 0.4 + pause_s, 1),
        Phone("final", "a", 0.4 + pause_s, 0.6 + pause_s, 1),
    )  # fmt: skip
    tl = Timeline(sylls, phones, 0.6 + pause_s, "test")
    rests = [k.t_s for k in keyframes(tl, load_visemes()) if k.viseme == "REST"]
    # shorter than 3 x 0.12 s: no time to close, hold and reopen -> one REST at the middle
    assert rests == pytest.approx([0.3 + pause_s / 2, 0.6 + pause_s])


def test_apical_i_holds_initial_shape_and_hidden_final_has_none():
    table = load_visemes()
    tl = timeline([("zhi1", "zh", "-i", 1, 0.1, 0.2), ("de5", "d", "e", 5, 0.05, 0.1)])
    k = summary(keyframes(tl, table))
    assert [x[1:3] for x in k] == [
        ("I_zhchshr", "initial"), ("I_zhchshr", "final"), ("I_dtn", "initial"), ("REST", "rest")
    ]  # fmt: skip


def test_missing_initial_span_is_carved_from_the_final():
    tl = Timeline(
        (Syllable("大", "da4", "d", "a", 4),), (Phone("final", "a", 0.0, 0.5, 0),), 0.5, "test"
    )
    k = summary(keyframes(tl, load_visemes()))
    assert k[0] == (0.05, "I_dtn", "initial", 0)  # middle of the carved [0, 0.1]
    assert k[1] == (pytest.approx(0.1 + 0.45 * 0.4), "F_a", "final", 0)


def test_faps_are_the_table_vectors():
    table = load_visemes()
    tl = timeline([("ma1", "m", "a", 1, 0.1, 0.2)])
    for k in keyframes(tl, table):
        assert np.array_equal(k.faps, table[k.viseme])


def test_zero_length_phones_are_skipped():
    tl = Timeline(
        (Syllable("啊", "a1", "", "a", 1),),
        (Phone("pause", "sil", 0.0, 0.0), Phone("final", "a", 0.0, 0.4, 0)),
        0.4, "test",
    )  # fmt: skip
    assert [k.viseme for k in keyframes(tl, load_visemes())] == ["F_a", "REST"]
