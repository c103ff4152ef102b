"""Reading a timeline JSON back (``ttvs render``): the file's own parameters, checked by type."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ttvs import pipeline
from ttvs.errors import DataFileError, UsageError


@pytest.fixture(scope="module")
def doc(tmp_path_factory):
    """A timeline written with linear interpolation at 30 fps, and its animation."""
    d = tmp_path_factory.mktemp("tl")
    params = pipeline.AnimationParams(interp="linear", fps=30, beta0=0.4, blink=False)
    anim = pipeline.animate(pipeline.speak("你好世界", engine="silent"), params)
    path = d / "t.json"
    pipeline.write_outputs(anim, visemes=path)
    return json.loads(path.read_text(encoding="utf-8")), anim


def _write(tmp_path, d):
    p = tmp_path / "t.json"
    p.write_text(json.dumps(d), encoding="utf-8")
    return p


def test_render_honours_the_files_interpolation(tmp_path, doc):
    d, anim = doc
    back = pipeline.animation_from_file(_write(tmp_path, d), blink=False)
    assert back.params.interp == "linear" and back.params.beta0 == 0.4
    assert back.track.fps == 30
    # the JSON keeps times to the microsecond and FAPs to 4 decimals: equal within 0.01 FAP unit
    np.testing.assert_allclose(back.track.values, anim.track.values, atol=1e-2)
    quad = pipeline.animation_from_file(_write(tmp_path, d), interp="quadratic", blink=False)
    assert quad.params.interp == "quadratic"
    assert np.abs(quad.track.values - anim.track.values).max() > 1.0  # a different curve


def test_cli_render_uses_the_files_interpolation(tmp_path, doc, monkeypatch):
    """``ttvs render T.json`` without --interp: the track written equals the linear one."""
    from ttvs import cli

    seen = {}
    monkeypatch.setattr(
        pipeline, "write_video", lambda anim, *a, **k: seen.setdefault("anim", anim)
    )
    d, anim = doc
    assert cli.main(["render", str(_write(tmp_path, d)), "-o", str(tmp_path / "v.mp4")]) == 0
    assert seen["anim"].params.interp == "linear"


@pytest.mark.parametrize(
    ("key", "value", "needle"),
    [
        ("alpha", "abc", "params.alpha): must be a number, not 'abc'"),
        ("alpha", [1], "params.alpha): must be a number"),
        ("alpha", True, "params.alpha): must be a number"),
        ("alpha", 10**400, "params.alpha): must be a number, not 1000"),
        ("beta0", "0.5", "params.beta0): must be a number"),
        ("interp", 3, "params.interp): must be a string"),
        ("blink", "no", "params.blink): must be true or false"),
        ("seed", 1.5, "params.seed): must be a number"),
        ("alpha", 0.9, "(params): alpha=0.9 is out of range: use 0-0.5, 0.5 excluded"),
        ("interp", "cubic", "(params): unknown interpolation 'cubic'"),
    ],
)
def test_bad_params_are_one_line(tmp_path, doc, key, value, needle):
    d = json.loads(json.dumps(doc[0]))
    d["params"][key] = value
    with pytest.raises(DataFileError) as e:
        pipeline.animation_from_file(_write(tmp_path, d))
    msg = str(e.value)
    assert needle in msg and "\n" not in msg and len(msg) < 200, msg


def test_an_option_out_of_range_stays_a_usage_error(tmp_path, doc):
    with pytest.raises(UsageError):
        pipeline.animation_from_file(_write(tmp_path, doc[0]), fps=0.0)


@pytest.mark.parametrize("value", [10**400, 1e300, -(10**30)])
def test_huge_numbers_in_the_layout(tmp_path, doc, value):
    d = json.loads(json.dumps(doc[0]))
    d["fps"] = value
    with pytest.raises(DataFileError, match=r"\(fps\): must be a finite number"):
        pipeline.animation_from_file(_write(tmp_path, d))


def test_python_api_refuses_output_over_input(tmp_path):
    """``ttvs.say(..., output=photo)`` and ``fit_face(photo, output, preview=photo)``."""
    import shutil

    from ttvs.kernel.paths import same_file

    face = pipeline.load_face(None)
    photo = tmp_path / "me.gif"  # a name say() accepts as a video
    shutil.copy(face.photo, photo)
    before = photo.read_bytes()
    import dataclasses

    mine = dataclasses.replace(face, photo=str(photo))
    with pytest.raises(UsageError, match="is also the photo of the face"):
        pipeline.say("你好", photo, engine="silent", face=mine)
    with pytest.raises(UsageError, match="is also the photo"):
        pipeline.fit_face(photo, tmp_path / "f.json", preview=photo)
    assert photo.read_bytes() == before and same_file(photo, tmp_path / "." / "me.gif")
