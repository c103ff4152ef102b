"""ttvs.export (stage package): files other tools read.

Every writer takes the output path first (except :func:`write_fap`, whose track comes first as in
the pipeline), checks it early and writes atomically (:mod:`ttvs.export.atomic`): on any error
nothing is left at the path.

- ``.fap``: :func:`write_fap` / :func:`read_fap` (MPEG-4 FAP text stream)
- ``.json``: :func:`write_timeline_json` / :func:`read_timeline_json` (viseme timeline)
- ``.TextGrid``: :func:`write_textgrid` (Praat tiers: syllables, phones, visemes)
- ``.csv``: :func:`write_csv` (one row per frame, a column per animated FAP)
- ``.png``: :func:`write_plot` (FAP curves with viseme labels)
- ``.wav``: :func:`write_wav` (16-bit PCM); :func:`read_audio` reads any libsndfile format

:data:`EXPORTERS` maps a format name to an :class:`Exporter` (its suffixes and writer); the CLI
reads the choices from it and :func:`exporter_for_path` picks one by extension.

>>> exporter_for_path("out/demo.TextGrid").name
'textgrid'
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from ttvs.errors import OutputError
from ttvs.registry import Registry

from .atomic import atomic_output, check_writable, is_special
from .csv_track import write_csv
from .fap_file import read_fap, write_fap
from .plot import write_plot
from .textgrid import write_textgrid
from .timeline_json import (
    keyframes_from_dict,
    read_timeline_json,
    timeline_from_dict,
    timeline_to_dict,
    validate_timeline_dict,
    write_timeline_json,
)
from .wav import read_audio, write_wav


@dataclass(frozen=True)
class Exporter:
    """One output format: its name, the file suffixes it owns, and its writer."""

    name: str
    suffixes: tuple[str, ...]  #: lower-case, with the dot: ``(".fap",)``
    write: Callable[..., None]
    inputs: str  #: what the writer takes, e.g. ``"track"``, ``"timeline, keyframes"``


#: Output formats by name. Other modules of this package register their own (video, sheet).
EXPORTERS: Registry[Exporter] = Registry("output format")
for _e in (
    Exporter("fap", (".fap",), write_fap, "track"),
    Exporter("json", (".json",), write_timeline_json, "timeline, keyframes, fps, params"),
    Exporter("textgrid", (".textgrid",), write_textgrid, "timeline, keyframes"),
    Exporter("csv", (".csv",), write_csv, "track"),
    Exporter("plot", (".png",), write_plot, "track, keyframes, timeline"),
    Exporter("wav", (".wav",), write_wav, "audio, sample_rate"),
):
    EXPORTERS.add(_e.name, _e)


def exporter_for_path(
    path: str | os.PathLike[str], choices: tuple[str, ...] | None = None
) -> Exporter:
    """The exporter whose suffix matches ``path`` (case-insensitive), among ``choices`` if given.

    Raises
    ------
    OutputError
        If no registered exporter writes that extension.
    """
    suffix = Path(path).suffix.lower()
    names = choices if choices is not None else EXPORTERS.names()
    for name in names:
        e = EXPORTERS.get(name)
        if suffix in e.suffixes:
            return e
    known = sorted({s for n in names for s in EXPORTERS.get(n).suffixes})
    raise OutputError(
        f"unsupported output format {suffix or '(no extension)'!r} for {os.fspath(path)!r}; "
        f"use one of: {', '.join(known)}"
    )


# Re-exports of the video and contact-sheet writers (export/video.py, export/sheet.py) go here.
from .sheet import compose_sheet, write_sheet  # noqa: E402
from .video import VIDEO_FORMATS, read_video_info, video_format, write_video  # noqa: E402

__all__ = [
    "VIDEO_FORMATS",
    "compose_sheet",
    "read_video_info",
    "video_format",
    "write_sheet",
    "write_video",
    "EXPORTERS",
    "Exporter",
    "atomic_output",
    "is_special",
    "check_writable",
    "exporter_for_path",
    "keyframes_from_dict",
    "read_audio",
    "read_fap",
    "read_timeline_json",
    "timeline_from_dict",
    "timeline_to_dict",
    "validate_timeline_dict",
    "write_csv",
    "write_fap",
    "write_plot",
    "write_textgrid",
    "write_timeline_json",
    "write_wav",
]
