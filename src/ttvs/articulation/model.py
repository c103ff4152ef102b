"""Keyframes -> articulator targets -> an :class:`~ttvs.types.ArticulatorTrack`.

>>> float(shape("d")[ARTICULATOR_COLUMNS.index("tongue_tip_gap_mm")])
0.0
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache

import numpy as np

from ttvs.errors import DataFileError
from ttvs.resources import load_toml
from ttvs.types import ARTICULATOR_COLUMNS, ArticulatorTrack, Keyframe, Timeline

_DATA = "articulation.toml"
_FILE = f"ttvs/data/{_DATA}"
_K = len(ARTICULATOR_COLUMNS)
#: Columns driven by the FAP keyframes alone (jaw and lips: the front view's).
LIP_COLUMNS = slice(0, 4)
#: Columns that also get the offglide / coda keyframes (tongue and velum).
LINGUAL_COLUMNS = slice(4, _K)
_VELUM = ARTICULATOR_COLUMNS.index("velum_open")
_DENTAL = frozenset({"z", "c", "s"})


@dataclass(frozen=True)
class _Rules:
    shapes: dict[str, np.ndarray]
    initials: dict[str, str]
    finals: dict[str, tuple[str, ...]]
    aliases: dict[str, str]
    coda_at: float
    nasal_vowel_velum: float
    #: per column, the factor of alpha formula 5 pulls it by (the tongue tip's is smaller)
    alpha_scale: np.ndarray
    #: shape name -> bool mask of the columns formula 5 leaves at the shape's own target
    keep: dict[str, np.ndarray]


@cache
def _rules() -> _Rules:
    d = load_toml(_DATA)
    try:
        shapes = {}
        for k, v in d["shapes"].items():
            a = np.asarray(v, dtype=np.float64)
            if a.shape != (_K,):
                raise DataFileError(_FILE, f"a shape has {_K} values", f"shapes.{k}")
            a.flags.writeable = False
            shapes[k] = a
        finals = {k: tuple(v) for k, v in d["finals"].items()}
        for k, seq in [
            *finals.items(),
            *(("initials." + k, (v,)) for k, v in d["initials"].items()),
        ]:
            for name in seq:
                if name.lstrip("+") not in shapes:
                    raise DataFileError(_FILE, f"unknown shape {name!r}", f"finals.{k}")
        co = d["coarticulation"]
        scale = np.ones(_K)
        scale[[ARTICULATOR_COLUMNS.index(c) for c in co["tip_columns"]]] = float(
            co["tip_alpha_scale"]
        )
        keep = {}
        for k, cols in d["keep"].items():
            if k not in shapes:
                raise DataFileError(_FILE, f"unknown shape {k!r}", f"keep.{k}")
            mask = np.zeros(_K, dtype=bool)
            mask[[ARTICULATOR_COLUMNS.index(c) for c in cols]] = True
            keep[k] = mask
        return _Rules(
            shapes,
            dict(d["initials"]),
            finals,
            dict(d["aliases"]),
            float(d["timing"]["coda_at"]),
            float(d["timing"]["nasal_vowel_velum"]),
            scale,
            keep,
        )
    except (KeyError, TypeError, ValueError) as exc:
        raise DataFileError(_FILE, f"malformed: {exc}") from None


def shape_names() -> tuple[str, ...]:
    """Names of the target shapes in ``articulation.toml``."""
    return tuple(_rules().shapes)


def shape(name: str) -> np.ndarray:
    """The target vector of shape ``name``: float64, shape ``(len(ARTICULATOR_COLUMNS),)``."""
    return _rules().shapes[name]


def _final_shapes(initial: str, final: str) -> tuple[tuple[str, ...], str | None]:
    """(shape per FAP keyframe, coda shape or None) of a syllable's final."""
    r = _rules()
    if final == "-i":
        return (("apical_dental" if initial in _DENTAL else "apical_retro"),), None
    f = r.aliases.get(final, final)
    if initial in ("j", "q", "x", "y") and f.startswith("u"):  # ju = jü
        f = "v" + f[1:]
    seq = r.finals.get(f) or r.finals.get(f.rstrip("r")) or ("e",)  # erhua: the base final
    body = tuple(s for s in seq if not s.startswith("+"))
    coda = next((s[1:] for s in seq if s.startswith("+")), None)
    return body, coda


@dataclass(frozen=True, eq=False)
class ArticulatorPlan:
    """Articulator keyframes: the FAP keyframes' times with targets, plus the coda keyframes.

    ``lip_*`` are exactly the FAP track's keyframes (times and parts); ``lingual_*`` add one
    keyframe per offglide / nasal coda. Values: float64 ``(K, len(ARTICULATOR_COLUMNS))``.
    """

    lip_times_s: np.ndarray
    lip_parts: tuple[str, ...]
    lip_values: np.ndarray
    lingual_times_s: np.ndarray
    lingual_parts: tuple[str, ...]
    lingual_values: np.ndarray
    #: for each lingual keyframe, the index of the keyframe it comes from (a coda: its final's)
    lingual_source: tuple[int, ...] = ()
    #: for each lingual keyframe, its coda shape name (``coda_n``, ``coda_ng``, ...) or ""
    lingual_coda: tuple[str, ...] = ()


def plan(keyframes: Sequence[Keyframe], timeline: Timeline, alpha: float = 0.0) -> ArticulatorPlan:
    """Articulator targets at the FAP track's keyframes (:func:`ttvs.pipeline.track_keyframes`).

    Parameters
    ----------
    keyframes : sequence of Keyframe
        Strictly increasing times; ``part`` and ``syllable`` name what each one realizes (holds are
        two keyframes of the same target).
    timeline : Timeline
        The syllables the keyframes index.
    alpha : float
        Formula 5's pull (the FAP track's ``AnimationParams.alpha``), applied as to the FAPs
        (:func:`coarticulate`); 0 gives the shapes' own targets.

    Returns
    -------
    ArticulatorPlan
    """
    r = _rules()
    vals: list[np.ndarray] = []
    names: list[str] = []
    codas: list[tuple[int, str]] = []  # (index of the final's last keyframe, coda target)
    kfs = list(keyframes)
    # which shape of its final each final keyframe is: a new viseme id starts the next shape
    shape_no: dict[int, int] = {}
    for n, k in enumerate(kfs):
        if k.part == "rest" or k.syllable is None:
            names.append("rest")
            vals.append(r.shapes["rest"])
            continue
        syl = timeline.syllables[k.syllable]
        if k.part == "initial":
            names.append(r.initials.get(syl.initial, "rest"))
            vals.append(r.shapes[names[-1]])
            continue
        body, coda = _final_shapes(syl.initial, syl.final)
        prev = kfs[n - 1] if n else None
        same = prev is not None and prev.syllable == k.syllable and prev.part == "final"
        j = shape_no.get(k.syllable, -1) + (0 if same and prev.viseme == k.viseme else 1)
        shape_no[k.syllable] = j
        names.append(body[min(j, len(body) - 1)])
        target = r.shapes[names[-1]].copy()
        if coda is not None and r.shapes[coda][_VELUM] > 0.5:  # nasalized vowel before -n / -ng
            target[_VELUM] = max(target[_VELUM], r.nasal_vowel_velum)
        vals.append(target)
        nxt = kfs[n + 1] if n + 1 < len(kfs) else None
        last_of_final = nxt is None or nxt.syllable != k.syllable or nxt.part != "final"
        if coda is not None and last_of_final:
            codas.append((n, coda))
    times = np.array([k.t_s for k in kfs], dtype=np.float64)
    parts = tuple(k.part for k in kfs)
    lip_values = np.array(vals, dtype=np.float64).reshape(len(kfs), _K)
    # a hold (fap.visual_timing): an initial's keyframe repeated, the same (coarticulated) target
    hold = [n > 0 and k.part == "initial" and kfs[n - 1].part == "initial"
            and kfs[n - 1].syllable == k.syllable and kfs[n - 1].viseme == k.viseme
            for n, k in enumerate(kfs)]  # fmt: skip
    # the lingual keyframes: the same, with each coda inserted after its final's last keyframe
    lt, lp, lv = list(times), list(parts), list(lip_values)
    src, coda_names, ln, lh = list(range(len(kfs))), [""] * len(kfs), list(names), list(hold)
    for n, coda in reversed(codas):
        if n + 1 >= len(kfs):
            continue  # nothing after the final: no room for a coda movement
        t = times[n] + r.coda_at * (times[n + 1] - times[n])
        v = lip_values[n].copy()
        v[LINGUAL_COLUMNS] = r.shapes[coda][LINGUAL_COLUMNS]
        for seq, item in ((lt, t), (lp, "final"), (lv, v), (src, n), (coda_names, coda),
                          (ln, coda), (lh, False)):  # fmt: skip
            seq.insert(n + 1, item)
    lingual_values = np.array(lv, dtype=np.float64).reshape(len(lt), _K)
    return ArticulatorPlan(
        times, parts, coarticulate(lip_values, names, parts, hold, alpha), np.array(lt),
        tuple(lp), coarticulate(lingual_values, ln, tuple(lp), lh, alpha), tuple(src),
        tuple(coda_names),
    )  # fmt: skip


def coarticulate(
    values: np.ndarray,
    names: Sequence[str],
    parts: Sequence[str],
    hold: Sequence[bool],
    alpha: float,
) -> np.ndarray:
    """Formula 5 on articulator keyframes, with the FAP track's decisions (spec section 6).

    ``F'(n) = F(n) + a * (F(n-1) - F(n))`` on the ORIGINAL previous values, ``a`` = alpha (the
    tongue tip's columns: alpha times ``tip_alpha_scale``); not pulled: the first keyframe, rests,
    the keyframe after a rest, each shape's ``[keep]`` columns (its contact, channel, curl,
    velum), and a hold's second keyframe, which repeats the first's pulled target (as
    :func:`ttvs.fap.visual_timing` repeats the coarticulated FAPs).

    Parameters
    ----------
    values : ndarray, shape (K, len(ARTICULATOR_COLUMNS))
    names : sequence of str, length K
        The shape of each row (``articulation.toml`` ``[shapes]``).
    parts : sequence of str, length K
        ``initial``, ``final`` or ``rest``.
    hold : sequence of bool, length K
        The row repeats the previous row's target (a hold's end).
    alpha : float

    Returns
    -------
    ndarray, shape (K, len(ARTICULATOR_COLUMNS))
        A new array (``values`` is not changed).

    >>> v = np.array([shape("a"), shape("i")])
    >>> jaw = coarticulate(v, ["a", "i"], ["final", "final"], [False, False], 0.3)[1, 0]
    >>> round(float(jaw), 2)  # i's jaw pulled 30 % of the way toward a's
    7.0
    """
    orig = np.asarray(values, dtype=np.float64)
    if alpha == 0.0 or len(orig) < 2:
        return orig.copy()
    r = _rules()
    rest = np.array([p == "rest" for p in parts], dtype=bool)
    pulled = np.ones(len(orig), dtype=bool)
    pulled[0] = False
    pulled &= ~rest
    pulled[1:] &= ~rest[:-1]
    new = orig.copy()
    new[1:] += (alpha * r.alpha_scale) * (orig[:-1] - orig[1:])
    new[~pulled] = orig[~pulled]
    for n, name in enumerate(names):
        mask = r.keep.get(name)
        if mask is not None:
            new[n, mask] = orig[n, mask]
    for n in np.flatnonzero(np.asarray(hold, dtype=bool)):
        new[n] = new[n - 1]
    return new


def _apply(values: np.ndarray, index: np.ndarray, weight: np.ndarray) -> np.ndarray:
    if len(values) == 0:
        return np.zeros((len(index), _K))
    nxt = np.minimum(index + 1, len(values) - 1)
    return values[index] + weight[:, None] * (values[nxt] - values[index])


def track(
    p: ArticulatorPlan,
    lip_weights: tuple[np.ndarray, np.ndarray],
    lingual_weights: tuple[np.ndarray, np.ndarray],
    fps: float,
) -> ArticulatorTrack:
    """Sample the plan with the FAP interpolator's per-frame ``(index, weight)`` pairs.

    Parameters
    ----------
    p : ArticulatorPlan
    lip_weights, lingual_weights : (ndarray int (n,), ndarray float (n,))
        :func:`ttvs.fap.frame_weights` of ``p.lip_*`` and of ``p.lingual_*``.
    fps : float

    Returns
    -------
    ArticulatorTrack
        ``values`` float32 ``(n, len(ARTICULATOR_COLUMNS))``, gaps clipped at 0 (contact).
    """
    n = len(lip_weights[0])
    if len(p.lip_values) == 0:
        return ArticulatorTrack(float(fps), np.tile(_rules().shapes["rest"], (n, 1)))
    out = _apply(p.lip_values, *lip_weights)
    out[:, LINGUAL_COLUMNS] = _apply(p.lingual_values, *lingual_weights)[:, LINGUAL_COLUMNS]
    np.maximum(out[:, :7], 0.0, out=out[:, :7])
    out = out.astype(np.float32)  # 0.01 mm is plenty; halves what a web result keeps
    out.flags.writeable = False
    return ArticulatorTrack(float(fps), out)
