#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# run_programs.sh: run C test programs for one quality gate and print what the
# gate found in one line (the full output of each program is kept in LOGDIR).
#   run_programs.sh sanitize LOGDIR PROG...   programs built with ASan+UBSan
#   run_programs.sh valgrind LOGDIR PROG...   programs run under valgrind memcheck
# Exit status 0 only if every program exited 0 (or 77: skipped, said in the
# summary) and no report/error was counted.
# Each program runs from the repository root (the caller's cwd) with the
# arguments in $GATE_ARGS_<name> (name: the file name, non-alphanumerics as _;
# none if unset), under a wrapper command where $GATE_WRAPPERS ("glob=command;...") names one
# for its file name (e.g. "*usb*=umockdev-wrapper").
wrapper_for() {
    local rule glob
    local IFS=';'
    for rule in ${GATE_WRAPPERS:-}; do
        glob=${rule%%=*}
        # shellcheck disable=SC2053
        if [[ $(basename "$1") == $glob ]]; then echo "${rule#*=}"; return; fi
    done
}
set -u
mode=$1; logdir=$2; shift 2
mkdir -p "$logdir"
progs=("$@")
if [ ${#progs[@]} -eq 0 ]; then
    echo "check-$mode: FAILED: no programs to run"
    exit 1
fi

# one program: its output in $log, its exit code, report count and leaked
# bytes in $log.rc, $log.n and $log.lost (the programs run GATE_JOBS at a
# time, default 2: each is single-threaded under valgrind and mostly waits
# under ASan, so two share 2 cores; the test deadlines are scaled by
# MW_TEST_TIME_SCALE for the instrumented run)
run_one() {
    local p=$1 name log wrap argvar extra rc n lost=0 vlog t0=$SECONDS
    name=$(echo "${p#*/bin/}" | tr '/' '_')
    log="$logdir/$name.log"
    wrap=$(wrapper_for "$p")
    argvar=GATE_ARGS_$(basename "$p" | tr -c 'A-Za-z0-9\n' '_')
    # shellcheck disable=SC2206
    local args=(${!argvar:-})
    # a wrapper that preloads a library puts it before the ASan runtime
    extra=""; [ -n "$wrap" ] && extra=":verify_asan_link_order=0"
    case $mode in
    sanitize)
        ASAN_OPTIONS="detect_leaks=1${extra}:halt_on_error=1:abort_on_error=0:strict_string_checks=1:detect_stack_use_after_return=1:check_initialization_order=1${ASAN_OPTIONS:+:$ASAN_OPTIONS}" \
        UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1${UBSAN_OPTIONS:+:$UBSAN_OPTIONS}" \
            $wrap "$p" "${args[@]}" >"$log" 2>&1
        rc=$?
        # every sanitizer report ends in a SUMMARY line; UBSan ones start "runtime error:"
        n=$(grep -c -E '^SUMMARY: (Address|Leak|Undefined|Memory)Sanitizer|: runtime error: ' "$log")
        ;;
    valgrind)
        vlog="$log.vg"
        $wrap valgrind --tool=memcheck --error-exitcode=99 --leak-check=full \
            --errors-for-leak-kinds=definite,indirect --show-leak-kinds=definite,indirect \
            --track-origins=yes --log-file="$vlog" "$p" "${args[@]}" >"$log" 2>&1
        rc=$?
        cat "$vlog" >>"$log"
        n=$(sed -n 's/.*ERROR SUMMARY: \([0-9][0-9]*\) errors.*/\1/p' "$vlog" | tail -1)
        [ -n "$n" ] || n=1   # no summary: valgrind itself failed
        lost=$(sed -n -E 's/.*(definitely|indirectly) lost: ([0-9,]+) bytes.*/\2/p' "$vlog" | tr -d , |
               awk '{s += $1} END {print s + 0}')
        ;;
    esac
    echo "$rc" >"$log.rc"; echo "$n" >"$log.n"; echo "$lost" >"$log.lost"; echo $((SECONDS - t0)) >"$log.s"
}
case $mode in
sanitize|valgrind) ;;
*) echo "run_programs.sh: unknown mode $mode" >&2; exit 2;;
esac
jobs_max=${GATE_JOBS:-2}
for p in "${progs[@]}"; do
    while [ "$(jobs -rp | wc -l)" -ge "$jobs_max" ]; do wait -n; done
    run_one "$p" &
done
wait

failed=0; reports=0; leaked=0; bad=(); skipped=()
for p in "${progs[@]}"; do
    name=$(echo "${p#*/bin/}" | tr '/' '_')
    log="$logdir/$name.log"
    rc=$(cat "$log.rc" 2>/dev/null || echo 1); n=$(cat "$log.n" 2>/dev/null || echo 1)
    leaked=$((leaked + $(cat "$log.lost" 2>/dev/null || echo 0)))
    reports=$((reports + n))
    if [ "$rc" -eq 77 ] && [ "$n" -eq 0 ]; then    # automake's "skipped" (e.g. no umockdev testbed)
        skipped+=("$(basename "$p")"); continue
    fi
    if [ "$rc" -ne 0 ] || [ "$n" -ne 0 ]; then
        failed=$((failed + 1)); bad+=("$p (exit $rc, $n report(s); log $log)")
        echo "---- $p: exit $rc" >&2
        if [ "$mode" = valgrind ]; then
            grep -E '^==[0-9]+== (Invalid|Conditional|Use of|Syscall|Mismatched|[0-9,]+ bytes in|   (at|by) |Address)|definitely lost|indirectly lost' "$log" | head -40 >&2
        else
            grep -E -A12 'ERROR: (Address|Leak)Sanitizer|runtime error:' "$log" | head -40 >&2
        fi
        tail -3 "$log" >&2
    fi
done

names=$(for p in "${progs[@]}"; do basename "$p"; done | tr '\n' ' ')
what="${#progs[@]} program(s) (${names% })"
case $mode in
sanitize) summary="$what with -fsanitize=address,undefined, $reports sanitizer report(s)";;
valgrind) summary="$what under valgrind memcheck, $reports error(s), $leaked bytes definitely/indirectly lost";;
esac
[ ${#skipped[@]} -eq 0 ] || summary="$summary; skipped (exit 77): ${skipped[*]}"
if [ "$failed" -ne 0 ]; then
    echo "check-$mode: FAILED: $summary; failing: ${bad[*]}"
    exit 1
fi
echo "check-$mode: OK: $summary"
