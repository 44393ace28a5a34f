"""`stickleg export sbml` checked by tools no one here wrote: libsbml's
consistency checks, a unit check of our own in SI scale, and the exported
model run in libRoadRunner (CVODE) and COPASI (LSODA), judged against
stickleg at 1e-10 by `stickleg compare`."""
import json
import math
import os
import subprocess
import sys

import pytest

import libsbml

from external import (CASES, FTI, MODELS, THREE_LEGS, ONSET_TOL_MS, ROOT, judge, onset_count, reference, scenario_with_model,
                      stickleg, stronger_in2_to_mn_ret, variant)

SCENARIOS = ["forward", "backward", "switch_fb", "switch_bf"]

from stickleg import sbml_run


def export(binary, tmp_path, scenario, *extra):
    xml = str(tmp_path / f"{os.path.basename(scenario)}.xml")
    stickleg(binary, "export", "sbml", scenario, "--out", xml, *extra)
    return xml


def consistency(xml):
    doc = libsbml.readSBMLFromFile(xml)
    assert doc.getNumErrors() == 0, doc.getErrorLog().toString()
    doc.setConsistencyChecks(libsbml.LIBSBML_CAT_UNITS_CONSISTENCY, True)
    n = doc.checkConsistency()
    return [doc.getError(i).getMessage() for i in range(n)]


@pytest.mark.parametrize("name", SCENARIOS)
def test_libsbml_finds_no_error_and_no_warning_units_included(binary, tmp_path, name):
    xml = export(binary, tmp_path, os.path.join(MODELS, f"{name}.json"))
    assert consistency(xml) == []


def si(ud):
    """A unit definition as (SI factor, {base kind: exponent})."""
    u = libsbml.UnitDefinition.convertToSI(ud)
    factor, dims = 1.0, {}
    for i in range(u.getNumUnits()):
        x = u.getUnit(i)
        factor *= (x.getMultiplier() * 10 ** x.getScale()) ** x.getExponentAsDouble()
        kind = libsbml.UnitKind_toString(x.getKind())
        if kind not in ("dimensionless", "radian"):
            dims[kind] = dims.get(kind, 0) + x.getExponentAsDouble()
    return factor, {k: v for k, v in dims.items() if v}


def scale_mismatches(xml):
    """Every rule, event assignment and initial assignment whose math has
    another SI scale than its variable (libsbml compares dimensions only,
    so a ×1000 ms/s slip passes it)."""
    doc = libsbml.readSBMLFromFile(xml)  # the model lives only as long as its document
    model = doc.getModel()
    bad, n = [], 0

    def check(what, var, ud, per_ms=False):
        nonlocal n
        n += 1
        f_math, d_math = si(ud)
        f_var, d_var = si(model.getParameter(var).getDerivedUnitDefinition())
        if per_ms:  # a rate rule: the variable's unit per model time unit
            d_var["second"] = d_var.get("second", 0) - 1
            d_var = {k: v for k, v in d_var.items() if v}
            f_var /= 1e-3
        if d_math != d_var or not math.isclose(f_math, f_var, rel_tol=1e-12):
            bad.append(f"{what} {var}: {f_math:g} {d_math} vs {f_var:g} {d_var}")

    for r in model.getListOfRules():
        assert not r.containsUndeclaredUnits(), r.getVariable()
        check("rule", r.getVariable(), r.getDerivedUnitDefinition(), r.isRate())
    for e in model.getListOfEvents():
        for a in e.getListOfEventAssignments():
            assert not a.containsUndeclaredUnits(), (e.getId(), a.getVariable())
            check(f"event {e.getId()}", a.getVariable(), a.getDerivedUnitDefinition())
    for a in model.getListOfInitialAssignments():
        check("initial assignment", a.getSymbol(), a.getDerivedUnitDefinition())
    return bad, n


def test_every_rule_has_its_variables_unit_in_si_scale_and_a_slip_is_caught(binary, tmp_path):
    xml = export(binary, tmp_path, os.path.join(MODELS, "forward.json"))
    bad, n = scale_mismatches(xml)
    assert bad == [] and n > 100, bad
    # The same file with the ms/s factor's unit dropped: libsbml passes it,
    # the scale check does not.
    with open(xml, encoding="utf-8") as f:
        slipped = f.read().replace('sbml:units="s_per_ms"', 'sbml:units="dimensionless"')
    path = str(tmp_path / "slipped.xml")
    with open(path, "w", encoding="utf-8") as f:
        f.write(slipped)
    assert consistency(path) == []
    bad, _ = scale_mismatches(path)
    assert sorted(b.split()[1].rstrip(":") for b in bad) == ["alpha", "alpha_dot", "beta", "beta_dot"], bad


def run_external(xml, simulator, out, t_end):
    sbml_run.main([xml, "--simulator", simulator, "--out", str(out), "--t-end-ms", str(t_end)])
    return str(out)


@pytest.mark.parametrize("simulator", ["roadrunner", "copasi"])
@pytest.mark.parametrize("name,t_end,onsets", CASES)
def test_other_simulators_reproduce_stickleg_onset_by_onset(binary, tmp_path, references, simulator, name, t_end,
                                                            onsets):
    xml = export(binary, tmp_path, os.path.join(MODELS, f"{name}.json"))
    other = run_external(xml, simulator, tmp_path / simulator, t_end)
    spikes, trace = judge(binary, references[name], other)
    assert onset_count(other) == onset_count(references[name]) == onsets
    print(simulator, name, json.dumps(spikes)[:400])


def crossings_and_onsets(xml, t_end):
    import roadrunner

    r = roadrunner.RoadRunner(xml)
    r.integrator.relative_tolerance = r.integrator.absolute_tolerance = 1e-10
    mns = sbml_run.MOTONEURONS
    r.timeCourseSelections = [f"{m}_crossings" for m in mns] + [f"{m}_onsets" for m in mns]
    end = r.simulate(0.0, t_end, 2)[-1]
    return sum(end[:4]), sum(end[4:])


def test_the_ap_filter_a_5_ms_ap_with_crossings_inside_it_still_agrees(binary, tmp_path):
    def long_ap(m):
        m["coupling"]["ap_duration"]["value"] = 5.0

    model = variant(tmp_path, long_ap)
    scenario = scenario_with_model(tmp_path, "forward", model)
    xml = export(binary, tmp_path, os.path.join(MODELS, "forward.json"), "--model", model)
    crossings, accepted = crossings_and_onsets(xml, 1000.0)
    assert crossings > accepted > 0, (crossings, accepted)
    ref = reference(binary, tmp_path, scenario, 1000.0)
    judge(binary, ref, run_external(xml, "roadrunner", tmp_path / "rr", 1000.0))
    assert onset_count(ref) == accepted


def test_a_mutated_model_is_followed_by_the_export(binary, tmp_path, references):
    model = variant(tmp_path, stronger_in2_to_mn_ret)
    scenario = scenario_with_model(tmp_path, "forward", model)
    xml = export(binary, tmp_path, scenario)
    ref = reference(binary, tmp_path, scenario, 1000.0)
    other = run_external(xml, "roadrunner", tmp_path / "rr", 1000.0)
    judge(binary, ref, other)
    # And the change matters: the unmutated run's onsets differ.
    out = stickleg(binary, "compare", f"{references['forward']}/spikes.csv", f"{other}/spikes.csv",
                   "--onset-tol-ms", str(ONSET_TOL_MS), check=False)
    assert out.returncode == 1, out.stdout


def test_the_combine_archive_lists_its_files_and_its_sedml_reads_and_runs_in_copasi(binary, tmp_path):
    import libcombine
    import libsedml

    omex = str(tmp_path / "forward.omex")
    stickleg(binary, "export", "sbml", os.path.join(MODELS, "forward.json"), "--omex", omex, "--t-end-ms", "2000")
    archive = libcombine.CombineArchive()
    assert archive.initializeFromArchive(omex)
    locations = sorted(archive.getEntry(i).getLocation() for i in range(archive.getNumEntries()))
    assert locations == ["./manifest.xml", "./model.xml", "./simulation.sedml"]
    assert archive.getMasterFile().getLocation() == "./simulation.sedml"
    folder = tmp_path / "unpacked"
    assert archive.extractTo(str(folder))
    assert consistency(str(folder / "model.xml")) == []

    sed = libsedml.readSedMLFromFile(str(folder / "simulation.sedml"))
    assert sed.getNumErrors() == 0, sed.getErrorLog().toString()
    assert (sed.getLevel(), sed.getVersion()) == (1, 4)
    # Every reference resolves: the task's model and simulation, each data
    # generator's task and SBML parameter, each data set's generator.
    sbml_doc = libsbml.readSBMLFromFile(str(folder / "model.xml"))  # kept alive while its parameters are read
    sbml_ids = {p.getId() for p in sbml_doc.getModel().getListOfParameters()}
    task = sed.getTask(0)
    assert sed.getModel(task.getModelReference()).getSource() == "model.xml"
    sim = sed.getSimulation(task.getSimulationReference())
    assert (sim.getOutputEndTime(), sim.getNumberOfSteps()) == (2000.0, 4000)
    algorithm = sim.getAlgorithm()
    params = {algorithm.getAlgorithmParameter(i).getKisaoID(): algorithm.getAlgorithmParameter(i).getValue()
              for i in range(algorithm.getNumAlgorithmParameters())}
    assert algorithm.getKisaoID() == "KISAO:0000019"
    assert float(params["KISAO:0000209"]) == 1e-10 and float(params["KISAO:0000211"]) == 1e-10
    assert params["KISAO:0000475"] == "BDF" and params["KISAO:0000476"] == "Newton"
    targets = []
    for g in sed.getListOfDataGenerators():
        for v in g.getListOfVariables():
            assert v.getTaskReference() == task.getId()
            if v.isSetTarget():
                targets.append(v.getTarget().split("@id='")[1].rstrip("']"))
    assert set(targets) <= sbml_ids and {"alpha", "beta", "MN_pro_V", "MN_dep_onsets"} <= set(targets)
    report = sed.getOutput(0)
    generators = {g.getId() for g in sed.getListOfDataGenerators()}
    assert all(report.getDataSet(i).getDataReference() in generators for i in range(report.getNumDataSets()))

    # COPASI takes the simulation from the SED-ML. In a process of its own:
    # COPASI's SED-ML reader and python-libsedml in one process crash.
    code = (
        "import COPASI, json, sys\n"
        "dm = COPASI.CRootContainer.addDatamodel()\n"
        "assert dm.importSEDML(sys.argv[1])\n"
        "task = dm.getTask('Time-Course')\n"
        "p, m = task.getProblem(), task.getMethod()\n"
        "print(json.dumps([p.getDuration(), p.getStepNumber(), m.getParameter('Relative Tolerance').getValue(),"
        " m.getParameter('Absolute Tolerance').getValue()]))\n"
    )
    out = subprocess.run([sys.executable, "-c", code, str(folder / "simulation.sedml")], capture_output=True,
                         text=True, encoding="utf-8", check=True)
    assert json.loads(out.stdout.strip().splitlines()[-1]) == [2000.0, 4000, 1e-10, 1e-10]


def fti_onsets(folder):
    with open(os.path.join(folder, "spikes.csv"), encoding="utf-8") as f:
        names = [line.split(",")[0] for line in f if line.startswith("MN_")]
    return {m: names.count(m) for m in set(names)}


@pytest.mark.parametrize("simulator", ["roadrunner", "copasi"])
def test_the_three_joint_leg_s_export_agrees_onset_by_onset(binary, tmp_path, simulator):
    """models/extensions/leg_fti.json through its `joints` table: the
    exported FTi joint, its motoneurons and its network in another
    simulator, from the scenario's settled start."""
    ref = reference(binary, tmp_path, FTI, 1500.0)
    other = run_external(export(binary, tmp_path, FTI), simulator, tmp_path / simulator, 1500.0)
    judge(binary, ref, other, angles="alpha_deg,beta_deg,gamma_deg")
    counts = fti_onsets(other)
    assert counts == fti_onsets(ref) and counts["MN_flx"] > 100 and counts["MN_ext"] > 100, counts


def onsets_by_neuron(folder):
    with open(os.path.join(folder, "spikes.csv"), encoding="utf-8") as f:
        names = [line.split(",")[0] for line in f if ".MN_" in line]
    return {m: names.count(m) for m in set(names)}


def test_a_three_leg_body_s_export_agrees_in_libroadrunner_onset_by_onset(binary, tmp_path):
    """tests/fixtures/bodies/three_weak_pathways_forward.json: three legs, one central and
    two sensory pathways, from the legs' settled starts at phases 0, 1/3 and
    2/3, over 2000 ms in libRoadRunner: every onset of the twelve
    motoneurons within 1e-3 ms, every angle within 1e-3 deg and every
    sensor's switches (the legs' triggers and both pathways') the same."""
    assert consistency(export(binary, tmp_path, THREE_LEGS)) == []
    ref = reference(binary, tmp_path, THREE_LEGS, 2000.0)
    other = run_external(export(binary, tmp_path, THREE_LEGS), "roadrunner", tmp_path / "rr", 2000.0)
    spikes, _ = judge(binary, ref, other, angles="*.alpha_deg,*.beta_deg",
                      sensors="*.trigger,hind_contact_to_middle,middle_retracted_to_hind")
    counts = onsets_by_neuron(other)
    assert counts == onsets_by_neuron(ref), counts
    assert {n.split(".")[0] for n in counts} == {"front", "middle", "hind"}, counts
    assert len(counts) == 12 and min(counts.values()) > 100, counts
    print(json.dumps(spikes)[:400])


def test_the_coordinated_body_s_export_agrees_in_libroadrunner(binary, tmp_path):
    """models/extensions/three_legs_reversed.json: the coordinated three-leg
    body (docs/coordination.md; each leg's swing drives the INCS of the leg
    in front), from a start against its pattern, over 2000 ms in
    libRoadRunner: every onset of the twelve motoneurons within 1e-3 ms,
    every angle within 1e-3 deg, every sensor switching the same (measured
    when added: onsets within 2.4e-5 ms)."""
    scenario = os.path.join(MODELS, "extensions", "three_legs_reversed.json")
    xml = export(binary, tmp_path, scenario)
    assert consistency(xml) == []
    ref = reference(binary, tmp_path, scenario, 2000.0)
    other = run_external(xml, "roadrunner", tmp_path / "rr", 2000.0)
    judge(binary, ref, other, angles="*.alpha_deg,*.beta_deg",
          sensors="*.trigger,hind_swing_to_middle,middle_swing_to_front")
    counts = onsets_by_neuron(other)
    assert counts == onsets_by_neuron(ref) and len(counts) == 12, counts
