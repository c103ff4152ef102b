"""The 26 viseme vectors: table 4, completeness, ranges, symmetry, articulation, provenance."""

from __future__ import annotations

import csv
import math
import tomllib

import numpy as np
import pytest

from ttvs.resources import data_path
from ttvs.types import VISEME_FAPS
from ttvs.viseme import VISEME_IDS, fap_limits, load_visemes

# The paper's table 4 (final 'a'), FAP -> value, copied from the source text.
TABLE_4 = {
    3: 510, 4: -100, 5: -690, 6: -30, 7: -30, 8: -90, 9: -90,
    10: -620, 11: -620, 12: -160, 13: -160, 14: 0, 16: -30, 17: 0,
    44: -400, 45: -100, 46: -300, 47: 0,
    51: -100, 52: -510, 53: -45, 54: -45, 55: -40, 56: -40, 57: -520, 58: -520, 59: -260, 60: -260,
}  # fmt: skip

PAIRS = [(6, 7), (8, 9), (10, 11), (12, 13), (53, 54), (55, 56), (57, 58), (59, 60)]


def fap(table, vid: str, number: int) -> float:
    return float(table[vid][VISEME_FAPS.index(number)])


def test_ids_are_the_spec_ids_in_order():
    assert len(VISEME_IDS) == 26 and len(set(VISEME_IDS)) == 26
    assert VISEME_IDS[0] == "I_bpm" and VISEME_IDS[14] == "F_a" and VISEME_IDS[-1] == "REST"
    assert tuple(load_visemes()) == VISEME_IDS


def test_f_a_is_table_4_exactly():
    table = load_visemes()
    assert set(TABLE_4) == set(VISEME_FAPS)
    assert {f: fap(table, "F_a", f) for f in VISEME_FAPS} == {
        f: float(v) for f, v in TABLE_4.items()
    }


def test_every_viseme_has_28_finite_values_inside_greta_ranges():
    table = load_visemes()
    limits = fap_limits()
    for vid in VISEME_IDS:
        v = table[vid]
        assert v.shape == (28,) and v.dtype == np.float64 and np.isfinite(v).all(), vid
        for f, x in zip(VISEME_FAPS, v, strict=True):
            lo, hi = limits[f]
            assert lo <= x <= hi, (vid, f, x)


def test_table_is_read_only():
    table = load_visemes()
    with pytest.raises(ValueError):
        table["F_a"][0] = 0.0


def test_rest_is_neutral():
    assert not load_visemes()["REST"].any()


@pytest.mark.parametrize("vid", VISEME_IDS)
def test_left_right_symmetric(vid):
    table = load_visemes()
    for a, b in PAIRS:
        assert fap(table, vid, a) == fap(table, vid, b), (vid, a, b)


def test_articulation():
    t = load_visemes()
    # b p m: closed lips, inner lip-opening FAPs exactly 0, outer ones 0 or pressed (>= 0)
    for f in (4, 5, 8, 9, 10, 11):
        assert fap(t, "I_bpm", f) == 0
    for f in (51, 52, 55, 56, 57, 58):
        assert fap(t, "I_bpm", f) >= 0
    # d t n and l: tongue tip raised to the alveolar ridge, in both contexts
    for vid in ("I_dtn", "I_dtn_u", "I_l", "I_l_u", "I_zhchshr", "I_zhchshr_u"):
        assert fap(t, vid, 44) > 200, vid
    # velars and palatals raise the tongue body
    for vid in ("I_gkh", "I_gkh_u", "I_jqx", "I_jqx_u"):
        assert fap(t, vid, 46) > 200, vid
    # rounded vowels protrude both lips and pull the corners in
    for vid in ("F_u", "F_o", "F_v", "F_ou"):
        assert fap(t, vid, 16) > 0 and fap(t, vid, 17) > 0, vid
        assert fap(t, vid, 6) < 0 and fap(t, vid, 53) < 0, vid
    # rounded initial variants are rounder than their unrounded twins
    for base in ("I_dtn", "I_l", "I_gkh", "I_jqx", "I_zhchshr", "I_zcs"):
        assert fap(t, base + "_u", 6) < fap(t, base, 6), base
        assert fap(t, base + "_u", 17) > fap(t, base, 17), base
    # openness: a is the most open; i and u are close vowels
    jaw = {vid: fap(t, vid, 3) for vid in VISEME_IDS}
    assert jaw["F_a"] == max(jaw.values())
    assert jaw["F_i"] < jaw["F_e"] < jaw["F_o"] < jaw["F_a"]


def _round10(x: float) -> int:
    return int(math.copysign(10 * math.floor(abs(x) / 10 + 0.5), x)) if x else 0


def test_rows_rederive_from_crystal(shared):
    """Every row other than F_a equals Crystal's row scaled as documented, except listed changes."""
    doc = tomllib.loads(data_path("visemes.toml").read_text(encoding="utf-8"))
    der = doc["derivation"]
    scale = der["scale"]["num"] / der["scale"]["den"]
    scaled = set(der["scaled_faps"])
    with (shared / "data" / "crystal-ttvs" / "visemes-fap.csv").open() as fh:
        crystal = {r["viseme"]: r for r in csv.DictReader(fh)}
    table = load_visemes()
    names = set()
    for vid in VISEME_IDS:
        row = doc["visemes"][vid]
        names.add(row["crystal"])
        if vid == "F_a":
            continue
        raw = crystal[row["crystal"]]
        changes = {c["fap"]: c for c in row["changes"]}
        for f in VISEME_FAPS:
            x = float(raw[f"FAP{f}"])
            if f in changes:
                assert changes[f]["from"] == x, (vid, f)
                assert changes[f]["why"].strip(), (vid, f)
                expected = changes[f]["to"]
            else:
                expected = _round10(x * scale) if f in scaled else x
            assert fap(table, vid, f) == expected, (vid, f)
    # the mapping uses each Crystal row once (b1 does not exist; b2 -> I_bpm)
    assert names == set(crystal)


def test_spread_and_round():
    """Issue 8 revision: spread i, z/c/s, j/q/x; round u, o, ü with lips meeting at the sides."""
    t = load_visemes()
    for vid in ("F_i", "I_zcs", "I_jqx"):  # corners pulled out, inner and outer
        assert fap(t, vid, 6) > 0 and fap(t, vid, 53) > 0, vid
    # zh ch sh r: corners in and lips forward, unlike z c s
    assert fap(t, "I_zhchshr", 6) < 0 < fap(t, "I_zcs", 6)
    assert fap(t, "I_zhchshr", 17) > fap(t, "I_zcs", 17)
    assert fap(t, "F_i", 16) == fap(t, "F_i", 17) == 0  # no protrusion for i
    # rounded vowels and initials: upper and lower side points move together (no gap there)
    rounded = ("F_u", "F_o", "F_v", "I_dtn_u", "I_l_u", "I_gkh_u", "I_jqx_u", "I_zhchshr_u")
    for vid in (*rounded, "I_zcs_u"):
        assert fap(t, vid, 8) + fap(t, vid, 10) == 0, vid
    # teeth-together consonants: inner opening (midpoints) at most a third of Crystal's
    for vid in ("I_dtn", "I_l", "I_jqx", "I_zhchshr", "I_zcs"):
        assert -(fap(t, vid, 4) + fap(t, vid, 5)) <= 170, vid
