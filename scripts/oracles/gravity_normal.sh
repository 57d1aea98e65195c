#!/usr/bin/env bash
# Regenerates tests/data/gravity_normal_geographiclib.csv from GeographicLib's C++ NormalGravity.
# Needs (Debian 12): apt-get install -y libgeographiclib-dev g++   (GeographicLib 2.1.2 there).
# Tests do not run this; they read the committed CSV.
set -euo pipefail
cd "$(dirname "$0")/../.."
g++ -O2 -std=c++17 -o /tmp/gravity_normal scripts/oracles/gravity_normal.cpp -lGeographicLib
/tmp/gravity_normal > tests/data/gravity_normal_geographiclib.csv
echo "wrote tests/data/gravity_normal_geographiclib.csv ($(wc -l < tests/data/gravity_normal_geographiclib.csv) lines)"
