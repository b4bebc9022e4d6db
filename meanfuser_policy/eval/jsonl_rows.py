"""A keyed JSON-lines store: the rows of the selector-sensitivity and plan-consistency files.

Each row is one JSON line, identified by its ``key`` fields (a checkpoint, or a policy, scenario and
seed); writing a row replaces the row of the same key and keeps every other, so a rerun of one
checkpoint or one episode mends its own rows and loses nothing measured before.
"""

from __future__ import annotations

import json
from pathlib import Path


def read_rows(path: Path, key: tuple[str, ...] = ("checkpoint",)) -> dict:
    """The rows of a JSON-lines file written by :func:`write_rows`, by their ``key`` fields (a single field's
    value when there is one field; none if the file is missing)."""
    rows = map(json.loads, path.read_text().splitlines()) if path.exists() else []
    return {_key(r, key): r for r in rows}


def write_rows(rows: list[dict], out: Path, key: tuple[str, ...] = ("checkpoint",)) -> None:
    """Merge ``rows`` into the JSON-lines file ``out``, one row per ``key`` (a new row replaces an old one)."""
    kept = read_rows(out, key)
    kept.update({_key(r, key): r for r in rows})
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("".join(json.dumps(r) + "\n" for r in kept.values()))


def _key(row: dict, key: tuple[str, ...]):
    return row[key[0]] if len(key) == 1 else tuple(row[k] for k in key)
