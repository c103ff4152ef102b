"""Compatibility: the names of the former single-module server, now in :mod:`ttvs.web`'s modules.

New code imports from the modules themselves (``ttvs.web.app``, ``ttvs.web.service``, ...).
"""

from ttvs.web.app import create_app, serve
from ttvs.web.cache import LRU, FileCache, deep_nbytes
from ttvs.web.errors import ApiError
from ttvs.web.ids import ID_RE, MEDIA_TYPES, RESULT_RE, Ids
from ttvs.web.jobs import JobLimiter
from ttvs.web.limits import API, NOT_OVER_HTTP, STATIC_DIR, Limits
from ttvs.web.middleware import BodyGuard
from ttvs.web.profiles import dict_to_toml
from ttvs.web.results import EYELID_FAPS, Result, display_dict, encode_track
from ttvs.web.schemas import SpeakRequest, VideoRequest
from ttvs.web.service import Service, web_engines
from ttvs.web.stream import split_sentences
from ttvs.web.uploads import sniff_image

__all__ = [
    "API",
    "EYELID_FAPS",
    "ID_RE",
    "LRU",
    "MEDIA_TYPES",
    "NOT_OVER_HTTP",
    "RESULT_RE",
    "STATIC_DIR",
    "ApiError",
    "BodyGuard",
    "FileCache",
    "Ids",
    "JobLimiter",
    "Limits",
    "Result",
    "Service",
    "SpeakRequest",
    "VideoRequest",
    "deep_nbytes",
    "create_app",
    "dict_to_toml",
    "display_dict",
    "encode_track",
    "serve",
    "sniff_image",
    "split_sentences",
    "web_engines",
]
