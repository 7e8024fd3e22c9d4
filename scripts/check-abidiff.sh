#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# check-abidiff.sh BASELINE.abi NEW.so HEADERS_DIR REPORT
# The ABI of the shared library against the last release's, with libabigail:
# the baseline is abidw's description of that release's libmwidth.so
# (lib/abi/, with its public headers), NEW the library just built. Added
# functions are compatible; any change to the type of an existing function's
# parameters or results (a struct that grew, a field that moved: lib/
# structs are public, callers allocate them) or a removed symbol breaks the
# ABI, and is accepted only under a new SONAME. One line of verdict; the full
# abidiff report goes to REPORT. Exit 0 compatible or announced, 1 broken
# under the old SONAME, 2 usage or tool error.
set -uo pipefail
if [ $# -ne 4 ]; then
    echo "usage: check-abidiff.sh BASELINE.abi NEW.so HEADERS_DIR REPORT" >&2
    exit 2
fi
base=$1 new=$2 headers=$3 report=$4
if ! command -v abidiff >/dev/null; then
    echo "check-abidiff: abidiff not installed (Debian abigail-tools: scripts/install-deps.sh --ci)" >&2
    exit 2
fi
mkdir -p "$(dirname "$report")"
base_soname=$(sed -n "1,3s/.*soname='\([^']*\)'.*/\1/p" "$base" | head -1)
new_soname=$(readelf -d "$new" 2>/dev/null | sed -n 's/.*Library soname: \[\(.*\)\]/\1/p')
if [ -z "$base_soname" ] || [ -z "$new_soname" ]; then
    echo "check-abidiff: cannot read the SONAMEs (baseline '$base_soname', new '$new_soname')" >&2
    exit 2
fi
abidiff --no-added-syms --headers-dir2 "$headers" "$base" "$new" > "$report" 2>&1
rc=$?
added=$(abidiff --headers-dir2 "$headers" "$base" "$new" 2>/dev/null | sed -n 's/.*, \([0-9]*\) Added function.*/\1/p' | head -1)
if [ $((rc & 3)) -ne 0 ]; then
    echo "check-abidiff: abidiff failed (exit $rc), see $report" >&2
    exit 2
fi
changed=$(sed -n 's/^Functions changes summary: \([0-9]*\) Removed, \([0-9]*\) Changed.*/\1 removed, \2 changed/p' "$report" | head -1)
if [ $((rc & 12)) -eq 0 ]; then
    echo "check-abidiff: OK: compatible with $(basename "$base") (${added:-0} functions added, none changed or removed; SONAME $new_soname)"
    exit 0
fi
if [ "$new_soname" = "$base_soname" ]; then
    echo "check-abidiff: FAILED: the ABI changed under the unchanged SONAME $new_soname (${changed:-changes}; see $report): bump SOVERSION in the Makefile"
    exit 1
fi
echo "check-abidiff: OK: the ABI changed since $(basename "$base") (${changed:-changes}, ${added:-0} added; see $report), announced by the SONAME $base_soname -> $new_soname"
exit 0
