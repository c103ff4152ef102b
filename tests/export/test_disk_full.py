"""A full disk while writing: one line naming the reason, the temporary file removed, an older
file at the path kept. On a real 64 KiB tmpfs when the test may mount one (root), else with a
writer whose file system 'fills up'."""

from __future__ import annotations

import contextlib
import errno
import shutil
import subprocess
import sys

import numpy as np
import pytest

from ttvs.errors import OutputError
from ttvs.export import wav as wav_module
from ttvs.export import write_csv, write_fap, write_timeline_json, write_video, write_wav

from .builders import make_keyframes, make_timeline, make_track


@pytest.fixture
def tiny(tmp_path):
    d = tmp_path / "tiny"
    d.mkdir()
    r = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(d)], capture_output=True
    )
    if r.returncode != 0:
        pytest.skip("cannot mount a tmpfs here")
    yield d
    subprocess.run(["umount", str(d)], check=False)


def _one_line_enospc(exc):
    msg = str(exc.value)
    assert "No space left on device" in msg and "\n" not in msg, msg


def test_wav_on_a_full_disk(tiny):
    (tiny / "a.wav").write_bytes(b"old")
    with pytest.raises(OutputError) as e:
        write_wav(tiny / "a.wav", np.zeros(100_000, np.float32), 24000)
    _one_line_enospc(e)
    assert [p.name for p in tiny.iterdir()] == ["a.wav"]
    assert (tiny / "a.wav").read_bytes() == b"old"


@pytest.mark.parametrize("ext", [".mp4", ".webm", "/"])
def test_video_on_a_full_disk(tiny, ext):
    """The MP4 trailer error was swallowed: a truncated 64 KiB file and exit 0."""
    rng = np.random.default_rng(0)
    frames = (rng.integers(0, 255, (128, 128, 3), dtype=np.uint8) for _ in range(60))
    with pytest.raises(OutputError) as e:
        write_video(str(tiny / "v") + ext, frames, fps=25, progress=False)
    _one_line_enospc(e)
    assert list(tiny.iterdir()) == []


def test_text_writers_on_a_full_disk(tiny):
    track = make_track(n=2000)  # 80 s at 25 fps: several hundred KB of .fap
    with pytest.raises(OutputError) as e:
        write_fap(track, tiny / "a.fap")
    _one_line_enospc(e)
    assert list(tiny.iterdir()) == []
    with open(tiny / "filler", "wb", buffering=0) as f:  # fill the disk to the last byte
        with contextlib.suppress(OSError):
            while f.write(b"x" * 512):
                pass
    assert shutil.disk_usage(tiny).free == 0
    for write in (
        lambda: write_timeline_json(
            tiny / "a.json", make_timeline(), make_keyframes(), fps=25, params={}
        ),
        lambda: write_csv(tiny / "a.csv", track),
    ):
        with pytest.raises(OutputError) as e:
            write()
        _one_line_enospc(e)
        assert [p.name for p in tiny.iterdir()] == ["filler"]


def test_wav_write_error_keeps_the_reason(tmp_path, monkeypatch):
    """Without a tmpfs: a file that fails after 1,000 bytes like a full disk."""
    real_open = open

    class Full:
        def __init__(self, f):
            self.f, self.n = f, 0

        def __getattr__(self, name):
            return getattr(self.f, name)

        def __enter__(self):
            return self

        def __exit__(self, *a):
            self.f.close()

        def write(self, b):
            if self.n + len(b) > 1000:
                raise OSError(errno.ENOSPC, "No space left on device")
            self.n += len(b)
            return self.f.write(b)

    monkeypatch.setattr(wav_module, "open", lambda *a, **k: Full(real_open(*a, **k)), raising=False)
    (tmp_path / "a.wav").write_bytes(b"old")
    with pytest.raises(OutputError) as e:
        write_wav(tmp_path / "a.wav", np.zeros(10_000, np.float32), 16000)
    _one_line_enospc(e)
    assert [p.name for p in tmp_path.iterdir()] == ["a.wav"]
    assert (tmp_path / "a.wav").read_bytes() == b"old"


def test_cli_disk_full_is_one_line(tiny):
    import os
    from pathlib import Path

    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[2] / "src")}
    r = subprocess.run(
        [sys.executable, "-m", "ttvs.cli", "fap", "你好" * 200, "--engine", "silent", "-o",
         str(tiny / "a.fap"), "--visemes", str(tiny / "a.json")],
        capture_output=True, text=True, env=env,
    )  # fmt: skip
    assert r.returncode == 1, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "No space left on device" in lines[0], r.stderr
    assert all(".tmp-" not in p.name for p in tiny.iterdir())
