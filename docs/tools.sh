#!/usr/bin/env bash
# Installs the book's tools at pinned versions into a cache folder, once:
#   mdbook 0.5.3 (the version mdbook-katex 0.10.0 is built against: with 0.5.4 it warns on every build)
#   mdbook-katex 0.10.0 (KaTeX 0.16.4, rendering at build time; its CSS and fonts are in docs/src/katex/)
# The folder is $TETHER_BOOK_TOOLS, by default target/book-tools/ of the checkout; nothing is done when
# both binaries are there at these versions. Prints the folder's bin/ on stdout (for PATH).
# Needs cargo, a C compiler (mdbook-katex builds QuickJS) and crates.io. The first time it compiles for
# about 3 minutes on two idle cores (mdbook ~2 min, mdbook-katex ~1 min); measured 20 min (1208 s) from
# an empty CARGO_HOME on two cores shared with builds at a load of ~8.
set -euo pipefail
cd "$(dirname "$0")/.."
MDBOOK_VERSION=0.5.3
KATEX_VERSION=0.10.0
root="${TETHER_BOOK_TOOLS:-$PWD/target/book-tools}"
bin="$root/bin"
have() { [[ -x "$bin/$1" ]] && "$bin/$1" --version 2>/dev/null | grep -qF "$2"; }
if ! have mdbook "v$MDBOOK_VERSION"; then
    echo "docs/tools.sh: installing mdbook $MDBOOK_VERSION into $root" >&2
    cargo install --quiet --locked --force --root "$root" --target-dir "$root/build" --version "$MDBOOK_VERSION" \
        --no-default-features --features search mdbook >&2
fi
if ! have mdbook-katex "$KATEX_VERSION"; then
    echo "docs/tools.sh: installing mdbook-katex $KATEX_VERSION into $root" >&2
    cargo install --quiet --locked --force --root "$root" --target-dir "$root/build" --version "$KATEX_VERSION" mdbook-katex >&2
fi
# the two share most of their dependencies: one target folder compiles those once; then it goes
rm -rf "$root/build"
have mdbook "v$MDBOOK_VERSION" && have mdbook-katex "$KATEX_VERSION" || {
    echo "docs/tools.sh: the tools in $bin are not the pinned versions" >&2
    exit 1
}
echo "$bin"
