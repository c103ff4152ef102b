"""Audio files (via soundfile): write 16-bit PCM WAV; :func:`read_audio` (the kernel's) reads
any libsndfile format as mono.

>>> import tempfile, pathlib
>>> import numpy as np, soundfile
>>> p = pathlib.Path(tempfile.mkdtemp()) / "a.wav"
>>> write_wav(p, np.array([0.0, 0.5, -1.0], dtype=np.float32), 16000)
>>> soundfile.read(p, dtype="int16")[0].tolist(), soundfile.info(p).subtype
([0, 16384, -32768], 'PCM_16')
"""

from __future__ import annotations

import os

import numpy as np

from ttvs.kernel.audio import read_audio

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


__all__ = ["read_audio", "write_wav"]
