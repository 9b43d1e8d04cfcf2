"""The campaign's tidy table on disk: one CSV row per scenario, appended as results arrive.

Layout of a results folder::

    campaign.csv    columns: id, index, seed, <parameters>, <verdicts and metrics>, error, elapsed
    campaign.json   the campaign's fingerprint, problem, sweep table and column list

Values are written so that they read back identically: floats with ``repr`` (exact round
trip), ``true``/``false``, empty for missing. A resumed campaign keeps every complete row
(scenarios that raised included: their error is their result), drops a line cut short by an
interruption, rewrites the file atomically and appends only the scenarios still missing.
"""

from __future__ import annotations

import csv
import json
import math
import os
from pathlib import Path
from typing import Any

from ..errors import ProblemError
from .scenario import RESULT_COLUMNS
from .sweep import PARAMETERS

__all__ = ["COLUMNS", "COLUMN_TYPES", "Store", "encode", "decode"]

#: column -> type, in table order
COLUMN_TYPES: dict[str, type] = {"id": str, "index": int, "seed": int, **PARAMETERS, **RESULT_COLUMNS}
COLUMNS: tuple[str, ...] = tuple(COLUMN_TYPES)
TABLE = "campaign.csv"
META = "campaign.json"


def encode(v: Any) -> str:
    """One cell: ``repr`` for floats, ``true``/``false``, empty for ``None``."""
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    return str(v)


def decode(text: str, typ: type) -> Any:
    """Inverse of :func:`encode` for a column of type ``typ``."""
    if text == "":
        return "" if typ is str else None
    if typ is bool:
        if text not in ("true", "false"):
            raise ValueError(f"not a boolean: {text!r}")
        return text == "true"
    if typ is int:
        return int(text)
    if typ is float:
        return float(text)
    return text


def _normal(row: dict) -> dict:
    """A row as it reads back from the CSV (``None`` strings become ``""``)."""
    out = {}
    for c, t in COLUMN_TYPES.items():
        v = row.get(c)
        if t is str:
            v = "" if v is None else str(v)
        elif t is float and v is not None:
            v = float(v)
            v = None if math.isnan(v) else v
        elif t is int and v is not None:
            v = int(v)
        elif t is bool and v is not None:
            v = bool(v)
        out[c] = v
    return out


class Store:
    """Append-only CSV table of a campaign in ``folder`` (module docstring)."""

    def __init__(self, folder: str | Path, fingerprint: str, meta: dict) -> None:
        self.folder = Path(folder)
        self.path = self.folder / TABLE
        self.meta_path = self.folder / META
        self.fingerprint = fingerprint
        self.meta = {"fingerprint": fingerprint, "columns": list(COLUMNS), **meta}
        self._fh: Any = None
        self._writer: Any = None

    def load(self) -> dict[str, dict]:
        """Complete rows already saved, by id (empty if nothing is saved)."""
        if not self.path.is_file():
            return {}
        if self.meta_path.is_file():
            saved = json.loads(self.meta_path.read_text())
            if saved.get("fingerprint") != self.fingerprint:
                raise ProblemError(f"{self.folder} holds results of a different campaign (fingerprint "
                                   f"{saved.get('fingerprint')} != {self.fingerprint}); use another --out "
                                   "folder or run without --resume")
        rows: dict[str, dict] = {}
        with self.path.open(newline="") as fh:
            reader = csv.reader(fh)
            header = next(reader, None)
            if header is None:
                return {}
            if tuple(header) != COLUMNS:
                raise ProblemError(f"{self.path} has columns {header[:5]}...; expected this version's "
                                   "campaign table; use another --out folder")
            for rec in reader:
                if len(rec) != len(COLUMNS):
                    continue  # a line cut short by an interruption
                try:
                    row = {c: decode(x, COLUMN_TYPES[c]) for c, x in zip(COLUMNS, rec)}
                except ValueError:
                    continue
                if row["status"] not in ("ok", "error"):
                    continue
                rows[row["id"]] = row
        return rows

    def open(self, keep: dict[str, dict] | None = None) -> None:
        """Start the table: rewrite it with the rows ``keep`` (atomically) and append from there."""
        self.folder.mkdir(parents=True, exist_ok=True)
        tmp = self.path.with_suffix(".csv.tmp")
        with tmp.open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(COLUMNS)
            for row in sorted((keep or {}).values(), key=lambda r: r["index"]):
                w.writerow([encode(row[c]) for c in COLUMNS])
        os.replace(tmp, self.path)
        self.meta_path.write_text(json.dumps(self.meta, indent=2, default=str))
        self._fh = self.path.open("a", newline="")
        self._writer = csv.writer(self._fh)

    def append(self, rows: list[dict]) -> None:
        for row in rows:
            self._writer.writerow([encode(_normal(row)[c]) for c in COLUMNS])
        self._fh.flush()

    def close(self) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None
