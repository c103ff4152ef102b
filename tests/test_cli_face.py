"""Bad photos, faces and video outputs through the CLI: one line, non-zero exit, nothing left."""

from __future__ import annotations

import json

import numpy as np
import pytest
from PIL import Image

from ttvs.cli import main


def run(argv, capsys):
    try:
        code = main(argv)
    except SystemExit as exc:
        code = exc.code
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    return code, lines


def bad_photos(tmp_path):
    corrupt = tmp_path / "corrupt.jpg"
    corrupt.write_bytes(b"\xff\xd8\xff\xe0" + bytes(range(256)) * 4)
    text = tmp_path / "notes.png"
    text.write_text("this is not an image", encoding="utf-8")
    huge = tmp_path / "huge.png"
    Image.new("L", (8000, 6000)).save(huge, optimize=True)  # 48 MP in a small file
    bad_json = tmp_path / "face.json"
    bad_json.write_text(json.dumps({"vertices": [[0, 0]], "triangles": []}), encoding="utf-8")
    return {
        "missing": tmp_path / "nope.jpg",
        "corrupt": corrupt,
        "not an image": text,
        "huge": huge,
        "face json without points": bad_json,
    }


@pytest.mark.parametrize(
    "kind", ["missing", "corrupt", "not an image", "huge", "face json without points"]
)
def test_say_with_a_bad_face(kind, tmp_path, capsys):
    photo = bad_photos(tmp_path)[kind]
    out = tmp_path / "out.mp4"
    code, lines = run(
        ["say", "你好", "-o", str(out), "--face", str(photo), "--engine", "silent"], capsys
    )
    assert code == 1
    assert len(lines) == 1 and "Traceback" not in lines[0], lines
    assert not out.exists()


def test_unsupported_video_extension(tmp_path, capsys):
    out = tmp_path / "out.avi"
    code, lines = run(["say", "你好", "-o", str(out), "--engine", "silent"], capsys)
    assert code == 2 and len(lines) == 1 and ".avi" in lines[0]  # a usage error
    assert list(tmp_path.iterdir()) == []


def test_fit_a_photo_without_a_face(tmp_path, capsys):
    pytest.importorskip("mediapipe")
    blank = tmp_path / "wall.png"
    rng = np.random.default_rng(0)
    Image.fromarray((rng.random((480, 480, 3)) * 40 + 100).astype(np.uint8)).save(blank)
    out = tmp_path / "face.json"
    code, lines = run(["fit", str(blank), "-o", str(out)], capsys)
    assert code == 1 and len(lines) == 1 and "face" in lines[0].lower()
    assert not out.exists()


def test_fit_then_say_with_the_fitted_face(shared, tmp_path, capsys):
    pytest.importorskip("mediapipe")
    face_json, preview = tmp_path / "man.json", tmp_path / "man.png"
    assert (
        main(
            [
                "fit",
                str(shared / "faces" / "man-047.jpg"),
                "-o",
                str(face_json),
                "--preview",
                str(preview),
            ]
        )
        == 0
    )
    assert preview.stat().st_size > 0
    out = tmp_path / "man.gif"
    assert (
        main(
            [
                "say",
                "你好",
                "-o",
                str(out),
                "--face",
                str(face_json),
                "--engine",
                "silent",
                "--size",
                "128",
            ]
        )
        == 0
    )
    assert out.stat().st_size > 0


def test_text_sheet_one_cell_per_keyframe(tmp_path, capsys):
    out = tmp_path / "nihao.png"
    assert main(["visemes", "--sheet", str(out), "--pinyin", "ni3 hao3", "--size", "96"]) == 0
    sheet = np.asarray(Image.open(out))
    # ni3 hao3 -> I_dtn F_i I_gkh F_ao: 4 cells of 96 px in one row (+ 5 margins of 6 px)
    assert sheet.shape[1] == 4 * 96 + 5 * 6
    code, lines = run(["visemes", "--text", "你好"], capsys)
    assert code == 2 and len(lines) == 1


def test_exif_orientation_is_applied(shared, tmp_path):
    from ttvs.face.io import read_photo

    upright = Image.open(shared / "faces" / "woman-001.jpg")
    sideways = upright.transpose(Image.Transpose.ROTATE_90)  # stored as a phone would
    exif = sideways.getexif()
    exif[0x0112] = 6  # orientation: rotate 90 degrees clockwise to display
    path = tmp_path / "sideways.jpg"
    sideways.save(path, exif=exif, quality=95)
    got = read_photo(path).astype(np.int16)
    assert got.shape == (1000, 1000, 3)
    assert np.abs(got - np.asarray(upright.convert("RGB"))).mean() < 4  # JPEG noise only


def test_say_refuses_before_synthesis(tmp_path, capsys):
    side = tmp_path / "v.json"
    for argv in (
        ["say", "你好", "-o", str(tmp_path / "x.gif"), "--fps", "120"],
        ["say", "你好", "-o", str(tmp_path / "x.mp4"), "--size", "10"],
    ):
        code, lines = run([*argv, "--engine", "silent", "--visemes", str(side)], capsys)
        assert code == 2 and len(lines) == 1, lines
    assert list(tmp_path.iterdir()) == []


def test_render_checks_its_input(tmp_path, capsys):
    fap = tmp_path / "fast.fap"
    mask = " ".join(["0", "0", "1"] + ["0"] * 65)
    fap.write_text(f"2.1 fast 100000 2\n{mask}\n0 0\n{mask}\n1 100\n", encoding="utf-8")
    out = tmp_path / "x.mp4"
    code, lines = run(["render", str(fap), "-o", str(out)], capsys)
    assert code == 2 and len(lines) == 1 and "fps" in lines[0]
    doc = tmp_path / "t.json"
    assert main(["fap", "你好", "-o", str(tmp_path / "t.fap"), "--visemes", str(doc),
                 "--engine", "silent"]) == 0  # fmt: skip
    import json

    d = json.loads(doc.read_text(encoding="utf-8"))
    d["keyframes"][2]["t_s"] = d["keyframes"][1]["t_s"]
    bad = tmp_path / "dup.json"
    bad.write_text(json.dumps(d), encoding="utf-8")
    code, lines = run(["render", str(bad), "-o", str(out)], capsys)
    assert code == 1 and len(lines) == 1 and "keyframes[2]" in lines[0]
    d["keyframes"][2]["t_s"] += 0.01
    d["duration_s"] = 1e7
    bad.write_text(json.dumps(d), encoding="utf-8")
    code, lines = run(["render", str(bad), "-o", str(out)], capsys)
    assert code == 1 and len(lines) == 1 and "duration_s" in lines[0]
    code, lines = run(["render", str(doc), "-o", str(out), "--fps", "0"], capsys)
    assert code == 2 and len(lines) == 1
    assert not out.exists()


def test_pinyin_stdin_keeps_one_line_per_line(monkeypatch, capsys):
    import io
    import sys

    monkeypatch.setattr(sys, "stdin", io.StringIO("你好\nhello\n世界\n"))
    assert main(["pinyin", "-"]) == 0
    assert capsys.readouterr().out.splitlines() == ["ni3 hao3", "", "shi4 jie4"]


def test_visemes_sheet_size_is_checked(tmp_path, capsys):
    code, lines = run(["visemes", "--sheet", str(tmp_path / "s.png"), "--size", "10"], capsys)
    assert code == 2 and len(lines) == 1
