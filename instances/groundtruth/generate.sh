#!/usr/bin/env bash
# Regenerates the shipped ground-truth datasets (run from the repository root). Sequential on
# purpose: one SUMO process at a time. `RESUME=--resume instances/groundtruth/generate.sh`
# continues interrupted runs from their last checkpoint (every 2 simulated hours). Cost: about
# 15 min of one core (duaIterate ~1 min, daily run ~2 min, static run ~13 min); on a loaded machine
# run it as `nice -n 5 instances/groundtruth/generate.sh`.
set -euo pipefail
PY=${PY:-.venv/bin/python}
OUT=instances/groundtruth
RESUME=${RESUME:-}
COMMON=(--seed 1 --scale 0.02 --warmup-hours 2 --dua-iterations 6 --dua-window-hours 1 --checkpoint-hours 2)
$PY -m taopdp.simulation.cli run instances/sioux.json --hours 24 --demand daily "${COMMON[@]}" \
    --output $OUT/sioux-daily-24h.npz $RESUME
# the static run reuses the daily run's network and DUA route mix (same network, scale, seed, DUA settings)
mkdir -p $OUT/sioux-static-100h.work
cp -n $OUT/sioux-daily-24h.work/route_mix.json $OUT/sioux-static-100h.work/ 2>/dev/null || true
$PY -m taopdp.simulation.cli run instances/sioux.json --hours 100 --demand static "${COMMON[@]}" \
    --output $OUT/sioux-static-100h.npz $RESUME
$PY -m taopdp.simulation.cli provenance $OUT/sioux-daily-24h.npz $OUT/sioux-static-100h.npz \
    --output $OUT/PROVENANCE.json
