"""Azure Speech viseme events: ``[{"VisemeId": 0-21, "AudioOffset": ticks}, ...]``, JSON.

As Azure's ``VisemeReceived`` events, from Azure's own zh-CN table (``data/export/azure.toml``):
each initial and final has a sequence of viseme ids (``zh`` -> 19, 15; ``ai`` -> 2, 4, or
19, 2, 4 when the syllable has no initial), and each id is one event. A phone's ``n`` ids divide
its span into ``n`` equal parts, the ``k``-th event at ``start + k * span / n`` (Azure's sequences
repeat an id to make it last longer: ``i`` is 6, 6, 6, so equal parts keep that weighting).
Events are in audio time (the phones of the timeline, no visual lead), ``AudioOffset`` in ticks
of 100 ns, strictly rising. The first event is id 0 at tick 0; a pause is one id-0 event (a run
of pauses one); an utterance that does not end in a pause gets a closing id 0 at its end.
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
    """The ``data/export/azure.toml`` document (``azure.*`` Azure's table, ours around it)."""
    return resources.load_toml("export/azure.toml")


def phone_visemes(kind: str, label: str, zero_initial: bool = False) -> tuple[int, ...]:
    """Azure's viseme ids of one phone.

    Parameters
    ----------
    kind : str
        ``"initial"``, ``"final"`` or ``"pause"``.
    label : str
        The phone's label (our full-form finals: ``"uei"``, ``"-i"``, ``"van"``).
    zero_initial : bool
        For a final: its syllable has no initial (Azure then often starts with 19).

    >>> phone_visemes("initial", "zh"), phone_visemes("final", "uei"), phone_visemes("pause", "sil")
    ((19, 15), (7, 4, 6), (0,))
    >>> phone_visemes("final", "ai"), phone_visemes("final", "ai", zero_initial=True)
    ((2, 4), (19, 2, 4))
    """
    doc = azure_table()
    az = doc["azure"]
    if kind == "initial":
        return tuple(int(v) for v in az["initials"].get(label, [doc["pause"]]))
    if kind != "final":
        return (int(doc["pause"]),)
    for key in (label, label.removesuffix("r")):  # erhua: the final's own sequence
        key = doc["finals_as"].get(key, key)
        if zero_initial and key in az["zero_initial"]:
            return tuple(int(v) for v in az["zero_initial"][key])
        if key in az["finals"]:
            return tuple(int(v) for v in az["finals"][key])
        if key in doc["derived"]:
            return tuple(int(v) for v in doc["derived"][key])
    return tuple(int(v) for v in doc["unknown_final"])


def viseme_events(timeline: Timeline) -> list[tuple[int, int]]:
    """``(viseme_id, audio_offset_ticks)`` of the timeline, in time order (see the module).

    Returns
    -------
    list of (int, int)
        The first ``(0, 0)``, ticks strictly rising (an id that would not come after the previous
        event, only on a zero-length phone, is put 1 tick after it), the last id 0.
    """
    doc = azure_table()
    tps, rest = int(doc["ticks_per_s"]), int(doc["pause"])
    with_initial = {p.syllable for p in timeline.phones if p.kind == "initial"}
    events: list[tuple[int, int]] = [(rest, 0)]
    for p in timeline.phones:
        ids = phone_visemes(p.kind, p.label, p.syllable not in with_initial)
        t0 = timebase.seconds_to_samples(p.start_s, tps)
        span = timebase.seconds_to_samples(p.end_s, tps) - t0
        for k, vid in enumerate(ids):
            if vid == rest and events[-1][0] == rest:
                continue  # at rest already
            tick = max(t0 + (k * span) // len(ids), events[-1][1] + 1)
            events.append((vid, tick))
    if events[-1][0] != rest:
        end = timebase.seconds_to_samples(timeline.duration_s, tps)
        events.append((rest, max(end, events[-1][1] + 1)))
    return events


def write_azure(path: str | os.PathLike[str], rec: ExportInput) -> None:
    """Write Azure viseme events of ``rec.timeline`` as a JSON array (atomically)."""
    rec.need("phones", "Azure viseme")
    rows = ",\n".join(
        f'  {{"VisemeId": {v}, "AudioOffset": {t}}}' for v, t in viseme_events(rec.timeline)
    )
    with atomic_output(path) as tmp:
        Path(tmp).write_text(f"[\n{rows}\n]\n", encoding="utf-8", newline="\n")
