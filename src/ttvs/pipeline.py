"""The one module that composes the stages: text -> speech -> keyframes -> FAP track -> frames.

Everything the CLI and the web server do goes through these functions.
"""

from __future__ import annotations

import logging
from collections.abc import Iterator, Mapping
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path

import numpy as np

from ttvs import articulation, export, face, fap, motion, render, speech, text, timebase, viseme
from ttvs.errors import (
    DataFileError,
    InputError,
    OptionError,
    OutputError,
    RangeError,
    UsageError,
)
from ttvs.kernel.paths import check_distinct
from ttvs.types import (
    N_FAPS,
    VISEME_COLUMNS,
    VISEME_FAPS,
    ArticulatorTrack,
    ExpressionSpan,
    Face,
    FapTrack,
    Gesture,
    Keyframe,
    Speech,
    SpeechOptions,
    Syllable,
    TextMarks,
    Timeline,
)

_LOGGER = logging.getLogger(__name__)

#: Frame-rate limits accepted everywhere (frames per second).
MIN_FPS, MAX_FPS = 1.0, 240.0
#: Output video size limits (pixels, square).
MIN_SIZE, MAX_SIZE = 64, 2048


#: The default visual lead in ms (``data/timing.toml``); ``--paper`` has none.
DEFAULT_LEAD_MS: float = fap.timing_rules().lead_ms
#: Longest accepted visual lead (ms): beyond it audio and video visibly part (ITU-R BT.1359).
MAX_LEAD_MS = 250.0


@dataclass(frozen=True)
class AnimationParams:
    """How keyframes become a FAP track (spec sections 5 and 6).

    ``paper=True`` reproduces the paper exactly: keyframes at the engine's phone timing, formula 5
    with the spec's exemptions, the chosen interpolation, no lead, no holds (blinks stay unless
    ``blink=False``). The default is the improved mode: a visual lead of ``lead_ms`` and closure /
    contact holds that every frame rate shows (:func:`ttvs.fap.visual_timing`).
    """

    fps: float = 25.0
    interp: str = "quadratic"  #: ``quadratic``, ``hermite`` or ``linear``
    beta0: float = 0.5  #: split point for transitions other than the two below
    beta0_if: float = 0.2  #: initial -> final
    beta0_fi: float = 0.8  #: final -> initial
    alpha: float = 0.3  #: coarticulation strength, 0 <= alpha < 0.5
    profile: str | None = None  #: a TOML viseme profile overriding any of the 26 vectors
    blink: bool = True  #: add natural eye blinks (FAPs 19-22)
    seed: int = 0  #: seed of the blinks and of the head, brow and gaze motion
    #: no head, brow or gaze motion and no expression (blinks stay unless ``blink`` is False):
    #: the viseme track alone (the paper's exactly with ``paper``, which implies still)
    still: bool = False
    #: the utterance's expression, ``NAME[:INTENSITY]`` (joy, sadness, anger, fear, disgust,
    #: surprise, neutral; intensity 0-2, default 1); inline ``[joy]...[/joy]`` spans override it
    expression: str = "neutral"
    paper: bool = False  #: the paper's method exactly (no lead, no holds, no head motion)
    #: how far the mouth moves ahead of the sound, ms (0 with paper)
    lead_ms: float = DEFAULT_LEAD_MS

    def __post_init__(self) -> None:
        if self.paper:
            # the paper has no lead and no motion: the defaults become 0 and still (so to_dict()
            # records what is used); any other lead with paper is refused by validate()
            if self.lead_ms == DEFAULT_LEAD_MS:
                object.__setattr__(self, "lead_ms", 0.0)
            object.__setattr__(self, "still", True)

    @property
    def moving(self) -> bool:
        """Whether the motion stage runs (not ``still``, and not the paper mode)."""
        return not (self.still or self.paper)

    def validate(self) -> AnimationParams:
        """Raise :class:`UsageError` for any value out of range; returns self."""
        if not (MIN_FPS <= self.fps <= MAX_FPS):
            raise RangeError("fps", self.fps, f"{MIN_FPS:g}-{MAX_FPS:g}")
        if self.interp not in fap.INTERPOLATORS:
            raise UsageError(
                f"unknown interpolation {self.interp!r}; choose one of: "
                + ", ".join(fap.INTERPOLATORS.names())
            )
        for name in ("beta0", "beta0_if", "beta0_fi"):
            v = getattr(self, name)
            if not (0.0 < v < 1.0):
                raise RangeError(name, v, "a number between 0 and 1, both excluded")
        if not (0.0 <= self.alpha < 0.5):
            raise RangeError("alpha", self.alpha, "0-0.5, 0.5 excluded")
        lead = self.lead_ms
        if not (isinstance(lead, int | float) and 0.0 <= lead <= MAX_LEAD_MS):
            raise RangeError("lead_ms", lead, f"0-{MAX_LEAD_MS:g}")
        if self.paper and lead != 0.0:
            raise OptionError(f"{{paper}} has no visual lead; drop {{lead_ms}} {lead:g}")
        name, level = motion.parse_expression(self.expression)
        if self.paper and name != "neutral" and level > 0:
            shown = str(self.expression).replace("{", "{{").replace("}", "}}")
            raise OptionError(f"{{paper}} has no expressions; drop {{expression}} {shown}")
        return self

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_mapping(cls, values: Mapping, **overrides) -> AnimationParams:
        """Parameters from any mapping with (some of) the field names; other keys are ignored.

        ``overrides`` win over ``values``; missing fields keep their defaults.

        >>> AnimationParams.from_mapping({"fps": 30, "alpha": 0.2, "text": "x"}).fps
        30.0
        """
        merged = {**values, **overrides}
        kw = {f.name: merged[f.name] for f in fields(cls) if merged.get(f.name) is not None}
        for name in ("fps", "beta0", "beta0_if", "beta0_fi", "alpha", "lead_ms"):
            if name in kw:
                kw[name] = float(kw[name])
        if "paper" in kw:
            kw["paper"] = bool(kw["paper"])
        return cls(**kw)


@dataclass(frozen=True, eq=False)
class Animation:
    """A spoken utterance and the face animation that goes with it."""

    speech: Speech
    keyframes: tuple[Keyframe, ...]
    track: FapTrack
    params: AnimationParams = field(default_factory=AnimationParams)
    #: the motion stage's nods, brow raises, gaze shifts, blinks and expression spans
    gestures: tuple[Gesture, ...] = ()
    #: the keyframes the track interpolates (:func:`track_keyframes`): ``keyframes`` themselves
    #: in paper mode, else led and with closure/contact holds; () means ``keyframes``
    track_keyframes: tuple[Keyframe, ...] = ()
    #: the side view's jaw, lips, tongue and velum on the track's frames (None for a .fap input)
    articulators: ArticulatorTrack | None = None

    @property
    def visual_keyframes(self) -> tuple[Keyframe, ...]:
        """The keyframes as the face shows them (TextGrid viseme tier, plot markers)."""
        return self.track_keyframes or self.keyframes


def engine_names() -> tuple[str, ...]:
    """Names of the registered speech engines."""
    return speech.ENGINES.names()


def engine_capabilities(name: str) -> speech.Capabilities:
    """What the engine called ``name`` declares: ``makes_audio``, ``needs_text``,
    ``reads_files`` / ``server_safe``; :class:`UsageError` for an unknown name."""
    return speech.capabilities(name)


def server_engines() -> tuple[str, ...]:
    """Engines that may be offered to remote clients (they read no files by path)."""
    return tuple(n for n in engine_names() if engine_capabilities(n).server_safe)


def interpolator_names() -> tuple[str, ...]:
    """Names of the keyframe interpolators."""
    return fap.INTERPOLATORS.names()


DEFAULT_ENGINE: str = speech.DEFAULT_ENGINE


def syllables(text_in: str | None = None, *, pinyin: str | None = None) -> tuple[Syllable, ...]:
    """Chinese text (or pinyin with tone digits) -> syllables.

    Parameters
    ----------
    text_in : str, optional
        Chinese text, simplified or traditional, up to ``ttvs.text.MAX_TEXT_CHARS`` (100,000)
        characters; digits, dates and numbered signs are read, Latin letters and emoji skipped
        with a warning.
    pinyin : str, optional
        Instead of ``text_in``: pinyin with tone digits (``"ni3 hao3, lv4 se4"``; tone 5 or
        none = neutral; punctuation between syllables makes a pause).

    Returns
    -------
    tuple of Syllable
        One per syllable, with ``pinyin`` (dictionary tone), ``initial``, ``final``, ``tone``
        and the ``break_after`` strength.

    Raises
    ------
    InputError
        Empty text, no Chinese, unknown pinyin. :class:`UsageError` for both or neither input.

    Examples
    --------
    >>> [s.pinyin for s in syllables("银行行长")]
    ['yin2', 'hang2', 'hang2', 'zhang3']
    """
    if text_in is not None and pinyin is not None:
        raise UsageError("give either TEXT or --pinyin, not both")
    if pinyin is not None:
        return text.parse_pinyin(pinyin)
    if text_in is None:
        raise UsageError("give the text to speak (or pinyin)")
    return text.analyze(text_in)


def pinyin_line(line: str, *, marks: bool = False) -> str:
    """The pinyin of one line of text, as ``ttvs pinyin`` prints it (``marks``: nǐ hǎo)."""
    return text.format_pinyin(text.analyze(line), marks=marks)


def tone_marks(pinyin: str) -> str:
    """``"lv4"`` -> ``"lǜ"`` (for display)."""
    return text.tone_marks(pinyin)


def per_char_pinyin(line: str, *, marks: bool = False) -> list[str]:
    """One token per non-space character: pinyin for hanzi, the character otherwise."""
    tokens = text.per_char_pinyin(line)
    if not marks:
        return tokens
    return [text.tone_marks(t) if t[:-1].isalpha() and t[-1:].isdigit() else t for t in tokens]


def speak(
    text_in: str | None = None,
    *,
    pinyin: str | None = None,
    engine: str = DEFAULT_ENGINE,
    options: SpeechOptions | None = None,
) -> Speech:
    """Text (or pinyin) -> audio and timeline with the named speech engine.

    With an engine that does not need text (``aligned``) and no text, the alignment file's own
    syllables are used.

    Parameters
    ----------
    text_in, pinyin : str, optional
        As :func:`syllables`; the text may hold expression tags (``[joy]...[/joy]``), which are
        not spoken.
    engine : str
        ``fastspeech2`` (the neural voice, 24 kHz; non-commercial licence), ``espeak``
        (eSpeak NG, 22.05 kHz), ``silent`` (timing only, no audio) or ``aligned`` (your
        recording: ``options.audio_path``, optionally ``options.alignment_path``);
        :func:`engine_names` lists them.
    options : SpeechOptions, optional
        ``rate``, ``pitch``, ``energy`` (scales, 0.25-4, > 1 faster / higher / louder) and the
        ``aligned`` engine's files.

    Returns
    -------
    Speech
        ``timeline`` (syllables and contiguous timed phones, seconds), ``audio`` (float32
        mono, shape ``(n_samples,)``, or None for ``silent``) and ``sample_rate`` (Hz).
    """
    options = options or SpeechOptions()
    marks: tuple[motion.Mark, ...] = ()
    clean = text_in
    if text_in is not None and pinyin is None:
        clean, marks = motion.strip_markup(text_in)
    if not engine_capabilities(engine).needs_text and text_in is None and pinyin is None:
        sylls: tuple[Syllable, ...] = ()
    else:
        sylls = syllables(clean, pinyin=pinyin)
    sp = speech.synthesize(sylls, engine=engine, options=options)
    if clean is not None and pinyin is None and sp.timeline.syllables:
        sp = replace(sp, marks=_text_marks(clean, marks, sp.timeline.syllables))
    return sp


def _count_syllables(text_part: str) -> int:
    if not text_part.strip():
        return 0
    try:
        return len(text.analyze(text_part))
    except InputError:  # punctuation or Latin only: no syllables
        return 0


def _text_marks(
    clean: str, marks: tuple[motion.Mark, ...], sylls: tuple[Syllable, ...]
) -> TextMarks:
    """Questions, exclamations and markup spans of ``clean`` as syllable indices of ``sylls``.

    Character offsets are mapped by analysing the text before each tag: the syllable count of
    the prefix is the index of the first syllable after it (the normalizer may expand digits, so
    characters and syllables are not one to one).
    """
    n = len(sylls)
    spans = []
    for m in marks:
        first = min(_count_syllables(clean[: m.start]), n - 1)
        last = min(_count_syllables(clean[: m.end]), n) - 1
        if last >= first:
            spans.append(ExpressionSpan(m.expression, m.intensity, first, last))
    ends = [i for i, s in enumerate(sylls) if s.break_after >= 3] or [n - 1]
    if ends[-1] != n - 1:
        ends.append(n - 1)
    kinds = motion.sentence_kinds(clean)
    if len(kinds) != len(ends):  # the front end split sentences differently: trust the last one
        kinds, ends = kinds[-1:], ends[-1:]
    return TextMarks(
        expressions=tuple(spans),
        question_ends=tuple(e for e, k in zip(ends, kinds, strict=False) if k == "question"),
        exclamation_ends=tuple(e for e, k in zip(ends, kinds, strict=False) if k == "exclamation"),
    )


def animate(sp: Speech, params: AnimationParams | None = None) -> Animation:
    """Speech -> keyframes -> coarticulated keyframes -> FAP track at ``params.fps``.

    Parameters
    ----------
    sp : Speech
        From :func:`speak`.
    params : AnimationParams, optional
        fps (1-240), interpolation, beta0s, alpha, profile, blinks, motion, ``paper`` and
        ``lead_ms``; checked (:class:`UsageError` out of range).

    Returns
    -------
    Animation
        ``track`` (:class:`FapTrack`: ``values`` float, shape ``(n_frames, 68)``, FAP k in
        column k - 1, FAP units; ``mask`` which FAPs are animated; ``fps``), ``keyframes``
        (after coarticulation, at the engine's timing), ``gestures`` (nods, blinks, ...),
        ``articulators`` (the side view's track) and the ``speech`` itself. Write it with
        :func:`write_outputs` or :func:`write_video`.
    """
    params = (params or AnimationParams()).validate()
    table = viseme.load_visemes(params.profile)
    raw = viseme.keyframes(sp.timeline, table)
    # the improved mode also keeps the contacts' FAPs (f's lower lip) out of formula 5's pull
    keep = None if params.paper else {**fap.timing_rules().keep(), **_SPEC_KEEP}
    kfs = fap.coarticulate(raw, params.alpha, keep=keep)
    timed = track_keyframes(kfs, sp.timeline, params)
    track, gestures = _track(timed, sp.timeline.duration_s, params, sp)
    arts = articulator_track(timed, sp.timeline, track.n_frames, params)
    return Animation(sp, kfs, track, params, gestures, timed, arts)


def articulator_track(
    timed: tuple[Keyframe, ...], timeline: Timeline, n_frames: int, params: AnimationParams
) -> ArticulatorTrack:
    """The side view's articulators on the FAP track's frames, with the FAP interpolator.

    ``timed`` are the track's keyframes (:func:`track_keyframes`); the articulation stage maps
    them to targets and gets back :func:`ttvs.fap.frame_weights` of its keyframes, so the lips
    close on exactly the FAP track's closed frames.
    """
    plan = articulation.plan(timed, timeline, params.alpha)
    kw = dict(kind=params.interp, beta0=params.beta0, beta0_if=params.beta0_if,
              beta0_fi=params.beta0_fi)  # fmt: skip

    def weights(times, parts):
        if len(times) == 0:
            return np.zeros(n_frames, dtype=np.intp), np.zeros(n_frames)
        return fap.frame_weights(times, parts, n_frames, params.fps, **kw)

    return articulation.track(
        plan,
        weights(plan.lip_times_s, plan.lip_parts),
        weights(plan.lingual_times_s, plan.lingual_parts),
        params.fps,
    )


#: Formula 5's exemptions of the spec (section 6), in every mode.
_SPEC_KEEP = {"I_bpm": fap.BILABIAL_FIXED_FAPS}


def track_keyframes(
    kfs: tuple[Keyframe, ...], timeline: Timeline, params: AnimationParams
) -> tuple[Keyframe, ...]:
    """The keyframes the track interpolates: ``kfs`` themselves with ``paper``, else retimed.

    ``kfs`` (what the timeline JSON stores) stay at the engine's timing; the improved mode's lead
    and holds depend on the frame rate, so they are applied here, when the track is made.
    """
    if params.paper:
        return kfs
    return fap.visual_timing(kfs, timeline, params.fps, lead_ms=params.lead_ms)


def _track(
    timed, duration_s: float, params: AnimationParams, sp: Speech | None = None
) -> tuple[FapTrack, tuple[Gesture, ...]]:
    """Viseme track of the keyframes ``timed`` (:func:`track_keyframes`) + motion layers (unless
    still) + blinks; and the motion's gestures."""
    track = fap.interpolate(
        timed,
        duration_s,
        params.fps,
        kind=params.interp,
        beta0=params.beta0,
        beta0_if=params.beta0_if,
        beta0_fi=params.beta0_fi,
    )
    if not params.moving or sp is None or not sp.timeline.syllables:
        tags = sp.marks.expressions if sp is not None and sp.marks is not None else ()
        if tags:  # said, not dropped silently (--expression is refused in these modes)
            mode = "--paper" if params.paper else "--still"
            _LOGGER.warning(
                "the text's %d expression tag(s) are ignored: %s animates without expressions",
                len(tags), mode,
            )  # fmt: skip
        if params.blink:
            track = fap.add_blinks(track, seed=params.seed)
        return track, ()
    layer = motion.build(
        sp.timeline,
        track.n_frames,
        track.fps,
        seed=params.seed,
        audio=sp.audio,
        sample_rate=sp.sample_rate,
        expression=motion.parse_expression(params.expression),
        marks=sp.marks,
        blink=params.blink,
    )
    track = FapTrack(
        fps=track.fps,
        values=motion.compose(track.values, layer.values),
        mask=track.mask | layer.mask,
        name=track.name,
    )
    if params.blink:
        track = fap.add_blinks(track, seed=params.seed, events=layer.blinks)
        track = FapTrack(track.fps, motion.compose(track.values, 0.0), track.mask, track.name)
    return track, layer.gestures


def viseme_table(profile: str | None = None) -> Mapping[str, np.ndarray]:
    """The 26 viseme vectors (28 FAPs each, :data:`VISEME_FAPS` order), with a profile applied."""
    return viseme.load_visemes(profile)


# --- outputs -------------------------------------------------------------------------------


def export_input(
    anim: Animation, *, name: str | None = None, sound_file: str | Path | None = None
) -> export.ExportInput:
    """The one record every exporter writes from (:class:`ttvs.export.ExportInput`)."""
    sp = anim.speech
    return export.ExportInput(
        track=anim.track,
        timeline=sp.timeline,
        keyframes=tuple(anim.keyframes),
        visual_keyframes=tuple(anim.visual_keyframes),
        fps=anim.params.fps,
        params=anim.params.to_dict(),
        gestures=tuple(anim.gestures),
        audio=sp.audio,
        sample_rate=sp.sample_rate,
        name=name,
        sound_file=None if sound_file is None else str(sound_file),
        articulators=anim.articulators,
    )


def output_formats() -> dict[str, str]:
    """The side outputs :func:`write_outputs` takes: keyword (CLI flag without ``--``) -> help."""
    return {dest: e.help for dest, e in export.by_dest().items()}


def write_outputs(
    anim: Animation,
    *,
    fap: str | Path | None = None,
    visemes: str | Path | None = None,
    textgrid: str | Path | None = None,
    csv: str | Path | None = None,
    plot: str | Path | None = None,
    sound_file: str | Path | None = None,
    **more: str | Path | None,
) -> None:
    """Write whichever registered outputs are asked for, each through its exporter.

    Keywords are the exporters' ``dest`` names (:func:`output_formats`): ``fap``, ``visemes``
    (timeline JSON), ``textgrid``, ``csv``, ``plot``, ``arkit``, ``ovr``, ``rhubarb``, ``azure``,
    and any format registered later. ``sound_file`` is the audio named in formats that record it
    (Rhubarb). Two of them naming one file, or an unknown keyword, is a :class:`UsageError`
    (before anything is written); so is an output the animation lacks the data for.
    """
    paths = {"fap": fap, "visemes": visemes, "textgrid": textgrid, "csv": csv, "plot": plot}
    paths.update(more)
    rec = check_outputs(anim, sound_file=sound_file, **paths)
    exporters = export.by_dest()
    for dest, path in paths.items():
        if path:
            exporters[dest].write(path, rec)


def check_output_paths(**paths: str | Path | None) -> None:
    """:class:`UsageError` for an output path its format cannot write (Rhubarb: .json or .tsv);
    needs no animation, so callers refuse before synthesis."""
    exporters = export.by_dest()
    for dest, path in paths.items():
        if path and dest in exporters:
            exporters[dest].check_path(path)


def check_outputs(
    anim: Animation, *, sound_file: str | Path | None = None, **paths: str | Path | None
) -> export.ExportInput:
    """Refuse, before anything is written, the outputs :func:`write_outputs` could not write.

    An unknown keyword, two outputs naming one file, or an output whose format needs what the
    animation lacks (phones, keyframes, audio) is a :class:`UsageError`. Returns the record.
    """
    exporters = export.by_dest()
    unknown = sorted(set(paths) - set(exporters))
    if unknown:
        raise UsageError(
            f"unknown output {unknown[0]!r}; choose from: {', '.join(sorted(exporters))}"
        )
    wanted = {k: v for k, v in paths.items() if v}
    check_output_paths(**wanted)
    check_distinct({f"--{k}": v for k, v in wanted.items()})
    rec = export_input(anim, sound_file=sound_file)
    for dest in wanted:
        exporters[dest].check(rec)
    return rec


def download_formats() -> dict[str, tuple[str, str, str]]:
    """Every registered format a web client may download: result URL extension
    (``"TextGrid"``, ``"arkit.csv"``) -> ``(media type, button label, title)``."""
    out = {}
    for ext, e in export.web_formats().items():
        media = "text/tab-separated-values; charset=utf-8" if ext.endswith(".tsv") else e.media_type
        label = e.label or e.name
        if len(e.web_exts) > 1:  # one format, several files: tell them apart by extension
            label = f"{label} {ext.rsplit('.', 1)[-1].upper()}"
        out[ext] = (media, label, e.help)
    return out


def write_download(anim: Animation, ext: str, path: str | Path, *, name: str = "ttvs") -> None:
    """Write the result file ``ext`` (a key of :func:`download_formats`) of ``anim`` at ``path``.

    ``path`` must end in one of the format's suffixes (the writer may choose by it, as Rhubarb's
    JSON or TSV). Raises :class:`UsageError` for an unknown ``ext`` or missing data.
    """
    formats = export.web_formats()
    if ext not in formats:
        raise UsageError(f"unknown result type {ext!r}; choose one of: {', '.join(formats)}")
    e = formats[ext]
    rec = export_input(anim, name=name)
    e.check(rec)
    e.write(path, rec)


def timeline_dict(anim: Animation) -> dict:
    """The timeline JSON document (as ``ttvs fap --visemes`` writes it) of an animation."""
    return export.timeline_to_dict(
        anim.speech.timeline,
        anim.keyframes,
        fps=anim.params.fps,
        params=anim.params.to_dict(),
        gestures=anim.gestures,
    )


def read_fap(path: str | Path) -> FapTrack:
    """An MPEG-4 ``.fap`` text stream (ours, Xface's, Crystal TTVS's, Greta's) as a FapTrack."""
    return export.read_fap(path)


def load_face(spec: str | Path | None = None) -> Face:
    """The default face (None), a face JSON, or a photo fitted on the fly.

    Parameters
    ----------
    spec : str or Path, optional
        None for the bundled face; a face JSON written by ``ttvs fit``; or a frontal photo
        (JPEG/PNG, up to 40 megapixels), fitted now (needs the ``[fit]`` extra).

    Returns
    -------
    Face
        The mesh over the photo: vertices (photo px), triangles, feature points and FAPUs.

    Raises
    ------
    FaceError
        A missing or unreadable file, or a photo without a face.
    """
    return face.load_face(spec)


def face_dict(face_model: Face) -> dict:
    """JSON-able mesh, deformation matrix, feature points and FAPUs for a browser renderer.

    Also ``framings`` (name -> ``[x, y, side]``, the square of the photo each framing shows, as
    the video renderer crops it), ``default_framing`` and ``roll_deg`` (the head's roll: the
    matrix already moves the mesh along the face's own axes). ``mouth`` is the renderer's mouth
    model (data/render/mouth.toml) with this face's sampled colours (``mouth["face"]``: sclera,
    lip), so the page draws the same interior; ``head`` the head rig (weights and depths per
    vertex, pivot) of the head turn (FAPs 48-50); ``eyes`` the irises turned by the gaze
    (FAPs 23-26, :func:`ttvs.render.eyes_document`).
    """
    doc = face.deformer(face_model).to_dict()
    doc["mouth"] = render.mouth_document(face_model)
    doc["eyes"] = render.eyes_document(face_model)
    doc["framings"] = {name: list(render.framing_crop(face_model, name)) for name in FRAMINGS}
    doc["default_framing"] = DEFAULT_FRAMING
    doc["roll_deg"] = round(float(np.degrees(face_model.roll_rad)), 4)
    doc["head"] = face.head_rig(face_model).to_dict()
    return doc


def fit_face(
    photo: str | Path,
    output: str | Path,
    *,
    points: str | Path | None = None,
    preview: str | Path | None = None,
) -> Face:
    """Fit the mesh to ``photo`` (detector, or hand-placed ``points``) and save the face JSON.

    An output naming the photo, the points file or the other output is a :class:`UsageError`.
    """
    check_distinct({"output": output, "preview": preview}, {"photo": photo, "points": points})
    fitted = face.fit(photo, points)
    face.save_face(fitted, output)
    if preview:
        face.draw_mesh(fitted, preview)
    return fitted


def _check_size(size: int) -> None:
    if not (MIN_SIZE <= size <= MAX_SIZE):
        raise RangeError("size", size, f"{MIN_SIZE}-{MAX_SIZE}")


#: How much of the photo a video shows (``portrait`` is the default; see ttvs.render.framing).
FRAMINGS: tuple[str, ...] = render.FRAMINGS
DEFAULT_FRAMING: str = render.DEFAULT_FRAMING
#: The learner's sheets show the mouth close up unless told otherwise.
SHEET_FRAMING = "mouth"


def check_framing(framing: str) -> str:
    """``framing`` if it is one of :data:`FRAMINGS`, else :class:`UsageError`."""
    if framing not in FRAMINGS:
        raise UsageError(f"unknown framing {framing!r}; choose one of: {', '.join(FRAMINGS)}")
    return framing


def framing_crop(face_model: Face, framing: str = DEFAULT_FRAMING) -> tuple[int, int, int]:
    """The square ``(x, y, side)`` of the photo, in photo pixels, that ``framing`` shows."""
    return render.framing_crop(face_model, check_framing(framing))


def frames(
    track: FapTrack, face_model: Face, *, size: int = 512, framing: str = DEFAULT_FRAMING
) -> Iterator[np.ndarray]:
    """FAP track -> RGB frames, uint8 ``(size, size, 3)``, one per track frame.

    Parameters
    ----------
    track : FapTrack
        ``anim.track``, or one read by :func:`read_fap`.
    face_model : Face
        From :func:`load_face`.
    size : int
        Frame side in px, 64-2048.
    framing : str
        ``portrait`` (head and shoulders), ``photo`` (the whole photo) or ``mouth`` (the lower
        face, head kept still). For the side view or both views: :func:`view_frames`.

    Yields
    ------
    ndarray, uint8, shape (size, size, 3)
        RGB, lazily: a long track is never held in memory.
    """
    _check_size(size)
    deformer = face.deformer(face_model)
    # the lip-reader's close-up keeps the head still: the crop would cut through the turning
    # head and its edges would smear, and a steady mouth is what a lip-reader wants
    turning = track.mask[47:50].any() and framing != "mouth"
    head = face.head_rig(face_model) if turning else None
    renderer = render.Renderer(
        face_model, size=size, crop=framing_crop(face_model, framing), head=head
    )
    for values in track.values:
        yield renderer.frame(deformer(values), values)


#: GIF frame delays are whole centiseconds: above this rate players slow the animation down.
MAX_GIF_FPS = 50.0


def check_video_output(
    path: str | Path, *, fps: float | None = None, size: int | None = None
) -> None:
    """Fail early (before any synthesis) on an unsupported or unwritable video path.

    ``fps`` and ``size``, when given, are checked against the format's and ttvs's limits.
    """
    if size is not None:
        _check_size(size)
    try:
        fmt = export.video_format(path)
    except OutputError as exc:  # an unsupported extension is a usage error, like --fps 0
        raise UsageError(str(exc)) from None
    if fmt == "gif" and fps is not None and fps > MAX_GIF_FPS:
        raise UsageError(f"fps={fps:g} is too high for a GIF (at most {MAX_GIF_FPS:g}); use .mp4")
    if fmt == "png":
        folder = Path(path)
        if not folder.is_dir():
            export.check_writable(folder.parent / ".ttvs-frames-probe")
    else:
        export.check_writable(path)


#: What a video shows: the face, the side view (render/side.py), or both side by side.
VIEWS: tuple[str, ...] = ("front", "side", "both")


def check_view(view: str, anim: Animation | None = None) -> str:
    """``view`` if it is one of :data:`VIEWS` (and ``anim`` has articulators for it)."""
    if view not in VIEWS:
        raise UsageError(f"unknown view {view!r}; choose one of: {', '.join(VIEWS)}")
    if view != "front" and anim is not None and anim.articulators is None:
        raise UsageError(f"--view {view} needs a timeline (text or a timeline .json), not a .fap")
    return view


def view_frames(
    anim: Animation,
    face_model: Face,
    *,
    size: int = 512,
    framing: str = DEFAULT_FRAMING,
    view: str = "front",
) -> Iterator[np.ndarray]:
    """The frames of ``anim`` as ``view`` shows them, one per track frame.

    ``front``: the face, uint8 ``(size, size, 3)``; ``side``: the midsagittal drawing, same size;
    ``both``: face and side view of the same instant side by side, ``(size, 2 * size, 3)``.
    """
    check_view(view, anim)
    if view == "front":
        yield from frames(anim.track, face_model, size=size, framing=framing)
        return
    _check_size(size)
    side = render.side_frames(anim.articulators.values, size)
    if view == "side":
        yield from side
        return
    for front, back in zip(frames(anim.track, face_model, size=size, framing=framing), side,
                           strict=True):  # fmt: skip
        yield np.concatenate([front, back], axis=1)


def write_video(
    anim: Animation,
    face_model: Face,
    path: str | Path,
    *,
    size: int = 512,
    progress: bool = True,
    framing: str = DEFAULT_FRAMING,
    view: str = "front",
) -> None:
    """Render ``anim`` on ``face_model`` and write the video (with the speech audio, if any).

    ``view``: ``front`` (the face), ``side`` (the midsagittal drawing) or ``both`` (side by side,
    the frame twice as wide as high).
    """
    _check_size(size)
    check_framing(framing)
    check_view(view, anim)
    sp = anim.speech
    export.write_video(
        path,
        view_frames(anim, face_model, size=size, framing=framing, view=view),
        fps=anim.track.fps,
        n_frames=anim.track.n_frames,
        audio=sp.audio,
        sample_rate=sp.sample_rate,
        progress=progress,
    )
    VideoWarmup._done = True  # everything is loaded now


class VideoWarmup:
    """Loads what a video needs on a second thread while the caller synthesizes the speech.

    A new process pays about 0.6-0.9 s of CPU before its first frame: PyAV, SciPy's sparse
    matrices (the deformer), numba and its cached kernels, the renderer's tables. None of it
    depends on the speech, so :func:`say` (and ``ttvs say``) start it here first; the speech
    engine's model calls release the GIL, so the two overlap on a second core. The thread
    renders one throw-away face frame (an open mouth, turned head, half-closed lids) with its
    own renderer and converts it, so every kernel a video uses is loaded; the real frames are
    computed as without it (the same bytes). In a process that has already written a video it
    does nothing. :meth:`wait` joins it; its errors are ignored (the real call raises them where
    they belong).
    """

    _done = False  #: set once a warm-up or a video has loaded everything in this process

    def __init__(self, face_model: Face, *, size: int, framing: str, view: str) -> None:
        self._thread = None
        if VideoWarmup._done or not (MIN_SIZE <= size <= MAX_SIZE):
            return
        import threading

        args = (face_model, size, framing)
        self._thread = threading.Thread(
            target=self._run, args=args, name="ttvs-warmup", daemon=True
        )
        self._thread.start()

    @staticmethod
    def _run(face_model: Face, size: int, framing: str) -> None:
        try:
            import av  # noqa: F401

            from ttvs.export import video as video_mod  # PyAV with it

            f = np.zeros(N_FAPS)
            f[VISEME_COLUMNS] = viseme.load_visemes()["F_a"]
            f[47:50] = (3000.0, 3000.0, 1000.0)  # FAPs 48-50: a turned head (1e-5 rad)
            f[18:22] = 300.0  # FAPs 19-22: lids half closed
            mask = np.zeros(N_FAPS, dtype=bool)
            mask[47:50] = True
            track = FapTrack(fps=25.0, values=f[None], mask=mask)
            even = size // 2 * 2
            for frame in frames(track, face_model, size=size, framing=framing):
                video_mod.rgb_to_yuv420p(np.ascontiguousarray(frame[:even, :even]))
            VideoWarmup._done = True
        except Exception as exc:  # noqa: BLE001 - only a head start; the real call reports
            _LOGGER.debug("video warm-up failed: %s", exc)

    def wait(self) -> None:
        """Until the thread has finished (at once without one)."""
        if self._thread is not None:
            self._thread.join()
            self._thread = None


def say(
    text_in: str | None = None,
    output: str | Path = "out.mp4",
    *,
    pinyin: str | None = None,
    engine: str = DEFAULT_ENGINE,
    options: SpeechOptions | None = None,
    params: AnimationParams | None = None,
    face: str | Path | Face | None = None,
    size: int = 512,
    progress: bool = False,
    framing: str = DEFAULT_FRAMING,
    view: str = "front",
) -> Animation:
    """Text -> speech -> animation -> video at ``output`` (.mp4, .webm, .gif or a PNG folder/).

    What ``ttvs say`` does. Returns the :class:`Animation`, so its track and timeline can be
    written too (:func:`write_outputs`). An ``output`` naming one of the inputs is a
    :class:`UsageError`; the file appears whole or not at all.

    Parameters
    ----------
    text_in, pinyin, engine, options
        As :func:`speak`.
    output : str or Path
        ``.mp4`` (H.264 + AAC), ``.webm`` (VP9 + Opus), ``.gif``, or a folder (``frames/``) of
        PNG frames.
    params : AnimationParams, optional
        As :func:`animate` (fps, interpolation, alpha, ``paper``, ...).
    face : str, Path or Face, optional
        As :func:`load_face`; default: the bundled face.
    size : int
        Frame height in px, 64-2048; the frame is square, twice as wide with ``view="both"``.
        MP4 and WebM pad an odd size by 1 px.
    progress : bool
        Show a progress bar on stderr.
    framing : str
        ``portrait`` (head and shoulders, the default), ``photo`` (the whole photo) or
        ``mouth`` (the lower face, head kept still: for lip-reading).
    view : str
        ``front`` (the face), ``side`` (the midsagittal drawing of lips, teeth, tongue, palate
        and velum) or ``both`` side by side at the same instant.

    Examples
    --------
    >>> import ttvs, tempfile, os
    >>> out = os.path.join(tempfile.mkdtemp(), "hi.mp4")
    >>> anim = ttvs.say("你好", out, engine="silent", size=64)
    >>> os.path.getsize(out) > 0, anim.track.fps
    (True, 25.0)
    """
    check_video_output(output)
    check_framing(framing)
    face_model = face if isinstance(face, Face) else load_face(face)
    opts = options or SpeechOptions()
    check_distinct(  # the video may not replace the face, its photo or the recording
        {"output": output},
        {
            "face": None if isinstance(face, Face) else face,
            "photo of the face": face_model.photo,
            "audio": opts.audio_path,
            "alignment": opts.alignment_path,
        },
    )
    warm = VideoWarmup(face_model, size=size, framing=framing, view=view)
    try:
        anim = animate(speak(text_in, pinyin=pinyin, engine=engine, options=options), params)
    finally:
        warm.wait()
    write_video(anim, face_model, output, size=size, progress=progress, framing=framing, view=view)
    return anim


def viseme_images(
    vectors: list[np.ndarray], face_model: Face, *, size: int = 256, framing: str = SHEET_FRAMING
) -> list[np.ndarray]:
    """Each 28-FAP viseme vector rendered on the face (by default the lower face, ``mouth``)."""
    deformer = face.deformer(face_model)
    renderer = render.Renderer(face_model, size=size, crop=framing_crop(face_model, framing))
    images = []
    for vec in vectors:
        values = np.zeros(68)
        values[VISEME_COLUMNS] = vec
        images.append(renderer.frame(deformer(values), values))
    return images


def write_viseme_sheet(
    path: str | Path,
    table: Mapping[str, np.ndarray],
    face_model: Face,
    *,
    size: int = 256,
    framing: str = SHEET_FRAMING,
) -> None:
    """A labelled contact sheet of the visemes rendered on the face."""
    images = viseme_images(list(table.values()), face_model, size=size, framing=framing)
    export.write_sheet(path, images, list(table), title="ttvs: the 26 Mandarin visemes")


def write_text_sheet(
    path: str | Path,
    anim: Animation,
    face_model: Face,
    *,
    size: int = 256,
    columns: int = 8,
    framing: str = SHEET_FRAMING,
    view: str = "front",
) -> None:
    """The mouth shapes of an utterance, one labelled cell per keyframe (rests left out).

    Each cell shows the keyframe's coarticulated target, labelled ``pinyin viseme``: what a
    learner should see for every syllable. ``view="side"`` draws the midsagittal target instead
    (plus a cell per offglide / nasal coda: an versus ang), ``both`` the two side by side.
    """
    check_view(view)
    if view != "front":
        _write_side_sheet(path, anim, face_model, size=size, columns=columns, framing=framing,
                          view=view)  # fmt: skip
        return
    kfs = [k for k in anim.keyframes if k.part != "rest"]
    if not kfs:
        raise InputError("the text has no visible mouth shapes")
    sylls = anim.speech.timeline.syllables
    labels = [
        f"{sylls[k.syllable].text} {sylls[k.syllable].pinyin} {k.viseme}"
        if k.syllable is not None
        else k.viseme
        for k in kfs
    ]
    images = viseme_images([k.faps for k in kfs], face_model, size=size, framing=framing)
    pinyin = " ".join(s.pinyin for s in sylls)
    export.write_sheet(path, images, labels, columns=columns, title=f"ttvs: {pinyin}")


def _write_side_sheet(path, anim, face_model, *, size, columns, framing, view) -> None:
    tl = anim.speech.timeline
    kfs = anim.keyframes
    plan = articulation.plan(kfs, tl, anim.params.alpha)
    rows = [j for j, n in enumerate(plan.lingual_source) if kfs[n].part != "rest"]
    if not rows:
        raise InputError("the text has no visible mouth shapes")
    side = render.side_frames(plan.lingual_values[rows], size, labels=size >= 384)
    labels = []
    for j in rows:
        k = kfs[plan.lingual_source[j]]
        syl = tl.syllables[k.syllable]
        coda = plan.lingual_coda[j]
        what = "-" + coda.removeprefix("coda_") if coda else k.viseme
        # (typed as pinyin, the syllable's text is its pinyin: named once)
        name = syl.pinyin if syl.text == syl.pinyin else f"{syl.text} {syl.pinyin}"
        labels.append(f"{name} {what}")
    images = list(side)
    if view == "both":
        fronts = viseme_images([kfs[plan.lingual_source[j]].faps for j in rows], face_model,
                               size=size, framing=framing)  # fmt: skip
        images = [np.concatenate([f, s], axis=1) for f, s in zip(fronts, images, strict=True)]
        columns = max(1, columns // 2)
    pinyin = " ".join(s.pinyin for s in tl.syllables)
    title = "front and side view" if view == "both" else "side view"
    export.write_sheet(path, images, labels, columns=columns, title=f"ttvs {title}: {pinyin}")


def _file_params(raw: Mapping, path: Path) -> dict:
    """The ``params`` of a timeline JSON, each checked against the type of its
    :class:`AnimationParams` field (a number, a bool, a string); unknown keys and ``profile``
    (a path on the writer's machine) are dropped.

    Raises
    ------
    DataFileError
        Naming the key, for a value of the wrong type or a number out of any sane range.
    """
    defaults = AnimationParams()
    out = {}
    for f in fields(AnimationParams):
        if f.name == "profile" or raw.get(f.name) is None:
            continue
        value, default = raw[f.name], getattr(defaults, f.name)
        where = f"params.{f.name}"
        if isinstance(default, bool):
            ok = isinstance(value, bool)
            want = "true or false"
        elif isinstance(default, int | float):
            ok = isinstance(value, int | float) and not isinstance(value, bool)
            ok = ok and abs(value) < 2**63 and (isinstance(value, int) or np.isfinite(value))
            if isinstance(default, int) and not isinstance(value, int):
                ok = ok and float(value).is_integer()
            want = "a number"
        elif isinstance(default, str):
            ok = isinstance(value, str)
            want = "a string"
        else:
            ok, want = True, ""
        if not ok:
            shown = repr(value) if len(repr(value)) <= 40 else repr(value)[:37] + "..."
            raise DataFileError(path, f"must be {want}, not {shown}", where)
        out[f.name] = (
            int(value) if isinstance(default, int) and not isinstance(default, bool) else value
        )
    return out


def animation_from_file(
    path: str | Path,
    *,
    fps: float | None = None,
    interp: str | None = None,
    blink: bool = True,
    audio: str | Path | None = None,
    paper: bool | None = None,
    lead_ms: float | None = None,
    still: bool | None = None,
    expression: str | None = None,
    seed: int | None = None,
    align: bool = False,
) -> Animation:
    """An existing animation: a timeline JSON (re-interpolated) or an MPEG-4 ``.fap`` stream.

    ``align`` (a timeline JSON and ``audio`` only): ``audio`` is a recording of the timeline's
    text; its syllables are aligned to it automatically and animated anew with the file's
    params (the file's own times and keyframes are not used).

    A timeline JSON is animated with the ``params`` it records (``interp``, ``paper``,
    ``lead_ms``, ``still``, ``expression``, ``seed``, ...) and gets its motion (head, brows, gaze,
    expression) rebuilt from its syllables (and ``audio``); the arguments override the file's
    values when given. A value of the wrong type in the file is a :class:`DataFileError` naming
    the key. A ``.fap`` stream is played as it is.
    """
    path = Path(path)
    if path.suffix.lower() not in (".fap", ".json"):
        raise UsageError(
            f"{str(path)!r}: expected a timeline .json (from ttvs fap/speak --visemes) or an "
            "MPEG-4 .fap file"
        )
    if align and (audio is None or path.suffix.lower() != ".json"):
        raise UsageError("--align re-times a timeline .json to a recording: give --audio REC")
    samples, sr = (None, None) if audio is None else export.read_audio(audio)
    if path.suffix.lower() == ".fap":
        track = export.read_fap(path)
        if fps is not None and abs(fps - track.fps) > 1e-9:
            _LOGGER.warning("%s is at %g fps; --fps is ignored for .fap input", path, track.fps)
        if paper is not None or lead_ms is not None:
            _LOGGER.warning("%s is a finished track; --paper and --lead-ms are ignored", path)
        duration_s = track.duration_s
        params = AnimationParams(fps=track.fps, blink=False).validate()
        kfs = timed = ()
        gestures: tuple[Gesture, ...] = ()
        arts = None
    else:
        doc = export.read_timeline_json(path)
        kfs = tuple(export.keyframes_from_dict(doc))
        file_params = _file_params(doc.get("params") or {}, path)
        if paper is not None:  # the command line wins; a new mode takes its own default lead
            file_params["paper"] = paper
            file_params.pop("lead_ms", None)
        given = {  # None: the file's own value
            "interp": interp,
            "lead_ms": lead_ms,
            "still": still,
            "expression": expression,
            "seed": seed,
        }
        try:
            params = AnimationParams.from_mapping(
                file_params,
                fps=fps if fps is not None else doc["fps"],
                blink=blink,
                **{k: v for k, v in given.items() if v is not None},
            ).validate()
        except UsageError as exc:
            options = (fps, interp, lead_ms, paper, still, expression, seed)
            if any(v is not None for v in options):
                raise  # may be the option's value
            raise DataFileError(path, str(exc), "params") from None
        duration_s = float(doc["duration_s"])
        timeline = export.timeline_from_dict(doc)
        if align:
            rec = SpeechOptions(audio_path=str(audio))
            return animate(speech.synthesize(timeline.syllables, engine="aligned",
                                             options=rec), params)  # fmt: skip
        timed = track_keyframes(kfs, timeline, params)
        track, gestures = _track(timed, duration_s, params, Speech(timeline, samples, sr))
        arts = articulator_track(timed, timeline, track.n_frames, params)
    if samples is not None:
        duration_s = max(duration_s, timebase.samples_to_seconds(len(samples), sr))
    sp = Speech(Timeline((), (), duration_s, "file"), samples, sr)
    return Animation(sp, kfs, track, params, gestures, timed, arts)


__all__ = [
    "AnimationParams",
    "Animation",
    "DEFAULT_ENGINE",
    "VISEME_FAPS",
    "InputError",
    "syllables",
    "speak",
    "animate",
    "load_face",
    "frames",
    "write_outputs",
    "write_video",
    "say",
]
