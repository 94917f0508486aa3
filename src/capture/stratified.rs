//! Stratified sampling of a capture probability to a stated precision.
//!
//! The captured starts fill a core of the sampled volume (small radii, for aggregates that follow
//! the fluid also a band of heights), so plain Monte Carlo spends most samples where the outcome
//! is certain. Here the two uniforms that set the start radius and height are split into
//! strata: the radial one (the cumulative volume fraction `u` of the start radius) into
//! `radial_strata` equal intervals, the first of which is split again into `axis_strata`
//! intervals halving toward the axis (so that a core of captures far smaller than `1/K` is
//! resolved), the height into `height_strata` equal intervals; a stratum's weight `w_s` is its
//! share of the volume. A pilot of
//! `pilot_per_stratum` samples in each stratum estimates its capture fraction; then rounds of
//! allocation add samples until the half-width of the 95 % interval of `p = sum_s w k_s/n_s` is
//! at most the relative precision asked for, or the sample budget is spent. Strata wholly inside
//! or outside the captured region then cost little beyond their pilot.
//!
//! The interval is the normal one of the stratified estimator, `p +- 1.96 sqrt(sum_s w^2
//! p~_s (1 - p~_s) / n_s)`, with `p~_s = (k_s + 1/2)/(n_s + 1)` (Jeffreys' posterior mean), so
//! that a stratum with no captures or only captures so far still carries a variance, of order
//! `1/(2 n_s^2)`. With no capture at all it is Wilson's interval of 0 in `n` samples. Each
//! round allocates the samples of least total that bring that variance to the target, with
//! equal marginal variance reduction in every stratum (a mixed stratum's variance falls as
//! `1/n`, a pure one's as `1/n^2`). Stopping when the precision is reached is a sequential
//! rule; the coverage of the interval and the agreement with plain sampling are checked in the
//! tests below and in `tests/capture.rs`.
//!
//! Each sample has its own random stream (stratum and index in the stratum), and the
//! allocation depends only on the counts, so the result is the same on any thread count.

use crate::error::{Error, Result};
use rayon::prelude::*;

/// z of the two-sided 95 % normal interval.
const Z95: f64 = 1.959_963_984_540_054;

/// How precisely a capture probability is sampled.
#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct Precision {
    /// Largest half-width of the 95 % interval over the estimate (0.05: +-5 % of P_S).
    pub relative_half_width: f64,
    /// Most samples spent on one case.
    pub max_samples: usize,
    /// Strata of the start radius (in its cumulative volume fraction).
    pub radial_strata: usize,
    /// Strata of the start height in the gap.
    pub height_strata: usize,
    /// Strata halving toward the axis inside the first radial stratum (0: none).
    pub axis_strata: usize,
    /// Samples of each stratum in the pilot round.
    pub pilot_per_stratum: usize,
}

impl Default for Precision {
    /// +-5 % at 95 %, at most 4e5 samples, 8 radial strata with 14 more halving toward the axis,
    /// one height stratum, a pilot of 32 per stratum (704). Fewer, wider outer strata cost less
    /// where captures are rare (an empty stratum's variance bound falls only as its samples
    /// grow), the strata at the axis resolve a small core of captures (measured on the default
    /// case and a case with P_S = 0.003: 3 600 and 88 000 samples, against 8 800 and 223 000
    /// with 32 + 10 radial and 2 height strata).
    fn default() -> Self {
        Self {
            relative_half_width: 0.05,
            max_samples: 400_000,
            radial_strata: 8,
            height_strata: 1,
            axis_strata: 14,
            pilot_per_stratum: 32,
        }
    }
}

impl Precision {
    /// Checks every field; the error names the field and the value.
    pub fn validate(&self) -> Result<()> {
        if !(self.relative_half_width > 0.0 && self.relative_half_width < 1.0) {
            return Err(Error::input(format!(
                "--precision {}: the relative half-width must lie in (0, 1)",
                self.relative_half_width
            )));
        }
        let strata = (self.radial_strata + self.axis_strata) * self.height_strata;
        if self.radial_strata == 0 || self.height_strata == 0 || strata > 1 << 16 {
            return Err(Error::input(format!(
                "strata ({} + {}) x {}: need 1 to 65536 strata",
                self.radial_strata, self.axis_strata, self.height_strata
            )));
        }
        if self.pilot_per_stratum < 2 {
            return Err(Error::input(format!(
                "pilot_per_stratum {}: need at least 2 samples per stratum",
                self.pilot_per_stratum
            )));
        }
        if self.max_samples < strata * self.pilot_per_stratum {
            return Err(Error::input(format!(
                "--max-samples {}: below the pilot of {} strata x {} samples",
                self.max_samples, strata, self.pilot_per_stratum
            )));
        }
        Ok(())
    }
}

/// Edges of the radial strata in the cumulative volume fraction, ascending from 0 to 1.
fn radial_edges(pr: &Precision) -> Vec<f64> {
    let first = 1.0 / pr.radial_strata as f64;
    let mut e = vec![0.0];
    e.extend(
        (0..pr.axis_strata)
            .rev()
            .map(|k| first * 0.5f64.powi(k as i32 + 1)),
    );
    e.extend((1..=pr.radial_strata).map(|k| k as f64 / pr.radial_strata as f64));
    e
}

/// Which sample to draw: its random stream and its stratum.
#[derive(Debug, Clone, Copy)]
pub struct Stream {
    /// Random stream of the sample (stratum and index in it).
    pub index: u64,
    radial: [f64; 2],
    height: usize,
    height_strata: usize,
}

impl Stream {
    /// Maps three uniforms in [0, 1) to the sample's stratum: `u[0]` (radius) and `u[2]`
    /// (height) into their stratum's interval, `u[1]` (azimuth) unchanged.
    pub fn uniforms(&self, u: [f64; 3]) -> [f64; 3] {
        [
            self.radial[0] + u[0] * (self.radial[1] - self.radial[0]),
            u[1],
            (self.height as f64 + u[2]) / self.height_strata as f64,
        ]
    }
}

/// The outcome of one sample.
#[derive(Debug, Clone, Copy)]
pub struct Sample {
    /// Captured.
    pub captured: bool,
    /// Energy share at capture (0 if not captured).
    pub energy_share: f64,
    /// Started in the outer 10 % of the sampled radius.
    pub near_margin: bool,
    /// Smallest `(h_local - x)/x` along the path (0 if captured).
    pub closest: f64,
}

/// The stratified estimate.
#[derive(Debug, Clone, Copy)]
pub struct Summary {
    /// Samples spent.
    pub samples: usize,
    /// Samples captured.
    pub captured: usize,
    /// Capture fraction of the sampled volume.
    pub mean: f64,
    /// Its 95 % interval.
    pub ci95: [f64; 2],
    /// Capture-weighted mean energy share.
    pub energy_share_mean: f64,
    /// Share of the captured (by weight) that started near the margin.
    pub near_margin_share: f64,
    /// Mean smallest approach over all samples (by weight).
    pub closest_mean: f64,
    /// Strata used.
    pub strata: usize,
    /// The precision was reached within the budget.
    pub met: bool,
}

#[derive(Debug, Clone, Copy, Default)]
struct Tally {
    n: usize,
    k: usize,
    share: f64,
    near: usize,
    closest: f64,
}

impl Tally {
    /// Jeffreys' posterior mean of the stratum's capture fraction, `(k + 1/2)/(n + 1)`.
    fn jeffreys(&self) -> f64 {
        (self.k as f64 + 0.5) / (self.n as f64 + 1.0)
    }

    /// No capture, or only captures, so far.
    fn pure(&self) -> bool {
        self.k == 0 || self.k == self.n
    }

    /// Variance of the stratum's mean with `n` samples if its outcomes keep their pattern:
    /// `p~ (1 - p~)/n` with `p~` from the counts now (mixed), or from `n` pure outcomes.
    fn projected_variance(&self, n: f64) -> f64 {
        let p = if self.pure() {
            0.5 / (n + 1.0)
        } else {
            self.jeffreys()
        };
        p * (1.0 - p) / n
    }

    /// The samples that make the marginal variance reduction `-dV/dn` equal `lambda` (for a
    /// stratum of weight `w`): `w sqrt(v/lambda)` when mixed, `(w^2/(2 lambda))^(1/3)` when
    /// pure (`V ~ 1/(2 n^2)`); never fewer than it has.
    fn allocation(&self, w: f64, lambda: f64) -> f64 {
        let n = if self.pure() {
            (w * w / (2.0 * lambda)).cbrt()
        } else {
            let p = self.jeffreys();
            w * (p * (1.0 - p) / lambda).sqrt()
        };
        n.max(self.n as f64)
    }
}

/// Samples `draw` in strata until the precision of `pr` is met (see the module doc).
pub fn run(pr: &Precision, draw: impl Fn(Stream) -> Sample + Sync) -> Summary {
    let edges = radial_edges(pr);
    let (kr, kz) = (edges.len() - 1, pr.height_strata);
    let strata = kr * kz;
    let weights: Vec<f64> = (0..strata)
        .map(|s| (edges[s / kz + 1] - edges[s / kz]) / kz as f64)
        .collect();
    let mut t = vec![Tally::default(); strata];
    let mut want: Vec<usize> = vec![pr.pilot_per_stratum; strata];
    let stream = |s: usize, i: usize| Stream {
        index: ((s as u64) << 40) | i as u64,
        radial: [edges[s / kz], edges[s / kz + 1]],
        height: s % kz,
        height_strata: kz,
    };
    let stats = |t: &[Tally]| {
        let mean: f64 = t
            .iter()
            .zip(&weights)
            .map(|(x, w)| w * x.k as f64 / x.n as f64)
            .sum();
        let var: f64 = t
            .iter()
            .zip(&weights)
            .map(|(x, w)| w * w * x.projected_variance(x.n as f64))
            .sum();
        (mean, Z95 * var.sqrt())
    };
    let mut met = false;
    for _round in 0..64 {
        let jobs: Vec<(usize, usize)> = (0..strata)
            .flat_map(|s| (t[s].n..want[s]).map(move |i| (s, i)))
            .collect();
        let out: Vec<Sample> = jobs.par_iter().map(|&(s, i)| draw(stream(s, i))).collect();
        for (&(s, _), o) in jobs.iter().zip(&out) {
            let x = &mut t[s];
            x.n += 1;
            x.closest += o.closest;
            if o.captured {
                x.k += 1;
                x.share += o.energy_share;
                x.near += usize::from(o.near_margin);
            }
        }
        let total: usize = t.iter().map(|x| x.n).sum();
        let (mean, half) = stats(&t);
        if mean > 0.0 && half <= pr.relative_half_width * mean {
            met = true;
            break;
        }
        if total >= pr.max_samples {
            break;
        }
        if mean == 0.0 {
            // Nothing captured yet: four times the samples, evenly.
            let n = (4 * total).min(pr.max_samples) / strata;
            want.iter_mut().zip(&t).for_each(|(m, x)| *m = n.max(x.n));
        } else {
            // The allocation of least total that reaches the variance asked for: equal
            // marginal reduction lambda in every stratum, lambda found by bisection in log.
            let target = (pr.relative_half_width * mean / Z95).powi(2);
            let at = |lambda: f64| -> (f64, f64) {
                let (mut var, mut n_sum) = (0.0, 0.0);
                for (x, &w) in t.iter().zip(&weights) {
                    let n = x.allocation(w, lambda);
                    var += w * w * x.projected_variance(n);
                    n_sum += n;
                }
                (var, n_sum)
            };
            let (mut lo, mut hi) = (1e-30f64.ln(), 1.0f64.ln());
            for _ in 0..100 {
                let mid = 0.5 * (lo + hi);
                let (var, n_sum) = at(mid.exp());
                // Smaller lambda: more samples, less variance.
                if var > target && n_sum < pr.max_samples as f64 {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            let lambda = lo.exp();
            let grow = (1.1 * total as f64).min(pr.max_samples as f64);
            let n_sum = at(lambda).1.max(grow);
            let scale = n_sum / at(lambda).1;
            for ((m, x), &w) in want.iter_mut().zip(&t).zip(&weights) {
                *m = ((x.allocation(w, lambda) * scale).ceil() as usize).max(x.n);
            }
        }
        // Keep the budget: trim the additions from the last strata.
        let added: usize = want.iter().zip(&t).map(|(&m, x)| m - x.n).sum();
        let mut over = (total + added).saturating_sub(pr.max_samples);
        for s in (0..strata).rev() {
            if over == 0 {
                break;
            }
            let cut = over.min(want[s] - t[s].n);
            want[s] -= cut;
            over -= cut;
        }
        if want.iter().zip(&t).all(|(&n, x)| n == x.n) {
            break;
        }
    }
    let samples: usize = t.iter().map(|x| x.n).sum();
    let captured: usize = t.iter().map(|x| x.k).sum();
    let (mean, half) = stats(&t);
    let ci95 = if captured == 0 {
        super::wilson_interval(0, samples)
    } else {
        [(mean - half).max(0.0), (mean + half).min(1.0)]
    };
    let by_weight = |f: &dyn Fn(&Tally) -> f64| -> f64 {
        t.iter()
            .zip(&weights)
            .map(|(x, w)| w * f(x) / x.n as f64)
            .sum::<f64>()
    };
    let (share, near) = if mean > 0.0 {
        (
            by_weight(&|x| x.share) / mean,
            by_weight(&|x| x.near as f64) / mean,
        )
    } else {
        (0.0, 0.0)
    };
    Summary {
        samples,
        captured,
        mean,
        ci95,
        energy_share_mean: share,
        near_margin_share: near,
        closest_mean: by_weight(&|x| x.closest),
        strata,
        met,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// A known probability: captured where `u0 < 0.3 (1 - u2/2)` (a core of radii narrowing
    /// with height), `P = 0.3 x 3/4 = 0.225`.
    fn core(pr: &Precision, seed: u64) -> Summary {
        run(pr, |s| {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            rng.set_stream(s.index);
            let u = s.uniforms([rng.gen(), rng.gen(), rng.gen()]);
            Sample {
                captured: u[0] < 0.3 * (1.0 - 0.5 * u[2]),
                energy_share: 1.0,
                near_margin: false,
                closest: 0.0,
            }
        })
    }

    #[test]
    fn a_core_region_is_sampled_to_the_precision_and_its_interval_covers_the_truth() {
        let pr = Precision::default();
        let truth = 0.225;
        let (mut covered, mut most) = (0, 0);
        let runs = 200;
        for seed in 0..runs {
            let s = core(&pr, seed);
            assert!(s.met, "seed {seed}");
            assert!((s.ci95[1] - s.ci95[0]) / 2.0 <= 0.05 * s.mean + 1e-15);
            assert!((s.energy_share_mean - 1.0).abs() < 1e-12);
            covered += usize::from(s.ci95[0] <= truth && truth <= s.ci95[1]);
            most = most.max(s.samples);
        }
        // Nominal coverage 95 %; 200 runs put a 95 % coverage at 190 +- 6 (binomial sd 3),
        // so 180 rejects an interval that covers less than about 92 %.
        assert!(
            covered >= 180,
            "{covered} of {runs} intervals hold the truth"
        );
        // Plain sampling needs (1.96/0.05)^2 (1 - p)/p = 5 300 samples for this precision.
        assert!(most < 5_300, "{most} samples");
    }

    #[test]
    fn nothing_captured_gives_wilsons_interval_and_spends_the_budget() {
        let pr = Precision {
            max_samples: 5_000,
            ..Default::default()
        };
        let s = run(&pr, |_| Sample {
            captured: false,
            energy_share: 0.0,
            near_margin: false,
            closest: 1.0,
        });
        assert!(!s.met && s.mean == 0.0);
        // Whole samples per stratum, within one per stratum of the budget.
        assert!(
            s.samples <= 5_000 && s.samples > 5_000 - 64,
            "{}",
            s.samples
        );
        assert_eq!(s.ci95, super::super::wilson_interval(0, s.samples));
        assert!((s.closest_mean - 1.0).abs() < 1e-12);
    }
}
