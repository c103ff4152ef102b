"""End-to-end real-time factor of ``ttvs say`` (text -> speech -> face video MP4).

RTF = processing seconds / audio seconds; the aim is at most 0.5 on a 2-core machine. The first
call loads the voice (its patched model is cached on disk after the very first run) and the text
models; the face is loaded before timing.
Run: ``.venv/bin/python bench/bench_say.py``.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import ttvs

TEXT = (
    "语音可视化系统把文字变成会说话的人脸。学习普通话的人可以看到每个音节的口型，"
    "老师可以用它准备课程，听力不好的人在嘈杂的环境里也更容易听懂。"
)


def main() -> None:
    face = ttvs.load_face()
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "say.mp4"
        for label in ("first call in this process", "warm"):
            t0 = time.perf_counter()
            anim = ttvs.say(TEXT, out, face=face)
            dt = time.perf_counter() - t0
            dur = anim.speech.timeline.duration_s
            print(
                f"ttvs say ({label}, fastspeech2, 512x512, 25 fps): {dt:.2f} s for {dur:.2f} s "
                f"of speech, RTF {dt / dur:.3f}"
            )


if __name__ == "__main__":
    main()
