"""Visual prosody -> additive FAP layers: head (48-50), brows (31-38), gaze (23-26), expressions.

One seeded generator per utterance (``numpy.random.default_rng((seed, crc32(pinyin)))``): the same
text and seed always give the same motion, different texts give different motion. Every layer is
built on the frame grid ``t_k = k / fps`` in one vectorized pass per gesture kind.

Layers (parameters and their sources: ``data/motion.toml``, ``data/SOURCES.md``):

- head sway: Gaussian-filtered white noise per axis, scaled to a target standard deviation;
- nods: a raised-cosine down-and-back pitch pulse on each accent (prosody.py), peaking
  ``nod_lead_s`` after the accented syllable's nucleus starts, amplitude growing with prominence;
- phrase-final lowering (a smooth dip over the last syllable of each phrase, back in the pause);
- questions: the head rises and tilts (roll) and the brows rise over the last word;
- brow raises on the most prominent accents;
- gaze: look-aways at phrase starts (fixation, saccade back), small scanning saccades over the
  listener's face between them, fixational drift; saccade durations by the main sequence;
- blinks: at pauses and with saccades (more often with larger ones), random fill to the natural
  rate (returned as events for
  ``fap.add_blinks``);
- expressions: per-expression FAP vectors weighted by the utterance's expression and the inline
  spans (which replace it while they last), with onset/offset ramps.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass
from functools import cache

import numpy as np

from ttvs import resources, timebase
from ttvs.motion.markup import EXPRESSIONS
from ttvs.motion.prosody import Prosody, analyze
from ttvs.types import N_FAPS, Break, Gesture, TextMarks, Timeline


def gaussian_filter1d(x: np.ndarray, sigma: float, mode: str = "reflect") -> np.ndarray:
    """SciPy's ``scipy.ndimage.gaussian_filter1d`` (truncate 4, ``reflect``), bit for bit.

    The same weights and the same sums in the same order as SciPy's C loop for a symmetric
    filter (the farthest pair of samples first), in numpy: importing ``scipy.ndimage`` costs
    0.3-0.4 s of CPU (it parses the docstrings of its functions), a fifth of a cold ``ttvs say``'s
    start-up. ``tests/motion/test_gaussian.py`` compares the two.

    Parameters
    ----------
    x : ndarray, shape (n,)
    sigma : float
        Standard deviation, samples (> 0).
    mode : str
        Only ``"reflect"`` (d c b a | a b c d | d c b a), SciPy's default.

    Returns
    -------
    ndarray, float64, shape (n,)
    """
    if mode != "reflect":
        raise ValueError(f"mode {mode!r}: only 'reflect' is implemented")
    x = np.asarray(x, dtype=np.float64)
    r = int(4.0 * float(sigma) + 0.5)
    k = np.arange(-r, r + 1)
    phi = np.exp(-0.5 / (sigma * sigma) * k**2)
    w = (phi / phi.sum())[::-1]
    if r == 0 or x.size == 0:
        return x * w[0]
    xp = np.pad(x, r, mode="symmetric")  # numpy's "symmetric" is SciPy's "reflect"
    n = x.size
    out = xp[r : r + n] * w[r]
    for j in range(r, 0, -1):
        out += (xp[r - j : r - j + n] + xp[r + j : r + j + n]) * w[r - j]
    return out


#: MPEG-4 angle unit: 1e-5 rad.
AU_PER_DEG = np.pi / 180.0 * 1e5
HEAD_COLUMNS = np.array([47, 48, 49], dtype=np.intp)  #: FAPs 48 pitch, 49 yaw, 50 roll
GAZE_COLUMNS = np.array([22, 23, 24, 25], dtype=np.intp)  #: FAPs 23-26
BROW_COLUMNS = np.arange(30, 38, dtype=np.intp)  #: FAPs 31-38
CHEEK_COLUMNS = np.arange(38, 42, dtype=np.intp)  #: FAPs 39-42
#: FAPs an expression may never write: the visemes' vertical lip and jaw FAPs (closures win).
PROTECTED_FAPS = (3, 4, 5, 8, 9, 10, 11, 51, 52, 55, 56, 57, 58)


@cache
def config() -> dict:
    """The motion parameters (``data/motion.toml``), validated once."""
    cfg = resources.load_toml("motion.toml")
    for name in EXPRESSIONS:
        for fap in cfg["expressions"].get(name, {}):
            if int(fap) in PROTECTED_FAPS or not (1 <= int(fap) <= N_FAPS):
                raise ValueError(f"motion.toml: expression {name} may not set FAP {fap}")
    return cfg


def expression_vector(name: str) -> np.ndarray:
    """The 68-wide FAP vector of an expression at intensity 1 (zeros for neutral)."""
    out = np.zeros(N_FAPS)
    for fap, v in config()["expressions"].get(name, {}).items():
        out[int(fap) - 1] = float(v)
    return out


@dataclass(frozen=True, eq=False)
class MotionLayer:
    """The motion of one utterance on a frame grid.

    Attributes
    ----------
    values : ndarray, float64, shape (n_frames, 68)
        Additive FAP values (FAP units); zero outside the motion FAPs.
    mask : ndarray of bool, shape (68,)
        FAPs the layer animates.
    gestures : tuple of Gesture
        Nods, brow raises, head tilts, gaze shifts, blinks and expression spans, by start time.
    blinks : tuple of ndarray
        ``(starts_s, durations_s, amplitudes)`` for ``fap.add_blinks``.
    """

    values: np.ndarray
    mask: np.ndarray
    gestures: tuple[Gesture, ...]
    blinks: tuple[np.ndarray, np.ndarray, np.ndarray]


def _pulse(t: np.ndarray, center: float, width: float) -> np.ndarray:
    """Raised cosine of total length ``width`` centred at ``center`` (1 at the centre)."""
    x = (t - center) / (0.5 * width)
    return np.where(np.abs(x) < 1.0, 0.5 * (1.0 + np.cos(np.pi * np.clip(x, -1, 1))), 0.0)


def _plateau(t: np.ndarray, a: float, b: float, rise: float, fall: float) -> np.ndarray:
    """Smoothstep 0 -> 1 over ``[a - rise, a]``, 1 until ``b``, 1 -> 0 over ``[b, b + fall]``."""
    up = np.clip((t - (a - rise)) / max(rise, 1e-9), 0.0, 1.0)
    down = np.clip(((b + fall) - t) / max(fall, 1e-9), 0.0, 1.0)
    w = np.minimum(up, down)
    return w * w * (3.0 - 2.0 * w)


def _sway(rng: np.random.Generator, n: int, fps: float, std: float, smooth_s: float) -> np.ndarray:
    """Gaussian-filtered white noise with standard deviation ``std`` (the filtered noise's own)."""
    sigma = max(smooth_s * fps, 1e-6)
    pad = int(4 * sigma) + 1
    x = gaussian_filter1d(rng.standard_normal(n + 2 * pad), sigma, mode="reflect")[pad : pad + n]
    # Theoretical std of unit white noise through a Gaussian of this sigma (in frames): scale by
    # it, not by the sample std, so short utterances keep their natural (smaller) spread.
    return x * (std * np.sqrt(2.0 * np.sqrt(np.pi) * sigma))


def _phrases(timeline: Timeline) -> list[tuple[int, int]]:
    """``(first, last)`` syllable index of every phrase (runs ended by a PHRASE break or more)."""
    out, first = [], 0
    for i, s in enumerate(timeline.syllables):
        if s.break_after >= Break.PHRASE or i == len(timeline.syllables) - 1:
            out.append((first, i))
            first = i + 1
    return out


def _word_start(timeline: Timeline, last: int) -> int:
    """First syllable of the word that ends at syllable ``last``."""
    i = last
    while i > 0 and timeline.syllables[i - 1].break_after == Break.NONE:
        i -= 1
    return i


def _seed(seed: int, timeline: Timeline) -> np.random.Generator:
    key = " ".join(s.pinyin for s in timeline.syllables).encode()
    return np.random.default_rng([int(seed) & 0xFFFFFFFF, zlib.crc32(key)])


def build(
    timeline: Timeline,
    n_frames: int,
    fps: float,
    *,
    seed: int = 0,
    audio: np.ndarray | None = None,
    sample_rate: int | None = None,
    expression: tuple[str, float] | None = None,
    marks: TextMarks | None = None,
    head: bool = True,
    blink: bool = True,
) -> MotionLayer:
    """The motion layer of an utterance.

    Parameters
    ----------
    timeline : Timeline
    n_frames : int
        Frames of the FAP track the layer is added to.
    fps : float
    seed : int
        With the text, seeds every random choice.
    audio, sample_rate : optional
        The speech audio, for energy and pitch prominence.
    expression : (name, intensity), optional
        The utterance's expression (``None`` or neutral: none).
    marks : TextMarks, optional
        Questions, exclamations and inline expression spans from the text.
    head : bool
        Head, brow and gaze motion and expressions (False: a zero layer, blinks only).
    blink : bool
        Place blinks (returned as events).

    Returns
    -------
    MotionLayer
    """
    cfg = config()
    marks = marks or TextMarks()
    t = timebase.frame_times(n_frames, fps)
    values = np.zeros((n_frames, N_FAPS))
    mask = np.zeros(N_FAPS, dtype=bool)
    gestures: list[Gesture] = []
    rng = _seed(seed, timeline)
    # Separate streams per layer, so that (say) a new gaze rule does not reshuffle the nods.
    r_head, r_gaze, r_blink = (np.random.default_rng(rng.integers(2**63)) for _ in range(3))
    pros = analyze(timeline, cfg["prominence"], audio=audio, sample_rate=sample_rate)
    saccades: list[tuple[float, float]] = []
    if head and n_frames:
        mask[HEAD_COLUMNS] = True
        mask[GAZE_COLUMNS] = True
        mask[BROW_COLUMNS] = True
        mask[CHEEK_COLUMNS] = True
        _head_and_brows(values, t, fps, timeline, pros, marks, cfg, r_head, gestures)
        # Start and end at the neutral pose (as the visemes do), so that clips join seamlessly.
        edge = min(cfg["head"]["edge_s"], 0.25 * float(t[-1]))
        values *= _plateau(t, edge, float(t[-1]) - edge, edge, edge)[:, None]
        # the gaze keeps its saccades inside the faded edges instead (a faded saccade is a drift)
        saccades = _gaze(values, t, fps, timeline, cfg["gaze"], r_gaze, gestures, edge)
        _expressions(values, mask, t, timeline, pros, expression, marks, cfg, gestures)
    events = _blinks(t, timeline, saccades, cfg["blinks"], r_blink) if blink else _no_blinks()
    for s, d, a in zip(*events, strict=True):
        gestures.append(Gesture("blink", float(s), float(s + d), float(round(a, 3))))
    gestures = [
        Gesture(
            g.kind,
            round(float(g.start_s), 4),
            round(float(g.end_s), 4),
            float(g.amount),
            g.label,
            None if g.syllable is None else int(g.syllable),
        )
        for g in gestures
    ]
    gestures.sort(key=lambda g: (g.start_s, g.kind))
    return MotionLayer(values, mask, tuple(gestures), events)


def _head_and_brows(values, t, fps, timeline, pros: Prosody, marks, cfg, rng, gestures) -> None:
    h, b = cfg["head"], cfg["brows"]
    n = t.size
    deg = {
        axis: _sway(rng, n, fps, h["sway_std_deg"][axis], h["sway_smooth_s"][axis])
        for axis in ("pitch", "yaw", "roll")
    }
    brow = np.zeros(n)
    q_brow = np.zeros(n)
    acc = pros.accents
    if acc.size:
        p = pros.prominence[acc]
        span = float(p.max() - p.min())
        strength = (p - p.min()) / span if span > 1e-9 else np.ones_like(p)
        lo, hi = h["nod_deg"]
        amp = lo + (hi - lo) * strength
        signs = rng.choice([-1.0, 1.0], size=acc.size)
        n_raise = int(round(b["raise_share"] * acc.size))
        raised = set(acc[np.argsort(-p, kind="stable")[:n_raise]].tolist())
        for k, i in enumerate(acc):
            peak = pros.nucleus_s[i] + h["nod_lead_s"]
            w = _pulse(t, peak, h["nod_duration_s"])
            deg["pitch"] += amp[k] * w
            deg["yaw"] += signs[k] * h["nod_yaw_share"] * amp[k] * w
            half = 0.5 * h["nod_duration_s"]
            gestures.append(
                Gesture("nod", peak - half, peak + half, round(float(amp[k]), 3), "", int(i))
            )
            if int(i) in raised:
                rise = b["raise_duration_s"]
                level = b["raise_ens"] * (0.6 + 0.4 * strength[k])
                brow += level * _pulse(t, peak, rise)
                gestures.append(
                    Gesture(
                        "brow_raise", peak - rise / 2, peak + rise / 2, round(level, 1), "", int(i)
                    )
                )
    # Phrase-final lowering: a dip over the last syllable, back up during the pause.
    for _first, last in _phrases(timeline):
        s0, s1 = pros.start_s[last], pros.end_s[last]
        strong = timeline.syllables[last].break_after >= Break.SENTENCE
        amp = h["phrase_final_deg"] * (1.6 if strong else 1.0)
        deg["pitch"] += amp * _plateau(t, s1, s1, max(s1 - s0, 0.1), 0.4)
    for last in marks.question_ends:
        if not (0 <= last < len(timeline.syllables)):
            continue
        first = _word_start(timeline, last)
        a, e = pros.start_s[first], pros.end_s[last]
        w = _plateau(t, a + 0.1, e + 0.15, 0.25, 0.45)
        roll = h["question_roll_deg"] * rng.choice([-1.0, 1.0])
        deg["pitch"] += h["question_raise_deg"] * w
        deg["roll"] += roll * w
        # held over the question's last word (an accent's raise there adds only a share)
        q_brow = np.maximum(q_brow, b["question_ens"] * w)
        for kind, amount in (("head_tilt", round(roll, 3)), ("brow_raise", b["question_ens"])):
            gestures.append(Gesture(kind, a - 0.15, e + 0.6, amount, "question", last))
    # an accent's raise inside a question's adds half of itself on top (the larger leads)
    brow = np.maximum(brow, q_brow) + b["stack_share"] * np.minimum(brow, q_brow)
    lim = h["max_deg"]
    for col, axis in zip(HEAD_COLUMNS, ("pitch", "yaw", "roll"), strict=True):
        values[:, col] += np.clip(deg[axis], -lim, lim) * AU_PER_DEG
    # Brows 31-36 raise (inner, middle full; outer 0.7), left and right alike.
    values[:, 30:34] += brow[:, None]
    values[:, 34:36] += 0.7 * brow[:, None]


def saccade_s(amplitude_deg, g: dict) -> np.ndarray:
    """Saccade duration (s) by the main sequence: ``intercept + slope x amplitude``."""
    ms = g["main_sequence_ms"]
    return (ms["intercept"] + ms["per_deg"] * np.abs(np.asarray(amplitude_deg))) / 1000.0


def _steps(t: np.ndarray, times, jumps, durations) -> np.ndarray:
    """Sum of smoothstep steps: ``jumps[k]`` over ``[times[k], times[k] + durations[k]]``."""
    out = np.zeros(t.size)
    for t0, dj, d in zip(times, jumps, durations, strict=True):
        u = np.clip((t - t0) / max(d, 1e-9), 0.0, 1.0)
        out += dj * u * u * (3.0 - 2.0 * u)
    return out


def _gaze(values, t, fps, timeline, g, rng, gestures, edge) -> list[tuple[float, float]]:
    """Look-aways at phrase starts, small scanning saccades over the listener's face between them,
    fixational drift; returns ``(onset_s, amplitude_deg)`` of every saccade.

    The saccades start and end inside ``[edge, end - edge]`` (the fade of the other layers at the
    utterance's ends would stretch a saccade into a slow drift); only the drift is faded.
    """
    n = t.size
    end_t = float(t[-1])
    yaw = gaussian_filter1d(rng.standard_normal(n), max(0.4 * fps, 1e-6)) * g["micro_std_deg"] * 3
    pitch = gaussian_filter1d(rng.standard_normal(n), max(0.4 * fps, 1e-6)) * g["micro_std_deg"] * 3
    fade = _plateau(t, edge, end_t - edge, edge, edge)
    yaw *= fade
    pitch *= fade
    saccades: list[tuple[float, float]] = []
    spans = timeline.syllable_spans()
    away = np.zeros(n)
    away_yaw = np.zeros(n)
    away_pitch = np.zeros(n)
    busy: list[tuple[float, float]] = []
    for first, last in _phrases(timeline):
        if rng.random() >= g["away_share"]:
            continue
        ty = float(rng.uniform(*g["away_yaw_deg"])) * rng.choice([-1.0, 1.0])
        tp = float(rng.uniform(*g["away_pitch_deg"]))
        d = float(saccade_s(np.hypot(ty, tp), g))
        a = max(float(spans[first, 0]), edge + d)
        end = min(float(spans[last, 1]), end_t - edge - d)
        hold = float(rng.uniform(*g["hold_s"]))
        b = min(a + hold, end - 0.25)
        if not (np.isfinite(a) and np.isfinite(b)) or b - a < 0.3:
            continue
        w = _plateau(t, a, b, d, d)
        away = np.maximum(away, w)
        away_yaw += ty * w
        away_pitch += tp * w
        amp = round(float(np.hypot(ty, tp)), 2)
        saccades += [(a - d, amp), (b, amp)]
        busy.append((a - d, b + d))
        gestures.append(Gesture("gaze_shift", a - d, a, round(ty, 2), "away", first))
        gestures.append(Gesture("gaze_shift", b, b + d, round(-ty, 2), "back", last))
    # Between look-aways the eyes scan the listener's face (eyes, mouth) with small saccades at
    # irregular intervals (a minimum fixation + a gamma draw), never during a look-away.
    sc = g["scan"]
    times, jy, jp, durs = [], [], [], []
    cur = np.zeros(2)
    now = edge + float(rng.uniform(0.2, 1.0)) * sc["mean_interval_s"]
    while now < end_t - edge - 0.1:
        target = np.array(
            [rng.uniform(-1.0, 1.0) * sc["yaw_deg"], rng.uniform(-1.0, 1.0) * sc["pitch_deg"]]
        )
        jump = target - cur
        d = float(saccade_s(np.hypot(*jump), g))
        free = not any(a0 - 0.15 <= now <= b0 + 0.15 for a0, b0 in busy)
        if free and np.hypot(*jump) >= sc["min_deg"]:  # (a smaller one: the eyes stay)
            times.append(now)
            jy.append(jump[0])
            jp.append(jump[1])
            durs.append(d)
            cur = target
            amp = round(float(np.hypot(*jump)), 2)
            saccades.append((now, amp))
            gestures.append(Gesture("gaze_shift", now, now + d, round(float(jump[0]), 2), "scan"))
        gap = sc["min_interval_s"]
        now += gap + float(rng.gamma(2.0, (sc["mean_interval_s"] - gap) / 2.0))
    # back to the listener's eyes (0, 0) before the end, so that clips join
    if times and np.any(cur):
        last_t = end_t - edge
        d = float(saccade_s(np.hypot(*cur), g))
        times.append(last_t - d)
        jy.append(-cur[0])
        jp.append(-cur[1])
        durs.append(d)
        saccades.append((last_t - d, round(float(np.hypot(*cur)), 2)))
        gestures.append(Gesture("gaze_shift", last_t - d, last_t, round(float(-cur[0]), 2), "scan"))
    scan_yaw = _steps(t, times, jy, durs)
    scan_pitch = _steps(t, times, jp, durs)
    yaw += scan_yaw * (1.0 - away) + away_yaw
    pitch += scan_pitch * (1.0 - away) + away_pitch
    values[:, 22] += yaw * AU_PER_DEG
    values[:, 23] += yaw * AU_PER_DEG
    values[:, 24] += pitch * AU_PER_DEG
    values[:, 25] += pitch * AU_PER_DEG
    return sorted(saccades)


def _no_blinks() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return np.empty(0), np.empty(0), np.empty(0)


def _blinks(t, timeline, saccades, c, rng) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Blink onsets at pauses and with saccades ``(onset_s, amplitude_deg)``, then random fill to
    the natural rate."""
    if t.size == 0:
        return _no_blinks()
    duration = float(t[-1])
    pause: list[float] = []
    for p in timeline.phones:
        if p.kind == "pause" and p.end_s - p.start_s >= 0.15 and rng.random() < c["boundary_prob"]:
            pause.append(p.start_s + 0.05)
    # Gaze-evoked blinks: the lids start to close with the saccade, more often the larger it is.
    # They come first: a look-away starts a phrase, just after the pause whose blink would
    # otherwise keep them out (min_gap_s); the pause's blink then moves onto the saccade.
    amps, probs = c["saccade_blink"]["amplitude_deg"], c["saccade_blink"]["prob"]
    evoked: list[float] = []
    for s, amp in saccades:
        if rng.random() < float(np.interp(amp, amps, probs)):
            evoked.append(s + c["saccade_blink"]["lag_s"])
    mean = 60.0 / c["rate_per_min"]
    gap = c["min_gap_s"]
    # Random fill: walk the timeline and add a blink wherever the wait would exceed a gamma draw.
    fill, now = [], float(rng.uniform(0.3, 1.0) * mean)
    while now < duration:
        fill.append(now)
        now += gap + float(rng.gamma(2.0, (mean - gap) / 2.0))
    chosen: list[float] = []
    for s in [*sorted(evoked), *sorted(pause)]:
        if 0 <= s < duration and all(abs(s - x) >= gap for x in chosen):
            chosen.append(s)
    for s in fill:  # fill only the long waits the prosodic blinks leave
        if all(abs(s - x) >= 0.6 * mean for x in chosen):
            chosen.append(s)
    starts = np.array(sorted(chosen))
    durs = rng.uniform(*c["duration_s"], size=starts.size)
    amps = rng.uniform(*c["amplitude"], size=starts.size)
    return starts, durs, amps


def _expressions(values, mask, t, timeline, pros, expression, marks, cfg, gestures) -> None:
    timing = cfg["expression_timing"]
    n = t.size
    cover = np.zeros(n)
    layers: list[tuple[str, float, np.ndarray]] = []
    duration = float(t[-1]) if n else 0.0
    for sp in marks.expressions:
        if not (0 <= sp.first_syllable <= sp.last_syllable < len(timeline.syllables)):
            continue
        a, e = pros.start_s[sp.first_syllable], pros.end_s[sp.last_syllable]
        w = _plateau(t, a, e, timing["onset_s"], timing["offset_s"])
        layers.append((sp.expression, sp.intensity, w))
        cover = np.maximum(cover, w)
        label = f"{sp.expression}:{sp.intensity:g}"
        gestures.append(
            Gesture(
                "expression",
                max(0.0, a - timing["onset_s"]),
                min(duration, e + timing["offset_s"]),
                sp.intensity,
                label,
                sp.first_syllable,
            )
        )
    if expression is not None and expression[0] != "neutral" and expression[1] > 0:
        layers.append((expression[0], expression[1], 1.0 - cover))
        gestures.append(
            Gesture(
                "expression", 0.0, duration, expression[1], f"{expression[0]}:{expression[1]:g}"
            )
        )
    for name, intensity, w in layers:
        vec = expression_vector(name)
        if not vec.any():
            continue
        values += (intensity * np.asarray(w))[:, None] * vec[None, :]
        mask |= vec != 0


def compose(base: np.ndarray, layer: np.ndarray) -> np.ndarray:
    """``base + layer`` with the eyelids kept physical (upper + lower closure at most 1024 IRISD).

    Parameters
    ----------
    base, layer : ndarray, shape (n_frames, 68)

    Returns
    -------
    ndarray, float64, shape (n_frames, 68)
    """
    out = np.asarray(base, dtype=np.float64) + layer
    for up, lo in ((18, 20), (19, 21)):
        over = out[:, up] + out[:, lo] - 1024.0
        over = np.clip(over, 0.0, None)
        out[:, lo] -= np.minimum(over, np.clip(out[:, lo], 0.0, None))
        out[:, up] -= np.clip(out[:, up] + out[:, lo] - 1024.0, 0.0, None)
    return out
