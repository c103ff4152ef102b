"""Fuzzing the timeline JSON reader (and ``ttvs render``'s use of it): any bytes or JSON give an
animation or one ttvs error line, never another exception.

Bounded by the "ttvs" hypothesis profile of tests/conftest.py (a fixed, derandomized set of
examples, no deadline; ``TTVS_FUZZ_EXAMPLES=5000 TTVS_FUZZ_RANDOM=1`` for a long hunt). Examples:
raw bytes, arbitrary JSON, and a real timeline with values at random places replaced by hostile
ones (huge integers, strings, nesting).
"""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ttvs import pipeline
from ttvs.export import read_timeline_json

_LEAF = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(),
    st.sampled_from([10**400, -(10**400), 2**63, 1e308, -1e308, 0, -0.0, 5e-324]),
    st.floats(allow_nan=False, allow_infinity=False),
    st.text(max_size=12),
    st.sampled_from(["quadratic", "linear", "hermite", "F_a", "initial", "final", "rest", "3"]),
)
_JSON = st.recursive(
    _LEAF,
    lambda kids: (
        st.lists(kids, max_size=4) | st.dictionaries(st.text(max_size=8), kids, max_size=4)
    ),
    max_leaves=20,
)


@pytest.fixture(scope="module")
def seed_doc(tmp_path_factory) -> dict:
    anim = pipeline.animate(pipeline.speak("你好", engine="silent"))
    return pipeline.timeline_dict(anim)


def _paths(node, prefix=()):
    """Every (path, value) in a JSON document."""
    yield prefix, node
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _paths(v, (*prefix, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _paths(v, (*prefix, i))


def _set(doc, path, value):
    if not path:
        return value
    node = doc
    for k in path[:-1]:
        node = node[k]
    node[path[-1]] = value
    return doc


def _check(tmp_path, run, data: bytes) -> None:
    p = tmp_path / "t.json"
    p.write_bytes(data)
    anim = run(lambda: pipeline.animation_from_file(p, blink=False))
    if anim is None:  # a one-line ttvs error
        return
    assert np.isfinite(anim.track.values).all()
    assert anim.track.n_frames >= 1


@given(data=st.binary(max_size=400))
def test_any_bytes(tmp_path, value_or_one_line, data):
    _check(tmp_path, value_or_one_line, data)


@given(doc=_JSON)
def test_any_json(tmp_path, value_or_one_line, doc):
    _check(tmp_path, value_or_one_line, json.dumps(doc).encode())


@given(data=st.data())
def test_a_real_timeline_with_hostile_values(tmp_path, value_or_one_line, seed_doc, data):
    doc = copy.deepcopy(seed_doc)
    for _ in range(data.draw(st.integers(1, 3))):
        places = list(_paths(doc))
        path, _ = data.draw(st.sampled_from(places))
        doc = _set(doc, path, data.draw(_JSON))
    text = json.dumps(doc, ensure_ascii=data.draw(st.booleans()))
    _check(tmp_path, value_or_one_line, text.encode())


@pytest.mark.parametrize("depth", [1000, 100_000])
def test_deep_nesting(tmp_path, value_or_one_line, depth):
    """json.loads recurses: RecursionError before."""
    _check(tmp_path, value_or_one_line, ("[" * depth + "]" * depth).encode())
    _check(tmp_path, value_or_one_line, ('{"fps": ' + "[" * depth + "]" * depth + "}").encode())


def test_the_seed_itself_reads(tmp_path, seed_doc):
    p = tmp_path / "ok.json"
    p.write_text(json.dumps(seed_doc), encoding="utf-8")
    assert read_timeline_json(p)["fps"] == 25.0
    assert pipeline.animation_from_file(p).track.n_frames > 10
