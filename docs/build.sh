#!/usr/bin/env bash
# Builds the book: docs/book/index.html (open it in a browser; the pages need no network).
# Installs the pinned mdbook and mdbook-katex first if they are missing (docs/tools.sh), and fails if the
# build prints a warning or an error.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=$(docs/tools.sh)
log=$(mktemp)
trap 'rm -f "$log"' EXIT
start=$(date +%s%N)
PATH="$bin:$PATH" mdbook build docs 2> "$log" || { cat "$log" >&2; exit 1; }
if grep -E "WARN|ERROR" "$log" >&2; then
    echo "docs/build.sh: mdbook printed the warnings above" >&2
    exit 1
fi
ms=$(( ($(date +%s%N) - start) / 1000000 ))
printf 'docs/build.sh: built docs/book/index.html in %d.%03d s\n' $((ms / 1000)) $((ms % 1000)) >&2
