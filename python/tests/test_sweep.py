"""Disturbance campaigns from Python (issue #17): ``walker.sweep`` locally and on a real Dask
``LocalCluster`` of two worker processes gives the command line's table, row for row; pandas,
polars and DuckDB read the folder as one table; bad specs raise naming the key."""

import subprocess

import duckdb
import numpy as np
import pandas as pd
import polars as pl
import pytest
from distributed import Client, LocalCluster

import walker

# 3 steps keep it quick; two controllers make a categorical axis (one map each).
SPEC = {
    "base": "assets/scenarios/nominal.toml",
    "steps": 3,
    "push": {"step": 0, "duration_s": 0.2},
    "axis": [
        {"field": "push.force", "from": -60.0, "to": 60.0, "count": 7},
        {"field": "push.onset_phase", "values": [0.0, 0.5]},
        {"field": "controller", "values": ["ctpd-sat", "mpc-plus"]},
    ],
}
RUNS = 7 * 2 * 2


@pytest.fixture(scope="module")
def cli_table(tmp_path_factory, walker_bin):
    """The same sweep by ``walker sweep``, in 3 shards, read back by pandas."""
    import os

    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    folder = tmp_path_factory.mktemp("cli")
    spec = folder / "spec-in.toml"
    spec.write_text(walker._walker.sweep_toml(SPEC))
    subprocess.run(
        [walker_bin, "sweep", str(spec), "--out", str(folder / "out"), "--shards", "3"],
        check=True,
        cwd=root,
        capture_output=True,
    )
    return walker.read_sweep(folder / "out")


def test_the_local_run_is_the_command_line_table(tmp_path, cli_table):
    table = walker.sweep(SPEC, tmp_path / "out", shards=2)
    assert len(table) == RUNS
    assert list(table["run"]) == list(range(RUNS))
    pd.testing.assert_frame_equal(table, cli_table)
    summary = table.attrs["summary"]
    assert summary["runs"] == RUNS
    assert summary["walked"] == int((table["outcome"] == "walked").sum())
    assert set(summary["walked_by"]["controller"]) == {"ctpd-sat", "mpc-plus"}
    assert summary["figures"] == ["_map-ctpd-sat.png", "_map-mpc-plus.png", "_comparison.png"]
    for name in summary["figures"]:
        assert (tmp_path / "out" / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_dask_local_cluster_gives_the_same_table(tmp_path, cli_table):
    with (
        LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster,
        Client(cluster) as client,
    ):
        assert len(client.scheduler_info()["workers"]) == 2
        table = walker.sweep(SPEC, tmp_path / "dask", client=client, shards=5)
        # Every shard was a task on a worker; a rerun finds them all written and runs none.
        again = walker.sweep(SPEC, tmp_path / "dask", client=client, shards=5)
    pd.testing.assert_frame_equal(table, cli_table)
    pd.testing.assert_frame_equal(again, cli_table)
    assert len(list((tmp_path / "dask").glob("shard-*-of-00005.parquet"))) == 5


def test_pandas_pyarrow_polars_and_duckdb_read_the_folder_as_is(tmp_path):
    """The sweep folder, unmodified (its spec, summary, maps and a killed writer's hidden
    temporary file beside the shards), is one table for every dataset reader."""
    import pyarrow.dataset as ds

    out = tmp_path / "out"
    walker.sweep(SPEC, out, shards=4)
    (out / ".walker-0123456789abcdef0123456789abcdef.tmp").write_bytes(b"PAR1 half a shard")
    names = sorted(p.name for p in out.iterdir())
    assert names == [
        ".walker-0123456789abcdef0123456789abcdef.tmp",
        "_comparison.png",
        "_map-ctpd-sat.png",
        "_map-mpc-plus.png",
        "_spec.toml",
        "_summary.json",
        *[f"shard-{i:05}-of-00004.parquet" for i in range(4)],
    ]
    frame = walker.read_sweep(out)
    readers = {
        "pandas": pd.read_parquet(out).sort_values("run").reset_index(drop=True),
        "pyarrow": ds.dataset(out).to_table().to_pandas().sort_values("run").reset_index(drop=True),
        "polars": pl.scan_parquet(f"{out}/**/*.parquet").sort("run").collect().to_pandas(),
        "duckdb": duckdb.sql(f"SELECT * FROM read_parquet('{out}') ORDER BY run").df(),
    }
    # polars 2.2 expands a bare `DIR/**` to no file at all, even in a folder of the shards
    # alone (which it reads given the folder), so no layout of ours could serve `DIR/**`;
    # the glob `DIR/**/*.parquet` is what polars' own error message asks for.
    shards_only = tmp_path / "shards-only"
    shards_only.mkdir()
    for shard in out.glob("shard-*.parquet"):
        (shards_only / shard.name).write_bytes(shard.read_bytes())
    assert pl.scan_parquet(shards_only).collect().height == RUNS
    with pytest.raises(Exception, match="expanded paths were empty"):
        pl.scan_parquet(f"{shards_only}/**").collect()
    for name, table in readers.items():
        assert len(table) == RUNS, name
        assert list(table.columns) == list(frame.columns), name
        for col in ["run", "push.force", "push.onset_phase", "peak_torque_nm_1"]:
            np.testing.assert_array_equal(table[col].to_numpy(), frame[col].to_numpy(), err_msg=name)
        assert list(table["outcome"]) == list(frame["outcome"]), name
    # DuckDB answers the analyst's question straight from the folder.
    walked = duckdb.sql(
        f"SELECT controller, avg((outcome = 'walked')::INT) FROM read_parquet('{out}') "
        "GROUP BY controller ORDER BY controller"
    ).fetchall()
    summary = frame.attrs["summary"]["walked_by"]["controller"]
    assert [w[1] for w in walked] == pytest.approx([summary["ctpd-sat"], summary["mpc-plus"]])
    # The spec travels in every shard's metadata.
    import pyarrow.parquet as pq

    meta = pq.read_metadata(next(out.glob("shard-*.parquet"))).metadata
    assert b"walker.sweep.spec" in meta and b"push.onset_phase" in meta[b"walker.sweep.spec"]


@pytest.mark.parametrize(
    "change, message",
    [
        ({"axis": [{"field": "push.strength", "values": [1.0]}]}, "push.strength"),
        ({"axis": [{"field": "push.force", "from": 1.0, "to": 0.0, "count": 3}]}, "axis[0]"),
        ({"axis": [{"field": "push.force", "from": 0.0, "to": 1.0, "count": 0}]}, "count"),
        ({"axis": [{"field": "controller", "values": ["nope"]}]}, "nope"),
        ({"base": "missing.toml"}, "base"),
        ({"steps": -1}, "steps"),
    ],
)
def test_bad_specs_raise_naming_the_key(tmp_path, change, message):
    with pytest.raises(ValueError, match=message.replace("[", r"\[").replace("]", r"\]")):
        walker.sweep({**SPEC, **change}, tmp_path / "bad")
    assert not (tmp_path / "bad").exists()


def test_a_huge_sweep_needs_yes_and_a_bad_plot_axis_is_named(tmp_path):
    huge = {
        **SPEC,
        "axis": [
            {"field": "seed", "from": 0.0, "to": 1e5, "count": 100_001},
            {"field": "push.force", "from": -80.0, "to": 80.0, "count": 200},
        ],
    }
    with pytest.raises(ValueError, match="yes"):
        walker.sweep(huge, tmp_path / "huge")
    with pytest.raises(ValueError, match="torso_mass_scale"):
        walker.sweep(SPEC, tmp_path / "plot", plot="push.force,torso_mass_scale")
    with pytest.raises(TypeError, match="spec"):
        walker.sweep(42)
