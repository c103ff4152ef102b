"""Regenerate the end-to-end golden files in tests/data/golden/ (run after a deliberate change).

    .venv/bin/python tests/make_golden.py

Each sentence goes through the silent engine (deterministic timing) in paper mode (``paper=True``:
the paper's keyframe timing, formula 5 and interpolation, nothing of the improved mode's lead and
holds) with no blinks; the .fap and timeline JSON are stored. Review the diff before committing
new goldens.
"""

from __future__ import annotations

from pathlib import Path

import ttvs

GOLDEN = Path(__file__).resolve().parent / "data" / "golden"
SENTENCES = {
    "nihao": {"text": "你好，世界。"},
    "hanghang": {"text": "银行行长在长城上。"},
    "lvse": {"pinyin": "lv4 se4 de5 , bu4 da4 ."},
    "putonghua": {"text": "我们一起学习普通话吧！"},
}


def build(name: str) -> ttvs.Animation:
    spec = SENTENCES[name]
    speech = ttvs.speak(spec.get("text"), pinyin=spec.get("pinyin"), engine="silent")
    # paper mode (which is also still): the goldens pin the paper's viseme track; tests/motion
    # measures the motion layers and tests/test_visual_timing.py the default mode's timing
    return ttvs.animate(speech, ttvs.AnimationParams(blink=False, paper=True))


def main() -> None:
    GOLDEN.mkdir(parents=True, exist_ok=True)
    for name in SENTENCES:
        anim = build(name)
        ttvs.write_outputs(anim, fap=GOLDEN / f"{name}.fap", visemes=GOLDEN / f"{name}.json")
        print("wrote", name)


if __name__ == "__main__":
    main()
