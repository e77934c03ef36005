"""pytest tests of aimppi.sweep on a LocalCluster of two worker processes on
the loopback interface: the records equal `aimppi eval`'s, a worker killed
mid-sweep loses and duplicates nothing, a raising task is recorded as
failed and the sweep goes on, and a second run resumes the folder."""
import json
import os
import signal
import subprocess

import pytest

distributed = pytest.importorskip("distributed")

from aimppi import sweep  # noqa: E402

EXE = os.environ.get("AIMPPI_EXE", "")
pytestmark = pytest.mark.skipif(not (EXE and os.path.isfile(EXE)), reason="AIMPPI_EXE is not set")

EVAL = ["--scenarios", "onramp-merge,left-turn", "--methods", "b3,ours", "--runs", "3",
        "--samples", "128", "--clusters", "2", "--rollouts", "4", "--no-shadow", "--no-logs"]


@pytest.fixture(scope="module")
def client():
    c = sweep.make_client(workers=2)
    yield c
    cluster = c.cluster
    c.close()
    cluster.close()


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("eval")
    r = subprocess.run([EXE, "eval", "--out", str(out), "--jobs", "2"] + EVAL,
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    return records(out)


def records(folder):
    with open(os.path.join(folder, "runs.jsonl")) as f:
        return [json.loads(line) for line in f if line.strip()]


def by_key(recs):
    return {(r["scenario"], r["method"], r["seed"]): r for r in recs}


def test_killed_worker_loses_and_duplicates_nothing(client, reference, tmp_path):
    killed = []

    def kill_one(index, rec):
        if not killed:
            pids = client.run(os.getpid)
            pid = sorted(pids.values())[0]
            os.kill(pid, signal.SIGKILL)
            killed.append(pid)

    tables, complete, failed = sweep.run_folder(client, ["--out", str(tmp_path)] + EVAL,
                                                on_record=kill_one)
    assert killed and complete and failed == 0
    recs = records(tmp_path)
    keys = [(r["scenario"], r["method"], r["seed"]) for r in recs]
    assert len(keys) == len(set(keys)) == len(reference)
    ref = by_key(reference)
    for k, r in by_key(recs).items():
        assert r["metrics"] == ref[k]["metrics"], k
        assert r["settings_id"] == ref[k]["settings_id"]
    with open(os.path.join(tmp_path, "tables.md")) as f:
        assert "| b3 |" in f.read()


def test_raising_task_is_recorded_and_resumed(client, reference, tmp_path):
    from sweep_helpers import failing_task
    argv = ["--out", str(tmp_path)] + EVAL
    _, complete, failed = sweep.run_folder(client, argv, task=failing_task)
    assert failed == 1 and not complete
    recs = records(tmp_path)
    errors = [r for r in recs if "error" in r]
    assert len(recs) == len(reference) and len(errors) == 1
    assert "planted failure of task 1" in errors[0]["error"]
    # As in an eval folder, the failed record is final; without its line
    # the next run runs that task alone and completes the folder.
    with open(os.path.join(tmp_path, "runs.jsonl"), "w") as f:
        f.writelines(json.dumps(r) + "\n" for r in recs if "error" not in r)
    _, complete, failed = sweep.run_folder(client, argv)
    assert complete and failed == 0
    assert by_key(records(tmp_path)).keys() == by_key(reference).keys()
    assert len(records(tmp_path)) == len(reference)


def test_worker_with_other_settings_raises(tmp_path):
    argv = ["--out", str(tmp_path)] + EVAL
    with pytest.raises(RuntimeError, match="settings differ"):
        sweep.run_task(argv, 0, None, "0123456789abcdef")


def test_ship_model(client, reference, tmp_path):
    _, complete, failed = sweep.run_folder(
        client, ["--out", str(tmp_path), "--scenarios", "onramp-merge"] + EVAL[2:],
        ship_model=True)
    assert complete and failed == 0
    ref = by_key(reference)
    for k, r in by_key(records(tmp_path)).items():
        assert r["metrics"] == ref[k]["metrics"]


def test_gen_data_shards_equal_the_whole_set(client, tmp_path):
    whole, sharded = tmp_path / "whole", tmp_path / "sharded"
    r = subprocess.run([EXE, "gen-data", "--out", str(whole), "--episodes", "7", "--seed", "5",
                        "--threads", "1", "--quiet"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert sweep.gen_data(client, str(sharded), 7, 3, seed=5) == {"failed": 0, "kept": 0, "ran": 3}
    a = {p.relative_to(whole): p.read_bytes() for p in whole.glob("*/*.npz")}
    b = {p.relative_to(p.parents[2]).relative_to(p.relative_to(p.parents[2]).parts[0]): p.read_bytes()
         for p in sharded.glob("shard_*/*/*.npz")}
    assert len(a) == 7 and a == b
    with open(sharded / "shards.json") as f:
        shards = json.load(f)
    assert shards["complete"] and [s["first_index"] for s in shards["shards"]] == [0, 3, 6]
    assert shards["shards"][1]["episodes"] == 3 and "splits" in shards["shards"][1]
    # A second run keeps the finished shards; one removed is written again.
    os.remove(sharded / "shard_0000003" / "dataset.json")
    assert sweep.gen_data(client, str(sharded), 7, 3, seed=5) == {"failed": 0, "kept": 2, "ran": 1}
    with open(sharded / "shards.json") as f:
        assert json.load(f)["shards"] == shards["shards"]


def test_a_running_scheduler(reference, tmp_path):
    """The documented cluster mode: dask-scheduler, a dask-worker, and the
    sweep's command with --scheduler and --ship-model."""
    import sys
    import time
    sched_file = tmp_path / "scheduler.json"
    procs = [subprocess.Popen(["dask-scheduler", "--host", "127.0.0.1", "--port", "0",
                               "--no-dashboard", "--scheduler-file", str(sched_file)],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        for _ in range(300):
            if sched_file.exists() and sched_file.stat().st_size > 0:
                break
            time.sleep(0.1)
        address = json.loads(sched_file.read_text())["address"]
        procs.append(subprocess.Popen(["dask-worker", address, "--nthreads", "1", "--nworkers", "1",
                                       "--no-dashboard", "--host", "127.0.0.1"],
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        out = tmp_path / "out"
        r = subprocess.run([sys.executable, "-m", "aimppi.sweep", "--out", str(out), "--scheduler",
                            address, "--ship-model", "--scenarios", "left-turn"] + EVAL[2:],
                           capture_output=True, text=True, timeout=600)
        assert r.returncode == 0, r.stderr
        ref = by_key(reference)
        recs = records(out)
        assert len(recs) == 6
        for k, rec in by_key(recs).items():
            assert rec["metrics"] == ref[k]["metrics"], k
    finally:
        for p in reversed(procs):
            p.terminate()
            p.wait(timeout=30)
