"""The 26 viseme vectors (package data ``visemes.toml``) and user profiles that override them.

A **viseme profile** is a TOML file (UTF-8) overriding any of the 26 vectors, for personal mouth
shapes (the paper's point (3)). Two forms, mixable in one file:

.. code-block:: toml

    # override some FAPs of one viseme (the others keep their default values)
    [F_a]
    "3" = 560          # open_jaw, FAP units
    "5" = -720
    note = "wider a"   # optional free text, ignored

    # or give a whole vector: exactly 28 numbers, in the order of ttvs.types.VISEME_FAPS
    # (3 4 5 6 7 8 9 10 11 12 13 14 16 17 44 45 46 47 51 52 53 54 55 56 57 58 59 60)
    F_u = [180, -160, -270, -180, -180, -80, -80, -200, -200, -50, -50, 60, 170, 180,
           -240, 0, 0, 0, -190, -180, -120, -120, -150, -150, -150, -150, -10, -10]

Keys are viseme ids (:data:`VISEME_IDS`); FAP keys are the FAP numbers as strings. Values must be
finite numbers inside the FAP's plausible range (the ``limits`` of ``visemes.toml``, Greta's
editor ranges). A wrong viseme id, an unknown FAP number, a missing or non-numeric value, a vector
of the wrong length, an out-of-range value, or an unreadable or corrupt file raises
:class:`~ttvs.errors.DataFileError` naming the file and the row.

>>> table = load_visemes()
>>> len(table), float(table["F_a"][0])
(26, 510.0)
"""

from __future__ import annotations

import logging
import math
import tomllib
from collections.abc import Iterator, Mapping
from functools import cache
from pathlib import Path

import numpy as np

from ttvs.errors import DataFileError
from ttvs.resources import load_toml
from ttvs.types import VISEME_FAPS

logger = logging.getLogger(__name__)

#: The 26 viseme ids of spec section 2: 14 initial classes, 11 final shapes, and REST.
VISEME_IDS: tuple[str, ...] = (
    "I_bpm", "I_f", "I_dtn", "I_l", "I_gkh", "I_jqx", "I_zhchshr", "I_zcs",
    "I_dtn_u", "I_l_u", "I_gkh_u", "I_jqx_u", "I_zhchshr_u", "I_zcs_u",
    "F_a", "F_ai", "F_ao", "F_o", "F_ou", "F_e", "F_ei", "F_er", "F_i", "F_u", "F_v",
    "REST",
)  # fmt: skip

_DATA = "visemes.toml"
_FILE = f"ttvs/data/{_DATA}"
_FAP_INDEX = {f: i for i, f in enumerate(VISEME_FAPS)}
_NOTE_KEYS = frozenset({"note"})


class VisemeTable(Mapping[str, np.ndarray]):
    """Read-only mapping viseme id -> FAP vector, float64, shape ``(28,)`` (order of VISEME_FAPS).

    Attributes
    ----------
    matrix : ndarray, float64, shape (26, 28)
        All vectors, rows in :data:`VISEME_IDS` order (read-only).
    sources : Mapping[str, str]
        Short provenance of each row (``"paper table 4"``, ``"Crystal.TTVS d1, ..."``, ...).
    profile : str or None
        The profile file applied, if any.
    """

    def __init__(
        self, matrix: np.ndarray, sources: Mapping[str, str], profile: str | None = None
    ) -> None:
        m = np.array(matrix, dtype=np.float64)
        if m.shape != (len(VISEME_IDS), len(VISEME_FAPS)):
            raise ValueError(f"viseme matrix must be (26, 28), got {m.shape}")
        m.flags.writeable = False
        self.matrix = m
        self.sources = dict(sources)
        self.profile = profile
        # Row views share the read-only buffer: keyframes can reference them without copying.
        self._rows = {vid: m[i] for i, vid in enumerate(VISEME_IDS)}

    def __getitem__(self, viseme: str) -> np.ndarray:
        return self._rows[viseme]

    def __iter__(self) -> Iterator[str]:
        return iter(VISEME_IDS)

    def __len__(self) -> int:
        return len(VISEME_IDS)

    def __repr__(self) -> str:
        extra = f", profile={self.profile!r}" if self.profile else ""
        return f"VisemeTable(26 visemes x 28 FAPs{extra})"


def fap_limits() -> dict[int, tuple[float, float]]:
    """Plausible range ``(lo, hi)`` of each of the 28 viseme FAPs (Greta's editor ranges)."""
    raw = load_toml(_DATA).get("limits", {})
    return {f: (float(raw[str(f)][0]), float(raw[str(f)][1])) for f in VISEME_FAPS}


@cache
def _default_table() -> VisemeTable:
    data = load_toml(_DATA)
    if list(data.get("fap_order", [])) != list(VISEME_FAPS):
        raise DataFileError(_FILE, "fap_order must equal ttvs.types.VISEME_FAPS", "fap_order")
    rows = data.get("visemes", {})
    if set(rows) != set(VISEME_IDS):
        bad = sorted(set(rows) ^ set(VISEME_IDS))
        raise DataFileError(_FILE, f"must define exactly the 26 viseme ids; differs in {bad}")
    limits = fap_limits()
    matrix = np.empty((len(VISEME_IDS), len(VISEME_FAPS)))
    sources = {}
    for i, vid in enumerate(VISEME_IDS):
        row = rows[vid]
        matrix[i] = _vector(row.get("faps"), _FILE, f"visemes.{vid}", limits)
        sources[vid] = str(row.get("source", ""))
    return VisemeTable(matrix, sources)


#: Largest profile file read (bytes): 26 vectors of 28 numbers need about 10 KB.
MAX_PROFILE_BYTES = 256 * 1024
#: Deepest nesting a profile may have: [viseme] table -> FAP key, or viseme -> list of numbers.
MAX_PROFILE_DEPTH = 4


def _short(value: object, limit: int = 40) -> str:
    """``repr(value)`` cut to ``limit`` characters (a 400-digit number or a huge table stays one
    readable line)."""
    try:
        r = repr(value)
    except (RecursionError, ValueError):  # too deep, or an int over Python's str-digit limit
        return f"<{type(value).__name__}>"
    return r if len(r) <= limit else r[: limit - 3] + "..."


def _number(value: object, file: str, where: str, fap: int, limits) -> float:
    # bool is an int subclass in Python: `true` in TOML is not a FAP value.
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise DataFileError(file, f"FAP {fap} value {_short(value)} is not a number", where)
    try:
        v = float(value)
    except OverflowError:  # an integer of hundreds of digits: out of range, below
        v = math.inf if value > 0 else -math.inf
    lo, hi = limits[fap]
    if isinstance(value, float) and not math.isfinite(v):
        raise DataFileError(file, f"FAP {fap} value {_short(value)} is not finite", where)
    if not lo <= v <= hi:
        raise DataFileError(
            file,
            f"FAP {fap} value {_short(value)} is outside its plausible range [{lo:g}, {hi:g}]",
            where,
        )
    return v


def _vector(values: object, file: str, where: str, limits) -> np.ndarray:
    if not isinstance(values, list):
        raise DataFileError(file, f"expected a list of {len(VISEME_FAPS)} FAP values", where)
    if len(values) != len(VISEME_FAPS):
        raise DataFileError(
            file,
            f"expected {len(VISEME_FAPS)} FAP values (FAPs {', '.join(map(str, VISEME_FAPS))}), "
            f"got {len(values)}",
            where,
        )
    return np.array(
        [_number(v, file, where, f, limits) for f, v in zip(VISEME_FAPS, values, strict=True)]
    )


def _depth(data: object) -> int:
    """Nesting depth of parsed TOML (a scalar is 0), without recursion."""
    deepest = 0
    stack = [(data, 0)]
    while stack:
        node, d = stack.pop()
        if isinstance(node, dict):
            node = list(node.values())
        if isinstance(node, list):
            d += 1
            deepest = max(deepest, d)
            if d <= MAX_PROFILE_DEPTH:  # deeper is refused anyway: stop walking
                stack.extend((x, d) for x in node)
    return deepest


def _read_profile(path: Path) -> dict:
    try:
        with open(path, "rb") as f:
            raw = f.read(MAX_PROFILE_BYTES + 1)
    except OSError as exc:
        raise DataFileError(path, f"cannot read viseme profile: {exc.strerror or exc}") from None
    if len(raw) > MAX_PROFILE_BYTES:
        raise DataFileError(
            path,
            f"viseme profile is larger than {MAX_PROFILE_BYTES // 1024} KiB; a profile of "
            "all 26 vectors takes about 10 KB",
        )
    try:
        data = tomllib.loads(raw.decode("utf-8"))
    except UnicodeDecodeError:
        raise DataFileError(path, "viseme profile is not UTF-8 text") from None
    except tomllib.TOMLDecodeError as exc:
        raise DataFileError(path, f"not a valid TOML viseme profile: {exc}") from None
    except RecursionError:  # arrays or inline tables nested thousands deep
        data = None
    if data is None or _depth(data) > MAX_PROFILE_DEPTH:
        raise DataFileError(
            path,
            f"viseme profile is nested more than {MAX_PROFILE_DEPTH} levels deep; a profile "
            "has [viseme] tables of FAP = value, or viseme = [28 values]",
        )
    return data


def _apply_profile(base: VisemeTable, path: Path) -> VisemeTable:
    data = _read_profile(path)
    limits = fap_limits()
    matrix = base.matrix.copy()
    sources = dict(base.sources)
    row_of = {vid: i for i, vid in enumerate(VISEME_IDS)}
    for vid, entry in data.items():
        if vid not in row_of:
            raise DataFileError(
                path, f"unknown viseme id {_short(vid)}; use one of: {', '.join(VISEME_IDS)}", vid
            )
        i = row_of[vid]
        if isinstance(entry, list):
            matrix[i] = _vector(entry, str(path), vid, limits)
        elif isinstance(entry, dict):
            for key, value in entry.items():
                if key in _NOTE_KEYS:
                    continue
                try:
                    fap = int(key)
                except ValueError:
                    fap = -1
                if fap not in _FAP_INDEX:
                    raise DataFileError(
                        path,
                        f"unknown FAP {_short(key)}; a viseme has FAPs "
                        + ", ".join(map(str, VISEME_FAPS)),
                        f"{vid}.{key}",
                    )
                matrix[i, _FAP_INDEX[fap]] = _number(value, str(path), f"{vid}.{key}", fap, limits)
        else:
            raise DataFileError(
                path,
                f"expected a [{vid}] table of FAPs or a list of 28 values, got {_short(entry)}",
                vid,
            )
        sources[vid] = f"profile {path.name}"
        logger.debug("profile %s overrides %s", path, vid)
    return VisemeTable(matrix, sources, profile=str(path))


def load_visemes(profile: str | Path | None = None) -> VisemeTable:
    """The 26 viseme vectors, optionally overridden by a user profile.

    Parameters
    ----------
    profile : str or Path, optional
        A TOML viseme profile (format in the module docstring); None for the built-in table.

    Returns
    -------
    VisemeTable
        Read-only mapping viseme id -> float64 array of shape ``(28,)`` in FAP units.

    Raises
    ------
    DataFileError
        The profile (or the package table) is unreadable or invalid; the message names the row.
    """
    base = _default_table()
    if profile is None or str(profile) == "":
        return base
    return _apply_profile(base, Path(profile))
