#!/usr/bin/env bash
# Closed pipes, a full disk, a closed stderr, and concurrent writers into one --out (issue 13).
#
#   validation/robustness/pipes.sh BIN LABEL [ROOT]
#
# BIN: the tether-deploy binary; LABEL: names the report validation/robustness/pipes_<LABEL>.md (or
# $PIPES_OUT); ROOT: the source tree whose paper-cases/ and validation/tuning/ the commands read (default:
# this repository; give the old tree for an old binary, whose schema differs).
#
# For every subcommand on a paper case (cheap settings: 5x5 tuning grid, 3 segment lengths, 4 Monte
# Carlo runs, ...) and for --help, --version and a failing command:
#   cmd | head -c 1     cmd | true     cmd > /dev/full     cmd 2>&-     cmd >&-     (failing) cmd 2>/dev/full
# pass = the command's own exit status is 0 or 1 (a clean error), not 101 and not a signal, and "panicked"
# is not on its stderr; a temporary file (*.tmp*) left in any output folder fails too.
# Then 20 concurrent `run`s of a nominal and of a chain case into one --out: every one must exit 0, and
# the folder must hold exactly the files of a single run, each byte-identical to it, and nothing else.
# Exit status: 0 if everything passed, 1 otherwise.
set -u
HERE="$(cd "$(dirname "$0")" && pwd)"
BIN="$(realpath "$1")"
LABEL="$2"
ROOT="$(realpath "${3:-$HERE/../..}")"
OUT_MD="${PIPES_OUT:-$HERE/pipes_$LABEL.md}"
W="$(mktemp -d -t td-pipes-XXXXXX)"
trap 'rm -rf "$W"' EXIT
P="$ROOT/paper-cases"
N=0
FAILS=0
ROWS=()

# name|arguments (every command but help/version/reproduce gets --out <fresh folder>)
CMDS=(
  "run nominal|run $P/law24_fig2.toml"
  "run chain|run $P/chain_relay27_fig5b.toml"
  "run ve_curves|run $P/ve_fig3.toml"
  "stability|stability $P/law24_fig2.toml"
  "tune|tune $ROOT/validation/tuning/law24_limits.toml --grid 5"
  "relay-bvp|relay-bvp $P/relay27_fig4.toml --given f-max"
  "converge|converge $P/chain_relay27_fig5b.toml --segments-km 6,3,1.5"
  "sweep|sweep $P/chain_relay27_fig5b.toml --param v0 --from 2.4 --to 2.6 --n 2"
  "monte-carlo|monte-carlo $P/chain_relay27_fig5b.toml --runs 4"
  "work-precision|work-precision $P/chain_relay27_fig5b.toml --rtols 1e-5 --segment-km 6 --reference-rtol 1e-7"
  "reproduce|reproduce --cases $P --no-studies --no-sensitivity"
  "--help|--help"
  "--version|--version"
  "failing run|run $W/does-not-exist.toml"
)

# one check: name, mode, argument string; appends a table row
check() {
  local name="$1" mode="$2" args="$3"
  N=$((N + 1))
  local o="$W/o$N" e="$W/e$N" extra=""
  mkdir -p "$W/cwd$N"
  case "$name" in
    --help | --version) ;;
    reproduce) extra="--figures $o/figures --validation $o/validation" ;;
    *) extra="--out $o" ;;
  esac
  local cmd="\"$BIN\" $args $extra"
  local t0 rc
  t0=$(date +%s.%N)
  case "$mode" in
    "| head -c 1") (cd "$W/cwd$N" && eval "$cmd" 2>"$e" | head -c 1 >/dev/null; exit "${PIPESTATUS[0]}"); rc=$? ;;
    "| true") (cd "$W/cwd$N" && eval "$cmd" 2>"$e" | true; exit "${PIPESTATUS[0]}"); rc=$? ;;
    "> /dev/full") (cd "$W/cwd$N" && eval "$cmd" >/dev/full 2>"$e"); rc=$? ;;
    "2>&-") (cd "$W/cwd$N" && eval "$cmd" >/dev/null 2>&-); rc=$?; : >"$e" ;;
    ">&-") (cd "$W/cwd$N" && eval "$cmd" >&- 2>"$e"); rc=$? ;;
    "2> /dev/full") (cd "$W/cwd$N" && eval "$cmd" >/dev/null 2>/dev/full); rc=$?; : >"$e" ;;
  esac
  local dt
  dt=$(echo "$(date +%s.%N) - $t0" | bc)
  local tmps
  tmps=$(find "$o" "$W/cwd$N" -name '*.tmp*' 2>/dev/null | wc -l)
  local verdict="pass" why=""
  if [ "$rc" -ne 0 ] && [ "$rc" -ne 1 ]; then
    verdict="FAIL"
    why="exit $rc"
    [ "$rc" -gt 128 ] && why="signal $((rc - 128))"
  fi
  if grep -q panicked "$e"; then verdict="FAIL"; why="$why panicked"; fi
  if [ "$tmps" -ne 0 ]; then verdict="FAIL"; why="$why $tmps temporary files left"; fi
  [ "$verdict" = FAIL ] && FAILS=$((FAILS + 1))
  local msg
  msg=$(grep -v '^\s*$' "$e" | grep -iE 'error|panick' | head -1 | cut -c1-140 | sed 's/|/\\|/g')
  ROWS+=("| \`$name\` | \`${mode//|/\\|}\` | $rc | $(printf %.1f "$dt") | $verdict $why | $msg |")
}

for entry in "${CMDS[@]}"; do
  name="${entry%%|*}"
  args="${entry#*|}"
  for mode in "| head -c 1" "| true" "> /dev/full" "2>&-" ">&-"; do
    check "$name" "$mode" "$args"
  done
done
check "failing run" "2> /dev/full" "run $W/does-not-exist.toml"
check "run nominal" "2> /dev/full" "run $P/law24_fig2.toml"

# concurrent writers: 20 runs of one case into one folder
CONC=()
concurrent() {
  local name="$1" file="$2"
  local ref="$W/ref_$name" shared="$W/shared_$name"
  "$BIN" run "$file" --out "$ref" >/dev/null 2>"$W/ref_$name.err"
  local ref_rc=$?
  local t0
  t0=$(date +%s.%N)
  for i in $(seq 1 20); do
    ("$BIN" run "$file" --out "$shared" >"$W/c_${name}_$i.out" 2>"$W/c_${name}_$i.err"; echo $? >"$W/c_${name}_$i.rc") &
  done
  wait
  local dt
  dt=$(echo "$(date +%s.%N) - $t0" | bc)
  local bad_rc=0 panics=0
  for i in $(seq 1 20); do
    [ "$(cat "$W/c_${name}_$i.rc")" = 0 ] || bad_rc=$((bad_rc + 1))
    grep -q panicked "$W/c_${name}_$i.err" && panics=$((panics + 1))
  done
  local list_ref list_shared differ=0 extra=0 missing=0
  list_ref=$(cd "$ref" 2>/dev/null && find . -type f | sort)
  list_shared=$(cd "$shared" 2>/dev/null && find . -type f | sort)
  extra=$(comm -13 <(echo "$list_ref") <(echo "$list_shared") | grep -c . || true)
  missing=$(comm -23 <(echo "$list_ref") <(echo "$list_shared") | grep -c . || true)
  for f in $list_ref; do
    cmp -s "$ref/$f" "$shared/$f" || differ=$((differ + 1))
  done
  local verdict=pass
  if [ "$ref_rc" -ne 0 ] || [ "$bad_rc" -ne 0 ] || [ "$panics" -ne 0 ] || [ "$extra" -ne 0 ] || [ "$missing" -ne 0 ] || [ "$differ" -ne 0 ]; then
    verdict=FAIL
    FAILS=$((FAILS + 1))
  fi
  local first_err
  first_err=$(cat "$W"/c_"${name}"_*.err | grep -iE 'error|panick' | head -1 | cut -c1-140 | sed 's/|/\\|/g')
  CONC+=("| $name | $(basename "$file") | $ref_rc | $((20 - bad_rc))/20 | $panics | $(echo "$list_ref" | grep -c .) | $missing | $extra | $differ | $(printf %.1f "$dt") | $verdict | $first_err |")
}
concurrent nominal "$P/law24_fig2.toml"
concurrent chain "$P/chain_relay27_fig5b.toml"

{
  echo "# Closed pipes, full disk, concurrent writers: \`$LABEL\`"
  echo
  echo "- binary: \`$BIN\` (sha256 $(sha256sum "$BIN" | cut -c1-16), \`$("$BIN" --version)\`); scenario files from \`$ROOT\`"
  echo "- measured $(date '+%Y-%m-%d %H:%M:%S') by \`validation/robustness/pipes.sh\` (what passes: its header)"
  echo "- $N checks, $((${#CONC[@]})) concurrency checks, $FAILS failed"
  echo
  echo "| command | redirection | exit | s | verdict | first error line |"
  echo "|---|---|---:|---:|---|---|"
  printf '%s\n' "${ROWS[@]}"
  echo
  echo "## 20 concurrent runs into one --out"
  echo
  echo "| case | file | single run exit | exit 0 | panics | files of a single run | missing | extra | differing | s | verdict | first error line |"
  echo "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---|---|"
  printf '%s\n' "${CONC[@]}"
} >"$OUT_MD"
echo "wrote $OUT_MD ($FAILS failed)"
[ "$FAILS" -eq 0 ]
