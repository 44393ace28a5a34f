"""A parameter scan in threads: the step period over the levator drive's
conductance, four runs on two cores. stickleg.run releases the GIL, so
runs in threads proceed side by side; the script prints how long one run
takes alone and how long two take together.

    python examples/parallel_runs.py
"""
import concurrent.futures as cf
import json
import os
import tempfile
import time

import stickleg

here = os.path.dirname(os.path.abspath(__file__))
models = os.path.join(here, "..", "models")
T_END = 3000.0


def scenario_with_drive(g_ns, folder):
    """models/forward.json with the drive gapp3 (onto C3) set to g_ns."""
    with open(os.path.join(models, "leg.json"), encoding="utf-8") as f:
        leg = json.load(f)
    for d in leg["drives"]:
        if d["name"] == "gapp3":
            d["g"]["value"] = g_ns
    with open(os.path.join(models, "forward.json"), encoding="utf-8") as f:
        sc = json.load(f)
    model_path = os.path.join(folder, f"leg_gapp3_{g_ns}.json")
    with open(model_path, "w", encoding="utf-8") as f:
        json.dump(leg, f)
    sc["model"] = os.path.basename(model_path)
    sc.pop("start", None)  # the settled start belongs to the reference model
    path = os.path.join(folder, f"forward_gapp3_{g_ns}.json")
    with open(path, "w", encoding="utf-8") as f:
        json.dump(sc, f)
    return path


with tempfile.TemporaryDirectory() as folder:
    values = [0.30, 0.33, 0.36, 0.39]
    paths = [scenario_with_drive(g, folder) for g in values]
    t0 = time.perf_counter()
    stickleg.run(paths[0], t_end_ms=T_END)
    one = time.perf_counter() - t0
    t0 = time.perf_counter()
    with cf.ThreadPoolExecutor(max_workers=2) as pool:
        list(pool.map(lambda p: stickleg.run(p, t_end_ms=T_END), paths[:2]))
    two = time.perf_counter() - t0
    print(f"one {T_END:g} ms run: {one:.2f} s; two in two threads: {two:.2f} s ({two / one:.2f} x one)")
    with cf.ThreadPoolExecutor(max_workers=2) as pool:
        results = list(pool.map(lambda p: stickleg.run(p, t_end_ms=T_END), paths))
    for g, r in zip(values, results):
        m = r.metrics.get("step_period_ms", {})
        print(f"gapp3 = {g:.2f} nS: step period {m.get('mean', float('nan')):.1f} ms over {m.get('n', 0)} steps")
