"""mpmplan.dataset against `mpm dataset`: the local run writes the CLI's file byte for byte, a
Dask LocalCluster of two worker processes gives the same records, and the reader's errors."""
import json
import os
import pathlib

import numpy as np
import pytest

import mpmplan

COUNT, SEED, N = 6, 11, 10


@pytest.fixture(scope="module")
def cli_file(cli, tmp_path_factory):
    path = tmp_path_factory.mktemp("dataset") / "cli.jsonl"
    rc, out, err = cli("dataset", "--count", COUNT, "--seed", SEED, "--N", N, "--out", path, "--json")
    assert rc == 0, err
    assert json.loads(out)["records"] == COUNT
    return path


@pytest.fixture(scope="module")
def local():
    return mpmplan.dataset(COUNT, SEED, N=N, threads=2)


def test_local_run_writes_the_cli_file(local, cli_file, tmp_path):
    assert len(local) == COUNT
    assert [r.index for r in local] == list(range(COUNT))  # (RecordList.index is Sequence.index)
    path = tmp_path / "py.jsonl"
    local.write(path)
    assert path.read_bytes() == cli_file.read_bytes()
    assert local.header["format"] == "mpmplan-dataset"
    assert local.header["robot_digest"] == json.loads(cli_file.read_text().splitlines()[0])["robot_digest"]
    back = mpmplan.read_dataset(cli_file)
    assert back.lines == local.lines
    assert sum(local.statuses().values()) == COUNT


def test_records_are_plan_results(local):
    lo = np.array(local.header["options"]["sample_min"])
    hi = np.array(local.header["options"]["sample_max"])
    for r in local:
        assert np.all(r.start >= lo) and np.all(r.start <= hi)
        if r.status == "converged":
            q = r.result.knots.q
            assert q.shape == (N + 1, 5)
            np.testing.assert_allclose(q[0], r.start, atol=1e-12)
            np.testing.assert_allclose(q[-1], r.goal, atol=1e-5)
            assert r.result.solve_time_ms == 0


def test_dask_local_cluster_gives_the_same_records(local, tmp_path):
    from dask.distributed import Client, LocalCluster

    # The worker processes must import the same build's package: they inherit os.environ.
    package_dir = str(pathlib.Path(mpmplan.__file__).resolve().parents[1])
    paths = os.environ.get("PYTHONPATH", "")
    if package_dir not in paths.split(os.pathsep):
        os.environ["PYTHONPATH"] = package_dir + (os.pathsep + paths if paths else "")
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        # robot as a Model: it travels to the workers as YAML and must keep its digest.
        ds = mpmplan.dataset(COUNT, SEED, N=N, client=client, chunk=2, robot=mpmplan.default_model())
        who = client.run(lambda: os.getpid())
    assert len(who) == 2 and len(set(who.values())) == 2
    assert ds.lines == local.lines
    assert [r.to_dict() for r in ds] == [r.to_dict() for r in local]
    path = tmp_path / "dask.jsonl"
    ds.write(path)
    assert path.read_text() == local.text()


def test_shards_concatenate_to_the_whole(local):
    parts = [mpmplan.dataset(COUNT, SEED, N=N, shard=(k, 3), threads=1) for k in range(3)]
    lines = sorted((json.loads(l)["index"], l) for p in parts for l in p.lines[1:])
    assert [l for _, l in lines] == local.lines[1:]


def test_bad_input_and_damaged_files(cli_file, tmp_path):
    with pytest.raises(mpmplan.InputError, match="count"):
        mpmplan.dataset(0, SEED, N=N)
    with pytest.raises(mpmplan.InputError, match="shard"):
        mpmplan.dataset(4, SEED, N=N, shard=(2, 2))
    with pytest.raises(mpmplan.InputError, match="weights"):
        mpmplan.dataset(4, SEED, N=N, weights="fast")
    cut = tmp_path / "cut.jsonl"
    text = cli_file.read_text()
    cut.write_text(text[:-25])
    with pytest.raises(mpmplan.InputError, match=f"{cut}:{COUNT + 1}"):
        mpmplan.read_dataset(cut)
