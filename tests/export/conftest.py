"""Fixtures of the exporter tests (objects built by hand in :mod:`builders`)."""

from __future__ import annotations

import pytest

from ttvs.types import FapTrack, Keyframe, Timeline

from .builders import make_keyframes, make_timeline, make_track


@pytest.fixture
def timeline() -> Timeline:
    return make_timeline()


@pytest.fixture
def keyframes() -> list[Keyframe]:
    return make_keyframes()


@pytest.fixture
def track() -> FapTrack:
    return make_track()
