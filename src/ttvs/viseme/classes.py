"""Pinyin -> viseme ids: initial classes by roundedness, finals as shape sequences, hidden finals.

The rules are data (``ttvs/data/viseme_rules.toml``); this module only applies them.

>>> viseme_sequence("d", "u")
[('I_dtn_u', 'initial'), ('F_u', 'final')]
>>> viseme_sequence("", "ian")
[('F_i', 'final'), ('F_ai', 'final')]
>>> viseme_sequence("zh", "-i")
[('I_zhchshr', 'initial'), ('I_zhchshr', 'final')]
>>> viseme_sequence("d", "e", 5)
[('I_dtn', 'initial')]
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache, lru_cache

from ttvs.errors import DataFileError, InputError
from ttvs.kernel import pinyin as scheme
from ttvs.resources import load_toml
from ttvs.viseme.table import VISEME_IDS

_DATA = "viseme_rules.toml"
_FILE = f"ttvs/data/{_DATA}"
APICAL = scheme.APICAL  #: the apical vowel of zhi chi shi ri zi ci si


@dataclass(frozen=True)
class Placement:
    """Keyframe placement fractions (``[placement]`` of viseme_rules.toml); see keyframes.py."""

    initial: float
    final: float
    glide: float
    first_at: float
    second_at: float
    rest_ramp_s: float
    missing_initial: float


@dataclass(frozen=True)
class Rules:
    """The parsed, validated viseme rules."""

    initials: dict[str, tuple[str, str]]  #: initial -> (unrounded id, rounded id)
    rounded: frozenset[str]
    finals: dict[str, tuple[str, ...]]
    aliases: dict[str, str]
    hidden: dict[tuple[str, str], frozenset[int]]  #: empty set = every tone
    placement: Placement
    glide_share: dict[str, float]

    def first_share(self, final: str) -> float:
        """Share of a two-shape final's span taken by its first shape."""
        return self.glide_share.get(final, self.placement.glide)


def _check_id(vid: object, where: str) -> str:
    if vid not in VISEME_IDS:
        raise DataFileError(_FILE, f"unknown viseme id {vid!r}", where)
    return str(vid)


@cache
def rules() -> Rules:
    """The viseme rules from package data (cached, validated)."""
    d = load_toml(_DATA)
    try:
        initials = {
            k: (_check_id(v[0], f"initials.{k}"), _check_id(v[1], f"initials.{k}"))
            for k, v in d["initials"].items()
        }
        finals = {k: tuple(_check_id(x, f"finals.{k}") for x in v) for k, v in d["finals"].items()}
        for k, seq in finals.items():
            if len(seq) > 2 or (not seq and k != APICAL):
                raise DataFileError(_FILE, "a final has one or two shapes", f"finals.{k}")
        rounded = frozenset(d["rounded"]["finals"])
        if not rounded <= set(finals):
            raise DataFileError(_FILE, f"unknown rounded finals {sorted(rounded - set(finals))}")
        aliases = dict(d.get("aliases", {}))
        hidden = {}
        for i, h in enumerate(d.get("hidden", [])):
            key = (h["initial"], h["final"])
            if key[0] not in initials or key[1] not in finals:
                raise DataFileError(_FILE, f"hidden pair {key} is not a syllable", f"hidden[{i}]")
            hidden[key] = frozenset(int(t) for t in h.get("tones", []))
        p = d["placement"]
        placement = Placement(**{k: float(p[k]) for k in Placement.__dataclass_fields__})
        glide_share = {k: float(v) for k, v in d.get("glide_share", {}).items()}
    except (KeyError, TypeError, IndexError, ValueError) as exc:
        raise DataFileError(_FILE, f"malformed viseme rules: {exc!r}") from None
    for name in ("initial", "final", "glide", "first_at", "second_at", "missing_initial"):
        if not 0.0 < getattr(placement, name) < 1.0:
            raise DataFileError(_FILE, "placement fractions must be inside (0, 1)", name)
    return Rules(initials, rounded, finals, aliases, hidden, placement, glide_share)


def normalize_final(initial: str, final: str) -> str:
    """The full-form final (``iu`` -> ``iou``, ``ü`` -> ``v``, ``u`` after j q x -> ``v``)."""
    f = scheme.full_final(initial, final)
    return rules().aliases.get(f, f)


@lru_cache(maxsize=4096)
def _sequence(initial: str, final: str, tone: int) -> tuple[tuple[str, str], ...]:
    r = rules()
    f = normalize_final(initial, final)
    if f not in r.finals:
        raise InputError(
            f"no viseme rule for the final {final!r} (initial {initial!r}); "
            "expected a full-form pinyin final such as 'ian', 'uei', 'v' or '-i'"
        )
    if initial and initial not in r.initials:
        raise InputError(f"no viseme rule for the initial {initial!r} (final {final!r})")
    out: list[tuple[str, str]] = []
    if f == APICAL:
        if not initial:
            raise InputError("the apical final '-i' needs an initial (zh ch sh r z c s)")
        shape = r.initials[initial][0]
        return ((shape, "initial"), (shape, "final"))
    if initial:
        out.append((r.initials[initial][1 if f in r.rounded else 0], "initial"))
    tones = r.hidden.get((initial, f))
    if tones is not None and (not tones or tone in tones):
        return tuple(out)
    out.extend((shape, "final") for shape in r.finals[f])
    return tuple(out)


def viseme_sequence(initial: str, final: str, tone: int = 1) -> list[tuple[str, str]]:
    """The ``(viseme_id, part)`` pairs of one syllable, in time order.

    Parameters
    ----------
    initial : str
        One of the 21 initials, or ``""`` for the zero initial (no initial entry then).
    final : str
        Full-form final, ``ü`` as ``v``, ``"-i"`` for the apical vowel (abbreviations such as
        ``iu``/``ui``/``un`` are accepted).
    tone : int
        1-5 (5 = neutral); it matters only for the hidden-final table.

    Returns
    -------
    list of (str, str)
        ``part`` is ``"initial"`` or ``"final"``. A hidden final has no final entry; a ``-i``
        syllable repeats its initial's unrounded shape as the final.

    Raises
    ------
    InputError
        An initial or final with no rule.
    """
    return list(_sequence(initial, final, int(tone)))
