//! The event queue of the driver: commands, AP ends and output steps, ordered by time.

use super::{BinaryHeap, Ordering};

/// What happens at an instant of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Event {
    /// A motoneuron's spike onset (index into [`crate::model::roles::MOTONEURONS`]).
    SpikeOnset { mn: usize },
    /// The end of the AP started by an onset: k(t) changes form (dk/dt jumps).
    ApEnd,
    /// The k-th output row of the current window is due.
    Output { row: usize },
    /// A sensor's joint crossed its threshold: the sensor (index into the
    /// setup's sensors) is `on` after it.
    TriggerCrossing { sensor: usize, on: bool },
    /// The scenario's k-th direction command.
    Command { index: usize },
    /// The k-th scheduled switch of an input (open-loop runs).
    Switch { index: usize },
    /// A probe's crossing (open-loop runs): which probe, which way.
    Crossing { probe: usize, rising: bool },
    /// The end of the run.
    End,
}

impl Event {
    /// Order of events at one instant: an onset shows in the output row of
    /// its time, the row shows the inputs before a switch at that time, and
    /// the end comes last.
    pub(super) fn rank(&self) -> u8 {
        match self {
            Event::SpikeOnset { .. } | Event::Crossing { .. } => 0,
            Event::ApEnd => 1,
            Event::Output { .. } => 2,
            Event::TriggerCrossing { .. } => 3,
            Event::Command { .. } | Event::Switch { .. } => 4,
            Event::End => 5,
        }
    }

    /// The sensor of a crossing, so that crossings at one instant are
    /// handled in the sensors' order whichever integrator found them.
    fn sensor(&self) -> usize {
        match self {
            Event::TriggerCrossing { sensor, .. } => *sensor,
            _ => 0,
        }
    }

    /// Known before the run reaches it, so the leader stops there exactly.
    pub(super) fn is_stop(&self, ap_ends_stop: bool) -> bool {
        matches!(
            self,
            Event::Command { .. } | Event::Switch { .. } | Event::End
        ) || (ap_ends_stop && *self == Event::ApEnd)
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Timed {
    pub(super) t: f64,
    pub(super) event: Event,
}

impl Eq for Timed {}

impl Ord for Timed {
    // Reversed, so that the max-heap pops the earliest event first.
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .t
            .total_cmp(&self.t)
            .then_with(|| other.event.rank().cmp(&self.event.rank()))
            .then_with(|| other.event.sensor().cmp(&self.event.sensor()))
    }
}

impl PartialOrd for Timed {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// The run's events, earliest first.
#[derive(Debug, Default)]
pub struct EventQueue {
    pub(super) heap: BinaryHeap<Timed>,
}

impl EventQueue {
    pub fn push(&mut self, t: f64, event: Event) {
        self.heap.push(Timed { t, event });
    }

    /// The earliest event at or before `t` (to rounding), if any.
    pub fn pop_until(&mut self, t: f64) -> Option<(f64, Event)> {
        match self.heap.peek() {
            Some(e) if e.t <= t || time_eq(e.t, t) => self.heap.pop().map(|e| (e.t, e.event)),
            _ => None,
        }
    }

    /// The earliest stop event after `t`.
    pub fn next_stop(&self, t: f64, ap_ends_stop: bool) -> f64 {
        self.heap
            .iter()
            .filter(|e| e.event.is_stop(ap_ends_stop) && e.t > t && !time_eq(e.t, t))
            .map(|e| e.t)
            .fold(f64::INFINITY, f64::min)
    }
}

/// Two times equal to rounding \[ms\].
pub fn time_eq(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(1.0)
}

/// The sensors whose roots were found (`info`, CVODE's directions), each
/// with its state after the crossing: falling through the threshold turns
/// a sensor that is on below it on.
pub fn crossings<'a>(
    info: &'a [i32],
    below: &'a [bool],
) -> impl Iterator<Item = (usize, bool)> + 'a {
    (info.iter().zip(below).enumerate())
        .filter(|(_, (&d, _))| d != 0)
        .map(|(s, (&d, &below))| (s, (d < 0) == below))
}
