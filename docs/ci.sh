#!/usr/bin/env bash
# The book's CI step (.ci/run calls it unless TETHER_SKIP_BOOK=1): the pinned mdbook and mdbook-katex
# (docs/tools.sh, cached in target/book-tools/), Debian's chromium when missing (needs root and apt), the
# book built without warnings (docs/build.sh), then its tests with the tools required, so a missing tool
# fails instead of skipping: tests/book.rs (links, anchors, images, every cheap command shown, the
# mathematics in headless Chromium, a screenshot) and tests/book_examples.rs (the examples' outputs).
set -euo pipefail
cd "$(dirname "$0")/.."
t0=$SECONDS
bin=$(docs/tools.sh)
echo "docs/ci.sh: tools ready after $((SECONDS - t0)) s" >&2
if ! command -v chromium >/dev/null && ! command -v chromium-browser >/dev/null; then
    export DEBIAN_FRONTEND=noninteractive
    apt-get install -y -q --no-install-recommends chromium >/dev/null ||
        { apt-get update -q >/dev/null && apt-get install -y -q --no-install-recommends chromium >/dev/null; }
    echo "docs/ci.sh: chromium installed after $((SECONDS - t0)) s" >&2
fi
docs/build.sh
# the book's commands run the examples' and the command line's binaries (tests/book.rs maps them);
# --workspace as in .ci/run, whose `cargo test --release --workspace` has built the dependencies
cargo build --release --workspace --examples --bin tether-deploy
TETHER_BOOK_REQUIRED=1 TETHER_BOOK_TOOLS="$(dirname "$bin")" \
    cargo test --release --workspace --test book --test book_examples
echo "docs/ci.sh: the book's step took $((SECONDS - t0)) s" >&2
