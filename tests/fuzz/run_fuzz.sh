#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# run_fuzz.sh MODE FUZZ_B TREE SECONDS TIMEOUT BIN...: run libFuzzer targets and
# print one line saying what was found. BIN is .../fuzz_<name>; its inputs are
# TREE/corpus/<name>/ (seed, required), TREE/regressions/<name>/ (fixed crashes)
# and, for MODE known, TREE/known/<name>/ (open findings).
#   fuzz     fuzz each target for SECONDS s (TIMEOUT s per input)
#   regress  run every seed and regression input once
#   known    run every open finding once; succeeds only if each still fails
set -u
mode=$1; fb=$2; tree=$3; secs=$4; tmo=$5; shift 5
logs=$fb/logs; mkdir -p "$logs"
fail=0; total_runs=0; total_inputs=0; parts=(); msgs=()

for bin in "$@"; do
    base=$(basename "$bin"); name=${base#fuzz_}
    seed=$tree/corpus/$name; reg=$tree/regressions/$name; known=$tree/known/$name
    log=$logs/$base.$mode.log
    if [ ! -d "$seed" ] || [ -z "$(ls -A "$seed" 2>/dev/null)" ]; then
        fail=1; msgs+=("$base: no seed corpus in $seed/"); continue
    fi
    dirs=("$seed"); [ -d "$reg" ] && dirs+=("$reg")
    case $mode in
    fuzz)
        work=$fb/corpus/$name; art=$fb/artifacts/$name/
        mkdir -p "$work" "$art"
        "$bin" -max_total_time="$secs" -timeout="$tmo" -rss_limit_mb=2048 -print_final_stats=1 \
            ${FUZZ_SEED:+-seed="$FUZZ_SEED"} -artifact_prefix="$art" "$work" "${dirs[@]}" >"$log" 2>&1
        rc=$?
        runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
        cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | cut -d' ' -f2)
        corp=$(ls -A "$work" | wc -l)
        total_runs=$((total_runs + ${runs:-0}))
        parts+=("$name ${runs:-0} runs cov ${cov:-?} corpus $corp")
        if [ $rc -ne 0 ]; then
            fail=1
            crash=$(sed -n 's/.*Test unit written to \(.*\)$/\1/p' "$log" | tail -1)
            why=$(grep -m1 -E 'ERROR: (AddressSanitizer|LeakSanitizer|libFuzzer)|runtime error:|invariant violated|ALARM: working on the last Unit' "$log")
            msgs+=("$base: exit $rc: ${why:-see $log}; input ${crash:-?} (after the fix: copy it to $reg/)")
            grep -E -A15 'ERROR: |runtime error:|invariant violated|ALARM' "$log" | head -30 >&2
        fi
        ;;
    regress|known)
        [ "$mode" = known ] && dirs=("$known")
        files=()
        for d in "${dirs[@]}"; do
            [ -d "$d" ] || continue
            while IFS= read -r -d '' f; do files+=("$f"); done < <(find "$d" -type f ! -name 'README*' -print0 | sort -z)
        done
        total_inputs=$((total_inputs + ${#files[@]}))
        parts+=("$name ${#files[@]}")
        [ ${#files[@]} -eq 0 ] && continue
        if [ "$mode" = regress ]; then
            "$bin" -timeout="$tmo" -rss_limit_mb=2048 "${files[@]}" >"$log" 2>&1; rc=$?
            if [ $rc -ne 0 ]; then
                fail=1
                bad=$(sed -n 's/^Running: //p' "$log" | tail -1)
                why=$(grep -m1 -E 'ERROR: (AddressSanitizer|LeakSanitizer|libFuzzer)|runtime error:|invariant violated|ALARM' "$log")
                msgs+=("$base: ${bad:-?}: ${why:-exit $rc, see $log}")
                grep -E -A15 'ERROR: |runtime error:|invariant violated|ALARM' "$log" | head -30 >&2
            fi
        else
            for f in "${files[@]}"; do
                if "$bin" -timeout="$tmo" -rss_limit_mb=2048 "$f" >"$log" 2>&1; then
                    fail=1; msgs+=("$f no longer fails: move it to $reg/")
                else
                    msgs+=("$f: $(grep -m1 -E 'ERROR: |runtime error:|invariant violated|ALARM' "$log")")
                fi
            done
        fi
        ;;
    esac
done

n=$#
case $mode in
fuzz)    what="$n target(s) x ${secs} s, $total_runs runs (${parts[*]/%/;})";;
regress) what="$n target(s), $total_inputs seed+regression input(s) replayed (${parts[*]/%/;})";;
known)   what="$n target(s), $total_inputs open finding(s), all still failing (${parts[*]/%/;})";;
esac
what=${what%;)}; what="$what)"
gate=fuzz; [ "$mode" = fuzz ] || gate=fuzz-$mode
if [ $fail -ne 0 ]; then
    printf '  %s\n' "${msgs[@]}" >&2
    echo "$gate: FAILED: $what"
    exit 1
fi
if [ "$mode" = known ] && [ ${#msgs[@]} -gt 0 ]; then printf '  %s\n' "${msgs[@]}"; fi
echo "$gate: OK: $what"
