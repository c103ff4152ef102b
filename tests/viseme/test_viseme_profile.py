"""User viseme profiles: overrides change the table and the animation; bad files fail clearly."""

from __future__ import annotations

import numpy as np
import pytest

from ttvs.errors import DataFileError
from ttvs.fap import coarticulate, interpolate
from ttvs.types import VISEME_FAPS, Phone, Syllable, Timeline
from ttvs.viseme import keyframes, load_visemes

JAW = VISEME_FAPS.index(3)


def write(tmp_path, text, name="profile.toml"):
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def test_partial_override(tmp_path):
    p = write(tmp_path, '[F_a]\n"3" = 600\n"5" = -700\nnote = "wide"\n')
    base, table = load_visemes(), load_visemes(p)
    assert table["F_a"][JAW] == 600 and table["F_a"][VISEME_FAPS.index(5)] == -700
    # everything else unchanged
    changed = np.argwhere(table.matrix != base.matrix)
    assert changed.shape[0] == 2
    assert table.sources["F_a"].startswith("profile") and table.profile == str(p)
    assert base["F_a"][JAW] == 510  # the cached default is not modified


def test_full_vector_override(tmp_path):
    vec = list(range(0, 280, 10))
    p = write(tmp_path, f"F_u = {vec}\n")
    assert load_visemes(p)["F_u"].tolist() == [float(v) for v in vec]


def test_profile_changes_the_animation(tmp_path):
    tl = Timeline(
        (Syllable("大", "da4", "d", "a", 4),),
        (Phone("initial", "d", 0.0, 0.1, 0), Phone("final", "a", 0.1, 0.4, 0)),
        0.4, "test",
    )  # fmt: skip
    p = write(tmp_path, '[F_a]\n"3" = 900\n')
    a = interpolate(coarticulate(keyframes(tl, load_visemes()), 0.3), 0.4, 25)
    b = interpolate(coarticulate(keyframes(tl, load_visemes(p)), 0.3), 0.4, 25)
    assert b.values[:, 2].max() > a.values[:, 2].max() + 200
    assert np.array_equal(a.values[:, 3], b.values[:, 3])  # other FAPs untouched


@pytest.mark.parametrize(
    "text,needle",
    [
        ('[F_x]\n"3" = 1\n', "F_x"),  # wrong viseme id
        ('[F_a]\n"15" = 1\n', "'15'"),  # not a viseme FAP
        ("[F_a]\njaw = 1\n", "'jaw'"),  # not a FAP number
        ('[F_a]\n"3" = "wide"\n', "not a number"),
        ('[F_a]\n"3" = true\n', "not a number"),
        ('[F_a]\n"3" = nan\n', "not finite"),
        ('[F_a]\n"3" = 5000\n', "outside"),
        ('[F_a]\n"3" = \n', "valid TOML"),  # missing value: a TOML error
        ("F_u = [1, 2, 3]\n", "expected 28"),  # vector with missing values
        ("F_u = [" + ", ".join(["0"] * 27) + ', "x"]\n', "not a number"),
        ("F_u = 3\n", "expected"),
    ],
)
def test_bad_profiles(tmp_path, text, needle):
    p = write(tmp_path, text)
    with pytest.raises(DataFileError) as exc:
        load_visemes(p)
    msg = str(exc.value)
    assert str(p) in msg and needle in msg


def test_unreadable_profiles(tmp_path):
    with pytest.raises(DataFileError, match="cannot read"):
        load_visemes(tmp_path / "missing.toml")
    with pytest.raises(DataFileError, match="cannot read"):
        load_visemes(tmp_path)  # a directory
    bad = tmp_path / "bin.toml"
    bad.write_bytes(b"\xff\xfe[F_a]\n")
    with pytest.raises(DataFileError, match="UTF-8"):
        load_visemes(bad)


def test_error_names_the_row(tmp_path):
    p = write(tmp_path, '[F_i]\n"44" = "up"\n')
    with pytest.raises(DataFileError) as exc:
        load_visemes(p)
    assert exc.value.row == "F_i.44" and exc.value.file == str(p)
