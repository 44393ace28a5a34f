//! The metrics by name: which exist, their units, and a run's set of them.

use super::{BTreeMap, Stat};

/// A step metric. Declared in the alphabetical order of the names, which
/// is the order of run.json's `metrics`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Metric {
    /// largest α per step (the retracted end) \[deg\].
    AlphaMaxDeg,
    /// smallest α per step (the protracted end) \[deg\].
    AlphaMinDeg,
    /// largest β per step (levated) \[deg\].
    BetaMaxDeg,
    /// smallest β per step (depressed) \[deg\].
    BetaMinDeg,
    /// depressor burst length over the step period \[1\].
    DepressorBurstFraction,
    /// depressor burst onset before the retractor burst onset \[ms\].
    DepressorLeadMs,
    /// depressor force peak after its burst onset \[ms\].
    DepressorPeakDelayMs,
    /// depressor force peak over its level late in the burst \[1\].
    DepressorPeakRatio,
    /// β minimum to maximum over the step period \[1\].
    LevationFraction,
    /// levator burst length over the step period \[1\].
    LevatorBurstFraction,
    /// levator force peak after its burst onset \[ms\].
    LevatorPeakDelayMs,
    /// levator force peak over its level late in the burst \[1\].
    LevatorPeakRatio,
    /// protractor burst length over the step period \[1\].
    ProtractorBurstFraction,
    /// share of protractor bursts centred in stance \[1\].
    ProtractorBurstsInStance,
    /// share of protractor spikes in stance \[1\].
    ProtractorSpikesInStance,
    /// lift-off to the end of retraction \[ms\].
    RetractionAfterLiftoffMs,
    /// α minimum to maximum over the step period \[1\].
    RetractionFraction,
    /// retractor burst length over the step period \[1\].
    RetractorBurstFraction,
    /// share of retractor bursts centred in stance \[1\].
    RetractorBurstsInStance,
    /// share of retractor spikes in swing \[1\].
    RetractorSpikesInSwing,
    /// levator onset to levator onset \[ms\].
    StepPeriodMs,
    /// share of the step with the β trigger on (stance) \[1\].
    TriggerOnFraction,
}

impl Metric {
    pub const ALL: [Metric; 22] = [
        Metric::AlphaMaxDeg,
        Metric::AlphaMinDeg,
        Metric::BetaMaxDeg,
        Metric::BetaMinDeg,
        Metric::DepressorBurstFraction,
        Metric::DepressorLeadMs,
        Metric::DepressorPeakDelayMs,
        Metric::DepressorPeakRatio,
        Metric::LevationFraction,
        Metric::LevatorBurstFraction,
        Metric::LevatorPeakDelayMs,
        Metric::LevatorPeakRatio,
        Metric::ProtractorBurstFraction,
        Metric::ProtractorBurstsInStance,
        Metric::ProtractorSpikesInStance,
        Metric::RetractionAfterLiftoffMs,
        Metric::RetractionFraction,
        Metric::RetractorBurstFraction,
        Metric::RetractorBurstsInStance,
        Metric::RetractorSpikesInSwing,
        Metric::StepPeriodMs,
        Metric::TriggerOnFraction,
    ];

    /// The name in run.json and the tables.
    pub fn name(self) -> &'static str {
        self.name_and_unit().0
    }

    pub fn unit(self) -> &'static str {
        self.name_and_unit().1
    }

    pub(super) fn name_and_unit(self) -> (&'static str, &'static str) {
        match self {
            Metric::AlphaMaxDeg => ("alpha_max_deg", "deg"),
            Metric::AlphaMinDeg => ("alpha_min_deg", "deg"),
            Metric::BetaMaxDeg => ("beta_max_deg", "deg"),
            Metric::BetaMinDeg => ("beta_min_deg", "deg"),
            Metric::DepressorBurstFraction => ("depressor_burst_fraction", "1"),
            Metric::DepressorLeadMs => ("depressor_lead_ms", "ms"),
            Metric::DepressorPeakDelayMs => ("depressor_peak_delay_ms", "ms"),
            Metric::DepressorPeakRatio => ("depressor_peak_ratio", "1"),
            Metric::LevationFraction => ("levation_fraction", "1"),
            Metric::LevatorBurstFraction => ("levator_burst_fraction", "1"),
            Metric::LevatorPeakDelayMs => ("levator_peak_delay_ms", "ms"),
            Metric::LevatorPeakRatio => ("levator_peak_ratio", "1"),
            Metric::ProtractorBurstFraction => ("protractor_burst_fraction", "1"),
            Metric::ProtractorBurstsInStance => ("protractor_bursts_in_stance", "1"),
            Metric::ProtractorSpikesInStance => ("protractor_spikes_in_stance", "1"),
            Metric::RetractionAfterLiftoffMs => ("retraction_after_liftoff_ms", "ms"),
            Metric::RetractionFraction => ("retraction_fraction", "1"),
            Metric::RetractorBurstFraction => ("retractor_burst_fraction", "1"),
            Metric::RetractorBurstsInStance => ("retractor_bursts_in_stance", "1"),
            Metric::RetractorSpikesInSwing => ("retractor_spikes_in_swing", "1"),
            Metric::StepPeriodMs => ("step_period_ms", "ms"),
            Metric::TriggerOnFraction => ("trigger_on_fraction", "1"),
        }
    }
}

/// Every metric of a run (or a window of it), each over its cycles.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Metrics(BTreeMap<Metric, Stat>);

impl Metrics {
    pub fn get(&self, m: Metric) -> Option<&Stat> {
        self.0.get(&m)
    }

    /// The mean, NaN when the metric was not measured.
    pub fn mean(&self, m: Metric) -> f64 {
        self.get(m).map_or(f64::NAN, |s| s.mean)
    }

    /// The number of complete steps measured.
    pub fn cycles(&self) -> usize {
        self.get(Metric::StepPeriodMs).map_or(0, |s| s.n)
    }

    pub fn insert(&mut self, m: Metric, s: Stat) {
        self.0.insert(m, s);
    }

    pub fn iter(&self) -> impl Iterator<Item = (Metric, &Stat)> {
        self.0.iter().map(|(m, s)| (*m, s))
    }
}

impl Metric {
    /// The metric run.json names `name`.
    pub fn from_name(name: &str) -> Option<Metric> {
        Metric::ALL.iter().copied().find(|m| m.name() == name)
    }
}

impl<'de> serde::Deserialize<'de> for Metrics {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let named: BTreeMap<String, Stat> = serde::Deserialize::deserialize(d)?;
        let mut out = Metrics::default();
        for (name, s) in named {
            let m = Metric::from_name(&name)
                .ok_or_else(|| serde::de::Error::custom(format!("no metric is named {name:?}")))?;
            out.insert(m, s);
        }
        Ok(out)
    }
}

impl serde::Serialize for Metrics {
    fn serialize<S: serde::Serializer>(&self, ser: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut map = ser.serialize_map(Some(self.0.len()))?;
        for (m, s) in &self.0 {
            map.serialize_entry(m.name(), s)?;
        }
        map.end()
    }
}
