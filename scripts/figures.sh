#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# figures.sh: regenerate every figure `mwidth figure` knows into scripts/figures/
# (the README shows some of them). Needs `make venv` first.
set -euo pipefail
cd "$(dirname "$0")/.."
MW=${MW:-.venv/bin/mwidth}
mkdir -p scripts/figures
for f in $(.venv/bin/python -c 'from mwidth import figures; print(" ".join(sorted(figures.available(), key=figures._key)))'); do
    "$MW" figure "$f" --out "scripts/figures/fig$f.png"
done
# the design-region picture of the README's main job
"$MW" analyze --png scripts/figures/design.png > /dev/null
echo "wrote scripts/figures/design.png"
# the Pareto front of the README's `mwidth design` example
"$MW" design --device phantom-l2 --env soft,medium,rigid --M 0.2 --png scripts/figures/design-front.png > /dev/null
echo "wrote scripts/figures/design-front.png"
# the multi-DOF workspace maps of the README's multi-DOF section
"$MW" workspace --device phantom-3dof --grid 60 --delay 1 --png scripts/figures/workspace-phantom.png > /dev/null
"$MW" workspace --device pantograph --grid 60 --delay 1 --png scripts/figures/workspace-pantograph.png > /dev/null
echo "wrote scripts/figures/workspace-phantom.png, scripts/figures/workspace-pantograph.png"
