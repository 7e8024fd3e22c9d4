#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# check-package.sh: the Python package as a user gets it, outside the checkout.
#  1. the sdist, from python/ (it must carry lib/, VERSION, LICENSE and the
#     cdef generator, which reads lib/include);
#  2. a wheel built from that sdist, unpacked in a scratch directory, by
#     `python -m build` in a fresh venv (itself building in an isolated one);
#  3. auditwheel: the wheel is cp39-abi3 and `auditwheel repair` bundles
#     LAPACKE and what it needs, under the manylinux tag auditwheel derives;
#  4. a second fresh venv installs the repaired wheel (no extras), and from a
#     directory outside the checkout: `mwidth analyze --json`, the extension's
#     LAPACKE resolved inside the wheel, `import mwidth` without matplotlib or
#     python-control, and the smoke tests of tests/smoke/.
# Prints one line at the end; the logs stay in $CHECK_PACKAGE_DIR (default: a
# temporary directory, removed on success). Used by `make check-package` and CI.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
PYTHON=${PYTHON:-python3}
work=${CHECK_PACKAGE_DIR:-$(mktemp -d "${TMPDIR:-/tmp}/mwidth-package.XXXXXX")}
mkdir -p "$work"
log="$work/log"
: > "$log"
fail() { echo "check-package: FAILED: $* (log: $log)"; tail -n 30 "$log" >&2; exit 1; }
step() { echo "== $*" >> "$log"; }
version=$(cat "$root/VERSION")

step "tools venv"
"$PYTHON" -m venv "$work/tools" >> "$log" 2>&1 || fail "python3 -m venv"
"$work/tools/bin/python" -m pip install -q build auditwheel patchelf >> "$log" 2>&1 || fail "pip install build auditwheel patchelf"

step "sdist"
"$work/tools/bin/python" -m build --sdist --outdir "$work/dist" "$root/python" >> "$log" 2>&1 || fail "python -m build --sdist"
sdist="$work/dist/mwidth-$version.tar.gz"
[ -f "$sdist" ] || fail "no $sdist"
listing=$(tar -tzf "$sdist")
for f in VERSION LICENSE lib/include/mwidth.h lib/include/mwidth/version.h lib/core/law.c mwidth/_cdef.py mwidth/_build.py; do
    grep -qx "mwidth-$version/$f" <<<"$listing" || fail "sdist lacks $f"
done

step "wheel from the unpacked sdist"
mkdir -p "$work/unpack"
tar -xzf "$sdist" -C "$work/unpack"
(cd "$work/unpack" && "$work/tools/bin/python" -m build --wheel --outdir "$work/wheel" "mwidth-$version") >> "$log" 2>&1 \
    || fail "wheel from the sdist"
wheel=$(ls "$work"/wheel/*.whl)
case "$(basename "$wheel")" in
    mwidth-"$version"-cp39-abi3-linux_*.whl) ;;
    *) fail "wheel tag: $(basename "$wheel"), want cp39-abi3" ;;
esac

step "auditwheel"
"$work/tools/bin/auditwheel" show "$wheel" > "$work/show.txt" 2>&1 || fail "auditwheel show"
cat "$work/show.txt" >> "$log"
# the tag the bundled system libraries' symbol versions allow ("This
# constrains the platform tag to ..."), manylinux_2_35 on Debian 12
plat=$(tr '\n' ' ' < "$work/show.txt" | grep -o 'constrains the platform tag to "[^"]*"' | sed 's/.*"\(.*\)"/\1/')
[ -n "$plat" ] || fail "auditwheel show named no manylinux tag"
PATH="$work/tools/bin:$PATH" "$work/tools/bin/auditwheel" repair --plat "$plat" -w "$work/wheelhouse" "$wheel" >> "$log" 2>&1 || fail "auditwheel repair --plat $plat"
repaired=$(ls "$work"/wheelhouse/*.whl)
case "$(basename "$repaired")" in
    *-cp39-abi3-*manylinux*.whl) ;;
    *) fail "repaired wheel tag: $(basename "$repaired")" ;;
esac
bundled=$("$work/tools/bin/python" -m zipfile -l "$repaired" | awk '$1 ~ /^mwidth\.libs\// {sub("mwidth.libs/", "", $1); if ($1 != "") print $1}' | tr '\n' ' ')
grep -q liblapacke <<<"$bundled" || fail "the repaired wheel does not bundle LAPACKE (mwidth.libs: $bundled)"

step "install in a fresh venv"
"$PYTHON" -m venv "$work/user" >> "$log" 2>&1 || fail "python3 -m venv (user)"
"$work/user/bin/python" -m pip install -q "$repaired" pytest >> "$log" 2>&1 || fail "pip install the repaired wheel"

step "run outside the checkout"
mkdir -p "$work/outside"
cp "$root"/tests/smoke/test_*.py "$work/outside/"
cd "$work/outside"
"$work/user/bin/mwidth" analyze --json > analyze.json 2>> "$log" || fail "mwidth analyze --json"
"$work/user/bin/python" - analyze.json >> "$log" 2>&1 <<'PY' || fail "mwidth analyze --json: not one JSON object with stable bounds"
import json, sys
d = json.load(open(sys.argv[1]))
assert isinstance(d, dict), d
print("analyze --json keys:", sorted(d))
PY
ext=$("$work/user/bin/python" -c 'import mwidth._mwidth as m; print(m.__file__)') || fail "import mwidth._mwidth"
lapacke=$(ldd "$ext" | awk '/liblapacke/ {print $3}')
case "$lapacke" in
    "$work"/user/*/mwidth.libs/*) ;;
    *) fail "the extension loads LAPACKE from '$lapacke', not from the wheel" ;;
esac
# and with the system's LAPACKE, LAPACK and BLAS made unloadable (/dev/null
# bound over them in a private mount namespace; needs root, else skipped)
hidden="system LAPACKE not hidden (needs root and unshare)"
sys_libs=$(ldconfig -p | awk '$1 ~ /^lib(lapacke|lapack|blas)\.so\.3$/ {print $NF}' | xargs -r readlink -f | sort -u)
if [ -n "$sys_libs" ] && unshare -m true 2>/dev/null; then
    unshare -m sh -c 'for f in $1; do mount --bind /dev/null "$f" || exit 3; done
        ! "$2/bin/python" -c "import ctypes; ctypes.CDLL(\"liblapacke.so.3\")" 2>/dev/null || exit 4
        exec "$2/bin/mwidth" analyze --json' sh "$sys_libs" "$work/user" > analyze-hidden.json 2>> "$log" \
        || fail "mwidth analyze --json with the system LAPACKE hidden"
    cmp -s analyze.json analyze-hidden.json || fail "analyze --json differs with the system LAPACKE hidden"
    hidden="also with the system LAPACKE/LAPACK/BLAS hidden"
fi
"$work/user/bin/python" -c 'import sys, mwidth
bad = [m for m in ("matplotlib", "control", "scipy") if m in sys.modules]
assert not bad, f"import mwidth imported {bad}"' >> "$log" 2>&1 || fail "import mwidth pulls in an optional dependency"
"$work/user/bin/python" -m pytest -q -p no:cacheprovider "$work/outside" >> "$log" 2>&1 || fail "smoke tests outside the checkout"
npass=$(grep -o '[0-9]* passed' "$log" | tail -n 1)

size=$(stat -c %s "$repaired" | awk '{printf "%.1f MB", $1 / 1e6}')
echo "check-package: OK: $(basename "$sdist") -> $(basename "$repaired") ($size; bundles: ${bundled% }), analyze --json ($hidden) and $npass smoke tests in a fresh venv outside the checkout"
[ -n "${CHECK_PACKAGE_DIR:-}" ] || rm -rf "$work"
