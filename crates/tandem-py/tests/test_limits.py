"""Limits that only Python's entry points have inputs for (the shared cases are in
``test_frontends.py``): arrays sized before they are read, pickles rebuilt within the
command line's limit, integers named when they are out of range, reads stopped by Ctrl-C.
None of them may abort the interpreter: each raises ``tandem.Error`` (or, for Ctrl-C,
``tandem.Interrupted``)."""

import os
import signal
import threading

import numpy as np
import pytest

import tandem


def test_a_broadcast_array_of_ten_billion_entries_is_refused_before_it_is_read():
    s = 100_000
    t = np.broadcast_to(np.float64(1.0 / s), (1, s, s))  # 80 GB if it were copied
    o = np.broadcast_to(np.float64(1.0), (1, s, 1))
    r = np.zeros((s, 1))
    start = np.full(s, 1.0 / s)
    with pytest.raises(tandem.Error) as e:
        tandem.Model.from_arrays(t, o, r, 0.95, start)
    assert str(e.value) == (
        "T has shape [1, 100000, 100000]: 10000000000 entries, 80.0 GB as float64, more than "
        "the limit of 8.0 GB (raise it with max_memory=, or give the table as sparse rows)"
    )
    with pytest.raises(tandem.Error, match="more than the limit of 1.0 kB"):
        tandem.Model.from_arrays(
            np.ones((1, 20, 20)) / 20, np.ones((1, 20, 1)), np.zeros((20, 1)), 0.95,
            np.full(20, 0.05), max_memory=1000,
        )


def test_a_broadcast_array_of_another_dtype_is_sized_before_numpy_converts_it():
    # numpy would first convert a float32 or integer array to a float64 copy of 80 GB.
    s = 100_000
    o = np.broadcast_to(np.float64(1.0), (1, s, 1))
    start = np.full(s, 1.0 / s)
    for dtype in (np.float32, np.int8):
        t = np.broadcast_to(dtype(1), (1, s, s))
        with pytest.raises(tandem.Error, match="T has shape \\[1, 100000, 100000\\]"):
            tandem.Model.from_arrays(t, o, np.zeros((s, 1)), 0.95, start)
        r = np.broadcast_to(dtype(0), (s, s))
        with pytest.raises(tandem.Error, match="R has shape \\[100000, 100000\\]"):
            tandem.Model.from_arrays(np.ones((1, 2, 2)) / 2, o, r, 0.95, start)
    with pytest.raises(tandem.Error, match="R must be a dense array of two dimensions"):
        tandem.Model.from_arrays(np.ones((1, 2, 2)) / 2, np.ones((1, 2, 1)), "R", 0.95, [0.5, 0.5])


def test_a_pickle_that_declares_billions_of_states_is_refused_as_its_text_is():
    text = "discount: 0.95\nvalues: reward\nstates: 4000000000\nactions: 2\nobservations: 2\n"
    with pytest.raises(tandem.Error) as from_text:
        tandem.Model.from_pomdp(text, name="huge.pomdp")
    with pytest.raises(tandem.Error) as unpickled:
        tandem._restore_model("pomdp", text, "huge.pomdp", 0)
    assert str(unpickled.value) == str(from_text.value)
    assert "more than" in str(unpickled.value)


@pytest.mark.parametrize(
    "settings, message",
    [
        (dict(points=-1), "points=-1: out of range"),
        (dict(points=True), "points=True: must be a whole number at least 0"),
        (dict(points=2.5), "points=2.5: must be a whole number at least 0"),
        (dict(seed=2**64), "seed=18446744073709551616: out of range"),
        (dict(max_iterations=-3), "max_iterations=-3: out of range"),
    ],
)
def test_integers_out_of_range_name_their_keyword(tiger, settings, message):
    with pytest.raises(tandem.Error) as e:
        tandem.solve(tiger, "pbvi", **settings)
    assert str(e.value).startswith(message)


def test_max_memory_is_a_positive_size():
    for bad, message in [
        (0, "max_memory=0: a size must be a positive number of bytes below 2^64"),
        (-5, "max_memory=-5: a size must be a positive number of bytes below 2^64"),
        ("lots", 'max_memory="lots": `lots` is not a size (try 500M or 8G)'),
        (True, "max_memory= must be a number of bytes or a size such as \"8G\", not a bool"),
    ]:
        with pytest.raises(tandem.Error) as e:
            tandem.load("paper", max_memory=bad)
        assert str(e.value) == message


def test_ctrl_c_stops_a_read_that_would_run_to_its_limit():
    # /dev/zero is only read here (never written): 40 GB of it, were Ctrl-C ignored, ending
    # in "goes on past the limit"; the signal comes first.
    threading.Timer(0.2, os.kill, (os.getpid(), signal.SIGINT)).start()
    with pytest.raises(tandem.Interrupted) as e:
        tandem.load("/dev/zero", max_memory="40G")
    assert str(e.value) == "interrupted while loading /dev/zero: nothing loaded"
    assert e.value.partial is None


def test_ctrl_c_stops_the_build_of_a_large_scenario():
    # grid-12 takes seconds to enumerate and build; the signal comes well before.
    threading.Timer(0.3, os.kill, (os.getpid(), signal.SIGINT)).start()
    with pytest.raises(tandem.Interrupted) as e:
        tandem.load("grid-12")
    assert str(e.value) == "interrupted while loading grid-12: nothing loaded"
