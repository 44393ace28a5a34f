"""A work-precision benchmark of stickleg against other simulators on the
same model: for each simulator and setup, a run per tolerance, each judged by
its largest spike-onset error against stickleg's 1e-10 monolithic BDF
reference and timed in CPU seconds.

    python examples/work_precision.py --out DIR [--scenario models/forward.json]
        [--t-end-ms 2000] [--quick] [--skip copasi,scipy,neuron] [--repeat 3]

Simulators and setups:
- stickleg, the command line (CPU of the child process, writing trace.csv
  and spikes.csv, without metrics): the run default (partitioned, network on
  CVODE Adams, motoneurons and joints on ARKODE ERKStep), the partitioned
  setup on CVODE alone (`--method adams`), monolithic BDF + Newton + dense;
- libRoadRunner (CVODE, BDF and Adams, on LLVM-compiled SBML) and COPASI
  (LSODA) on the SBML
  file `stickleg export sbml` writes, through stickleg.sbml_run; the
  CPU of libRoadRunner's simulation, its SBML-to-LLVM load reported apart;
- scipy's LSODA on stickleg's right-hand side and Jacobian through the
  Python package (examples/scipy_closed_loop.py);
- NEURON (global CVODE, condition_order 2) on the folder `stickleg export
  neuron` writes, compiled once by nrnivmodl: the CPU of the build.py
  process (starting Python and NEURON, building the cells, the run and
  writing trace.csv), as stickleg's is its process's.

Writes DIR/work_precision.csv, DIR/work_precision.md (the table and, for
each stickleg setup, its speed against libRoadRunner and against NEURON at
matched onset error) and DIR/work_precision.png (error against CPU time, log-log). The
times are this machine's; nothing is judged by them.
"""
import argparse
import csv
import itertools
import math
import os
import resource
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)

from stickleg import sbml_run  # noqa: E402

REFERENCE_TOL = 1e-10
# Per-kind absolute tolerances as multiples of rtol, the run default's ratios.
PER_KIND = {"--atol-mv": 10.0, "--atol-gate": 0.1, "--atol-rad": 1.0, "--atol-rad-s": 10.0}
STICKLEG_SETUPS = {
    "stickleg default (CVODE network, ERKStep followers)": ("per-kind", []),
    "stickleg partitioned, CVODE Adams everywhere": ("per-kind", ["--method", "adams"]),
    "stickleg monolithic BDF + Newton + dense": ("scalar", ["--solver", "monolithic", "--method", "bdf", "--linear-solver", "dense"]),
}
# Half decades, so that points of two simulators come within MATCH of each other.
HALF_DECADES = [float(f"{m}e-{e}") for e in range(4, 12) for m in (3, 1)]
FULL = {
    "stickleg": [t for t in HALF_DECADES if 1e-9 <= t <= 1e-5],
    "libroadrunner": [t for t in HALF_DECADES if 1e-10 <= t <= 1e-6],
    "copasi": [1e-6, 1e-7, 1e-8, 1e-9],
    "scipy": [1e-6, 1e-7, 1e-8],
    "neuron": [1e-6, 1e-7, 1e-8, 1e-9, 1e-10],
}
QUICK = {"stickleg": [1e-6, 1e-8], "libroadrunner": [1e-7, 1e-9], "copasi": [1e-7], "scipy": [1e-7], "neuron": [1e-8]}
SIMULATORS = ["libroadrunner", "copasi", "scipy", "neuron"]
# The peers each stickleg setup is set against at matched error.
PEERS = {"libroadrunner": "libRoadRunner", "neuron": "NEURON"}
MATCH = 1.5  # onset errors within this factor count as matched


def stickleg_bin():
    for build in ("release", "debug"):
        path = os.path.join(ROOT, "target", build, "stickleg")
        if os.path.exists(path):
            return path
    sys.exit("no target/release/stickleg: run `cargo build --release` first")


def child_cpu():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def read_spikes(path):
    onsets = {}
    with open(path, encoding="utf-8") as f:
        rows = [line for line in f if not line.startswith("#")]
    for row in csv.DictReader(rows):
        onsets.setdefault(row["neuron"], []).append(float(row["t_ms"]))
    return onsets


def run_stickleg(scenario, t_end, out, flags):
    """(onsets, CPU seconds) of one `stickleg run`."""
    before = child_cpu()
    cmd = [stickleg_bin(), "run", scenario, "--out", out, "--t-end-ms", repr(t_end), "--no-metrics"] + flags
    done = subprocess.run(cmd, capture_output=True, text=True)
    cpu = child_cpu() - before
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)}: {done.stderr.strip()}")
    return read_spikes(os.path.join(out, "spikes.csv")), cpu


def tolerance_flags(kind, tol):
    if kind == "scalar":
        return ["--rtol", repr(tol), "--atol", repr(tol)]
    return ["--rtol", repr(tol)] + [x for flag, f in PER_KIND.items() for x in (flag, repr(f * tol))]


def onset_error(onsets, reference):
    """The largest onset difference [ms], or None if a motoneuron's count differs."""
    worst = 0.0
    for name in set(reference) | set(onsets):
        mine, theirs = onsets.get(name, []), reference.get(name, [])
        if len(mine) != len(theirs):
            return None
        worst = max([worst] + [abs(a - b) for a, b in zip(mine, theirs)])
    return worst


def sbml_onsets(xml, simulator, t_end, tol):
    """(onsets, CPU seconds, note) of one SBML run in libRoadRunner or COPASI."""
    states, _, shape, names = sbml_run.columns(xml)
    ids = sbml_run.selection(states, shape)
    timing = {}
    started = time.process_time()
    if simulator.startswith("libroadrunner"):
        stiff = simulator == "libroadrunner"
        rows = sbml_run.simulate_roadrunner(xml, ids, t_end, 0.5, tol, tol, timing, stiff)
        cpu, note = timing["simulate_cpu_s"], f"load {timing['load_cpu_s']:.2f} s apart"
    else:
        rows = sbml_run.simulate_copasi(xml, ids, names, t_end, 0.5, tol, tol)
        cpu, note = time.process_time() - started, "load included"
    index = {i: k + 1 for k, i in enumerate(ids)}
    onsets = {}
    for name, t in sbml_run.onsets(rows, index, shape):
        onsets.setdefault(name, []).append(float(t))
    return onsets, cpu, note


def points(args, work):
    """Every (simulator, setup, tol, cpu_s, error_ms, note) point."""
    tols = QUICK if args.quick else FULL
    ref_dir = os.path.join(work, "reference")
    reference, ref_cpu = run_stickleg(
        args.scenario, args.t_end_ms, ref_dir, STICKLEG_SETUPS["stickleg monolithic BDF + Newton + dense"][1]
        + tolerance_flags("scalar", REFERENCE_TOL)
    )
    print(f"reference: stickleg monolithic BDF + Newton + dense at {REFERENCE_TOL:g}, {ref_cpu:.2f} CPU s", flush=True)
    found = []
    folders = itertools.count()  # one output folder per stickleg run

    def add(simulator, setup, tol, measure):
        try:
            # The fastest of the repeats: the onsets are the same each time.
            runs = [measure() for _ in range(args.repeat)]
            onsets, note = runs[0][0], runs[0][2]
            cpu = min(r[1] for r in runs)
            error = onset_error(onsets, reference)
            note = note if error is not None else "spike counts differ; " + note
        except Exception as e:  # a failed run is a point without an error
            cpu, error, note = math.nan, None, f"failed: {str(e).splitlines()[-1][:120]}"
        found.append((simulator, setup, tol, cpu, error, note))
        shown = "-" if error is None else f"{error:.3g} ms"
        print(f"{setup:55s} {tol:8.0e} {cpu:8.3f} CPU s  onset error {shown}  {note}", flush=True)

    for setup, (kind, flags) in STICKLEG_SETUPS.items():
        for tol in tols["stickleg"]:
            def once():
                out = os.path.join(work, f"run-{next(folders)}")  # `stickleg run` makes it
                return (*run_stickleg(args.scenario, args.t_end_ms, out, flags + tolerance_flags(kind, tol)), "")

            add("stickleg", setup, tol, once)
    skip = set(filter(None, args.skip.split(",")))
    if {"libroadrunner", "copasi"} - skip:
        xml = os.path.join(work, "model.xml")
        subprocess.run([stickleg_bin(), "export", "sbml", args.scenario, "--out", xml], check=True, capture_output=True)
        for simulator, setup in [
            ("libroadrunner", "libRoadRunner (CVODE BDF, its default)"),
            ("libroadrunner-adams", "libRoadRunner (CVODE Adams)"),
            ("copasi", "COPASI (LSODA)"),
        ]:
            if simulator.split("-")[0] in skip:
                continue
            for tol in tols[simulator.split("-")[0]]:
                add(simulator.split("-")[0], setup, tol, lambda: sbml_onsets(xml, simulator, args.t_end_ms, tol))
    if "scipy" not in skip:
        import scipy_closed_loop

        for tol in tols["scipy"]:
            def lsoda():
                started = time.process_time()
                onsets = scipy_closed_loop.lsoda_onsets(args.scenario, args.t_end_ms, tol)
                return onsets, time.process_time() - started, "Python right-hand side"
            add("scipy", "scipy LSODA (stickleg's RHS and Jacobian)", tol, lsoda)
    if "neuron" not in skip:
        neuron_points(args, work, tols["neuron"], add)
    return found, ref_cpu


def neuron_points(args, work, tols, add):
    """NEURON's points: the export compiled once, then build.py per tolerance."""
    folder = os.path.join(work, "neuron")
    subprocess.run([stickleg_bin(), "export", "neuron", args.scenario, "--out", folder], check=True,
                   capture_output=True)
    nrnivmodl = os.path.join(os.path.dirname(sys.executable), "nrnivmodl")
    subprocess.run([nrnivmodl], cwd=folder, check=True, capture_output=True)
    runs = itertools.count()
    for tol in tols:
        def once():
            out = os.path.join(work, f"neuron-run-{next(runs)}")
            before = child_cpu()
            cmd = [sys.executable, "build.py", "--out", out, "--t-end-ms", repr(args.t_end_ms),
                   "--rtol", repr(tol), "--atol", repr(tol)]
            done = subprocess.run(cmd, cwd=folder, capture_output=True, text=True)
            cpu = child_cpu() - before
            if done.returncode != 0:
                raise RuntimeError(f"build.py: {done.stderr.strip()}")
            return read_spikes(os.path.join(out, "spikes.csv")), cpu, "process incl. NEURON's start"

        add("neuron", "NEURON (global CVODE, condition_order 2)", tol, once)


def matched(found, peer):
    """Each stickleg setup's speed against the peer's fastest setup at
    matched onset error: for every stickleg point, the peer's points within
    a factor MATCH of its error, and of those the fastest. A list of
    (ratio, stickleg point, peer point) per setup."""
    rr = [p for p in found if p[0] == peer and p[4]]
    pairs = {}
    for p in found:
        if p[0] != "stickleg" or not p[4]:
            continue
        near = [q for q in rr if max(p[4], q[4]) <= MATCH * min(p[4], q[4])]
        if near:
            q = min(near, key=lambda q: q[3])
            pairs.setdefault(p[1], []).append((q[3] / p[3], p, q))
    return pairs


def write(out, found, ref_cpu, args):
    with open(os.path.join(out, "work_precision.csv"), "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(["simulator", "setup", "tolerance", "cpu_s", "onset_error_ms", "note"])
        for s, setup, tol, cpu, err, note in found:
            w.writerow([s, setup, repr(tol), f"{cpu:.4f}", "" if err is None else repr(err), note])
    lines = [
        f"Work-precision on {os.path.basename(args.scenario)}, {args.t_end_ms:g} ms; onset errors against stickleg's "
        f"monolithic BDF + Newton + dense at rtol = atol = {REFERENCE_TOL:g} ({ref_cpu:.2f} CPU s).",
        "",
        "| setup | tolerance | CPU [s] | largest onset error [ms] | note |",
        "|---|---|---|---|---|",
    ]
    for s, setup, tol, cpu, err, note in found:
        lines.append(f"| {setup} | {tol:g} | {cpu:.3f} | {'-' if err is None else f'{err:.2e}'} | {note} |")
    for peer, shown in PEERS.items():
        if not any(p[0] == peer for p in found):
            continue
        lines += [
            "",
            f"Against {shown}'s fastest setup at matched onset error (within a factor {MATCH}; "
            "stickleg's CPU includes starting the process, reading the model and writing trace.csv):",
            "",
        ]
        pairs = matched(found, peer)
        for setup, found_pairs in sorted(pairs.items()):
            ratios = sorted(r for r, _, _ in found_pairs)
            lines.append(f"- {setup}: {ratios[0]:.2f}x to {ratios[-1]:.2f}x over {len(ratios)} matched points")
            for ratio, p, q in found_pairs:
                lines.append(
                    f"  - rtol {p[2]:g}: {p[4]:.2e} ms in {p[3]:.3f} s; {q[1]} at {q[2]:g}: {q[4]:.2e} ms in "
                    f"{q[3]:.3f} s; {ratio:.2f}x"
                )
        if not pairs:
            lines.append("- no pair of points within the factor")
    text = "\n".join(lines) + "\n"
    with open(os.path.join(out, "work_precision.md"), "w", encoding="utf-8") as f:
        f.write(text)
    print(text)
    plot(out, found, args)


def plot(out, found, args):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 6.5))
    for setup in dict.fromkeys(p[1] for p in found):
        pts = sorted((p[4], p[3]) for p in found if p[1] == setup and p[4] and p[3] == p[3])
        if pts:
            ax.plot([e for e, _ in pts], [c for _, c in pts], "o-", label=setup)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("largest spike-onset error against the 1e-10 reference [ms]")
    ax.set_ylabel("CPU time [s]")
    ax.set_title(f"{os.path.basename(args.scenario)}, {args.t_end_ms:g} ms, fastest of {args.repeat} per point")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "work_precision.png"), dpi=120)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", required=True, help="folder for work_precision.csv, .md and .png")
    p.add_argument("--scenario", default=os.path.join(ROOT, "models", "forward.json"))
    p.add_argument("--t-end-ms", type=float, default=2000.0, help="length of each run [ms] (default 2000)")
    p.add_argument("--quick", action="store_true", help="two tolerances per stickleg setup, one or two per peer")
    p.add_argument("--skip", default="", help=f"comma-separated: {', '.join(SIMULATORS)}")
    p.add_argument("--repeat", type=int, help="runs per point, the fastest counts (default 3, 1 with --quick)")
    args = p.parse_args(argv)
    args.repeat = args.repeat if args.repeat is not None else (1 if args.quick else 3)
    if args.repeat < 1:
        p.error(f"--repeat: must be >= 1, got {args.repeat}")
    if not args.t_end_ms > 0:
        p.error(f"--t-end-ms: must be > 0, got {args.t_end_ms}")
    unknown = set(filter(None, args.skip.split(","))) - set(SIMULATORS)
    if unknown:
        p.error(f"--skip: unknown simulator {', '.join(sorted(unknown))} ({', '.join(SIMULATORS)})")
    os.makedirs(args.out, exist_ok=True)
    with tempfile.TemporaryDirectory() as work:
        found, ref_cpu = points(args, work)
    write(args.out, found, ref_cpu, args)


if __name__ == "__main__":
    main()
