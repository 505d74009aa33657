#!/usr/bin/env bash
# Set up everything the test suite needs on a fresh machine, then run it.
# Idempotent: a second run reuses .venv, pip's wheel cache and the installed Chromium.
#
#   bash scripts/test.sh            the full run, exactly what CI (.ci/run) does
#   bash scripts/test.sh --quick    for contributors: the core tests in a few minutes, without
#                                   the llama-cpp-python build, Chromium or the tests marked slow
# Any other arguments go to pytest (e.g. bash scripts/test.sh --quick tests/test_io.py -x).
set -euo pipefail
cd "$(dirname "$0")/.."

quick=0
if [ "${1:-}" = "--quick" ]; then
  quick=1
  shift
fi

# Headless Chromium for the browser test of the review page (Debian's package; never a download).
if [ "$quick" = 0 ] && ! command -v chromium >/dev/null 2>&1; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium chromium-driver >/dev/null
  else
    echo "scripts/test.sh: chromium not found; the browser test will be skipped" >&2
  fi
fi

python3 -m venv .venv
. .venv/bin/activate
python -m pip install -q --upgrade pip
export MPLBACKEND=Agg
if [ "$quick" = 1 ]; then
  # binary wheels only: no llama-cpp-python (the embedded LLM), so its tests skip themselves
  python -m pip install -q -e '.[web,bench,test]'
  python -m pytest -m "not slow" "$@"
else
  # llama-cpp-python builds from source; a native build dies with "Illegal instruction" on this CPU.
  export CMAKE_ARGS="${CMAKE_ARGS:--DGGML_NATIVE=OFF -DGGML_AVX2=ON -DGGML_FMA=ON -DGGML_F16C=ON}"
  python -m pip install -q -e '.[llm,web,bench,test]'
  python -m pytest "$@"
fi
