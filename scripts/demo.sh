#!/usr/bin/env bash
# `make demo`: the main job on a built-in default.
set -euo pipefail
BUILD=${1:-build}
"$BUILD/bin/texel" info tests/data/open3d-icl-livingroom-5
