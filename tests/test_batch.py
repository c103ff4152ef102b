"""``ttvs batch``: results file, failure isolation, resume, timeouts, Ctrl-C, local vs Ray, and
outputs byte-identical to the single commands'."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ttvs import batch, cli
from ttvs.errors import UsageError

pytestmark = pytest.mark.slow

JOBS = [
    # the neural voice (eSpeak NG is deterministic too since its wavegen statics are reset)
    {"id": "a", "text": "你好，世界。", "outputs": ["fap", "json", "wav", "TextGrid"],
     "alpha": 0.2},
    {"id": "b", "pinyin": "ni3 hao3", "outputs": ["fap", "csv", "arkit.csv", "rhubarb.json"],
     "engine": "silent", "fps": 30},
    {"id": "v", "text": "你好", "outputs": ["mp4", "fap"], "engine": "silent", "size": 128},
    {"id": "empty", "text": " ", "outputs": ["fap"]},
    {"id": "noface", "text": "你好", "outputs": ["mp4"], "engine": "silent", "face": "/no/f.json"},
    {"id": "badopt", "text": "你好", "outputs": ["fap"], "engine": "silent", "alpha": 0.9},
]  # fmt: skip


def _write_jobs(path: Path, jobs: list, extra: str = "") -> Path:
    path.write_text("".join(json.dumps(j, ensure_ascii=False) + "\n" for j in jobs) + extra,
                    encoding="utf-8")  # fmt: skip
    return path


def _results(out: Path) -> dict[str, dict]:
    return {r["id"]: r for r in map(json.loads, (out / "results.jsonl").read_text().splitlines())}


@pytest.fixture(scope="module")
def first_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("batch")
    jobs = _write_jobs(d / "jobs.jsonl", JOBS, "not json\n" + json.dumps(JOBS[1]) + "\n")
    out = d / "out"
    code = cli.main(["batch", str(jobs), "-o", str(out), "--workers", "2"])
    return d, jobs, out, code


def test_results_and_failure_isolation(first_run):
    _, _, out, code = first_run
    assert code == 1  # some failed
    res = _results(out)
    assert {k: v["status"] for k, v in res.items()} == {
        "a": "ok", "b": "ok", "v": "ok", "empty": "error", "noface": "error", "badopt": "error",
        "line-7": "error", "line-8": "error",
    }  # fmt: skip
    assert "empty" in res["empty"]["error"] and "alpha" in res["badopt"]["error"]
    assert "face" in res["noface"]["error"] and "duplicate" in res["line-8"]["error"]
    assert res["a"]["outputs"] == ["a.fap", "a.json", "a.wav", "a.TextGrid"]
    assert all(r["seconds"] >= 0 for r in res.values())
    assert not (out / "noface.mp4").exists() and not list(out.glob(".tmp-*"))


def test_outputs_identical_to_single_commands(first_run, tmp_path):
    _, _, out, _ = first_run
    s = tmp_path
    assert cli.main(["fap", "你好，世界。", "--alpha", "0.2", "-o",
                     str(s / "a.fap"), "--visemes", str(s / "a.json"), "--textgrid",
                     str(s / "a.TextGrid")]) == 0  # fmt: skip
    assert cli.main(["speak", "你好，世界。", "-o", str(s / "a.wav")]) == 0
    assert cli.main(["fap", "--pinyin", "ni3 hao3", "--engine", "silent", "--fps", "30", "-o",
                     str(s / "b.fap"), "--csv", str(s / "b.csv"), "--arkit", str(s / "b.arkit.csv"),
                     "--rhubarb", str(s / "b.rhubarb.json")]) == 0  # fmt: skip
    assert cli.main(["say", "你好", "--engine", "silent", "--size", "128", "-o",
                     str(s / "v.mp4"), "--fap", str(s / "v.fap")]) == 0  # fmt: skip
    names = ("a.fap", "a.json", "a.wav", "a.TextGrid", "b.fap", "b.csv", "b.arkit.csv",
             "b.rhubarb.json", "v.mp4", "v.fap")  # fmt: skip
    for name in names:
        assert (out / name).read_bytes() == (s / name).read_bytes(), name


def test_resume_skips_unchanged_and_redoes_changed(first_run, capsys):
    d, jobs, out, _ = first_run
    before = {p.name: p.stat().st_mtime_ns for p in out.iterdir()}
    changed = [dict(JOBS[0]), {**JOBS[1], "fps": 25}, JOBS[2]]
    (out / "v.fap").unlink()  # an output gone: that job is redone
    _write_jobs(jobs, changed)
    s = batch.batch(jobs, out, workers=1, progress=False)
    assert (s.done, s.failed, s.skipped) == (2, 0, 1)
    assert (out / "a.fap").stat().st_mtime_ns == before["a.fap"]  # unchanged: not rewritten
    assert (out / "b.fap").stat().st_mtime_ns != before["b.fap"]
    assert (out / "v.fap").exists()
    assert set(_results(out)) == {"a", "b", "v"}  # the results file describes this job file
    assert s.exit_code == 0


def test_timeout_kills_only_that_job(tmp_path):
    long = "今天天气很好，我们一起去公园散步吧。" * 20
    jobs = _write_jobs(tmp_path / "j.jsonl", [
        {"id": "slow", "text": long, "outputs": ["mp4"], "engine": "espeak", "size": 256},
        {"id": "quick", "pinyin": "ni3 hao3", "outputs": ["fap"], "engine": "silent"},
    ])  # fmt: skip
    s = batch.batch(jobs, tmp_path / "out", workers=1, timeout_s=1.0, progress=False)
    res = _results(tmp_path / "out")
    assert res["slow"]["status"] == "error" and "timed out" in res["slow"]["error"]
    assert res["quick"]["status"] == "ok" and s.failed == 1
    assert not (tmp_path / "out" / "slow.mp4").exists()
    assert not list((tmp_path / "out").glob(".tmp-*"))


def test_ctrl_c_stops_cleanly(tmp_path):
    long = "今天天气很好，我们一起去公园散步吧。" * 8
    jobs = [{"id": f"j{k}", "text": long, "outputs": ["mp4", "fap"], "engine": "espeak",
             "size": 256} for k in range(6)]  # fmt: skip
    path = _write_jobs(tmp_path / "j.jsonl", jobs)
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": str(Path(batch.__file__).parents[1])}
    proc = subprocess.Popen(
        [sys.executable, "-m", "ttvs.cli", "batch", str(path), "-o", str(out), "--workers", "2"],
        env=env, stderr=subprocess.PIPE, start_new_session=True,
    )  # fmt: skip
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline:  # wait for the first finished job, then interrupt
        if (out / "results.jsonl").exists() and (out / "results.jsonl").read_text().strip():
            break
        time.sleep(0.2)
    os.killpg(proc.pid, signal.SIGINT)  # what a terminal's Ctrl-C does: the whole group
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err.decode()
    assert len(err.decode().strip().splitlines()) <= 2  # no traceback
    assert not list(out.glob(".tmp-*"))
    assert not list(out.glob(".*.tmp-*")), list(out.glob(".*"))  # the atomic writers' names
    rows = _results(out)
    for r in rows.values():  # every recorded job is complete; nothing half-written
        assert r["status"] == "ok" and all((out / n).exists() for n in r["outputs"])
    done = {p.stem for p in out.glob("*.mp4")}
    assert done <= set(rows)


def test_usage_errors(tmp_path):
    with pytest.raises(Exception, match="job file not found"):
        batch.batch(tmp_path / "none.jsonl", tmp_path / "o")
    assert cli.main(["batch", str(tmp_path / "none.jsonl"), "-o", str(tmp_path / "o")]) == 2
    # a folder or a device exists: it is not "not found" (was: job file not found: /dev/null)
    with pytest.raises(Exception, match="is not a regular file"):
        batch.batch("/dev/null", tmp_path / "o")
    jobs = _write_jobs(tmp_path / "j.jsonl", JOBS[:1])
    assert cli.main(["batch", str(jobs), "-o", str(tmp_path / "o"), "--workers", "0"]) == 2


def test_ray_local_cluster_gives_the_same_files(tmp_path):
    pytest.importorskip("ray")
    jobs = _write_jobs(tmp_path / "j.jsonl", [JOBS[1], JOBS[2], JOBS[3]])
    s = batch.batch(jobs, tmp_path / "ray", workers=2, ray="local", progress=False)
    assert (s.done, s.failed) == (2, 1)
    local = batch.batch(jobs, tmp_path / "local", workers=1, progress=False)
    assert (local.done, local.failed) == (2, 1)
    for name in ("b.fap", "b.csv", "v.mp4", "v.fap"):
        assert (tmp_path / "ray" / name).read_bytes() == (tmp_path / "local" / name).read_bytes()
    assert _results(tmp_path / "ray")["empty"]["status"] == "error"


def test_remove_temporaries_knows_the_atomic_writers_names(tmp_path):
    # a worker killed mid-write leaves ".j2.tmp-1__q4cbz.mp4" (seen in QA), not only ".tmp-*"
    left = [".j2.tmp-1__q4cbz.mp4", ".tmp-123-results.jsonl", ".j3.tmp-abcd_123"]
    kept = ["j1.mp4", ".hidden", "a.tmp-x.mp4"]
    for n in left + kept:
        (tmp_path / n).write_bytes(b"x")
    batch._remove_temporaries(tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(kept)


def test_a_job_takes_the_view(tmp_path):
    # the job file had no "view" (unknown job key), though `ttvs say --view` has it (QA)
    job = {"id": "both", "text": "你好", "outputs": ["mp4"], "engine": "silent", "size": 64,
           "view": "both"}  # fmt: skip
    assert batch.run_job(job, tmp_path) == ["both.mp4"]
    assert cli.main(["say", "你好", "--engine", "silent", "--size", "64", "--view", "both",
                     "-o", str(tmp_path / "say.mp4")]) == 0  # fmt: skip
    assert (tmp_path / "both.mp4").read_bytes() == (tmp_path / "say.mp4").read_bytes()
    with pytest.raises(UsageError, match="view"):
        batch.run_job({**job, "id": "bad", "view": "top"}, tmp_path)
    assert not (tmp_path / "bad.mp4").exists()
