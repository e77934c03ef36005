"""The Dask scheduler's overhead per task, as aimppi.sweep uses it: N tasks
that do nothing, submitted one by one and collected with as_completed on a
LocalCluster of W single-threaded worker processes (docs/performance.md).

    PYTHONPATH=python:build/release/python /usr/bin/python3 bench/sweep_overhead.py \\
        [--tasks 2000] [--workers 2] [--reps 3]

Prints one JSON line: the median wall time per task in ms over the
repetitions (submission, scheduling, the round trip to a worker and the
result's return), and the cluster's start-up time.
"""
import argparse
import json
import statistics
import time

from aimppi import sweep


def nothing(i):
    return i


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--tasks", type=int, default=2000)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--reps", type=int, default=3)
    a = ap.parse_args()
    from distributed import as_completed
    t0 = time.perf_counter()
    client = sweep.make_client(workers=a.workers)
    client.wait_for_workers(a.workers)
    startup = time.perf_counter() - t0
    per_task = []
    for r in range(a.reps):
        t0 = time.perf_counter()
        futures = [client.submit(nothing, i, key="noop-%d-%d" % (r, i), pure=False)
                   for i in range(a.tasks)]
        for f in as_completed(futures):
            f.result()
        per_task.append((time.perf_counter() - t0) / a.tasks * 1e3)
    cluster = client.cluster
    client.close()
    cluster.close()
    print(json.dumps({"tasks": a.tasks, "workers": a.workers, "ms_per_task": per_task,
                      "ms_per_task_median": statistics.median(per_task),
                      "cluster_startup_s": round(startup, 2)}))


if __name__ == "__main__":
    main()
