#!/usr/bin/env bash
# Installs what is missing, builds Release, and runs the main job on its built-in input.
# The main job today: `meniscus rve examples/rve/main.prm`, a periodic capillary cell
# prepared, wetted and sheared (see README). Results: results/main/.
set -euo pipefail
cd "$(dirname "$0")"
scripts/setup.sh
input="${1:-examples/rve/main.prm}"
build/bin/meniscus rve "$input"
echo "run.sh: done. Results in $(sed -n 's/^ *set output directory *= *//p' "$input" | head -1)/"
