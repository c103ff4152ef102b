"""Azure Speech viseme events: ``[{"VisemeId": 0-21, "AudioOffset": ticks}, ...]``, JSON.

As Azure's ``VisemeReceived`` events: one event where each viseme starts, in audio time
(the phones of the timeline, no visual lead), ``AudioOffset`` in ticks of 100 ns, time order, the
first at 0. Each initial and pause is one id; a final lists one id per vowel or nasal it passes
through, spread evenly over its time (``data/export/azure.toml``). Repeats merge.
"""

from __future__ import annotations

import os
from functools import cache
from pathlib import Path

from ttvs import resources, timebase
from ttvs.types import Timeline

from .atomic import atomic_output
from .record import ExportInput


@cache
def azure_table() -> dict:
    """The ``data/export/azure.toml`` document (``initials``, ``finals``, ``pause``, ticks)."""
    return resources.load_toml("export/azure.toml")


def phone_visemes(kind: str, label: str) -> list[int]:
    """Azure viseme ids of one phone (``("final", "iao")`` -> ``[6, 9]``).

    >>> phone_visemes("initial", "b"), phone_visemes("final", "uei"), phone_visemes("pause", "sil")
    ([21], [7, 4, 6], [0])
    """
    doc = azure_table()
    if kind == "initial":
        return [int(doc["initials"].get(label, doc["pause"]))]
    if kind == "final":
        finals = doc["finals"]
        key = label if label in finals else label.removesuffix("r")  # erhua: the final's own
        if key in finals:
            return [int(v) for v in finals[key]]
        return [1]  # an unknown final: the neutral open vowel
    return [int(doc["pause"])]


def viseme_events(timeline: Timeline) -> list[tuple[int, int]]:
    """``(viseme_id, audio_offset_ticks)`` in time order, the first at 0, repeats merged."""
    tps = int(azure_table()["ticks_per_s"])
    events: list[tuple[int, int]] = []
    for p in timeline.phones:
        ids = phone_visemes(p.kind, p.label)
        step = (p.end_s - p.start_s) / len(ids)
        for k, vid in enumerate(ids):
            tick = timebase.seconds_to_samples(p.start_s + k * step, tps)
            if events and events[-1][0] == vid:
                continue
            if events and tick <= events[-1][1]:  # a zero-length phone: keep time strictly rising
                events[-1] = (vid, events[-1][1])
                continue
            events.append((vid, tick))
    if not events or events[0][1] != 0:
        events.insert(0, (int(azure_table()["pause"]), 0))
    return events


def write_azure(path: str | os.PathLike[str], rec: ExportInput) -> None:
    """Write Azure viseme events of ``rec.timeline`` as a JSON array (atomically)."""
    rec.need("phones", "Azure viseme")
    rows = ",\n".join(
        f'  {{"VisemeId": {v}, "AudioOffset": {t}}}' for v, t in viseme_events(rec.timeline)
    )
    with atomic_output(path) as tmp:
        Path(tmp).write_text(f"[\n{rows}\n]\n", encoding="utf-8", newline="\n")
