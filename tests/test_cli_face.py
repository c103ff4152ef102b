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
    assert code == 1 and len(lines) == 1 and ".avi" in lines[0]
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
