#!/usr/bin/env bash
# The whole test suite: sets up .venv if needed, then runs pytest.
# pytest's "no tests ran" (exit 5) is a failure here, never green.
set -uo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/setup_env.sh" || exit 1
cd "$root"
# a private DDS domain for this run; nodes only discover peers on this machine
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$(( ($$ % 200) + 1 ))}"
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export MPLBACKEND=Agg
"${ROTOR_RUB_SIM_VENV:-$root/.venv}/bin/python" -m pytest test "$@"
rc=$?
if [ "$rc" -eq 5 ]; then
  echo "test.sh: pytest collected no tests: failing" >&2
  exit 1
fi
exit "$rc"
