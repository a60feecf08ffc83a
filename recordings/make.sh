#!/usr/bin/env bash
# Regenerates the sample recordings: the four default objects, default protocol, seed 0.
set -euo pipefail
cd "$(dirname "$0")"
for object in circle ellipse rounded-rectangle egg.json; do
  tactile simulate --object "$object" --output "$(basename "$object" .json).mcap" --force --quiet
done
