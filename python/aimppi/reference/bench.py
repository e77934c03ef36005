"""C++ planner against the PyTorch reference cycle, on the benchmark workloads.

    /usr/bin/python3 -m aimppi.reference.bench [--workloads W-ref,W-large] [--threads 2]
        [--reps 3] [--cycles 10] [--warmup 3] [--exe build/release/apps/aimppi]
        [--quality-exe PATH] [--cpp-args=--fp32] [--torch-bf16] [--json]

(run from python/, or with PYTHONPATH=python). For each workload and
repetition it runs, alternately, `aimppi bench --workload W --cycles N
--warmup K --threads T --json` (a fresh process) and the same closed loop
with the PyTorch reference (torch.set_num_threads(T); a fresh planner, the
scene re-created from apps/workloads.cpp's recipe and advanced by the plan's
first control, restarted past x = 150 m, like the C++ bench). It prints the
median cycle time of both, their ratio, the stage medians and, as the
plan-quality check, the chosen plan's costs (tracking = tracking + speed +
effort + terminal terms, and risk) of each side, and how evenly k-means split
the samples (the largest cluster's share of the M samples, median over the
cycles).

The C++ side's chosen-plan costs and largest cluster share are the fields
`chosen_tracking_median`, `chosen_risk_median` and
`largest_cluster_share_median` of `aimppi bench --json` (median over the
repetitions). `--quality-exe PATH` (a program taking `aimppi bench`'s
arguments and printing those fields) is only consulted for an older
`aimppi bench` that lacks them.

The C++ side runs with its default precision (bf16 products where the CPU has
AVX512_BF16) unless `--cpp-args=--fp32`; the PyTorch side in float32 unless
`--torch-bf16` (the whole cycle under torch.autocast("cpu", bfloat16), what a
PyTorch user would try for bf16).

The PyTorch process runs with the environment python/aimppi/model/fastenv.py
sets up (glibc malloc thresholds, OpenBLAS for libblas) and without
OPENBLAS_CORETYPE / OPENBLAS_L2_SIZE (shared/reference/toolchain_notes.md:
they slow a current OpenBLAS); the C++ program gets the original environment.
"""
import argparse
import json
import os
import subprocess
import sys
import time

from aimppi import paths
from aimppi.model import fastenv


def _cpp_env():
    """The environment the process started with (before aimppi.model's
    fastenv changed it): the C++ program gets that one."""
    return dict(fastenv.ORIGINAL_ENV)


def _median(v):
    v = sorted(v)
    n = len(v)
    if n == 0:
        return float("nan")
    return v[n // 2] if n % 2 else 0.5 * (v[n // 2 - 1] + v[n // 2])


def run_cpp(exe, workload, cycles, warmup, threads, model, extra=()):
    cmd = [exe, "bench", "--workload", workload, "--cycles", str(cycles), "--warmup",
           str(warmup), "--threads", str(threads), "--json", *extra]
    if model:
        cmd += ["--model", model]
    out = subprocess.run(cmd, env=_cpp_env(), capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def run_torch(model, workload, cycles, warmup, bf16=False):
    import contextlib
    import torch
    from . import cycle, scene as sc
    overrides, scene = sc.make_workload(workload)
    planner = cycle.ReferencePlanner(cycle.options_for(overrides), model=model)
    times, stages, tracking, risk, share = [], [], [], [], []
    for c in range(warmup + cycles):
        ctx = (torch.autocast("cpu", dtype=torch.bfloat16) if bf16
               else contextlib.nullcontext())
        t0 = time.perf_counter()
        with ctx:
            plan = planner.plan(scene)
        dt = 1e3 * (time.perf_counter() - t0)
        if c >= warmup:
            times.append(dt)
            stages.append(plan["times_ms"])
            ch = plan["chosen"]
            tracking.append(ch["tracking"] + ch["speed"] + ch["effort"] + ch["terminal"])
            risk.append(ch["risk"])
            share.append(max(plan["cluster_sizes"]) / float(sum(plan["cluster_sizes"])))
        sc.advance_workload(scene, plan["controls"][0])
        scene = sc.closed_loop_reset(scene, workload)
    return {"median_ms": _median(times), "cycle_ms": times,
            "stage_median_ms": {k: _median([s[k] for s in stages])
                                for k in ("prepare", "rollout", "cluster", "predict", "risk",
                                          "update")},
            "chosen_tracking": tracking, "chosen_risk": risk,
            "chosen_tracking_median": _median(tracking), "chosen_risk_median": _median(risk),
            "largest_cluster_share": share,
            "largest_cluster_share_median": _median(share),
            "clusters_sizes_last": plan["cluster_sizes"]}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--workloads", default="W-ref,W-large")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--cycles", type=int, default=10)
    ap.add_argument("--warmup", type=int, default=3)
    ap.add_argument("--exe", default=paths.default_exe())
    ap.add_argument("--quality-exe", default=None,
                    help="only for an aimppi bench whose JSON lacks the chosen-plan fields")
    ap.add_argument("--model", default=paths.default_model())
    ap.add_argument("--cpp-args", default="",
                    help="extra arguments of aimppi bench, e.g. '--fp32'")
    ap.add_argument("--torch-bf16", action="store_true",
                    help="run the PyTorch cycle under torch.autocast('cpu', bfloat16)")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)

    import torch
    from . import cycle
    torch.set_num_threads(a.threads)
    model = cycle.load_model(a.model)
    result = {"threads": a.threads, "reps": a.reps, "cycles": a.cycles, "warmup": a.warmup,
              "cpp_args": a.cpp_args, "torch_bf16": a.torch_bf16,
              "torch": torch.__version__, "torch_threads": torch.get_num_threads(),
              "loadavg_start": list(os.getloadavg()), "workloads": {}}
    for w in a.workloads.split(","):
        cpp, ref = [], []
        for r in range(a.reps):
            order = ("cpp", "torch") if r % 2 == 0 else ("torch", "cpp")
            for side in order:
                if side == "cpp":
                    cpp.append(run_cpp(a.exe, w, a.cycles, a.warmup, a.threads, a.model,
                                       a.cpp_args.split()))
                else:
                    ref.append(run_torch(model, w, a.cycles, a.warmup, a.torch_bf16))
                if not a.json:
                    last = cpp[-1] if side == "cpp" else ref[-1]
                    print("  %-7s rep %d %-5s median %.1f ms" % (w, r, side, last["median_ms"]),
                          file=sys.stderr)
        keys = ("chosen_tracking_median", "chosen_risk_median", "largest_cluster_share_median")
        quality = None
        if a.quality_exe and not all(k in c for c in cpp for k in keys[:2]):
            quality = run_cpp(a.quality_exe, w, a.cycles, a.warmup, a.threads, a.model)
        cpp_med = _median([c["median_ms"] for c in cpp])
        ref_med = _median([c["median_ms"] for c in ref])
        ref_pooled = _median([t for c in ref for t in c["cycle_ms"]])
        q_cpp, q_reps = {}, {}
        for k in keys:
            vals = [c[k] for c in cpp if k in c]
            if not vals and quality and k in quality:
                vals = [quality[k]]
            if vals:
                q_cpp[k] = _median(vals)
                q_reps[k] = vals
        tr = [t for c in ref for t in c["chosen_tracking"]]
        rk = [t for c in ref for t in c["chosen_risk"]]
        result["workloads"][w] = {
            "cpp_median_ms": cpp_med, "torch_median_ms": ref_med,
            "torch_pooled_median_ms": ref_pooled, "ratio_torch_over_cpp": ref_med / cpp_med,
            "cpp_rep_medians_ms": [c["median_ms"] for c in cpp],
            "torch_rep_medians_ms": [c["median_ms"] for c in ref],
            "cpp_stage_median_ms": cpp[-1].get("stage_median_ms"),
            "torch_stage_median_ms": {k: _median([c["stage_median_ms"][k] for c in ref])
                                      for k in ref[0]["stage_median_ms"]},
            "cpp_kernel_isa": cpp[-1].get("kernel_isa"),
            "cpp_precision": cpp[-1].get("precision"),
            "cpp_bf16_active": cpp[-1].get("bf16_active"),
            "quality": {
                "torch_chosen_tracking_median": _median(tr),
                "torch_chosen_risk_median": _median(rk),
                "torch_chosen_tracking_range": [min(tr), max(tr)],
                "torch_chosen_risk_range": [min(rk), max(rk)],
                "torch_largest_cluster_share_median":
                    _median([t for c in ref for t in c["largest_cluster_share"]]),
                "cpp_largest_cluster_share_median": q_cpp.get("largest_cluster_share_median"),
                "cpp_rep_chosen_tracking_medians": q_reps.get("chosen_tracking_median"),
                "cpp_rep_chosen_risk_medians": q_reps.get("chosen_risk_median"),
                "cpp_chosen_tracking_median": q_cpp.get("chosen_tracking_median"),
                "cpp_chosen_risk_median": q_cpp.get("chosen_risk_median"),
                "cpp_chosen_tracking_range": ([min(quality["chosen_tracking"]),
                                               max(quality["chosen_tracking"])]
                                              if quality and "chosen_tracking" in quality
                                              else None),
                "cpp_chosen_risk_range": ([min(quality["chosen_risk"]), max(quality["chosen_risk"])]
                                          if quality and "chosen_risk" in quality else None),
                "cpp_source": ("--quality-exe" if quality else
                               ("aimppi bench --json" if q_cpp else
                                "not reported: aimppi bench --json has no chosen-plan cost")),
            },
        }
    result["loadavg_end"] = list(os.getloadavg())
    if a.json:
        print(json.dumps(result))
        return 0
    print("threads %d, %d reps x %d cycles (+%d warm-up), C++ args '%s', PyTorch %s, "
          "load average %s -> %s"
          % (a.threads, a.reps, a.cycles, a.warmup, a.cpp_args,
             "bf16 autocast" if a.torch_bf16 else "float32",
             " ".join("%.2f" % x for x in result["loadavg_start"]),
             " ".join("%.2f" % x for x in result["loadavg_end"])))
    for w, r in result["workloads"].items():
        q = r["quality"]
        print("%-8s C++ %.1f ms (%s)   PyTorch %.1f ms   ratio %.1f x" %
              (w, r["cpp_median_ms"],
               "bf16 products" if r["cpp_bf16_active"] else "float32",
               r["torch_median_ms"], r["ratio_torch_over_cpp"]))
        print("         stages C++   %s" % {k: round(v, 1) for k, v in
                                           (r["cpp_stage_median_ms"] or {}).items()})
        print("         stages torch %s" % {k: round(v, 1) for k, v in
                                           r["torch_stage_median_ms"].items()})
        fmt = lambda v: "n/a" if v is None else "%.1f" % v
        print("         chosen plan: tracking C++ %s / torch %s, risk C++ %s / torch %s (%s)" %
              (fmt(q["cpp_chosen_tracking_median"]), fmt(q["torch_chosen_tracking_median"]),
               fmt(q["cpp_chosen_risk_median"]), fmt(q["torch_chosen_risk_median"]),
               q["cpp_source"]))
        pct = lambda v: "n/a" if v is None else "%.0f %%" % (100.0 * v)
        print("         largest cluster share: C++ %s / torch %s" %
              (pct(q["cpp_largest_cluster_share_median"]),
               pct(q["torch_largest_cluster_share_median"])))
    return 0


if __name__ == "__main__":
    sys.exit(main())
