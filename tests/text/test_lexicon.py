"""jieba's dictionary and pypinyin's phrases read per word from SQLite (ttvs.text.lexicon) give
exactly what the loaded dictionaries give: the same entries, the same segmentation, the same
readings of the CPP dev sentences; an unusable cache falls back to loading them whole."""

from __future__ import annotations

import json
import os
import random
import subprocess
import sys
from pathlib import Path

import pytest

from ttvs.text import lexicon, per_char_pinyin
from ttvs.text.g2p import _jieba, _phrases

MARK = "\u2581"


def _dev_sentences(shared: Path, n: int) -> list[str]:
    lines = (shared / "data" / "cpp-dev" / "dev.sent").read_text(encoding="utf-8").splitlines()
    return [s.replace(MARK, "") for s in lines[:n]]


@pytest.fixture(scope="module")
def loaded_jieba():
    """A jieba tokenizer that loaded its dictionary the library's own way."""
    jieba = lexicon.import_jieba()
    tk = jieba.Tokenizer()
    tk.initialize()
    return tk


def test_the_sqlite_frequencies_are_jiebas(loaded_jieba):
    cached = lexicon.jieba_freq()
    assert cached is not None
    freq, total = cached
    assert total == loaded_jieba.total
    keys = random.Random(0).sample(sorted(loaded_jieba.FREQ), 5000)
    assert all(freq[k] == loaded_jieba.FREQ[k] for k in keys)
    assert all(k + "鿿" not in freq for k in keys[:500])  # and nothing more
    assert freq.get("不是一个词吧") is None and "" not in freq


def test_segmentation_is_the_same(shared, loaded_jieba):
    jb = _jieba()
    assert jb.dt.FREQ.__class__ is lexicon.Lexicon  # the SQLite one is in use
    for s in _dev_sentences(shared, 2000):
        assert list(jb.cut(s)) == list(loaded_jieba.cut(s)), s


def test_the_sqlite_phrases_are_pypinyins():
    from pypinyin.phrases_dict import phrases_dict

    table = _phrases()
    assert isinstance(table, lexicon.Lexicon)
    keys = random.Random(1).sample(sorted(phrases_dict), 5000)
    assert all(table[k] == phrases_dict[k] for k in keys)
    assert table.get("不是一个词吧") is None


def test_readings_equal_the_loaded_dictionaries(shared, tmp_path):
    """The same dev sentences read in a process whose cache is unusable (a file where the
    folder should be): it loads the dictionaries whole, with the same readings."""
    sents = _dev_sentences(shared, 600)
    blocker = tmp_path / "not-a-folder"
    blocker.write_text("")
    code = (
        "import json, sys; from ttvs.text import per_char_pinyin, lexicon; "
        "from ttvs.text.g2p import _jieba; "
        "out = [per_char_pinyin(s) for s in json.load(sys.stdin)]; "
        "assert lexicon.jieba_freq() is None and not isinstance(_jieba().dt.FREQ, "
        "lexicon.Lexicon); json.dump(out, sys.stdout)"
    )
    env = {**os.environ, "TTVS_CACHE_DIR": str(blocker / "cache")}
    proc = subprocess.run(
        [sys.executable, "-c", code], input=json.dumps(sents), capture_output=True, text=True,
        env=env, check=True,
    )  # fmt: skip
    whole = json.loads(proc.stdout)
    assert "loading the dictionary whole" in proc.stderr
    assert [per_char_pinyin(s) for s in sents] == whole


def test_writes_stay_in_memory_and_win(tmp_path, monkeypatch):
    monkeypatch.setenv("TTVS_CACHE_DIR", str(tmp_path))
    table = lexicon.module_table("ttvs.kernel.pinyin", "ABBREVIATIONS", "ttvs")
    if table is None:  # pragma: no cover - the kernel table was renamed
        pytest.skip("no small table to snapshot")
    key = next(iter(table))
    table[key] = "x"
    table["新词"] = "y"
    assert table[key] == "x" and table["新词"] == "y" and "新词" in set(table)
    del table["新词"]
    assert "新词" not in table
    assert list(tmp_path.glob("*.sqlite"))  # built once in the cache folder


def test_the_sqlite_cedict_phrases_are_pypinyin_dicts():
    pytest.importorskip("pypinyin_dict")
    from pypinyin_dict.phrase_pinyin_data import cc_cedict

    from ttvs.text.g2p import _cedict_phrases

    table = _cedict_phrases()
    assert isinstance(table, lexicon.Lexicon)
    keys = random.Random(2).sample(sorted(cc_cedict.phrases_dict), 3000)
    assert all(table[k] == cc_cedict.phrases_dict[k] for k in keys)
