#!/usr/bin/env bash
# Set up, then run the main job on its embedded default. Extra arguments go to the command.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$root/scripts/setup.sh"
cd "$root"
exec .venv/bin/brake-monitor run "$@"
