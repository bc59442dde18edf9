"""Append-only JSON-lines checkpoint of a seeded batch run, and its resumption.

Line 1 is the header ``{"type": "header", "params": ..., "version": ...,
"fingerprint": ...}``; every further line is one finished batch, written in
index order, flushed and fsync'ed:

``{"index", "seed", "n", "seconds", "counts", ...}`` plus the batch itself:
for a 1-d bool batch (a Bernoulli sampler) ``"edges"`` and ``"hits"``, the
positions of its hits, which rebuild the batch exactly (and so the r-th hit's
position that inverse sampling needs); for any other batch ``"dtype"``,
``"shape"`` and ``"data"``, its bytes in base64.

Resuming replays the stored batches into the stopping rule, then the run
continues from the next index; since batch ``i`` depends only on
``(seed, i)``, the final answer equals the uninterrupted run's. A torn last
line (no newline, or invalid JSON: the run was killed mid-write) is dropped.
"""

from __future__ import annotations

import base64
import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from stats.result import _jsonable




def seed_json(seed: Any) -> Any:
    """``seed`` as JSON (int or list of int), as stored in each record."""
    return _jsonable(seed)


def encode_batch(out: np.ndarray) -> dict:
    """Record fields that rebuild ``out`` exactly (see the module docstring)."""
    out = np.asarray(out)
    if out.ndim == 1 and out.dtype == bool:
        hits = np.flatnonzero(out)
        return {"edges": int(hits.size), "hits": hits.tolist()}
    data = np.ascontiguousarray(out)
    return {"dtype": data.dtype.str, "shape": list(data.shape),
            "data": base64.b64encode(data.tobytes()).decode("ascii")}


def decode_batch(record: dict) -> np.ndarray:
    """The batch stored by :func:`encode_batch` in ``record``."""
    if "hits" in record:
        out = np.zeros(int(record["n"]), dtype=bool)
        out[np.asarray(record["hits"], dtype=np.int64)] = True
        return out
    raw = base64.b64decode(record["data"])
    return np.frombuffer(raw, dtype=np.dtype(record["dtype"])).reshape(record["shape"]).copy()


def read_lines(path: str | os.PathLike) -> tuple[list[dict], int]:
    """Complete JSON lines of ``path`` and the byte length they span.

    A last line without a trailing newline, or one that is not valid JSON,
    is a torn write and is left out (with anything after it).

    Returns
    -------
    (lines, size) : (list of dict, int)
    """
    data = Path(path).read_bytes()
    lines, size = [], 0
    for raw in data.splitlines(keepends=True):
        if not raw.endswith(b"\n"):
            break
        try:
            lines.append(json.loads(raw))
        except ValueError:
            break
        size += len(raw)
    return lines, size


class Checkpoint:
    """JSON-lines checkpoint of one run.

    Parameters
    ----------
    path : str or path-like
        The file.
    header : dict
        The run's parameters (method, scene/params dict, seed, batch_size,
        rel_precision, confidence, ...): JSON-friendly.
    version : str, optional
        Package version, stored beside the header and compared on resume.
    fingerprint : str, optional
        Hash of the code that computes a batch (the kernel), compared on
        resume.
    resume : bool
        False (default): start a new file (overwriting ``path``). True:
        ``path`` must exist; its header is checked and its batches become
        :attr:`records`, to be replayed.

    Attributes
    ----------
    records : list of dict
        Stored batches, index 0, 1, ... (empty for a new file).

    Raises
    ------
    ValueError
        On resume, if the file has no header, its header, version or
        fingerprint differs (the message names the field), or its batch
        indices are not 0, 1, 2, ... (duplicated or missing).
    FileNotFoundError
        On resume, if ``path`` does not exist.
    """

    def __init__(self, path: str | os.PathLike, header: dict, *, version: str | None = None,
                 fingerprint: str | None = None, resume: bool = False):
        self.path = Path(path)
        self.header = {"type": "header", "params": _jsonable(header), "version": version,
                       "fingerprint": fingerprint}
        self.records: list[dict] = []
        if resume:
            lines, size = read_lines(self.path)
            if not lines or lines[0].get("type") != "header":
                raise ValueError(f"checkpoint {self.path} has no header line; cannot resume")
            self._check_header(lines[0])
            self.records = lines[1:]
            for i, rec in enumerate(self.records):
                if rec.get("index") != i:
                    raise ValueError(f"checkpoint {self.path}: line {i + 2} has batch index "
                                     f"{rec.get('index')!r}, expected {i} (duplicated or missing batch)")
            self._file = open(self.path, "r+b")
            self._file.truncate(size)   # drop a torn last line before appending
            self._file.seek(size)
        else:
            self._file = open(self.path, "wb")
            self._write(self.header)

    def _check_header(self, stored: dict) -> None:
        if stored.get("fingerprint") != self.header["fingerprint"]:
            raise ValueError(
                f"checkpoint {self.path}: kernel fingerprint differs (stored "
                f"{stored.get('fingerprint')!r}, now {self.header['fingerprint']!r}): the physics code "
                "changed since the run started, so its batches cannot be continued")
        if stored.get("version") != self.header["version"]:
            raise ValueError(f"checkpoint {self.path}: version differs (stored {stored.get('version')!r}, "
                             f"now {self.header['version']!r})")
        old, new = stored.get("params", {}), self.header["params"]
        for key in sorted(set(old) | set(new)):
            if old.get(key, "<missing>") != new.get(key, "<missing>"):
                raise ValueError(f"checkpoint {self.path}: header field {key!r} differs (stored "
                                 f"{old.get(key, '<missing>')!r}, now {new.get(key, '<missing>')!r})")

    def _write(self, obj: dict) -> None:
        self._file.write(json.dumps(obj, separators=(",", ":")).encode() + b"\n")
        self._file.flush()
        os.fsync(self._file.fileno())

    def append(self, index: int, seed: Any, out: np.ndarray, counts: dict | None = None,
               seconds: float = 0.0) -> None:
        """Write the finished batch ``index`` (flushed and fsync'ed)."""
        out = np.asarray(out)
        rec = {"index": int(index), "seed": seed_json(seed), "n": int(out.shape[0]),
               "seconds": float(seconds), "counts": _jsonable(counts), **encode_batch(out)}
        self._write(rec)

    def close(self) -> None:
        """Close the file."""
        if not self._file.closed:
            self._file.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
