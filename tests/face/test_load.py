"""load_face / save_face: the default face, round trips, and every bad input -> FaceError."""

from __future__ import annotations

import importlib
import json
import struct
import zlib
from pathlib import Path

import numpy as np
import pytest

from ttvs.errors import FaceError
from ttvs.face import MAX_PIXELS, load_face, save_face

fit_module = importlib.import_module("ttvs.face.fit")


def png_header_only(path: Path, width: int, height: int) -> Path:
    """A PNG whose header claims width x height, with a tiny invalid body (an image bomb)."""

    def chunk(kind: bytes, data: bytes) -> bytes:
        return (
            struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
        )

    ihdr = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    body = zlib.compress(b"\x00" * 64)
    path.write_bytes(
        b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", body) + chunk(b"IEND", b"")
    )
    return path


def test_default_face(face):
    assert face.name == "default"
    assert face.image.dtype == np.uint8 and face.image.shape == (1000, 1000, 3)
    assert Path(face.photo).is_file()
    assert load_face("default") is face  # cached


def test_save_and_load_round_trip(face, tmp_path):
    out = save_face(face, tmp_path / "sub" / "me.json")
    d = json.loads(out.read_text())
    assert d["format"] == "ttvs-face" and not Path(d["photo"]).is_absolute()
    back = load_face(out)
    assert np.allclose(back.vertices, face.vertices, atol=1e-3)
    assert np.array_equal(back.triangles, face.triangles)
    assert np.array_equal(back.regions, face.regions)
    assert dict(back.feature_points) == dict(face.feature_points)
    assert back.fapu == pytest.approx(dict(face.fapu), abs=1e-3)
    assert {k: tuple(v) for k, v in back.contours.items()} == {
        k: tuple(v) for k, v in face.contours.items()
    }
    assert np.array_equal(back.image, face.image)
    assert tuple(back.crop) == tuple(face.crop)


def test_save_writes_image_when_photo_unknown(face, tmp_path):
    from dataclasses import replace

    anon = replace(face, photo=None)
    out = save_face(anon, tmp_path / "anon.json")
    assert (tmp_path / "anon.png").is_file()
    assert np.array_equal(load_face(out).image, face.image)


def test_missing_files(tmp_path):
    with pytest.raises(FaceError, match="does not exist"):
        load_face(tmp_path / "nope.json")
    with pytest.raises(FaceError, match="does not exist"):
        load_face(tmp_path / "nope.jpg")
    with pytest.raises(FaceError, match="does not exist"):
        load_face(tmp_path / "nope")


def test_corrupt_photo(tmp_path):
    bad = tmp_path / "bad.jpg"
    bad.write_bytes(b"\xff\xd8\xff\xe0" + np.random.default_rng(0).bytes(5000))
    with pytest.raises(FaceError, match="bad.jpg"):
        load_face(bad)


def test_truncated_photo(face, tmp_path):
    src = Path(face.photo).read_bytes()
    cut = tmp_path / "cut.jpg"
    cut.write_bytes(src[: len(src) // 3])
    with pytest.raises(FaceError, match="corrupt or truncated"):
        load_face(cut)


def test_not_an_image(tmp_path):
    txt = tmp_path / "notes.png"
    txt.write_text("hello, I am not a picture\n")
    with pytest.raises(FaceError, match="not a readable image"):
        load_face(txt)


def test_huge_image_refused_from_header(tmp_path):
    side = int(np.sqrt(MAX_PIXELS)) + 100
    bomb = png_header_only(tmp_path / "bomb.png", side, side)
    with pytest.raises(FaceError, match="megapixels"):
        load_face(bomb)
    # The face JSON path reads its photo through the same check.
    d = {"format": "ttvs-face", "photo": "bomb.png"}
    (tmp_path / "f.json").write_text(json.dumps(d))
    with pytest.raises(FaceError):
        load_face(tmp_path / "f.json")


def test_giant_image_header_refused(tmp_path):
    # Far beyond PIL's own bomb limit too: still one clear line about the size.
    bomb = png_header_only(tmp_path / "giant.png", 30000, 30000)
    with pytest.raises(FaceError, match="megapixels"):
        load_face(bomb)


def test_tiny_image_refused(tmp_path):
    from PIL import Image

    Image.new("RGB", (20, 20)).save(tmp_path / "tiny.png")
    with pytest.raises(FaceError, match="only 20x20"):
        load_face(tmp_path / "tiny.png")


def _face_dict(face, tmp_path) -> dict:
    return json.loads(save_face(face, tmp_path / "ok.json").read_text())


@pytest.mark.parametrize("drop", ["2.3", "8.3", "9.15", "3.5"])
def test_json_missing_points(face, tmp_path, drop):
    d = _face_dict(face, tmp_path)
    del d["feature_points"][drop]
    (tmp_path / "f.json").write_text(json.dumps(d))
    with pytest.raises(FaceError, match=rf"missing feature points {drop}"):
        load_face(tmp_path / "f.json")


@pytest.mark.parametrize(
    "mutate,msg",
    [
        (lambda d: d.pop("vertices"), "missing 'vertices'"),
        (lambda d: d.update(triangles=[[0, 1, 99999]]), "outside"),
        (lambda d: d.update(format="other"), "not a ttvs face"),
        (lambda d: d["contours"].pop("lip_inner_upper"), "missing contours lip_inner_upper"),
        (lambda d: d.update(photo="missing.jpg"), "does not exist"),
        (lambda d: d["feature_points"].update({"2.1": 10**6}), "refer to no vertex"),
        (lambda d: d.update(triangles=[t[::-1] for t in d["triangles"]]), "flipped"),
        (lambda d: d.update(vertices=[[x + 5000, y] for x, y in d["vertices"]]), "outside the"),
    ],
)
def test_json_errors(face, tmp_path, mutate, msg):
    d = _face_dict(face, tmp_path)
    mutate(d)
    (tmp_path / "f.json").write_text(json.dumps(d))
    with pytest.raises(FaceError, match=msg):
        load_face(tmp_path / "f.json")


def test_json_not_json(tmp_path):
    (tmp_path / "f.json").write_text("{not json")
    with pytest.raises(FaceError, match="not valid JSON"):
        load_face(tmp_path / "f.json")


def test_error_messages_are_one_line(tmp_path):
    (tmp_path / "f.json").write_text("{not json\n\n")
    with pytest.raises(FaceError) as exc:
        load_face(tmp_path / "f.json")
    assert "\n" not in str(exc.value)


def test_photo_without_detector_says_how(face, monkeypatch, tmp_path):
    monkeypatch.setattr("ttvs.face.have_detector", lambda: False)
    with pytest.raises(FaceError, match=r"pip install 'ttvs\[fit\]'"):
        load_face(face.photo)


def test_detector_missing_in_fit(face, monkeypatch):
    import builtins

    real_import = builtins.__import__

    def no_mediapipe(name, *a, **k):
        if name.startswith("mediapipe"):
            raise ImportError(name)
        return real_import(name, *a, **k)

    monkeypatch.setattr(builtins, "__import__", no_mediapipe)
    with pytest.raises(FaceError, match=r"ttvs\[fit\]"):
        fit_module.detect_landmarks(face.image)
