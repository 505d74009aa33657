#!/usr/bin/env bash
# Fresh virtual environment with the core package only, then the offline demo.
set -euo pipefail
cd "$(dirname "$0")/.."
python3 -m venv .venv
.venv/bin/python -m pip install -q -e .
MPLBACKEND=Agg .venv/bin/pickseg demo "$@"
