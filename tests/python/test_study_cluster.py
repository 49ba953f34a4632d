"""Studies on a Dask cluster: a LocalCluster of 2 worker processes, one of them killed while
it runs a study's run; the study completes with every run once in the catalogue and the same
rows as a local run."""

import asyncio
import json
import os

import pytest

import servohex as sx
from servohex import study
from servohex.study import Catalogue

distributed = pytest.importorskip("distributed")

SPEC = {
    "base": "hahn-map",
    "signal": "circle",
    "t_end": 1.5,  # long enough that a worker is still running a run when the first ones are back
    "metrics": ["q_x", "q_xdd", "max:force"],
    "factors": [{"key": "controller", "levels": ["PD", "MS", "CF-RM"]}, {"key": "payload.mass", "levels": [10.0, 20.0, 30.0, 40.0]}],
}
# what differs between two executions of the same run: where and when it ran, CPU time
MACHINE = {"started", "finished", "worker", "run_time", "cpu_median_us", "cpu_p99_us"}


def rows_of(folder):
    return [{k: v for k, v in r.items() if k not in MACHINE} for r in Catalogue(folder).rows()]


def test_a_worker_killed_mid_study_loses_no_run_and_repeats_none(tmp_path):
    local = study.run(SPEC, tmp_path / "local")
    assert local.complete and local.planned == 12
    note = tmp_path / "victim.json"
    chosen = []
    with (
        distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster,
        distributed.Client(cluster) as client,
    ):

        async def die_running(dask_worker):
            # on the worker's event loop, with no await between the two: the runs it is executing
            # are noted and the process ends, so none of them can come back from it
            while not dask_worker.state.executing:  # between two runs: wait for the next
                await asyncio.sleep(0.01)
            running = [str(ts.key) for ts in dask_worker.state.executing]
            note.write_text(json.dumps({"pid": os.getpid(), "running": running}))
            os._exit(1)

        def kill_one_busy_worker(progress):
            # after the first finished runs, end a worker process that is running a run
            if chosen or progress.done < 2:
                return
            busy = [w for w, keys in client.processing().items() if keys]
            if busy:
                chosen.append(min(busy))
                client.run(die_running, workers=chosen, wait=False)

        s = study.run(SPEC, tmp_path / "dask", cluster=client, progress=kill_one_busy_worker)
    killed = json.loads(note.read_text())
    assert killed["running"], "the victim ran no run when it was killed"
    assert s.complete and not s.lost and s.ran == 12
    rows = Catalogue(tmp_path / "dask").rows()
    ids = [r["run_id"] for r in rows]
    assert len(ids) == len(set(ids)) == 12
    assert sorted(ids) == sorted(r["run_id"] for r in Catalogue(tmp_path / "local").rows())
    # the runs the victim was executing were finished by another process
    lost = [r for r in rows if any(r["run_id"] in key for key in killed["running"])]
    assert lost and all(r["worker"] != f"{r['worker'].split(':')[0]}:{killed['pid']}" for r in lost)
    assert rows_of(tmp_path / "dask") == rows_of(tmp_path / "local")


def test_an_interrupted_cluster_study_resumes_with_only_the_missing_runs(tmp_path):
    # a LocalCluster the study starts and stops itself, then a scheduler reached by its address
    first = study.run(SPEC, tmp_path / "s", cluster="local:2")
    rows = Catalogue(tmp_path / "s").rows()
    for r in rows[5:8]:
        (tmp_path / "s" / "catalogue" / f"{r['run_id']}.parquet").unlink()
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=True, dashboard_address=None) as cluster:
        assert cluster.scheduler_address.startswith("tcp://")
        with study.Dask(cluster.scheduler_address) as remote:
            assert remote.parallelism == 2
            again = study.run(SPEC, tmp_path / "s", cluster=remote)
    assert (first.ran, again.ran, again.loaded) == (12, 3, 9)
    assert rows_of(tmp_path / "s") == [{k: v for k, v in r.items() if k not in MACHINE} for r in rows]


def test_a_bad_cluster_address_is_one_clear_error():
    with pytest.raises(sx.ArgumentError, match="expected local, local:N or tcp://HOST:PORT"):
        study.Dask("udp://nowhere")
    with pytest.raises(sx.ArgumentError, match="local:N with N workers"):
        study.Dask("local:zero")
