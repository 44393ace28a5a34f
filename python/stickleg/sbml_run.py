"""Run a model that `stickleg export sbml` wrote in libRoadRunner or COPASI
and write the result as stickleg's trace.csv and spikes.csv, so that
`stickleg compare` judges it against a stickleg run.

    python -m stickleg.sbml_run MODEL.xml --simulator roadrunner --out DIR \\
        [--t-end-ms T] [--dt-ms 0.5] [--rtol 1e-10] [--atol 1e-10]

or from Python, ``stickleg.sbml_run.main([...])`` with the same arguments.

Needs `pip install libroadrunner python-libsbml` (roadrunner) or
`pip install copasi-basico python-libsbml` (copasi).

Spike onsets come from the exported counters: each motoneuron's
`<MN>_onsets` counts its accepted onsets and `<MN>_last_onset` holds the
time of the last one [ms], so an onset between two output times is read
exactly (an AP lasts longer than the output step, so there is at most one
per step and neuron).
"""
import argparse
import math
import os
import sys

try:
    import libsbml
except ImportError as e:  # pragma: no cover - depends on the environment
    raise ImportError(
        "stickleg.sbml_run needs libsbml: pip install python-libsbml, with "
        "libroadrunner or copasi-basico for the simulator"
    ) from e


# The paper's leg's motoneurons; Shape reads a model's own from its document.
MOTONEURONS = ["MN_pro", "MN_ret", "MN_lev", "MN_dep"]


class Shape:
    """What the export writes, found by stickleg's names (the SBML names):
    each joint's angle (a state with a `{angle}_dot` beside it), each
    muscle's modulus and force (assignment rules named `k_*`, `F_*`, or
    `leg.k_*` in a body), each motoneuron's onset counters (`{MN}.onsets`,
    `{MN}.last_onset`) and each switched sensor input: a leg's
    `input beta_trigger` (trace column `trigger`, `leg.trigger` in a
    body) and a body's sensory pathways' `input NAME` (column NAME).
    Every entry is (SBML id, trace column)."""

    def __init__(self, model, states):
        ids = {i for i, _ in states}
        self.angles = [(i, f"{n}_deg") for i, n in states if i + "_dot" in ids]
        name = {p.getId(): p.getName() for p in model.getListOfParameters()}
        by_name = {n: i for i, n in name.items()}
        assigned = [r.getVariable() for r in model.getListOfRules() if r.isAssignment()]
        muscle = lambda i, kind: name[i].rsplit(".", 1)[-1].startswith(kind)
        self.extra = [(i, name[i]) for i in assigned if muscle(i, "k_")]
        self.extra += [(i, name[i]) for i in assigned if muscle(i, "F_")]
        self.motoneurons = [
            (n[: -len(".onsets")], by_name[n[: -len(".onsets")] + ".last_onset"], i)
            for i, n in name.items() if n.endswith(".onsets")
        ]
        self.sensors = []
        for i, n in name.items():
            leg, _, own = n.rpartition(".")
            if own == "input beta_trigger":
                self.sensors.append((i, f"{leg}.trigger" if leg else "trigger"))
            elif n.startswith("input ") and i.startswith("input_") and not leg:
                if n not in ("input forward", "input backward"):
                    self.sensors.append((i, n[len("input "):]))

    def counters(self):
        return [last for _, last, _ in self.motoneurons] + [count for _, _, count in self.motoneurons]


def columns(xml):
    """(id, stickleg name) of every state (a parameter with a rate rule), the
    scenario's t_end_ms, the Shape and every parameter's SBML name by id."""
    doc = libsbml.readSBMLFromFile(xml)  # the model lives only as long as its document
    model = doc.getModel()
    rated = [r.getVariable() for r in model.getListOfRules() if r.isRate()]
    states = [(i, model.getParameter(i).getName()) for i in rated]
    names = {p.getId(): p.getName() for p in model.getListOfParameters()}
    return states, model.getParameter("t_end_ms").getValue(), Shape(model, states), names


def simulate_roadrunner(xml, ids, t_end, dt, rtol, atol, timing=None, stiff=True):
    """The rows of a libRoadRunner time course, CVODE's BDF (`stiff`, its
    default) or Adams. `timing`, a dict, receives the CPU seconds of loading
    (SBML to LLVM code) and of the simulation."""
    import time

    import roadrunner

    started = time.process_time()
    r = roadrunner.RoadRunner(xml)
    loaded = time.process_time()
    r.integrator.relative_tolerance = rtol
    r.integrator.absolute_tolerance = atol
    r.integrator.maximum_num_steps = 10**8
    r.integrator.stiff = stiff
    r.timeCourseSelections = ["time"] + ids
    res = r.simulate(0.0, t_end, int(round(t_end / dt)) + 1)
    if timing is not None:
        timing.update(load_cpu_s=loaded - started, simulate_cpu_s=time.process_time() - loaded)
    return [list(row) for row in res]


def simulate_copasi(xml, ids, names, t_end, dt, rtol, atol):
    import basico

    basico.load_model(xml)
    basico.set_task_settings(
        basico.T.TIME_COURSE,
        {"method": {"Relative Tolerance": rtol, "Absolute Tolerance": atol, "Max Internal Steps": 10**8}},
    )
    # COPASI addresses quantities by their SBML name.
    selection = ["Time"] + [f"Values[{names[i]}]" for i in ids]
    tc = basico.run_time_course_with_output(
        output_selection=selection, duration=t_end, intervals=int(round(t_end / dt)), use_initial_values=True
    )
    return tc.values.tolist()


def selection(states, shape):
    """The ids a time course selects: states, moduli, forces, the sensor inputs, the onset counters."""
    return [i for i, _ in states] + [i for i, _ in shape.extra] + [i for i, _ in shape.sensors] + shape.counters()


def onsets(rows, index, shape):
    """(neuron, onset time [ms]) from the counters, in time order."""
    found = []
    for m, last_id, count_id in shape.motoneurons:
        last, count = index[last_id], index[count_id]
        for prev, row in zip(rows, rows[1:]):
            step = round(row[count] - prev[count])
            if step > 1:
                sys.exit(f"{m}: {step} onsets between two output times; use a smaller --dt-ms")
            if step == 1:
                found.append((m, row[last]))
    return sorted(found, key=lambda x: x[1])


def write(out, states, rows, index, shape):
    os.makedirs(out, exist_ok=True)
    tail = shape.extra + shape.sensors
    names = [c for _, c in shape.angles] + [n for _, n in states] + [c for _, c in tail]
    with open(os.path.join(out, "trace.csv"), "w", encoding="utf-8") as f:
        f.write("# format stickleg-trace/1\n")
        f.write(",".join(["t_ms"] + names) + "\n")
        for row in rows:
            values = [math.degrees(row[index[a]]) for a, _ in shape.angles]
            values += [row[index[i]] for i, _ in states]
            values += [row[index[i]] for i, _ in tail]
            f.write(",".join(repr(float(v)) for v in [row[0]] + values) + "\n")
    with open(os.path.join(out, "spikes.csv"), "w", encoding="utf-8") as f:
        f.write("# format stickleg-spikes/1\nneuron,t_ms\n")
        for m, t in onsets(rows, index, shape):
            f.write(f"{m},{float(t)!r}\n")


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("model", help="SBML file from `stickleg export sbml`")
    p.add_argument("--simulator", choices=["roadrunner", "copasi"], required=True)
    p.add_argument("--out", required=True, help="folder for trace.csv and spikes.csv")
    p.add_argument("--t-end-ms", type=float, help="default: the scenario's t_end_ms")
    p.add_argument("--dt-ms", type=float, default=0.5, help="output step [ms] (default 0.5)")
    p.add_argument("--rtol", type=float, default=1e-10)
    p.add_argument("--atol", type=float, default=1e-10)
    a = p.parse_args(argv)
    states, t_end, shape, names = columns(a.model)
    t_end = a.t_end_ms or t_end
    ids = selection(states, shape)
    if a.simulator == "roadrunner":
        rows = simulate_roadrunner(a.model, ids, t_end, a.dt_ms, a.rtol, a.atol)
    else:
        rows = simulate_copasi(a.model, ids, names, t_end, a.dt_ms, a.rtol, a.atol)
    index = {i: k + 1 for k, i in enumerate(ids)}
    write(a.out, states, rows, index, shape)


if __name__ == "__main__":
    main()
