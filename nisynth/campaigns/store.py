"""The campaign's tidy table on disk: one CSV row per scenario, appended as results arrive.

Layout of a results folder::

    campaign.csv    columns: id, index, seed, <parameters>, <verdicts and metrics>, error, elapsed
    campaign.json   the campaign's fingerprint, problem, sweep table and column list

Values are written so that they read back identically: floats with ``repr`` (exact round
trip), ``true``/``false``, empty for missing. Every row is formatted completely, written with
one ``write`` of its bytes and synced to disk; a write that fails (a full disk) is taken back, so
the table never ends in a partial row, and raises :class:`CampaignStoreError` naming the file.
Rows are appended as they arrive; a finished campaign rewrites its table in scenario order.

A resumed campaign keeps every complete row (scenarios that raised included: their error is
their result, ``error_kind = "scenario"``), drops rows whose error was infrastructural
(``error_kind = "infrastructure"``: a dead worker, memory exhaustion; they are run again) and a
last line without its line end (cut short by an interruption), rewrites the file atomically and
appends only the scenarios still missing. Tables written before the ``error_kind`` column
existed are read too (the kind is told from the error's type). A folder that already holds a
campaign is only reused with ``resume`` or replaced with ``overwrite``
(:class:`ResultsExistError` otherwise).
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from pathlib import Path
from typing import Any

from ..errors import ArgumentError, NisynthError, ProblemError
from .scenario import RESULT_COLUMNS, is_infrastructural
from .sweep import PARAMETERS

__all__ = ["COLUMNS", "COLUMN_TYPES", "Store", "encode", "decode", "CampaignStoreError", "ResultsExistError"]

#: column -> type, in table order
COLUMN_TYPES: dict[str, type] = {"id": str, "index": int, "seed": int, **PARAMETERS, **RESULT_COLUMNS}
COLUMNS: tuple[str, ...] = tuple(COLUMN_TYPES)
#: columns of tables written before the ``error_kind`` column
_LEGACY_COLUMNS: tuple[str, ...] = tuple(c for c in COLUMNS if c != "error_kind")
TABLE = "campaign.csv"
META = "campaign.json"
#: the system call writing a row (one call per row, see :func:`_write_all`)
_write = os.write


class CampaignStoreError(NisynthError, OSError):
    """A campaign's results could not be written (e.g. the disk is full).

    Parameters
    ----------
    message : str
        What failed (``str(exc)`` is this message).
    path : str or os.PathLike
        The file that could not be written.

    Attributes
    ----------
    message : str
        The ``message`` argument.
    path : str
        The file that could not be written.
    """

    def __init__(self, message: str, *, path: str | Path) -> None:
        super().__init__(message)
        self.message = message
        self.path = str(path)

    def __str__(self) -> str:
        return self.message


class ResultsExistError(ArgumentError):
    """The results folder of a campaign already holds a campaign (neither resume nor overwrite
    was asked for)."""


def _write_all(fd: int, data: bytes) -> None:
    """Write ``data`` to ``fd`` (one call, repeated only for the rest of a short write)."""
    view = memoryview(data)
    while view:
        n = _write(fd, view)
        if not n:
            raise OSError(f"write returned {n!r}")
        view = view[n:]


def _line(cells: list[str]) -> bytes:
    """One fully formatted CSV line (with its line end)."""
    buf = io.StringIO()
    csv.writer(buf).writerow(cells)
    return buf.getvalue().encode()


def _row_line(row: dict) -> bytes:
    return _line([encode(row[c]) for c in COLUMNS])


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


def normal_row(row: dict) -> dict:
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
        self._fd: int | None = None
        self._size = 0
        self._rows = 0

    def _fail(self, path: Path, exc: OSError, what: str) -> CampaignStoreError:
        reason = exc.strerror or str(exc)
        return CampaignStoreError(
            f"cannot {what} {path}: {reason} (errno {exc.errno}); the {self._rows} "
            "complete row(s) saved before are kept: free the space and rerun with "
            "resume=True (--resume)",
            path=path,
        )

    def existing(self) -> str | None:
        """What campaign results ``folder`` already holds (``None`` if it holds none)."""
        if self.path.is_file():
            with self.path.open("rb") as fh:
                n = max(0, sum(1 for _ in fh) - 1)
            return f"{TABLE} with {n} row(s)"
        if self.meta_path.is_file():
            return META
        return None

    def refuse_existing(self) -> None:
        """Raise :class:`ResultsExistError` if ``folder`` already holds campaign results."""
        what = self.existing()
        if what is not None:
            raise ResultsExistError(
                f"the results folder {self.folder} already holds a campaign ({what}); "
                "pass resume=True (--resume) to keep its rows and run only the missing "
                "scenarios, or overwrite=True (--overwrite) to replace it"
            )

    def load(self) -> dict[str, dict]:
        """Complete rows already saved, by id (empty if nothing is saved)."""
        if not self.path.is_file():
            return {}
        if self.meta_path.is_file():
            saved = json.loads(self.meta_path.read_text())
            if saved.get("fingerprint") != self.fingerprint:
                raise ProblemError(
                    f"{self.folder} holds results of a different campaign (fingerprint "
                    f"{saved.get('fingerprint')} != {self.fingerprint}); use another --out "
                    "folder or run without --resume"
                )
        with self.path.open(newline="") as fh:
            text = fh.read()
        if not text.endswith("\n"):
            text = text[: text.rfind("\n") + 1]  # a last line cut short by an interruption
        reader = csv.reader(io.StringIO(text, newline=""))
        header = next(reader, None)
        if header is None:
            return {}
        if tuple(header) not in (COLUMNS, _LEGACY_COLUMNS):
            raise ProblemError(
                f"{self.path} has columns {header[:5]}...; expected this version's "
                "campaign table; use another --out folder"
            )
        legacy = tuple(header) == _LEGACY_COLUMNS
        rows: dict[str, dict] = {}
        for rec in reader:
            if len(rec) != len(header):
                continue  # a line cut short by an interruption
            try:
                row = {c: decode(x, COLUMN_TYPES[c]) for c, x in zip(header, rec)}
            except ValueError:
                continue
            if legacy:
                row["error_kind"] = (
                    ""
                    if row["status"] == "ok"
                    else "infrastructure"
                    if is_infrastructural(row["error"])
                    else "scenario"
                )
                row = {c: row[c] for c in COLUMNS}
            if (row["status"], row["error_kind"]) not in (
                ("ok", ""),
                ("error", "scenario"),
                ("error", "infrastructure"),
            ):
                continue
            rows[row["id"]] = row
        return rows

    def _rewrite(self, rows: Any) -> int:
        """Replace the table by ``rows`` in scenario order (atomically: temporary file, sync,
        rename); returns the size written."""
        tmp = self.path.with_suffix(".csv.tmp")
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
            data = b"".join(
                [_line(list(COLUMNS)), *(_row_line(r) for r in sorted(rows, key=lambda r: r["index"]))]
            )
            with tmp.open("wb") as fh:
                fh.write(data)
                fh.flush()
                os.fsync(fh.fileno())
            os.replace(tmp, self.path)
        except OSError as exc:
            tmp.unlink(missing_ok=True)
            raise self._fail(self.path, exc, "write the campaign table") from exc
        return len(data)

    def open(self, keep: dict[str, dict] | None = None) -> None:
        """Start the table: rewrite it with the rows ``keep`` (atomically) and append from there."""
        self._rows = 0
        self._size = self._rewrite((keep or {}).values())
        self._rows = len(keep or {})
        self.write_meta()
        try:
            self._fd = os.open(self.path, os.O_WRONLY | os.O_APPEND)
        except OSError as exc:
            raise self._fail(self.path, exc, "open the campaign table") from exc

    def finish(self, rows: Any) -> None:
        """Close the table and put its ``rows`` (all of them) in scenario order; they were
        appended as they arrived."""
        self.close()
        self._rewrite(rows)

    def write_meta(self, **extra: Any) -> None:
        """Write ``campaign.json`` (atomically), with ``extra`` fields added to the metadata."""
        self.meta.update(extra)
        tmp = self.meta_path.with_suffix(".json.tmp")
        try:
            tmp.write_text(json.dumps(self.meta, indent=2, default=str))
            os.replace(tmp, self.meta_path)
        except OSError as exc:
            tmp.unlink(missing_ok=True)
            raise self._fail(self.meta_path, exc, "write the campaign metadata") from exc

    def append(self, rows: list[dict]) -> None:
        """Append ``rows`` (one ``write`` per complete line), then sync the file to disk; a
        failed write is taken back (the table keeps only complete rows) and raises
        :class:`CampaignStoreError`."""
        if self._fd is None:
            raise RuntimeError("Store.append before Store.open")
        for row in rows:
            data = _row_line(normal_row(row))
            try:
                _write_all(self._fd, data)
            except OSError as exc:
                try:
                    os.ftruncate(self._fd, self._size)
                except OSError:
                    pass  # the partial line is dropped when the table is read back
                raise self._fail(self.path, exc, "append to the campaign table") from exc
            self._size += len(data)
            self._rows += 1
        try:
            os.fsync(self._fd)
        except OSError as exc:
            raise self._fail(self.path, exc, "sync the campaign table") from exc

    def close(self) -> None:
        if self._fd is not None:
            fd, self._fd = self._fd, None
            os.close(fd)
