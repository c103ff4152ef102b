"""The one audio reader: what the aligned engine and render --audio both use."""

from __future__ import annotations

import numpy as np
import pytest
import soundfile

from ttvs.errors import AudioFileError, DataFileError, InputError
from ttvs.export import read_audio as export_read_audio
from ttvs.kernel.audio import read_audio
from ttvs.speech import aligned


def test_one_reader_everywhere():
    assert export_read_audio is read_audio
    assert aligned.read_audio is read_audio


def test_errors_are_both_data_file_and_input_errors(tmp_path):
    with pytest.raises(AudioFileError, match="audio file not found") as info:
        read_audio(tmp_path / "none.wav")
    assert isinstance(info.value, DataFileError) and isinstance(info.value, InputError)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_nan_or_inf_samples_are_one_line(tmp_path, bad):
    p = tmp_path / "nan.wav"
    x = np.zeros(100, np.float32)
    x[10:20] = bad
    soundfile.write(str(p), x, 16000, subtype="FLOAT")
    with pytest.raises(AudioFileError, match="10 of 100 samples are NaN or infinite") as info:
        read_audio(p)
    assert "\n" not in str(info.value)


def test_float_wav_over_full_scale_is_clipped(tmp_path):
    p = tmp_path / "loud.wav"
    soundfile.write(str(p), np.array([2.0, -3.0, 0.5], np.float32), 8000, subtype="FLOAT")
    x, sr = read_audio(p)
    assert sr == 8000 and x.tolist() == [1.0, -1.0, 0.5]
