"""Shared fixtures. All randomness is seeded (the project rule: tests assert real behaviour)."""

from __future__ import annotations

import os
import signal

import numpy as np
import pytest

from ballbot.model import BallbotParams, SpatialModel, fast
from ballbot.model import quaternion as quat

VARIANTS = ("unconstrained", "damped", "ball_yaw", "imd")


@pytest.fixture
def params() -> BallbotParams:
    return BallbotParams.thesis()


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20120801)


#: the two paths a physics test runs on (model/fast.py): the compiled C core and the readable
#: Python code. A slip made in only one of them must fail a physics test on that path, not only
#: the compiled-vs-Python comparison of tests/test_fast.py.
PATHS = ("compiled", "python")
#: the paths the fixture below runs, a comma-separated subset of PATHS in $BALLBOT_TEST_PATHS
#: (default: both); tools/mutants.py names the one path its mutant is on, the other is skipped
SELECTED_PATHS = tuple(
    name.strip() for name in os.environ.get("BALLBOT_TEST_PATHS", ",".join(PATHS)).split(",")
)
if not set(SELECTED_PATHS) <= set(PATHS):
    raise ValueError(f"BALLBOT_TEST_PATHS={','.join(SELECTED_PATHS)}: choose from {PATHS}")


@pytest.fixture(params=PATHS)
def implementation(request) -> str:
    """Run the test on each path: within it ``implementation="auto"`` (the default of
    SpatialModel, and through it of the simulators and the controllers' internal models) means
    this one, whatever ``$BALLBOT_IMPLEMENTATION`` says outside (fast.forced sets it for the
    test). Objects made before the test (module fixtures, caches) keep the path they were made
    on, so a test using this fixture builds its models itself."""
    if request.param not in SELECTED_PATHS:
        pytest.skip(f"the {request.param} path is not selected (BALLBOT_TEST_PATHS)")
    if request.param == "compiled" and not fast.available():
        pytest.skip("the compiled fast path is not built")
    with fast.forced(request.param):
        yield request.param


def random_state(model: SpatialModel, rng: np.random.Generator, tilt=0.15, rate=0.6, roll=3.0):
    """A random moving constraint-consistent state: tilt (rad), rates (rad/s)."""
    q_b = quat.from_rotation_vector(rng.normal(size=3) * tilt)
    w_b = rng.normal(size=3) * rate
    w_r = rng.normal(size=3) * roll
    ball_xy = rng.normal(size=2)
    q_r = quat.normalize(rng.normal(size=4))
    return model.consistent_state(q_b, w_b, w_r, ball_xy, q_r)


class EffortExceeded(AssertionError):
    """An integration needed far more steps than a smooth model does: it blew up."""


def bounded(fun, max_nfev: int = 50_000):
    """``fun`` for solve_ivp, failing the test once it has been evaluated ``max_nfev`` times.

    The physics tests integrate at rtol ~1e-12; a broken model (an energy source, a stiff
    blow-up) would have the integrator crawl for many minutes before any assertion ran. The
    sound models need ~1300 evaluations for the 2 s energy test (DOP853, rtol 1e-12), so the
    bound, ~40× that, fails a broken one within seconds."""
    count = 0

    def wrapped(t, x, *args):
        nonlocal count
        count += 1
        if count > max_nfev:
            raise EffortExceeded(
                f"more than {max_nfev} evaluations at t = {t:.4g}: the integration blew up"
            )
        return fun(t, x, *args)

    return wrapped


def remark(path):
    """Add ``"marker": "from cache"`` to a cache entry and renew its digest, so that the entry
    is one the cache accepts (validation/scenarios.py checks the digest): a test can then tell
    a result read from the cache from a recomputed one."""
    import json

    from ballbot.validation.scenarios import _digest

    entry = json.loads(path.read_text())
    entry["marker"] = "from cache"
    entry["digest"] = _digest(entry)
    path.write_text(json.dumps(entry))


def sample_on(path: str, reference, t: float):
    """The reference's sample at ``t`` on ``path`` (the compiled twin of a reference runs only
    inside the compiled loops; this asks it directly, model/_core.c's ``reference``)."""
    from ballbot.model.references import ReferenceSample

    if path == "python":
        return reference(t)
    out = np.empty(7)
    fast.compiled.reference(fast.reference_spec(reference), float(t), out)
    return ReferenceSample(out[0:2].copy(), out[2:4].copy(), out[4:6].copy(), float(out[6]))


def torque_on(path: str, controller, reference, meas):
    """The controller's torque at a measurement on ``path`` (model/_core.c's ``torque``)."""
    if path == "python":
        return controller.torque(meas, reference(meas.t))
    out = np.empty(3)
    m = np.concatenate([meas.q_b, meas.w_b, meas.p_r, meas.v_r]).astype(float)
    spec, rspec = fast.controller_spec(controller), fast.reference_spec(reference)
    assert fast.compiled.torque(spec, rspec, float(meas.t), m, out) == 0
    return out


def pytest_configure(config):
    """SIGINT answered again if the suite was started with it ignored (``make test &`` from a
    script without job control, or nohup): an ignored signal stays ignored through every exec,
    so the signal tests' children (tests/test_signals.py) would inherit the ignore, install no
    KeyboardInterrupt handler, and never answer the Ctrl-C they are sent (seen: seven tests
    failed so, exit 0 instead of 130). A handler, unlike an ignore, is reset to the default on
    exec, so the children start as from a terminal. Then:

    JAX's persistent compilation cache under pytest's own cache folder (.pytest_cache): the
    MJX tests' jit of a float32 rollout costs ~19 s to compile and ~4 s to load from the cache
    (measured, 2 cores), so a second run of the suite does not compile again. Set before any
    test imports JAX, which reads these at import; a user's own setting is kept."""
    if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)
    cache = getattr(config, "cache", None)  # None under -p no:cacheprovider
    if cache is not None:
        os.environ.setdefault("JAX_COMPILATION_CACHE_DIR", str(cache.mkdir("jax")))
        os.environ.setdefault("JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS", "1")


def pytest_collection_modifyitems(config, items):
    """The tests marked ``slow`` first: pytest-xdist hands tests out in order, and a minute-long
    test that starts last keeps its worker busy after the other has finished."""
    items.sort(key=lambda item: item.get_closest_marker("slow") is None)
