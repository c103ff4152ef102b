"""The viseme timeline as JSON: syllables, timed phones and the (coarticulated) keyframes.

The layout is fixed (other tools read it)::

    {"fps": 25, "duration_s": 1.2, "engine": "silent", "params": {...},
     "syllables": [{"text", "pinyin", "initial", "final", "tone", "start_s", "end_s"}, ...],
     "phones": [{"kind": "initial"|"final"|"pause", "label", "start_s", "end_s"}, ...],
     "keyframes": [{"t_s", "viseme", "part": "initial"|"final"|"rest",
                    "syllable": index or null, "faps": {"3": value, ... all 28}}, ...],
     "gestures": [{"kind", "start_s", "end_s", "amount", "label", "syllable"}, ...]}

``gestures`` (the motion stage's nods, brow raises, head tilts, gaze shifts, blinks and expression
spans; see ``ttvs.types.Gesture``) is present only when the animation has motion; readers ignore it
(a timeline JSON is re-animated from its syllables).

Times are rounded to 1e-6 s, FAP values to 0.01 FAP units; keyframes are in time order; text is
written as UTF-8 (``ensure_ascii=False``).

>>> import numpy as np
>>> from ttvs.types import Keyframe, Phone, Syllable, Timeline
>>> syl, ph = Syllable("啊", "a1", "", "a", 1), Phone("final", "a", 0.0, 0.3, 0)
>>> tl = Timeline((syl,), (ph,), 0.3, "x")
>>> d = timeline_to_dict(tl, [Keyframe(0.15, "F_a", "final", 0, np.full(28, 1.0 / 3))],
...                      fps=25.0, params={"alpha": 0.3})
>>> d["syllables"][0]["end_s"], d["keyframes"][0]["faps"]["3"], len(d["keyframes"][0]["faps"])
(0.3, 0.33, 28)
>>> len(keyframes_from_dict(d)[0].faps)
28
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Iterable, Iterator, Mapping, Sequence
from enum import Enum
from pathlib import Path
from typing import Any

import numpy as np

from ttvs.errors import DataFileError
from ttvs.kernel import jsonio
from ttvs.types import VISEME_FAPS, Gesture, Keyframe, Phone, Syllable, Timeline

from .atomic import atomic_output

#: Decimal places kept: times (s) and FAP values (FAP units).
TIME_DECIMALS, FAP_DECIMALS = 6, 2

#: The keys of each object, in the order they are written.
TOP_KEYS = ("fps", "duration_s", "engine", "params", "syllables", "phones", "keyframes")
SYLLABLE_KEYS = ("text", "pinyin", "initial", "final", "tone", "start_s", "end_s")
PHONE_KEYS = ("kind", "label", "start_s", "end_s")
KEYFRAME_KEYS = ("t_s", "viseme", "part", "syllable", "faps")
PHONE_KINDS = ("initial", "final", "pause")
KEYFRAME_PARTS = ("initial", "final", "rest")
FAP_KEYS = tuple(str(f) for f in VISEME_FAPS)


def _t(x: float) -> float:
    return round(float(x), TIME_DECIMALS) + 0.0


def _jsonable(obj: Any) -> Any:
    """Parameters as plain JSON values (numpy scalars/arrays, paths, enums, tuples)."""
    if isinstance(obj, Mapping):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, Enum):
        return _jsonable(obj.value)
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        f = float(obj)
        return f if math.isfinite(f) else None
    if obj is None or isinstance(obj, str):
        return obj
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    return str(obj)


def _fps_value(fps: float) -> float | int:
    f = float(fps)
    return int(f) if f.is_integer() else f


def timeline_to_dict(
    timeline: Timeline,
    keyframes: Iterable[Keyframe],
    *,
    fps: float,
    params: Mapping[str, Any],
    gestures: Sequence[Gesture] = (),
) -> dict[str, Any]:
    """The JSON-ready dict of a timeline and its keyframes (layout in the module docstring).

    Parameters
    ----------
    timeline : Timeline
        Syllables and timed phones.
    keyframes : iterable of Keyframe
        The keyframes as given (after coarticulation); sorted by time (stable) here.
    fps : float
        Frame rate of the track made from them.
    params : mapping
        The animation parameters (interp, beta0s, alpha, profile, ...), copied as JSON values.

    Returns
    -------
    dict
    """
    return {
        key: list(v) if isinstance(v, Iterator) else v
        for key, v in _fields(timeline, keyframes, fps=fps, params=params, gestures=gestures)
    }


def _fields(
    timeline: Timeline,
    keyframes: Iterable[Keyframe],
    *,
    fps: float,
    params: Mapping[str, Any],
    gestures: Sequence[Gesture] = (),
) -> list[tuple[str, Any]]:
    """The document's fields in order; the long lists as lazy iterators."""
    out: list[tuple[str, Any]] = [
        ("fps", _fps_value(fps)),
        ("duration_s", _t(timeline.duration_s)),
        ("engine", timeline.engine),
        ("params", _jsonable(dict(params))),
        ("syllables", _syllable_items(timeline)),
        ("phones", _phone_items(timeline)),
        ("keyframes", _keyframe_items(sorted(keyframes, key=lambda k: k.t_s))),
    ]
    if gestures:
        out.append(("gestures", _gesture_items(gestures)))
    return out


def _gesture_items(gestures: Iterable[Gesture]) -> Iterator[dict[str, Any]]:
    for g in gestures:
        yield {
            "kind": g.kind,
            "start_s": _t(g.start_s),
            "end_s": _t(g.end_s),
            "amount": round(float(g.amount), 4) + 0.0,
            "label": g.label,
            "syllable": None if g.syllable is None else int(g.syllable),
        }


def _syllable_items(timeline: Timeline) -> Iterator[dict[str, Any]]:
    spans = timeline.syllable_spans()
    conf = timeline.confidence
    for k, (s, (start_s, end_s)) in enumerate(zip(timeline.syllables, spans, strict=True)):
        item = {
            "text": s.text,
            "pinyin": s.pinyin,
            "initial": s.initial,
            "final": s.final,
            "tone": int(s.tone),
            "start_s": _t(float(start_s)),
            "end_s": _t(float(end_s)),
        }
        if conf is not None:  # automatic alignment: how sure it is of this syllable's timing
            item["confidence"] = float(conf[k])
        yield item


def _phone_items(timeline: Timeline) -> Iterator[dict[str, Any]]:
    for p in timeline.phones:
        yield {"kind": p.kind, "label": p.label, "start_s": _t(p.start_s), "end_s": _t(p.end_s)}


def _keyframe_items(keyframes: Iterable[Keyframe]) -> Iterator[dict[str, Any]]:
    for k in keyframes:
        faps = np.asarray(k.faps, dtype=np.float64)
        if faps.shape != (len(VISEME_FAPS),):
            raise ValueError(f"keyframe at {k.t_s:g} s has {faps.shape} FAP values, not (28,)")
        yield {
            "t_s": _t(k.t_s),
            "viseme": k.viseme,
            "part": k.part,
            "syllable": None if k.syllable is None else int(k.syllable),
            "faps": {
                key: round(float(v), FAP_DECIMALS) + 0.0
                for key, v in zip(FAP_KEYS, faps, strict=True)
            },
        }


def write_timeline_json(
    path: str | os.PathLike[str],
    timeline: Timeline,
    keyframes: Iterable[Keyframe],
    *,
    fps: float,
    params: Mapping[str, Any],
    gestures: Sequence[Gesture] = (),
) -> None:
    """Write :func:`timeline_to_dict` as UTF-8 JSON (the layout of :func:`dumps_timeline`).

    Streamed item by item, so memory does not grow with the length of the text.
    """
    fields = _fields(timeline, keyframes, fps=fps, params=params, gestures=gestures)
    with atomic_output(path) as tmp, open(tmp, "w", encoding="utf-8") as fh:
        for chunk in _dump_chunks(fields):
            fh.write(chunk)


def dumps_timeline(d: Mapping[str, Any]) -> str:
    """JSON text of a timeline dict: one line per syllable, phone and keyframe (diff-friendly).

    The result is ordinary JSON (``json.loads`` gives ``d`` back); only the line breaks are chosen
    so that a long utterance stays readable and compact.
    """

    return "".join(_dump_chunks(list(d.items())))


def _one(x: Any) -> str:
    return json.dumps(x, ensure_ascii=False, allow_nan=False)


def _dump_chunks(fields: Iterable[tuple[str, Any]]) -> Iterator[str]:
    """The JSON text of :func:`dumps_timeline` in pieces; lists may be lazy iterators."""
    yield "{\n"
    for n, (key, value) in enumerate(fields):
        if n:
            yield ",\n"
        items = iter(value) if isinstance(value, list | Iterator) else None
        first = next(items, _END) if items is not None else _END
        if first is _END:
            yield f" {_one(key)}: {_one([] if items is not None else value)}"
            continue
        yield f" {_one(key)}: [\n  {_one(first)}"
        for item in items:
            yield f",\n  {_one(item)}"
        yield "\n ]"
    yield "\n}\n"


_END = object()


# --- reading -------------------------------------------------------------------------------------


#: Largest magnitude a number in a timeline may have (an integer of hundreds of digits is not a
#: time, a frame rate or a FAP value, and does not fit a float).
_MAX_ABS = 1e15


def _is_number(x: Any) -> bool:
    return (
        isinstance(x, (int, float))
        and not isinstance(x, bool)
        and (math.isfinite(x) if isinstance(x, float) else True)
        and -_MAX_ABS <= x <= _MAX_ABS
    )


def _short(x: Any, limit: int = 40) -> str:
    """``repr(x)``, cut to ``limit`` characters so that an error stays one readable line."""
    try:
        r = repr(x)
    except (RecursionError, ValueError):  # too deep, or an int over Python's digit limit
        return f"<{type(x).__name__}>"
    return r if len(r) <= limit else r[: limit - 3] + "..."


class _Checker:
    def __init__(self, path: str) -> None:
        self.path = path

    def fail(self, where: str, msg: str) -> DataFileError:
        return DataFileError(self.path, msg, where)

    def obj(self, x: Any, keys: Sequence[str], where: str) -> None:
        if not isinstance(x, dict):
            raise self.fail(where, f"must be an object, not {type(x).__name__}")
        missing = [k for k in keys if k not in x]
        if missing:
            raise self.fail(where, "missing key(s) " + ", ".join(repr(k) for k in missing))

    def number(self, x: Any, where: str, *, minimum: float | None = None) -> None:
        if not _is_number(x):
            raise self.fail(where, f"must be a finite number, not {_short(x)}")
        if minimum is not None and x < minimum:
            raise self.fail(where, f"{_short(x)} must be >= {minimum:g}")

    def string(self, x: Any, where: str) -> None:
        if not isinstance(x, str):
            raise self.fail(where, f"must be a string, not {_short(x)}")

    def choice(self, x: Any, choices: Sequence[str], where: str) -> None:
        if x not in choices:
            raise self.fail(where, f"{_short(x)} must be one of: {', '.join(choices)}")

    def span(self, x: dict, where: str) -> None:
        self.number(x["start_s"], where + ".start_s", minimum=0.0)
        self.number(x["end_s"], where + ".end_s", minimum=0.0)
        if x["end_s"] < x["start_s"]:
            raise self.fail(where, f"end_s {x['end_s']!r} is before start_s {x['start_s']!r}")

    def array(self, x: Any, where: str) -> list:
        if not isinstance(x, list):
            raise self.fail(where, f"must be an array, not {type(x).__name__}")
        return x


#: Longest timeline accepted (s): 10 hours, more than the longest text ttvs reads can take.
MAX_DURATION_S = 36_000.0


def validate_timeline_dict(d: Any, path: str = "<timeline>") -> dict[str, Any]:
    """Check that ``d`` has the timeline JSON layout; returns it unchanged.

    Raises
    ------
    DataFileError
        Naming the first problem and where it is (``keyframes[3].faps``).
    """
    c = _Checker(path)
    c.obj(d, TOP_KEYS, "top level")
    c.number(d["fps"], "fps")
    if d["fps"] <= 0:
        raise c.fail("fps", f"{d['fps']!r} must be positive")
    c.number(d["duration_s"], "duration_s", minimum=0.0)
    if d["duration_s"] > MAX_DURATION_S:
        raise c.fail("duration_s", f"{d['duration_s']!r} s is over the {MAX_DURATION_S:g} s limit")
    c.string(d["engine"], "engine")
    if not isinstance(d["params"], dict):
        raise c.fail("params", "must be an object")
    syllables = c.array(d["syllables"], "syllables")
    for i, s in enumerate(syllables):
        w = f"syllables[{i}]"
        c.obj(s, SYLLABLE_KEYS, w)
        for k in ("text", "pinyin", "initial", "final"):
            c.string(s[k], f"{w}.{k}")
        if not (isinstance(s["tone"], int) and not isinstance(s["tone"], bool)) or not (
            1 <= s["tone"] <= 5
        ):
            raise c.fail(f"{w}.tone", f"{_short(s['tone'])} must be an integer 1-5")
        c.span(s, w)
    for i, p in enumerate(c.array(d["phones"], "phones")):
        w = f"phones[{i}]"
        c.obj(p, PHONE_KEYS, w)
        c.choice(p["kind"], PHONE_KINDS, f"{w}.kind")
        c.string(p["label"], f"{w}.label")
        c.span(p, w)
    last_t = -math.inf
    for i, k in enumerate(c.array(d["keyframes"], "keyframes")):
        w = f"keyframes[{i}]"
        c.obj(k, KEYFRAME_KEYS, w)
        c.number(k["t_s"], f"{w}.t_s")
        if k["t_s"] <= last_t:
            raise c.fail(
                f"{w}.t_s", f"{k['t_s']!r} is not after the previous keyframe ({last_t!r})"
            )
        last_t = k["t_s"]
        c.string(k["viseme"], f"{w}.viseme")
        c.choice(k["part"], KEYFRAME_PARTS, f"{w}.part")
        syl = k["syllable"]
        if syl is not None and (
            not isinstance(syl, int) or isinstance(syl, bool) or not 0 <= syl < len(syllables)
        ):
            raise c.fail(f"{w}.syllable", f"{_short(syl)} must be null or a syllable index")
        faps = k["faps"]
        c.obj(faps, FAP_KEYS, f"{w}.faps")
        extra = sorted(set(faps) - set(FAP_KEYS))
        if extra:
            raise c.fail(
                f"{w}.faps", f"unknown FAP key(s) {', '.join(extra)}; use the 28 viseme FAPs"
            )
        for key in FAP_KEYS:
            c.number(faps[key], f"{w}.faps.{key}")
    return d


def read_timeline_json(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Load and validate a timeline JSON file written by :func:`write_timeline_json`.

    Raises
    ------
    DataFileError
        If the file is missing, not JSON (with the line number), or not in the layout.
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise DataFileError(str(p), "file not found") from None
    except UnicodeDecodeError:
        raise DataFileError(str(p), "is not UTF-8 text") from None
    except OSError as e:
        raise DataFileError(str(p), f"cannot read: {e.strerror or e}") from None
    try:
        d = jsonio.loads(text)
    except json.JSONDecodeError as e:
        raise DataFileError(str(p), f"not valid JSON: {e.msg}", f"line {e.lineno}") from None
    return validate_timeline_dict(d, str(p))


def keyframes_from_dict(d: Mapping[str, Any]) -> list[Keyframe]:
    """The :class:`Keyframe` objects of a timeline dict; ``faps`` in :data:`VISEME_FAPS` order."""
    return [
        Keyframe(
            t_s=float(k["t_s"]),
            viseme=k["viseme"],
            part=k["part"],
            syllable=k["syllable"],
            faps=np.array([float(k["faps"][key]) for key in FAP_KEYS], dtype=np.float64),
        )
        for k in d["keyframes"]
    ]


def timeline_from_dict(d: Mapping[str, Any]) -> Timeline:
    """Rebuild a :class:`Timeline` from a timeline dict (enough to plot or re-export it).

    The JSON does not store syllable boundaries' strengths (``break_after`` becomes ``NONE``) nor
    which syllable a phone belongs to: a non-pause phone is given to the syllable whose span holds
    the phone's midpoint.
    """
    sylls = tuple(
        Syllable(s["text"], s["pinyin"], s["initial"], s["final"], int(s["tone"]))
        for s in d["syllables"]
    )
    starts = np.array([s["start_s"] for s in d["syllables"]], dtype=np.float64)
    ends = np.array([s["end_s"] for s in d["syllables"]], dtype=np.float64)
    phones = []
    for p in d["phones"]:
        idx = None
        if p["kind"] != "pause" and len(sylls):
            mid = 0.5 * (p["start_s"] + p["end_s"])
            hit = np.flatnonzero((starts <= mid) & (mid <= ends))
            idx = int(hit[0]) if hit.size else None
        phones.append(Phone(p["kind"], p["label"], float(p["start_s"]), float(p["end_s"]), idx))
    return Timeline(sylls, tuple(phones), float(d["duration_s"]), d["engine"])
