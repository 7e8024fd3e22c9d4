#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# check-python-matrix.sh: `requires-python` and the numpy floor are true.
# The sdist is installed, and the smoke tests of tests/smoke/ plus `mwidth
# analyze --json` run outside the checkout, in two fresh venvs:
#   oldest  the oldest declared Python (requires-python) with the oldest
#           declared numpy and cffi (the floors of pyproject's dependencies,
#           newest patch release), the extension built against that cffi
#           (no build isolation, so what runs is what was built);
#   newest  the newest Python found with the newest numpy and cffi.
# Interpreters: MW_PY_OLDEST / MW_PY_NEWEST, else pythonX.Y on PATH, else
# pyenv's versions. A missing interpreter fails under CI=true and is skipped
# (saying so) otherwise. Both cells build at once (two cores). Prints one line
# per cell and a verdict; logs in $MATRIX_DIR (default: a temporary directory).
set -uo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
work=${MATRIX_DIR:-$(mktemp -d "${TMPDIR:-/tmp}/mwidth-matrix.XXXXXX")}
mkdir -p "$work"
toml="$root/python/pyproject.toml"
py_floor=$(sed -n 's/^requires-python = ">=\([0-9.]*\)".*/\1/p' "$toml")
np_floor=$(grep -o '"numpy>=[0-9.]*"' "$toml" | head -1 | sed 's/.*>=\([0-9.]*\)"/\1/')
cffi_floor=$(grep -o '"cffi>=[0-9.]*"' "$toml" | head -1 | sed 's/.*>=\([0-9.]*\)"/\1/')
[ -n "$py_floor" ] && [ -n "$np_floor" ] && [ -n "$cffi_floor" ] || { echo "check-python-matrix: cannot read the floors from $toml"; exit 2; }

runs() { [ -n "$1" ] && "$1" -c 'import sys' >/dev/null 2>&1; }   # a pyenv shim may exist and not run
find_python() {      # find_python X.Y | newest: an interpreter that runs
    local want=$1 p
    if [ "$want" = newest ]; then
        for p in $(ls -d "${PYENV_ROOT:-$HOME/.pyenv}"/versions/3.* 2>/dev/null | sort -V -r); do
            runs "$p/bin/python3" && { echo "$p/bin/python3"; return; }
        done
        p=$(command -v python3); runs "$p" && echo "$p"; return
    fi
    for p in $(ls -d "${PYENV_ROOT:-$HOME/.pyenv}"/versions/"$want".* 2>/dev/null | sort -V -r); do
        runs "$p/bin/python$want" && { echo "$p/bin/python$want"; return; }
    done
    p=$(command -v "python$want"); runs "$p" && echo "$p"
}
oldest=${MW_PY_OLDEST:-$(find_python "$py_floor")}
newest=${MW_PY_NEWEST:-$(find_python newest)}

# the sdist, once
python3 -m venv "$work/tools" > "$work/tools.log" 2>&1 && "$work/tools/bin/python" -m pip install -q build >> "$work/tools.log" 2>&1 \
    && "$work/tools/bin/python" -m build --sdist --outdir "$work/dist" "$root/python" >> "$work/tools.log" 2>&1 \
    || { echo "check-python-matrix: FAILED: the sdist (log: $work/tools.log)"; exit 1; }
sdist=$(ls "$work"/dist/mwidth-*.tar.gz)

cell() {    # cell NAME PYTHON NUMPY_SPEC CFFI_SPEC ISOLATED
    local name=$1 py=$2 np=$3 cf=$4 iso=$5
    local v="$work/$name" log="$work/$name.log"
    (
        set -ex
        "$py" -m venv "$v"
        "$v/bin/python" -m pip install -q --upgrade pip
        "$v/bin/python" -m pip install -q "numpy$np" "cffi$cf" pytest "setuptools>=77" wheel
        if [ "$iso" = 1 ]; then "$v/bin/python" -m pip install -q "$sdist"
        else "$v/bin/python" -m pip install -q --no-build-isolation "$sdist"; fi
        mkdir -p "$v/outside"
        cp "$root"/tests/smoke/test_*.py "$v/outside/"
        cd "$v/outside"
        "$v/bin/mwidth" analyze --json > analyze.json
        "$v/bin/python" -m pytest -q -p no:cacheprovider .
        "$v/bin/python" -c 'import sys, numpy, cffi, mwidth; print("cell: Python", sys.version.split()[0], "numpy", numpy.__version__, "cffi", cffi.__version__, "mwidth", mwidth.__version__)'
    ) > "$log" 2>&1
}

declare -A pid desc
for name in oldest newest; do
    py=${!name}
    if [ -z "$py" ]; then
        if [ "${CI:-}" = true ]; then echo "check-python-matrix: FAILED: no interpreter for the $name cell"; exit 1; fi
        echo "  $name: SKIP (no interpreter; set MW_PY_${name^^})"
        continue
    fi
    if [ $name = oldest ]; then cell oldest "$py" "==$np_floor.*" "==$cffi_floor.*" 0 &
    else cell newest "$py" "" "" 1 & fi
    pid[$name]=$!
done
failed=0
for name in "${!pid[@]}"; do
    if wait "${pid[$name]}"; then
        echo "  $name: OK: $(sed -n 's/^cell: //p' "$work/$name.log") ($(grep -o '[0-9]* passed' "$work/$name.log" | tail -1) smoke tests)"
    else
        echo "  $name: FAILED (log: $work/$name.log):"; tail -n 5 "$work/$name.log" | sed 's/^/      /'
        failed=1
    fi
done
if [ $failed -ne 0 ]; then echo "check-python-matrix: FAILED"; exit 1; fi
echo "check-python-matrix: OK: the sdist on the oldest (Python $py_floor, numpy $np_floor, cffi $cffi_floor) and newest Python and numpy"
[ -n "${MATRIX_DIR:-}" ] || rm -rf "$work"
