"""Scaling curves of the interaction-aware planning cycle (aimppi bench).

    /usr/bin/python3 -m aimppi.tools.plot_scaling [--exe build/release/apps/aimppi]
        [--out-dir docs/figures/scaling] [--cycles 20] [--warmup 3] [--quick]
        [--bench-args=--fp32]

(run from python/, or with PYTHONPATH=python). Around the W-ref workload
(M = 1024 samples, C = 8 clusters, B = 16 rollouts, 8 agents, 2 threads) it
sweeps one variable at a time with `aimppi bench --workload W-ref --json`
(one fresh process per point):

  samples   M = 256 .. 8192
  clusters  C x B = (2, 8), (4, 8), (4, 16), (8, 16), (8, 32), (16, 32)
  agents    N = 1 .. 32 (bench --agents: all N predicted)
  threads   1, 2

For each point it records the median and 99th-percentile cycle time, the
stage medians, the predictor's counted FLOPs and the machine's one-core
matrix-product rate measured in the same run (gemm_gflops_per_s_one_core),
and the counted-FLOP floor = predictor_flops / (gemm rate x threads): the
time the predictor's counted matrix work alone would take at the measured
product rate on every thread. Only the predictor's FLOPs are counted (not
the rollout, k-means, risk or update work), so the floor is a lower bound
of the cycle, not a model of it. With bf16 products the same FLOPs are
also put at the bf16 kernel's one-core rate x threads (floor_bf16_ms) and
at its rate measured on all threads at once (floor_bf16_all_threads_ms,
drawn in the threads panel), which on a shared host can be below
threads x one core.

It writes scaling.png (one panel per sweep: measured median, p99 and the
floor against the swept variable) and scaling.json (every point's numbers,
a least-squares line median = a + b x per sweep of 3 or more points with
its R^2 and the slope of log median against log x, and the load average
before and after) into --out-dir. --quick runs a few cheap points
(for a smoke test); --replot FILE.json only redraws the PNG beside it.
"""
import argparse
import json
import math
import os
import subprocess
import sys
import time

from aimppi import paths

BASE = {"samples": 1024, "clusters": 8, "rollouts": 16, "agents": 8, "threads": 2}
QUICK_BASE = {"samples": 256, "clusters": 2, "rollouts": 8, "agents": 2, "threads": 1}

SWEEPS = {
    "samples": {"label": "samples M", "log2": True,
                "points": [{"samples": m} for m in (256, 512, 1024, 2048, 4096, 8192)]},
    "clusters": {"label": "clusters x rollouts C x B", "log2": True,
                 "points": [{"clusters": c, "rollouts": b}
                            for c, b in ((2, 8), (4, 8), (4, 16), (8, 16), (8, 32), (16, 32))]},
    "agents": {"label": "agents N (all predicted)", "log2": False,
               "points": [{"agents": n} for n in (1, 2, 4, 8, 12, 16, 24, 32)]},
    "threads": {"label": "threads", "log2": False,
                "points": [{"threads": t} for t in (1, 2)]},
}
QUICK_POINTS = {
    "samples": [{"samples": m} for m in (128, 256)],
    "clusters": [{"clusters": c, "rollouts": b} for c, b in ((1, 4), (2, 8))],
    "agents": [{"agents": n} for n in (1, 2)],
    "threads": [{"threads": t} for t in (1, 2)],
}


def default_exe():
    return paths.default_exe()


def x_of(sweep, p):
    if sweep == "clusters":
        return p["clusters"] * p["rollouts"]
    return p[sweep]


def run_point(exe, p, cycles, warmup, extra=()):
    cmd = [exe, "bench", "--workload", "W-ref", "--json", "--cycles", str(cycles),
           "--warmup", str(warmup), "--samples", str(p["samples"]),
           "--clusters", str(p["clusters"]), "--rollouts", str(p["rollouts"]),
           "--agents", str(p["agents"]), "--threads", str(p["threads"]), *extra]
    t0 = time.time()
    out = subprocess.run(cmd, capture_output=True, text=True)
    if out.returncode != 0:
        raise RuntimeError("%s failed (%d): %s" % (" ".join(cmd), out.returncode,
                                                   out.stderr.strip()))
    j = json.loads(out.stdout.strip().splitlines()[-1])
    gemm = float(j["gemm_gflops_per_s_one_core"])
    flops = float(j["predictor_flops"])
    floor = 1e3 * flops / (gemm * 1e9 * p["threads"]) if gemm > 0 else float("nan")
    # With bf16 products the same FLOPs at the bf16 kernel's rate: a floor the
    # cycle cannot reach (only the dense products run bf16).
    gemm_bf = float(j.get("gemm_bf16_gflops_per_s_one_core", 0.0)) if j.get("bf16_active") else 0.0
    floor_bf = 1e3 * flops / (gemm_bf * 1e9 * p["threads"]) if gemm_bf > 0 else None
    # ... and at the bf16 rate the threads reach together (measured by the
    # bench, not threads x one core; equal for one thread).
    gemm_bf_all = (float(j.get("gemm_bf16_gflops_per_s_all_threads", 0.0))
                   if j.get("bf16_active") else 0.0)
    floor_bf_all = 1e3 * flops / (gemm_bf_all * 1e9) if gemm_bf_all > 0 else None
    return {
        "gemm_bf16_gflops_per_s_all_threads": gemm_bf_all or None,
        "floor_bf16_all_threads_ms": floor_bf_all,
        "median_over_floor_bf16_all_threads": j["median_ms"] / floor_bf_all if floor_bf_all else None,
        "bf16_active": bool(j.get("bf16_active")),
        "gemm_bf16_gflops_per_s_one_core": gemm_bf or None,
        "floor_bf16_ms": floor_bf,
        "median_over_floor_bf16": j["median_ms"] / floor_bf if floor_bf else None,
        "samples": j["samples"], "clusters": j["clusters"], "rollouts": j["rollouts"],
        "agents": j["agents"], "threads": j["threads"], "cycles": j["cycles"],
        "median_ms": j["median_ms"], "p99_ms": j["p99_ms"],
        "stage_median_ms": j.get("stage_median_ms"),
        "predictor_flops": flops, "predictor_gflops_per_s": j.get("predictor_gflops_per_s"),
        "gemm_gflops_per_s_one_core": gemm, "gemm_isa": j.get("gemm_isa"),
        "kernel_isa": j.get("kernel_isa"),
        "floor_ms": floor, "median_over_floor": j["median_ms"] / floor if floor > 0 else None,
        "largest_cluster_share_median": j.get("largest_cluster_share_median"),
        "chosen_tracking_median": j.get("chosen_tracking_median"),
        "chosen_risk_median": j.get("chosen_risk_median"),
        "wall_s": time.time() - t0, "command": " ".join(cmd[1:]),
    }


def linear_fit(xs, ys):
    """Least squares y = a + b x; returns (a, b, r2)."""
    n = len(xs)
    if n < 2:
        return None
    mx, my = sum(xs) / n, sum(ys) / n
    sxx = sum((x - mx) ** 2 for x in xs)
    if sxx == 0:
        return None
    b = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx
    a = my - b * mx
    ss = sum((y - my) ** 2 for y in ys)
    res = sum((y - a - b * x) ** 2 for x, y in zip(xs, ys))
    return {"intercept_ms": a, "slope_ms_per_unit": b, "r2": 1.0 - res / ss if ss > 0 else 1.0}


def plot(result, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker
    names = [s for s in SWEEPS if result["sweeps"].get(s)]
    cols = 2
    rows = (len(names) + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(11, 4.2 * rows), squeeze=False)
    for ax, s in zip(axes.flat, names):
        pts = result["sweeps"][s]["points"]
        xs = [q["x"] for q in pts]
        ax.plot(xs, [q["median_ms"] for q in pts], "o-", color="C0", label="measured median")
        ax.plot(xs, [q["p99_ms"] for q in pts], "v:", color="C0", alpha=0.6,
                label="measured p99")
        ax.plot(xs, [q["floor_ms"] for q in pts], "s--", color="C3",
                label="FLOP floor (predictor FLOPs only)\n"
                      "= predictor_flops / (float32 gemm rate x threads)")
        if all(q.get("floor_bf16_ms") for q in pts):
            ax.plot(xs, [q["floor_bf16_ms"] for q in pts], "d:", color="C1",
                    label="the same at the bf16 product rate (x threads)")
        if all(q.get("floor_bf16_all_threads_ms") for q in pts) and s == "threads":
            ax.plot(xs, [q["floor_bf16_all_threads_ms"] for q in pts], "x-.", color="C2",
                    label="the same at the bf16 rate of all threads at once")
        fit = result["sweeps"][s].get("fit")
        title = "%s (others: %s)" % (SWEEPS[s]["label"], ", ".join(
            "%s %s" % (k, v) for k, v in result["base"].items() if k not in pts[0]["varied"]))
        if fit:
            title += "\nmedian = %.1f + %.3g x ms, R$^2$ = %.3f; log-log slope %.2f" % (
                fit["intercept_ms"], fit["slope_ms_per_unit"], fit["r2"],
                result["sweeps"][s]["loglog_slope"])
        elif s == "threads" and len(pts) == 2:
            title += "\nspeed-up %.2f x" % (pts[0]["median_ms"] / pts[1]["median_ms"])
        ax.set_title(title, fontsize=9)
        ax.set_xlabel(SWEEPS[s]["label"])
        ax.set_ylabel("cycle time [ms]")
        if SWEEPS[s]["log2"]:
            ax.set_xscale("log", base=2)
        ax.set_yscale("log")
        ax.yaxis.set_major_locator(matplotlib.ticker.LogLocator(subs=(1.0, 2.0, 5.0)))
        ax.yaxis.set_major_formatter(matplotlib.ticker.FormatStrFormatter("%g"))
        ax.yaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.set_xticks(xs)
        ax.set_xticklabels([str(x) for x in xs])
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7, loc="upper left")
    for ax in list(axes.flat)[len(names):]:
        ax.axis("off")
    fig.suptitle("aimppi bench --workload W-ref: cycle time vs. problem size "
                 "(%d cycles per point; load average %s -> %s)"
                 % (result["cycles"], " ".join("%.2f" % v for v in result["loadavg_start"]),
                    " ".join("%.2f" % v for v in result["loadavg_end"])), fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--exe", default=os.environ.get("AIMPPI_EXE") or default_exe())
    ap.add_argument("--out-dir", default="docs/figures/scaling")
    ap.add_argument("--cycles", type=int, default=20)
    ap.add_argument("--warmup", type=int, default=3)
    ap.add_argument("--quick", action="store_true", help="a few cheap points (smoke test)")
    ap.add_argument("--replot", metavar="JSON", help="only redraw scaling.png from a scaling.json")
    ap.add_argument("--bench-args", default="",
                    help="extra arguments of every aimppi bench run, e.g. '--fp32'")
    a = ap.parse_args(argv)
    if a.replot:
        with open(a.replot) as f:
            result = json.load(f)
        png = os.path.join(os.path.dirname(os.path.abspath(a.replot)), "scaling.png")
        plot(result, png)
        print("wrote %s" % png)
        return 0
    if not os.path.isfile(a.exe):
        print("plot_scaling: --exe %s: no such program" % a.exe, file=sys.stderr)
        return 2
    if a.cycles < 1 or a.warmup < 0:
        print("plot_scaling: --cycles must be >= 1 and --warmup >= 0", file=sys.stderr)
        return 2
    base = dict(QUICK_BASE if a.quick else BASE)
    result = {"exe": a.exe, "workload": "W-ref", "cycles": a.cycles, "warmup": a.warmup,
              "quick": a.quick, "bench_args": a.bench_args, "base": base,
              "loadavg_start": list(os.getloadavg()),
              "started": time.strftime("%Y-%m-%d %H:%M:%S"), "sweeps": {}}
    cache = {}
    for s, spec in SWEEPS.items():
        pts = []
        for over in (QUICK_POINTS[s] if a.quick else spec["points"]):
            p = dict(base, **over)
            key = tuple(sorted(p.items()))
            if key not in cache:
                cache[key] = run_point(a.exe, p, a.cycles, a.warmup, a.bench_args.split())
                print("  %-8s %-55s median %8.1f ms  p99 %8.1f ms  floor %7.1f ms"
                      % (s, cache[key]["command"].split("--samples")[1], cache[key]["median_ms"],
                         cache[key]["p99_ms"], cache[key]["floor_ms"]), file=sys.stderr)
            q = dict(cache[key], x=x_of(s, p), varied=sorted(over))
            pts.append(q)
        xs, ys = [q["x"] for q in pts], [q["median_ms"] for q in pts]
        fitted = s != "threads" and len(pts) >= 3
        lf = linear_fit([math.log(x) for x in xs], [math.log(y) for y in ys]) if fitted else None
        result["sweeps"][s] = {"label": spec["label"], "points": pts,
                               "fit": linear_fit(xs, ys) if fitted else None,
                               "loglog_slope": lf["slope_ms_per_unit"] if lf else None}
    result["loadavg_end"] = list(os.getloadavg())
    result["finished"] = time.strftime("%Y-%m-%d %H:%M:%S")
    os.makedirs(a.out_dir, exist_ok=True)
    png = os.path.join(a.out_dir, "scaling.png")
    js = os.path.join(a.out_dir, "scaling.json")
    with open(js, "w") as f:
        json.dump(result, f, indent=1)
    plot(result, png)
    print("wrote %s and %s" % (png, js))
    return 0


if __name__ == "__main__":
    sys.exit(main())
