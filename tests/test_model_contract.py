"""The model contract (skatesim.models.base.Model), checked for every registered model and a toy.

The toy model below is what docs/architecture.md shows a newcomer: one class, one registry line
(here ``skatesim.register``). It is a skater gliding without pushing under air drag and ice
friction, whose speed has a closed form; the contract test runs the same checks on it as on the
five built-in models, so a model that misses a piece fails here.
"""

import dataclasses
import json
import warnings
from dataclasses import dataclass

import numpy as np
import pandas as pd
import pytest

import skatesim
from skatesim.models.base import Comparison, ModelResult, check_model
from skatesim.parameters import param, validate_fields

#: Each registered model's bundled example (its ``example`` attribute): a new model is checked here
#: as soon as it is registered with one.
EXAMPLE_OF = {name: skatesim.MODELS[name].example for name in skatesim.MODELS}


# --------------------------------------------------------------------------- the toy model
@dataclass(frozen=True)
class GlideParams:
    """A gliding skater: ``m v' = -(k1 v^2 + mu m g)``."""

    mass: float = param(None, "kg", (20, 250), "required: trial metadata 'mass'")
    k1: float = param(0.16, "N s^2/m^2", (0, 2), "default: Schwab et al. Table 1, rider 1", fit=(0.1, 0.3))
    mu: float = param(0.005, "-", (0, 0.2), "default: as three-mass-2d")
    g: float = param(9.81, "m/s^2", (9.7, 9.9), "default: standard gravity")

    def __post_init__(self):
        validate_fields(self)


@dataclass(frozen=True)
class GlideInputs:
    time: np.ndarray
    measured_x: np.ndarray
    initial_state: tuple  # (x0, v0)


@dataclass(frozen=True, kw_only=True, eq=False)
class GlideResult(ModelResult):
    x: np.ndarray
    v: np.ndarray

    def _table(self):
        return pd.DataFrame({"time": self.t, "body_x": self.x, "body_vx": self.v})


class ToyGlide:
    name = "toy-glide"
    Params = GlideParams
    references = ("schwab",)
    report = "generic"

    def inputs_from(self, trial):
        trial.require("body_x", model=self.name)
        x = np.asarray(trial["body_x"], float)
        t = trial.time
        return GlideInputs(time=t, measured_x=x, initial_state=(x[0], (x[1] - x[0]) / (t[1] - t[0])))

    def initial_state(self, inputs, params):
        # The explicit fitting step: the start speed that best follows the measured positions.
        from scipy.optimize import least_squares

        def residual(z):
            trial_inputs = dataclasses.replace(inputs, initial_state=(inputs.measured_x[0], z[0]))
            return self.simulate(trial_inputs, params).x - inputs.measured_x

        v0 = least_squares(residual, [inputs.initial_state[1]], xtol=1e-14, ftol=1e-14).x[0]
        return dataclasses.replace(inputs, initial_state=(inputs.measured_x[0], v0))

    def simulate(self, inputs, params):
        # Closed form of m v' = -(k1 v^2 + c), c = mu m g: v = a tan(atan(v0/a) - b t), a = sqrt(c/k1).
        t = inputs.time - inputs.time[0]
        x0, v0 = inputs.initial_state
        c = params.mu * params.mass * params.g
        a, b = np.sqrt(c / params.k1), np.sqrt(c * params.k1) / params.mass
        phi = np.arctan(v0 / a)
        v = a * np.tan(phi - b * t)
        x = x0 + params.mass / params.k1 * np.log(np.cos(phi - b * t) / np.cos(phi))
        return GlideResult(t=inputs.time, x=x, v=v, energy={}, diagnostics={"method": "closed form"})

    def compare(self, result, inputs):
        e = result.x - inputs.measured_x
        table = pd.DataFrame({"unit": ["m"], "RMSE": [float(np.sqrt(np.mean(e ** 2)))]},
                             index=pd.Index(["body_x"], name="variable"))
        return Comparison(table=table, objective=float(table["RMSE"].iloc[0]), objective_name="RMSE of x")

    def summarize(self, trial, inputs, params, provenance, result, comparison, settings):
        return {"mean_speed": float(np.mean(result.v)), "warnings": ["toy model: no push"]}


def glide_trial(k1=0.2, mass=70.0, v0=9.0, n=401):
    p = GlideParams(mass=mass, k1=k1)
    t = np.linspace(0, 8, n)
    res = ToyGlide().simulate(GlideInputs(t, np.zeros(n), (0.0, v0)), p)
    return skatesim.Trial(t, {"body_x": res.x, "body_y": np.zeros(n)}, {"mass": mass}, name="glide-toy")


TOY = ToyGlide()


#: Settings that keep the contract checks quick; they change step sizes and stride counts, not the contract.
QUICK_OVERRIDES = {"ski-leg-forward": {"strides": 4.0}}
QUICK_OPTIONS = {"ski-leg-inverse": {"h": 5e-3}, "ski-leg-forward": {"h": 1e-2}}


def _model_and_trial(name):
    if name == "toy-glide":
        return TOY, glide_trial()
    return skatesim.get_model(name), skatesim.example(EXAMPLE_OF[name])


# --------------------------------------------------------------------------- the contract
def test_registry_holds_the_five_models():
    assert list(skatesim.MODELS) == ["three-mass-2d", "two-mass-3d", "point-mass-grf", "ski-leg-inverse",
                                     "ski-leg-forward"]
    assert all(ex in skatesim.EXAMPLES for ex in EXAMPLE_OF.values())


@pytest.mark.parametrize("name", [*EXAMPLE_OF, "toy-glide"])
def test_model_follows_the_contract(name):
    model, trial = _model_and_trial(name)
    assert check_model(model) == []
    assert isinstance(model, skatesim.Model)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        a = skatesim.analyze(trial, model=model, overrides=QUICK_OVERRIDES.get(name),
                             **QUICK_OPTIONS.get(name, {}))
    assert isinstance(a.result, ModelResult) and isinstance(a.comparison, Comparison)
    # Every warning of the summary is also a SkatesimWarning.
    emitted = {str(w.message) for w in caught if issubclass(w.category, skatesim.SkatesimWarning)}
    assert set(a.warnings) <= emitted
    # Every result column has a unit.
    units = a.results.attrs["units"]
    assert set(units) == set(a.results.columns) and all(isinstance(u, str) and u for u in units.values())
    assert units["time"] == "s"
    assert a.result.t.shape == (len(a.results),)
    for attr in ("energy", "diagnostics"):
        assert isinstance(getattr(a.result, attr), dict)
    assert isinstance(a.result.success, bool) and isinstance(a.result.message, str)
    # Parameters: value, unit, source for every field of the model's Params.
    assert list(a.parameters.columns) == ["value", "unit", "source"]
    assert set(a.parameters.index) == {f.name for f in dataclasses.fields(model.Params)}
    assert "unit" in a.metrics.columns
    # The summary is JSON, and the notebook repr is short.
    json.dumps(a.summary)
    assert a.summary["model"] == model.name
    assert len(repr(a)) < 800 and repr(a).count("\n") <= 6
    assert "<div" in a._repr_html_()


@pytest.mark.parametrize("missing", ["compare", "simulate", "Params", "summarize"])
def test_a_model_missing_a_piece_is_refused(missing):
    attrs = {k: getattr(ToyGlide, k) for k in ("name", "Params", "references", "report", "inputs_from",
                                                "initial_state", "simulate", "compare", "summarize")}
    del attrs[missing]
    broken = type("Broken", (), attrs)()
    assert any(missing in p for p in check_model(broken))
    with pytest.raises(skatesim.ModelContractError, match=missing):
        skatesim.get_model(broken)
    with pytest.raises(TypeError):       # a ModelContractError is a TypeError
        skatesim.analyze(glide_trial(), model=broken)


def test_params_without_field_metadata_are_refused():
    @dataclass(frozen=True)
    class Bare:
        mass: float = 70.0

    class M(ToyGlide):
        Params = Bare
    assert any("param()" in p for p in check_model(M()))


def test_outside_model_runs_through_analyze_and_recovers_its_drag():
    """The toy's closed form is exact: on its own trial the error is at rounding level, and with
    the wrong k1 it is not (the comparison is not an echo)."""
    trial = glide_trial(k1=0.2)
    good = skatesim.analyze(trial, model=TOY, overrides={"k1": 0.2})
    bad = skatesim.analyze(trial, model=TOY, overrides={"k1": 0.25})
    assert good.comparison.objective < 1e-6
    assert bad.comparison.objective > 1e-2
    assert good.parameters.loc["k1", "source"] == "user (--set)"
    assert good.parameters.loc["mass", "source"] == "trial metadata"


def test_registering_an_outside_model_and_writing_its_report(tmp_path):
    reg = skatesim.models.Registry({})
    reg.register(TOY)
    assert list(reg) == ["toy-glide"] and reg["toy-glide"] is TOY
    with pytest.raises(skatesim.ParameterError, match="registered already"):
        reg.register(TOY)
    a = skatesim.analyze(glide_trial(), model=TOY)
    written = skatesim.write_analysis(a, tmp_path / "out")
    names = {p.name for p in written}
    assert {"results.csv", "summary.json", "report.html"} <= names
    assert "toy model: no push" in (tmp_path / "out" / "report.html").read_text()


def test_unknown_model_and_unknown_option_are_value_errors():
    trial = glide_trial()
    with pytest.raises(ValueError, match="unknown model 'ski-leg'.*three-mass-2d"):
        skatesim.analyze(trial, model="ski-leg")
    with pytest.raises(ValueError, match="no option.*substeps"):
        skatesim.analyze(trial, model=TOY, substeps=2)


def test_error_classes_are_builtin_exceptions_too():
    e = skatesim.errors
    assert issubclass(e.ParameterError, ValueError) and issubclass(e.TrialFormatError, ValueError)
    assert issubclass(e.UnitsError, ValueError) and issubclass(e.MissingSignalError, KeyError)
    assert issubclass(e.SkatesimWarning, UserWarning)
    # A KeyError's message is printed as written, not quoted.
    assert str(e.MissingSignalError("trial lacks body_x")) == "trial lacks body_x"
    with pytest.raises(KeyError):
        skatesim.Trial(np.arange(3.0), {"a_x": np.zeros(3)}).require("body_x")
    with pytest.raises(ValueError):
        skatesim.ThreeMassParams(mass=-1.0)


def test_example_returns_a_trial_and_refuses_unknown_names():
    tr = skatesim.example("speed-skating-straight")
    assert isinstance(tr, skatesim.Trial) and tr.name == "speed-skating-straight"
    with pytest.raises(ValueError, match="unknown example"):
        skatesim.example("no-such-trial")


QUICK = QUICK_OVERRIDES


@pytest.mark.parametrize("name", list(EXAMPLE_OF))
def test_cli_and_python_give_the_same_numbers(name, tmp_path):
    """``skatesim analyze --example E`` and ``skatesim.analyze(skatesim.example(E), model=M)`` agree."""
    from skatesim.cli import main
    sets = [a for k, v in QUICK.get(name, {}).items() for a in ("--set", f"{k}={v}")]
    assert main(["analyze", "--example", EXAMPLE_OF[name], "--model", name, "--no-report", *sets,
                 "--out", str(tmp_path)]) == 0
    cli = json.loads((tmp_path / "summary.json").read_text())
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", skatesim.SkatesimWarning)
        py = skatesim.analyze(skatesim.example(EXAMPLE_OF[name]), model=name, overrides=QUICK.get(name))
    assert cli["model"] == py.summary["model"] == name
    assert cli["metrics"] == json.loads(json.dumps(py.summary["metrics"]))
    assert cli["parameters"] == json.loads(json.dumps(py.summary["parameters"]))
    table = pd.read_csv(tmp_path / "results.csv")
    numeric = [c for c in table.columns if table[c].dtype.kind in "fi"]
    np.testing.assert_allclose(table[numeric].to_numpy(float), py.results[numeric].to_numpy(float),
                               rtol=1e-8, atol=1e-9)


def test_sidecar_parameters_reach_every_model_with_their_source():
    """The trial's ``parameters`` are one mechanism of skatesim.parameters.resolve, not a ski special
    case: a speed-skating trial and the toy take them too, and --set still wins."""
    base = skatesim.example("speed-skating-straight")
    meta = {**base.metadata, "parameters": {"alpha": {"value": 0.7, "source": "lab estimate"}, "k1": 0.2,
                                            "not_a_parameter": 1.0}}
    trial = skatesim.Trial(base.time, base.signals, meta, name="with-parameters")
    params, info = skatesim.get_model("three-mass-2d").resolve_params({"k1": 0.15}, trial.metadata)
    assert (params.alpha, info["alpha"]["source"]) == (0.7, "lab estimate")
    assert (params.k1, info["k1"]["source"]) == (0.15, "user (--set)")
    assert info["mass"]["source"] == "trial metadata"
    toy, _ = ModelBaseToy().resolve_params(None, {"mass": 70.0, "parameters": {"k1": 0.25}})
    assert toy.k1 == 0.25
    with pytest.raises(ValueError, match="no 'value'"):
        skatesim.get_model("two-mass-3d").resolve_params(None, {"mass": 60, "parameters": {"eta": {"v": 1}}})


class ModelBaseToy(skatesim.models.base.ModelBase):
    name, Params = "toy-base", GlideParams
