"""Engines declare what they can do; callers read the declaration, never the engine's name."""

from __future__ import annotations

import pytest

from ttvs import pipeline, speech
from ttvs.errors import UsageError


def test_declared_capabilities():
    caps = {n: speech.capabilities(n) for n in speech.ENGINES.names()}
    assert caps["silent"].makes_audio is False
    assert caps["aligned"].needs_text is False and caps["aligned"].server_safe is False
    for name in ("fastspeech2", "espeak"):
        assert caps[name] == speech.Capabilities()
    assert set(pipeline.server_engines()) == {n for n, c in caps.items() if not c.reads_files}
    with pytest.raises(UsageError, match="unknown speech engine"):
        pipeline.engine_capabilities("nope")


def test_a_new_engine_is_judged_by_its_declaration(monkeypatch):
    class Recorder:
        name = "recorder"
        capabilities = speech.Capabilities(makes_audio=False, reads_files=True)

    monkeypatch.setitem(speech.ENGINES._items, "recorder", Recorder)
    assert "recorder" not in pipeline.server_engines()
    assert pipeline.engine_capabilities("recorder").makes_audio is False
