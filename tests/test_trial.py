"""Tests of skatesim.trial.Trial."""

import numpy as np
import pandas as pd
import pytest

from skatesim.errors import GapError, MissingSignalError, TrialFormatError, TrialTooShortError
from skatesim.trial import Trial


def make(n=101, dt=0.01, **kw):
    t = np.arange(n) * dt
    signals = {"body_x": 6.0 * t, "body_y": np.sin(t), "skate_l_contact": (t < 0.5) * 1.0}
    return Trial(t, signals, **kw)


def test_basic_properties():
    tr = make(metadata={"mass": 70.0}, name="lap1", source="lap1.csv")
    assert tr.n_samples == 101
    assert tr.duration == pytest.approx(1.0)
    assert tr.sample_rate == pytest.approx(100.0)
    assert tr.columns == ["body_x", "body_y", "skate_l_contact"]
    assert "body_x" in tr and "skate_r_x" not in tr
    assert tr.time.dtype == np.float64 and tr.time.shape == (101,)
    assert tr["body_x"][-1] == pytest.approx(6.0)
    assert tr.metadata == {"mass": 70.0}
    assert tr.name == "lap1" and tr.source == "lap1.csv"


def test_arrays_and_mapping_are_read_only_and_copied():
    t = np.arange(5) * 0.1
    x = np.ones(5)
    meta = {"mass": 70.0}
    tr = Trial(t, {"body_x": x}, metadata=meta)
    x[0] = 99.0
    meta["mass"] = 1.0
    assert tr["body_x"][0] == 1.0
    assert tr.metadata["mass"] == 70.0
    with pytest.raises(ValueError):
        tr.time[0] = 1.0
    with pytest.raises(ValueError):
        tr["body_x"][0] = 1.0
    with pytest.raises(TypeError):
        tr.signals["new"] = np.zeros(5)


def test_missing_signal_names_it_and_lists_available():
    tr = make(name="lap1")
    with pytest.raises(MissingSignalError, match="skate_r_x") as e:
        tr["skate_r_x"]
    assert "body_x" in str(e.value) and "lap1" in str(e.value)


def test_require_lists_all_missing_and_model():
    tr = make(name="lap1")
    tr.require("body_x", "body_y")
    with pytest.raises(MissingSignalError) as e:
        tr.require("body_x", "skate_l_normal", "skate_r_normal", model="three-mass-2d")
    msg = str(e.value)
    for part in ("skate_l_normal", "skate_r_normal", "three-mass-2d", "body_y", "lap1"):
        assert part in msg


def test_require_duration():
    tr = make(n=81, name="short")  # 0.8 s
    tr.require_duration(0.5, "x")
    with pytest.raises(TrialTooShortError) as e:
        tr.require_duration(2.0, "a stroke analysis")
    assert "trial 'short'" in str(e.value)
    assert "lasts 0.8 s; a stroke analysis needs at least 2 s" in str(e.value)


@pytest.mark.parametrize(
    "time, match",
    [
        (np.zeros((3, 2)), "1-D"),
        ([0.0], "at least 2"),
        ([0.0, np.nan, 0.2], "non-finite"),
        ([0.0, 0.1, 0.1, 0.2], r"duplicate time at sample index 2.*0\.1"),
        ([0.0, 0.1, 0.05, 0.2], r"time goes backwards at sample index 2.*0\.1.*0\.05"),
    ],
)
def test_bad_time(time, match):
    n = np.size(time) if np.ndim(time) == 1 else 3
    with pytest.raises(TrialFormatError, match=match) as e:
        Trial(time, {"body_x": np.zeros(n)}, name="bad", source="bad.csv")
    assert "bad.csv" in str(e.value)


def test_bad_signals():
    t = np.arange(10) * 0.1
    with pytest.raises(TrialFormatError, match=r"'body_x' has 9 samples but time has 10"):
        Trial(t, {"body_x": np.zeros(9)})
    with pytest.raises(TrialFormatError, match=r"'body_x' must be 1-D"):
        Trial(t, {"body_x": np.zeros((10, 2))})
    x = np.zeros(10)
    x[[3, 7]] = [np.nan, np.inf]
    with pytest.raises(TrialFormatError) as e:
        Trial(t, {"body_x": x}, name="gappy")
    msg = str(e.value)
    assert "'body_x'" in msg and "1 infinite" in msg and "7 (t=0.7 s)" in msg and "gappy" in msg
    with pytest.raises(TrialFormatError, match="reserved"):
        Trial(t, {"time": t})


def test_with_signals_metadata_slice():
    tr = make(metadata={"mass": 70.0}, name="lap1")
    tr2 = tr.with_signals(body_x=np.zeros(101), skate_r_x=np.ones(101))
    assert tr2.columns == ["body_x", "body_y", "skate_l_contact", "skate_r_x"]
    assert np.all(tr2["body_x"] == 0) and tr["body_x"][-1] == pytest.approx(6.0)
    with pytest.raises(TrialFormatError):
        tr.with_signals(bad=np.zeros(3))
    tr3 = tr.with_metadata(mass=80.0, athlete="A")
    assert tr3.metadata == {"mass": 80.0, "athlete": "A"} and tr.metadata == {"mass": 70.0}
    s = tr.slice(0.2, 0.5)
    assert s.time[0] == pytest.approx(0.2) and s.time[-1] == pytest.approx(0.5)
    assert s.n_samples == 31 and s.name == "lap1"
    np.testing.assert_array_equal(s["body_x"], 6.0 * s.time)
    with pytest.raises(TrialTooShortError):
        tr.slice(5.0, 6.0)


def test_pandas_round_trip():
    tr = make(metadata={"mass": 70.0})
    df = tr.to_pandas()
    assert list(df.columns) == ["time", "body_x", "body_y", "skate_l_contact"]
    back = Trial.from_pandas(df, metadata=tr.metadata, name="b")
    np.testing.assert_array_equal(back.time, tr.time)
    for c in tr.columns:
        np.testing.assert_array_equal(back[c], tr[c])
    with pytest.raises(TrialFormatError, match="no 'time' column"):
        Trial.from_pandas(pd.DataFrame({"t": [0.0, 1.0], "body_x": [0.0, 1.0]}))


def test_gaps_are_kept_tabulated_and_refused_only_where_required():
    t = np.arange(10) * 0.1
    x = np.arange(10.0)
    x[[0, 4, 5]] = np.nan
    tr = Trial(t, {"body_x": x, "body_y": np.ones(10)}, name="gappy")
    assert tr.has_gaps and np.isnan(tr["body_x"][4])
    rows = tr.gaps()
    assert [(r["signal"], r["where"], r["samples"]) for r in rows] == [("body_x", "start", 1),
                                                                        ("body_x", "interior", 2)]
    # The interior gap is bridged from the valid sample at 0.3 s to the one at 0.6 s.
    assert rows[1]["t_start"] == pytest.approx(0.4) and rows[1]["duration"] == pytest.approx(0.3)
    tr.require("body_y")
    with pytest.raises(GapError) as e:
        tr.require("body_x", "body_y", model="demo")
    assert e.value.signals == ("body_x",) and "0.4000" in str(e.value) and "demo" in str(e.value)


def test_fill_gaps_fills_interior_up_to_the_limit_only():
    t = np.arange(12) * 0.1
    x = 2.0 * t + 1.0  # a straight line: linear filling must reproduce it exactly
    x[[0, 3, 6, 7, 8]] = np.nan
    tr = Trial(t, {"body_x": x}).fill_gaps(0.2)
    v = tr["body_x"]
    assert np.isnan(v[0])                       # at the start: nothing to interpolate from
    assert v[3] == pytest.approx(2.0 * 0.3 + 1.0)  # 0.2 s between valid neighbours: filled
    assert np.isnan(v[6:9]).all()               # 0.4 s: longer than the limit
    (rec,) = tr.metadata["gap_filling"]
    assert rec["samples"] == 1 and rec["method"] == "linear"
    c = np.array([1, 1, np.nan, 0, 0, np.nan, 0, 0.0])
    tc = Trial(np.arange(8) * 0.1, {"skate_l_contact": c}).fill_gaps(1.0)
    assert np.isnan(tc["skate_l_contact"][2]) and tc["skate_l_contact"][5] == 0  # a flag is never blended
