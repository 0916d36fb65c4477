#!/usr/bin/env bash
# Idempotent environment setup: creates .venv (python3.11) if missing, installs
# requirements.txt (skipped when unchanged since the last successful install), then
# always reinstalls the three local packages (non-editable, --no-deps) so edits in
# src/ are picked up.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
VENV="$ROOT/.venv"
PY="$VENV/bin/python"

if ! "$PY" -c 'import sys' >/dev/null 2>&1; then
    BASE_PY="${SAQ_BASE_PYTHON:-}"
    if [ -z "$BASE_PY" ]; then
        if command -v python3.11 >/dev/null 2>&1; then BASE_PY=python3.11; else BASE_PY=python3; fi
    fi
    echo "setup_env: creating $VENV with $BASE_PY" >&2
    rm -rf "$VENV"
    "$BASE_PY" -m venv "$VENV"
fi

# pip with file:// extra indexes prints harmless "Location ... is ignored" warnings
# for every package it does not hold; drop just those lines.
pip_q() {
    { "$PY" -m pip install -q "$@" 2>&1 1>&3 | { grep -v "^WARNING: Location 'file://.*' is ignored" || true; } >&2; } 3>&1
}

STAMP="$VENV/.saq-requirements.sha256"
REQ_HASH="$(sha256sum requirements.txt | cut -d' ' -f1)"
if [ ! -f "$STAMP" ] || [ "$(cat "$STAMP")" != "$REQ_HASH" ]; then
    echo "setup_env: installing requirements.txt" >&2
    pip_q -r requirements.txt
    echo "$REQ_HASH" > "$STAMP"
fi

# pip builds in-tree: a stale build/lib would resurrect deleted modules, so drop it.
PKGS=(src/saq_plant src/saq_controller src/saq_sweep)
clean_build() { for p in "${PKGS[@]}"; do rm -rf "$p/build" "$p"/*.egg-info; done; }
clean_build
pip_q --no-deps --force-reinstall "${PKGS[@]}"
clean_build
