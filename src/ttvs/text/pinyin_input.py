"""Pinyin input mode: ``ni3 hao3, shi4 jie4.`` -> syllables.

Accepted, case-insensitively: a syllable of :data:`~ttvs.text.syllable.SYLLABLES` (or an alias
such as ``lue``) followed by an optional tone digit 1-5 (none or 5 = neutral); ``ü`` may be typed
``ü``, ``v`` or ``u:``; tone marks (``nǐ hǎo``) are accepted too, one syllable per token.
Syllables with tone digits may run together (``ni3hao3``). Punctuation between syllables is a
pause of the strength it has in text mode; whitespace is a word boundary.
"""

from __future__ import annotations

import re
import unicodedata

from ttvs.errors import InputError
from ttvs.text.chars import check_unicode, strip_invisible
from ttvs.text.frontend import MAX_TEXT_CHARS, _mark_strength
from ttvs.text.g2p import tone3, valid
from ttvs.text.syllable import split_pinyin
from ttvs.types import Break, Syllable

# letters (with tone marks / ü / ê, as composed or combining forms), u: and a digit run
_TOKEN_RE = re.compile(r"(?:[a-zA-Z\u00c0-\u024f\u1e00-\u1eff\u0300-\u036f]|:)+\d*")


def _reading(token: str) -> str:
    """One typed token -> ``"lv4"`` style pinyin, or InputError naming it."""
    m = re.fullmatch(r"(.*?)(\d*)", token)
    assert m is not None
    letters, tone_s = m.group(1), m.group(2)
    if len(tone_s) > 1 or (tone_s and tone_s not in "12345"):
        raise InputError(f"bad tone in pinyin {token!r}: use a digit 1-5 (5 or none = neutral)")
    body = unicodedata.normalize("NFC", letters.lower()).replace("u:", "v").replace("ü", "v")
    if re.fullmatch(r"[a-z]+", body):
        # jv qv xv yv are accepted spellings of ju qu xu yu
        if body[:1] in "jqxy" and body[1:2] == "v":
            body = body[0] + "u" + body[2:]
        r = valid(body, int(tone_s) if tone_s else 5)
    elif not tone_s:
        r = tone3(body)  # tone marks: nǐ, lǜ
    else:
        r = None
    if r is None:
        split = _split_run(letters.lower())
        if split:  # several syllables typed together: say how to write them
            hint = " ".join([p + "?" for p in split[:-1]] + [split[-1] + (tone_s or "?")])
            raise InputError(
                f"unknown pinyin syllable {token!r}: separate syllables and give each its tone, "
                f"e.g. {hint} (? = tone 1-5)"
            )
        raise InputError(f"unknown pinyin syllable {token!r}: write e.g. ni3 hao3, lv4 or lu:4")
    return r


def _split_run(letters: str) -> list[str] | None:
    """``"nihao"`` -> ``["ni", "hao"]``: the fewest valid syllables spelling it, or None."""
    n = len(letters)
    best: list[list[str] | None] = [None] * (n + 1)
    best[0] = []
    for i in range(n):
        if best[i] is None:
            continue
        for j in range(i + 1, min(n, i + 6) + 1):
            piece = letters[i:j]
            if valid(piece, 5) and (best[j] is None or len(best[j]) > len(best[i]) + 1):
                best[j] = best[i] + [piece]
    return best[n]


def parse_pinyin(text: str) -> tuple[Syllable, ...]:
    """Pinyin with tone digits -> syllables (``text`` of each is the token as typed).

    Parameters
    ----------
    text : str
        For example ``"ni3 hao3, shi4jie4."``; at most :data:`MAX_TEXT_CHARS` characters.

    Returns
    -------
    tuple of Syllable

    Raises
    ------
    InputError
        Empty input, an unknown syllable (``xa3``), a bad tone (``ma7``) or any other character
        that is neither pinyin, punctuation nor space (invisible format characters are
        ignored); the message names the token. A lone surrogate.

    Examples
    --------
    >>> [(s.pinyin, s.final, s.tone, int(s.break_after)) for s in parse_pinyin("Lü4 de, ma5.")]
    [('lv4', 'v', 4, 1), ('de5', 'e', 5, 2), ('ma5', 'a', 5, 3)]
    """
    if not text or text.isspace():
        raise InputError("the pinyin is empty: write e.g. ni3 hao3")
    if len(text) > MAX_TEXT_CHARS:
        raise InputError(f"pinyin has {len(text)} characters, over the limit of {MAX_TEXT_CHARS}")
    check_unicode(text)
    text = unicodedata.normalize("NFC", strip_invisible(text))  # ZWSP, BOM ... are not pinyin
    out: list[list] = []  # [token, reading, break]
    pos = 0
    for m in _TOKEN_RE.finditer(text):
        _between(text[pos : m.start()], out)
        out.append([m.group(0), _reading(m.group(0)), Break.NONE])
        pos = m.end()
    _between(text[pos:], out)
    if not out:
        raise InputError(f"no pinyin syllable in {text.strip()[:40]!r}: write e.g. ni3 hao3")
    if out[-1][2] < Break.WORD:
        out[-1][2] = Break.WORD
    return tuple(Syllable(tok, r, *split_pinyin(r[:-1]), int(r[-1]), brk) for tok, r, brk in out)


def _between(gap: str, out: list[list]) -> None:
    """Apply the marks between two tokens to the previous one; reject anything else."""
    for ch in gap:
        brk = _mark_strength(ch)
        if brk is None:
            raise InputError(f"unexpected {ch!r} in pinyin input: write syllables like ni3 hao3")
        if out:
            out[-1][2] = max(out[-1][2], brk)
    if "\n" in gap and re.search(r"\n[^\S\n]*\n", gap) and out:
        out[-1][2] = Break.PARAGRAPH
