"""The ``espeak`` engine: eSpeak NG (PyPI ``espeakng-loader``, through ctypes), voice ``cmn``.

eSpeak is fed *our* pinyin as its own phoneme mnemonics (``[[ts.w'A55N ...]]``, table
``data/speech/espeak_cmn.toml``), one eSpeak word per syllable, so the polyphones ttvs.text
resolved stay right and tone sandhi is ours. The timeline comes from eSpeak's phoneme events
(their sample positions): a syllable's initial is its first phoneme(s) spelling the initial's
mnemonic, the rest up to the next syllable is its final. Each phrase (between boundaries of
strength ``PHRASE`` or more) is one ``espeak_Synth`` call; eSpeak's own clause pause is cut off
and replaced by the pause the boundary asks for. Output: 22050 Hz mono.
"""

from __future__ import annotations

import ctypes
import logging
import struct
import threading
from collections.abc import Sequence
from functools import cache

import numpy as np

from ttvs import resources, timebase
from ttvs.errors import EngineError
from ttvs.speech import sandhi
from ttvs.speech.engine import (
    ENGINES,
    AudioBuffer,
    Capabilities,
    SpanBuilder,
    pause_after,
    pause_table,
)
from ttvs.types import Break, Speech, SpeechOptions, Syllable

log = logging.getLogger(__name__)

SAMPLE_RATE = 22050

_AUDIO_OUTPUT_SYNCHRONOUS = 2
_INITIALIZE_PHONEME_EVENTS = 0x0001
_CHARS_UTF8 = 0x1
_PHONEMES = 0x100  # allow [[ ]] phoneme input
_EVENT_LIST_TERMINATED = 0
_EVENT_WORD = 1
_EVENT_PHONEME = 7
_RATE, _VOLUME, _PITCH = 1, 2, 3
#: eSpeak's rate (words per minute; one word per syllable here) at SpeechOptions.rate 1: eSpeak's
#: default 175 gave 3.4 syllables/s on bench_speech's paragraph; 225 matches the fastspeech2 voice
#: there (41.7 s vs 41.4 s).
_DEFAULT_WPM = 225

#: One eSpeak process state per interpreter: a global lock guards it.
_LOCK = threading.Lock()


#: Function-local statics of eSpeak NG's ``wavegen.c`` (pitch-flutter phase, gain control,
#: cycle counters) that no API call resets: each call went on from where the last one stopped,
#: so the same phonemes gave a few samples more or less (pitch periods) and other bytes.
#: Their initial values (``agc`` starts at 256) are written back before every call.
_WAVEGEN_STATICS = {
    "Flutter_ix": 0,
    "agc": 256,
    "h_switch_sign": 0,
    "cycle_count": 0,
    "amplitude2": 0,
}


def _elf_symbols(path: str) -> dict[str, tuple[int, int]]:
    """``name -> (value, size)`` of an ELF64 little-endian file's ``.symtab`` (locals included).

    The statics above are local symbols (``Flutter_ix.5965``): they are only in ``.symtab``,
    which the wheel's library keeps (it is not stripped). Returns {} for any other file.
    """
    with open(path, "rb") as f:
        b = f.read()
    if b[:6] != b"\x7fELF\x02\x01":
        return {}
    (shoff,) = struct.unpack_from("<Q", b, 0x28)
    shentsize, shnum = struct.unpack_from("<HH", b, 0x3A)
    sections = [struct.unpack_from("<IIQQQQIIQQ", b, shoff + i * shentsize) for i in range(shnum)]
    out: dict[str, tuple[int, int]] = {}
    for _, kind, _, _, offset, size, link, _, _, entsize in sections:
        if kind != 2 or entsize != 24:  # SHT_SYMTAB
            continue
        names_at = sections[link][4]
        for k in range(size // 24):
            name, _, _, _, value, sym_size = struct.unpack_from("<IBBHQQ", b, offset + k * 24)
            end = b.index(b"\0", names_at + name)
            out[b[names_at + name : end].decode("ascii", "replace")] = (value, sym_size)
    return out


def _wavegen_reset(lib: ctypes.CDLL, path: str) -> list[tuple[ctypes.c_int, int]]:
    """The statics of ``_WAVEGEN_STATICS`` in the loaded ``lib`` as ``(c_int view, initial)``.

    The library's load address is the address of an exported function minus its symbol value;
    two exported functions must agree on it and every static must be found, 4 bytes long, or
    [] is returned (another build: its audio then stays as eSpeak makes it).
    """
    try:
        syms = _elf_symbols(path)
    except (OSError, struct.error, ValueError, IndexError):
        return []
    bases = {
        ctypes.cast(getattr(lib, fn), ctypes.c_void_p).value - syms[fn][0]
        for fn in ("espeak_Synth", "espeak_ng_SetRandSeed")
        if fn in syms
    }
    found = {n.split(".")[0]: v for n, v in syms.items() if n.split(".")[0] in _WAVEGEN_STATICS}
    if len(bases) != 1 or set(found) != set(_WAVEGEN_STATICS):
        log.debug("espeak: wavegen statics not found; its audio varies between calls")
        return []
    if any(size != 4 for _, size in found.values()):
        return []
    (base,) = bases
    return [
        (ctypes.c_int.from_address(base + value), _WAVEGEN_STATICS[n])
        for n, (value, _) in found.items()
    ]


class _EventId(ctypes.Union):
    _fields_ = [("number", ctypes.c_int), ("name", ctypes.c_char_p), ("string", ctypes.c_char * 8)]


class _Event(ctypes.Structure):
    _fields_ = [
        ("type", ctypes.c_int),
        ("unique_identifier", ctypes.c_uint),
        ("text_position", ctypes.c_int),
        ("length", ctypes.c_int),
        ("audio_position", ctypes.c_int),
        ("sample", ctypes.c_int),
        ("user_data", ctypes.c_void_p),
        ("id", _EventId),
    ]


_CALLBACK = ctypes.CFUNCTYPE(
    ctypes.c_int, ctypes.POINTER(ctypes.c_short), ctypes.c_int, ctypes.POINTER(_Event)
)


@cache
def phoneme_table() -> dict:
    """``data/speech/espeak_cmn.toml``: tones, initials, finals, zero_initial."""
    return resources.load_toml("speech/espeak_cmn.toml")


def mnemonics(s: Syllable, tone: int) -> tuple[str, str]:
    """eSpeak mnemonics ``(initial, final)`` of a syllable spoken with ``tone``.

    >>> from ttvs.speech.pinyin import syllable
    >>> [mnemonics(syllable(p), int(p[-1])) for p in ("zhuang1", "yu2", "si4")]
    [('ts.', "w'A55N"), ('', "j'y35"), ('s', "'i[51")]
    """
    tab = phoneme_table()
    fin = s.final
    if fin == "-i":
        fin = "-i_retroflex" if s.initial in ("zh", "ch", "sh", "r") else "-i_dental"
    finals = tab["finals"] if s.initial else tab["zero_initial"]
    template = finals.get(fin) or tab["finals"].get(fin) or tab["zero_initial"].get(fin)
    if template is None:
        raise EngineError(f"espeak: no eSpeak spelling for syllable {s.pinyin!r}")
    ini = tab["initials"][s.initial] if s.initial else ""
    return ini, template.replace("{t}", tab["tones"][str(tone)])


#: Longest phrase sent to eSpeak in one call (syllables); eSpeak splits longer clauses on its
#: own (seen: word events repeat beyond about 90 words), so longer phrases are cut at the
#: strongest boundary available and joined without a pause.
MAX_PHRASE = 40


def split_phrases(syllables: Sequence[Syllable], max_len: int = MAX_PHRASE) -> list[range]:
    """Index ranges ending after every boundary of strength PHRASE or more, at most ``max_len``.

    >>> from ttvs.speech.pinyin import syllable
    >>> sy = [syllable("a1", break_after=b) for b in (0, 2, 1, 0, 1, 0, 3)]
    >>> split_phrases(sy), split_phrases(sy, max_len=4)
    ([range(0, 2), range(2, 7)], [range(0, 2), range(2, 5), range(5, 7)])
    """
    out, start = [], 0
    for i, s in enumerate(syllables):
        if s.break_after >= Break.PHRASE or i == len(syllables) - 1:
            while i + 1 - start > max_len:
                window = range(start + max_len // 2, start + max_len)
                cut = max(window, key=lambda j: (syllables[j - 1].break_after, j))
                out.append(range(start, cut))
                start = cut
            out.append(range(start, i + 1))
            start = i + 1
    return out


@cache
def _library() -> tuple[ctypes.CDLL, list[tuple[ctypes.c_int, int]]]:
    """eSpeak NG loaded, initialized with the Mandarin voice, once per process (call under _LOCK).

    Every engine instance shares it: ``espeak_Initialize`` frees and reloads eSpeak's phoneme
    data while pointers into the old data survive, so a second call (a second engine instance)
    gave garbage phoneme names, "espeak: No envelope", audio 7 % too long and once a crash in
    the test suite. A failure is not cached: a later call retries. Returns the library and the
    wavegen statics to reset (see :func:`_wavegen_reset`).
    """
    try:
        import espeakng_loader

        path = espeakng_loader.get_library_path()
        lib = ctypes.CDLL(path)
        data = espeakng_loader.get_data_path().encode()
    except (ImportError, OSError, RuntimeError) as exc:
        raise EngineError(
            f"eSpeak NG is not available ({exc}); install it with `pip install espeakng-loader`"
        ) from None
    lib.espeak_Synth.argtypes = [
        ctypes.c_char_p, ctypes.c_size_t, ctypes.c_uint, ctypes.c_int, ctypes.c_uint,
        ctypes.c_uint, ctypes.c_void_p, ctypes.c_void_p,
    ]  # fmt: skip
    rate = lib.espeak_Initialize(_AUDIO_OUTPUT_SYNCHRONOUS, 0, data, _INITIALIZE_PHONEME_EVENTS)
    if rate != SAMPLE_RATE:
        raise EngineError(f"eSpeak NG failed to start (espeak_Initialize -> {rate})")
    if lib.espeak_SetVoiceByName(b"cmn") != 0:
        raise EngineError("eSpeak NG has no Mandarin voice 'cmn'")
    statics = _wavegen_reset(lib, path)
    if statics:
        lib.espeak_ng_SetRandSeed.argtypes = [ctypes.c_long]
        # eSpeak fixes some state (the voice's pitch-adjusted formants) at the first synthesis
        # of a process, with the pitch of that call: a first call at pitch 1.3 changed every
        # later call's bytes. One short call at the default pitch fixes it the same way always.
        lib.espeak_SetParameter(_PITCH, 50, 0)
        lib.espeak_SetParameter(_RATE, _DEFAULT_WPM, 0)
        lib.espeak_Synth(b"[[a55]]", 8, 0, 1, 0, _CHARS_UTF8 | _PHONEMES, None, None)
    return lib, statics


@ENGINES.register("espeak")
class EspeakEngine:
    """A small robotic Mandarin voice that is always available (22050 Hz)."""

    name = "espeak"
    capabilities = Capabilities()
    sample_rate = SAMPLE_RATE

    def __init__(self) -> None:
        with _LOCK:
            self._lib, self._statics = _library()
            self._cb = _CALLBACK(self._on_synth)  # keep a reference: C holds the pointer
            self._lib.espeak_SetSynthCallback(self._cb)
        self._chunks: list[np.ndarray] = []
        self._events: list[tuple[int, int, str]] = []  # (type, sample, word number / mnemonic)

    def _on_synth(self, wav, n, events) -> int:
        if n > 0:
            self._chunks.append(np.ctypeslib.as_array(wav, shape=(n,)).copy())
        i = 0
        while events[i].type != _EVENT_LIST_TERMINATED:
            ev = events[i]
            if ev.type == _EVENT_WORD:
                self._events.append((_EVENT_WORD, ev.sample, str(ev.id.number)))
            elif ev.type == _EVENT_PHONEME:
                # never raise here: C gets no return value from a callback that raised
                name = ev.id.string.decode("ascii", "replace")
                self._events.append((_EVENT_PHONEME, ev.sample, name))
            i += 1
        return 0

    def _synth(self, text: str) -> tuple[np.ndarray, list[tuple[int, int, str]]]:
        """One synthesis call -> int16 samples and the events (sample positions in them)."""
        self._chunks, self._events = [], []
        # the same text gives the same bytes, whatever was said before in this process
        for var, initial in self._statics:
            var.value = initial
        if self._statics:
            self._lib.espeak_ng_SetRandSeed(1)
        raw = text.encode("utf-8")
        err = self._lib.espeak_Synth(
            raw, len(raw) + 1, 0, 1, 0, _CHARS_UTF8 | _PHONEMES, None, None
        )
        if err != 0:
            raise EngineError(f"eSpeak NG synthesis failed (error {err})")
        audio = np.concatenate(self._chunks) if self._chunks else np.zeros(0, np.int16)
        return audio, self._events

    def synthesize(
        self, syllables: Sequence[Syllable], options: SpeechOptions | None = None
    ) -> Speech:
        """Syllables -> audio at 22050 Hz and its timeline from eSpeak's phoneme events."""
        options = options or SpeechOptions()
        tones = sandhi.surface_tones(syllables)
        rate = float(options.rate)
        spans = SpanBuilder(SAMPLE_RATE)
        out = AudioBuffer(SAMPLE_RATE * 4)
        sec = lambda t: timebase.seconds_to_samples(t / rate, SAMPLE_RATE)  # noqa: E731
        lead = sec(pause_table()["leading"])
        spans.pause(lead)
        out.append(lead)
        with _LOCK:
            lib = self._lib
            lib.espeak_SetSynthCallback(self._cb)
            lib.espeak_SetParameter(_RATE, int(np.clip(_DEFAULT_WPM * rate, 80, 450)), 0)
            lib.espeak_SetParameter(_PITCH, int(np.clip(50 * options.pitch, 0, 100)), 0)
            lib.espeak_SetParameter(_VOLUME, 100, 0)
            for phrase in split_phrases(syllables):
                mn = [mnemonics(syllables[i], tones[i]) for i in phrase]
                text = "[[" + " ".join(a + b for a, b in mn) + "]]"
                audio, events = self._synth(text)
                end = self._phrase_spans(spans, phrase, mn, events, len(audio))
                scale = options.energy / 32768.0
                out.append(np.clip(audio[:end].astype(np.float32) * scale, -1.0, 1.0))
                last = syllables[phrase.stop - 1]
                gap = sec(pause_after(last.break_after) if phrase.stop < len(syllables) else 0.0)
                if phrase.stop == len(syllables):
                    gap = sec(pause_table()["trailing"])
                spans.pause(gap)
                out.append(gap)
        return Speech(spans.timeline(syllables, self.name), out.result(), SAMPLE_RATE)

    @staticmethod
    def _phrase_spans(
        spans: SpanBuilder,
        phrase: range,
        mn: Sequence[tuple[str, str]],
        events: Sequence[tuple[int, int, str]],
        n_audio: int,
    ) -> int:
        """Add a phrase's phones from its events; returns the sample where its speech ends."""
        # phonemes of each eSpeak word (= our syllable), in order
        words: list[list[tuple[int, str]]] = []
        tail: list[tuple[int, str]] = []  # pause phonemes after the last word
        for kind, sample, what in events:
            sample = min(max(sample, 0), n_audio)  # events may point past the last buffer
            if kind == _EVENT_WORD:
                words.append([])
            elif words:
                words[-1].append((sample, what))
        if len(words) != len(phrase):
            raise EngineError(f"espeak: {len(words)} words for {len(phrase)} syllables")
        # the clause pause eSpeak adds after the last word is dropped
        last = words[-1]
        while last and last[-1][1].startswith("_") and len(last) > 1:
            tail.append(last.pop())
        end = min([s for s, _ in tail] or [n_audio])
        starts = [min(w[0][0], end) if w else None for w in words]
        first = starts[0] if starts[0] is not None else 0
        spans.pause(first)
        for k, (i, w) in enumerate(zip(phrase, words, strict=True)):
            begin = starts[k] if starts[k] is not None else first
            stop = next((s for s in starts[k + 1 :] if s is not None), end)
            ini, _ = mn[k]
            split_at = begin
            if ini:
                spelled = ""
                for sample, what in w:
                    if spelled == ini:
                        split_at = sample
                        break
                    spelled += what.replace("'", "").replace(",", "")
                else:
                    split_at = begin + (stop - begin) // 4
                split_at = min(max(split_at, begin), stop)
                spans.add("initial", i, split_at - begin)
            spans.add("final", i, stop - split_at)
        return end
