"""--framing on say, render and the learner's sheets: the frames show the framing's crop."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from ttvs import pipeline
from ttvs.cli import main
from ttvs.render import Renderer

SILENT = ["--engine", "silent", "--no-blink", "--size", "128"]


def first_frame(folder) -> np.ndarray:
    return np.asarray(Image.open(sorted(folder.glob("frame_*.png"))[0]).convert("RGB"))


def neutral(framing: str, size: int = 128) -> np.ndarray:
    return Renderer(pipeline.load_face(), size=size, framing=framing).neutral_frame()


def close(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and np.abs(a.astype(int) - b).mean() < 1.0


@pytest.mark.parametrize("framing", [None, "portrait", "photo", "mouth"])
def test_say_frames_show_the_framing(framing, tmp_path):
    out = tmp_path / "frames"
    flag = [] if framing is None else ["--framing", framing]
    assert main(["say", "啊", "-o", f"{out}/", *SILENT, *flag]) == 0
    first = first_frame(out)  # the rest pose before the syllable: the cropped photo
    want = framing or "portrait"
    assert close(first, neutral(want))
    for other in {"portrait", "photo", "mouth"} - {want}:
        assert not close(first, neutral(other)), other


def test_render_takes_framing(tmp_path):
    tl = tmp_path / "a.json"
    assert (
        main(["fap", "啊", "-o", str(tmp_path / "a.fap"), "--visemes", str(tl), *SILENT[:2]]) == 0
    )
    out = tmp_path / "frames"
    assert main(["render", str(tl), "-o", f"{out}/", "--size", "128", "--framing", "mouth"]) == 0
    assert close(first_frame(out), neutral("mouth"))


def test_unknown_framing_is_a_usage_error(tmp_path, capsys):
    out = tmp_path / "x.mp4"
    with pytest.raises(SystemExit) as exc:
        main(["say", "你好", "-o", str(out), *SILENT, "--framing", "wide"])
    assert exc.value.code == 2
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert len(err) == 1 and "framing" in err[0] and not out.exists()
    with pytest.raises(pipeline.UsageError):
        pipeline.framing_crop(pipeline.load_face(), "wide")


def test_sheets_default_to_the_mouth_and_take_framing(tmp_path):
    cells = {}
    for flag in ([], ["--framing", "portrait"], ["--framing", "mouth"]):
        out = tmp_path / f"s{len(cells)}.png"
        argv = ["visemes", "--sheet", str(out), "--pinyin", "a1", "--size", "96", *flag]
        assert main(argv) == 0
        sheet = np.asarray(Image.open(out).convert("RGB")).astype(int)
        cells[tuple(flag)] = sheet
    assert np.array_equal(cells[()], cells[("--framing", "mouth")])
    assert cells[()].shape == cells[("--framing", "portrait")].shape
    assert np.abs(cells[()] - cells[("--framing", "portrait")]).mean() > 5
