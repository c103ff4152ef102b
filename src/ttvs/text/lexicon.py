"""jieba's word frequencies and pypinyin's phrase readings as SQLite files, read per word.

Loading them whole costs most of a short command's start-up (``ttvs pinyin 你好``): jieba's
cache unmarshals 0.5 million entries (0.6 s) and pypinyin's phrase module 0.4 million (0.25 s),
to look up a few dozen words. Here each table is copied once into an SQLite file under the user
cache dir (``platformdirs.user_cache_dir("ttvs")``, named by the source file's size and
modification time and the library's version) and looked up word by word through a
:class:`Lexicon` mapping, which keeps every answer (found or not) in memory: a long-running
process (the server, a batch worker) soon asks SQLite nothing.

The mappings hold exactly the libraries' entries, so segmentation and readings are the same as
with the loaded dictionaries (tests compare them). When the cache cannot be written or read,
callers fall back to the libraries' own loading (:func:`jieba_freq` and :func:`phrases` return
None).
"""

from __future__ import annotations

import json
import logging
import os
import sqlite3
import sys
import threading
from collections.abc import Callable, Iterator, MutableMapping
from functools import cache
from pathlib import Path
from typing import Any

log = logging.getLogger(__name__)

#: Bump when the file layout changes (old files are then ignored).
_FORMAT = 1
#: Answers kept in memory at most (then the memo starts over; hits only cost a query again).
_MEMO_MAX = 2_000_000
_MISSING = object()


class Lexicon(MutableMapping):
    """A str -> value mapping over one SQLite table ``t(k TEXT PRIMARY KEY, v)``.

    Reads go to SQLite once per key; writes (jieba's ``add_word``) stay in memory and win over
    the file. ``decode`` turns a stored value back into the library's (JSON text -> lists).
    """

    def __init__(self, path: Path, decode: Callable[[Any], Any] | None = None) -> None:
        self._path = path
        self._decode = decode
        self._memo: dict[str, Any] = {}  # answers read from the file (found or _MISSING)
        self._writes: dict[str, Any] = {}  # set or deleted (_MISSING) in this process
        self._connect()

    def _connect(self) -> None:
        self._pid = os.getpid()
        self._db = sqlite3.connect(
            f"file:{self._path}?mode=ro&immutable=1", uri=True, check_same_thread=False
        )
        self._lock = threading.Lock()  # one connection, shared by the server's threads

    def _query(self, sql: str, args: tuple = ()) -> list[tuple]:
        if os.getpid() != self._pid:  # a forked worker: SQLite connections do not survive fork
            self._connect()
        with self._lock:
            return self._db.execute(sql, args).fetchall()

    def _fetch(self, key: str) -> Any:
        if key in self._writes:
            return self._writes[key]
        v = self._memo.get(key, self)
        if v is not self:
            return v
        rows = self._query("SELECT v FROM t WHERE k = ?", (key,))
        row = rows[0] if rows else None
        v = _MISSING if row is None else (self._decode(row[0]) if self._decode else row[0])
        if len(self._memo) >= _MEMO_MAX:
            self._memo = {}
        self._memo[key] = v
        return v

    def __getitem__(self, key: str) -> Any:
        v = self._fetch(key) if isinstance(key, str) else _MISSING
        if v is _MISSING:
            raise KeyError(key)
        return v

    def __contains__(self, key: object) -> bool:
        return isinstance(key, str) and self._fetch(key) is not _MISSING

    def get(self, key: str, default: Any = None) -> Any:
        v = self._fetch(key) if isinstance(key, str) else _MISSING
        return default if v is _MISSING else v

    def __setitem__(self, key: str, value: Any) -> None:
        self._writes[key] = value

    def __delitem__(self, key: str) -> None:
        if key not in self:
            raise KeyError(key)
        self._writes[key] = _MISSING

    def __iter__(self) -> Iterator[str]:
        keys = [k for (k,) in self._query("SELECT k FROM t")]
        for k in keys:
            if self._writes.get(k) is not _MISSING:
                yield k
        stored = set(keys)
        for k, v in list(self._writes.items()):
            if v is not _MISSING and k not in stored:
                yield k

    def __len__(self) -> int:
        return sum(1 for _ in self)


def cache_dir() -> Path:
    """``platformdirs.user_cache_dir("ttvs")`` (``TTVS_CACHE_DIR`` overrides it)."""
    env = os.environ.get("TTVS_CACHE_DIR")
    if env:
        return Path(env)
    import platformdirs

    return Path(platformdirs.user_cache_dir("ttvs"))


def _stamp(source: Path, version: str) -> str:
    st = source.stat()
    return f"{version}-{st.st_size}-{st.st_mtime_ns}-f{_FORMAT}"


def _build(path: Path, rows: Iterator[tuple[str, Any]], meta: dict[str, Any]) -> None:
    """Write the table to a temporary file beside ``path`` and rename it (atomic)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with sqlite3.connect(tmp) as db:
            db.execute("PRAGMA journal_mode = OFF")
            db.execute("PRAGMA synchronous = OFF")
            db.execute("CREATE TABLE t (k TEXT PRIMARY KEY, v) WITHOUT ROWID")
            db.executemany("INSERT INTO t VALUES (?, ?)", rows)
            db.execute("CREATE TABLE meta (k TEXT PRIMARY KEY, v)")
            db.executemany(
                "INSERT INTO meta VALUES (?, ?)", [(k, json.dumps(v)) for k, v in meta.items()]
            )
        db.close()
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def _open(name: str, build: Callable[[Path], None], decode=None) -> tuple[Lexicon, dict] | None:
    path = cache_dir() / name
    try:
        if not path.is_file():
            log.info("building %s (once)", path)
            build(path)
        lex = Lexicon(path, decode)
        meta = {k: json.loads(v) for k, v in lex._query("SELECT k, v FROM meta")}
        return lex, meta
    except (OSError, sqlite3.Error) as exc:
        log.warning(
            "cannot use the dictionary cache %s (%s): loading the dictionary whole", path, exc
        )
        return None


@cache
def jieba_freq() -> tuple[MutableMapping, int] | None:
    """jieba's default dictionary as ``(FREQ, total)`` (what ``Tokenizer.initialize`` sets), or
    None when the cache is unusable."""
    import jieba

    source = Path(jieba.__file__).parent / jieba.DEFAULT_DICT_NAME
    name = f"jieba-{_stamp(source, str(getattr(jieba, '__version__', '0')))}.sqlite"

    def build(path: Path) -> None:
        tk = jieba.Tokenizer()
        with open(source, "rb") as f:
            freq, total = tk.gen_pfdict(f)
        _build(path, iter(freq.items()), {"total": total})

    opened = _open(name, build)
    if opened is None:
        return None
    lex, meta = opened
    return lex, int(meta["total"])


def module_table(module: str, attr: str, dist: str, data: str | None = None):
    """The dict ``module.attr`` (values JSON-serializable) as a :class:`Lexicon`, or None.

    The file is named by ``dist``'s version and the size and modification time of the module's
    file (or of ``data``, a file beside it that the module loads).
    """
    import importlib.metadata
    import importlib.util

    # the top-level package's spec only: find_spec of a submodule would import its package
    top, _, rest = module.partition(".")
    spec = importlib.util.find_spec(top)
    if spec is None or not spec.submodule_search_locations:
        return None
    source = Path(list(spec.submodule_search_locations)[0], *rest.split(".")).with_suffix(".py")
    if data is not None:
        source = source.with_name(data)
    name = f"{module}.{attr}-{_stamp(source, importlib.metadata.version(dist))}.sqlite"

    def build(path: Path) -> None:
        import importlib

        table = getattr(importlib.import_module(module), attr)
        rows = ((k, json.dumps(v, ensure_ascii=False)) for k, v in table.items())
        _build(path, rows, {})

    opened = _open(name, build, decode=json.loads)
    return None if opened is None else opened[0]


@cache
def phrases() -> MutableMapping | None:
    """pypinyin's ``phrases_dict`` (word -> readings, a list per character), or None."""
    return module_table("pypinyin.phrases_dict", "phrases_dict", "pypinyin", "phrases_dict.json")


def import_jieba():
    """``import jieba`` without ``pkg_resources`` (its import alone costs 0.25 s; jieba then
    opens its data files by path, which is what pkg_resources did for it)."""
    if "jieba" in sys.modules or "pkg_resources" in sys.modules:
        import jieba

        return jieba
    sys.modules["pkg_resources"] = None  # type: ignore[assignment]  # ImportError inside jieba
    try:
        import jieba
    finally:
        del sys.modules["pkg_resources"]
    return jieba
