"""The README's Python examples run as they are written."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from pathlib import Path

import pytest

from ttvs import pipeline

README = Path(__file__).resolve().parents[1] / "README.md"
BLOCKS = re.findall(r"```python\n(.*?)```", README.read_text(encoding="utf-8"), flags=re.S)


def test_readme_has_python_examples():
    assert len(BLOCKS) >= 2


@pytest.mark.parametrize("index", range(len(BLOCKS)))
def test_readme_example_runs(index, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    code = BLOCKS[index]
    exec(compile(code, f"README.md[python block {index}]", "exec"), {"__name__": "__readme__"})
    out = capsys.readouterr().out.splitlines()
    # every print() in the example states its exact output in a trailing comment
    expected = [m.group(1).strip() for m in re.finditer(r"print\(.*\)\s*#\s*(.*)", code)]
    assert [line.strip() for line in out] == expected


JS_BLOCKS = re.findall(r"```js\n(.*?)```", README.read_text(encoding="utf-8"), flags=re.S)
#: What the browser gives the README's JS examples: fetch of local files, an audio clock that
#: advances 20 ms a frame, a three.js-like avatar mesh, and the app's own Azure handler.
JS_STUB = """
import { readFileSync } from "node:fs";
const fetch = async (p) => ({ text: async () => readFileSync(p, "utf8"),
                              json: async () => JSON.parse(readFileSync(p, "utf8")) });
let n = 0;
const audio = { get currentTime() { return n * 0.02; } };
globalThis.requestAnimationFrame = (f) => { if (++n < 100) f(); };
const mesh = { morphTargetDictionary: { viseme_sil: 0, viseme_PP: 1, viseme_FF: 2, viseme_U: 3 },
               morphTargetInfluences: [0, 0, 0, 0], max: [0, 0, 0, 0] };
const seen = new Set();
const showViseme = (v) => seen.add(v);
"""


@pytest.mark.skipif(shutil.which("node") is None, reason="no node")
@pytest.mark.parametrize("index", range(len(JS_BLOCKS)))
def test_readme_js_example_runs(index, tmp_path):
    """The avatar-export JS examples run on the files ttvs writes (不怕风: b, p, f, u)."""
    anim = pipeline.animate(pipeline.speak("不怕风", engine="silent"))
    pipeline.write_outputs(anim, ovr=tmp_path / "a-ovr.csv", azure=tmp_path / "a-azure.json")
    code = JS_BLOCKS[index].replace(
        "mesh.morphTargetInfluences[k] = Number(row[i + 2]);",
        "mesh.morphTargetInfluences[k] = Number(row[i + 2]);"
        " mesh.max[k] = Math.max(mesh.max[k], mesh.morphTargetInfluences[k]);",
    )
    script = tmp_path / "example.mjs"
    script.write_text(JS_STUB + code + "\nconsole.log(JSON.stringify([mesh.max, [...seen]]));\n")
    done = subprocess.run(
        ["node", str(script)], cwd=tmp_path, capture_output=True, text=True, timeout=60
    )
    assert done.returncode == 0, done.stderr
    peak, visemes = json.loads(done.stdout)
    if "a-ovr.csv" in code:
        assert peak[0] == 1.0 and peak[1] > 0.9 and peak[2] > 0.5  # sil, PP at b/p, FF at f
    else:
        assert {0, 21, 7, 2}.issubset(visemes)
