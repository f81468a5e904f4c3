#!/usr/bin/env bash
# The main job: the whole rig on the default rotor (run-up through the rubbing range).
# Sets up .venv if needed. Extra arguments go to `rotor-rub-sim demo`
# (e.g. --scenario both_rub, --duration 60, --list).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/setup_env.sh"
cd "$root"
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$(( ($$ % 200) + 1 ))}"
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
export MPLBACKEND=Agg
exec "${ROTOR_RUB_SIM_VENV:-$root/.venv}/bin/rotor-rub-sim" demo "$@"
