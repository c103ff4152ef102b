"""Forced alignment of a user's recording to its text, with no model of its own.

The neural voice says the same syllables (so its phone boundaries are known exactly); both
signals become frame features; dynamic time warping (DTW) maps the synthetic frames onto the
recording's; the synthetic boundaries are carried through the path and then refined on the
recording's own acoustics. Steps, each a function below:

1. :func:`features` -- log-mel bands + deltas, per-utterance mean/variance
   normalized over speech frames (the speaker and channel drop out), plus a voice-activity flag.
2. the reference: the voice at a speaking rate matched to the recording's (measured from the
   speech frames of both), so the warp is near-diagonal whatever the user's rate (0.6-1.6x).
3. :func:`dtw_path` -- librosa's DTW on the cosine/Euclidean cost plus a voice-activity mismatch
   cost, with penalised horizontal/vertical steps (a slope constraint that still lets pauses in
   one signal map to an instant of the other).
4. boundaries through the path; pauses that the recording has and the text does not are cut out
   of the syllables around them (:func:`_apply_pauses`); leading/trailing silence is trimmed.
5. :func:`_refine` -- each boundary moves at most :data:`REFINE_S` toward the strongest
   spectral change (onset / voicing change), weighted by its distance from the DTW estimate.
6. confidence: the path's cost relative to the cost of unrelated frame pairs, per syllable; a
   recording that clearly does not say the text (wrong text, another language, music) is refused.

The analysis rate is 16 kHz, or the recording's own rate when lower (an 8 kHz phone recording
is compared with the voice band-limited the same way).
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ttvs import timebase
from ttvs.errors import InputError
from ttvs.kernel.audio import resample
from ttvs.types import Speech, SpeechOptions, Syllable, Timeline

log = logging.getLogger(__name__)

#: Analysis sample rate (Hz), lowered to the recording's rate when that is lower.
ANALYSIS_RATE = 16000
#: Feature frame hop (seconds).
HOP_S = 0.010
#: DTW cells (frames x frames) above which the hop grows (memory: about 24 bytes a cell).
MAX_DTW_CELLS = 9_000_000
#: Horizontal/vertical DTW step penalty, in units of the median local cost.
STEP_PENALTY = 0.2
#: Weight of a speech/silence mismatch between the two frames, in units of the median cost.
VAD_MISMATCH = 1.5
#: A silence in the recording at least this long becomes a pause phone.
MIN_PAUSE_S = 0.12
#: Initials with a long voiceless part (fricatives, affricates, aspirated stops): weak enough for
#: the energy cue to miss them in noise. Sonorants and the unaspirated b/d/g start with energy.
WEAK_INITIALS = frozenset("f s sh x h c ch q p t k z zh j".split())
#: How long such an initial may reach back into what the energy cue calls silence (s).
MASKED_INITIAL_S = 0.12
#: How far a boundary may move during refinement (seconds).
REFINE_S = 0.03
#: Path cost of the text over the best cost of its syllables in three shuffled orders, above
#: which the recording is taken not to say the text. Measured (bench/bench_align.py):
#: recordings of the text 0.09-0.41 (neural voice), 0.82 (the Crystal TTVS speaker), 0.84-0.90
#: (eSpeak NG at 0.6-1x; 0.93-0.94 at 1.6x, refused); another text 0.91-1.07, music 0.99.
MISMATCH_RATIO = 0.92
#: In noise every match gets worse (the Crystal speaker at 10 dB SNR: 0.87-0.95 over four noise
#: draws): the limit rises linearly to this at a speech-to-noise range of 12 dB or less
#: (about 10 dB SNR), from :data:`MISMATCH_RATIO` at 22 dB or more. Another text in such noise
#: may then pass: its syllables get a low confidence instead.
MISMATCH_RATIO_NOISY = 0.98
#: Longest recording aligned (seconds).
MAX_RECORDING_S = 600.0


@dataclass(frozen=True)
class Alignment:
    """The result: the recording's timeline and a confidence per syllable in [0, 1]."""

    timeline: Timeline
    confidence: tuple[float, ...]
    cost: float  #: mean normalized path cost (lower is better)
    ratio: float  #: ``cost`` over the cost of the same syllables shuffled (a match is well < 1)


# -- features -----------------------------------------------------------------------------------


N_MELS = 40
MEL_FMIN = 60.0


def mel_power(audio: np.ndarray, rate: int, analysis_rate: int) -> np.ndarray:
    """Mel power spectrogram of a mono signal at ``analysis_rate``.

    Parameters
    ----------
    audio : ndarray, float32, shape (n_samples,)
    rate : int
        Sample rate of ``audio`` (Hz).
    analysis_rate : int
        Rate the spectrum is computed at (Hz); the bands stop under its Nyquist frequency.

    Returns
    -------
    ndarray, float64, shape (40, n_frames)
        One frame every :data:`HOP_S` seconds (25 ms windows), after pre-emphasis.
    """
    import librosa

    y = resample(audio, rate, analysis_rate)
    y = np.append(y[:1], y[1:] - 0.97 * y[:-1])  # pre-emphasis: the spectral tilt of voices varies
    return librosa.feature.melspectrogram(
        y=y, sr=analysis_rate, n_fft=512 if analysis_rate > 8000 else 256,
        hop_length=int(round(HOP_S * analysis_rate)), win_length=int(round(0.025 * analysis_rate)),
        n_mels=N_MELS, fmin=MEL_FMIN, fmax=_fmax(analysis_rate), power=2.0,
    ).astype(np.float64)  # fmt: skip


def _fmax(analysis_rate: int) -> float:
    return min(7600.0, 0.47 * analysis_rate)


def noise_floor(mel: np.ndarray) -> np.ndarray:
    """Each band's noise level, its 10th percentile over time: shape ``(40, 1)``."""
    return np.percentile(mel, 10, axis=1, keepdims=True)


def speech_energy_db(mel: np.ndarray, analysis_rate: int) -> np.ndarray:
    """Energy (dB) of the 300-3400 Hz bands after spectral subtraction of the noise floor:
    the voice-activity cue, shape ``(n_frames,)``."""
    import librosa

    clean = np.maximum(mel - 1.5 * noise_floor(mel), 0.02 * mel)
    freqs = librosa.mel_frequencies(n_mels=N_MELS, fmin=MEL_FMIN, fmax=_fmax(analysis_rate))
    band = (freqs >= 300) & (freqs <= 3400)
    return (10.0 * np.log10(clean[band].sum(axis=0) + 1e-10)).astype(np.float32)


def features(mel: np.ndarray) -> np.ndarray:
    """DTW features of a mel power spectrogram: the 40 log-mel bands and their deltas.

    Log-mel bands (per-utterance normalized later) beat MFCCs here: between the neural voice
    and a different voice (eSpeak NG at 0.6-1.6x and other pitches) the 90th-percentile boundary
    error was 41 ms with log-mel + deltas against 132-155 ms with 13 MFCCs + deltas +
    delta-deltas (cosine or Euclidean), measured with ``bench/bench_align.py``'s recordings.

    Returns
    -------
    ndarray, float32, shape (n_frames, 80)
    """
    import librosa

    log_mel = np.log(mel + 1e-10)
    d1 = librosa.feature.delta(log_mel, order=1, width=5, mode="nearest")
    return np.vstack([log_mel, d1]).T.astype(np.float32)


def _match_noise(ref_mel: np.ndarray, rec_mel: np.ndarray) -> np.ndarray:
    """The clean reference as if recorded in the recording's noise: scaled to the recording's
    speech level, plus its noise floor (the two then differ by what is said, not by noise)."""
    ref_e, rec_e = ref_mel.sum(axis=0), rec_mel.sum(axis=0)
    gain = np.percentile(rec_e, 95) / max(np.percentile(ref_e, 95), 1e-12)
    extra = np.maximum(noise_floor(rec_mel) - gain * noise_floor(ref_mel), 0.0)
    return gain * ref_mel + extra


def voice_activity(energy_db: np.ndarray) -> np.ndarray:
    """Speech (True) / silence per frame from the speech-band energy, robust to a noise floor.

    Silence is what stays near the noise floor (the 10th percentile): the threshold is 4 dB or a
    fifth of the range to the loud speech level (95th percentile) above it, and at least 40 dB
    under the loud level (clean recordings), on the energy averaged over 50 ms. Weak speech
    (nasals, fricatives) stays speech even at 10 dB SNR. Runs shorter than 50 ms are merged
    into their surroundings; in noise, a hangover gives back the quiet edges.
    """
    from scipy.ndimage import uniform_filter1d

    # a 50 ms average first: frame energies of noise scatter by a few dB
    e = uniform_filter1d(energy_db.astype(np.float64), 5, mode="nearest")
    lo, hi = np.percentile(e, [10, 95])
    thr = max(lo + max(4.0, 0.2 * (hi - lo)), hi - 40.0)
    vad = _smooth_runs(e > thr, 5)
    # in noise the threshold cuts the quiet onsets and tails of speech: a hangover of up to
    # 40 ms (none above a 30 dB range) gives them back
    hang = int(np.clip((30.0 - (hi - lo)) / 4.0, 0, 4))
    if hang:
        from scipy.ndimage import binary_dilation

        vad = binary_dilation(vad, iterations=hang)
    return vad


def _runs(mask: np.ndarray) -> np.ndarray:
    """``(start, end)`` frame pairs of the runs of True in ``mask``, shape ``(n_runs, 2)``."""
    edges = np.flatnonzero(np.diff(np.r_[0, mask.astype(np.int8), 0]))
    return edges.reshape(-1, 2)


def _smooth_runs(mask: np.ndarray, min_len: int) -> np.ndarray:
    """Flip inner runs shorter than ``min_len`` frames (of either value) to the other value."""
    m = mask.copy()
    for value in (False, True):
        for a, b in _runs(m == value):
            if b - a < min_len and a > 0 and b < len(m):
                m[a:b] = not value
    return m


def _speech_frames(vad: np.ndarray) -> np.ndarray:
    """Frames that are not in a pause: everything but silences of :data:`MIN_PAUSE_S` or more
    and the leading and trailing silence (short silences such as stop closures stay)."""
    keep = np.ones(len(vad), dtype=bool)
    min_len = int(round(MIN_PAUSE_S / HOP_S))
    for a, b in _runs(~vad):
        if b - a >= min_len or a == 0 or b == len(vad):
            keep[a:b] = False
    if not keep.any():
        keep[:] = True
    return keep


def _normalize(feats: np.ndarray, vad: np.ndarray) -> np.ndarray:
    """Mean/variance normalization with statistics of the speech frames only."""
    ref = feats[vad] if vad.sum() > 10 else feats
    mu = ref.mean(axis=0)
    sd = ref.std(axis=0) + 1e-6
    return (feats - mu) / sd


# -- DTW ----------------------------------------------------------------------------------------


def cost_matrix(
    rec: np.ndarray, ref: np.ndarray, rec_vad: np.ndarray, ref_vad: np.ndarray
) -> tuple[np.ndarray, float]:
    """Local costs ``C[i, j]`` between recording frame ``i`` and reference frame ``j``.

    Euclidean distance of the normalized features (scaled by the median, so costs are unitless)
    plus :data:`VAD_MISMATCH` where one frame is speech and the other silence.

    Returns
    -------
    cost : ndarray, float64, shape (n_rec, n_ref)
    median : float
        The median raw distance (the unit).
    """
    from scipy.spatial.distance import cdist

    c = cdist(rec, ref, metric="euclidean")
    med = float(np.median(c)) or 1.0
    c /= med
    c += VAD_MISMATCH * (rec_vad[:, None] != ref_vad[None, :])
    return c, med


def dtw_path(cost: np.ndarray) -> np.ndarray:
    """The minimal-cost monotone path through ``cost``, shape ``(L, 2)`` (rec, ref), in order.

    Steps (1, 1), (1, 0), (0, 1); the two single-axis steps pay :data:`STEP_PENALTY` extra, which
    favours the diagonal (a slope constraint) yet lets a pause in one signal map to an instant
    of the other.
    """
    import librosa

    _, wp = librosa.sequence.dtw(
        C=cost,
        step_sizes_sigma=np.array([[1, 1], [1, 0], [0, 1]]),
        weights_add=np.array([0.0, STEP_PENALTY, STEP_PENALTY]),
        weights_mul=np.array([1.0, 1.0, 1.0]),
        backtrack=True,
    )
    return wp[::-1]


def _map_frames(path: np.ndarray, n_ref: int) -> np.ndarray:
    """For each reference frame, the first recording frame the path pairs with it."""
    first = np.full(n_ref, -1, dtype=np.int64)
    rec, ref = path[:, 0], path[:, 1]
    # path is in order: the first occurrence of each ref index is its first rec frame
    idx = np.unique(ref, return_index=True)[1]
    first[ref[idx]] = rec[idx]
    # the path visits every reference frame, but be safe
    for j in range(1, n_ref):
        if first[j] < 0:
            first[j] = first[j - 1]
    return first


# -- the aligner --------------------------------------------------------------------------------


def _reference(syllables: Sequence[Syllable], rate: float) -> Speech:
    from ttvs.speech import get_engine

    try:
        eng = get_engine("fastspeech2")
    except Exception as exc:  # no voice model: eSpeak NG is always there
        log.warning("neural voice unavailable (%s): aligning against eSpeak NG", exc)
        eng = get_engine("espeak")
    return eng.synthesize(tuple(syllables), SpeechOptions(rate=rate))


def _model_speech_s(syllables: Sequence[Syllable]) -> float:
    """Seconds of speech (pauses left out) the ``silent`` duration model gives the syllables."""
    from ttvs.speech import get_engine

    tl = get_engine("silent").synthesize(tuple(syllables), SpeechOptions()).timeline
    return float(sum(p.end_s - p.start_s for p in tl.phones if p.kind != "pause"))


def _boundaries_s(tl: Timeline) -> np.ndarray:
    """Start times of every phone, then the end: shape ``(n_phones + 1,)`` seconds."""
    return np.array([p.start_s for p in tl.phones] + [tl.duration_s])


def align(audio: np.ndarray, rate: int, syllables: Sequence[Syllable]) -> Alignment:
    """Align ``audio`` (float32 mono at ``rate`` Hz) to ``syllables``.

    Returns
    -------
    Alignment
        A timeline with the recording's duration (phones contiguous, pauses where the recording
        is silent) and a confidence per syllable.

    Raises
    ------
    InputError
        A recording that is too long, silent, or clearly not the text.
    """
    duration_s = float(timebase.samples_to_seconds(len(audio), rate))
    if duration_s > MAX_RECORDING_S:
        raise InputError(
            f"the recording is {duration_s:.0f} s long; automatic alignment takes at most "
            f"{MAX_RECORDING_S:.0f} s (split it, or give --alignment)"
        )
    if not np.isfinite(audio).all():
        raise InputError("the recording contains NaN or infinite samples")
    a_rate = min(ANALYSIS_RATE, int(rate))
    if a_rate < 8000:
        raise InputError(f"the recording's sample rate ({rate} Hz) is too low to align (>= 8 kHz)")
    rec_mel = mel_power(audio, rate, a_rate)
    rec_e = speech_energy_db(rec_mel, a_rate)
    rec_vad = voice_activity(rec_e)
    if rec_vad.sum() * HOP_S < 0.1 * len(syllables) or rec_vad.sum() < 10:
        raise InputError(
            f"the recording has {rec_vad.sum() * HOP_S:.2f} s of speech for {len(syllables)} "
            "syllables: is it silent, or the wrong file?"
        )

    # a first reference at rate 1 tells the speaking rate; the second one matches it
    # the speaking rate: the recording's speech (pauses left out) against the syllable
    # durations of the duration model measured on the neural voice (no synthesis needed); the
    # reference is then spoken at that rate, so the warp is near-diagonal
    rec_speech_s = float(_speech_frames(rec_vad).sum()) * HOP_S
    model_s = _model_speech_s(syllables)
    speed = model_s / max(rec_speech_s, 1e-3)
    if not (0.33 <= speed <= 3.0):
        raise InputError(
            f"the recording has {rec_speech_s:.1f} s of speech where the text takes about "
            f"{model_s:.1f} s: it does not seem to say this text"
        )
    ref = _reference(syllables, float(np.clip(speed, 0.5, 2.0)))
    ref_mel = mel_power(ref.audio, ref.sample_rate, a_rate)
    ref_vad = voice_activity(speech_energy_db(ref_mel, a_rate))
    rec_f = features(rec_mel)
    ref_f = features(_match_noise(ref_mel, rec_mel))

    # DTW over speech only: long silences (pauses, leading/trailing silence) are taken out of
    # both signals, so a pause the text has and the speaker does not (or the reverse) costs
    # nothing; the recording's pauses come back as pause phones in _build_timeline
    rec_idx = np.flatnonzero(_speech_frames(rec_vad))
    ref_idx = np.flatnonzero(_speech_frames(ref_vad))
    rec_n = _normalize(rec_f, rec_vad)[rec_idx]
    ref_n = _normalize(ref_f, ref_vad)[ref_idx]
    rv, fv = rec_vad[rec_idx], ref_vad[ref_idx]
    # the loud half of the recording's dynamic range (vowels, mostly): the frames whose match
    # tells whether the text is right, whatever the noise does to the quiet ones
    lo, hi = np.percentile(rec_e, [10, 95])
    strong = (rec_e > lo + 0.5 * (hi - lo))[rec_idx]
    # long recordings: average frames so the DTW matrix stays bounded
    step = max(1, int(np.ceil(np.sqrt(len(rec_n) * len(ref_n) / MAX_DTW_CELLS))))
    if step > 1:
        rec_n, ref_n = _pool(rec_n, step), _pool(ref_n, step)
        rv = _pool(rv[:, None].astype(float), step)[:, 0] > 0.5
        fv = _pool(fv[:, None].astype(float), step)[:, 0] > 0.5
        strong = _pool(strong[:, None].astype(float), step)[:, 0] > 0.5
    if not strong.any():
        strong[:] = True
    cost, _ = cost_matrix(rec_n, ref_n, rv, fv)
    # normalized path cost: local cost over the median cost of that recording frame against all
    # reference frames (what an unrelated pairing costs); matched speech is well below 1
    path, local = _path_cost(cost)
    mean_cost = float(local[strong[path[:, 0]]].mean())
    # the same recording against the same syllables in shuffled orders (the same sounds, the
    # wrong sequence): a recording of the text matches its reference clearly better than that,
    # one of another text (or music) matches all of them about as badly
    null_cost = _null_cost(cost, ref.timeline, ref_idx, step, strong)
    self_ratio = mean_cost / max(null_cost, 1e-6)
    log.info("alignment: speed %.2f, path cost %.3f, shuffled %.3f", speed, mean_cost, null_cost)
    limit = _mismatch_limit(_range_db(rec_mel, a_rate))
    if self_ratio > limit:
        raise InputError(
            f"the recording does not seem to say this text (it fits the text {self_ratio:.2f} "
            f"times as badly as the same syllables shuffled; a match is under "
            f"{limit:.2f}): check the text, or give --alignment"
        )

    # reference phone boundaries -> compressed reference frames -> path -> recording time
    ref_tl = ref.timeline
    ref_b = _boundaries_s(ref_tl)
    ref_pos = np.searchsorted(ref_idx, np.round(ref_b / HOP_S).astype(np.int64)) // step
    ref_pos = np.clip(ref_pos, 0, len(ref_n) - 1)
    first = _map_frames(path, len(ref_n))
    rec_frames = rec_idx[np.minimum(first[ref_pos] * step, len(rec_idx) - 1)]
    rec_b = rec_frames * HOP_S
    rec_b[0], rec_b[-1] = 0.0, duration_s
    rec_b = np.minimum(np.maximum.accumulate(rec_b), duration_s)

    # per-phone confidence from the path
    path_ref_s = ref_idx[np.minimum(path[:, 1] * step, len(ref_idx) - 1)] * HOP_S
    phone_of_path = np.searchsorted(ref_b, path_ref_s, side="right") - 1
    novelty = _novelty(features(np.maximum(rec_mel - noise_floor(rec_mel), 0.02 * rec_mel)), rec_e)
    rec_b = _refine(rec_b, novelty)
    tl = _build_timeline(ref_tl, rec_b, rec_vad, duration_s, rate)
    conf = _confidence(ref_tl, local / max(null_cost, 1e-6), phone_of_path, len(syllables))
    return Alignment(tl, conf, mean_cost, self_ratio)


def _range_db(mel: np.ndarray, analysis_rate: int) -> float:
    """Loud speech (95th percentile) over the noise floor (10th) of the speech-band energy, dB:
    about the SNR + 2 dB for white noise, 90 dB and more for a clean recording."""
    import librosa

    freqs = librosa.mel_frequencies(n_mels=N_MELS, fmin=MEL_FMIN, fmax=_fmax(analysis_rate))
    band = (freqs >= 300) & (freqs <= 3400)
    e = 10.0 * np.log10(mel[band].sum(axis=0) + 1e-10)
    lo, hi = np.percentile(e, [10, 95])
    return float(hi - lo)


def _mismatch_limit(range_db: float) -> float:
    """:data:`MISMATCH_RATIO` for clean recordings, up to :data:`MISMATCH_RATIO_NOISY` in noise.

    >>> _mismatch_limit(60.0), _mismatch_limit(17.0), _mismatch_limit(5.0)
    (0.92, 0.95, 0.98)
    """
    w = float(np.clip((22.0 - range_db) / 10.0, 0.0, 1.0))
    return round(MISMATCH_RATIO + w * (MISMATCH_RATIO_NOISY - MISMATCH_RATIO), 4)


def _path_cost(cost: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The DTW path and its local costs relative to each recording frame's median cost."""
    path = dtw_path(cost)
    baseline = np.median(cost, axis=1)
    return path, cost[path[:, 0], path[:, 1]] / np.maximum(baseline[path[:, 0]], 1e-6)


def _null_cost(
    cost: np.ndarray,
    ref_tl: Timeline,
    ref_idx: np.ndarray,
    step: int,
    strong: np.ndarray,
    n_shuffles: int = 3,
) -> float:
    """The best mean normalized path cost of the recording against the reference's syllables
    spliced in shuffled orders (fixed seeds; the same sounds in a wrong sequence).

    Columns of ``cost`` (compressed reference frames) are permuted syllable by syllable, so no
    new synthesis is needed.
    """
    spans = ref_tl.syllable_spans()
    # syllable k covers compressed reference columns [cuts[k], cuts[k + 1])
    frames = np.round(spans[:, 0] / HOP_S).astype(np.int64)
    cuts = np.searchsorted(ref_idx, frames) // step
    cuts = np.clip(np.r_[cuts, cost.shape[1]], 0, cost.shape[1])
    cuts[0] = 0
    keys = [s.toneless for s in ref_tl.syllables]
    kept = [k for k in range(len(spans)) if cuts[k + 1] > cuts[k]]
    segments = [np.arange(cuts[k], cuts[k + 1]) for k in kept]
    if len(segments) < 2:
        path, local = _path_cost(cost[:, ::-1])
        return float(local[strong[path[:, 0]]].mean())
    # orders that move every syllable to a place where another one stood: with repeated
    # syllables (ge ... ge ... ge) a random shuffle could leave the sequence almost unchanged
    rng = np.random.default_rng(0)
    identity = np.arange(len(segments))
    cands = [rng.permutation(len(segments)) for _ in range(24)] + [identity[::-1]]
    same = [sum(keys[kept[i]] == keys[kept[j]] for j, i in enumerate(o)) for o in cands]
    orders = [cands[i] for i in np.argsort(same, kind="stable")[:n_shuffles]]
    best = np.inf
    for order in orders:
        cols = np.concatenate([segments[i] for i in order])
        path, local = _path_cost(cost[:, cols])
        best = min(best, float(local[strong[path[:, 0]]].mean()))
    return best


def _pool(x: np.ndarray, step: int) -> np.ndarray:
    n = len(x) // step * step
    out = x[:n].reshape(-1, step, x.shape[1]).mean(axis=1)
    if n < len(x):
        out = np.vstack([out, x[n:].mean(axis=0, keepdims=True)])
    return out


def _novelty(feats: np.ndarray, energy_db: np.ndarray) -> np.ndarray:
    """Spectral change per frame boundary: distance between the mean features of the 3 frames
    before and the 3 after (normalized to a median of 1)."""
    f = (feats[:, :N_MELS] - feats[:, :N_MELS].mean(0)) / (feats[:, :N_MELS].std(0) + 1e-6)
    e = (energy_db - energy_db.mean()) / (energy_db.std() + 1e-6)
    x = np.hstack([f, 2.0 * e[:, None]])
    c = np.cumsum(np.vstack([np.zeros((1, x.shape[1])), x]), axis=0)
    n = len(x)
    idx = np.arange(n)
    lo = np.clip(idx - 3, 0, n)
    hi = np.clip(idx + 3, 0, n)
    before = (c[idx] - c[lo]) / np.maximum(idx - lo, 1)[:, None]
    after = (c[hi] - c[idx]) / np.maximum(hi - idx, 1)[:, None]
    nov = np.linalg.norm(after - before, axis=1)
    return nov / (np.median(nov) + 1e-6)


def _refine(rec_b: np.ndarray, novelty: np.ndarray) -> np.ndarray:
    """Move inner boundaries to the strongest nearby spectral change (within :data:`REFINE_S`)."""
    out = rec_b.copy()
    r = int(round(REFINE_S / HOP_S))
    offs = np.arange(-r, r + 1)
    prior = np.exp(-0.5 * (offs / (0.6 * r)) ** 2)
    n = len(novelty)
    for k in range(1, len(rec_b) - 1):
        f0 = int(round(rec_b[k] / HOP_S))
        cand = np.clip(f0 + offs, 0, n - 1)
        score = novelty[cand] * prior
        best = int(cand[int(np.argmax(score))])
        out[k] = best * HOP_S
    # keep order (a boundary may not cross its neighbours)
    for k in range(1, len(out)):
        out[k] = max(out[k], out[k - 1])
    return out


def _build_timeline(
    ref_tl: Timeline, rec_b: np.ndarray, vad: np.ndarray, duration_s: float, rate: int
) -> Timeline:
    """Phones of the reference placed at ``rec_b``, with pauses where the recording is silent.

    Leading and trailing silence become pauses; a silence of :data:`MIN_PAUSE_S` or more near
    a syllable boundary is cut out of the phones around it.
    """
    from ttvs.speech.engine import SpanBuilder

    sylls = ref_tl.syllables
    # syllable spans and initial ends in recording time (seconds)
    starts = np.zeros(len(sylls))
    ends = np.zeros(len(sylls))
    ini_end = np.full(len(sylls), np.nan)
    for k, p in enumerate(ref_tl.phones):
        if p.syllable is None:
            continue
        if p.kind == "initial" or (p.kind == "final" and not sylls[p.syllable].initial):
            starts[p.syllable] = rec_b[k]
        if p.kind == "initial":
            ini_end[p.syllable] = rec_b[k + 1]
        if p.kind == "final":
            ends[p.syllable] = rec_b[k + 1]
    # silences of the recording: long inner ones, and any leading / trailing one
    n = len(vad)
    silences = [
        (a * HOP_S, b * HOP_S)
        for a, b in _runs(~vad)
        if (b - a) * HOP_S >= MIN_PAUSE_S or a == 0 or b == n
    ]
    tol = 0.08  # a silence this close to a syllable's edge belongs to the pause beside it
    for a, b in silences:
        for k in range(len(sylls)):
            # a syllable starting just after a silence starts at its end (the speech onset),
            # one ending just before a silence ends at its start
            if b <= starts[k] <= b + tol and (k == 0 or ends[k - 1] <= a + tol):
                starts[k] = b
            if a - tol <= ends[k] <= a and (k == len(sylls) - 1 or starts[k + 1] >= b - tol):
                ends[k] = a
            if ends[k] <= a or starts[k] >= b:
                continue  # no overlap
            if starts[k] >= a - tol:  # the syllable starts in (or just before) the silence
                onset = b
                if sylls[k].initial in WEAK_INITIALS:
                    # a voiceless initial (s, sh, h, an aspirated stop) can be too weak for the
                    # voice-activity cue, in noise most of all: the DTW start is kept up to
                    # MASKED_INITIAL_S before the voiced onset
                    onset = max(starts[k], b - MASKED_INITIAL_S)
                starts[k] = min(onset, ends[k])
            elif ends[k] <= b + tol:  # it ends in (or just after) it
                ends[k] = max(a, starts[k])
            # else: a silence deep inside one syllable (a long stop closure): left alone
    spans = SpanBuilder(int(rate))
    t = 0
    n_total = timebase.seconds_to_samples(duration_s, rate)

    def smp(x: float) -> int:
        return min(n_total, max(0, timebase.seconds_to_samples(float(x), rate)))

    for k, s in enumerate(sylls):
        start = max(t, smp(starts[k]))
        end = max(start, smp(ends[k]))
        spans.pause(start - t)
        if s.initial:
            cut = smp(ini_end[k]) if np.isfinite(ini_end[k]) else start
            cut = min(max(cut, start), end)
            spans.add("initial", k, cut - start)
            start = cut
        spans.add("final", k, end - start)
        t = end
    spans.pause(n_total - t)
    return spans.timeline(sylls, "aligned")


def _confidence(
    ref_tl: Timeline, ratio: np.ndarray, phone_of_path: np.ndarray, n_syllables: int
) -> tuple[float, ...]:
    """Per syllable, from the path's local cost over the shuffled-text cost (``ratio``, per path
    step): 1 at a ratio of 0.6 or less (a close match), 0 at 1 (no better than the wrong order)."""
    syl_of_phone = np.array([-1 if p.syllable is None else p.syllable for p in ref_tl.phones])
    syl = syl_of_phone[np.clip(phone_of_path, 0, len(syl_of_phone) - 1)]
    out = []
    for k in range(n_syllables):
        m = syl == k
        r = float(ratio[m].mean()) if m.any() else 1.0
        out.append(round(float(np.clip((1.0 - r) / 0.4, 0.0, 1.0)), 3))
    return tuple(out)
