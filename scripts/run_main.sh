#!/usr/bin/env bash
# The main job, after the set-up:
#  1. the paper's scenario with DIFTC through the ROS graph (plant, controller and fault
#     injector as separate processes, lockstep), recorded to results/diftc.mcap;
#  2. that bag's report: results/diftc_report/ (figures, metrics, info summary);
#  3. the offline study of every controller and the departures: results/study/.
# DDS stays on this machine (env.sh: the loopback-only Fast DDS profile, docs/network.md).
# FLEXLINK_LIVE=[HOST:]PORT (e.g. 8765) also serves step 1 to Foxglove (flexlink_record live,
# on loopback by default); the plant then waits until a Foxglove client has subscribed.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
"$root/scripts/setup.sh"
# shellcheck disable=SC1091
. "$root/scripts/env.sh"
cd "$root"
mkdir -p results
rm -f results/diftc.mcap
echo "[main] the paper's scenario, DIFTC, through the graph (lockstep, 10 s), recorded"
live=()
if [ -n "${FLEXLINK_LIVE:-}" ]; then
  live=(--live "$FLEXLINK_LIVE" --live-wait)
  echo "[main] live view on: connect Foxglove to the address [live] prints below"
fi
run_graph --mode lockstep --duration 10 --controller diftc --record results/diftc.mcap \
  "${live[@]}"
echo "[main] report of results/diftc.mcap"
report results/diftc.mcap --out results/diftc_report
echo "[main] offline study: every controller, the FD-rate run and the departures"
study --out results/study "$@"
echo "[main] done: results/diftc.mcap, results/diftc_report/, results/study/"
