"""Audio files (via soundfile): write 16-bit PCM WAV, read any libsndfile format as mono.

>>> import tempfile, pathlib
>>> import numpy as np, soundfile
>>> p = pathlib.Path(tempfile.mkdtemp()) / "a.wav"
>>> write_wav(p, np.array([0.0, 0.5, -1.0], dtype=np.float32), 16000)
>>> soundfile.read(p, dtype="int16")[0].tolist(), soundfile.info(p).subtype
([0, 16384, -32768], 'PCM_16')
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ttvs.errors import DataFileError

from .atomic import atomic_output


def write_wav(path: str | os.PathLike[str], audio: np.ndarray, sample_rate: int) -> None:
    """Write ``audio`` as 16-bit PCM WAV (atomically).

    Parameters
    ----------
    path : str or PathLike
        Output file.
    audio : ndarray, float32, shape (n_samples,) or (n_samples, n_channels)
        Samples in [-1, 1]; values outside are clipped (vocoders overshoot 1 slightly).
    sample_rate : int
        Hz, > 0.

    Raises
    ------
    ValueError
        If the audio is not 1-D/2-D, contains NaN/inf, or the sample rate is not positive.
    OutputError
        If ``path`` cannot be written.
    """
    import soundfile  # imported here: only this writer needs it

    a = np.asarray(audio, dtype=np.float32)
    if a.ndim not in (1, 2):
        raise ValueError(f"audio must have shape (n,) or (n, channels), not {a.shape}")
    if not np.isfinite(a).all():
        raise ValueError("audio contains NaN or infinite samples")
    sr = int(sample_rate)
    if sr <= 0 or sr != sample_rate:
        raise ValueError(f"sample_rate={sample_rate!r} must be a positive integer")
    a = np.clip(a, -1.0, 1.0)
    with atomic_output(path) as tmp:
        soundfile.write(str(tmp), a, sr, subtype="PCM_16", format="WAV")


def read_audio(path: str | os.PathLike[str]) -> tuple[np.ndarray, int]:
    """Read an audio file (WAV, FLAC, OGG, ... whatever libsndfile reads) as mono float32.

    Parameters
    ----------
    path : str or PathLike
        The audio file.

    Returns
    -------
    samples : ndarray, float32, shape (n_samples,)
        In [-1, 1]; several channels are averaged to one.
    sample_rate : int
        Hz.

    Raises
    ------
    DataFileError
        If the file is missing, unreadable, not audio, or empty.
    """
    import soundfile

    p = Path(path)
    if not p.is_file():
        raise DataFileError(str(p), "file not found" if not p.exists() else "is not a file")
    try:
        data, sr = soundfile.read(str(p), dtype="float32", always_2d=True)
    except (soundfile.LibsndfileError, RuntimeError, OSError) as e:
        raise DataFileError(str(p), f"cannot read it as audio ({e}); use WAV or FLAC") from None
    if data.shape[0] == 0:
        raise DataFileError(str(p), "has no audio samples")
    mono = data.mean(axis=1, dtype=np.float32) if data.shape[1] > 1 else data[:, 0]
    return np.ascontiguousarray(mono, dtype=np.float32), int(sr)
