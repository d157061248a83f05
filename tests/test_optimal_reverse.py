"""Reverse problem of issue 7: the least average power that holds a target speed."""

import json
import math

import pytest

from skatesim.errors import ParameterError, SkatesimError
from skatesim.models.base import ModelResult
from skatesim.models.three_mass_2d import ThreeMassParams
from skatesim.optimal import OptimalResult, OptimalSettings, run_optimize
from skatesim.optimal.reverse import min_power, run_min_power, write_min_power
from skatesim.optimal.transcription import layout_for
from skatesim.report.optimal import format_min_power

P = ThreeMassParams(mass=66.0)
COARSE = OptimalSettings(n_harmonics=3, n_steps=20, n_check=120, resim_pairs=2, near_optimal=0.0)
FRACTIONS = (0.97, 0.99, 1.0)   # targets as fractions of the 300 W optimum's speed


@pytest.fixture(scope="module")
def rt(tmp_path_factory):
    """The 300 W speed optimum and the least power for three targets near its speed (one build)."""
    pytest.importorskip("casadi")
    fwd = run_optimize(P, power_avg=300.0, settings=COARSE)
    v = fwd.summary["speed_optimal"]
    out_dir = tmp_path_factory.mktemp("reverse") / "out"
    rev = {f: run_min_power(P, target_speed=f * v, settings=COARSE) for f in FRACTIONS}
    written = write_min_power(rev[1.0], out_dir)
    return {"v": v, "fwd": fwd, "rev": rev, "out_dir": out_dir, "written": written}


@pytest.mark.slow
def test_round_trip_with_the_speed_optimum(rt):
    assert rt["fwd"].summary["solver"]["success"]
    s99, s100 = rt["rev"][0.99].summary, rt["rev"][1.0].summary
    # Measured: v* = 11.699 m/s at 300 W; 0.99 v* needs 291.3 W (drag limit 286.1 W), v* itself 299.4 W:
    # the reverse solve from the cold start finds a technique 0.2 % cheaper than the forward optimum.
    assert s99["power_drag_limit"] < s99["power_min"] < 300.0
    assert abs(s100["power_min"] - 300.0) < 0.015 * 300.0
    for s in (s99, s100):
        assert s["solver"]["status"] == "Solve_Succeeded"


@pytest.mark.slow
def test_warm_start_from_the_speed_optimum_never_needs_more_power(rt):
    """The 300 W optimum is feasible for the reverse problem at v*, so IPOPT can only improve on it."""
    sol = rt["fwd"].solution
    prob = rt["rev"][1.0].solution["problem"]
    r = min_power(prob, layout_for(prob), sol.z, rt["v"])
    # Measured 300.0002 W in 20 iterations: the forward optimum is already a local minimum of the
    # power; the regulariser (traded against speed there, against P / 100 W here) moves it by 2e-4 W.
    assert r["converged"] and r["power"] <= 300.0 * (1 + 1e-5)
    assert r["speed"] >= rt["v"] - 1e-6


@pytest.mark.slow
@pytest.mark.parametrize("fraction", FRACTIONS)
def test_power_respects_energy_balance_and_resimulates(rt, fraction):
    s = rt["rev"][fraction].summary
    assert s["solver"]["success"], s["solver"]["status"]
    # Drag and ice friction alone take k1 v^3 + mu m g v; speed fluctuations only add to it.
    assert s["power_min"] >= s["power_drag_limit"]
    assert s["speed_optimal"] >= s["target_speed"] - 1e-6
    assert abs(s["speed_resimulated"] - s["speed_optimal"]) / s["speed_optimal"] < 1e-4
    # The power found is the limit the technique binds (in the NumPy transcription's recomputation).
    assert abs(s["active_constraints"]["power_avg"]["min_slack"]) < 1e-4
    assert s["limits"]["power_avg"]["value"] == s["power_min"]
    v, g = s["violations"], s["violations_on_optimiser_grid"]
    assert v["leg_max_m"] < 1e-4 and v["leg_min_m"] < 1e-4 and v["v_min_m"] < 1e-4
    assert v["steer_rate_rad_s"] < 1e-2
    assert v["power_max_W"] < 1.0 and v["balance_N"] < 1.0
    assert v["touchdown_work_J"] < 1e-3 and v["recovery_work_J"] < 0.05
    assert v["periodicity_velocity_m_s"] < 1e-5
    assert g["power_max_W"] < 1e-3 and g["balance_N"] < 1e-3
    assert g["periodicity_velocity_m_s"] < 1e-9
    # Every power measure, recomputed over whole strokes (run.stroke_average), at the power found.
    assert v["power_avg_W"] < 1e-2 * s["power_min"]
    assert g["power_avg_W"] < 1e-3 * s["power_min"]   # 0.17 W measured at 0.97 v*


@pytest.mark.slow
def test_a_lower_target_never_needs_more_power(rt):
    powers = [rt["rev"][f].summary["power_min"] for f in FRACTIONS]
    # Measured 277.0, 291.3 and 299.4 W.
    assert powers == sorted(powers), powers


@pytest.mark.slow
def test_summary_files_and_text(rt):
    d = rt["out_dir"]
    assert rt["written"] == [d / "results.csv", d / "summary.json"]
    assert sorted(p.name for p in d.iterdir()) == ["results.csv", "summary.json"]
    s = json.loads((d / "summary.json").read_text())
    assert s["power_min"] == pytest.approx(rt["rev"][1.0].summary["power_min"], rel=1e-12)
    assert s["target_speed"] == pytest.approx(rt["v"], rel=1e-12)
    assert (d / "results.csv").stat().st_size > 0
    text = format_min_power(rt["rev"][1.0])
    assert text == format_min_power(rt["rev"][1.0].summary)
    assert "W" in text and "m/s" in text and "IPOPT" in text


@pytest.mark.slow
def test_min_power_result_is_a_model_result_with_units(rt):
    r = rt["rev"][1.0]
    assert isinstance(r, OptimalResult) and isinstance(r, ModelResult)
    assert r.kind == "min_power" and r.success and r.message == r.summary["solver"]["status"]
    df = r.table
    assert set(df.attrs["units"]) == set(df.columns) and df.attrs["units"]["body_vx"] == "m/s"
    assert len(df) == len(r.t) and r.initial is None and r.sweep.empty
    assert r.power == r.summary["power_min"] and r.speed == r.summary["speed_optimal"]
    assert r.diagnostics["status"] == r.summary["solver"]["status"] and "violations" in r.diagnostics
    assert "least power" in repr(r)


@pytest.mark.slow
def test_write_min_power_failure_leaves_nothing(rt, tmp_path, monkeypatch):
    """A failure after results.csv is staged (writing summary.json) leaves no folder behind."""
    from pathlib import Path

    def boom(*a, **k):
        raise OSError("disk full")

    monkeypatch.setattr(Path, "write_text", boom)
    with pytest.raises(OSError, match="disk full"):
        write_min_power(rt["rev"][1.0], tmp_path / "never")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("target", [-1.0, 0.0, math.nan, math.inf, "fast", None])
def test_bad_target_speed_raises(target):
    with pytest.raises(ParameterError, match="target_speed"):
        run_min_power(P, target_speed=target, settings=COARSE)


def test_power_avg_cannot_be_given_as_a_limit():
    with pytest.raises(ParameterError, match="power_avg"):
        run_min_power(P, target_speed=10.0, settings=COARSE, limits={"power_avg": 300.0})


@pytest.mark.slow
def test_unreachable_target_raises(rt):
    # The reach, force-velocity and balance limits cap the speed at any power (measured: IPOPT
    # Infeasible_Problem_Detected after about 5 s, its last point at 24.8 m/s).
    with pytest.raises(SkatesimError, match="no technique holds"):
        run_min_power(P, target_speed=25.0, settings=COARSE)
