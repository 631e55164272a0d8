"""The plain-data channel (cagelab.grading.wire) and the worker proxy
(cagelab.grading.remote): what crosses, what is refused, and how failures come back."""
import io
import os
import time

import numpy as np
import pytest
import scipy.sparse as sp

from cagelab.geometry.validate import CageError
from cagelab.grading import remote, wire
from cagelab.grading.exercises import ROOT
from cagelab.grading.sandbox import Limits, python_paths, sandbox_problem


def roundtrip(value, kinds=wire.ARGUMENT_KINDS):
    r, w = os.pipe()
    try:
        wire.send(w, {"op": "x"}, value, kinds=kinds)
        return wire.receive(r, kinds=kinds)[1]
    finally:
        os.close(r)
        os.close(w)


def test_a_state_of_arrays_and_scalars_round_trips():
    """A chapter 5 "state": a dict of arrays, scalars and nested containers, both ways."""
    state = {"L": np.arange(12.0).reshape(3, 4), "handles": np.array([1, 5, 7]), "mask": np.array([True, False]),
             "count": 3, "weight": 0.25, "nan": float("nan"), "name": "cholesky", "none": None,
             "pair": (np.eye(2), [1, 2.5]), "scalar": np.float32(1.5),
             "sparse": sp.csr_matrix(np.eye(3)), "nested": {"deeper": {"x": np.zeros((0, 3))}}}
    back = roundtrip(state)
    assert back.keys() == state.keys()
    for key in ["L", "handles", "mask"]:
        assert back[key].dtype == state[key].dtype and np.array_equal(back[key], state[key])
    assert back["count"] == 3 and type(back["count"]) is int and back["weight"] == 0.25
    assert np.isnan(back["nan"]) and back["name"] == "cholesky" and back["none"] is None
    assert isinstance(back["pair"], tuple) and isinstance(back["pair"][1], list)
    assert back["scalar"].dtype == np.float32 and back["scalar"] == 1.5
    assert sp.issparse(back["sparse"]) and back["sparse"].format == "csr"
    assert np.array_equal(back["sparse"].toarray(), np.eye(3))
    assert back["nested"]["deeper"]["x"].shape == (0, 3)


@pytest.mark.parametrize("value", [object(), lambda: 0, {1: 2}, np.array([object()], dtype=object),
                                   np.zeros(2, dtype=[("a", "f8")]), {1, 2}])
def test_values_that_are_not_plain_data_are_refused(value):
    with pytest.raises(wire.WireError):
        wire.encode(value, wire.RESULT_KINDS)


def test_strings_cross_only_towards_the_worker():
    assert roundtrip(np.array([["a", "b", "c"]]))[0, 1] == "b"
    with pytest.raises(wire.WireError):
        roundtrip(np.array(["a"]), kinds=wire.RESULT_KINDS)


def test_a_pickled_array_is_refused_without_running_it(tmp_path):
    """The grader never unpickles: an object array forged into a message is refused."""
    marker = tmp_path / "ran"

    class Evil:
        def __reduce__(self):
            return (open, (str(marker), "w"))
    buffer = io.BytesIO()
    np.save(buffer, np.array([Evil()], dtype=object), allow_pickle=True)
    with pytest.raises(wire.WireError, match="allow_pickle"):
        wire.decode({"t": "array", "i": 0}, [buffer.getvalue()])
    assert not marker.exists()


def test_an_ndarray_subclass_crosses_as_the_plain_array():
    class Liar(np.ndarray):
        def __eq__(self, other):
            return True
    back = roundtrip(np.zeros(3).view(Liar), kinds=wire.RESULT_KINDS)
    assert type(back) is np.ndarray and not np.array_equal(back, np.ones(3))


def test_a_malformed_sparse_matrix_is_refused():
    structure, blobs = wire.encode(sp.csr_matrix(np.eye(2)))
    structure["parts"] = [structure["parts"][0], structure["parts"][0], structure["parts"][2]]
    with pytest.raises(wire.WireError):
        wire.decode(structure, blobs)


WORKER_MODULE = '''
import time
import numpy as np
from cagelab.geometry.validate import CageError

TOLERANCE = 1e-9
NAMES = ("a", "b")

def precompute(V, weight=1.0):
    return {"V": V, "weight": weight, "sizes": (len(V), 3)}

def solve(state, targets):
    return state["V"] * state["weight"] + targets, {"energy": float(np.sum(targets ** 2))}

def bad_cage():
    raise CageError("the cage is not closed")

def linalg():
    raise np.linalg.LinAlgError("singular")

def custom():
    class Mine(Exception):
        pass
    raise Mine("my own")

def loop():
    while True:
        pass

def returns_object():
    return object()

CALLS = [0]

def view(paths):
    import os
    return {"root": sorted(os.listdir("/")), "course": sorted(os.listdir("/course/cagelab")),
            "exists": [p for p in paths if os.path.exists(p)],
            "uid": os.getuid(), "tmp_writable": os.access("/tmp", os.W_OK),
            "submission_writable": os.access("/submission", os.W_OK)}

def count_calls():
    CALLS[0] += 1
    return CALLS[0]
'''


@pytest.fixture(scope="module")
def proxy(tmp_path_factory):
    """A worker on a small module named like a chapter (vhm.py), run as grading runs it."""
    directory = tmp_path_factory.mktemp("submission")
    (directory / "vhm.py").write_text(WORKER_MODULE)
    mode = "sandbox" if sandbox_problem() is None else "unsafe"
    implementation = remote.RemoteImplementation(directory, mode, Limits(call_seconds=3))
    remote.current_test[:] = ["test_worker::first", False]
    yield implementation
    implementation.close()


def test_state_dicts_go_out_and_come_back(proxy):
    state = proxy.vhm.precompute(np.ones((4, 3)), weight=2.0)
    assert state["sizes"] == (4, 3) and state["weight"] == 2.0
    moved, info = proxy.vhm.solve(state, np.full((4, 3), 0.5))
    assert np.array_equal(moved, np.full((4, 3), 2.5)) and info == {"energy": 3.0}


def test_module_constants_are_plain_values(proxy):
    assert proxy.vhm.TOLERANCE == 1e-9 and proxy.vhm.NAMES == ("a", "b")
    with pytest.raises(AttributeError):
        proxy.vhm.NOT_THERE


def test_whitelisted_exceptions_are_reraised_as_their_class(proxy):
    with pytest.raises(CageError, match="not closed"):
        proxy.vhm.bad_cage()
    with pytest.raises(np.linalg.LinAlgError):
        proxy.vhm.linalg()
    with pytest.raises(remote.StudentError, match="Mine: my own"):
        proxy.vhm.custom()
    with pytest.raises(remote.StudentError, match="cannot cross"):
        proxy.vhm.returns_object()


def test_a_looping_call_fails_its_test_and_the_next_test_gets_a_new_worker(proxy):
    remote.current_test[:] = ["test_worker::loops", False]
    with pytest.raises(pytest.fail.Exception, match="per-call time limit"):
        proxy.vhm.loop()
    with pytest.raises(pytest.fail.Exception, match="per-call time limit"):
        proxy.vhm.precompute(np.ones((1, 3)))       # the rest of that test fails at once
    remote.current_test[:] = ["test_worker::next", False]
    assert proxy.vhm.precompute(np.ones((1, 3)))["sizes"] == (1, 3)


def test_a_function_that_looped_twice_is_not_called_again(proxy):
    """After TIMEOUTS_BEFORE_GIVING_UP timeouts a function fails at once, saying why, so that
    one endless loop does not cost every later test the whole limit; others still run."""
    for k in range(remote.TIMEOUTS_BEFORE_GIVING_UP):
        remote.current_test[:] = [f"test_worker::loops_again_{k}", False]
        with pytest.raises(pytest.fail.Exception, match="per-call time limit"):
            proxy.vhm.loop()
    remote.current_test[:] = ["test_worker::loops_no_more", False]
    start = time.monotonic()
    with pytest.raises(pytest.fail.Exception, match="not called again"):
        proxy.vhm.loop()
    assert time.monotonic() - start < 1.0
    assert proxy.vhm.precompute(np.ones((1, 3)))["sizes"] == (1, 3)


def test_hidden_tests_get_a_worker_of_their_own(proxy):
    """No state (globals, /tmp) carries from hidden tests into a visible test's messages."""
    remote.current_test[:] = ["test_worker::hidden", True]
    assert [proxy.vhm.count_calls() for _ in range(3)] == [1, 2, 3]
    remote.current_test[:] = ["test_worker::visible", False]
    assert proxy.vhm.count_calls() == 1


def test_the_sandbox_shows_the_environment_and_the_submission_only(proxy):
    if proxy.worker.mode != "sandbox":
        pytest.skip(f"no sandbox here: {sandbox_problem()}")
    remote.current_test[:] = ["test_worker::view", False]
    secret = [str(ROOT / "solutions"), str(ROOT / "tests"), str(ROOT / ".git"), str(ROOT / "cagelab" / "fast"),
              str(proxy.directory), "/etc/passwd"]
    seen = proxy.vhm.view(secret)
    system = {"course", "submission", "tmp", "proc", "dev", "usr", "bin", "lib", "lib64", "sbin", "etc"}
    assert set(seen["root"]) <= system | {p.split("/")[1] for p in python_paths()}, seen["root"]
    assert seen["exists"] == []
    assert "fast" not in seen["course"] and "grading" in seen["course"]
    assert seen["uid"] != 0 and seen["tmp_writable"] and not seen["submission_writable"]


def test_private_tmp_does_not_hide_an_environment_under_tmp(tmp_path):
    """The worker's private /tmp is mounted before the Python environment is bound, so a
    course cloned under /tmp (its .venv there) still has its interpreter in the sandbox."""
    from cagelab.grading.sandbox import worker_command
    argv, _, _ = worker_command(tmp_path, "sandbox")
    tmp = next(k for k in range(len(argv) - 1) if argv[k] == "--tmpfs" and argv[k + 1] == "/tmp")
    binds = [k for k in range(len(argv)) if argv[k] == "--ro-bind"]
    assert binds and tmp < min(binds), argv
