"""Results: one computed utterance, kept as its animation and its payload in JSON bytes."""

from __future__ import annotations

import base64
import json
from dataclasses import dataclass
from typing import Any

import numpy as np

from ttvs import pipeline
from ttvs.types import ARTICULATOR_COLUMNS, VISEME_FAPS, ArticulatorTrack
from ttvs.web.cache import deep_nbytes

#: Eyelid FAPs (19-22) sent to the page beside the 28 viseme FAPs.
EYELID_FAPS = (19, 20, 21, 22)


def dumps(obj: Any) -> bytes:
    """Compact UTF-8 JSON (the form every payload is kept and sent in)."""
    return json.dumps(obj, ensure_ascii=False, separators=(",", ":")).encode("utf-8")


@dataclass(eq=False)
class Result:
    """One computed utterance: the pipeline's animation and its payload as JSON bytes.

    The payload is kept serialized (a fraction of the memory of the dicts, and nothing to
    encode on the event loop when it is sent again); ``doc`` is the timeline JSON of
    ``ttvs fap`` plus the result URLs, ``track`` and ``display`` what the page draws.
    """

    id: str
    body: dict
    anim: pipeline.Animation
    doc: bytes
    track: bytes
    display: bytes
    articulators: bytes = b"null"
    has_audio: bool = False
    nbytes: int = 0  #: memory held (the cache's byte budget counts it)

    @property
    def duration_s(self) -> float:
        return float(self.anim.speech.timeline.duration_s)

    def payload(self) -> bytes:
        """The ``/speak`` answer: ``doc`` with ``track``, ``display`` and ``articulators``."""
        return b"".join(
            (self.doc[:-1], b',"track":', self.track, b',"display":', self.display,
             b',"articulators":', self.articulators, b"}")
        )  # fmt: skip

    def stream_line(self, index: int, text: str, offset_s: float, audio_b64: str | None) -> bytes:
        """One NDJSON line of ``/speak/stream`` for this result as chunk ``index``."""
        head = dumps(
            {
                "index": index,
                "text": text,
                "offset_s": offset_s,
                "id": self.id,
                "duration_s": self.duration_s,
            }
        )
        tail = dumps(
            {
                "audio_wav_base64": audio_b64,
                "sample_rate": int(self.anim.speech.sample_rate) if self.has_audio else None,
            }
        )
        return b"".join(
            (
                head[:-1],
                b',"timeline":',
                self.doc,
                b',"display":',
                self.display,
                b',"track":',
                self.track,
                b',"articulators":',
                self.articulators,
                b",",
                tail[1:],
                b"\n",
            )
        )


def build_result(rid: str, body: dict, anim: pipeline.Animation, base_url: str) -> Result:
    """The result of ``anim`` under id ``rid`` (runs in a worker: all the encoding is here)."""
    doc = pipeline.timeline_dict(anim)
    if isinstance(doc.get("params"), dict) and doc["params"].get("profile"):
        doc["params"]["profile"] = "inline"  # never show the server's temp path
    sp = anim.speech
    has_audio = bool(sp.audio is not None and sp.sample_rate)
    base = f"{base_url}/{rid}"
    doc.update(
        {
            "id": rid,
            "audio_url": f"{base}.wav" if has_audio else None,
            "sample_rate": int(sp.sample_rate) if has_audio else None,
            "video_url": f"{base}.mp4",
            "webm_url": f"{base}.webm",
            "fap_url": f"{base}.fap",
            "textgrid_url": f"{base}.TextGrid",
            "json_url": f"{base}.json",
            # every registered download format (the page lists them all)
            "downloads": [
                {"ext": ext, "label": label, "title": title, "url": f"{base}.{ext}"}
                for ext, (_, label, title) in pipeline.download_formats().items()
                if has_audio or ext != "wav"
            ],
        }
    )
    res = Result(
        id=rid,
        body=body,
        anim=anim,
        doc=dumps(doc),
        track=dumps(encode_track(anim.track)),
        display=dumps(display_dict(anim)),
        articulators=dumps(encode_articulators(anim.articulators)),
        has_audio=has_audio,
    )
    res.nbytes = deep_nbytes(res)
    return res


def encode_track(track: Any, faps: tuple[int, ...] | None = None) -> dict:
    """The FAP track as the page needs it: chosen columns, base64 float32, row-major.

    >>> from ttvs.types import FapTrack
    >>> t = FapTrack(fps=25.0, values=np.zeros((3, 68)), mask=np.zeros(68, bool))
    >>> d = encode_track(t, (3, 5))
    >>> d["shape"], d["faps"], len(base64.b64decode(d["data"]))
    ([3, 2], [3, 5], 24)
    """
    if faps is None:  # the 28 viseme FAPs, the eyelids, and whatever else the track animates
        animated = (int(j) + 1 for j in np.flatnonzero(np.asarray(track.mask, dtype=bool)))
        faps = tuple(sorted(set(VISEME_FAPS) | set(EYELID_FAPS) | set(animated)))
    cols = np.asarray(faps, dtype=np.intp) - 1
    vals = np.ascontiguousarray(np.asarray(track.values, dtype=np.float64)[:, cols], dtype="<f4")
    return {
        "fps": float(track.fps),
        "n_frames": int(vals.shape[0]),
        "faps": [int(f) for f in faps],
        "encoding": "float32-le-base64",
        "shape": [int(vals.shape[0]), int(vals.shape[1])],
        "data": base64.b64encode(vals.tobytes()).decode("ascii"),
    }


def encode_articulators(arts: ArticulatorTrack | None) -> dict | None:
    """The side view's articulator track as the page needs it: base64 float32, row-major.

    All of :data:`~ttvs.types.ARTICULATOR_COLUMNS` (the drawing needs the place, back and root
    columns the CSV leaves out), 48 bytes a frame: a third of the FAP matrix.

    >>> d = encode_articulators(ArticulatorTrack(25.0, np.zeros((3, 12), np.float32)))
    >>> d["shape"], d["columns"][0], len(base64.b64decode(d["data"]))
    ([3, 12], 'jaw_open_mm', 144)
    """
    if arts is None:
        return None
    vals = np.ascontiguousarray(arts.values, dtype="<f4")
    return {
        "fps": float(arts.fps),
        "n_frames": int(vals.shape[0]),
        "columns": list(ARTICULATOR_COLUMNS),
        "encoding": "float32-le-base64",
        "shape": [int(vals.shape[0]), int(vals.shape[1])],
        "data": base64.b64encode(vals.tobytes()).decode("ascii"),
    }


def display_dict(anim: Any) -> dict:
    """Syllables, phones and keyframes with their times, as the page draws them."""
    tl = anim.speech.timeline
    by_syllable: dict[int, list[str]] = {}
    for k in anim.keyframes:  # one pass: per-syllable scans are quadratic on long texts
        if k.syllable is not None:
            by_syllable.setdefault(k.syllable, []).append(k.viseme)
    sylls = []
    for i, s in enumerate(tl.syllables):
        try:
            start_s, end_s = tl.syllable_span(i)
        except IndexError:
            continue
        visemes = by_syllable.get(i, [])
        sylls.append(
            {
                "index": i,
                "text": s.text,
                "pinyin": s.pinyin,
                "pinyin_marks": pipeline.tone_marks(s.pinyin),
                "initial": s.initial,
                "final": s.final,
                "tone": int(s.tone),
                "start_s": round(float(start_s), 4),
                "end_s": round(float(end_s), 4),
                "visemes": visemes,
            }
        )
    phones = [
        {
            "kind": p.kind,
            "label": p.label,
            "start_s": round(float(p.start_s), 4),
            "end_s": round(float(p.end_s), 4),
            "syllable": p.syllable,
        }
        for p in tl.phones
    ]
    kfs = [
        {"t_s": round(float(k.t_s), 4), "viseme": k.viseme, "part": k.part, "syllable": k.syllable}
        for k in anim.keyframes
    ]
    return {
        "duration_s": float(tl.duration_s),
        "engine": tl.engine,
        "syllables": sylls,
        "phones": phones,
        "keyframes": kfs,
    }
