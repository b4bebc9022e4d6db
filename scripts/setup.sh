#!/usr/bin/env bash
# Build .venv with Python 3.12 and install the package editable with its dev extra.
# Idempotent: when pyproject.toml has not changed since the last successful install, it does nothing.
set -euo pipefail
cd "$(dirname "$0")/.."

find_python() {
    if command -v pyenv >/dev/null 2>&1; then
        local root; root=$(pyenv root)
        for v in "$root"/versions/3.12*; do
            [ -x "$v/bin/python3" ] && { echo "$v/bin/python3"; return; }
        done
    fi
    for c in python3.12 python3; do
        if command -v "$c" >/dev/null 2>&1 && "$c" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 12))'; then
            command -v "$c"; return
        fi
    done
    echo "setup.sh: needs Python 3.12 (lerobot 0.6.1 requires >= 3.12; torch 2.11 wheels exist for 3.12)." >&2
    echo "Install it (e.g. 'pyenv install 3.12.1') or put python3.12 on PATH." >&2
    exit 1
}

stamp=.venv/.installed-stamp
want=$(sha256sum pyproject.toml | cut -d' ' -f1)
if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ] && [ -x .venv/bin/python ]; then
    exit 0
fi
if [ ! -x .venv/bin/python ]; then
    py=$(find_python)
    echo "setup.sh: creating .venv with $py" >&2
    "$py" -m venv .venv
fi
.venv/bin/python -m pip install --quiet --upgrade pip
.venv/bin/python -m pip install --quiet -e '.[dev]'
echo "$want" > "$stamp"
echo "setup.sh: .venv ready" >&2
