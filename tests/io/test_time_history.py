"""Recordings: CSV and MAT time histories, uniform sampling, refusals with line and column."""

import io

import numpy as np
import pytest
import scipy.io

from app.io import SpectrumFormatError, TimeHistory, read_time_history, write_time_history_csv

FS = 512.0


def _csv(n=128, fs=FS, header="time_s,accel (m/s^2),force [N]", jitter=None, delimiter=","):
    t = np.arange(n) / fs
    if jitter is not None:
        t[jitter] += 0.3 / fs
    rows = [delimiter.join(f"{x:.9g}" for x in (ti, np.sin(ti), 2 * ti)) for ti in t]
    return (header.replace(",", delimiter) + "\n" + "\n".join(rows) + "\n").encode()


def test_csv_reads_channels_units_and_rate():
    th = read_time_history(_csv(), name="rec.csv")
    assert th.fs_hz == FS and th.n_samples == 128 and th.duration_s == 0.25
    assert list(th.channels) == ["accel", "force"]
    assert th.units == {"accel": "m/s^2", "force": "N"}
    np.testing.assert_allclose(th.channel("Force"), 2 * th.time_s, rtol=1e-8)
    with pytest.raises(ValueError, match="no channel 'disp'; channels: accel, force"):
        th.channel("disp")


def test_semicolon_decimal_comma_and_milliseconds():
    text = _csv(delimiter=";").decode().replace(".", ",").replace("time_s", "Time (ms)")
    th = read_time_history(text.encode())
    assert th.fs_hz == pytest.approx(FS * 1000)  # time stamps read as milliseconds


@pytest.mark.parametrize(
    ("content", "line", "column", "fragment"),
    [
        (_csv(jitter=40), 42, 1, "breaks uniform sampling"),
        (_csv().replace(b"\n0.00390625,", b"\n-1,"), 4, 1, "does not follow"),
        (_csv(header="seconds,accel,force"), 1, 4, "missing column time_s"),
        (_csv(header="accel,force,other"), 1, 4, "missing column time_s"),
        (_csv(header="time_s (min),accel,force"), 1, 1, "expected s or ms"),
        (_csv(header="time_s,accel,Accel [g]"), 1, 3, "repeats"),
        (_csv(n=10), 12, 1, "only 10 samples"),
        (_csv().replace(b"\n0.0078125,", b"\n0.0078125x,"), 6, 1, "not a number"),
    ],
    ids=["jitter", "backwards", "time-not-named", "no-time", "time-unit", "dup", "short", "cell"],
)
def test_refusals_name_line_and_column(content, line, column, fragment):
    with pytest.raises(SpectrumFormatError) as info:
        read_time_history(content, name="rec.csv")
    assert (info.value.line, info.value.column) == (line, column), str(info.value)
    assert fragment in str(info.value)


def test_size_limit():
    with pytest.raises(SpectrumFormatError, match="larger than the limit of 100 bytes"):
        read_time_history(_csv(), max_bytes=100)


def test_mat_with_rate_or_time_vector():
    x = np.random.default_rng(0).standard_normal(256)
    for variables in (
        {"fs_hz": 1024.0, "accel": x, "force": 2 * x},
        {"time_s": np.arange(256) / 1024, "accel": x, "force": 2 * x},
    ):
        buffer = io.BytesIO()
        scipy.io.savemat(buffer, variables)
        th = read_time_history(buffer.getvalue())
        assert th.fs_hz == 1024.0
        np.testing.assert_array_equal(th.channel("force"), 2 * x)
    buffer = io.BytesIO()
    scipy.io.savemat(buffer, {"accel": x})
    with pytest.raises(SpectrumFormatError, match="expected time_s or fs_hz"):
        read_time_history(buffer.getvalue())


def test_write_read_round_trip():
    x = np.random.default_rng(1).standard_normal((2, 300))
    th = TimeHistory(2000.0, {"a": x[0], "b": x[1]}, {"a": "m/s^2", "b": ""})
    buffer = io.StringIO()
    write_time_history_csv(th, buffer, digits=17)
    back = read_time_history(buffer.getvalue().encode())
    assert back.fs_hz == 2000.0 and back.units == {"a": "m/s^2", "b": ""}
    np.testing.assert_array_equal(back.channel("a"), x[0])


def test_channel_names_are_case_insensitive_and_checked():
    th = TimeHistory(100.0, {"Accel": np.zeros(70)}, {"Accel": "g"})
    assert list(th.channels) == ["accel"] and th.units == {"accel": "g"}
    assert th.channel("ACCEL").size == 70
    with pytest.raises(ValueError, match="differ only in case"):
        TimeHistory(100.0, {"a": np.zeros(70), "A": np.zeros(70)})
    with pytest.raises(ValueError, match="differ in length"):
        TimeHistory(100.0, {"a": np.zeros(70), "b": np.zeros(71)})
    with pytest.raises(ValueError, match="positive sampling rate"):
        TimeHistory(0.0, {"a": np.zeros(70)})
