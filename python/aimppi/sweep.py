"""Evaluation sweeps on Dask distributed (docs/python.md).

    python3 -m aimppi.sweep --out DIR [--scheduler tcp://HOST:PORT] [--workers N]
        [--grid NAME='--mppi.samples 512 --risk.sigma 0.5' ...] [--ship-model]
        [aimppi eval arguments: --set drawn --runs 100 --scenarios ... --methods ...]
    python3 -m aimppi.sweep --out DIR [--scheduler ...] gen-data --episodes N
        [--shard-size 100] [--seed S]

runs the tasks of `aimppi eval` (scenarios x methods x seeds, with the same
arguments) as Dask tasks, one episode each: by default on an embedded
LocalCluster with one single-threaded worker process per core, with
--scheduler on a running cluster. Every finished episode is appended to
OUT/runs.jsonl as the same record `aimppi eval` writes (episodes are
deterministic: the same seeds give the same metrics); the folder resumes
like an eval folder and gets the same tables.md and summary.json. Each
--grid point (a name and option flags added to the eval arguments) is an
eval folder of its own, OUT/NAME.

`gen-data` writes the training set of `aimppi gen-data` as shards, one task
each (gen_data below).

Faults: a worker that dies takes its running tasks with it; the scheduler
runs them again elsewhere, and a record is written only when a result
arrives, once per task, so nothing is lost or written twice. A task that
raises (or whose workers keep dying: the scheduler's allowed failures) is
recorded as failed with its error and the sweep goes on. As in an eval
folder, a failed record is final: remove its line from runs.jsonl to run
the task again.
"""
import argparse
import json
import os
import shlex
import sys
import time

from . import _core

_RUNS = {}      # per worker process: EvalRun by its arguments
_MODELS = {}    # per worker process: shipped model files by content hash


def _model_file(data):
    """A shipped model's bytes as a local file of the same name (so that the
    settings id, which names the model file and hashes its bytes, agrees)."""
    import hashlib
    import tempfile
    name, blob = data
    digest = hashlib.sha1(blob).hexdigest()
    if digest not in _MODELS:
        folder = tempfile.mkdtemp(prefix="aimppi-model-")
        path = os.path.join(folder, name)
        with open(path, "wb") as f:
            f.write(blob)
        _MODELS[digest] = path
    return _MODELS[digest]


def run_task(argv, index, model=None, settings_id=None):
    """One task on a worker: its runs.jsonl record (JSON text). With
    `settings_id` (the driver's), a worker whose evaluation differs (another
    model file or scenarios folder) raises instead of writing records the
    folder would drop."""
    argv = list(argv)
    if model is not None:
        argv += ["--model", _model_file(model)]
    key = tuple(argv)
    if key not in _RUNS:
        _RUNS[key] = _core.eval.EvalRun(argv)
    run = _RUNS[key]
    if settings_id is not None and run.settings_id != settings_id:
        raise RuntimeError(
            "the worker's evaluation settings differ from the driver's (settings id %s, not %s): "
            "another model file or scenarios folder on this worker (--ship-model sends the "
            "model)" % (run.settings_id, settings_id))
    return run.run(index)


class Progress:
    """One line on stderr: done/total, failures, elapsed and estimated time left."""

    def __init__(self, total, stream=sys.stderr):
        self.total, self.done, self.failed = total, 0, 0
        self.start = time.monotonic()
        self.stream = stream

    def step(self, failed):
        self.done += 1
        self.failed += failed
        elapsed = time.monotonic() - self.start
        left = elapsed / self.done * (self.total - self.done)
        self.stream.write("\r[%d/%d] %d failed, %.0f s elapsed, %.0f s left " % (
            self.done, self.total, self.failed, elapsed, left))
        if self.done == self.total:
            self.stream.write("\n")
        self.stream.flush()


def run_folder(client, argv, ship_model=False, task=run_task, on_record=None, stream=sys.stderr):
    """Runs the pending tasks of one eval folder (`argv`: aimppi eval's
    arguments, --out included) on the Dask `client`, appending records as
    they arrive; then writes the tables. Returns (tables, complete, failed)."""
    from distributed import as_completed
    run = _core.eval.EvalRun(argv)
    tasks = run.tasks
    pending = run.pending()
    records = os.path.join(run.out, "runs.jsonl")
    model = None
    if ship_model:
        with open(run.model_path, "rb") as f:
            model = client.scatter((os.path.basename(run.model_path), f.read()), broadcast=True)
    stream.write("aimppi.sweep: %s: %d runs, %d already done, %d to run\n" % (
        run.out, len(tasks), len(tasks) - len(pending), len(pending)))
    futures = {}
    for i in pending:
        key = "aimppi-%s-%s" % (run.settings_id, tasks[i]["key"])
        f = client.submit(task, list(argv), i, model, run.settings_id, key=key, pure=False)
        futures[f] = i
    progress = Progress(len(pending), stream)
    failed = 0
    with open(records, "a") as out:
        if out.tell() > 0:
            with open(records, "rb") as back:
                back.seek(-1, os.SEEK_END)
                if back.read(1) != b"\n":
                    out.write("\n")
        for f in as_completed(list(futures)):
            i = futures.pop(f)
            try:
                rec = f.result()
                bad = "error" in json.loads(rec)
            except Exception as e:  # the task raised, or its workers kept dying
                rec = run.failed_record(i, "%s: %s" % (type(e).__name__, e))
                bad = True
            out.write(rec + "\n")
            out.flush()
            failed += bad
            progress.step(bad)
            if on_record is not None:
                on_record(i, rec)
            f.release()
    tables, complete, _ = run.finish()
    return tables, complete, failed


def generate_shard(out_dir, episodes, first_index, seed):
    """One shard of a training set on a worker: its summary (dict)."""
    meta = json.loads(_core.sim.generate_dataset(out_dir, episodes, first_index, seed, 1))
    return dict(_shard_summary(meta), first_index=first_index,
                folder=os.path.basename(out_dir))


def _shard_summary(meta):
    """A shard's entry in shards.json, from its dataset.json."""
    return {k: meta[k] for k in ("episodes", "splits", "task_done", "collisions", "deadlocks",
                                 "steps", "episode_bytes") if k in meta}


def gen_data(client, out, episodes, shard_size, seed=1, stream=sys.stderr):
    """The training set of `aimppi gen-data --episodes N --seed S` as shards
    of `shard_size` episodes, one Dask task each, in OUT/shard_IIIIIII (the
    first episode's index): the same episode files as the unsharded set
    (aimppi.model's loaders read every .npz under OUT). Finished shards (with
    their dataset.json) are kept; OUT/shards.json lists them all. Returns
    {"failed", "kept", "ran"}: the shards that failed, were already there
    and were written now."""
    from distributed import as_completed
    os.makedirs(out, exist_ok=True)
    futures, done = {}, []
    for first in range(0, episodes, shard_size):
        n = min(shard_size, episodes - first)
        folder = os.path.join(out, "shard_%07d" % first)
        info = os.path.join(folder, "dataset.json")
        if os.path.isfile(info):
            with open(info) as f:
                meta = json.load(f)
            if (meta.get("episodes") == n and meta.get("seed") == seed
                    and meta.get("first_index", 0) == first):
                done.append(dict(_shard_summary(meta), first_index=first,
                                 folder=os.path.basename(folder)))
                continue
        f = client.submit(generate_shard, folder, n, first, seed,
                          key="aimppi-gen-%d-%d-%d" % (seed, first, n), pure=False)
        futures[f] = first
    kept = len(done)
    stream.write("aimppi.sweep gen-data: %d shards, %d already done, %d to run\n"
                 % (kept + len(futures), kept, len(futures)))
    progress = Progress(len(futures), stream)
    failed = 0
    for f in as_completed(list(futures)):
        first = futures.pop(f)
        try:
            done.append(f.result())
            progress.step(False)
        except Exception as e:
            stream.write("\nshard %d failed: %s: %s\n" % (first, type(e).__name__, e))
            failed += 1
            progress.step(True)
    done.sort(key=lambda d: d["first_index"])
    with open(os.path.join(out, "shards.json"), "w") as f:
        json.dump({"format": "aimppi-dataset-shards", "episodes": episodes, "seed": seed,
                   "shard_size": shard_size, "complete": failed == 0, "shards": done}, f, indent=2)
    return {"failed": failed, "kept": kept, "ran": len(done) - kept}


def _gen_data_main(argv, client_args):
    ap = argparse.ArgumentParser(prog="python3 -m aimppi.sweep gen-data",
                                 description="aimppi gen-data as shards on Dask")
    ap.add_argument("--out", required=True)
    ap.add_argument("--episodes", type=int, required=True)
    ap.add_argument("--shard-size", type=int, default=100)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args(argv)
    if a.episodes < 1 or a.shard_size < 1:
        ap.error("--episodes and --shard-size must be at least 1")
    client = make_client(*client_args)
    try:
        return 1 if gen_data(client, a.out, a.episodes, a.shard_size, a.seed)["failed"] else 0
    finally:
        _close(client, client_args[0])


def _close(client, scheduler):
    cluster = client.cluster if not scheduler else None
    client.close()
    if cluster is not None:
        cluster.close()


def make_client(scheduler=None, workers=None):
    """A Client of the cluster at `scheduler`, or of a new LocalCluster with
    `workers` single-threaded worker processes (default: one per core)."""
    from distributed import Client, LocalCluster
    if scheduler:
        return Client(scheduler)
    n = workers or os.cpu_count() or 1
    # The workers' statistical profiler wakes every 10 ms; with every core
    # running an episode it takes their time (measured: 2 workers on 2 cores,
    # 1.30x the wall time of aimppi eval --jobs 2 with it, 1.21x without;
    # docs/performance.md). Off unless the environment says otherwise.
    os.environ.setdefault("DASK_DISTRIBUTED__WORKER__PROFILE__ENABLED", "False")
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                           dashboard_address=None)
    return Client(cluster)


def main(argv=None):
    ap = argparse.ArgumentParser(
        prog="python3 -m aimppi.sweep", description=__doc__.split("\n")[0],
        epilog="Other arguments are aimppi eval's (aimppi eval --help).")
    ap.add_argument("--out", required=True, help="output folder (one eval folder per grid point)")
    ap.add_argument("--scheduler", default=None, help="tcp://HOST:PORT of a running scheduler")
    ap.add_argument("--workers", type=int, default=None,
                    help="LocalCluster worker processes (default: one per core)")
    ap.add_argument("--grid", action="append", default=[], metavar="NAME=FLAGS",
                    help="a grid point: its folder name and its option flags")
    ap.add_argument("--ship-model", action="store_true",
                    help="send the model file to the workers (for workers on other machines)")
    a, eval_args = ap.parse_known_args(argv)
    if eval_args[:1] == ["gen-data"]:
        return _gen_data_main(eval_args[1:] + ["--out", a.out], (a.scheduler, a.workers))
    points = []
    for g in a.grid:
        name, sep, flags = g.partition("=")
        if not sep or not name or os.sep in name:
            ap.error("--grid %r: must be NAME=FLAGS" % g)
        points.append((os.path.join(a.out, name), shlex.split(flags)))
    if not points:
        points = [(a.out, [])]
    if "--jobs" in eval_args:
        ap.error("--jobs is aimppi eval's; the sweep's parallelism is its workers")
    client = make_client(a.scheduler, a.workers)
    status = 0
    try:
        for out, flags in points:
            tables, complete, failed = run_folder(client, ["--out", out] + eval_args + flags,
                                                  ship_model=a.ship_model)
            sys.stdout.write(tables)
            if failed or not complete:
                status = 1
    except ValueError as e:
        sys.stderr.write("aimppi.sweep: %s\n" % e)
        status = 2
    finally:
        _close(client, a.scheduler)
    return status


if __name__ == "__main__":
    sys.exit(main())
