"""The code base stays lint-clean and formatted (ruff settings in pyproject.toml)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PATHS = ["src", "tests", "bench", "scripts"]


def ruff(*args: str) -> subprocess.CompletedProcess:
    exe = Path(sys.executable).parent / "ruff"
    return subprocess.run([str(exe), *args, *PATHS], cwd=ROOT, capture_output=True, text=True)


def test_ruff_check():
    proc = ruff("check", "--no-cache")
    assert proc.returncode == 0, proc.stdout[-3000:]


def test_ruff_format():
    proc = ruff("format", "--check", "--no-cache")
    assert proc.returncode == 0, proc.stdout[-3000:]
