"""A/V checks on the rendered pixels: the mouth opens with the voice, and closes for b/p/m."""

from __future__ import annotations

import av
import numpy as np
import pytest

import ttvs
from ttvs.pipeline import track_keyframes
from ttvs.render import Renderer


def mouth_box(face, size: int) -> tuple[slice, slice]:
    """Rows and columns of the mouth in the output frame (from the lip feature points)."""
    renderer = Renderer(face, size=size)
    pts = np.array([face.vertices[face.feature_points[k]] for k in ("8.1", "8.2", "8.3", "8.4")])
    pts = renderer.to_output(pts)
    (x0, y0), (x1, y1) = pts.min(axis=0), pts.max(axis=0)
    pad = 0.15 * (x1 - x0)
    return slice(int(y0 - pad), int(y1 + 2 * pad)), slice(int(x0), int(x1) + 1)


def openness(frames: np.ndarray, box: tuple[slice, slice]) -> np.ndarray:
    """Per frame, how many mouth-region pixels differ from the closed-mouth frame (0 = at rest)."""
    roi = frames[:, box[0], box[1]].astype(np.int16)
    diff = np.abs(roi - roi[0]).max(axis=-1)
    return (diff > 40).sum(axis=(1, 2)).astype(np.float64)


@pytest.fixture(scope="module")
def face():
    return ttvs.load_face()


@pytest.mark.slow
def test_mouth_pixels_follow_the_audio_envelope(face, tmp_path):
    text = "我们一起学习普通话吧，大家都说好。老师把课文读给学生听。"
    out = tmp_path / "say.mp4"
    anim = ttvs.say(text, out, face=face, params=ttvs.AnimationParams(blink=False))
    with av.open(str(out)) as c:
        frames = np.stack([f.to_ndarray(format="rgb24") for f in c.decode(video=0)])
    with av.open(str(out)) as c:
        audio = np.concatenate([f.to_ndarray().mean(axis=0) for f in c.decode(audio=0)]).astype(
            np.float64
        )
        sr = c.streams.audio[0].rate
    fps = anim.track.fps
    n = len(frames)
    hop = int(round(sr / fps))
    padded = np.pad(audio, (hop // 2, n * hop))
    env_db = 10 * np.log10((padded[: n * hop].reshape(n, hop) ** 2).mean(axis=1) + 1e-8)
    mouth = openness(frames, mouth_box(face, frames.shape[1]))
    assert mouth.max() > 50  # the mouth visibly opens
    r = np.corrcoef(mouth, env_db)[0, 1]
    assert r > 0.3, r


@pytest.mark.parametrize("paper", [True, False])
def test_lips_close_on_bpm(face, paper):
    speech = ttvs.speak(None, pinyin="ma1 ba4 ma1 pa4", engine="silent")
    # still: the fixed pixel box assumes the head does not move (closures under head motion and
    # expressions are measured on the mesh in tests/motion)
    params = ttvs.AnimationParams(fps=100, blink=False, paper=paper, still=True)
    anim = ttvs.animate(speech, params)
    frames = np.stack(list(ttvs.frames(anim.track, face, size=256)))
    mouth = openness(frames, mouth_box(face, 256))
    # the track's own keyframes (default mode: each closure is a hold of two keyframes)
    kfs = track_keyframes(anim.keyframes, speech.timeline, params)
    bpm = [int(round(k.t_s * 100)) for k in kfs if k.viseme == "I_bpm"]
    vowels = [int(round(k.t_s * 100)) for k in kfs if k.viseme == "F_a"]
    if not paper:
        bpm = bpm[1::2]  # the hold's end: its start may be the first frame, at rest anyway
    assert len(bpm) == 4 and len(vowels) == 4
    peak = mouth[vowels].min()
    assert peak > 40
    for k in bpm[1:]:  # the first starts from rest anyway
        assert mouth[k] < 0.25 * peak, (k, mouth[k], peak)
