"""Shared fixtures: paths to the project's shared data (``../shared`` beside the checkout)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared"
TEST_DATA = Path(__file__).resolve().parent / "data"


@pytest.fixture(scope="session")
def shared() -> Path:
    """The shared data folder; tests needing it are skipped when it is absent."""
    if not SHARED.is_dir():
        pytest.skip("../shared is not beside the checkout")
    return SHARED


# --- fuzzing (hypothesis) ---------------------------------------------------------------------
# One profile for every fuzz test: a fixed number of derandomized examples (the same every run)
# and no deadline (no timing assertions). TTVS_FUZZ_EXAMPLES=5000 TTVS_FUZZ_RANDOM=1 for a hunt.
try:
    from hypothesis import HealthCheck, settings
except ImportError:  # pragma: no cover - the [dev] extra has it
    pass
else:
    settings.register_profile(
        "ttvs",
        max_examples=int(os.environ.get("TTVS_FUZZ_EXAMPLES", "150")),
        deadline=None,
        database=None,
        derandomize=not os.environ.get("TTVS_FUZZ_RANDOM"),
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
    )
    settings.load_profile("ttvs")


@pytest.fixture
def value_or_one_line():
    """``value_or_one_line(call)``: the value of ``call()``, or None when it raised a ttvs error
    whose message is one line (under 500 characters); any other exception fails the test."""
    from ttvs.errors import TtvsError

    def run(call):
        try:
            return call()
        except TtvsError as exc:
            msg = str(exc)
            assert "\n" not in msg and len(msg) < 500, msg[:600]
            return None

    return run
