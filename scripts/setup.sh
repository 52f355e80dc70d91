#!/usr/bin/env bash
# Idempotent set-up: the pinned virtual environment, then the colcon build.
# Second run: pip is skipped when requirements/constraints are unchanged.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
py="${PYTHON:-python3}"
if [ ! -x .venv/bin/python ]; then
  echo "[setup] creating .venv"
  "$py" -m venv .venv
fi
stamp=.venv/.flexlink-requirements
want="$(cat requirements.txt constraints.txt | sha256sum | cut -d' ' -f1)"
if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$want" ]; then
  echo "[setup] installing pinned requirements"
  .venv/bin/python -m pip install --quiet --disable-pip-version-check \
    -r requirements.txt -c constraints.txt
  echo "$want" > "$stamp"
fi
# the tests' Foxglove client (tests/foxglove_client): pinned npm packages, package-lock
client=tests/foxglove_client
if command -v npm >/dev/null 2>&1; then
  want_js="$(cat "$client/package.json" "$client/package-lock.json" | sha256sum | cut -d' ' -f1)"
  if [ ! -f "$client/node_modules/.flexlink-lock" ] || \
     [ "$(cat "$client/node_modules/.flexlink-lock")" != "$want_js" ]; then
    echo "[setup] installing the tests' Foxglove client (npm ci)"
    (cd "$client" && npm ci --no-audit --no-fund --silent)
    echo "$want_js" > "$client/node_modules/.flexlink-lock"
  fi
else
  echo "[setup] npm not found: the Foxglove live-view tests will fail (install Node.js 20)" >&2
fi
echo "[setup] colcon build"
# shellcheck disable=SC1091
. .venv/bin/activate
mkdir -p ros2_ws && cd ros2_ws
colcon --log-base log build --base-paths ../src --build-base build --install-base install \
  --event-handlers console_cohesion- summary- status- terminal_title- >/tmp/flexlink-colcon.$$.log 2>&1 || {
  cat /tmp/flexlink-colcon.$$.log; rm -f /tmp/flexlink-colcon.$$.log
  echo "[setup] colcon build failed" >&2; exit 1; }
rm -f /tmp/flexlink-colcon.$$.log
echo "[setup] done: $(ls install | grep -c flexlink) packages in ros2_ws/install"
