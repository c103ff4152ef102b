"""Hand-built timelines, keyframes and tracks for the exporter tests (no other stage involved)."""

from __future__ import annotations

import numpy as np

from ttvs import timebase
from ttvs.types import (
    N_FAPS,
    VISEME_COLUMNS,
    Break,
    FapTrack,
    Keyframe,
    Phone,
    Syllable,
    Timeline,
)

DURATION_S = 0.9

#: Held-out sentences for the avatar exports (no mapping was tuned on them): zero initials
#: (a o e ai ao ou an en ang, weng, yue, yuan, er), the apical vowel after zh/sh/z/c, b/p/m, f
#: and l in many contexts, rounded u/o/ü, sentence pauses.
HELD_OUT_SENTENCES = (
    "我爱北京天安门，天安门上太阳升。",
    "欧阳阿姨饿了，二话不说就去买包子。",
    "分发飞机票的服务员很温和。",
    "鹅鹅鹅，曲项向天歌。",
    "昂首挺胸，熬夜看书。",
    "哦，原来如此，恩情难忘。",
    "翁老师约我明天去游泳。",
)


def make_timeline() -> Timeline:
    """你好 (ni3 hao3) between two pauses, 0.9 s."""
    syllables = (
        Syllable("你", "ni3", "n", "i", 3, Break.WORD),
        Syllable("好", "hao3", "h", "ao", 3, Break.SENTENCE),
    )
    phones = (
        Phone("pause", "sil", 0.0, 0.1),
        Phone("initial", "n", 0.1, 0.18, 0),
        Phone("final", "i", 0.18, 0.35, 0),
        Phone("initial", "h", 0.35, 0.43, 1),
        Phone("final", "ao", 0.43, 0.7, 1),
        Phone("pause", "pau", 0.7, DURATION_S),
    )
    return Timeline(syllables, phones, DURATION_S, "silent")


def make_keyframes() -> list[Keyframe]:
    rng = np.random.default_rng(7)
    spec = [
        (0.05, "REST", "rest", None),
        (0.14, "I_dtn", "initial", 0),
        (0.265, "F_i", "final", 0),
        (0.39, "I_gkh", "initial", 1),
        (0.5, "F_a", "final", 1),
        (0.62, "F_u", "final", 1),
        (0.8, "REST", "rest", None),
    ]
    out = []
    for t, v, part, syl in spec:
        faps = np.zeros(28) if v == "REST" else rng.uniform(-700, 700, 28)
        out.append(Keyframe(t, v, part, syl, faps))
    return out


def make_track(n: int | None = None, fps: float = 25.0, seed: int = 3) -> FapTrack:
    """A smooth float track over the 28 viseme FAPs (mask = those 28)."""
    n = timebase.n_frames(DURATION_S, fps) if n is None else n
    t = timebase.frame_times(n, fps)
    values = np.zeros((n, N_FAPS))
    rng = np.random.default_rng(seed)
    amp = rng.uniform(-600, 600, VISEME_COLUMNS.size)
    values[:, VISEME_COLUMNS] = amp * np.sin(2 * np.pi * 1.3 * t)[:, None]
    mask = np.zeros(N_FAPS, dtype=bool)
    mask[VISEME_COLUMNS] = True
    return FapTrack(fps=fps, values=values, mask=mask, name="nihao")
