"""Atomic writes: long legal names work, too-long names are one line, special files are written
through (never replaced), symlinks write their target, folders appear whole."""

from __future__ import annotations

import os
import stat

import pytest

from ttvs.errors import OutputError
from ttvs.kernel.atomic import TMP_MARK, atomic_folder, atomic_output, name_max, write_bytes


def test_a_legal_244_byte_name_is_written(tmp_path):
    target = tmp_path / ("a" * 240 + ".wav")
    assert len(os.fsencode(target.name)) == 244 <= name_max(tmp_path)
    with atomic_output(target) as tmp:
        assert len(os.fsencode(tmp.name)) <= name_max(tmp_path)
        assert TMP_MARK in tmp.name and tmp.suffix == ".wav"
        tmp.write_bytes(b"x")
    assert target.read_bytes() == b"x"
    assert [p.name for p in tmp_path.iterdir()] == [target.name]


def test_a_long_multibyte_name_is_cut_on_a_character(tmp_path):
    target = tmp_path / ("语" * 80 + ".json")  # 245 bytes in UTF-8
    write_bytes(target, b"{}")
    assert target.read_bytes() == b"{}"


def test_a_name_over_name_max_is_one_line(tmp_path):
    with pytest.raises(OutputError, match="file name is 304 bytes") as info:
        write_bytes(tmp_path / ("b" * 300 + ".wav"), b"x")
    assert "\n" not in str(info.value)
    assert list(tmp_path.iterdir()) == []


def test_a_fifo_is_written_through(tmp_path):
    fifo = tmp_path / "pipe.txt"
    os.mkfifo(fifo)
    pid = os.fork()
    if pid == 0:  # the reader: copy the FIFO into a file, then exit
        with open(fifo, "rb") as src, open(tmp_path / "got", "wb") as dst:
            dst.write(src.read())
        os._exit(0)
    write_bytes(fifo, b"through the pipe")
    os.waitpid(pid, 0)
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)
    assert (tmp_path / "got").read_bytes() == b"through the pipe"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["got", "pipe.txt"]


def test_a_character_device_stays_a_device(tmp_path):
    null = tmp_path / "null"
    try:
        os.mknod(null, stat.S_IFCHR | 0o666, os.makedev(1, 3))  # a second /dev/null
    except (PermissionError, OSError):
        pytest.skip("mknod needs privileges here")
    write_bytes(null, b"discarded")
    assert stat.S_ISCHR(os.lstat(null).st_mode)
    assert [p.name for p in tmp_path.iterdir()] == ["null"]


def test_dev_null_keeps_working():
    write_bytes(os.devnull, b"nothing")
    assert stat.S_ISCHR(os.lstat(os.devnull).st_mode)


def test_a_symlink_writes_its_target_and_stays_a_link(tmp_path):
    real = tmp_path / "data" / "real.json"
    real.parent.mkdir()
    real.write_text("old")
    link = tmp_path / "link.json"
    link.symlink_to(real)
    write_bytes(link, b"new")
    assert link.is_symlink() and os.readlink(link) == str(real)
    assert real.read_bytes() == b"new"
    assert sorted(p.name for p in real.parent.iterdir()) == ["real.json"]


def test_atomic_folder_new_and_update(tmp_path):
    out = tmp_path / "frames"
    with atomic_folder(out, stale="frame_*.png") as tmp:
        (tmp / "frame_00000.png").write_bytes(b"a")
        (tmp / "frame_00001.png").write_bytes(b"b")
    assert sorted(p.name for p in out.iterdir()) == ["frame_00000.png", "frame_00001.png"]
    (out / "notes.txt").write_text("mine")
    with atomic_folder(out, stale="frame_*.png") as tmp:
        (tmp / "frame_00000.png").write_bytes(b"c")
    assert sorted(p.name for p in out.iterdir()) == ["frame_00000.png", "notes.txt"]
    with pytest.raises(KeyboardInterrupt), atomic_folder(out, stale="frame_*.png") as tmp:
        (tmp / "frame_00000.png").write_bytes(b"half")
        raise KeyboardInterrupt
    assert (out / "frame_00000.png").read_bytes() == b"c"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["frames"]


def test_a_new_folder_gets_the_mode_of_mkdir(tmp_path):
    # a frames/ folder was left 0700 (mkdtemp's mode) whatever the umask (QA)
    old = os.umask(0o022)
    try:
        with atomic_folder(tmp_path / "frames") as tmp:
            (tmp / "frame_00000.png").write_bytes(b"a")
        os.mkdir(tmp_path / "plain")
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "frames").stat().st_mode) == 0o755
    assert stat.S_IMODE((tmp_path / "plain").stat().st_mode) == 0o755


def test_a_loop_of_symlinks_is_refused_not_replaced(tmp_path):
    (tmp_path / "a.fap").symlink_to(tmp_path / "b.fap")
    (tmp_path / "b.fap").symlink_to(tmp_path / "a.fap")
    with pytest.raises(OutputError, match="loop of symlinks"):
        write_bytes(tmp_path / "a.fap", b"x")
    assert (tmp_path / "a.fap").is_symlink() and (tmp_path / "b.fap").is_symlink()


def test_a_chain_of_symlinks_writes_the_last_target(tmp_path):
    (tmp_path / "c.json").write_text("old")
    (tmp_path / "b.json").symlink_to("c.json")
    (tmp_path / "a.json").symlink_to("b.json")
    write_bytes(tmp_path / "a.json", b"new")
    assert (tmp_path / "c.json").read_bytes() == b"new"
    assert (tmp_path / "a.json").is_symlink() and (tmp_path / "b.json").is_symlink()
