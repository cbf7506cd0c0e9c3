#!/usr/bin/env bash
# skslice: set-up and entry points. Each command does all set-up on a fresh Debian/Ubuntu machine
# that has Python >= 3.10 and pip (creates .venv/ at the repository root, installs skslice into it in
# editable mode, installs the Debian package libusb-1.0-0 that open3d needs when running as root).
#
#   bash run.sh test [pytest args...]   ruff check, ruff format --check + the test suite (tests/ and doctests of skslice/);
#                                       SKSLICE_EXTRAS=baselines also installs torch, so that the
#                                       deep baselines' comparison is tested too (CI does this)
#   bash run.sh demo [args...]          skslice demo [args...]: the main job on bundled data
#   bash run.sh docs                    build the documentation site (warnings are errors)
#   bash run.sh baselines [args...]     PointNet, DGCNN and SimpleView against the library
#                                       (python -m benchmarks.baselines.run [args]; installs torch)
#
# A second run with nothing changed skips the installation: .venv/.installed-<extra> records a hash
# of pyproject.toml. Set PYTHON=/path/to/python3 to choose the interpreter that creates .venv.
set -uo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
cd "$ROOT" || exit 1
VENV="$ROOT/.venv"
VPY="$VENV/bin/python"
export PIP_NO_INPUT=1 PIP_DISABLE_PIP_VERSION_CHECK=1
export MPLBACKEND="${MPLBACKEND:-Agg}"

say() { echo "run.sh: $*"; }
die() {
    echo "run.sh: error: $*" >&2
    exit 1
}

usage() {
    echo "usage: bash run.sh {test|demo|docs|baselines} [args...]" >&2
    echo "  test [pytest args]  ruff (lint, format) and the test suite" >&2
    echo "  demo [args]         skslice demo [args]" >&2
    echo "  docs                build the documentation into docs/_build/html" >&2
    echo "  baselines [args]    the deep baselines' comparison (--quick: ~3 min, default: ~75 min)" >&2
}

is_root() { [ "$(id -u)" -eq 0 ]; }

# True when $1 is a Python >= 3.10 that runs.
python_ok() {
    "$1" -c 'import sys; sys.exit(0 if sys.version_info >= (3, 10) else 1)' >/dev/null 2>&1
}

find_python() {
    local c
    for c in "${PYTHON:-}" python3 python3.14 python3.13 python3.12 python3.11 python3.10 python; do
        [ -n "$c" ] || continue
        command -v "$c" >/dev/null 2>&1 || continue
        if python_ok "$c"; then
            command -v "$c"
            return 0
        fi
    done
    return 1
}

apt_install() {  # apt_install PACKAGE...: as root, quietly; on failure show apt's output and stop
    local log
    log="$(mktemp)"
    if ! { DEBIAN_FRONTEND=noninteractive apt-get update -q &&
        DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends "$@"; } \
        </dev/null >"$log" 2>&1; then
        tail -n 20 "$log" >&2
        rm -f "$log"
        die "apt-get install $* failed (output above)"
    fi
    rm -f "$log"
}

have_libusb() {
    local ldc
    ldc="$(command -v ldconfig || echo /sbin/ldconfig)"
    if [ -x "$ldc" ] && "$ldc" -p 2>/dev/null | grep -q 'libusb-1\.0\.so'; then
        return 0
    fi
    dpkg-query -W -f='${Status}' libusb-1.0-0 2>/dev/null | grep -q 'install ok installed'
}

ensure_libusb() {
    have_libusb && return 0
    if is_root && command -v apt-get >/dev/null 2>&1; then
        say "installing the Debian package libusb-1.0-0 (open3d needs it) with apt-get"
        apt_install libusb-1.0-0
        have_libusb || die "libusb-1.0-0 was installed but libusb-1.0.so.0 is still not found"
    else
        die "open3d needs libusb-1.0: install it with 'sudo apt-get install -y libusb-1.0-0' and run again"
    fi
}

venv_ok() { [ -x "$VPY" ] && python_ok "$VPY" && "$VPY" -m pip --version >/dev/null 2>&1; }

ensure_venv() {
    venv_ok && return 0
    local py ver log
    py="$(find_python)" || die "Python >= 3.10 is needed: none found as python3/python (set PYTHON=...)"
    ver="$("$py" -c 'import sys; print("%d.%d" % sys.version_info[:2])')"
    say "creating .venv with $py (Python $ver)"
    rm -rf "$VENV"
    log="$(mktemp)"
    if ! "$py" -m venv "$VENV" >"$log" 2>&1; then
        rm -rf "$VENV"
        if grep -q -i 'ensurepip' "$log" && is_root && command -v apt-get >/dev/null 2>&1; then
            # Debian/Ubuntu split venv support off into python3.X-venv.
            say "installing the Debian package python$ver-venv (venv needs it) with apt-get"
            apt_install "python$ver-venv"
            "$py" -m venv "$VENV" >"$log" 2>&1 || {
                cat "$log" >&2
                rm -f "$log"
                die "could not create .venv with $py"
            }
        elif grep -q -i 'ensurepip' "$log"; then
            rm -f "$log"
            die "Python's venv module is missing: install it with 'sudo apt-get install -y python$ver-venv' and run again"
        else
            cat "$log" >&2
            rm -f "$log"
            die "could not create .venv with $py (output above)"
        fi
    fi
    rm -f "$log"
    venv_ok || die "the new .venv has no working python/pip ($VPY)"
}

project_hash() {
    "$VPY" -c 'import hashlib, sys; print(hashlib.sha256(open(sys.argv[1], "rb").read()).hexdigest())' \
        "$ROOT/pyproject.toml"
}

skslice_installed() {
    "$VPY" -c 'import importlib.metadata as m; m.version("skslice")' >/dev/null 2>&1
}

# ensure_installed EXTRA [ACCEPT...]: pip install -e ".[EXTRA]" ("base": no extra) unless the stamp
# of EXTRA (or of one of the ACCEPTed extras, which include it) matches pyproject.toml.
ensure_installed() {
    local extra="$1" want e spec log
    want="$(project_hash)" || die "cannot hash pyproject.toml"
    if skslice_installed; then
        for e in "$@"; do
            if [ -f "$VENV/.installed-$e" ] && [ "$(cat "$VENV/.installed-$e")" = "$want" ]; then
                return 0
            fi
        done
    fi
    if [ "$extra" = base ]; then spec="."; else spec=".[$extra]"; fi
    log="$VENV/pip-$extra.log"
    say "installing skslice (editable) with pip install -e \"$spec\" into .venv (log: .venv/pip-$extra.log)"
    if ! "$VPY" -m pip install -e "$spec" </dev/null >"$log" 2>&1; then
        tail -n 30 "$log" >&2
        die "pip install -e \"$spec\" failed (last lines above; full log .venv/pip-$extra.log)"
    fi
    echo "$want" >"$VENV/.installed-$extra"
}

setup() {  # setup EXTRA [ACCEPT...]
    ensure_libusb
    ensure_venv
    ensure_installed "$@"
}

cmd="${1:-}"
[ $# -gt 0 ] && shift
case "$cmd" in
test)
    # SKSLICE_EXTRAS: more extras of pyproject.toml to install beside "test" (comma-separated)
    extras="test${SKSLICE_EXTRAS:+,$SKSLICE_EXTRAS}"
    case "$extras" in *[!a-z0-9,_-]*) die "SKSLICE_EXTRAS must be comma-separated extra names, got '${SKSLICE_EXTRAS}'" ;; esac
    setup "$extras"
    say "ruff check . && ruff format --check ."
    "$VPY" -m ruff check . && "$VPY" -m ruff format --check .
    ruff_rc=$?
    say "python -m pytest $*"
    "$VPY" -m pytest "$@"
    rc=$?
    if [ "$ruff_rc" -ne 0 ]; then
        say "ruff check or ruff format --check failed (see above; 'ruff format .' fixes the format)"
        [ "$rc" -eq 0 ] && rc=$ruff_rc
    fi
    exit "$rc"
    ;;
demo)
    setup base test docs
    say "skslice demo $*"
    exec "$VENV/bin/skslice" demo "$@"
    ;;
docs)
    setup docs
    say "sphinx-build -W docs docs/_build/html"
    exec "$VPY" -m sphinx -W --keep-going -b html "$ROOT/docs" "$ROOT/docs/_build/html" "$@"
    ;;
baselines)
    setup baselines "test,baselines"
    say "python -m benchmarks.baselines.run $*"
    exec "$VPY" -m benchmarks.baselines.run "$@"
    ;;
-h | --help | help)
    usage
    exit 0
    ;;
*)
    usage
    exit 2
    ;;
esac
