"""The server's limits and its fixed names (API prefix, static folder, engines not offered)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ttvs import pipeline

#: Prefix of every API route.
API = "/api/v1"
#: The page, its script and style (served under ``/static``).
STATIC_DIR = Path(__file__).resolve().parent / "static"
#: Engines not offered over HTTP: those that declare they read the user's files by path
#: (``aligned``: audio and alignment).
NOT_OVER_HTTP = frozenset(pipeline.engine_names()) - frozenset(pipeline.server_engines())


@dataclass(frozen=True)
class Limits:
    """Every limit of the server (documented in :mod:`ttvs.web`); keywords of ``create_app``."""

    max_text_chars: int = 2000
    max_stream_chars: int = 20000
    max_json_bytes: int = 256 * 1024
    max_profile_chars: int = 64 * 1024
    max_upload_bytes: int = 10 * 1024 * 1024
    max_upload_pixels: int = 40_000_000
    max_face_pixels: int = 16_000_000
    max_jobs: int = 2
    max_queue: int = 16
    timeout_s: float = 60.0
    video_timeout_s: float = 120.0
    max_video_s: float = 60.0
    cache_entries: int = 4096
    memory_bytes: int = 256 * 1024 * 1024
    cache_bytes: int = 256 * 1024 * 1024
    max_faces: int = 16
    body_timeout_s: float = 30.0
    max_recording_bytes: int = 32 * 1024 * 1024
    max_recording_s: float = 60.0
