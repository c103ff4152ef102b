"""Loads the package's data files (``ttvs/data``) through importlib.resources, validated, cached."""

from __future__ import annotations

import csv
import io
import tomllib
from dataclasses import dataclass
from functools import cache
from importlib import resources
from typing import Any

from ttvs.errors import DataFileError


def data_path(name: str):
    """A traversable for ``ttvs/data/<name>`` (use ``as_file`` for a real path)."""
    return resources.files("ttvs").joinpath("data", *name.split("/"))


def read_text(name: str) -> str:
    """The text of data file ``name`` (UTF-8)."""
    try:
        return data_path(name).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise DataFileError(f"ttvs/data/{name}", "package data file is missing") from None


def read_bytes(name: str) -> bytes:
    """The bytes of data file ``name``."""
    try:
        return data_path(name).read_bytes()
    except FileNotFoundError:
        raise DataFileError(f"ttvs/data/{name}", "package data file is missing") from None


@cache
def load_toml(name: str) -> dict[str, Any]:
    """Parse data file ``name`` as TOML (cached; do not mutate the result)."""
    try:
        return tomllib.loads(read_text(name))
    except tomllib.TOMLDecodeError as exc:
        raise DataFileError(f"ttvs/data/{name}", str(exc)) from None


def read_csv(name: str) -> list[dict[str, str]]:
    """Rows of data file ``name`` as dicts; lines starting with ``#`` are comments."""
    lines = [ln for ln in read_text(name).splitlines() if ln and not ln.startswith("#")]
    return list(csv.DictReader(io.StringIO("\n".join(lines))))


@dataclass(frozen=True, slots=True)
class FapInfo:
    """One row of ``faps.csv``: an MPEG-4 FAP."""

    fap: int  #: 1..68
    name: str
    unit: str  #: ``MNS``, ``MW``, ``ENS``, ``ES``, ``IRISD``, ``AU`` or ``-``
    bidirectional: bool
    direction: str  #: ``up``, ``down``, ``left``, ``right``, ``forward``, ...
    dx: int  #: image-x component of the positive direction (-1, 0, 1)
    dy: int  #: image-y component (-1, 0, 1; y down)
    fdp: str  #: feature point(s) it moves, ``"2.1"``; ``;``-separated when several
    group: int
    viseme: bool  #: one of the 28 viseme FAPs


@cache
def fap_table() -> tuple[FapInfo, ...]:
    """The 68 FAPs in order (FAP 1 first)."""
    rows = []
    for r in read_csv("faps.csv"):
        rows.append(
            FapInfo(
                fap=int(r["fap"]),
                name=r["name"],
                unit=r["unit"],
                bidirectional=r["ub"] == "B",
                direction=r["dir"],
                dx=int(r["dx"]),
                dy=int(r["dy"]),
                fdp=r["fdp"],
                group=int(r["group"]),
                viseme=r["viseme"] == "1",
            )
        )
    if [r.fap for r in rows] != list(range(1, 69)):
        raise DataFileError("ttvs/data/faps.csv", "must list FAPs 1..68 in order")
    return tuple(rows)
