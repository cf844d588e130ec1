"""Disturbance campaigns from Python: :func:`sweep` runs a sweep spec (``walker sweep``'s
TOML, ``docs/sweeps.md``) here on all cores, or maps its shards onto a Dask cluster, and
returns the table as a pandas DataFrame.

With a Dask ``client``, each shard is one task: the worker runs it with the compiled library
(``walker`` must be importable there, as it is on a ``LocalCluster``) and returns its Parquet
bytes, which this process checks and writes into ``out``. No shared file system is needed.
A shard's rows depend on its run indices alone, so the table equals the local run's whatever
the cluster, the worker count or the order in which tasks finish. Paths in a spec file
(``base``, gait files) resolve from the file's folder, and in a dict or TOML text from this
process's current directory, as for the command line; the text sent to the workers carries
that folder (``paths_from``), so a worker's current directory does not matter.
"""

from __future__ import annotations

import glob
import os
import tempfile
from typing import Any

from . import _walker

__all__ = ["read_sweep", "sweep"]


def _spec_text(spec: Any) -> str:
    """The spec's TOML text. An ``os.PathLike`` is a path; a ``str`` is a path when it names
    a file, TOML text when it holds a line break or an ``=`` and does not end in ``.toml``
    (``"runs = 3"``), and a path otherwise (``"run=1/spec.toml"``)."""
    if isinstance(spec, dict):
        return _walker.sweep_toml(spec)
    if isinstance(spec, str) and not os.path.isfile(spec):
        inline = "\n" in spec or ("=" in spec and not spec.rstrip().endswith(".toml"))
        if inline:
            return _walker.sweep_anchor(spec)  # TOML text: checked, paths from the current directory
    if isinstance(spec, (str, os.PathLike)):
        path = os.fspath(spec)
        if isinstance(path, bytes):
            path = os.fsdecode(path)
        try:
            with open(path, encoding="utf-8") as f:
                text = f.read()
        except OSError as e:
            raise ValueError(f"{path}: cannot read the sweep spec ({e.strerror})") from None
        return _walker.sweep_anchor(text, path)  # paths from the file's folder
    raise TypeError(f"spec: a path, TOML text or a dict, not a {type(spec).__name__}")


def _plot(plot: Any) -> tuple[str, str] | None:
    if plot is None:
        return None
    if isinstance(plot, str):
        plot = plot.split(",")
    items = list(plot)
    if len(items) != 2 or not all(isinstance(p, str) for p in items):
        raise ValueError(f"plot: two axis names, X,Y (got {plot!r})")
    return (items[0], items[1])


def _run_shard(i: int, text: str, n: int) -> tuple[int, bytes]:
    """One Dask task: shard ``i`` of ``n`` as Parquet bytes."""
    return i, _walker.sweep_shard(text, i, n)


def read_sweep(out: str | os.PathLike[str]) -> Any:
    """The table of a finished sweep folder as a pandas DataFrame in run order (its summary in
    ``.attrs["summary"]``). The folder is a Parquet dataset as is: every side file's name
    starts with ``_`` (``_spec.toml``, ``_summary.json``, ``_map-*.png``) and every temporary
    file's with ``.``, so ``pandas.read_parquet(DIR)``, ``pyarrow.dataset.dataset(DIR)`` and
    DuckDB's ``read_parquet('DIR')`` read it directly, and polars reads
    ``pl.scan_parquet("DIR/**/*.parquet")``. This adds the run order and the summary."""
    import json

    import pandas as pd

    out = os.fspath(out)
    files = sorted(glob.glob(os.path.join(glob.escape(out), "shard-*.parquet")))
    if not files:
        raise ValueError(f"{out}: holds no Parquet shards")
    table = pd.read_parquet(files).sort_values("run", kind="stable").reset_index(drop=True)
    summary = os.path.join(out, "_summary.json")
    if os.path.exists(summary):
        with open(summary, encoding="utf-8") as f:
            table.attrs["summary"] = json.load(f)
    table.attrs["out"] = out
    return table


def sweep(
    spec: Any,
    out: str | os.PathLike[str] | None = None,
    *,
    client: Any = None,
    shards: int | None = None,
    yes: bool = False,
    plot: Any = None,
) -> Any:
    """Runs the sweep ``spec`` (a spec file's path, its TOML text, or the same as a dict) into
    the folder ``out`` (a new temporary folder if ``None``) and returns its table.

    - ``client``: a ``dask.distributed.Client``; the shards become tasks on its cluster.
      Without one, the sweep runs in this process on all cores, as ``walker sweep`` does.
    - ``shards``: the shard count (default one per 2048 runs); a rerun into the same ``out``
      skips the shards already there.
    - ``yes``: confirms a sweep of more than 10^7 runs. ``plot``: the maps' two axes, X,Y.

    Returns a pandas DataFrame, one row per run in run order, with the summary (``runs``,
    ``walked``, the fraction walked per controller, the maps written) in
    ``.attrs["summary"]``.
    """
    text = _spec_text(spec)
    _, n = _walker.sweep_plan(text, shards, yes)
    plot = _plot(plot)
    out = tempfile.mkdtemp(prefix="walker-sweep-") if out is None else os.fspath(out)
    if client is None:
        _walker.sweep_local(text, out, shards=n, yes=yes, plot=plot)
        return read_sweep(out)
    from distributed import as_completed

    pending = _walker.sweep_prepare(text, out, n)
    futures = client.map(_run_shard, pending, text=text, n=n, pure=False)
    try:
        for future in as_completed(futures):
            i, data = future.result()
            _walker.sweep_store(text, out, i, n, data)
    finally:
        for f in futures:
            f.cancel()
    _walker.sweep_merge(out, plot)
    return read_sweep(out)
