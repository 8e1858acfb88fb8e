#!/usr/bin/env bash
# CI of the Python module: build the wheel with maturin, install it into a fresh virtual environment
# (packages from PyPI), run pytest there (CLI equality, errors, threads, the example notebook through
# nbclient), then measure the binding's cost (reported, not asserted).
#
#   python/ci.sh                  from anywhere; .ci/run calls it (TETHER_SKIP_PYTHON=1 skips it there)
#
# Self-contained and idempotent: everything it makes lives in one temporary folder, removed on exit
# (TETHER_PY_KEEP=1 keeps it), except the cargo target dir it shares with the root build (target/: the
# wheel is also copied to target/wheels/) and the executed notebook, kept for a reader as
# target/python/fig2_and_monte_carlo.ipynb. Exits non-zero if any step fails.
#
# Environment: PYTHON (default python3, >= 3.9) is the interpreter of both virtual environments; as root
# on Debian/Ubuntu a missing `venv` module is installed with apt-get (python3-venv).
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
PY=${PYTHON:-python3}
export PIP_DISABLE_PIP_VERSION_CHECK=1 PIP_NO_INPUT=1

START=$(date +%s.%N)
TIMINGS=()
step() { # step NAME COMMAND...: run it, print and record its wall time
    local name=$1 t0 t1 dt
    shift
    echo "== python/ci.sh: $name"
    t0=$(date +%s.%N)
    "$@"
    t1=$(date +%s.%N)
    dt=$(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.1f", b - a }')
    TIMINGS+=("$(printf '%-44s %7s s' "$name" "$dt")")
    echo "== python/ci.sh: $name: $dt s"
}

WORK=$(mktemp -d "${TMPDIR:-/tmp}/tether-python-ci.XXXXXX")
cleanup() {
    local rc=$?
    if [[ "${TETHER_PY_KEEP:-0}" == 1 ]]; then
        echo "python/ci.sh: kept $WORK"
    else
        rm -rf "$WORK"
    fi
    exit "$rc"
}
trap cleanup EXIT
# the kernel of the notebook test and matplotlib write their state here, not into the home folder
export JUPYTER_RUNTIME_DIR="$WORK/jupyter-runtime" IPYTHONDIR="$WORK/ipython"

"$PY" -c 'import sys; assert sys.version_info >= (3, 9), sys.version' ||
    { echo "python/ci.sh: $PY is older than 3.9" >&2; exit 1; }

make_venv() { # make_venv DIR: a fresh virtual environment (python3-venv installed if missing)
    if ! "$PY" -m venv "$1" 2>"$WORK/venv.err"; then
        if [[ $(id -u) == 0 ]] && command -v apt-get >/dev/null; then
            echo "python/ci.sh: \`$PY -m venv\` failed; installing python3-venv" >&2
            DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends python3-venv >/dev/null
            rm -rf "$1"
            "$PY" -m venv "$1"
        else
            cat "$WORK/venv.err" >&2
            exit 1
        fi
    fi
}

build_cli() {
    # .ci/run has just run `cargo test --release --workspace`, which builds target/release/tether-deploy
    # from the same sources (with the dev-dependencies' features unified in, which is why a plain `cargo
    # build` would recompile every shared dependency: ~2 min here); it says so with TETHER_CLI_PREBUILT=1,
    # and the wheel then turns on the same dev-dependencies (python/Cargo.toml's root-test-features) to
    # reuse those builds. Otherwise --workspace resolves the features the wheel will (without them).
    if [[ "${TETHER_CLI_PREBUILT:-0}" == 1 && -x target/release/tether-deploy ]]; then
        echo "python/ci.sh: using the CLI that cargo test --release --workspace built: target/release/tether-deploy"
        WHEEL_FEATURES=(--features root-test-features)
        return 0
    fi
    cargo build --release --locked --workspace --bin tether-deploy
}
WHEEL_FEATURES=()

build_wheel() {
    make_venv "$WORK/build"
    "$WORK/build/bin/pip" install -q "maturin>=1.5,<2"
    # the base interpreter, not the new venv's (a new path each time): the pyo3 configuration, hence
    # the cached build of pyo3 in target/, stays the same from run to run
    local base
    base=$("$PY" -c 'import sys; print(getattr(sys, "_base_executable", sys.executable))')
    "$WORK/build/bin/maturin" build --release --locked -m python/Cargo.toml "${WHEEL_FEATURES[@]}" \
        --interpreter "$base" --out "$WORK/dist"
    mkdir -p target/wheels
    cp "$WORK"/dist/*.whl target/wheels/
}

install_wheel() {
    local wheels=("$WORK"/dist/tether_deploy-*-abi3-*.whl)
    [[ ${#wheels[@]} == 1 && -f ${wheels[0]} ]] || { echo "python/ci.sh: no single abi3 wheel" >&2; exit 1; }
    make_venv "$WORK/venv"
    "$WORK/venv/bin/pip" install -q "${wheels[0]}[test]"
    # the module imported is the installed wheel, not python/tether_deploy of the checkout
    "$WORK/venv/bin/python" -c 'import sys, tether_deploy as td
assert td.__file__.startswith(sys.prefix), td.__file__
print("installed", td.__version__, td.code_version(), "at", td.__file__)'
}

run_pytest() {
    # from the repository's root: python/ (whose tether_deploy/ has no compiled part) is not on sys.path
    TETHER_DEPLOY_BIN="$ROOT/target/release/tether-deploy" \
        TETHER_NOTEBOOK_OUT="$ROOT/target/python/fig2_and_monte_carlo.ipynb" \
        "$WORK/venv/bin/python" -m pytest python/tests -p no:cacheprovider -ra --durations=8
}

binding_cost() {
    "$WORK/venv/bin/python" python/bench/binding_cost.py --repeats 10
}

step "cargo build --release --bin tether-deploy" build_cli
step "maturin build --release (wheel)" build_wheel
step "fresh venv + pip install wheel[test]" install_wheel
step "pytest python/tests" run_pytest
step "binding cost (python/bench/binding_cost.py)" binding_cost

echo "== python/ci.sh: timings"
printf '   %s\n' "${TIMINGS[@]}"
awk -v a="$START" -v b="$(date +%s.%N)" 'BEGIN { printf "   %-44s %7.1f s\n", "total", b - a }'
echo "   executed notebook: target/python/fig2_and_monte_carlo.ipynb"
