#!/bin/sh
# One-command set-up on Debian 12 (bookworm), as root or as a user with sudo:
#   sh bootstrap.sh demo            install everything, then run the demo (configs/demo.yaml)
#   sh bootstrap.sh test [ARGS...]  install everything plus the test tools, then python -m pytest -q -n auto ARGS
#   sh bootstrap.sh setup           install only (what the demo needs)
#   sh bootstrap.sh setup-test      install only (that plus the test tools)
# It installs the DEM solvers LIGGGHTS and YADE and Debian's python3 with apt-get (only the
# packages that are missing), builds .venv with Debian's /usr/bin/python3 (not whichever python3
# comes first on PATH) and pip-installs ctt into it in editable mode. Each step that finds its
# work already done says so and is skipped; the steps' times are printed at the end.
set -eu

cd "$(dirname "$0")"
ROOT=$(pwd -P)
VENV="$ROOT/.venv"
PY=/usr/bin/python3
# liggghts, yade: the solvers (liggghts -in deck, yade -n -x script.py). python3-venv: Debian's
# python3 has no pip and PEP 668 forbids a system pip, so ctt's Python dependencies (newer
# than Debian's) come from PyPI into .venv. No recommends: liggghts' only one is ParaView
# (140 more packages); both solvers run without it.
APT_PACKAGES="liggghts yade python3 python3-venv"

say() { printf 'bootstrap.sh: %s\n' "$*"; }
die() { printf 'bootstrap.sh: error: %s\n' "$*" >&2; exit 1; }

usage() {
    cat <<EOF
usage: sh bootstrap.sh demo | test [PYTEST ARGS...] | setup | setup-test
  demo        install what ctt needs and run the demo: ctt run configs/demo.yaml
  test        install that plus the test tools and run: python -m pytest -q [PYTEST ARGS...]
  setup       install only (solvers, .venv with ctt)
  setup-test  install only (as setup, plus the test tools)
EOF
}

now() { date +%s.%N; }
TIMES=""
# record STEP START: append "STEP SECONDS" for the summary
record() { TIMES="$TIMES$1 $(awk -v a="$2" -v b="$(now)" 'BEGIN { printf "%.1f", b - a }')
"; }
print_times() {
    [ -n "$TIMES" ] || return 0
    say "times (s):$(printf '%s' "$TIMES" | awk '{ printf " %s %s,", $1, $2; t += $2 } END { printf " total %.1f", t }')"
}

# --- apt: the solvers and Debian's python3 -------------------------------------------------
is_installed() {
    [ "$(dpkg-query -W -f='${Status}' "$1" 2>/dev/null || true)" = "install ok installed" ]
}

# Root for apt-get: nothing as root, else sudo, else a clear error (before anything is done).
root_prefix() {
    if [ "$(id -u)" = 0 ]; then
        AS_ROOT=""
    elif command -v sudo >/dev/null 2>&1; then
        AS_ROOT=sudo
    else
        die "installing the Debian packages ($missing) needs root: run this as root, or install sudo"
    fi
}

step_apt() {
    t0=$(now)
    command -v dpkg-query >/dev/null 2>&1 && command -v apt-get >/dev/null 2>&1 \
        || die "this script needs Debian's dpkg and apt-get (made for Debian 12)"
    missing=""
    for p in $APT_PACKAGES; do
        is_installed "$p" || missing="$missing $p"
    done
    missing=${missing# }
    if [ -z "$missing" ]; then
        say "apt: already installed ($APT_PACKAGES)"
    else
        root_prefix
        say "apt: installing $missing (with their dependencies)${AS_ROOT:+ via sudo}"
        # Lock timeout: wait for another apt/dpkg (e.g. unattended-upgrades at first boot).
        $AS_ROOT apt-get -o DPkg::Lock::Timeout=600 update
        $AS_ROOT env DEBIAN_FRONTEND=noninteractive apt-get -o DPkg::Lock::Timeout=600 \
            install -y --no-install-recommends $missing
        for p in $missing; do
            is_installed "$p" || die "apt-get did not install $p"
        done
    fi
    record apt "$t0"
}

# --- venv: .venv built with Debian's /usr/bin/python3 --------------------------------------
# Why .venv cannot be used as it is (empty if it can).
venv_problem() {
    [ -e "$VENV" ] || { echo "none yet"; return; }
    [ -x "$VENV/bin/python" ] || { echo "no .venv/bin/python"; return; }
    "$VENV/bin/python" -c 'import sys, venv' >/dev/null 2>&1 || { echo ".venv/bin/python does not run"; return; }
    # Python 3.11 records how the venv was made: "command = /usr/bin/python3 -m venv /abs/.venv".
    # Another interpreter (pyenv's) or a moved repository (stale absolute paths) means rebuild.
    grep -qxF "command = $PY -m venv $VENV" "$VENV/pyvenv.cfg" 2>/dev/null \
        || echo "not made by $PY -m venv $VENV"
}

step_venv() {
    t0=$(now)
    [ -x "$PY" ] || die "$PY not found (apt-get install python3)"
    why=$(venv_problem)
    if [ -z "$why" ]; then
        say "venv: already there ($VENV, $("$VENV/bin/python" -V 2>&1))"
    else
        [ "$why" = "none yet" ] || { say "venv: $VENV is unusable ($why): rebuilding it"; rm -rf "$VENV"; }
        say "venv: creating $VENV with $PY ($("$PY" -V 2>&1))"
        "$PY" -m venv "$VENV"
        [ -z "$(venv_problem)" ] || die "venv: $VENV is unusable after creating it ($(venv_problem))"
    fi
    record venv "$t0"
}

# --- pip: ctt (editable) and its dependencies from PyPI ------------------------------------
# Stamp: .venv/.ctt-install-<extra> holds the sha256 of pyproject.toml that was installed; a
# matching stamp skips pip. The test install includes the plain one, so it satisfies the demo.
stamp_ok() { [ -f "$VENV/.ctt-install-$1" ] && [ "$(cat "$VENV/.ctt-install-$1")" = "$HASH" ]; }

step_pip() {
    t0=$(now)
    extra=$1
    HASH=$(sha256sum pyproject.toml | cut -d' ' -f1)
    target=. label=ctt
    [ "$extra" = base ] || { target=".[$extra]"; label="ctt[$extra]"; }
    if stamp_ok "$extra" || { [ "$extra" = base ] && stamp_ok test; }; then
        say "pip: already installed ($label in .venv, stamp matches pyproject.toml)"
    else
        say "pip: installing -e '$target' into $VENV"
        rm -f "$VENV/.ctt-install-$extra"
        "$VENV/bin/python" -m pip install --disable-pip-version-check --no-input -e "$target"
        printf '%s\n' "$HASH" > "$VENV/.ctt-install-$extra"
    fi
    record pip "$t0"
}

setup() {
    step_apt
    step_venv
    step_pip "$1"
}

# Run the final command, print the times whatever its outcome, and exit with its status.
run_step() {
    t0=$(now)
    rc=0
    "$@" || rc=$?
    record run "$t0"
    print_times
    exit "$rc"
}

[ $# -ge 1 ] || { usage >&2; exit 2; }
cmd=$1
shift
case $cmd in
    setup)      [ $# -eq 0 ] || { usage >&2; exit 2; }; setup base; print_times ;;
    setup-test) [ $# -eq 0 ] || { usage >&2; exit 2; }; setup test; print_times ;;
    demo)
        [ $# -eq 0 ] || { usage >&2; exit 2; }
        setup base
        say "run: .venv/bin/ctt run configs/demo.yaml"
        run_step "$VENV/bin/ctt" run configs/demo.yaml ;;
    test)
        setup test
        shown=""
        for a in "$@"; do
            case $a in *[!A-Za-z0-9_./=:,+-]*|"") a="'$a'" ;; esac
            shown="$shown $a"
        done
        # one pytest worker per core (pytest-xdist); a test file stays on one worker, so its
        # module fixtures run once, and the files start in tests/conftest.py's order (the long
        # ones first: --no-loadscope-reorder); CTT_TEST_WORKERS=0 runs the suite in this process
        workers=${CTT_TEST_WORKERS:-auto}
        say "run: .venv/bin/python -m pytest -q -n $workers --dist loadfile --no-loadscope-reorder$shown"
        run_step "$VENV/bin/python" -m pytest -q -n "$workers" --dist loadfile --no-loadscope-reorder "$@" ;;
    -h|--help|help) usage ;;
    *) usage >&2; exit 2 ;;
esac
