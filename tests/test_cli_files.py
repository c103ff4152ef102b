"""The CLI never destroys the user's files: an output that is an input (same path, symlink or hard
link) or another output is refused before any work; special files are written through; SIGTERM
cleans up like Ctrl-C."""

from __future__ import annotations

import os
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ttvs.cli import main

SILENT = ["--engine", "silent"]
ROOT = Path(__file__).resolve().parents[1]
PHOTO = ROOT / "src/ttvs/data/faces/default/face.jpg"


def run(argv, capsys):
    try:
        code = main(argv)
    except SystemExit as exc:
        code = exc.code
    return code, capsys.readouterr().err


def one_line(err: str) -> str:
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


@pytest.fixture
def files(tmp_path):
    """A photo, a face JSON, a recording and an alignment, with their bytes to compare later."""
    (tmp_path / "me.jpg").write_bytes(PHOTO.read_bytes())
    (tmp_path / "face.json").write_text('{"not": "read"}')
    (tmp_path / "r.wav").write_bytes(b"RIFF recording")
    (tmp_path / "a.json").write_text("{}")
    (tmp_path / "t.json").write_text("{}")
    return tmp_path, {p.name: p.read_bytes() for p in tmp_path.iterdir()}


@pytest.mark.parametrize(
    "argv",
    [
        ["fit", "{d}/me.jpg", "-o", "{d}/f.json", "--preview", "{d}/me.jpg"],
        ["fit", "{d}/me.jpg", "-o", "{d}/me.jpg"],
        ["say", "你好", *SILENT, "-o", "{d}/v.mp4", "--face", "{d}/face.json",
         "--visemes", "{d}/face.json"],
        ["say", "你好", *SILENT, "-o", "{d}/v.mp4", "--visemes", "{d}/v.mp4"],
        ["speak", "你好", "--audio", "{d}/r.wav", "--alignment", "{d}/a.json", "-o", "{d}/r.wav"],
        ["speak", "你好", "--audio", "{d}/r.wav", "--alignment", "{d}/a.json", "-o", "{d}/x.wav",
         "--visemes", "{d}/a.json"],
        ["render", "{d}/t.json", "-o", "{d}/t.json"],
        ["render", "{d}/t.json", "-o", "{d}/v.mp4", "--audio", "{d}/v.mp4"],
        ["fap", "你好", *SILENT, "-o", "{d}/x.fap", "--csv", "{d}/./x.fap"],
        ["fap", "你好", *SILENT, "-o", "{d}/x.fap", "--profile", "{d}/t.json",
         "--visemes", "{d}/t.json"],
        ["visemes", "--profile", "{d}/t.json", "--sheet", "{d}/t.json"],
    ],
)  # fmt: skip
def test_output_over_input_or_output_is_refused(files, capsys, argv):
    d, before = files
    code, err = run([a.format(d=d) for a in argv], capsys)
    line = one_line(err)
    assert code == 2, err
    assert "is also the" in line or "are the same file" in line, line
    assert {p.name: p.read_bytes() for p in d.iterdir()} == before


def test_symlink_and_hard_link_of_an_input_are_the_same_file(files, capsys):
    d, before = files
    (d / "link.json").symlink_to(d / "face.json")
    os.link(d / "r.wav", d / "hard.wav")
    code, err = run(["say", "你好", *SILENT, "-o", f"{d}/v.mp4", "--face", f"{d}/face.json",
                     "--visemes", f"{d}/link.json"], capsys)  # fmt: skip
    assert code == 2 and "is also the --face" in one_line(err)
    code, err = run(["speak", "你好", "--audio", f"{d}/r.wav", "--alignment", f"{d}/a.json",
                     "-o", f"{d}/hard.wav"], capsys)  # fmt: skip
    assert code == 2 and "is also the --audio" in one_line(err)
    assert (d / "face.json").read_bytes() == before["face.json"]
    assert (d / "r.wav").read_bytes() == before["r.wav"]


def test_the_photo_named_by_a_face_json_is_an_input(tmp_path, capsys):
    """A face fitted from me.jpg: ``say --face f.json --plot me.jpg`` would replace the photo."""
    (tmp_path / "me.png").write_bytes(PHOTO.read_bytes())
    from ttvs import pipeline

    face = pipeline.load_face(None)
    from ttvs.face import save_face

    save_face(face, tmp_path / "f.json")
    photo = Path(pipeline.load_face(tmp_path / "f.json").photo)
    before = photo.read_bytes()
    code, err = run(["say", "你好", *SILENT, "-o", f"{tmp_path}/v.gif", "--face",
                     f"{tmp_path}/f.json", "--plot", str(photo)], capsys)  # fmt: skip
    assert code == 2 and "is also the photo of --face" in one_line(err)
    assert photo.read_bytes() == before


def test_dev_null_outputs_keep_working(capsys):
    for argv in (
        ["fap", "你好", *SILENT, "-o", os.devnull, "--visemes", os.devnull, "--csv", os.devnull],
        ["visemes", "--sheet", os.devnull, "--size", "64"],
    ):
        code, err = run(argv, capsys)
        assert code == 0, err
        assert stat.S_ISCHR(os.lstat(os.devnull).st_mode)


@pytest.mark.slow
def test_say_to_dev_null(capsys):
    code, err = run(["say", "你好", *SILENT, "-o", os.devnull, "--size", "64"], capsys)
    assert code == 0, err
    assert stat.S_ISCHR(os.lstat(os.devnull).st_mode)


def test_a_symlink_output_writes_its_target(tmp_path, capsys):
    real = tmp_path / "real.fap"
    real.write_text("old")
    (tmp_path / "link.fap").symlink_to(real)
    code, err = run(["fap", "你好", *SILENT, "-o", f"{tmp_path}/link.fap"], capsys)
    assert code == 0, err
    assert (tmp_path / "link.fap").is_symlink()
    assert real.read_text().startswith("2.1 ")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link.fap", "real.fap"]


def test_sigterm_mid_encode_leaves_no_temporary_files(tmp_path):
    """A real ``ttvs say`` killed with SIGTERM while encoding: exit 143, no ``.tmp-`` left."""
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    out = tmp_path / "long.mp4"
    proc = subprocess.Popen(
        [sys.executable, "-m", "ttvs.cli", "say", "--engine", "silent", "-o", str(out),
         "--size", "256", "--no-blink", "你好" * 400],
        env=env, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not any(".tmp-" in p.name for p in tmp_path.iterdir()):
        time.sleep(0.05)
    assert any(".tmp-" in p.name for p in tmp_path.iterdir()), "encoding never started"
    time.sleep(0.5)  # well inside the encode (about 6 min of speech at 25 fps)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + signal.SIGTERM, err
    assert "ttvs: terminated" in err and "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("port", ["70000", "65536", "-1", "http"])
def test_serve_port_out_of_range_is_a_usage_error(capsys, port):
    code, err = run(["serve", "--port", port], capsys)
    assert code == 2 and "--port" in one_line(err)


LONG = "a" * 300


@pytest.mark.parametrize(
    "argv",
    [
        ["fap", "你好", *SILENT, "-o", "{d}/" + LONG + ".fap"],
        ["fap", "你好", *SILENT, "-o", "{d}/x.fap", "--visemes", "{d}/" + LONG + ".json"],
        ["render", "{d}/" + LONG + ".json", "-o", "{d}/x.gif"],
        ["say", "你好", *SILENT, "--face", "{d}/" + LONG + ".json", "-o", "{d}/x.gif"],
        ["fap", "你好", "--audio", "{d}/" + LONG + ".wav", "--alignment", "{d}/a.json",
         "-o", "{d}/x.fap"],
        ["fit", "{d}/" + LONG + ".jpg", "-o", "{d}/f.json"],
        ["fap", "你好", *SILENT, "--profile", "{d}/" + LONG + ".toml", "-o", "{d}/x.fap"],
    ],
)  # fmt: skip
def test_a_300_character_file_name_is_one_line(tmp_path, capsys, argv):
    code, err = run([a.format(d=tmp_path) for a in argv], capsys)
    assert code in (1, 2) and "bytes, longer than" in one_line(err), err
    assert list(tmp_path.iterdir()) == []


def test_a_legal_244_byte_name_is_written(tmp_path, capsys):
    name = "b" * 240 + ".fap"
    code, err = run(["fap", "你好", *SILENT, "-o", str(tmp_path / name)], capsys)
    assert code == 0, err
    assert [p.name for p in tmp_path.iterdir()] == [name]


def test_a_wav_of_nan_samples_is_one_line(tmp_path, capsys):
    import numpy as np
    import soundfile

    soundfile.write(str(tmp_path / "nan.wav"), np.full(800, np.nan, np.float32), 8000,
                    subtype="FLOAT")  # fmt: skip
    (tmp_path / "t.json").write_text("{}")
    code, err = run(["render", str(tmp_path / "t.json"), "-o", str(tmp_path / "v.mp4"),
                     "--audio", str(tmp_path / "nan.wav")], capsys)  # fmt: skip
    line = one_line(err)
    assert code == 1 and "800 of 800 samples are NaN or infinite" in line, line


def test_serve_on_a_port_in_use_is_one_line(capsys):
    import socket

    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        code, err = run(["serve", "--port", str(port)], capsys)
    assert code == 1 and "address already in use" in one_line(err).lower()


def test_sigterm_while_writing_png_frames_leaves_nothing(tmp_path):
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    out = tmp_path / "frames"
    proc = subprocess.Popen(
        [sys.executable, "-m", "ttvs.cli", "say", "--engine", "silent", "-o", f"{out}/",
         "--size", "128", "--no-blink", "你好" * 400],
        env=env, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    deadline = time.monotonic() + 120
    tmp = []
    while time.monotonic() < deadline and not tmp:
        tmp = [p for p in tmp_path.iterdir() if ".tmp-" in p.name and any(p.iterdir())]
        time.sleep(0.05)
    assert tmp, "no frame was written"
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 143 and "ttvs: terminated" in err, err
    assert list(tmp_path.iterdir()) == []
