use stickleg::model::{self, Direction, Scenario, Param, Provenance};
use stickleg::sim::closed_loop::{OnsetDetection, RunConfig};
use stickleg::sim::switching::{record_run, report, switch_scenario};
use stickleg::sim::metrics;
fn main() {
    let args: Vec<f64> = std::env::args().skip(1).map(|s| s.parse().unwrap()).collect();
    let m0 = model::builtin();
    let cfg = RunConfig { t_end: 0.0, dt: 0.5, onsets: OnsetDetection::Roots, options: stickleg::cvode::Options { rtol: 1e-7, atol: stickleg::cvode::AbsTol::Scalar(1e-7), max_steps: 500000, ..Default::default() } };
    { let (g, tau, thm, thh) = (args[0], args[1], args[2], args[3]);
        let mut m = m0.clone();
        for n in m.file.neurons.iter_mut().filter(|n| n.name == "IN1" || n.name == "IN2") {
            n.parameters.insert("g_NaP".into(), Param { value: g, unit: "nS".into(), provenance: Provenance::Guessed, source: "scan".into() });
            n.parameters.insert("tau_h_max".into(), Param { value: tau, unit: "ms".into(), provenance: Provenance::Guessed, source: "scan".into() });
            n.parameters.insert("theta_m".into(), Param { value: thm, unit: "mV".into(), provenance: Provenance::Guessed, source: "scan".into() });
            n.parameters.insert("theta_h".into(), Param { value: thh, unit: "mV".into(), provenance: Provenance::Guessed, source: "scan".into() });
        }
        let base = Scenario::default_for(m, None, String::new(), 3000.0);
        let fw = switch_scenario(&base, Direction::Forward, Direction::Forward, 2900.0, 3000.0);
        let r = record_run(&fw, &RunConfig { t_end: 3000.0, ..cfg.clone() }).unwrap();
        let mm = metrics::compute(&r.record, 0.5);
        let gm = |k: &str| mm.get(k).map_or(f64::NAN, |s| s.mean);
        print!("g={g} tau={tau} thm={thm} thh={thh}: fw ret {:.3} pro {:.3} retr {:.3} | ", gm("retractor_burst_fraction"), gm("protractor_burst_fraction"), gm("retraction_fraction"));
        for (from, to, tc) in [(Direction::Forward, Direction::Backward, 2340.0), (Direction::Backward, Direction::Forward, 2340.0), (Direction::Forward, Direction::Backward, 2150.0), (Direction::Backward, Direction::Forward, 2150.0)] {
            let s = switch_scenario(&base, from, to, tc, tc + 1200.0);
            let r = record_run(&s, &RunConfig { t_end: tc + 1200.0, ..cfg.clone() }).unwrap();
            let x = report(&r.record, 0.5, tc, to, &r.in2_release);
            print!("{:?}@{tc}: st={} tr={:.0} pro_rest={} ret_rest={} retpause={:.2} in2={:.2} | ", to, x.in_stance, x.transition_ms, x.protractor_spikes_rest_of_phase, x.retractor_spikes_rest_of_phase, x.retractor_pause_periods, x.in2_min_release);
        }
        println!();
    }
}
