"""The ``ttvs`` command line: ``get_parser()`` builds it, ``main(argv)`` runs it.

Errors a user can cause print one line on stderr and exit non-zero (2 for usage errors, 1 for the
rest); nothing half-written is left at an output path.
"""

from __future__ import annotations

import argparse
import difflib
import json
import logging
import os
import signal
import sys
import threading
from collections.abc import Sequence
from pathlib import Path

from ttvs import __version__, export, pipeline
from ttvs.errors import (
    InputError,
    OptionError,
    OutputError,
    RangeError,
    TtvsError,
    UsageError,
    one_line,
)
from ttvs.kernel.paths import check_distinct, check_names
from ttvs.types import SpeechOptions

_LOGGER = logging.getLogger("ttvs")

#: Contact-sheet cell size limits (px).
MIN_CELL, MAX_CELL = 64, 1024

_EPILOG = """\
examples:
  ttvs pinyin 银行行长
  ttvs fap 你好世界 -o hello.fap --visemes hello.json --plot hello.png
  ttvs speak 你好世界 -o hello.wav
  ttvs say 你好世界 -o hello.mp4
  ttvs visemes --sheet visemes.png
  ttvs visemes --sheet nihao.png --text 你好
  ttvs serve
"""


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread so that every atomic write removes its temporary file
    (exactly as on Ctrl-C)."""


def _on_sigterm(signum, frame):  # noqa: ARG001 - signal handler API
    raise Terminated


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit 2) that point at ``--help``."""

    def error(self, message: str):  # noqa: D401 - argparse API
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _text_args(p: argparse.ArgumentParser, *, required: bool = True) -> None:
    p.add_argument(
        "text",
        nargs="?",
        metavar="TEXT",
        help="Chinese text to speak ('-' reads standard input)",
    )
    p.add_argument(
        "--pinyin",
        metavar="PINYIN",
        help="pinyin with tone digits instead of TEXT, e.g. 'ni3 hao3' (lv4 or lü4 for ü; "
        "tone 5 or no digit = neutral; punctuation between syllables makes a pause)",
    )


def _speech_args(p: argparse.ArgumentParser, *, default_engine: str) -> None:
    g = p.add_argument_group("speech")
    g.add_argument(
        "--engine",
        default=default_engine,
        choices=pipeline.engine_names(),
        help=f"speech engine giving audio and timing (default: {default_engine}); 'silent' "
        "gives timing only; 'aligned' takes --audio (and optionally --alignment)",
    )
    g.add_argument(
        "--rate", type=float, default=1.0, help="speaking rate 0.25-4, >1 is faster (default 1)"
    )
    g.add_argument("--pitch", type=float, default=1.0, help="pitch scale 0.25-4 (default 1)")
    g.add_argument(
        "--energy", type=float, default=1.0, help="energy (loudness) scale 0.25-4 (default 1)"
    )
    g.add_argument(
        "--audio",
        metavar="REC.wav",
        help="your own recording of the text (implies --engine aligned); without --alignment "
        "it is aligned to the text automatically (8-48 kHz, up to 10 minutes)",
    )
    g.add_argument(
        "--alignment",
        metavar="FILE",
        help="optional timing of --audio: a Praat TextGrid (syllable tier in pinyin), a ttvs "
        "timeline JSON, or a Crystal TTVS syllable .txt",
    )


def _anim_args(p: argparse.ArgumentParser, *, title: str = "animation") -> None:
    d = pipeline.AnimationParams()
    g = p.add_argument_group(title)
    g.add_argument("--fps", type=float, default=d.fps, help=f"frame rate 1-240 (default {d.fps:g})")
    g.add_argument(
        "--interp",
        default=d.interp,
        choices=pipeline.interpolator_names(),
        help=f"interpolation between keyframes (default {d.interp})",
    )
    numeric = {
        "beta0": "quadratic split point for other transitions",
        "beta0_if": "split point for initial -> final transitions",
        "beta0_fi": "split point for final -> initial transitions",
        "alpha": "coarticulation strength in [0, 0.5)",
    }
    for name, what in numeric.items():
        default = getattr(d, name)
        flag = "--" + name.replace("_", "-")
        g.add_argument(flag, type=float, default=default, help=f"{what} (default {default:g})")
    g.add_argument(
        "--profile", metavar="FILE", help="TOML viseme profile overriding the 26 vectors"
    )
    g.add_argument("--no-blink", action="store_true", help="no eye blinks")
    _motion_args(g, d)
    _mode_args(g)


def _motion_args(g: argparse._ArgumentGroup, d: pipeline.AnimationParams | None) -> None:
    g.add_argument(
        "--still",
        action="store_true",
        default=None if d is None else d.still,
        help="no head, brow or gaze motion and no expression (blinks stay)",
    )
    g.add_argument(
        "--expression",
        metavar="NAME[:I]",
        default=None if d is None else d.expression,
        help="joy, sadness, anger, fear, disgust, surprise or neutral, intensity 0-2 "
        "(default neutral); [joy]...[/joy] in the text changes it for a span",
    )
    g.add_argument(
        "--seed",
        type=int,
        default=None if d is None else d.seed,
        help="seed of the blinks and the head motion (default 0): same text + seed, same motion",
    )


def _mode_args(g, *, from_file: bool = False) -> None:
    """--paper and --lead-ms (the improved mode's visual lead)."""
    default = "the file's" if from_file else f"{pipeline.DEFAULT_LEAD_MS:g}; 0 with --paper"
    g.add_argument(
        "--paper",
        action="store_true",
        default=None,
        help="the paper's method exactly: keyframes at the voice's phone timing, formula 5, "
        "the interpolation, no visual lead, no closure holds, no head motion",
    )
    g.add_argument(
        "--lead-ms",
        type=float,
        default=None,
        metavar="MS",
        help=f"how far the mouth moves ahead of the sound, 0-250 ms (default {default})",
    )


def _side_outputs(p: argparse.ArgumentParser, *, fap: bool) -> None:
    """One flag per registered exporter with a ``dest`` (``--fap`` only where ``fap``)."""
    g = p.add_argument_group("extra outputs")
    for dest, e in export.by_dest().items():
        if dest == "fap" and not fap:
            continue
        g.add_argument(f"--{dest}", metavar=e.metavar, help=e.help)


def _face_args(
    p: argparse.ArgumentParser,
    *,
    size: int = 512,
    size_help: str = "output width and height in px",
    framing: str = pipeline.DEFAULT_FRAMING,
) -> None:
    g = p.add_argument_group("face")
    g.add_argument(
        "--face",
        metavar="FACE",
        help="a face JSON from 'ttvs fit', or a photo (fitted on the fly with the [fit] extra); "
        "default: the bundled face",
    )
    g.add_argument("--size", type=int, default=size, help=f"{size_help} (default {size})")
    g.add_argument(
        "--framing",
        default=framing,
        choices=pipeline.FRAMINGS,
        help="how much of the photo to show: portrait (head and shoulders), photo (the whole "
        f"photo) or mouth (the lower face, for lip-reading) (default {framing})",
    )
    g.add_argument(
        "--view",
        default="front",
        choices=pipeline.VIEWS,
        help="front (the face), side (a midsagittal drawing of lips, teeth, tongue and velum) or "
        "both side by side in one frame, twice as wide (default front)",
    )


def get_parser() -> argparse.ArgumentParser:
    """The ``ttvs`` argument parser.

    Subcommands: pinyin, fap, speak, say, render, visemes, fit, serve.
    """
    parser = _Parser(
        prog="ttvs",
        description="Chinese text to audiovisual speech: a talking face, Mandarin speech and the "
        "MPEG-4 FAP stream behind it.",
        epilog=_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"ttvs {__version__}")
    parser.add_argument("-v", "--verbose", action="store_true", help="log progress to stderr")
    parser.add_argument("--debug", action="store_true", help=argparse.SUPPRESS)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True

    p = sub.add_parser(
        "pinyin",
        help="print the pinyin of Chinese text",
        description="Print the pinyin (tone digits 1-5, ü as v) of Chinese text.",
    )
    p.add_argument("text", metavar="TEXT", help="Chinese text, or '-' to read stdin line by line")
    p.add_argument(
        "--per-char",
        action="store_true",
        help="no normalization; exactly one token per non-space character: its pinyin "
        "(dictionary tone) for a hanzi, the character itself otherwise",
    )
    p.add_argument(
        "--marks", action="store_true", help="tone marks (nǐ hǎo) instead of tone digits"
    )
    p.set_defaults(func=cmd_pinyin)

    p = sub.add_parser(
        "fap",
        help="write the MPEG-4 FAP stream (and timeline, plots) of a text",
        description="Text -> visemes -> coarticulated FAP track, written as an "
        "MPEG-4 .fap file and optional timeline/TextGrid/CSV/plot.",
    )
    _text_args(p)
    p.add_argument(
        "-o", "--output", required=True, metavar="OUT.fap", help="the .fap file to write"
    )
    _side_outputs(p, fap=False)
    _anim_args(p)
    _speech_args(p, default_engine=pipeline.DEFAULT_ENGINE)
    p.set_defaults(func=cmd_fap)

    p = sub.add_parser(
        "speak",
        help="synthesize speech to a WAV file",
        description="Synthesize Mandarin speech; --visemes writes the timeline "
        "describing this very audio.",
    )
    _text_args(p)
    p.add_argument("-o", "--output", required=True, metavar="OUT.wav", help="the WAV file to write")
    _side_outputs(p, fap=True)
    _anim_args(p, title="animation (only for the extra outputs: the timeline of this audio)")
    _speech_args(p, default_engine=pipeline.DEFAULT_ENGINE)
    p.set_defaults(func=cmd_speak)

    p = sub.add_parser(
        "say",
        help="render the talking face video of a text",
        description="Text -> speech + talking face video (MP4 H.264+AAC; .webm, "
        ".gif or a folder of PNG frames by extension).",
    )
    _text_args(p)
    p.add_argument(
        "-o",
        "--output",
        required=True,
        metavar="OUT.mp4",
        help="video to write: .mp4, .webm, .gif, or a folder/ of PNG frames",
    )
    _face_args(p)
    _side_outputs(p, fap=True)
    _anim_args(p)
    _speech_args(p, default_engine=pipeline.DEFAULT_ENGINE)
    p.set_defaults(func=cmd_say)

    p = sub.add_parser(
        "render",
        help="render a timeline JSON or an MPEG-4 .fap stream on the face",
        description="Render a timeline JSON (from ttvs fap/speak) or an MPEG-4 "
        ".fap file (ours or another tool's) on the face.",
    )
    p.add_argument("input", metavar="TIMELINE.json|TRACK.fap", help="the animation to render")
    p.add_argument("-o", "--output", required=True, metavar="OUT.mp4", help="video to write")
    p.add_argument("--audio", metavar="A.wav", help="audio to mux into the video")
    p.add_argument(
        "--align",
        action="store_true",
        help="with --audio and a timeline JSON: your recording of the timeline's text; its "
        "syllables are aligned to the recording automatically and animated anew",
    )
    _face_args(p)
    g = p.add_argument_group("animation (timeline JSON input only)")
    g.add_argument("--fps", type=float, default=None, help="frame rate (default: the file's)")
    g.add_argument(
        "--interp",
        default=None,
        choices=pipeline.interpolator_names(),
        help="interpolation (default: the file's)",
    )
    g.add_argument("--no-blink", action="store_true", help="no eye blinks")
    _motion_args(g, None)
    _mode_args(g, from_file=True)
    _side_outputs(p, fap=True)
    p.set_defaults(func=cmd_render)

    p = sub.add_parser(
        "visemes",
        help="list the 26 visemes or render their contact sheet",
        description="List the 26 Mandarin visemes with their 28 FAP values, or "
        "render them on the face as a labelled contact sheet.",
    )
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.add_argument("--profile", metavar="FILE", help="TOML viseme profile overriding the vectors")
    p.add_argument(
        "--sheet", metavar="OUT.png", help="write a contact sheet of the visemes on the face"
    )
    p.add_argument(
        "--text",
        metavar="TEXT",
        help="with --sheet: the mouth shapes of this text instead, one cell per keyframe "
        "(a learner's view of every syllable)",
    )
    p.add_argument("--pinyin", metavar="PINYIN", help="with --sheet: like --text, from pinyin")
    _face_args(
        p, size=256, size_help="size of one sheet cell in px", framing=pipeline.SHEET_FRAMING
    )
    p.set_defaults(func=cmd_visemes)

    p = sub.add_parser(
        "fit",
        help="fit the face mesh to a new frontal photo",
        description="Place the face mesh on a frontal, neutral photo (automatic "
        "with the [fit] extra, or from hand-placed key points).",
    )
    p.add_argument("photo", metavar="PHOTO", help="frontal photo, lips closed")
    p.add_argument("-o", "--output", required=True, metavar="FACE.json", help="face file to write")
    p.add_argument(
        "--points", metavar="POINTS.json", help="hand-placed key points instead of the detector"
    )
    p.add_argument("--preview", metavar="OUT.png", help="also draw the fitted mesh over the photo")
    p.set_defaults(func=cmd_fit)

    p = sub.add_parser(
        "serve",
        help="serve the web page and HTTP API",
        description="Serve the web page (type Chinese, watch the face speak) and "
        "the HTTP API (OpenAPI docs at /docs).",
    )
    p.add_argument("--host", default="127.0.0.1", help="address to bind (default 127.0.0.1)")
    p.add_argument(
        "--port", type=_port, default=8000, help="port, 0-65535 (0: any free one; default 8000)"
    )
    p.add_argument(
        "--allowed-host",
        action="append",
        metavar="HOST",
        help="accept only requests whose Host header is HOST (a name or *.domain; repeat for "
        "more); others get 400. Default: any host",
    )
    p.set_defaults(func=cmd_serve)

    p = sub.add_parser(
        "batch",
        help="run many jobs (JSON Lines) on local workers or a Ray cluster",
        description="Run every job of JOBS.jsonl into OUTDIR (OUTDIR/<id>.<ext>, byte-identical "
        "to the single commands' files) with workers that load the voice and faces once. One job "
        'per line: {"id": "l1", "text": "你好", "outputs": ["mp4", "fap", "json", "wav", '
        '"TextGrid", "csv", "png"], "engine": ..., "face": ..., "size": ..., "framing": ..., and '
        "every animation option of the web API}. OUTDIR/results.jsonl gets a line per job; a "
        "rerun skips unchanged finished jobs. Exit 0 when all succeeded, 1 when some failed.",
    )
    p.add_argument("jobs", metavar="JOBS.jsonl", help="the job file (UTF-8 JSON Lines)")
    p.add_argument("-o", "--output", required=True, metavar="OUTDIR", help="output folder")
    p.add_argument(
        "--workers", type=int, default=1, help="worker processes (or Ray actors), default 1"
    )
    p.add_argument(
        "--ray",
        metavar="local|auto|ADDRESS",
        help="run on Ray ([ray] extra): 'local' starts a local cluster, 'auto' or an address "
        "joins a running one (ray start --head); files come back to OUTDIR as bytes",
    )
    p.add_argument(
        "--timeout", type=float, default=600.0, help="per-job limit in seconds (default 600)"
    )
    p.set_defaults(func=cmd_batch)
    return parser


# --- helpers ---------------------------------------------------------------------------------


def _port(value: str) -> int:
    """argparse type of ``--port``: a TCP port number (a usage error otherwise)."""
    try:
        port = int(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{value!r} is not a port number") from None
    if not 0 <= port <= 65535:
        raise argparse.ArgumentTypeError(f"{port} is not a TCP port; use 0 to 65535")
    return port


#: Options that name files a command writes, and how the user spelled them.
OUTPUT_ARGS = {
    "output": "-o",
    **{dest: f"--{dest}" for dest in export.by_dest()},  # every exporter's flag
    "preview": "--preview",
    "sheet": "--sheet",
}
#: Options and arguments that name files a command reads.
INPUT_ARGS = {
    "input": "input",
    "photo": "PHOTO",
    "face": "--face",
    "points": "--points",
    "profile": "--profile",
    "audio": "--audio",
    "alignment": "--alignment",
}


def _files(args: argparse.Namespace, names: dict[str, str]) -> dict[str, str | None]:
    return {label: getattr(args, dest, None) for dest, label in names.items()}


def check_files(args: argparse.Namespace, *more_inputs: tuple[str, str | None]) -> None:
    """The one output-safety check of every subcommand: no output is an input or another output
    (same path, symlink or hard link); :class:`UsageError` naming both otherwise."""
    inputs = {**_files(args, INPUT_ARGS), **dict(more_inputs)}
    check_names(inputs)
    check_distinct(_files(args, OUTPUT_ARGS), inputs)


def _check_face_photo(args: argparse.Namespace, face_model) -> None:
    """A face JSON names its photo: that photo is an input too."""
    check_files(args, ("photo of --face", getattr(face_model, "photo", None)))


def _utf8(text: str, where: str) -> str:
    """``text`` unchanged, or InputError if it came from bytes that are not UTF-8."""
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:  # undecodable bytes arrive as lone surrogates
        raise InputError(f"{where} is not valid UTF-8 text") from None
    return text


def _stdin_text() -> str:
    data = sys.stdin.buffer.read() if hasattr(sys.stdin, "buffer") else sys.stdin.read()
    if isinstance(data, str):
        return _utf8(data, "standard input")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise InputError(
            f"standard input is not valid UTF-8 text (byte {exc.start}); save it as UTF-8"
        ) from None


def _read_text_arg(args: argparse.Namespace) -> tuple[str | None, str | None]:
    """(text, pinyin) from the positional TEXT / '-' / --pinyin."""
    text = args.text
    if text == "-":
        text = _stdin_text()
    if text is not None and args.pinyin is not None:
        raise UsageError("give either TEXT or --pinyin, not both")
    if text is not None:
        text = _utf8(text, "TEXT")
    if args.pinyin is not None:
        _utf8(args.pinyin, "--pinyin")
    if text is None and args.pinyin is None and not getattr(args, "alignment", None):
        raise UsageError("give the TEXT to speak (or --pinyin PINYIN)")
    return text, args.pinyin


def _speech_options(args: argparse.Namespace) -> tuple[str, SpeechOptions]:
    engine = args.engine
    if args.alignment and not args.audio:
        raise UsageError("--alignment describes a recording: give it with --audio FILE")
    if args.audio:  # with --alignment, its timing; without, the text is aligned automatically
        engine = "aligned"
    for name in ("rate", "pitch", "energy"):
        v = getattr(args, name)
        if not (0.25 <= v <= 4.0):
            raise RangeError(name, v, "0.25-4")
    return engine, SpeechOptions(
        rate=args.rate,
        pitch=args.pitch,
        energy=args.energy,
        audio_path=args.audio,
        alignment_path=args.alignment,
    )


def _check_mode(args: argparse.Namespace) -> None:
    if args.paper and args.lead_ms not in (None, 0.0):
        raise UsageError(f"--paper has no visual lead; drop --lead-ms {args.lead_ms:g}")


def _anim_params(args: argparse.Namespace) -> pipeline.AnimationParams:
    _check_mode(args)
    return pipeline.AnimationParams.from_mapping(vars(args), blink=not args.no_blink).validate()


def _check_outputs(*paths: str | None) -> None:
    for path in paths:
        if path:
            export.check_writable(path)


def _animation(args: argparse.Namespace) -> pipeline.Animation:
    params = _anim_params(args)
    engine, options = _speech_options(args)
    text, pinyin = _read_text_arg(args)
    sp = pipeline.speak(text, pinyin=pinyin, engine=engine, options=options)
    return pipeline.animate(sp, params)


def _write_side_outputs(
    args: argparse.Namespace, anim: pipeline.Animation, sound_file: str | None = None
) -> None:
    """Every extra output flag given, each written by its registered exporter."""
    paths = {dest: getattr(args, dest, None) for dest in pipeline.output_formats()}
    pipeline.write_outputs(anim, sound_file=sound_file, **paths)


def _side_paths(args: argparse.Namespace) -> list[str | None]:
    """The extra output paths given, after refusing any its format cannot write (before any
    synthesis: every command checks them first)."""
    paths = {dest: getattr(args, dest, None) for dest in pipeline.output_formats()}
    pipeline.check_output_paths(**paths)
    return list(paths.values())


# --- commands --------------------------------------------------------------------------------


def cmd_pinyin(args: argparse.Namespace) -> int:
    if args.text != "-" and not args.text.strip():
        raise InputError("the text is empty; give Chinese text, or '-' to read standard input")
    lines = _stdin_text().splitlines() if args.text == "-" else [_utf8(args.text, "TEXT")]
    out = sys.stdout
    for n, line in enumerate(lines, 1):
        if args.per_char:
            out.write(" ".join(pipeline.per_char_pinyin(line, marks=args.marks)) + "\n")
        elif not line.strip():
            out.write("\n")
        elif args.text == "-":  # one answer line per input line, even for a line with no Chinese
            try:
                out.write(pipeline.pinyin_line(line, marks=args.marks) + "\n")
            except InputError as exc:
                _LOGGER.warning("line %d: %s", n, exc)
                out.write("\n")
        else:
            out.write(pipeline.pinyin_line(line, marks=args.marks) + "\n")
    return 0


def _check_suffix(path: str, suffix: str, hint: str) -> None:
    if Path(path).suffix.lower() != suffix.lower() and not export.is_special(path):
        raise UsageError(f"-o {path!r}: this command writes {suffix} files; {hint}")


def cmd_fap(args: argparse.Namespace) -> int:
    _check_suffix(
        args.output,
        ".fap",
        "the timeline JSON, TextGrid, CSV and plot have --visemes, --textgrid, --csv and --plot",
    )
    _check_outputs(args.output, *_side_paths(args))
    anim = _animation(args)
    pipeline.write_outputs(anim, fap=args.output)
    _write_side_outputs(args, anim)
    return 0


def cmd_speak(args: argparse.Namespace) -> int:
    _check_suffix(args.output, ".wav", "for a video use 'ttvs say'")
    _check_outputs(args.output, *_side_paths(args))
    params = _anim_params(args)
    engine, options = _speech_options(args)
    if not pipeline.engine_capabilities(engine).makes_audio:
        raise UsageError(f"the {engine} engine makes no audio; use 'ttvs fap' or another --engine")
    text, pinyin = _read_text_arg(args)
    sp = pipeline.speak(text, pinyin=pinyin, engine=engine, options=options)
    export.write_wav(args.output, sp.audio, sp.sample_rate)
    if any(_side_paths(args)):
        _write_side_outputs(args, pipeline.animate(sp, params), sound_file=args.output)
    return 0


def _write_video(args: argparse.Namespace, anim, face_model) -> None:
    """The video of ``say`` and ``render``: their size, framing and view options."""
    pipeline.write_video(
        anim,
        face_model,
        args.output,
        size=args.size,
        progress=True,
        framing=args.framing,
        view=args.view,
    )


def cmd_say(args: argparse.Namespace) -> int:
    # everything that can be refused is refused before synthesis
    pipeline.check_video_output(args.output, fps=args.fps, size=args.size)
    _check_outputs(*_side_paths(args))
    face_model = pipeline.load_face(args.face)
    _check_face_photo(args, face_model)
    # PyAV, the kernels and the renderer's tables load on a second core during the synthesis
    warm = pipeline.VideoWarmup(face_model, size=args.size, framing=args.framing, view=args.view)
    try:
        anim = _animation(args)
    finally:
        warm.wait()
    _write_video(args, anim, face_model)
    # after the video: a failed run leaves no side files
    _write_side_outputs(args, anim, sound_file=args.output)
    return 0


def cmd_render(args: argparse.Namespace) -> int:
    pipeline.check_video_output(args.output, fps=args.fps, size=args.size)
    _check_outputs(*_side_paths(args))
    _check_mode(args)
    face_model = pipeline.load_face(args.face)
    _check_face_photo(args, face_model)
    anim = pipeline.animation_from_file(
        args.input,
        fps=args.fps,
        interp=args.interp,
        blink=not args.no_blink,
        audio=args.audio,
        still=args.still,
        expression=args.expression,
        seed=args.seed,
        paper=args.paper,
        lead_ms=args.lead_ms,
        align=args.align,
    )
    pipeline.check_video_output(args.output, fps=anim.track.fps, size=args.size)
    sides = {dest: getattr(args, dest, None) for dest in pipeline.output_formats()}
    pipeline.check_outputs(anim, **sides)  # e.g. --azure needs phones: a .fap input has none
    _write_video(args, anim, face_model)
    _write_side_outputs(args, anim, sound_file=args.audio)
    return 0


def cmd_visemes(args: argparse.Namespace) -> int:
    if not (MIN_CELL <= args.size <= MAX_CELL):
        raise RangeError("size", args.size, f"{MIN_CELL}-{MAX_CELL}")
    if (args.text or args.pinyin) and not args.sheet:
        raise UsageError("--text and --pinyin go with --sheet OUT.png")
    if (
        args.sheet
        and Path(args.sheet).suffix.lower() != ".png"
        and not export.is_special(args.sheet)
    ):
        raise UsageError(f"--sheet {args.sheet!r}: the contact sheet is a .png image")
    if args.sheet and (args.text or args.pinyin):
        export.check_writable(args.sheet)
        speech = pipeline.speak(args.text, pinyin=args.pinyin, engine="silent")
        anim = pipeline.animate(speech, pipeline.AnimationParams(profile=args.profile, blink=False))
        pipeline.write_text_sheet(
            args.sheet,
            anim,
            pipeline.load_face(args.face),
            size=args.size,
            framing=args.framing,
            view=args.view,
        )
        return 0
    if args.view != "front":
        raise UsageError("--view side/both shows an utterance: give --text (or --pinyin) too")
    table = pipeline.viseme_table(args.profile)
    if args.sheet:
        export.check_writable(args.sheet)
        pipeline.write_viseme_sheet(
            args.sheet, table, pipeline.load_face(args.face), size=args.size, framing=args.framing
        )
        return 0
    faps = pipeline.VISEME_FAPS
    if args.json:
        doc = {
            vid: {str(f): float(v) for f, v in zip(faps, vec, strict=True)}
            for vid, vec in table.items()
        }
        sys.stdout.write(json.dumps(doc, ensure_ascii=False, indent=1) + "\n")
        return 0
    sys.stdout.write("viseme       " + " ".join(f"{f:>5d}" for f in faps) + "\n")
    for vid, vec in table.items():
        sys.stdout.write(f"{vid:<12} " + " ".join(f"{v:5.0f}" for v in vec) + "\n")
    return 0


def cmd_fit(args: argparse.Namespace) -> int:
    _check_outputs(args.output, args.preview)
    pipeline.fit_face(args.photo, args.output, points=args.points, preview=args.preview)
    return 0


def cmd_batch(args: argparse.Namespace) -> int:
    from ttvs import batch

    summary = batch.batch(
        args.jobs, args.output, workers=args.workers, ray=args.ray, timeout_s=args.timeout,
        progress=sys.stderr.isatty(),
    )  # fmt: skip
    print(
        f"{summary.done} done, {summary.failed} failed, {summary.skipped} unchanged "
        f"(results in {Path(args.output) / batch.RESULTS})",
        file=sys.stderr,
    )
    return summary.exit_code


def _check_listen(host: str, port: int) -> None:
    """One line (exit 1) when ``host:port`` cannot be bound (in use, not this machine's address),
    instead of uvicorn's start-up log, its error and exit 3."""
    import socket

    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)
        family, kind, proto, _, addr = infos[0]
        with socket.socket(family, kind, proto) as sock:
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as uvicorn does
            sock.bind(addr)
    except OSError as exc:
        raise OutputError(f"cannot listen on {host}:{port}: {exc.strerror or exc}") from None


def cmd_serve(args: argparse.Namespace) -> int:
    from ttvs.web import serve

    _check_listen(args.host, args.port)
    serve(host=args.host, port=args.port, allowed_hosts=args.allowed_host)
    return 0


def _unknown_options(parser: argparse.ArgumentParser, command: str, extra: list[str]) -> None:
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices[
        command
    ]
    known = [o for a in sub._actions for o in a.option_strings]
    hint = ""
    flags = [e for e in extra if e.startswith("-")]
    if flags:
        close = difflib.get_close_matches(flags[0].split("=")[0], known, n=1)
        hint = f"; did you mean {close[0]}?" if close else ""
    sub.error(f"unrecognized arguments: {' '.join(extra)}{hint}")


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``ttvs`` command line; returns the exit code."""
    parser = get_parser()
    args, extra = parser.parse_known_args(argv)
    if extra:  # report it from the subcommand, with the closest option it knows
        _unknown_options(parser, args.command, extra)
    logging.basicConfig(
        level=logging.INFO if args.verbose else logging.WARNING,
        format="ttvs: %(levelname)s: %(message)s",
    )
    debug = args.debug or bool(os.environ.get("TTVS_DEBUG"))
    in_main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _on_sigterm) if in_main else None
    try:
        check_files(args)
        return int(args.func(args) or 0)
    except TtvsError as exc:
        if debug:
            raise
        # an option error names the option as typed here (--beta0-if), not the field (beta0_if)
        msg = exc.as_flags() if isinstance(exc, OptionError) else str(exc)
        sys.stderr.write(f"ttvs: error: {one_line(msg)}\n")
        return exc.exit_code
    except Terminated:
        sys.stderr.write("ttvs: terminated\n")
        return 128 + signal.SIGTERM
    except KeyboardInterrupt:
        sys.stderr.write("ttvs: interrupted\n")
        return 130
    except BrokenPipeError:
        return 0
    except OSError as exc:  # the environment (disk full, a name too long): one line, not a bug
        if debug:
            raise
        where = f": {exc.filename}" if exc.filename else ""
        sys.stderr.write(f"ttvs: error: {one_line(f'{exc.strerror or exc}{where}')}\n")
        return 1
    except Exception as exc:  # a bug: still one line, with the way to see more
        if debug:
            raise
        sys.stderr.write(
            f"ttvs: internal error: {type(exc).__name__}: {exc} (set TTVS_DEBUG=1 for details)\n"
        )
        return 1
    finally:
        if in_main:
            signal.signal(signal.SIGTERM, signal.SIG_DFL if previous is None else previous)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
