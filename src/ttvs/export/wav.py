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

from ttvs.errors import OutputError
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
    with atomic_output(path) as tmp, open(tmp, "w+b", buffering=0) as fh:
        # libsndfile reports a failed write as "System error."; writing through an unbuffered
        # Python file keeps the real reason (ENOSPC: "No space left on device") for one line
        out = _RecordedFile(fh)
        try:
            soundfile.write(out, a, sr, subtype="PCM_16", format="WAV")
        except (soundfile.LibsndfileError, RuntimeError, AssertionError) as e:
            # soundfile asserts that every frame was written: a short write is a failed one
            if out.error is not None:
                raise out.error from None
            raise OutputError(f"cannot write {os.fspath(path)!r}: {e or 'short write'}") from None
        if out.error is not None:
            raise out.error


class _RecordedFile:
    """A binary file whose first write error is kept (libsndfile's callbacks swallow it)."""

    def __init__(self, f) -> None:
        self._f = f
        self.error: OSError | None = None

    def write(self, data) -> int:
        view = memoryview(data).cast("B")
        done = 0
        try:
            while done < len(view):  # a raw write may be short: the next one says why
                done += self._f.write(view[done:])
        except OSError as e:
            self.error = self.error or e
        return done

    def read(self, n: int = -1) -> bytes:
        return self._f.read(n)

    def seek(self, offset: int, whence: int = 0) -> int:
        try:
            return self._f.seek(offset, whence)
        except OSError as e:
            self.error = self.error or e
            return -1

    def tell(self) -> int:
        return self._f.tell()

    def flush(self) -> None:
        try:
            self._f.flush()
        except OSError as e:
            self.error = self.error or e


__all__ = ["read_audio", "write_wav"]
