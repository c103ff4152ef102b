"""The official pinyin scheme (Scheme for the Chinese Phonetic Alphabet, 1958), once.

The text stage (reading), the speech stage (pinyin written in alignment files) and the viseme
stage (finals as written) all need the same tables and the same initial/final split; stages do
not import each other, so the scheme lives here.

The split: ``y`` and ``w`` are spellings of the zero initial (``yi`` -> ``i``, ``wu`` -> ``u``,
``ya`` -> ``ia``, ``wei`` -> ``uei``, ``yu`` -> ``v``, ``yong`` -> ``iong``, ``weng`` ->
``ueng``); the abbreviations ``iu``, ``ui``, ``un`` stand for ``iou``, ``uei``, ``uen``; ``u``
after ``j q x`` (and ``y``) is ``ü``; the apical vowel of ``zhi chi shi ri zi ci si`` is the
final ``"-i"``; ``er`` has the zero initial. ``ü`` is written ``v``.

>>> split("liu"), split("yuan"), split("shi"), split("wei"), split("jun"), split("er")
(('l', 'iou'), ('', 'van'), ('sh', '-i'), ('', 'uei'), ('j', 'vn'), ('', 'er'))
>>> full_final("j", "un"), full_final("", "üe"), full_final("d", "iu")
('vn', 've', 'iou')
"""

from __future__ import annotations

#: The 21 initials, two-letter ones first so that prefix matching is greedy.
INITIALS: tuple[str, ...] = (
    "zh", "ch", "sh",
    "b", "p", "m", "f", "d", "t", "n", "l", "g", "k", "h", "j", "q", "x", "r", "z", "c", "s",
)  # fmt: skip

#: The scheme's finals in full form (``ü`` as ``v``), minus ``ê``, plus ``io`` (哟 yo).
FINALS: frozenset[str] = frozenset(
    "a o e ai ei ao ou an en ang eng ong er -i i ia io ie iao iou ian in iang ing iong "
    "u ua uo uai uei uan uen uang ueng v ve van vn".split()
)

#: The apical vowel of zhi chi shi ri zi ci si.
APICAL = "-i"
#: Initials after which a written ``i`` is the apical vowel.
APICAL_INITIALS = frozenset({"zh", "ch", "sh", "r", "z", "c", "s"})
#: Initials after which a written ``u`` is ``ü``.
JQX = frozenset({"j", "q", "x"})

#: Written abbreviations of full finals.
ABBREVIATIONS: dict[str, str] = {"iu": "iou", "ui": "uei", "un": "uen"}

#: ``y`` + written rest -> final, where it is not simply ``i`` + rest.
_Y_FINALS = {
    "i": "i", "in": "in", "ing": "ing", "ou": "iou",
    "u": "v", "ue": "ve", "uan": "van", "un": "vn",
}  # fmt: skip
#: ``w`` + written rest -> final, where it is not simply ``u`` + rest.
_W_FINALS = {"u": "u", "ei": "uei", "en": "uen", "eng": "ueng"}


def normalize(pinyin: str) -> str:
    """Lower case, ``ü``/``u:`` -> ``v``, and ``nue``/``lue`` -> ``nve``/``lve``.

    >>> normalize(" Lü4"), normalize("nue"), normalize("hao")
    ('lv4', 'nve', 'hao')
    """
    p = pinyin.strip().lower().replace("ü", "v").replace("u:", "v")
    if p[:3] in ("nue", "lue"):
        p = p[0] + "v" + p[2:]
    return p


def split(toneless: str) -> tuple[str, str]:
    """Split a toneless, normalized syllable into ``(initial, final)`` by the scheme.

    No validation: callers check the result against their inventory (the text stage against
    every Mandarin syllable, the speech stage against :data:`FINALS`).

    Parameters
    ----------
    toneless : str
        Lower case, ``ü`` as ``v``, non-empty.

    Returns
    -------
    tuple of str
        ``(initial, final)``; initial ``""`` for the zero initial, final in its full form.
    """
    s = toneless
    if s == "er":
        return "", "er"
    if s[:1] == "y":
        rest = s[1:]
        if rest in _Y_FINALS:
            return "", _Y_FINALS[rest]
        if rest.startswith("u"):  # yu + anything else: ü
            return "", "v" + rest[1:]
        if rest.startswith("i"):  # yi + anything else
            return "", rest
        return "", "i" + rest  # ya yo ye yao yan yang yong
    if s[:1] == "w":
        rest = s[1:]
        if rest in _W_FINALS:
            return "", _W_FINALS[rest]
        return "", rest if rest.startswith("u") else "u" + rest  # wa wo wai wan wang
    initial = next((i for i in INITIALS if s.startswith(i)), "")
    final = s[len(initial) :]
    if not initial:
        return "", final  # a o e ai ei ao ou an en ang eng
    if initial in APICAL_INITIALS and final == "i":
        return initial, APICAL
    if initial in JQX and final.startswith("u"):
        final = "v" + final[1:]  # ju -> v, jue -> ve, juan -> van, jun -> vn
    return initial, ABBREVIATIONS.get(final, final)


def full_final(initial: str, final: str) -> str:
    """A final as written (``iu``, ``ü``, ``üe``, ``un`` after j q x...) in its full form.

    Parameters
    ----------
    initial : str
        The syllable's initial (``""`` for none); it decides whether ``u`` is ``ü``.
    final : str
        The final, full or abbreviated.
    """
    f = final.strip().lower().replace("ü", "v")
    f = ABBREVIATIONS.get(f, f)
    if f == "ue":
        f = "ve"
    if initial in JQX and f.startswith("u"):
        # after j q x the written u is always ü (ju = jü); un was expanded to uen above
        f = "v" + f[1:]
        if f == "ven":
            f = "vn"
    return f
