"""atomic_output / check_writable, and that every writer fails cleanly on a bad path."""

from __future__ import annotations

import os
import stat

import numpy as np
import pytest

from ttvs.errors import OutputError
from ttvs.export import (
    atomic_output,
    check_writable,
    write_csv,
    write_fap,
    write_plot,
    write_textgrid,
    write_timeline_json,
    write_wav,
)

IS_ROOT = hasattr(os, "geteuid") and os.geteuid() == 0


def test_success_renames_and_keeps_extension(tmp_path):
    target = tmp_path / "out.mp4"
    with atomic_output(target) as tmp:
        assert tmp.parent == tmp_path
        assert tmp.name.startswith(".out.tmp-") and tmp.suffix == ".mp4"
        assert tmp != target and not target.exists()
        tmp.write_bytes(b"data")
    assert target.read_bytes() == b"data"
    assert [p.name for p in tmp_path.iterdir()] == ["out.mp4"]


def test_suffix_override(tmp_path):
    with atomic_output(tmp_path / "x.TextGrid", suffix=".tg") as tmp:
        assert tmp.suffix == ".tg"
        tmp.write_text("x")
    assert (tmp_path / "x.TextGrid").read_text() == "x"


def test_mode_is_like_a_plain_write(tmp_path):
    plain = tmp_path / "plain"
    plain.write_text("x")
    with atomic_output(tmp_path / "a.txt") as tmp:
        tmp.write_text("x")
    assert stat.S_IMODE((tmp_path / "a.txt").stat().st_mode) == stat.S_IMODE(plain.stat().st_mode)


def test_failure_leaves_nothing_and_keeps_old_file(tmp_path):
    target = tmp_path / "out.fap"
    with pytest.raises(RuntimeError), atomic_output(target) as tmp:
        tmp.write_text("half")
        raise RuntimeError("boom")
    assert list(tmp_path.iterdir()) == []
    target.write_text("old")
    with pytest.raises(KeyboardInterrupt), atomic_output(target) as tmp:
        tmp.write_text("new, half")
        raise KeyboardInterrupt
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["out.fap"]


def test_oserror_becomes_output_error(tmp_path):
    with pytest.raises(OutputError, match="No space") as info, atomic_output(tmp_path / "o.txt"):
        raise OSError(28, "No space left on device")
    assert "\n" not in str(info.value)
    assert list(tmp_path.iterdir()) == []


def test_check_writable(tmp_path):
    assert check_writable(tmp_path / "new.fap") == tmp_path / "new.fap"
    with pytest.raises(OutputError, match="does not exist"):
        check_writable(tmp_path / "missing" / "x.fap")
    with pytest.raises(OutputError, match="is a directory"):
        check_writable(tmp_path)
    (tmp_path / "file").write_text("")
    with pytest.raises(OutputError, match="not a directory"):
        check_writable(tmp_path / "file" / "x.fap")
    with pytest.raises(OutputError, match="empty"):
        check_writable("")


@pytest.mark.skipif(IS_ROOT, reason="root may write anywhere")
def test_check_writable_permissions(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        with pytest.raises(OutputError, match="not writable"):
            check_writable(ro / "x.fap")
    finally:
        ro.chmod(0o755)
    f = tmp_path / "locked.fap"
    f.write_text("")
    f.chmod(0o444)
    with pytest.raises(OutputError, match="read-only"):
        check_writable(f)


def test_unwritable_path_under_proc_is_refused():
    # /proc refuses new files even for root: the write itself fails -> OutputError
    with pytest.raises(OutputError):
        with atomic_output("/proc/ttvs-test.fap") as tmp:
            tmp.write_text("x")


WRITERS = {
    "fap": lambda p, tr, kf, tl: write_fap(tr, p),
    "json": lambda p, tr, kf, tl: write_timeline_json(p, tl, kf, fps=25.0, params={}),
    "textgrid": lambda p, tr, kf, tl: write_textgrid(p, tl, kf),
    "csv": lambda p, tr, kf, tl: write_csv(p, tr),
    "plot": lambda p, tr, kf, tl: write_plot(p, tr, kf, tl),
    "wav": lambda p, tr, kf, tl: write_wav(p, np.zeros(100, np.float32), 16000),
}
EXT = {"fap": ".fap", "json": ".json", "textgrid": ".TextGrid", "csv": ".csv", "plot": ".png",
       "wav": ".wav"}  # fmt: skip


@pytest.mark.parametrize("kind", sorted(WRITERS))
def test_every_writer(tmp_path, kind, track, keyframes, timeline):
    out = tmp_path / f"out{EXT[kind]}"
    WRITERS[kind](out, track, keyframes, timeline)
    assert out.stat().st_size > 0
    assert [p.name for p in tmp_path.iterdir()] == [out.name]
    # a missing directory and a directory as the path: OutputError, nothing written
    with pytest.raises(OutputError, match="does not exist"):
        WRITERS[kind](tmp_path / "nodir" / out.name, track, keyframes, timeline)
    with pytest.raises(OutputError, match="directory"):
        WRITERS[kind](tmp_path, track, keyframes, timeline)
    assert [p.name for p in tmp_path.iterdir()] == [out.name]
