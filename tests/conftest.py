"""Shared test infrastructure: cached virtual trials, file ordering for xdist, third-party samples.

Session-scoped fixtures
    ``example_trial``
        ``example_trial(name)``: the bundled example trial ``name``, read once per session
        (a :class:`~skatesim.trial.Trial` is immutable, so the tests share one object).
    ``rider1_clean`` / ``rider1_noisy``
        The identification round-trip trials of rider 1 (``RIDERS[1]``) with their
        ``three_mass_2d`` inputs: 4 noise-free strokes, and 8 strokes with the example
        noise (``EXAMPLE_NOISE``, seed 0). Used by ``test_identify_*.py``.

Markers (registered in ``pyproject.toml``)
    ``slow``
        A test that takes more than about 10 s (IPOPT solves, model fits, noise
        bootstraps). They run by default; ``python -m pytest -m "not slow"`` leaves them out.
    ``real_sample(*names, twin="test_...")``
        The test reads third-party sample files (``names``, under ``SHARED_SAMPLES``,
        i.e. ``../shared/data/mocap_samples`` from the project root, which a clone elsewhere
        does not have). It is skipped, with the reason, only when a file is absent, and only
        if its module has the fixture-based twin test ``twin`` that runs on ``tests/data``
        always; a ``real_sample`` test without a twin fails instead of skipping.
"""

from __future__ import annotations

import functools
from pathlib import Path

import pytest

TESTS = Path(__file__).resolve().parent
#: Third-party sample files beside the project (absent in a fresh clone elsewhere, e.g. CI).
SHARED_SAMPLES = TESTS.parents[1] / "shared" / "data" / "mocap_samples"


# -------------------------------------------------------------------------- scheduling
def _slow_files_first(items) -> None:
    """Files with ``slow`` tests first, then the others by test count (most first).

    With ``--dist loadfile --no-loadscope-reorder`` (pyproject.toml) xdist hands out the files in
    this order, so the long files start early and the many short ones fill the end of both
    workers (xdist's own reorder, by test count alone, leaves the few-test slow files to the
    end). Within a file the collection order is kept.
    """
    files: dict[str, list] = {}
    for item in items:
        files.setdefault(item.nodeid.split("::", 1)[0], []).append(item)
    slow = {f for f, its in files.items() if any(i.get_closest_marker("slow") for i in its)}
    order = sorted(files, key=lambda f: (f not in slow, -len(files[f])))
    items[:] = [item for f in order for item in files[f]]


# ------------------------------------------------------------------ third-party samples
_MISSING_TWIN = pytest.StashKey[str]()


def pytest_collection_modifyitems(config, items):
    _slow_files_first(items)
    for item in items:
        mark = item.get_closest_marker("real_sample")
        if mark is None:
            continue
        twin = mark.kwargs.get("twin")
        module = getattr(item, "module", None)
        if not twin or not callable(getattr(module, twin, None)):
            reason = (f"real_sample test {item.nodeid} names no fixture-based twin "
                      f"(twin={twin!r} not found in its module); add one that runs on tests/data")
            item.stash[_MISSING_TWIN] = reason
            continue
        missing = [n for n in mark.args if not (SHARED_SAMPLES / n).is_file()]
        if missing:
            item.add_marker(pytest.mark.skip(
                reason=(f"third-party sample(s) {', '.join(missing)} absent from {SHARED_SAMPLES} "
                        f"(a clone without ../shared/data); its fixture twin {twin} runs instead")))


def pytest_runtest_setup(item):
    reason = item.stash.get(_MISSING_TWIN, None)
    if reason is not None:
        pytest.fail(reason, pytrace=False)


# ---------------------------------------------------------------------- virtual trials
@pytest.fixture(scope="session")
def example_trial():
    """``example_trial(name)`` -> the bundled example ``name`` as a Trial, read once."""
    from skatesim.io.native import read_trial
    from skatesim.virtual.examples import example_path

    @functools.lru_cache(maxsize=None)
    def load(name: str):
        return read_trial(example_path(name))

    return load


def _rider1():
    from skatesim.models import three_mass_2d as M
    from skatesim.virtual.skater import RIDERS

    return M, M.ThreeMassParams(**RIDERS[1])


@pytest.fixture(scope="session")
def rider1_clean():
    """(trial, inputs): rider 1, 4 noise-free strokes, lead 0.305 s."""
    from skatesim.virtual.skater import make_trial

    M, true = _rider1()
    trial, _ = make_trial(true, n_strokes=4, lead=0.305, name="clean")
    return trial, M.inputs_from(trial)


@pytest.fixture(scope="session")
def rider1_noisy():
    """(trial, inputs): rider 1, 8 strokes with EXAMPLE_NOISE (seed 0), lead 0.305 s."""
    from skatesim.virtual.skater import EXAMPLE_NOISE, make_trial

    M, true = _rider1()
    trial, _ = make_trial(true, n_strokes=8, lead=0.305, noise=EXAMPLE_NOISE, seed=0, name="noisy")
    return trial, M.inputs_from(trial)
