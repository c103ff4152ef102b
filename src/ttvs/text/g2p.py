"""Hanzi -> pinyin with dictionary tones, polyphones resolved in context.

How a character's reading is chosen (measured on the CPP dev split, see ``bench/bench_g2p.py``):

1. ttvs's own phrase table (``data/text/phrases.txt``): the longest entry covering the character
   wins. It holds real words whose reading pypinyin's phrase dictionary gets wrong or lacks, and
   words the neural model reads wrongly with high confidence. Then the context rules of
   ``data/text/polyphone_rules.txt`` (``《...传》`` is zhuàn, ``很长`` is cháng, ...).
2. A polyphonic character (several readings in CC-CEDICT) gets the reading of its word from
   pypinyin's phrase dictionary -- the jieba word containing it (CC-CEDICT's reading of the word,
   from PyPI ``pypinyin-dict``, where pypinyin lacks it), or else the one reading that all
   dictionary phrases covering it agree on -- unless the g2pM BiLSTM (:mod:`ttvs.text.bilstm`)
   prefers another reading with probability above :data:`MODEL_OVERRULES` -- never against a
   common word both dictionaries read alike (:func:`firm_word`: 家长 zhǎng) or a neutral tone
   the model can output (杯子 zi5); see :func:`choose`. Without a phrase, the character's
   default from ``polyphone_rules.txt`` if it has one (没 méi, 都 dōu), else the BiLSTM decides.
   (On everyday sentences, ``tests/text/everyday``, the model alone misreads free morphemes
   the way Wikipedia uses them: 他没来 mò, 为你 wéi.)
   (pypinyin's phrases alone: 87.5 %; g2pM alone: 97.4 %; this: see ``bench/bench_g2p.py``, and
   :mod:`ttvs.text.evaluate` for the cross-validated estimate on unseen text, lower than the
   dev figure because most own phrases were found on dev sentences.)
3. A character with one reading: its word's phrase reading (lexical neutral tones such as
   ``peng2 you5``), else CC-CEDICT's reading, else pypinyin's first reading.
4. 儿 ending a word that CC-CEDICT reads with the rhotic suffix (哪儿, 一点儿, 玩儿: see
   :func:`erhua_positions`) is ``er5`` whatever the steps above chose; a full 儿 (女儿, 婴儿) keeps
   ``er2``. The speech engines join such an ``er5`` to the syllable before it (nǎr).

Traditional characters are read through their simplified forms (OpenCC ``t2s``). Readings are
dictionary tones: the tone sandhi of 一 and 不 that pypinyin's phrases carry is
undone. Characters with no known reading get ``None``.
"""

from __future__ import annotations

import logging
import re
from collections.abc import Mapping, Sequence
from functools import cache, lru_cache

from ttvs.errors import DataFileError
from ttvs.resources import read_text
from ttvs.text import bilstm, lexicon
from ttvs.text.chars import HANZI_RE
from ttvs.text.syllable import SYLLABLES, aliases

log = logging.getLogger(__name__)

#: The BiLSTM overrules a phrase-dictionary reading only when at least this sure of another one.
MODEL_OVERRULES = 0.999
#: ... and never that of a common word (at least this often in jieba's dictionary, about its
#: 9,000 commonest) that pypinyin's phrases and CC-CEDICT read alike: 家长 jiāzhǎng, 漫长, 商量
#: (on HSK sentences the model read them chángjiā..., on the CPP dev split it was never right
#: against such a word). See :func:`firm_word`.
FIRM_FREQ = 1000
#: Longest pypinyin phrase searched around a polyphonic character (longer ones are rare).
_MAX_PHRASE = 7
#: Context kept on each side of a window when long sentences are cut for the BiLSTM (characters).
_CONTEXT = 32
_WINDOW = 160


_TONE_MARKS = {
    "ā": ("a", 1), "á": ("a", 2), "ǎ": ("a", 3), "à": ("a", 4),
    "ē": ("e", 1), "é": ("e", 2), "ě": ("e", 3), "è": ("e", 4),
    "ī": ("i", 1), "í": ("i", 2), "ǐ": ("i", 3), "ì": ("i", 4),
    "ō": ("o", 1), "ó": ("o", 2), "ǒ": ("o", 3), "ò": ("o", 4),
    "ū": ("u", 1), "ú": ("u", 2), "ǔ": ("u", 3), "ù": ("u", 4),
    "ǖ": ("v", 1), "ǘ": ("v", 2), "ǚ": ("v", 3), "ǜ": ("v", 4), "ü": ("v", 0),
    "ń": ("n", 2), "ň": ("n", 3), "ǹ": ("n", 4), "ḿ": ("m", 2), "m̀": ("m", 4),
    "ê̄": ("ê", 1), "ế": ("ê", 2), "ê̌": ("ê", 3), "ề": ("ê", 4),
}  # fmt: skip
_CITATION = {"一": "yi1", "不": "bu4"}  # pypinyin's phrases carry their sandhi (yi2 ge4, bu2 shi4)


@lru_cache(maxsize=65536)
def tone3(marked: str) -> str | None:
    """A pypinyin tone-mark reading (``"lǜ"``) -> ``"lv4"``; None if it is no Mandarin syllable.

    Examples
    --------
    >>> tone3("lǜ"), tone3("zi"), tone3("ń")
    ('lv4', 'zi5', 'en2')
    """
    tone = 5
    out = []
    for ch in marked.lower():
        base, t = _TONE_MARKS.get(ch, (ch, 0))
        out.append(base)
        if t:
            tone = t
    return valid("".join(out), tone)


def valid(toneless: str, tone: int) -> str | None:
    """``toneless + str(tone)`` if it is a syllable (after :func:`aliases`), else None."""
    toneless = toneless.replace("u:", "v").replace("ü", "v")
    toneless = aliases().get(toneless, toneless)
    if toneless in SYLLABLES and 1 <= tone <= 5:
        return f"{toneless}{tone}"
    return None


def _digit_reading(p: str) -> str | None:
    """CC-CEDICT style ``"lu:4"`` / ``"r5"`` -> ``"lv4"`` / ``"er5"``."""
    if not p or p[-1] not in "12345":
        return None
    return valid(p[:-1], int(p[-1]))


@cache
def _t2s():
    import opencc  # OpenCC's traditional -> simplified tables (Apache-2.0)

    return opencc.OpenCC("t2s")


#: Characters OpenCC maps although simplified text uses them with readings of their own
#: (乾隆 qián, 於 yū, 藉 jí, 哪吒 zhā, 哩 li, 著 zhù ...): they never decide that a text is
#: traditional.
_ALSO_SIMPLIFIED = frozenset("於藉吒薹乾閤菸昇徵蒐哩拚朮脣説産寀篠澐著")
#: Share of a sentence's hanzi that must be traditional-only for it to be read as traditional.
_TRADITIONAL_SHARE = 0.15


def to_simplified(text: str) -> str:
    """A sentence in traditional characters -> simplified, one character for one.

    A sentence is converted (OpenCC ``t2s``, phrase-aware) only when enough of its characters
    exist in traditional writing only; simplified text with a few variant forms (乾隆) is kept.

    >>> to_simplified("銀行行長在長城上"), to_simplified("乾隆年间"), to_simplified("音樂")
    ('银行行长在长城上', '乾隆年间', '音乐')
    """
    if text.isascii():
        return text
    out = _t2s().convert(text)
    if len(out) != len(text):  # a phrase mapping changed the length: convert char by char
        out = "".join(c if len(x := _t2s().convert(c)) != 1 else x for c in text)
    traditional = sum(
        a != b and a not in _ALSO_SIMPLIFIED and "\u4e00" <= b <= "\u9fff"
        for a, b in zip(text, out, strict=True)
    )
    hanzi = len(HANZI_RE.findall(text))
    return out if traditional and traditional >= _TRADITIONAL_SHARE * hanzi else text


@cache
def _jieba():
    jieba = lexicon.import_jieba()
    jieba.setLogLevel(logging.WARNING)
    with jieba.dt.lock:
        cached = None if jieba.dt.initialized else lexicon.jieba_freq()
        if cached is not None:  # the dictionary read per word from SQLite (ttvs.text.lexicon)
            jieba.dt.FREQ, jieba.dt.total = cached
            jieba.dt.initialized = True
    jieba.initialize()  # a no-op once initialized; else jieba loads its dictionary whole
    return jieba


@cache
def _phrases() -> Mapping[str, list[list[str]]]:
    cached = lexicon.phrases()  # read per word from SQLite (ttvs.text.lexicon)
    if cached is not None:
        return cached
    from pypinyin.phrases_dict import phrases_dict

    return phrases_dict


def _table_reading(
    table: Mapping[str, list[list[str]]], word: str
) -> tuple[str | None, ...] | None:
    """A phrase table's first reading of ``word``, tone-3 style, or None if it has none."""
    entry = table.get(word)
    if entry is None or len(entry) != len(word):
        return None
    return tuple(tone3(alts[0]) for alts in entry)


@lru_cache(maxsize=65536)
def _phrase_reading(word: str) -> tuple[str | None, ...] | None:
    """pypinyin's reading of a multi-character word, tone-3 style, or None if it has none."""
    return _table_reading(_phrases(), word)


@cache
def _cedict_phrases() -> Mapping[str, list[list[str]]]:
    """CC-CEDICT's words with their pinyin, as PyPI ``pypinyin-dict`` packages them (read
    directly: its ``load()``, which would rewrite pypinyin's own tables, is never called),
    read per word from SQLite (``ttvs.text.lexicon``: importing it costs 0.8 s)."""
    cached = lexicon.module_table(
        "pypinyin_dict.phrase_pinyin_data.cc_cedict", "phrases_dict", "pypinyin-dict"
    )
    if cached is not None:
        return cached
    from pypinyin_dict.phrase_pinyin_data import cc_cedict

    return cc_cedict.phrases_dict


@lru_cache(maxsize=65536)
def _cedict_reading(word: str) -> tuple[str | None, ...] | None:
    """CC-CEDICT's reading of a multi-character word, tone-3 style, or None if it has none."""
    return _table_reading(_cedict_phrases(), word)


@cache
def own_phrases() -> dict[str, tuple[str, ...]]:
    """ttvs's phrase table ``data/text/phrases.txt``: word -> readings (validated)."""
    name = "ttvs/data/text/phrases.txt"
    out: dict[str, tuple[str, ...]] = {}
    for n, line in enumerate(read_text("text/phrases.txt").splitlines(), 1):
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        word, _, rest = line.partition("\t")
        readings = tuple(rest.split())
        if len(readings) != len(word) or not all(HANZI_RE.fullmatch(c) for c in word):
            raise DataFileError(name, f"{word!r} needs one reading per hanzi", n)
        for r in readings:
            if r[-1:] not in tuple("12345") or valid(r[:-1], int(r[-1])) != r:
                raise DataFileError(name, f"bad reading {r!r} for {word!r}", n)
        if word in out:
            raise DataFileError(name, f"{word!r} is listed twice", n)
        out[word] = readings
    return out


@cache
def polyphone_rules() -> tuple[list[tuple[re.Pattern, str]], dict[str, str]]:
    """``data/text/polyphone_rules.txt``: (context rules, per-character defaults), validated."""
    rules, defaults, _ = _parse_rules()
    return rules, defaults


@cache
def free_rules() -> frozenset[int]:
    """Indices (in :func:`polyphone_rules`) of the ``free`` rules: they read a character only
    where it is no part of a word of jieba's dictionary that the phrase dictionaries read (为
    before a pronoun, but not in 成为他)."""
    return _parse_rules()[2]


@cache
def _parse_rules() -> tuple[list[tuple[re.Pattern, str]], dict[str, str], frozenset[int]]:
    name = "ttvs/data/text/polyphone_rules.txt"
    rules: list[tuple[re.Pattern, str]] = []
    defaults: dict[str, str] = {}
    free: set[int] = set()
    for n, line in enumerate(read_text("text/polyphone_rules.txt").splitlines(), 1):
        if not line.strip() or line.startswith("#"):
            continue
        kind, _, rest = line.partition("\t")
        what, _, reading = rest.partition("\t")
        reading = reading.strip()
        if reading[-1:] not in tuple("12345") or valid(reading[:-1], int(reading[-1])) != reading:
            raise DataFileError(name, f"bad reading {reading!r}", n)
        if kind in ("rule", "free"):
            if kind == "free":
                free.add(len(rules))
            try:
                rules.append((re.compile(what), reading))
            except re.error as exc:
                raise DataFileError(name, f"bad regex {what!r}: {exc}", n) from None
        elif kind == "default" and len(what) == 1 and HANZI_RE.fullmatch(what):
            defaults[what] = reading
        else:
            raise DataFileError(
                name,
                "expected rule|free<TAB>regex<TAB>reading or default<TAB>char<TAB>reading",
                n,
            )
    return rules, defaults, frozenset(free)


def rule_matches(text: str, i: int, span: list[tuple[int, int, bool]]) -> list[tuple[int, str]]:
    """The context rules that read ``text[i]``: ``(index, reading)``, in file order (``span``
    as for :func:`_own_reading`: a ``free`` rule skips a character inside a dictionary word)."""
    free = free_rules()
    out = []
    for ri, (pattern, reading) in enumerate(polyphone_rules()[0]):
        if ri in free and _in_read_word(text, span, i):
            continue
        if any(m.start() == i and m.end() == i + 1 for m in pattern.finditer(text)):
            out.append((ri, reading))
    return out


def _rule_readings(text: str, span: list[tuple[int, int, bool]]) -> dict[int, str]:
    """Positions of ``text`` that a context rule reads, and their readings."""
    out: dict[int, str] = {}
    free = free_rules()
    for ri, (pattern, reading) in enumerate(polyphone_rules()[0]):
        for m in pattern.finditer(text):
            if m.end() - m.start() == 1 and not (
                ri in free and _in_read_word(text, span, m.start())
            ):
                out.setdefault(m.start(), reading)
    return out


def _in_read_word(text: str, span: list[tuple[int, int, bool]], i: int) -> bool:
    """Whether ``text[i]`` is part of a jieba dictionary word that pypinyin's phrases or
    CC-CEDICT read (成为, 认为; not jieba's odd 塞进, which no dictionary reads)."""
    ws, we, strong = span[i]
    word = text[ws:we]
    return strong and (_phrase_reading(word) is not None or _cedict_reading(word) is not None)


@lru_cache(maxsize=65536)
def dictionaries_agree(word: str) -> bool:
    """Whether pypinyin's phrase dictionary and CC-CEDICT both read ``word`` (two or more
    characters), alike: the same syllables; a neutral tone in one agrees with any tone in the
    other (商量 liáng / liang)."""
    if len(word) < 2:
        return False
    a, b = _phrase_reading(word), _cedict_reading(word)
    if a is None or b is None:
        return False
    return all(
        x is not None and y is not None and x[:-1] == y[:-1] and (x == y or "5" in (x[-1], y[-1]))
        for x, y in zip(a, b, strict=True)
    )


def firm_word(word: str) -> bool:
    """Whether the BiLSTM may never overrule the phrase reading of ``word``: a common word
    (:data:`FIRM_FREQ`) that both phrase dictionaries read alike (:func:`dictionaries_agree`)."""
    return (_jieba().dt.FREQ.get(word) or 0) >= FIRM_FREQ and dictionaries_agree(word)


def firm_readings(word: str, off: int) -> tuple[str, ...]:
    """The readings the dictionaries give ``word[off]`` if ``word`` is a :func:`firm_word`:
    pypinyin's and all of CC-CEDICT's (妻子 qīzǐ "wife and children" / qīzi "wife"), else
    ``()``. The BiLSTM may pick only among them (妻子 qīzi, but not 商量 shāngliàng)."""
    if not firm_word(word):
        return ()
    out = [_phrase_reading(word)[off]]  # type: ignore[index]
    out += [tone3(alt) for alt in _cedict_phrases()[word][off]]
    return tuple(dict.fromkeys(r for r in out if r is not None))


def choose(
    probs: Mapping[str, float],
    hint: str | None,
    firm: Sequence[str] = (),
    agreed: bool = False,
    threshold: float = MODEL_OVERRULES,
) -> str:
    """The BiLSTM's reading (``probs``: reading -> probability) against the phrase ``hint``.

    The hint wins unless the model is at least ``threshold`` sure of another reading, and
    always when the model's reading is not among the ``firm`` ones (:func:`firm_readings`, if
    any) or the hint is a neutral tone the model can output: that
    is a lexical fact of the word (杯子 bēizi, 里头 lǐtou), which the model, trained on CPP's
    citation-tone labels, reads as a full tone (on CPP dev it never overruled one). A
    neutral-tone hint the model cannot output loses to the model's full tone of the same
    syllable (CC-CEDICT and CPP give 弟弟 dìdì), but wins when both dictionaries read the word so
    (``agreed``, :func:`dictionaries_agree`) and the model prefers another syllable although it
    knows the hint's (暖和 nuǎnhuo, not nuǎnhé).
    """
    best = max(probs, key=probs.__getitem__)
    if hint is None or hint == best:
        return best
    if hint not in probs:
        knows = any(r[:-1] == hint[:-1] for r in probs)
        return hint if agreed and hint[-1] == "5" and knows and best[:-1] != hint[:-1] else best
    if firm:
        return best if _digit_reading(best) in firm else hint
    return hint if hint[-1] == "5" or probs[best] < threshold else best


@cache
def _own_max_len() -> int:
    return max((len(w) for w in own_phrases()), default=1)


@lru_cache(maxsize=65536)
def char_reading(ch: str) -> str | None:
    """The context-free reading of one hanzi (CC-CEDICT's single one, else pypinyin's first)."""
    if ch in _CITATION:
        return _CITATION[ch]
    m = bilstm.model()
    cands = m.readings(ch)
    if cands:
        return cands[0]
    single = m.single.get(ch)
    if single is not None and (r := _digit_reading(single)) is not None:
        return r
    from pypinyin.pinyin_dict import pinyin_dict

    for alt in pinyin_dict.get(ord(ch), "").split(","):
        if alt and (r := tone3(alt)) is not None:
            return r
    return None


def _covering(text: str, i: int, table, max_len: int) -> list[tuple[str, int]]:
    """Entries of ``table`` (length >= 2) covering position ``i``: ``(word, offset of i)``."""
    out = []
    n = len(text)
    for start in range(max(0, i - max_len + 1), i + 1):
        for end in range(min(n, start + max_len), max(i + 1, start + 2) - 1, -1):
            w = text[start:end]
            if w in table:
                out.append((w, i - start))
    return out


def _cuts_word(span: list[tuple[int, int, bool]], s: int, e: int) -> bool:
    """Whether ``[s, e)`` cuts through a dictionary word (see :func:`_own_reading`)."""
    first, last = span[s], span[e - 1]  # only these two words can be cut
    return (first[2] and first[0] < s and first[1] < e) or (last[2] and last[1] > e and last[0] > s)


def _inside_phrase(text: str, span: list[tuple[int, int, bool]], s: int, e: int) -> bool:
    """Whether ``[s, e)`` lies inside a longer word that pypinyin's phrase dictionary reads
    (在劫难逃 is read as a whole, not through 劫难)."""
    ws, we, _ = span[s]
    return ws <= s and e <= we and we - ws > e - s and _phrase_reading(text[ws:we]) is not None


def _own_reading(text: str, i: int, span: list[tuple[int, int, bool]]) -> str | None:
    """The reading of ``text[i]`` from the longest own phrase covering it.

    A phrase may not cut through a dictionary word of the segmentation (``span[k]``: start, end
    and "is a multi-character word of jieba's dictionary" of the word holding character ``k``),
    so 调节 is not read inside 强调|节拍; words jieba only guessed (its HMM) do not block. Nor
    may it lie inside a longer word of pypinyin's phrase dictionary.
    """
    hits = [
        (w, off)
        for w, off in _covering(text, i, own_phrases(), _own_max_len())
        if not _cuts_word(span, i - off, i - off + len(w))
        and not _inside_phrase(text, span, i - off, i - off + len(w))
    ]
    if not hits:
        return None
    w, off = max(hits, key=lambda h: len(h[0]))  # longest entry wins; ties: leftmost
    return own_phrases()[w][off]


def _phrase_hint(
    text: str, i: int, word: str, off: int, span: list[tuple[int, int, bool]]
) -> str | None:
    """The phrase-dictionary reading of ``text[i]``: its jieba word's (pypinyin's phrase
    dictionary, else CC-CEDICT's), else the one all covering pypinyin phrases that cut no
    dictionary word agree on."""
    if len(word) > 1:
        for lookup in (_phrase_reading, _cedict_reading):
            r = lookup(word)
            if r is not None and r[off] is not None:
                return r[off]
    found = set()
    for w, o in _covering(text, i, _phrases(), _MAX_PHRASE):
        if _cuts_word(span, i - o, i - o + len(w)):
            continue
        r = _phrase_reading(w)
        if r is not None and r[o] is not None:
            found.add(r[o])
    return found.pop() if len(found) == 1 else None


@lru_cache(maxsize=4096)
def erhua_positions(word: str) -> tuple[int, ...]:
    """Offsets of the 儿 in ``word`` that are the rhotic suffix (儿化: 哪儿 nǎr, 一点儿, 玩儿,
    今儿个), not a syllable of their own (女儿 nǚ'ér, 婴儿, 儿子).

    CC-CEDICT writes the suffix ``r5`` (哪儿 na3 r5, 女儿 nu:3 er2). Its reading of ``word``
    decides; for a word it lacks, its reading of the longest listed suffix ending in 儿 (差一点儿
    through 一点儿), then pypinyin's phrases (asked second: they write most suffixes er2).

    >>> [erhua_positions(w) for w in ("哪儿", "差一点儿", "今儿个", "女儿", "婴儿", "儿")]
    [(1,), (3,), (1,), (), (), ()]
    """
    if len(word) < 2 or "儿" not in word[1:]:
        return ()
    r = _cedict_reading(word)
    if r is not None:
        return tuple(j for j in range(1, len(word)) if word[j] == "儿" and r[j] == "er5")
    if word[-1] != "儿":
        return ()
    for start in range(1, len(word) - 1):
        for lookup in (_cedict_reading, _phrase_reading):
            r = lookup(word[start:])
            if r is not None:
                return (len(word) - 1,) if r[-1] == "er5" else ()
    r = _phrase_reading(word)
    return (len(word) - 1,) if r is not None and r[-1] == "er5" else ()


def _window(k: int, n: int) -> tuple[int, int]:
    """Span ``(start, end)`` of model window ``k`` over ``n`` characters, with its context."""
    return max(0, k * _WINDOW - _CONTEXT), min(n, (k + 1) * _WINDOW + _CONTEXT)


def sentences_pinyin(sentences: Sequence[str]) -> list[list[str | None]]:
    """Per-character readings of each sentence (see :func:`sentences_pinyin_words`).

    Examples
    --------
    >>> sentences_pinyin(["银行行长", "他走了。"])
    [['yin2', 'hang2', 'hang2', 'zhang3'], ['ta1', 'zou3', 'le5', None]]
    """
    return [r for r, _ in sentences_pinyin_words(sentences)]


def sentences_pinyin_words(
    sentences: Sequence[str],
) -> list[tuple[list[str | None], list[bool]]]:
    """Per-character readings and jieba word ends of each sentence.

    Parameters
    ----------
    sentences : sequence of str
        Pieces of text, ideally one sentence each (the context of the polyphone model and of
        the segmenter); they may contain non-hanzi characters.

    Returns
    -------
    list of (readings, word_ends)
        For each sentence, ``readings`` has one entry per character: ``"xing2"`` style pinyin
        (``ü`` as ``v``, tone 1-5) for a hanzi with a known reading, None for everything else;
        ``word_ends[i]`` is True when a jieba word ends at character ``i``.

    Examples
    --------
    >>> sentences_pinyin_words(["我们是学生"])
    [(['wo3', 'men5', 'shi4', 'xue2', 'sheng1'], [False, True, True, False, True])]
    """
    # traditional characters are read through their simplified forms (the dictionaries, rules
    # and the model are simplified); readings stay aligned with the original characters
    sentences = [to_simplified(s) for s in sentences]
    m = bilstm.model()
    jb = _jieba()
    defaults = polyphone_rules()[1]
    results: list[list[str | None]] = []
    ends: list[list[bool]] = []
    # (sentence, position, hint, firm readings, dictionaries agree): see choose()
    pending: list[tuple[int, int, str | None, tuple[str, ...], bool]] = []
    jobs: list[tuple[str, list[int], int, int]] = []  # (window text, targets, sentence, offset)
    erhua: list[tuple[int, int]] = []  # (sentence, position) of a rhotic-suffix 儿
    for si, text in enumerate(sentences):
        out: list[str | None] = [None] * len(text)
        results.append(out)
        word_end = [False] * len(text)
        ends.append(word_end)
        if not HANZI_RE.search(text):
            continue
        pos = 0
        poly: list[int] = []
        words = list(jb.cut(text))
        span: list[tuple[int, int, bool]] = []  # per character: its word's start, end, strength
        for word in words:
            start = len(span)
            item = (start, start + len(word), len(word) > 1 and bool(jb.dt.FREQ.get(word)))
            span += [item] * len(word)
        ruled = _rule_readings(text, span)
        for word in words:
            for off, ch in enumerate(word):
                i = pos + off
                if not HANZI_RE.fullmatch(ch):
                    continue
                own = _own_reading(text, i, span) or ruled.get(i)
                if own is not None:
                    out[i] = own
                elif ch in m.candidates and ch not in _CITATION:
                    hint = _phrase_hint(text, i, word, off, span)
                    if hint is None and ch in defaults:
                        out[i] = defaults[ch]
                        continue
                    firm = firm_readings(word, off) if hint is not None else ()
                    pending.append(
                        (si, i, hint, firm, hint is not None and dictionaries_agree(word))
                    )
                    poly.append(i)
                else:
                    r = (
                        _phrase_reading(word)[off]
                        if len(word) > 1 and _phrase_reading(word)
                        else None
                    )
                    out[i] = r if r is not None and ch not in _CITATION else char_reading(ch)
            pos += len(word)
            word_end[pos - 1] = True
            erhua += [(si, pos - len(word) + j) for j in erhua_positions(word)]
        by_window: dict[int, list[int]] = {}
        for i in poly:
            by_window.setdefault(i // _WINDOW, []).append(i)
        for w, targets in by_window.items():  # linear in the sentence length
            c0, c1 = _window(w, len(text))
            jobs.append((text[c0:c1], [i - c0 for i in targets], si, c0))
    probs: dict[tuple[int, int], dict[str, float]] = {}
    jobs.sort(key=lambda j: len(j[0]))  # similar lengths share a batch: less padding
    for b in range(0, len(jobs), 64):
        batch = jobs[b : b + 64]
        pred = m.predict([j[0] for j in batch], [j[1] for j in batch])
        for (_, tg, si, c0), ps in zip(batch, pred, strict=False):
            for t, p in zip(tg, ps, strict=False):
                probs[(si, t + c0)] = p
    for si, i, hint, firm, agreed in pending:
        best = choose(probs[(si, i)], hint, firm, agreed)
        results[si][i] = _digit_reading(best) or char_reading(sentences[si][i])
    for si, i in erhua:  # the suffix is toneless (er5); the voice joins it to its syllable
        results[si][i] = "er5"
    return list(zip(results, ends, strict=False))
