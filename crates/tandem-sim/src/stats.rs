//! Batch statistics: mean, standard deviation and normal confidence intervals of each
//! metric.

use serde::Serialize;

use crate::EpisodeMetrics;

/// The two-sided 95% normal quantile.
pub const Z95: f64 = 1.959_963_984_540_054;

/// The two-sided 99% normal quantile.
pub const Z99: f64 = 2.575_829_303_548_901;

/// Mean, sample standard deviation and 95% interval of the mean.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Stat {
    /// The mean.
    pub mean: f64,
    /// The sample standard deviation (n - 1 in the denominator; 0 for one value).
    pub std: f64,
    /// mean ± 1.96 · std / √n.
    pub ci95: [f64; 2],
}

impl Stat {
    /// The statistics of some values (all zeros for none).
    pub fn of(values: &[f64]) -> Stat {
        let (mean, half) = mean_interval(values, Z95);
        Stat {
            mean,
            std: std_dev(values, mean),
            ci95: [mean - half, mean + half],
        }
    }

    /// The half-width of the interval at normal quantile `z` (e.g. [`Z99`]), from n values.
    pub fn half_width(&self, z: f64, n: usize) -> f64 {
        if n == 0 {
            0.0
        } else {
            z * self.std / (n as f64).sqrt()
        }
    }
}

fn std_dev(values: &[f64], mean: f64) -> f64 {
    if values.len() < 2 {
        return 0.0;
    }
    let ss: f64 = values.iter().map(|v| (v - mean) * (v - mean)).sum();
    (ss / (values.len() - 1) as f64).sqrt()
}

/// The mean of `values` and the half-width of its interval at normal quantile `z`.
pub fn mean_interval(values: &[f64], z: f64) -> (f64, f64) {
    if values.is_empty() {
        return (0.0, 0.0);
    }
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    (mean, z * std_dev(values, mean) / n.sqrt())
}

/// Every metric of a batch, in a fixed order.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Summary {
    /// Episodes summarised.
    pub episodes: usize,
    /// Steps to complete (or the cut-off).
    pub steps: Stat,
    /// Discounted return.
    pub discounted_return: Stat,
    /// Total (undiscounted) return.
    pub total_return: Stat,
    /// Collision + HumanBlocked + TookIntended.
    pub conflicts: Stat,
    /// Collisions.
    pub collisions: Stat,
    /// HumanBlocked events.
    pub human_blocked: Stat,
    /// TookIntended events.
    pub took_intended: Stat,
    /// Bumps.
    pub bumps: Stat,
    /// Deliveries by the robot.
    pub robot_deliveries: Stat,
    /// Deliveries by the human.
    pub human_deliveries: Stat,
    /// Completion rate (1 for a completed episode, 0 otherwise).
    pub completed: Stat,
    /// The final belief in the true human type, over the episodes that report it (where
    /// the human is one of several types of the robot's model).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub type_posterior: Option<Stat>,
}

impl Summary {
    /// Summarises episodes.
    pub fn of<'a>(episodes: impl Iterator<Item = &'a EpisodeMetrics>) -> Summary {
        let all: Vec<&EpisodeMetrics> = episodes.collect();
        let column = |f: &dyn Fn(&EpisodeMetrics) -> f64| -> Stat {
            Stat::of(&all.iter().map(|m| f(m)).collect::<Vec<_>>())
        };
        Summary {
            episodes: all.len(),
            steps: column(&|m| m.steps as f64),
            discounted_return: column(&|m| m.discounted_return),
            total_return: column(&|m| m.total_return),
            conflicts: column(&|m| m.conflicts as f64),
            collisions: column(&|m| m.collisions as f64),
            human_blocked: column(&|m| m.human_blocked as f64),
            took_intended: column(&|m| m.took_intended as f64),
            bumps: column(&|m| m.bumps as f64),
            robot_deliveries: column(&|m| m.robot_deliveries as f64),
            human_deliveries: column(&|m| m.human_deliveries as f64),
            completed: column(&|m| m.completed as u8 as f64),
            type_posterior: {
                let values: Vec<f64> = all.iter().filter_map(|m| m.type_posterior).collect();
                (!values.is_empty()).then(|| Stat::of(&values))
            },
        }
    }

    /// The metrics by name, in order.
    pub fn metrics(&self) -> [(&'static str, &Stat); 11] {
        [
            ("steps", &self.steps),
            ("discounted_return", &self.discounted_return),
            ("total_return", &self.total_return),
            ("conflicts", &self.conflicts),
            ("collisions", &self.collisions),
            ("human_blocked", &self.human_blocked),
            ("took_intended", &self.took_intended),
            ("bumps", &self.bumps),
            ("robot_deliveries", &self.robot_deliveries),
            ("human_deliveries", &self.human_deliveries),
            ("completed", &self.completed),
        ]
    }
}
