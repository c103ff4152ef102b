"""Hostile viseme profiles: one line naming the file, never RecursionError or OverflowError."""

from __future__ import annotations

import pytest

from ttvs.errors import DataFileError
from ttvs.viseme.table import MAX_PROFILE_BYTES, MAX_PROFILE_DEPTH, load_visemes


def _profile(tmp_path, text: str):
    p = tmp_path / "p.toml"
    p.write_text(text, encoding="utf-8")
    return p


def _one_line(exc: pytest.ExceptionInfo) -> str:
    msg = str(exc.value)
    assert "\n" not in msg and len(msg) < 300, msg
    return msg


@pytest.mark.parametrize(
    "body",
    [
        "x = " + "[" * 3000 + "]" * 3000,  # arrays: tomllib recursed until RecursionError
        "x = " + "{a = " * 3000 + "1" + "}" * 3000,  # inline tables
        "[F_a]\n3 = " + "[" * 5 + "1" + "]" * 5,  # only a little too deep
    ],
)
def test_deep_nesting_is_one_line(tmp_path, body):
    with pytest.raises(DataFileError, match=f"nested more than {MAX_PROFILE_DEPTH} levels") as e:
        load_visemes(_profile(tmp_path, "[F_a]\n" + body if body.startswith("x") else body))
    assert "p.toml" in _one_line(e)


@pytest.mark.parametrize("digits", ["9" * 400, "-" + "9" * 400])
def test_a_400_digit_number_is_out_of_range(tmp_path, digits):
    with pytest.raises(DataFileError, match=r"outside its plausible range") as e:
        load_visemes(_profile(tmp_path, f'[F_a]\n"3" = {digits}\n'))
    msg = _one_line(e)
    assert "(F_a.3)" in msg and "..." in msg


def test_a_400_digit_vector_entry(tmp_path):
    vec = ", ".join(["0"] * 27 + ["9" * 400])
    with pytest.raises(DataFileError, match=r"FAP 60 value 9+\.\.\. is outside") as e:
        load_visemes(_profile(tmp_path, f"F_a = [{vec}]\n"))
    _one_line(e)


def test_size_cap(tmp_path):
    big = "# " + "x" * MAX_PROFILE_BYTES + '\n[F_a]\n"3" = 500\n'
    with pytest.raises(DataFileError, match="larger than 256 KiB") as e:
        load_visemes(_profile(tmp_path, big))
    _one_line(e)


def test_a_long_wrong_value_is_cut(tmp_path):
    with pytest.raises(DataFileError, match=r"got 'yyyy") as e:
        load_visemes(_profile(tmp_path, "F_a = '" + "y" * 5000 + "'\n"))
    _one_line(e)


def test_a_legal_profile_still_loads(tmp_path):
    t = load_visemes(_profile(tmp_path, '[F_a]\n"3" = 560\nnote = "wider"\n'))
    assert t["F_a"][0] == 560.0
