"""The ``mouth`` framing (the lip-reader's close-up) keeps the head still: no smeared edges."""

from __future__ import annotations

import numpy as np

from ttvs import pipeline


def test_mouth_framing_edges_do_not_smear_while_the_head_moves():
    sp = pipeline.speak("你好，欢迎学习普通话。今天天气很好吗？", engine="silent")
    anim = pipeline.animate(sp, pipeline.AnimationParams(blink=False))
    assert np.abs(anim.track.values[:, 47:50]).max() > 0  # the head does move in this track
    face = pipeline.load_face(None)
    frames = list(pipeline.frames(anim.track, face, size=128, framing="mouth"))
    first = frames[0].astype(np.int16)
    border = np.zeros(first.shape[:2], bool)
    border[:4, :] = border[-4:, :] = border[:, :4] = border[:, -4:] = True
    worst = max(np.abs(f.astype(np.int16) - first)[border].mean() for f in frames)
    assert worst < 2.0, worst  # the frame's edges are the still photo (with motion: streaks)
