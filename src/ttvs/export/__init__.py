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
import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from ttvs.errors import OutputError, UsageError
from ttvs.registry import Registry

from .atomic import atomic_output, check_writable, is_special
from .csv_track import write_csv
from .fap_file import read_fap, write_fap
from .plot import write_plot
from .record import ExportInput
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
    """One output format: its name, the file suffixes it owns, and ``write(path, record)``.

    ``write`` takes the output path and an :class:`ExportInput`; ``dest`` names the CLI flag
    (``--<dest>``) and the :func:`ttvs.pipeline.write_outputs` keyword; ``web_exts`` are the
    result URL extensions of the web API (``/api/v1/results/<id>.<ext>``), each ending in one of
    ``suffixes``.
    """

    name: str
    suffixes: tuple[str, ...]  #: lower-case, with the dot: ``(".fap",)``
    write: Callable[..., None]
    inputs: str  #: what the writer reads, e.g. ``"track"``, ``"timeline, keyframes"``
    dest: str | None = None  #: CLI flag ``--dest`` / write_outputs keyword; None: no flag
    metavar: str = ""  #: the flag's metavar, e.g. ``OUT.csv``
    help: str = ""  #: the flag's help and the page's download title
    web_exts: tuple[str, ...] = ()  #: result URL extensions; () = not offered on the web
    media_type: str = "text/plain; charset=utf-8"
    label: str = ""  #: the page's download button
    needs: tuple[str, ...] = ()  #: what the record must have: keyframes, phones, audio
    strict_suffix: bool = False  #: the writer chooses by extension: others are refused

    def check_path(self, path: str | os.PathLike[str]) -> None:
        """:class:`UsageError` for a path this (``strict_suffix``) format cannot write."""
        if self.strict_suffix and not is_special(path):
            if Path(path).suffix.lower() not in self.suffixes:
                raise UsageError(
                    f"--{self.dest or self.name} {os.fspath(path)!r}: write "
                    + " or ".join(self.suffixes)
                )

    def check(self, rec: ExportInput) -> None:
        """:class:`UsageError` when ``rec`` lacks what this format needs (before any writing)."""
        for what in self.needs:
            rec.need(what, self.label or self.name)


def _fap_name(path: str | os.PathLike[str]) -> str:
    """A one-token ``.fap`` header name from the output file name."""
    return re.sub(r"\s+", "_", Path(path).stem) or "ttvs"


def _w_fap(path, rec: ExportInput) -> None:
    write_fap(rec.track, path, name=rec.name or _fap_name(path))


def _w_json(path, rec: ExportInput) -> None:
    rec.need("keyframes", "timeline JSON")
    write_timeline_json(
        path, rec.timeline, rec.keyframes, fps=rec.fps, params=rec.params, gestures=rec.gestures
    )


def _w_textgrid(path, rec: ExportInput) -> None:
    # the viseme tier as the face shows it (led, with holds); phones are the audio's
    write_textgrid(path, rec.timeline, rec.shown_keyframes, rec.gestures)


def _w_csv(path, rec: ExportInput) -> None:
    write_csv(path, rec.track)


def _w_plot(path, rec: ExportInput) -> None:
    write_plot(path, rec.track, rec.shown_keyframes, rec.timeline)


def _w_wav(path, rec: ExportInput) -> None:
    rec.need("audio", "WAV")
    write_wav(path, rec.audio, rec.sample_rate)


#: Output formats by name. Other modules of this package register their own (video, avatars).
EXPORTERS: Registry[Exporter] = Registry("output format")


def register(exporter: Exporter) -> Exporter:
    """Add ``exporter`` to :data:`EXPORTERS` (the one line a new format needs)."""
    EXPORTERS.add(exporter.name, exporter)
    return exporter


for _e in (
    Exporter("fap", (".fap",), _w_fap, "track", "fap", "OUT.fap",
             "also write the MPEG-4 FAP stream", ("fap",), label=".fap"),
    Exporter("json", (".json",), _w_json, "timeline, keyframes, fps, params", "visemes",
             "OUT.json", "viseme timeline JSON", ("json",), "application/json", "JSON",
             ("keyframes",)),
    Exporter("textgrid", (".textgrid",), _w_textgrid, "timeline, keyframes", "textgrid",
             "OUT.TextGrid", "Praat TextGrid (syllables, phones, visemes)", ("TextGrid",),
             label="TextGrid"),
    Exporter("csv", (".csv",), _w_csv, "track", "csv", "OUT.csv",
             "the FAP track, one row per frame", ("csv",), "text/csv; charset=utf-8", "FAP CSV"),
    Exporter("plot", (".png",), _w_plot, "track, keyframes, timeline", "plot", "OUT.png",
             "plot of the main FAP curves"),
    Exporter("wav", (".wav",), _w_wav, "audio, sample_rate", None, "OUT.wav", "the speech audio",
             ("wav",), "audio/wav", "WAV", ("audio",)),
):  # fmt: skip
    register(_e)


def by_dest() -> dict[str, Exporter]:
    """The exporters that have a CLI flag, by ``dest`` (``"visemes"`` -> the timeline JSON)."""
    return {e.dest: e for e in (EXPORTERS.get(n) for n in EXPORTERS.names()) if e.dest}


def web_formats() -> dict[str, Exporter]:
    """Result URL extension (``"TextGrid"``, ``"arkit.csv"``) -> its exporter."""
    out = {}
    for n in EXPORTERS.names():
        e = EXPORTERS.get(n)
        for ext in e.web_exts:
            out[ext] = e
    return out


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
from . import avatars  # noqa: E402,F401  (registers arkit, ovr, rhubarb, azure)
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
    "ExportInput",
    "Exporter",
    "by_dest",
    "register",
    "web_formats",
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
