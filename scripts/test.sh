#!/usr/bin/env bash
# The test command: set-up, lint, type check, then the whole pytest suite (unit + node processes).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
"$root/scripts/setup.sh"
# shellcheck disable=SC1091
. "$root/scripts/env.sh"
cd "$root"
echo "[test] ruff"
ruff check .
echo "[test] mypy (the pure libraries)"
mypy
echo "[test] pytest"
python -m pytest "$@"
