"""``ttvs batch``: thousands of jobs on local worker processes or a Ray cluster, resumable.

A job file is JSON Lines, one job per line::

    {"id": "lesson-01", "text": "你好", "outputs": ["mp4", "fap", "json"], "engine": "espeak"}

with the animation and speech options of the web API's body under the same names (every field of
:class:`~ttvs.pipeline.AnimationParams`, ``engine``, ``rate``, ``pitch``, ``energy``) plus
``face`` (a face JSON or photo path; default face when absent), ``size``, ``framing`` and
``view`` (front, side or both, as ``ttvs say --view``) for videos. Outputs go to
``OUTDIR/<id>.<ext>`` and are byte-identical to what the single commands write for the same
options (``ttvs say``, ``speak``, ``fap``); ``OUTDIR/results.jsonl`` gets one line per job:
``{"id", "status": "ok"|"error", "outputs", "error", "seconds", "job"}``.

Robustness: a bad job is reported and the others go on; a rerun skips jobs whose line is
unchanged (``job`` is a hash of it) and whose outputs are all there, and redoes failed or
changed ones; a job running over ``timeout_s`` has its worker killed (and replaced) and is
reported; Ctrl-C stops the workers, removes their temporary files and leaves the results of the
finished jobs; memory is bounded by the number of workers, whatever the number of jobs (the job
file is read line by line).

Workers load the neural voice, the text front end and the faces once per process (a pool of
processes locally, an actor pool on Ray), never per job. On Ray the actors write a job's files in
a temporary folder on their own node and return the bytes; the driver writes them into
``OUTDIR`` atomically, so no shared storage is needed.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import logging
import multiprocessing as mp
import os
import re
import shutil
import signal
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from multiprocessing.connection import wait as wait_connections
from pathlib import Path
from typing import Any

from ttvs import export, pipeline
from ttvs.errors import RangeError, TtvsError, UsageError, one_line
from ttvs.types import SpeechOptions

_LOGGER = logging.getLogger(__name__)

#: Videos a job may ask for (one per job); the other outputs come from the exporter registry.
VIDEO_OUTPUTS = ("mp4", "webm", "gif")


def side_outputs() -> dict[str, str]:
    """Output kind (the file extension after ``<id>.``) -> :func:`pipeline.write_outputs`
    keyword, for every registered format: ``fap``, ``json``, ``TextGrid``, ``csv``, ``png``,
    ``arkit.csv``, ``ovr.csv``, ``rhubarb.json``/``.tsv``, ``azure.json``, ..."""
    out: dict[str, str] = {}
    for dest, exporter in export.by_dest().items():
        for kind in exporter.web_exts or (exporter.suffixes[0].lstrip("."),):
            out[kind] = dest
    return out


def output_kinds() -> tuple[str, ...]:
    """Every output kind a job may list."""
    return (*VIDEO_OUTPUTS, "wav", *side_outputs())


#: Job keys besides the AnimationParams fields.
JOB_KEYS = frozenset(
    {"id", "text", "pinyin", "outputs", "face", "engine", "rate", "pitch", "energy", "size",
     "framing", "view"}
)  # fmt: skip
#: Safe output names: letters, digits, ``.``, ``_``, ``-``; not starting with a dot.
ID_RE = re.compile(r"[A-Za-z0-9_][A-Za-z0-9._-]{0,99}")
RESULTS = "results.jsonl"
#: Default per-job time limit (seconds).
DEFAULT_TIMEOUT_S = 600.0


@dataclass(frozen=True)
class Job:
    """One line of the job file."""

    line: int  #: 1-based line number
    spec: dict  #: the parsed JSON object
    key: str  #: hash of the line's content (resume: unchanged job)

    @property
    def id(self) -> str:
        return str(self.spec.get("id", f"line-{self.line}"))


@dataclass
class Summary:
    """What a batch run did."""

    done: int = 0
    failed: int = 0
    skipped: int = 0
    results: list[dict] = field(default_factory=list)

    @property
    def exit_code(self) -> int:
        return 0 if self.failed == 0 else 1


# -- jobs ---------------------------------------------------------------------------------------


def _anim_fields() -> frozenset[str]:
    return frozenset(f.name for f in dataclasses.fields(pipeline.AnimationParams))


def check_job(spec: Any) -> None:
    """Raise :class:`UsageError` for a job that cannot run (before any work)."""
    if not isinstance(spec, dict):
        raise UsageError("a job is a JSON object")
    unknown = set(spec) - JOB_KEYS - _anim_fields() - {"profile"}
    if unknown:
        raise UsageError("unknown job key(s): " + ", ".join(sorted(map(str, unknown))))
    jid = spec.get("id")
    if not isinstance(jid, str) or not ID_RE.fullmatch(jid) or jid in (RESULTS,):
        raise UsageError(
            f"job id {jid!r}: give a name of 1-100 letters, digits, '.', '_' or '-' "
            "(it names the output files)"
        )
    if (spec.get("text") is None) == (spec.get("pinyin") is None):
        raise UsageError("give exactly one of 'text' or 'pinyin'")
    src = spec.get("text") if spec.get("text") is not None else spec.get("pinyin")
    if not isinstance(src, str) or not src.strip():
        raise UsageError("the text is empty")
    outs = spec.get("outputs", ["mp4"])
    if not isinstance(outs, list) or not outs or not all(isinstance(o, str) for o in outs):
        raise UsageError('\'outputs\' is a list of output kinds, e.g. ["mp4", "fap"]')
    kinds = output_kinds()
    bad = [o for o in outs if o not in kinds]
    if bad:
        raise UsageError(f"unknown output {bad[0]!r}; choose from: " + ", ".join(kinds))
    if len([o for o in outs if o in VIDEO_OUTPUTS]) > 1:
        raise UsageError("one video output per job")
    dests = [side_outputs()[o] for o in outs if o in side_outputs()]
    if len(dests) != len(set(dests)) or len(outs) != len(set(outs)):
        raise UsageError("each output format once per job")
    for k in ("rate", "pitch", "energy"):
        v = spec.get(k, 1.0)
        if isinstance(v, bool) or not isinstance(v, int | float) or not (0.25 <= v <= 4.0):
            raise RangeError(k, v, "a number from 0.25 to 4")
    if not pipeline.engine_capabilities(spec.get("engine", pipeline.DEFAULT_ENGINE)).server_safe:
        raise UsageError(f"engine {spec.get('engine')!r} reads files by path; not in batch jobs")
    _params(spec)  # types and ranges of the animation options


def _params(spec: dict) -> pipeline.AnimationParams:
    try:
        return pipeline.AnimationParams.from_mapping(spec).validate()
    except (TypeError, ValueError) as exc:
        raise UsageError(f"bad animation option: {one_line(str(exc))}") from None


def read_jobs(path: str | Path) -> Iterator[Job | tuple[int, str]]:
    """The job file line by line: a :class:`Job`, or ``(line, message)`` for a line that is not
    a JSON object. Blank lines and ``#`` comments are skipped."""
    with open(path, encoding="utf-8-sig", errors="strict") as f:
        for n, raw in enumerate(f, start=1):
            text = raw.strip()
            if not text or text.startswith("#"):
                continue
            try:
                spec = json.loads(text)
            except (ValueError, RecursionError) as exc:
                yield n, f"line {n}: not JSON ({one_line(str(exc))})"
                continue
            if not isinstance(spec, dict):
                yield n, f"line {n}: a job is a JSON object"
                continue
            canon = json.dumps(spec, sort_keys=True, ensure_ascii=False)
            yield Job(n, spec, hashlib.sha256(canon.encode("utf-8")).hexdigest()[:16])


def output_names(spec: dict) -> list[str]:
    """``<id>.<ext>`` of the job's (known) outputs."""
    outs = spec.get("outputs", ["mp4"])
    outs = outs if isinstance(outs, list) else []
    kinds = output_kinds()
    return [f"{spec['id']}.{ext}" for ext in outs if isinstance(ext, str) and ext in kinds]


# -- the work of one job (in a worker) ------------------------------------------------------------

_FACES: dict[str | None, Any] = {}


def _face(spec: str | None):
    if spec not in _FACES:
        _FACES[spec] = pipeline.load_face(spec)
    return _FACES[spec]


def run_job(spec: dict, outdir: Path) -> list[str]:
    """Do one (checked) job, writing ``outdir/<id>.<ext>`` for each output; returns the names.

    The same calls as ``ttvs say`` / ``speak`` / ``fap`` with the same options, so the files are
    byte-identical to theirs.
    """
    check_job(spec)
    outs = spec.get("outputs", ["mp4"])
    params = _params(spec)
    options = SpeechOptions(
        rate=float(spec.get("rate", 1.0)),
        pitch=float(spec.get("pitch", 1.0)),
        energy=float(spec.get("energy", 1.0)),
    )
    engine = spec.get("engine", pipeline.DEFAULT_ENGINE)
    video = next((o for o in outs if o in VIDEO_OUTPUTS), None)
    size = int(spec.get("size", 512))
    framing = spec.get("framing", pipeline.DEFAULT_FRAMING)
    view = spec.get("view", "front")
    path = {o: outdir / f"{spec['id']}.{o}" for o in outs}
    if video:
        pipeline.check_video_output(path[video], fps=params.fps, size=size)
        pipeline.check_framing(framing)
        pipeline.check_view(view)
        face_model = _face(spec.get("face"))
    sp = pipeline.speak(spec.get("text"), pinyin=spec.get("pinyin"), engine=engine, options=options)
    anim = pipeline.animate(sp, params)
    if video:
        pipeline.write_video(anim, face_model, path[video], size=size, progress=False,
                             framing=framing, view=view)  # fmt: skip
    if "wav" in path:
        if sp.audio is None:
            raise UsageError(f"the {engine} engine makes no audio; drop 'wav' from the outputs")
        export.write_wav(path["wav"], sp.audio, sp.sample_rate)
    dest = side_outputs()
    side = {dest[o]: path[o] for o in outs if o in dest}
    if side:
        pipeline.write_outputs(anim, **side)
    return [p.name for p in path.values()]


def _attempt(spec: dict, outdir: Path) -> dict:
    """Run one job and describe the outcome: ``{"status", "outputs" | "error", "seconds"}``.

    Errors of the job (bad input, a missing face, a failed voice) are reported as one line; a
    bug of ttvs too, so one job can never stop the batch.
    """
    t0 = time.perf_counter()
    try:
        info: dict = {"status": "ok", "outputs": run_job(spec, outdir)}
    except TtvsError as exc:
        info = {"status": "error", "error": one_line(str(exc))}
    except Exception as exc:  # noqa: BLE001
        info = {"status": "error", "error": f"internal error ({type(exc).__name__}: {exc})"}
    info["seconds"] = time.perf_counter() - t0
    return info


def _warm_up() -> None:
    """Load what every job needs once: the text front end, the default voice, the face, and
    what the animation, the renderer and the encoder import on first use (SciPy, OpenCV, PyAV),
    so that no job's time (and timeout) pays for it."""
    try:
        pipeline.syllables("你好")
        sp = pipeline.speak("你好", engine=pipeline.DEFAULT_ENGINE)
        face_model = _face(None)
        anim = pipeline.animate(sp)
        next(pipeline.frames(anim.track, face_model, size=64))
        import av  # noqa: F401  (the video encoder's)
    except TtvsError as exc:  # a missing voice model: jobs will report it
        _LOGGER.info("warm-up: %s", exc)


# -- local worker processes -----------------------------------------------------------------------


def _worker_main(conn, outdir: str) -> None:
    """A worker process: load once, then run jobs sent through ``conn`` until ``None``."""
    signal.signal(signal.SIGINT, signal.default_int_handler)  # Ctrl-C: atomic writes clean up
    # a worker's words reach the user through its results; its own stderr would interleave
    # with the other workers' and the progress bar (and an interrupt inside a C callback of the
    # voice is printed by Python there)
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 2)
    logging.basicConfig(level=logging.ERROR)
    import threading

    from tqdm import tqdm

    tqdm.set_lock(threading.RLock())  # no process-shared semaphore: nothing leaks on a kill
    _warm_up()
    out = Path(outdir)
    conn.send(("ready", None, None))
    while True:
        try:
            msg = conn.recv()
        except (EOFError, KeyboardInterrupt):
            return
        if msg is None:
            return
        jid, spec = msg
        try:
            info = _attempt(spec, out)
        except KeyboardInterrupt:
            return
        conn.send((info.pop("status"), jid, info))


class _Worker:
    def __init__(self, ctx, outdir: Path) -> None:
        self.conn, child = ctx.Pipe()
        self.proc = ctx.Process(target=_worker_main, args=(child, str(outdir)), daemon=True)
        self.proc.start()
        child.close()
        self.job: Job | None = None
        self.started = 0.0
        self.ready = False

    def kill(self) -> None:
        if self.proc.is_alive():
            self.proc.kill()
        self.proc.join(5)


class LocalPool:
    """``n`` worker processes (spawned: each loads the models once)."""

    def __init__(self, n: int, outdir: Path) -> None:
        self.ctx = mp.get_context("spawn")
        self.outdir = outdir
        self.workers = [_Worker(self.ctx, outdir) for _ in range(n)]

    def run(
        self, jobs: Iterator[Job], timeout_s: float, report: Callable[[Job, dict], None]
    ) -> None:
        pending = iter(jobs)
        exhausted = False
        while True:
            # hand a job to every idle, ready worker
            for w in self.workers:
                if w.ready and w.job is None and not exhausted:
                    job = next(pending, None)
                    if job is None:
                        exhausted = True
                        break
                    w.job, w.started = job, time.monotonic()
                    w.conn.send((job.id, job.spec))
            busy = [w for w in self.workers if w.job is not None or not w.ready]
            if exhausted and all(w.job is None for w in self.workers):
                break
            ready = wait_connections([w.conn for w in busy], timeout=0.5)
            for w in busy:
                if w.conn in ready:
                    try:
                        kind, _jid, info = w.conn.recv()
                    except EOFError:  # the worker died (out of memory, a crash)
                        self._replace(w, report, "the worker process died")
                        continue
                    if kind == "ready":
                        w.ready = True
                        continue
                    job, w.job = w.job, None
                    report(job, {"status": kind, **info})
                elif w.job is not None and time.monotonic() - w.started > timeout_s:
                    self._replace(w, report, f"timed out after {timeout_s:g} s")
                elif not w.proc.is_alive():
                    self._replace(w, report, "the worker process died")

    def _replace(self, w: _Worker, report: Callable[[Job, dict], None], why: str) -> None:
        job = w.job
        w.kill()
        _remove_temporaries(self.outdir)
        self.workers[self.workers.index(w)] = _Worker(self.ctx, self.outdir)
        if job is not None:
            report(job, {"status": "error", "error": why, "seconds": time.monotonic() - w.started})

    def close(self, interrupted: bool = False) -> None:
        """Stop the workers: politely when done; on Ctrl-C each gets SIGINT (its atomic writes
        remove their temporary files) and a few seconds to exit before it is killed."""
        for w in self.workers:
            try:
                if interrupted:
                    if w.proc.is_alive():
                        os.kill(w.proc.pid, signal.SIGINT)
                else:
                    w.conn.send(None)
            except (OSError, BrokenPipeError):
                pass
        for w in self.workers:
            w.proc.join(10)
            w.kill()
            if interrupted and w.job is not None:  # an unfinished job leaves none of its files
                for name in output_names(w.job.spec):
                    (self.outdir / name).unlink(missing_ok=True)


_ATOMIC_TMP = re.compile(r"\..*\.tmp-[a-z0-9_]{8}(\.[A-Za-z0-9]+)?$")


def _remove_temporaries(outdir: Path) -> None:
    """Temporary files a killed worker left: the results file's ``.tmp-*`` and the atomic
    writers' ``.STEM.tmp-XXXXXXXX.EXT`` (8 random characters of :func:`tempfile.mkstemp`)."""
    left = [p for p in outdir.glob(".*") if p.name.startswith(".tmp-") or _ATOMIC_TMP.match(p.name)]
    for p in left:
        if p.is_dir():
            shutil.rmtree(p, ignore_errors=True)
        else:
            p.unlink(missing_ok=True)


# -- Ray ------------------------------------------------------------------------------------------


def _ray_pool(n: int, address: str):
    try:
        import ray
    except ImportError:
        raise UsageError("--ray needs the [ray] extra: pip install 'ttvs[ray]'") from None
    if not ray.is_initialized():
        if address == "local":
            ray.init(num_cpus=n, include_dashboard=False, log_to_driver=False)
        else:
            ray.init(address=address, log_to_driver=False)

    @ray.remote(num_cpus=1)
    class Worker:
        def __init__(self) -> None:
            logging.basicConfig(level=logging.WARNING)
            _warm_up()

        def run(self, spec: dict) -> dict:
            with tempfile.TemporaryDirectory(prefix="ttvs-batch-") as tmp:
                info = _attempt(spec, Path(tmp))
                names = info.get("outputs", [])
                info["files"] = {name: (Path(tmp) / name).read_bytes() for name in names}
            return info

    return ray, Worker


class RayPool:
    """An actor pool on a Ray cluster (``local``: a new local cluster of ``n`` CPUs)."""

    def __init__(self, n: int, outdir: Path, address: str) -> None:
        self.ray, self.cls = _ray_pool(n, address)
        self.outdir = outdir
        self.actors = [self.cls.remote() for _ in range(n)]

    def run(
        self, jobs: Iterator[Job], timeout_s: float, report: Callable[[Job, dict], None]
    ) -> None:
        ray = self.ray
        idle = list(self.actors)
        running: dict[Any, tuple[Job, Any, float]] = {}
        pending = iter(jobs)
        exhausted = False
        while True:
            while idle and not exhausted:
                job = next(pending, None)
                if job is None:
                    exhausted = True
                    break
                actor = idle.pop()
                running[actor.run.remote(job.spec)] = (job, actor, time.monotonic())
            if not running:
                break
            done, _ = ray.wait(list(running), num_returns=1, timeout=0.5)
            for ref in done:
                job, actor, _t0 = running.pop(ref)
                idle.append(actor)
                try:
                    info = ray.get(ref)
                except Exception as exc:  # noqa: BLE001 - an actor died
                    info = {"status": "error", "error": f"worker failed: {one_line(str(exc))}"}
                    idle[-1] = self.cls.remote()
                files = info.pop("files", {})
                for name, data in files.items():
                    _write_bytes(self.outdir / name, data)
                report(job, info)
            now = time.monotonic()
            for ref, (job, actor, t0) in list(running.items()):
                if now - t0 > timeout_s:
                    running.pop(ref)
                    ray.kill(actor)
                    idle.append(self.cls.remote())
                    report(job, {"status": "error", "error": f"timed out after {timeout_s:g} s",
                                 "seconds": now - t0})  # fmt: skip

    def close(self, interrupted: bool = False) -> None:
        for a in self.actors:
            try:
                self.ray.kill(a)
            except Exception:  # noqa: BLE001
                pass


def _write_bytes(path: Path, data: bytes) -> None:
    with export.atomic_output(path) as tmp:
        Path(tmp).write_bytes(data)


# -- the batch ------------------------------------------------------------------------------------


def _previous(results: Path) -> dict[str, dict]:
    """The last results line per id of an earlier run (resume)."""
    out: dict[str, dict] = {}
    if results.exists():
        for line in results.read_text(encoding="utf-8", errors="replace").splitlines():
            try:
                row = json.loads(line)
            except ValueError:
                continue
            if isinstance(row, dict) and isinstance(row.get("id"), str):
                out[row["id"]] = row
    return out


def batch(
    jobs: str | Path,
    outdir: str | Path,
    *,
    workers: int = 1,
    ray: str | None = None,
    timeout_s: float = DEFAULT_TIMEOUT_S,
    progress: bool = True,
) -> Summary:
    """Run every job of the JSON Lines file ``jobs`` into ``outdir`` (see the module docstring).

    Parameters
    ----------
    jobs : path
        The job file (UTF-8 JSON Lines).
    outdir : path
        The output folder (created); ``results.jsonl`` is kept there.
    workers : int
        Worker processes (or Ray actors), each loading the models once.
    ray : str, optional
        ``"local"`` (a new local Ray cluster of ``workers`` CPUs), ``"auto"`` or a cluster
        address (``ray start --head`` prints it); None: local processes.
    timeout_s : float
        Per-job limit; the worker of a job over it is killed and replaced.

    Returns
    -------
    Summary
        Counts and the results rows of this run.
    """
    jobs_path, out = Path(jobs), Path(outdir)
    if not jobs_path.exists():
        raise UsageError(f"job file not found: {jobs_path}")
    if not jobs_path.is_file():  # it is read twice (a count for the progress, then the jobs)
        raise UsageError(f"job file {jobs_path} is not a regular file (a folder, device or pipe)")
    if not (1 <= int(workers) <= 256):
        raise UsageError(f"--workers {workers}: give 1 to 256")
    if not timeout_s > 0:
        raise UsageError(f"--timeout {timeout_s}: give a positive number of seconds")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"cannot create the output folder {out}: {exc.strerror}") from None
    results_path = out / RESULTS
    before = _previous(results_path)
    summary = Summary()
    seen: set[str] = set()
    current: set[str] = set()  # the ids of this job file's lines (results.jsonl keeps only them)
    total = sum(1 for _ in read_jobs(jobs_path))

    from tqdm import tqdm

    bar = tqdm(total=total, unit="job", desc="batch", disable=not progress, file=sys.stderr)
    log = results_path.open("a", encoding="utf-8")

    def report(job: Job | None, info: dict, jid: str | None = None) -> None:
        """Record one job's outcome (``job`` None: a line that is no job, named ``jid``)."""
        row = {
            "id": jid or job.id,
            "status": info["status"],
            "outputs": info.get("outputs", []),
            "error": info.get("error"),
            "seconds": round(float(info.get("seconds", 0.0)), 3),
            "job": None if job is None else job.key,
        }
        if row["status"] == "ok":
            summary.done += 1
        else:  # a failed job leaves none of its outputs (nor stale ones of an older version)
            summary.failed += 1
            if job is not None and jid is None:
                for name in output_names(job.spec):
                    (out / name).unlink(missing_ok=True)
        summary.results.append(row)
        current.add(row["id"])
        log.write(json.dumps(row, ensure_ascii=False) + "\n")
        log.flush()
        bar.update(1)
        bar.set_postfix(done=summary.done, failed=summary.failed, skipped=summary.skipped)

    def todo() -> Iterator[Job]:
        for item in read_jobs(jobs_path):
            if isinstance(item, tuple):
                report(None, {"status": "error", "error": item[1]}, jid=f"line-{item[0]}")
                continue
            job = item
            if job.id in seen:  # reported under its line: the first job keeps the id
                msg = f"line {job.line}: duplicate job id {job.id!r}"
                report(job, {"status": "error", "error": msg}, jid=f"line-{job.line}")
                continue
            try:
                check_job(job.spec)
            except UsageError as exc:
                safe = isinstance(job.spec.get("id"), str) and ID_RE.fullmatch(job.spec["id"])
                report(job, {"status": "error", "error": str(exc)},
                       jid=None if safe else f"line-{job.line}")  # fmt: skip
                seen.add(job.id)
                continue
            seen.add(job.id)
            prev = before.get(job.id)
            if (
                prev is not None
                and prev.get("status") == "ok"
                and prev.get("job") == job.key
                and all((out / n).exists() for n in output_names(job.spec))
            ):
                summary.skipped += 1
                current.add(job.id)
                bar.update(1)
                bar.set_postfix(done=summary.done, failed=summary.failed, skipped=summary.skipped)
                continue
            yield job

    pool = RayPool(workers, out, ray) if ray else LocalPool(workers, out)
    interrupted = False
    try:
        pool.run(todo(), timeout_s, report)
    except KeyboardInterrupt:
        interrupted = True
        raise
    finally:
        pool.close(interrupted)
        _remove_temporaries(out)
        bar.close()
        log.close()
        _compact(results_path, None if interrupted else current)
    return summary


def _compact(results: Path, keep: set[str] | None) -> None:
    """Keep the last line per id in ``results.jsonl`` (in first-seen order), only of the ids in
    ``keep`` (the job file's; None: all, after an interruption)."""
    rows = _previous(results)
    if keep is not None:
        rows = {k: v for k, v in rows.items() if k in keep}
    if not rows:
        return
    tmp = results.with_name(f".tmp-{os.getpid()}-{results.name}")
    tmp.write_text("".join(json.dumps(r, ensure_ascii=False) + "\n" for r in rows.values()),
                   encoding="utf-8")  # fmt: skip
    tmp.replace(results)
