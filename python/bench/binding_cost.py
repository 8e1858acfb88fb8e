"""The cost of the binding layer: a nominal run through Python against the same run in Rust.

    python python/bench/binding_cost.py [--repeats N] [--scenario paper-cases/law24_fig2.toml]

Three timings of the same scenario (the median and the minimum of N runs each, after one warm-up):

  rust    the run and the texts of its files as the command line makes them (no file written), timed in
          Rust around the library calls (`tether_deploy._core._rust_nominal_seconds`);
  python  `tether_deploy.run_nominal(scenario)` timed in Python: the same work, plus parsing the CSV texts
          into numpy arrays, building the result objects, and the Python call itself;
  cli     `tether-deploy run` as a process (start-up, reading the file, writing the files), for scale,
          when the binary target/release/tether-deploy exists (TETHER_DEPLOY_BIN overrides).

The binding's cost is python - rust. Then two chain runs (Fig. 5a's case with 5 km segments) one after
the other and in two Python threads at once: with the GIL released the threads take about the time of
one run on two free cores. Measurements, reported and never asserted (the machine is shared).
"""

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import tether_deploy as td

REPO = Path(__file__).resolve().parents[2]


def stats(xs):
    return statistics.median(xs), min(xs)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=20)
    ap.add_argument("--scenario", default="paper-cases/law24_fig2.toml")
    args = ap.parse_args()
    os.chdir(REPO)
    sc = td.load(args.scenario)
    n = args.repeats

    td.run_nominal(sc)  # warm-up (page faults, allocator)
    rust = td._core._rust_nominal_seconds(sc, n)
    py = []
    for _ in range(n):
        t0 = time.perf_counter()
        r = td.run_nominal(sc)
        py.append(time.perf_counter() - t0)
    rows, cols = r.series.shape

    cli = None
    exe = Path(os.environ.get("TETHER_DEPLOY_BIN", REPO / "target" / "release" / "tether-deploy"))
    if exe.exists():
        cli = []
        with tempfile.TemporaryDirectory() as out:
            for _ in range(n):
                t0 = time.perf_counter()
                subprocess.run([str(exe), "run", args.scenario, "--out", out], check=True,
                               stdout=subprocess.DEVNULL)
                cli.append(time.perf_counter() - t0)

    (rm, rmin), (pm, pmin) = stats(rust), stats(py)
    print(f"binding cost: {args.scenario}, {n} runs each, series {rows} x {cols}"
          f"{' + comparison' if r.comparison is not None else ''} (Python {sys.version.split()[0]})")
    print(f"  rust    median {rm * 1e3:8.2f} ms   min {rmin * 1e3:8.2f} ms")
    print(f"  python  median {pm * 1e3:8.2f} ms   min {pmin * 1e3:8.2f} ms")
    if cli:
        cm, cmin = stats(cli)
        print(f"  cli     median {cm * 1e3:8.2f} ms   min {cmin * 1e3:8.2f} ms   (process, files written)")
    print(f"  binding (python - rust): median {(pm - rm) * 1e3:.2f} ms = {100 * (pm - rm) / rm:.1f} % "
          f"of the Rust run")

    chain = td.load("paper-cases/chain_law24_fig5a.toml").with_values({"chain.segment_km": 5.0})
    td.run_chain(chain)
    t0 = time.perf_counter()
    td.run_chain(chain)
    td.run_chain(chain)
    seq = time.perf_counter() - t0
    threads = [threading.Thread(target=td.run_chain, args=(chain,)) for _ in range(2)]
    t0, c0 = time.perf_counter(), time.process_time()
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    par, cpu = time.perf_counter() - t0, time.process_time() - c0
    print(f"two chain runs (Fig. 5a, 5 km segments) on {os.cpu_count()} cores: sequential {seq:.2f} s, "
          f"two threads {par:.2f} s (speed-up {seq / par:.2f}; process CPU {cpu:.2f} s = {cpu / par:.2f} "
          f"cores busy during the threads; load average {os.getloadavg()[0]:.1f})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
