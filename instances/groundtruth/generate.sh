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
# Anaheim (instances/anaheim.json; OD zones mapped to road vertices through the TNTP connectors of
# the net file beside the trips file): 5 % of the OD per hour, 1 h warm-up, DUA 3 iterations on 1 h.
# Cost measured at load average 5-10: duaIterate ~4 min, daily ~24 min, static ~35 min.
ANAHEIM=(--seed 1 --scale 0.05 --warmup-hours 1 --dua-iterations 3 --dua-window-hours 1 --checkpoint-hours 2
         --od-file taopdp/data/tntp/Anaheim/Anaheim_trips.tntp)
# the daily run reuses the static run's network and DUA route mix
$PY -m taopdp.simulation.cli run instances/anaheim.json --hours 24 --demand static "${ANAHEIM[@]}" \
    --output $OUT/anaheim-static-24h.npz $RESUME
mkdir -p $OUT/anaheim-daily-24h.work
cp -n $OUT/anaheim-static-24h.work/route_mix.json $OUT/anaheim-daily-24h.work/ 2>/dev/null || true
$PY -m taopdp.simulation.cli run instances/anaheim.json --hours 24 --demand daily "${ANAHEIM[@]}" \
    --output $OUT/anaheim-daily-24h.npz $RESUME
# Sioux Falls, changing demand that congests (issue 11): actuated signals, the route assignment on 1 h
# at 4.5 % (--scale), the daily profile x 0.875 (taopdp/data/demand_profile_daily_congested.csv: peaks
# 3.94 %). Cost at load average ~9: duaIterate ~11 min, run ~13 min.
$PY -m taopdp.simulation.cli run instances/sioux.json --hours 24 --demand daily --seed 1 --scale 0.045 \
    --warmup-hours 2 --dua-iterations 6 --dua-window-hours 1 --checkpoint-hours 2 --signal-control actuated \
    --profile-file taopdp/data/demand_profile_daily_congested.csv \
    --output $OUT/sioux-daily-congested-24h.npz $RESUME
# Sioux Falls, changing demand at 3 % with fixed-time signals (issue 11): peaks congest (space-mean
# network speed -48 % / -53 %) with 0 teleports. Two segments (14 h + 12 h). Cost ~4.5 min + DUA ~2 min.
$PY -m taopdp.simulation.cli run instances/sioux.json --hours 24 --demand daily --seed 1 --scale 0.03 \
    --warmup-hours 2 --dua-iterations 6 --dua-window-hours 1 --checkpoint-hours 14 \
    --output $OUT/sioux-daily-3pct-24h.npz $RESUME
$PY -m taopdp.simulation.cli provenance $OUT/sioux-daily-24h.npz $OUT/sioux-static-100h.npz \
    $OUT/anaheim-static-24h.npz $OUT/anaheim-daily-24h.npz $OUT/sioux-daily-congested-24h.npz \
    $OUT/sioux-daily-3pct-24h.npz --output $OUT/PROVENANCE.json
