"""The command line: bad input gives one clear line, the right exit code, and no output file."""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
from pathlib import Path

import pytest

from ttvs.cli import get_parser, main

SILENT = ["--engine", "silent"]


def run_main(argv, capsys):
    """main(argv) -> (exit code, stderr); argparse exits are caught."""
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse usage errors
        code = exc.code
    err = capsys.readouterr().err
    return code, err


def assert_one_line_error(err: str):
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert "Traceback" not in err
    assert lines[0].startswith("ttvs"), lines[0]


def test_parser_has_the_subcommands():
    parser = get_parser()
    text = parser.format_help()
    for cmd in ("pinyin", "fap", "speak", "say", "render", "visemes", "fit", "serve"):
        assert cmd in text
    args = parser.parse_args(["fap", "你好", "-o", "x.fap", "--fps", "30", "--interp", "hermite"])
    assert args.fps == 30 and args.interp == "hermite" and args.beta0_if == 0.2
    # render takes timeline JSON too, and says so in the command list (QA)
    assert "render a timeline JSON or an MPEG-4 .fap" in text


@pytest.mark.parametrize(
    "argv, code",
    [
        (["fap", "", "-o", "OUT"], 1),
        (["fap", "   \n ", "-o", "OUT"], 1),
        (["fap", "hello world", "-o", "OUT"], 1),
        (["fap", "--pinyin", "xa3", "-o", "OUT"], 1),
        (["fap", "--pinyin", "ma7", "-o", "OUT"], 1),
        (["fap", "你好", "-o", "OUT", "--fps", "0"], 2),
        (["fap", "你好", "-o", "OUT", "--fps", "-25"], 2),
        (["fap", "你好", "-o", "OUT", "--fps", "100000"], 2),
        (["fap", "你好", "-o", "OUT", "--alpha", "0.5"], 2),
        (["fap", "你好", "-o", "OUT", "--alpha", "-0.1"], 2),
        (["fap", "你好", "-o", "OUT", "--beta0", "0"], 2),
        (["fap", "你好", "-o", "OUT", "--beta0-if", "1"], 2),
        (["fap", "你好", "-o", "OUT", "--beta0-fi", "1.5"], 2),
        (["fap", "你好", "-o", "OUT", "--fps", "abc"], 2),
        (["fap", "你好", "-o", "OUT", "--interp", "cubic"], 2),
        (["fap", "你好", "-o", "OUT", "--engine", "nonesuch"], 2),
        (["fap", "你好"], 2),
        (["fap", "你好", "--pinyin", "ni3", "-o", "OUT"], 2),
    ],
)
def test_bad_input_one_line_no_output(argv, code, tmp_path, capsys):
    out = tmp_path / "out.fap"
    argv = [str(out) if a == "OUT" else a for a in argv]
    if "--engine" not in argv:
        argv += SILENT
    got, err = run_main(argv, capsys)
    assert got == code, err
    assert_one_line_error(err)
    assert not out.exists()
    assert list(tmp_path.iterdir()) == []


def test_unwritable_output(tmp_path, capsys):
    target = tmp_path / "no" / "such" / "dir" / "x.fap"
    code, err = run_main(["fap", "你好", "-o", str(target), *SILENT], capsys)
    assert code == 1
    assert_one_line_error(err)
    assert not target.exists()


@pytest.mark.parametrize(
    "profile_text",
    [
        "[F_zz]\n3 = 10\n",  # unknown viseme id
        "[F_a]\n3 = 'wide'\n",  # non-numeric
        "[F_a]\n99 = 1\n",  # not one of the 28 FAPs
        "[F_a\n3 = 1\n",  # not TOML
    ],
)
def test_bad_profile(profile_text, tmp_path, capsys):
    prof = tmp_path / "p.toml"
    prof.write_text(profile_text, encoding="utf-8")
    out = tmp_path / "x.fap"
    code, err = run_main(["fap", "你好", "-o", str(out), "--profile", str(prof), *SILENT], capsys)
    assert code == 1
    assert_one_line_error(err)
    assert not out.exists()


def test_profile_changes_the_result(tmp_path, capsys):
    prof = tmp_path / "p.toml"
    prof.write_text("[F_ao]\n3 = 900\n", encoding="utf-8")
    a, b = tmp_path / "a.fap", tmp_path / "b.fap"
    assert main(["fap", "好", "-o", str(a), *SILENT]) == 0
    assert main(["fap", "好", "-o", str(b), "--profile", str(prof), *SILENT]) == 0
    assert a.read_text() != b.read_text()


def test_fap_writes_all_outputs(tmp_path):
    out = {k: tmp_path / f"x.{k}" for k in ("fap", "json", "TextGrid", "csv", "png")}
    code = main(
        [
            "fap",
            "你好，世界。",
            "-o",
            str(out["fap"]),
            "--visemes",
            str(out["json"]),
            "--textgrid",
            str(out["TextGrid"]),
            "--csv",
            str(out["csv"]),
            "--plot",
            str(out["png"]),
            *SILENT,
        ]
    )
    assert code == 0
    for path in out.values():
        assert path.stat().st_size > 0, path
    header = out["fap"].read_text().splitlines()[0].split()
    assert header[0] == "2.1" and header[2] == "25"


def test_pinyin_per_char(capsys):
    assert main(["pinyin", "--per-char", "银行 a行长!"]) == 0
    tokens = capsys.readouterr().out.split()
    assert tokens == ["yin2", "hang2", "a", "hang2", "zhang3", "!"]


def test_pinyin_stdin_one_line_per_line(monkeypatch, capsys):
    import io

    monkeypatch.setattr(sys, "stdin", io.StringIO("你好\n银行\n"))
    assert main(["pinyin", "-"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 2
    assert lines[1].startswith("yin2 hang2")


def test_subprocess_exit_codes_and_no_traceback(tmp_path):
    env = dict(os.environ, PYTHONIOENCODING="utf-8")
    exe = [sys.executable, "-m", "ttvs.cli"]
    p = subprocess.run(
        exe + ["fap", "", "-o", str(tmp_path / "x.fap")], capture_output=True, text=True, env=env
    )
    assert p.returncode == 1 and "Traceback" not in p.stderr and p.stderr.count("\n") == 1
    p = subprocess.run(
        exe + ["fap", "你好", "-o", str(tmp_path / "x.fap"), "--fps", "0"],
        capture_output=True,
        text=True,
        env=env,
    )
    assert p.returncode == 2 and "Traceback" not in p.stderr and p.stderr.count("\n") == 1
    assert not Path(tmp_path / "x.fap").exists()


@pytest.mark.parametrize(
    "argv, message",
    [
        (["fap", "你好", "--fps", "0"], "--fps=0 is out of range: use 1-240"),
        (["fap", "你好", "--fps", "300"], "--fps=300 is out of range: use 1-240"),
        (["fap", "你好", "--alpha", "0.7"], "--alpha=0.7 is out of range: use 0-0.5, 0.5 excl"),
        (["fap", "你好", "--beta0", "0"], "--beta0=0 is out of range: use a number between 0"),
        (["fap", "你好", "--beta0-if", "1"], "--beta0-if=1 is out of range"),
        (["fap", "你好", "--beta0-fi", "1.5"], "--beta0-fi=1.5 is out of range"),
        (["fap", "你好", "--lead-ms", "-5"], "--lead-ms=-5 is out of range: use 0-250"),
        (["speak", "你好", "--rate", "9"], "--rate=9 is out of range: use 0.25-4"),
        (["speak", "你好", "--pitch", "0.1"], "--pitch=0.1 is out of range: use 0.25-4"),
        (["say", "你好", "--size", "10"], "--size=10 is out of range: use 64-2048"),
        (["visemes", "--sheet", "OUTDIR/s.png", "--size", "10"], "--size=10 is out of range"),
        (["fap", "你好", "--paper", "--expression", "joy"], "--paper has no expressions; drop --"),
    ],
)
def test_range_errors_name_the_flag_typed(argv, message, tmp_path, capsys):
    ext = {"fap": ".fap", "speak": ".wav", "say": ".mp4"}
    argv = [a.replace("OUTDIR", str(tmp_path)) for a in argv]
    if argv[0] in ext:
        argv += ["-o", str(tmp_path / f"x{ext[argv[0]]}"), "--engine", "silent"]
    if argv[0] == "speak":
        argv[-1] = "espeak"  # silent makes no audio
    code, err = run_main(argv, capsys)
    assert code == 2 and err.startswith(f"ttvs: error: {message}"), err
    assert_one_line_error(err)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["fap", "你好", "-o", "OUTDIR/x.json", "--engine", "silent"], ".fap"),
        (["speak", "你好", "-o", "OUTDIR/x.mp3", "--engine", "espeak"], ".wav"),
        (["render", "OUTDIR/x.wav", "-o", "OUTDIR/x.mp4"], "timeline .json"),
        (["say", "你好", "-o", "OUTDIR/x.mp4", "--fsp", "30"], "--fps"),
    ],
)
def test_wrong_file_kinds_and_typos_are_usage_errors(argv, needle, tmp_path, capsys):
    argv = [a.replace("OUTDIR", str(tmp_path)) for a in argv]
    code, err = run_main(argv, capsys)
    assert code == 2 and needle in err
    assert_one_line_error(err)
    assert list(tmp_path.iterdir()) == []


def test_pinyin_with_tone_marks(capsys):
    assert main(["pinyin", "--marks", "绿色的银行"]) == 0
    assert capsys.readouterr().out.strip() == "lǜ sè de yín háng"
    assert main(["pinyin", "--per-char", "--marks", "我有5个"]) == 0
    assert capsys.readouterr().out.split() == ["wǒ", "yǒu", "5", "gè"]


def test_text_that_is_not_utf8(tmp_path):
    env = dict(os.environ, PYTHONIOENCODING="utf-8")
    exe = [sys.executable, "-m", "ttvs.cli"]
    out = tmp_path / "x.fap"
    p = subprocess.run(exe + ["fap", "-", "-o", str(out), "--engine", "silent"],
                       input="你好".encode("gbk"), capture_output=True, env=env)  # fmt: skip
    err = p.stderr.decode()
    assert p.returncode == 1 and "UTF-8" in err and "Traceback" not in err
    assert err.count("\n") == 1 and not out.exists()


def test_paper_and_lead_ms_on_fap_speak_say_render(tmp_path, capsys):
    import json

    import numpy as np

    from ttvs import export

    js = {m: tmp_path / f"{m}.json" for m in ("default", "paper", "lead")}
    faps = {m: tmp_path / f"{m}.fap" for m in js}
    extra = {"default": [], "paper": ["--paper"], "lead": ["--lead-ms", "30"]}
    for m in js:
        argv = ["fap", "爸爸买面包", "-o", str(faps[m]), "--visemes", str(js[m]), *extra[m]]
        assert main([*argv, *SILENT]) == 0
    params = {m: json.loads(js[m].read_text(encoding="utf-8"))["params"] for m in js}
    assert (params["default"]["paper"], params["default"]["lead_ms"]) == (False, 80.0)
    assert (params["paper"]["paper"], params["paper"]["lead_ms"]) == (True, 0.0)
    assert (params["lead"]["paper"], params["lead"]["lead_ms"]) == (False, 30.0)
    tracks = {m: export.read_fap(faps[m]).values for m in js}
    assert not np.array_equal(tracks["default"], tracks["paper"])
    assert not np.array_equal(tracks["default"], tracks["lead"])
    # the same parameters reach speak --visemes, say and render
    wav, sj = tmp_path / "s.wav", tmp_path / "s.json"
    assert main(["speak", "爸", "-o", str(wav), "--visemes", str(sj), "--paper"]) == 0
    assert json.loads(sj.read_text(encoding="utf-8"))["params"]["paper"] is True
    small = ["--size", "64", "--no-blink"]
    assert main(["say", "爸", "-o", str(tmp_path / "a/"), "--lead-ms", "0", *small, *SILENT]) == 0
    for flags in ([], ["--paper"], ["--lead-ms", "40"]):
        out = tmp_path / f"r{len(flags)}/"
        assert main(["render", str(js["default"]), "-o", str(out), *flags, *small]) == 0
        assert len(list(out.glob("*.png"))) == len(tracks["default"])
    # bad combinations: one line, exit 2
    for bad in (["--paper", "--lead-ms", "40"], ["--lead-ms", "-5"], ["--lead-ms", "400"]):
        code, err = run_main(["fap", "爸", "-o", str(tmp_path / "x.fap"), *bad, *SILENT], capsys)
        assert code == 2, bad
        assert_one_line_error(err)
        assert "lead" in err


def _sub_actions(command: str) -> dict[str, argparse.Action]:
    sub = next(a for a in get_parser()._actions if isinstance(a, argparse._SubParsersAction))
    return {o: a for a in sub.choices[command]._actions for o in a.option_strings}


@pytest.mark.parametrize("command", ["say", "render", "visemes"])
def test_size_help_says_the_range_and_that_both_views_double_the_width(command):
    # --size used to read "output width and height in px", which --view both contradicts (QA)
    h = _sub_actions(command)["--size"].help
    assert ("64-2048" if command != "visemes" else "64-1024") in h
    assert "twice as wide with --view both" in h
    assert "twice as wide" in _sub_actions(command)["--view"].help
    assert "side view is not framed" in _sub_actions(command)["--framing"].help


@pytest.mark.parametrize("command", ["fap", "speak", "say", "render", "batch", "serve"])
def test_every_numeric_option_states_its_range(command):
    # a number a user types has its limits in --help (QA: beta0s, --seed, render --fps and the
    # batch options had none)
    import re

    for flag, a in _sub_actions(command).items():
        if a.type in (int, float) or getattr(a.type, "__name__", "") == "_port":
            assert re.search(r"\d+-\d+|in [\[(]|> 0|any integer", a.help), (flag, a.help)


def test_expression_tags_in_paper_or_still_mode_are_said_to_be_ignored(tmp_path, caplog):
    """--expression is refused with --paper; a tag written in the text is not an option, so the
    mode runs, but it says that the tag has no effect instead of dropping it silently."""
    import logging

    for mode in ("--paper", "--still"):
        out = tmp_path / f"{mode[2:]}.fap"
        caplog.clear()
        with caplog.at_level(logging.WARNING):
            assert main(["fap", "[joy]你好[/joy]", "-o", str(out), mode, *SILENT]) == 0
        assert out.exists()
        said = [r.getMessage() for r in caplog.records]
        assert len(said) == 1 and "1 expression tag(s) are ignored" in said[0] and mode in said[0]
    caplog.clear()
    with caplog.at_level(logging.WARNING):
        assert main(["fap", "你好？", "-o", str(tmp_path / "q.fap"), "--paper", *SILENT]) == 0
    assert caplog.records == []
