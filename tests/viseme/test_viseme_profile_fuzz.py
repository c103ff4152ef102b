"""Fuzzing the viseme profile loader: any bytes or TOML give a table or one DataFileError line.

Bounded by the "ttvs" hypothesis profile of tests/conftest.py (a fixed, derandomized set of
examples, no deadline; ``TTVS_FUZZ_EXAMPLES=5000 TTVS_FUZZ_RANDOM=1`` for a long hunt). Examples:
raw bytes, TOML text built from arbitrary structures (huge integers, deep nesting, odd keys), and a
real profile with lines changed.
"""

from __future__ import annotations

import json
import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from ttvs.viseme.table import VISEME_IDS, load_visemes

_KEYS = st.one_of(
    st.sampled_from([*VISEME_IDS[:4], "F_a", "3", "5", "60", "1", "69", "note", "comment"]),
    st.text(max_size=6),
)
_LEAF = st.one_of(
    st.integers(),
    st.sampled_from([10**400, -(10**400), 2**63, 0, 500, -720]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.booleans(),
    st.text(max_size=10),
)
_TREE = st.recursive(
    _LEAF,
    lambda kids: st.lists(kids, max_size=29) | st.dictionaries(_KEYS, kids, max_size=4),
    max_leaves=40,
)


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        return ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
    if isinstance(v, str):
        return json.dumps(v)  # a TOML basic string is a JSON string
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return "{" + ", ".join(f"{json.dumps(k)} = {_toml_value(x)}" for k, x in v.items()) + "}"


def _toml(doc: dict) -> str:
    return "".join(f"{json.dumps(k)} = {_toml_value(v)}\n" for k, v in doc.items())


VALID = "F_u = [" + ", ".join(["0"] * 28) + ']\n\n[F_a]\n"3" = 560\n"5" = -720\nnote = "wider"\n'


def _check(tmp_path, run, data: bytes) -> None:
    p = tmp_path / "p.toml"
    p.write_bytes(data)
    table = run(lambda: load_visemes(p))
    if table is None:  # a one-line ttvs error
        return
    m = np.array([table[v] for v in VISEME_IDS])
    assert m.shape == (26, 28) and np.isfinite(m).all()


@given(data=st.binary(max_size=400))
def test_any_bytes(tmp_path, value_or_one_line, data):
    _check(tmp_path, value_or_one_line, data)


@given(doc=st.dictionaries(_KEYS, _TREE, max_size=4))
def test_any_toml_structure(tmp_path, value_or_one_line, doc):
    _check(tmp_path, value_or_one_line, _toml(doc).encode())


@given(data=st.data())
def test_a_real_profile_with_lines_changed(tmp_path, value_or_one_line, data):
    lines = VALID.splitlines()
    for _ in range(data.draw(st.integers(1, 3))):
        i = data.draw(st.integers(0, len(lines) - 1))
        key = data.draw(_KEYS)
        lines[i] = f"{json.dumps(key)} = {_toml_value(data.draw(_TREE))}"
    _check(tmp_path, value_or_one_line, "\n".join(lines).encode())


def test_the_valid_seed_loads(tmp_path):
    p = tmp_path / "ok.toml"
    p.write_text(VALID, encoding="utf-8")
    t = load_visemes(p)
    assert t["F_a"][0] == 560.0 and not t["F_u"].any()
