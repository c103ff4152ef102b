"""Reading audio files (via soundfile): any libsndfile format as mono float32 in [-1, 1].

The ``aligned`` speech engine (the user's recording) and the ``render --audio`` path both read
audio; this is the one reader.

>>> import tempfile, pathlib
>>> import numpy as np, soundfile
>>> p = pathlib.Path(tempfile.mkdtemp()) / "a.wav"
>>> soundfile.write(str(p), np.array([[0.5, -0.5], [1.5, 0.5]]), 8000, subtype="FLOAT")
>>> samples, rate = read_audio(p)
>>> samples.tolist(), rate
([0.0, 1.0], 8000)
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ttvs.errors import AudioFileError


def read_audio(path: str | os.PathLike[str]) -> tuple[np.ndarray, int]:
    """Read an audio file (WAV, FLAC, OGG, ... whatever libsndfile reads) as mono float32.

    Parameters
    ----------
    path : str or PathLike
        The audio file.

    Returns
    -------
    samples : ndarray, float32, shape (n_samples,)
        Clipped to [-1, 1] (float WAVs may exceed it); several channels are averaged to one.
    sample_rate : int
        Hz, > 0.

    Raises
    ------
    AudioFileError
        One line: the file is missing, unreadable, not audio, empty, or has NaN or infinite
        samples.
    """
    import soundfile

    p = Path(path)
    if not p.is_file():
        raise AudioFileError(p, "audio file not found" if not p.exists() else "is not a file")
    try:
        data, sr = soundfile.read(str(p), dtype="float32", always_2d=True)
    except (soundfile.LibsndfileError, RuntimeError, OSError, TypeError, ValueError) as e:
        msg = str(e).splitlines()[0] if str(e) else type(e).__name__
        raise AudioFileError(
            p, f"not a readable audio file, cannot read it ({msg}); use WAV, FLAC or OGG"
        ) from None
    if data.shape[0] == 0:
        raise AudioFileError(p, "the audio file is empty (no samples)")
    if int(sr) <= 0:
        raise AudioFileError(p, f"the sample rate {sr} Hz is not positive")
    mono = data.mean(axis=1, dtype=np.float32) if data.shape[1] > 1 else data[:, 0]
    if not np.isfinite(mono).all():
        bad = int(np.count_nonzero(~np.isfinite(mono)))
        raise AudioFileError(p, f"{bad} of {mono.size} samples are NaN or infinite")
    return np.clip(mono, -1.0, 1.0).astype(np.float32, copy=False), int(sr)


def resample(audio: np.ndarray, rate: int, target: int) -> np.ndarray:
    """``audio`` (float32, shape ``(n,)``) from ``rate`` to ``target`` Hz, polyphase (scipy).

    >>> resample(np.ones(8000, np.float32), 8000, 16000).shape
    (16000,)
    """
    if int(rate) == int(target):
        return audio.astype(np.float32, copy=False)
    from math import gcd

    from scipy.signal import resample_poly

    g = gcd(int(rate), int(target))
    return resample_poly(audio, int(target) // g, int(rate) // g).astype(np.float32)
