"""The MPEG-4 ``.fap`` text format (``shared/docs/mpeg4-fap.md`` section 5): writer and reader.

Layout::

    2.1 NAME FPS N                  header (NAME one token)
    <68 mask flags 0/1>             frame k: which FAPs have a value
    <k> <values of the masked FAPs> frame k: the frame number, then the values in FAP order

The writer produces the most portable dialect (Xface, the visage encoder, Greta and VREng all read
it): version ``2.1``, no comments, exactly 68 mask flags, the same mask on every frame, integer
values, frames 0..N-1 in order, FAPs 1 and 2 (high-level viseme/expression) never masked.

The reader is tolerant of what other tools write: ``#`` comment lines anywhere, any whitespace
(tabs, CRLF), float values, a mask that changes per frame, Greta's 69 mask flags, the 4-token FAP 1
and 6-token FAP 2 layouts (skipped), header version 2.0 to 2.2 and a name containing spaces.

>>> import tempfile, pathlib
>>> import numpy as np
>>> from ttvs.types import FapTrack
>>> values = np.zeros((2, 68)); values[1, 2] = 255.0     # FAP 3 (open_jaw) at frame 1
>>> mask = np.zeros(68, bool); mask[[2, 3]] = True         # FAPs 3 and 4
>>> p = pathlib.Path(tempfile.mkdtemp()) / "a.fap"
>>> write_fap(FapTrack(25.0, values, mask, name="demo"), p)
>>> for line in p.read_text().splitlines()[:3]:
...     print(line[:25])
2.1 demo 25 2
0 0 1 1 0 0 0 0 0 0 0 0 0
0 0 0
>>> back = read_fap(p)
>>> back.n_frames, back.fps, float(back.values[1, 2]), np.flatnonzero(back.mask).tolist()
(2, 25.0, 255.0, [2, 3])
"""

from __future__ import annotations

import logging
import math
import os
import re
from pathlib import Path

import numpy as np

from ttvs.errors import DataFileError
from ttvs.types import N_FAPS, FapTrack

from .atomic import atomic_output

logger = logging.getLogger(__name__)

#: Version written in the header (what Xface, Crystal TTVS and Greta write).
FAP_VERSION = "2.1"
#: Header versions the reader accepts. VREng divides 2.0 values by 20 for an undocumented reason;
#: no other reader does, and neither do we.
READ_VERSIONS = (2.0, 2.1, 2.2)
#: Tokens a masked FAP 1 (select1 select2 blend def) and FAP 2 (select1 intensity1 select2
#: intensity2 init_face def) take on a value line in Xface and the reference encoder.
FAP1_TOKENS, FAP2_TOKENS = 4, 6
#: How far frame numbers may run ahead of the frames actually present (gaps are held).
_MAX_LEADING_GAP = 1000
#: Frames formatted per chunk while writing (bounds memory for very long tracks).
_CHUNK_FRAMES = 4096


def round_fap(values: np.ndarray) -> np.ndarray:
    """Round FAP values to integers, half away from zero (``0.5 -> 1``, ``-0.5 -> -1``).

    Symmetric in sign, so a mirrored face gets mirrored integers (``np.rint`` rounds half to even,
    which is not symmetric around odd values). Returns int64 of the same shape.

    >>> round_fap(np.array([0.5, -0.5, 1.5, -2.4, 2.6])).tolist()
    [1, -1, 2, -2, 3]
    """
    v = np.asarray(values, dtype=np.float64)
    return (np.sign(v) * np.floor(np.abs(v) + 0.5)).astype(np.int64)


def header_name(name: str | None) -> str:
    """A header NAME that is one token: whitespace runs become ``_``; empty becomes ``ttvs``.

    >>> header_name("AU Interpolation 2")
    'AU_Interpolation_2'
    """
    cleaned = re.sub(r"\s+", "_", (name or "").strip())
    return cleaned or "ttvs"


def format_fps(fps: float) -> str:
    """FPS as written in the header: an integer when integral (``25``), else up to 10 digits.

    >>> format_fps(25.0), format_fps(29.97)
    ('25', '29.97')
    """
    f = float(fps)
    return str(int(f)) if f.is_integer() else format(f, ".10g")


def write_fap(track: FapTrack, path: str | os.PathLike[str], *, name: str | None = None) -> None:
    """Write ``track`` as an MPEG-4 ``.fap`` text file (atomically).

    Parameters
    ----------
    track : FapTrack
        ``values`` float, shape ``(n_frames, 68)`` in FAP units; ``mask`` bool, shape ``(68,)``.
        Exactly ``track.n_frames`` frames are written, numbered 0..N-1.
    path : str or PathLike
        Output file.
    name : str, optional
        Header name (default ``track.name``); made one token by :func:`header_name`.

    Notes
    -----
    Values are rounded half away from zero (:func:`round_fap`). The mask is ``track.mask`` on
    every frame, with FAPs 1 and 2 cleared: their multi-token layouts are not portable.
    Non-integral ``fps`` is written as a decimal; Xface truncates it and the visage encoder
    cannot read it, so a warning is logged.

    Raises
    ------
    ValueError
        If the track's shapes are wrong, fps is not positive, or a masked value is not finite.
    OutputError
        If ``path`` cannot be written.
    """
    values = np.asarray(track.values, dtype=np.float64)
    mask = np.asarray(track.mask, dtype=bool).copy()
    if values.ndim != 2 or values.shape[1] != N_FAPS or mask.shape != (N_FAPS,):
        raise ValueError(
            f"FapTrack must have values (n, {N_FAPS}) and mask ({N_FAPS},); "
            f"got {values.shape} and {mask.shape}"
        )
    fps = float(track.fps)
    if not (math.isfinite(fps) and fps > 0):
        raise ValueError(f"fps={fps:g} must be a positive number")
    if not fps.is_integer():
        logger.warning("fps=%g is not an integer; Xface and the visage encoder expect one", fps)
    if mask[:2].any():
        logger.debug("FAPs 1 and 2 are not written to .fap files; unmasking them")
    mask[:2] = False
    cols = np.flatnonzero(mask)
    picked = values[:, cols]
    if not np.isfinite(picked).all():
        k, j = np.argwhere(~np.isfinite(picked))[0]
        raise ValueError(f"FAP {cols[j] + 1} at frame {k} is {picked[k, j]}; cannot write it")
    ints = round_fap(picked)

    n = values.shape[0]
    mask_line = " ".join("1" if m else "0" for m in mask) + "\n"
    with atomic_output(path) as tmp, open(tmp, "w", encoding="utf-8", newline="\n") as f:
        f.write(f"{FAP_VERSION} {header_name(name or track.name)} {format_fps(fps)} {n}\n")
        for start in range(0, n, _CHUNK_FRAMES):
            block = ints[start : start + _CHUNK_FRAMES]
            frames = np.arange(start, start + block.shape[0], dtype=np.int64)
            rows = np.column_stack([frames, block]).tolist()
            f.write("".join(mask_line + " ".join(map(str, r)) + "\n" for r in rows))


def _content_lines(text: str):
    """``(line_number, stripped_line)`` of the lines that are not blank and not ``#`` comments."""
    for no, line in enumerate(text.splitlines(), start=1):
        s = line.strip()
        if s and not s.startswith("#"):
            yield no, s


def _parse_header(path: str, no: int, toks: list[str]) -> tuple[float, str, float, int]:
    if len(toks) < 3:
        raise DataFileError(
            path, f"header {_short(' '.join(toks))} must be 'VERSION NAME FPS N'", no
        )
    try:
        version = float(toks[0])
    except ValueError:
        raise DataFileError(path, f"header version {_short(toks[0])} is not a number", no) from None
    if version not in READ_VERSIONS:
        logger.warning("%s: unusual .fap version %s; reading it as 2.1", path, toks[0])
    # The name may contain spaces (Greta writes file names like "AU Interpolation_2"):
    # FPS and N are the last two tokens.
    name = " ".join(toks[1:-2])
    try:
        fps = float(toks[-2])
    except ValueError:
        raise DataFileError(path, f"header fps {_short(toks[-2])} is not a number", no) from None
    if not (math.isfinite(fps) and fps > 0):
        raise DataFileError(path, f"header fps {_short(toks[-2])} must be positive", no)
    try:
        n_header = int(toks[-1])
    except ValueError:
        raise DataFileError(
            path, f"header frame count {_short(toks[-1])} is not an integer", no
        ) from None
    if n_header < 0:
        raise DataFileError(path, f"header frame count {n_header} is negative", no)
    return version, name, fps, n_header


def _parse_mask(path: str, no: int, toks: list[str]) -> np.ndarray:
    if len(toks) not in (N_FAPS, N_FAPS + 1):
        raise DataFileError(
            path, f"mask line has {len(toks)} flags; expected {N_FAPS} (or 69 from Greta)", no
        )
    bad = [t for t in toks if t not in ("0", "1")]
    if bad:
        raise DataFileError(path, f"mask flag {_short(bad[0])} is not 0 or 1", no)
    return np.array([t == "1" for t in toks], dtype=bool)


def _value_layout(path: str, no: int, m: np.ndarray, n_tokens: int) -> np.ndarray:
    """Token index (after the frame number) of each masked FAP 3..68, or -1; checks the count.

    Two layouts exist: FAP 1 / FAP 2 taking 4 / 6 tokens (Xface, reference encoder) or 1 each
    (Greta). Greta's 69th mask flag is a spare slot whose value, if masked, comes last.
    """
    widths = np.ones(m.shape[0], dtype=np.int64)
    candidates = []
    for w1, w2 in ((FAP1_TOKENS, FAP2_TOKENS), (1, 1)):
        widths[0], widths[1] = w1, w2
        if 1 + int((widths * m).sum()) == n_tokens:
            candidates.append(widths.copy())
        if not (m[0] or m[1]):
            break  # both layouts agree
    if not candidates:
        widths[0], widths[1] = FAP1_TOKENS, FAP2_TOKENS
        expected = 1 + int((widths * m).sum())
        raise DataFileError(
            path,
            f"value line has {n_tokens} tokens; its mask announces {expected} "
            f"(frame number + {int(m.sum())} FAPs)",
            no,
        )
    w = candidates[0] * m
    start = np.cumsum(w) - w  # token offset of each mask entry (0 = first after the frame number)
    idx = np.where(m, start, -1)[:N_FAPS]
    idx[:2] = -1  # FAP 1 / FAP 2 fields are skipped
    return idx


def read_fap(path: str | os.PathLike[str]) -> FapTrack:
    """Read an MPEG-4 ``.fap`` text file written by ttvs, Xface, Crystal TTVS, Greta or VREng.

    Parameters
    ----------
    path : str or PathLike
        The file.

    Returns
    -------
    FapTrack
        ``values`` float64 ``(n_frames, 68)``: in each frame a FAP not masked in that frame is 0
        (neutral; Xface's rule); ``mask`` bool ``(68,)``: the union of the frames' masks without
        FAPs 1 and 2 (their high-level fields are skipped); ``fps`` and ``name`` from the header.
        Frames are placed at their frame numbers; a frame number missing from the file repeats
        the frame before it (a warning is logged).

    Raises
    ------
    DataFileError
        If the file is missing, not text, or malformed; the message gives the line number.
    """
    p = Path(path)
    spath = str(p)
    try:
        data = p.read_bytes()
    except FileNotFoundError:
        raise DataFileError(spath, "file not found") from None
    except IsADirectoryError:
        raise DataFileError(spath, "is a directory, not a .fap file") from None
    except OSError as e:
        raise DataFileError(spath, f"cannot read: {e.strerror or e}") from None
    if b"\0" in data[:4096]:
        raise DataFileError(spath, "is a binary file, not a text .fap file")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        text = data.decode("latin-1")  # header names from Windows tools

    lines = _content_lines(text)
    first = next(lines, None)
    if first is None:
        raise DataFileError(spath, "empty file; expected a 'VERSION NAME FPS N' header")
    _version, name, fps, n_header = _parse_header(spath, first[0], first[1].split())

    numbers: list[int] = []
    rows: list[np.ndarray] = []
    union = np.zeros(N_FAPS, dtype=bool)
    mask_cache: dict[str, np.ndarray] = {}  # mask lines repeat: parse each distinct one once
    layout_cache: dict[tuple[bytes, int], tuple[np.ndarray, np.ndarray]] = {}
    for mask_no, mask_line in lines:
        m = mask_cache.get(mask_line)
        if m is None:
            m = mask_cache[mask_line] = _parse_mask(spath, mask_no, mask_line.split())
        nxt = next(lines, None)
        if nxt is None:
            raise DataFileError(spath, "mask line without a value line after it", mask_no)
        no, toks = nxt[0], nxt[1].split()
        key = (m.tobytes(), len(toks))
        if key not in layout_cache:
            idx = _value_layout(spath, no, m, len(toks))
            cols = np.flatnonzero(idx >= 0)
            layout_cache[key] = (cols, idx[cols] + 1)
        cols, tok_idx = layout_cache[key]
        try:
            frame_no = int(toks[0])
        except ValueError:
            raise DataFileError(
                spath, f"frame number {_short(toks[0])} is not an integer", no
            ) from None
        if frame_no < 0 or (numbers and frame_no <= numbers[-1]):
            after = f" after frame {numbers[-1]}" if numbers else ""
            raise DataFileError(spath, f"frame number {frame_no} out of order{after}", no)
        if frame_no > 2 * len(numbers) + _MAX_LEADING_GAP:
            # Gaps are filled by holding; a wild frame number must not allocate gigabytes.
            raise DataFileError(
                spath,
                f"frame number {frame_no} is far beyond the {len(numbers)} frames before it",
                no,
            )
        row = np.zeros(N_FAPS, dtype=np.float64)
        try:
            row[cols] = [float(toks[i]) for i in tok_idx]
        except ValueError:
            bad = next(t for t in (toks[i] for i in tok_idx) if not _is_float(t))
            raise DataFileError(spath, f"value {_short(bad)} is not a number", no) from None
        if not np.isfinite(row).all():
            raise DataFileError(spath, "value is not finite", no)
        union[cols] = True
        numbers.append(frame_no)
        rows.append(row)

    if not rows:
        raise DataFileError(spath, "no frames after the header")
    n = numbers[-1] + 1
    values = np.empty((n, N_FAPS), dtype=np.float64)
    present = np.zeros(n, dtype=bool)
    present[numbers] = True
    values[numbers] = np.array(rows)
    if not present.all():
        logger.warning(
            "%s: %d frame numbers missing; holding the frame before", spath, n - len(rows)
        )
        # Each missing frame takes the last present frame before it (the first present one for
        # frames before it).
        src = np.maximum.accumulate(np.where(present, np.arange(n), -1))
        src[src < 0] = numbers[0]
        values = values[src]
    if n != n_header:
        logger.warning("%s: header says %d frames, file has %d", spath, n_header, n)
    return FapTrack(fps=fps, values=values, mask=union, name=name or p.stem)


def _short(token: str, limit: int = 40) -> str:
    """``repr(token)`` cut to ``limit`` characters: a 500-digit token keeps the error one line.

    >>> _short("9" * 100)
    "'99999999999999999999999999999999999...'"
    """
    r = repr(token)
    return r if len(r) <= limit else r[: limit - 4] + "...'"


def _is_float(token: str) -> bool:
    try:
        float(token)
    except ValueError:
        return False
    return True
