"""Fixtures for the speech tests: syllables from the text stage, engines kept for the session."""

from __future__ import annotations

import pytest
from speech_helpers import PARAGRAPH

from ttvs import speech, text
from ttvs.types import Speech


@pytest.fixture(scope="session")
def sylls():
    """``sylls(text)`` -> syllables from ttvs.text.analyze."""
    return text.analyze


@pytest.fixture(scope="session")
def fs2():
    """The fastspeech2 engine (the cached instance synthesize() uses)."""
    return speech.get_engine("fastspeech2")


@pytest.fixture(scope="session")
def fs2_paragraph() -> Speech:
    return speech.synthesize(text.analyze(PARAGRAPH), engine="fastspeech2")


@pytest.fixture(scope="session")
def espeak_paragraph() -> Speech:
    return speech.synthesize(text.analyze(PARAGRAPH), engine="espeak")
