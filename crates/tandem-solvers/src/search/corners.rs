//! When trials start from a corner (a belief certain of one state) instead of b0.

/// The longest interval, in trials, between two corner trials.
pub(super) const CORNER_PERIOD_MAX: u64 = 1024;

/// A corner trial that lowers its corner's upper bound by less than this fraction of the
/// corner's gap has failed: that corner waits, and corner trials become rarer.
pub(super) const CORNER_PROGRESS: f64 = 0.01;

/// Trials from the corners of a flat model, between the trials from b0. The upper bound
/// at any belief leans on the corner values (the sawtooth's `c·b`), which start at FIB's and
/// fall only when a belief certain of one state is backed up; trials from b0 seldom reach
/// one. Where the corners are loose (Hallway: every corner's gap is about the gap at b0,
/// since every path returns to the start through the goal), a trial from the corner with
/// the largest gap lowers it; where they are tight (RockSample: a state known stays known,
/// and FIB is exact there), corner trials fail and become rare: every failure adds one to
/// the period between corner trials and puts that corner aside for 16, 32, ... trials,
/// every success sets the period back to 2 (every other trial).
#[derive(Clone, Debug)]
pub(super) struct CornerTrials {
    /// The node of each state's corner belief.
    pub(super) nodes: Vec<u32>,
    /// The trial before which each corner is not chosen.
    pub(super) wait: Vec<u64>,
    /// Each corner's failed trials in a row.
    pub(super) fails: Vec<u32>,
    /// One corner trial every `period` trials.
    pub(super) period: u64,
    /// The trial that is the next corner trial.
    pub(super) next: u64,
}

impl CornerTrials {
    pub(super) fn new(nodes: Vec<u32>) -> Self {
        let n = nodes.len();
        CornerTrials {
            nodes,
            wait: vec![0; n],
            fails: vec![0; n],
            period: 2,
            next: 1,
        }
    }

    /// Records how corner `i`'s trial went: its upper bound and gap before, and the upper
    /// bound after.
    pub(super) fn record(&mut self, i: usize, trial: u64, before: f64, gap: f64, after: f64) {
        if before - after <= CORNER_PROGRESS * gap {
            self.fails[i] += 1;
            self.wait[i] = trial + (8u64 << self.fails[i].min(12));
            self.period = (self.period + 1).min(CORNER_PERIOD_MAX);
        } else {
            self.fails[i] = 0;
            self.period = 2;
        }
        self.next = trial + self.period;
    }
}
