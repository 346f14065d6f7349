//! Theorem 1 over many configurations: the distribution of the ratios
//! `λ_k(Λ_O)/λ_k(Λ_m(O))` and of their margins above the lower bounds
//! `1/(1 + ‖Λ̄_C‖ λ_k(Λ_m(O)))`, from seeded random configurations within the joint
//! limits. One implementation, used by the command line (`opspace inertia --samples`,
//! `opspace demo`) and by Python (`MacroMini.sample_theorem1`).

use rand::Rng;

use super::macro_mini::MacroMini;
use crate::algorithms::data::Data;
use crate::error::{Error, Result};
use crate::model::Model;

/// The ratios of direction `k` over the samples analyzed.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct RatioStatistics {
    /// The direction, `1..=m` (eigenvalues sorted largest first).
    pub k: usize,
    /// Smallest ratio (`None` when no sample could be analyzed).
    pub min: Option<f64>,
    /// The median ratio (the upper median for an even count).
    pub median: Option<f64>,
    /// Largest ratio.
    pub max: Option<f64>,
    /// Share of the analyzed samples whose ratio is within 1 % of Theorem 1's lower
    /// bound (`ratio ≤ 1.01 · bound`).
    pub share_bound_tight: f64,
}

/// What [`MacroMini::sample_theorem1`] returns.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Theorem1Statistics {
    /// Configurations drawn.
    pub samples: usize,
    /// Configurations analyzed (the others were singular).
    pub analyzed: usize,
    /// Configurations where `A`, `Λ_O` or `Λ_m(O)` was singular.
    pub singular: usize,
    /// Per direction `k`.
    pub ratio_stats: Vec<RatioStatistics>,
    /// Smallest ratio over all directions and samples (Theorem 1: ≥ its bound).
    pub min_ratio: Option<f64>,
    /// Largest ratio over all directions and samples (Theorem 1: ≤ 1).
    pub max_ratio: Option<f64>,
    /// Smallest `ratio − lower bound` (Theorem 1: ≥ 0).
    pub min_margin: Option<f64>,
    /// Largest Eq. 5 residual.
    pub max_eq5_residual: Option<f64>,
}

/// The most configurations [`MacroMini::sample_theorem1`] draws (its ratios are kept to
/// take their medians: m·8 bytes a sample).
pub const MAX_SAMPLES: usize = 10_000_000;

impl MacroMini {
    /// Analyzes `samples` configurations of `model` drawn by
    /// [`Model::random_configuration`] from `rng` and summarizes Theorem 1 over them.
    /// Singular configurations are counted, not fatal; `samples = 0` is an error.
    /// Allocates (the per-sample ratios are kept to find the medians).
    pub fn sample_theorem1<R: Rng + ?Sized>(
        &mut self,
        model: &Model,
        data: &mut Data,
        samples: usize,
        rng: &mut R,
    ) -> Result<Theorem1Statistics> {
        self.sample_theorem1_until(model, data, samples, rng, &mut || false)
    }

    /// [`MacroMini::sample_theorem1`], asking `stop` every 4,096 samples whether to end
    /// early (a caller's Ctrl-C): `Err(InvalidState)` "interrupted" when it says so.
    pub fn sample_theorem1_until<R: Rng + ?Sized>(
        &mut self,
        model: &Model,
        data: &mut Data,
        samples: usize,
        rng: &mut R,
        stop: &mut dyn FnMut() -> bool,
    ) -> Result<Theorem1Statistics> {
        if samples == 0 || samples > MAX_SAMPLES {
            return Err(Error::InvalidState {
                what: format!("the number of samples must be in 1..={MAX_SAMPLES}, got {samples}"),
            });
        }
        let m = self.dim();
        let mut ratios: Vec<Vec<f64>> = vec![Vec::with_capacity(samples); m];
        let mut tight = vec![0usize; m];
        let (mut singular, mut min_margin, mut eq5) = (0, f64::INFINITY, 0.0f64);
        for i in 0..samples {
            if i % 4096 == 4095 && stop() {
                return Err(Error::InvalidState {
                    what: format!("interrupted after {i} of {samples} samples"),
                });
            }
            let q = model.random_configuration(rng);
            match self.analyze(model, data, &q) {
                Ok(a) => {
                    for k in 0..m {
                        ratios[k].push(a.ratios[k]);
                        if a.ratios[k] <= 1.01 * a.lower_bounds[k] {
                            tight[k] += 1;
                        }
                        min_margin = min_margin.min(a.ratios[k] - a.lower_bounds[k]);
                    }
                    eq5 = eq5.max(a.eq5_residual);
                }
                Err(Error::Singular { .. }) => singular += 1,
                Err(e) => return Err(e),
            }
        }
        let analyzed = samples - singular;
        let some = |x: f64| (analyzed > 0).then_some(x);
        let ratio_stats: Vec<RatioStatistics> = ratios
            .iter_mut()
            .enumerate()
            .map(|(k, r)| {
                r.sort_by(|a, b| a.total_cmp(b));
                RatioStatistics {
                    k: k + 1,
                    min: r.first().copied(),
                    median: r.get(r.len() / 2).copied(),
                    max: r.last().copied(),
                    share_bound_tight: tight[k] as f64 / analyzed.max(1) as f64,
                }
            })
            .collect();
        let fold = |f: fn(&RatioStatistics) -> Option<f64>, pick: fn(f64, f64) -> f64| {
            ratio_stats.iter().filter_map(f).reduce(pick)
        };
        Ok(Theorem1Statistics {
            samples,
            analyzed,
            singular,
            min_ratio: fold(|s| s.min, f64::min),
            max_ratio: fold(|s| s.max, f64::max),
            min_margin: some(min_margin),
            max_eq5_residual: some(eq5),
            ratio_stats,
        })
    }
}
