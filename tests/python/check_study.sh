#!/usr/bin/env bash
# The paper's protocol dry-run for 8 teams, its data package validated by the Frictionless
# reference validator, loaded in pandas, and the report's paired intervals checked against
# scipy (check_study.py). Needs a release build (`cargo build --release`) and
# `pip install frictionless pandas scipy`.
set -euo pipefail
cd "$(dirname "$0")/../.."
bin=${TOMTEACH:-target/release/tomteach}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export XDG_RUNTIME_DIR="$work/run"
mkdir -m 700 "$XDG_RUNTIME_DIR"
"$bin" study init "$work/study" >/dev/null
"$bin" study run "$work/study" --dry-run --teams 8 | tail -1
"$bin" study export "$work/study" --out "$work/pkg"
python3 -m frictionless validate "$work/pkg/datapackage.json"
"$bin" study report "$work/study" --out "$work/report"
python3 tests/python/check_study.py "$work/pkg" "$work/report"
