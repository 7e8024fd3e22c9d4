#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# docs/tutorial.sh: the tutorial of docs/tutorial.rst, run as written, from a
# robot (the daemon's sim backend: a Phantom Premium 1.5) to a safe M. Each
# command's transcript goes to OUT/NN-name.txt (the page includes them), the
# numbers it measured to OUT/numbers.rst and the plots to OUT/*.png; the files
# it makes on the way are in OUT/work. The filter is `mwidth design`'s answer
# and the daemon runs its --ini file; docs/tutorial.py only checks each step
# against an independent source, draws the plot and writes the numbers: a
# step whose result is wrong (identification off, design, gate, poles and
# daemon disagreeing, a fault, the run far from its prediction) exits 1.
# Python runs with mwidth's DeprecationWarning as an error.
#
#     bash docs/tutorial.sh [OUT]      # default build/docs/gen/tutorial
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
OUT=$(mkdir -p "${1:-$ROOT/build/docs/gen/tutorial}" && cd "${1:-$ROOT/build/docs/gen/tutorial}" && pwd)
VENV=${VENV:-$ROOT/.venv}
# the commands as a user runs them: mwidth from the venv, mwidth-rtd from build/
export PATH="$VENV/bin:$ROOT/build:$PATH"
export MPLBACKEND=Agg
# a deprecated call of mwidth is an error, in the mwidth CLI as in the checks
export PYTHONWARNINGS=error::DeprecationWarning
HELP="python -W error::DeprecationWarning $ROOT/docs/tutorial.py"
rm -rf "$OUT/work" && mkdir -p "$OUT/work" && cd "$OUT/work"
rm -f "$OUT"/*.txt "$OUT"/*.png "$OUT"/*.rst

# run NAME CMD...: the command and its output (stdout and stderr) to OUT/NAME.txt;
# the command line is shown wrapped before options, as one would type it
run() {
    local name=$1; shift
    local line="\$" len=1 a
    for a in "$@"; do
        if [[ $a == -* && $((len + ${#a})) -gt 64 && $len -gt 12 ]]; then
            line+=" \\"$'\n'"      "; len=6
        fi
        line+=" $a"; len=$((len + ${#a} + 1))
    done
    printf '%s\n' "$line" > "$OUT/$name.txt"
    local rc=0
    "$@" >> "$OUT/$name.txt" 2>&1 || rc=$?
    if [ $rc -ne 0 ]; then
        echo "tutorial: FAILED ($rc): $*" >&2; sed 's/^/  | /' "$OUT/$name.txt" >&2; exit 1
    fi
}
# show FILE: a file the tutorial wrote, as a transcript
show() { { echo "\$ cat $1"; cat "$1"; } > "$OUT/$2.txt"; }

# This machine is not a real-time one (no PREEMPT_RT, other jobs on the same
# cores): late wake-ups are only counted. The sim backend steps the plant in
# lock-step with the loop and the log's t is k T, so the data do not depend on
# them. On the robot's PREEMPT_RT machine leave the defaults (they are faults).
cat > nonrt.ini <<'INI'
; a machine without PREEMPT_RT: count late wake-ups, never fault on them
[daemon]
dma_latency = false
overrun_fault_us = 10000000
overrun_max_consecutive = 1000000
INI
show nonrt.ini 00-nonrt

# 1. identify m, b, c from a chirp (Sec. VII-C): the daemon's default, sized to
#    the workspace (1 N, to 5 Hz in 20 s), no virtual mass, the instability
#    detector on
run 10-chirp mwidth-rtd -c nonrt.ini -M 0 --experiment chirp --log chirp.csv
{ echo "\$ grep -v '^#' chirp.csv | head -4"; awk '!/^#/ && n++ < 4' chirp.csv; } > "$OUT/11-chirp-head.txt"
run 12-identify mwidth identify chirp.csv
mwidth identify --json chirp.csv > identify.json
$HELP identified identify.json chirp.csv
read -r M_ID B_ID C_ID < <(python -c 'import json; r = json.load(open("state.json"))["id"]; print(r["m"], r["b"], r["c"])')
DEV=(--m "$M_ID" --b "$B_ID" --c "$C_ID" --delta 52.5e-6)

# 2. the device with its environments, at the daemon's default law and delay
run 20-analyze mwidth analyze "${DEV[@]}" --T 0.001 --n 2 --f0 30 --delay 1 --no-png

# 3. the filter for M = 0.1 kg: mwidth design, stable in every preset
#    environment, noise-free, the widest accurate band; its --ini is the
#    daemon's configuration (--workspace: the data sheet's half-width, which a
#    custom device must give the daemon)
DESIGN=(mwidth design "${DEV[@]}" --workspace 0.19 --env none,soft,medium,rigid --M 0.1)
run 30-design "${DESIGN[@]}" --ini design.ini --png design-front.png
"${DESIGN[@]}" --json > design.json
show design.ini 31-design-ini
cp design-front.png "$OUT/design-front.png"
mwidth analyze --config design.ini --json --no-png > analyze-config.json
$HELP check-design design.json design.ini analyze-config.json
read -r FILTER N F0 M < <(python -c 'import json; d = json.load(open("design.json")); b = d["best"]["filter"]; print(b["kind"], b["order"], repr(b["f0"]), repr(d["M"]))')

# 4. the daemon: its preflight on design.ini as written (the identified
#    device), then a run on the sim robot: robot.ini puts the simulated robot
#    back to the true Phantom (the daemon's default) in place of our model of it
run 40-dry-run mwidth-rtd -c design.ini --dry-run
$HELP check-dry-run "$OUT/40-dry-run.txt"
cat > robot.ini <<'INI'
; the sim backend's robot: the daemon's default device (empty: the preset's value)
[device]
preset = phantom-l2
m =
b =
c =
delta =
workspace_m =
INI
show robot.ini 41-robot
run 42-run mwidth-rtd -c nonrt.ini -c design.ini -c robot.ini --experiment impulse --duration 1.5 --log run.csv \
    --set experiment.amplitude=2 --set experiment.width_s=0.02 --set experiment.start_s=0.5

# 5. the run against the prediction from the identified model
SIM=("${DEV[@]}" --T 0.001 --filter "$FILTER" --n "$N" --f0 "$F0" --impulse 0.04 --width 0.02 --t-start 0.5 --duration 1.5)
run 50-simulate mwidth simulate "${SIM[@]}" --M "$M" --csv predicted.csv
mwidth simulate "${SIM[@]}" --M 0 --csv predicted-M0.csv > /dev/null
$HELP plot run.csv predicted.csv predicted-M0.csv "$OUT/run.png"
$HELP numbers "$OUT/numbers.rst"
$HELP check-readme "$ROOT/README.md"
cp state.json "$OUT/state.json"
echo "tutorial: identified m, b, c = $M_ID, $B_ID, $C_ID; $FILTER order $N, f0 = $F0 Hz, M = $M kg; outputs in $OUT"
