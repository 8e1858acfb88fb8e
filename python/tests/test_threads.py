"""Runs release the GIL: two threads give the results of two sequential runs, other Python threads go
on during a run; the progress callback is throttled, and its exceptions are raised, not fatal."""

import threading
import time

import pytest

import tether_deploy as td
from conftest import CASES


@pytest.fixture(scope="module")
def chain_case(small_chain):
    # 5 km segments: a run of about a second
    return td.load(small_chain).with_values({"chain.segment_km": 5.0})


def test_two_threads_give_the_sequential_results(chain_case):
    nominal = td.load(CASES / "relay27_fig4.toml")
    seq = [td.run_chain(chain_case).series.to_csv(), td.run_nominal(nominal).series.to_csv()]
    out = [None, None]

    def work(i):
        if i == 0:
            out[0] = td.run_chain(chain_case).series.to_csv()
        else:
            out[1] = td.run_nominal(nominal).series.to_csv()

    threads = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert out == seq


def test_the_same_run_in_two_threads(chain_case):
    ref = td.run_chain(chain_case)
    results = [None, None]

    def work(i):
        results[i] = td.run_chain(chain_case)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for r in results:
        assert r.series.to_csv() == ref.series.to_csv()
        assert r.points.to_csv() == ref.points.to_csv()
        assert r.summary == ref.summary


def test_the_gil_is_released_during_a_run(chain_case):
    # a pure-Python loop in this thread keeps running while another thread is inside a run; if the run
    # held the GIL the loop could not advance until it returned
    started = threading.Event()
    t0 = []

    def work():
        started.set()
        t0.append(time.perf_counter())
        td.run_chain(chain_case)
        t0.append(time.perf_counter())

    t = threading.Thread(target=work)
    t.start()
    started.wait()
    count = 0
    while t.is_alive():
        count += 1
    t.join()
    run_s = t0[1] - t0[0]
    assert run_s > 0.05
    # even on a loaded machine a Python loop turns far more than 1000 times in 50 ms
    assert count > 1000, f"the loop advanced {count} times during a {run_s:.2f} s run"


def test_progress_is_throttled_and_reaches_the_end(chain_case):
    calls = []
    t0 = time.perf_counter()
    r = td.run_chain(chain_case, progress=lambda t, t_end: calls.append((time.perf_counter(), t, t_end)))
    wall = time.perf_counter() - t0
    assert calls, "the callback was never called"
    ts = [c[1] for c in calls]
    assert ts == sorted(ts)
    t_end = calls[-1][2]
    assert ts[-1] == t_end and r.series["t_s"][-1] == pytest.approx(t_end, rel=1e-12)
    # at most one call per 0.1 s (and the final one)
    assert len(calls) <= wall / 0.1 + 2
    gaps = [b[0] - a[0] for a, b in zip(calls[:-2], calls[1:-1])]
    assert all(g >= 0.099 for g in gaps)


def test_study_progress_counts_runs(small_chain):
    seen = []
    td.monte_carlo(small_chain, runs=4, progress=lambda done, total: seen.append((done, total)))
    assert seen[-1] == (4, 4)
    assert all(isinstance(d, int) for d, _ in seen)


def test_an_exception_in_the_callback_is_raised_not_fatal(chain_case):
    calls = []

    def bad(t, t_end):
        calls.append(t)
        raise ZeroDivisionError("from the callback")

    with pytest.raises(ZeroDivisionError, match="from the callback"):
        td.run_chain(chain_case, progress=bad)
    assert len(calls) == 1  # not called again after it raised
    with pytest.raises(KeyError):
        td.monte_carlo(chain_case, runs=3, progress=lambda d, n: {}["x"])
    # the module is fine afterwards
    assert len(td.run_chain(chain_case).series) > 0
