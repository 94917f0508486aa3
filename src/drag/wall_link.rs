//! The wall treatment of a link from a fluid cell into a solid one: halfway bounce-back, or
//! the interpolated schemes (Bouzidi-Firdaouss-Lallemand, Ginzburg's central linear) in the local
//! form that fits the in-place AA streaming.

use super::lattice::{OPP, Q};
use serde::Serialize;

/// Wall treatment of the solid cells.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Boundary {
    /// Halfway bounce-back: wall midway between a fluid and a solid cell centre (staircase).
    Halfway,
    /// Linear interpolated bounce-back of Bouzidi, Firdaouss & Lallemand (2001).
    Bfl,
    /// Central linear interpolation of Ginzburg, Verhaeghe & d'Humieres (2008).
    Cli,
}

/// Weight of `f*_i(x - c_i)` in [`interpolated`] (0 where it is not used).
#[inline(always)]
pub(super) fn far_weight(b: Boundary, q: f64, pre_ok: bool) -> f64 {
    match b {
        Boundary::Bfl if q < 0.5 && pre_ok => 1.0 - 2.0 * q,
        Boundary::Cli if pre_ok => (1.0 - 2.0 * q) / (1.0 + 2.0 * q),
        _ => 0.0,
    }
}

/// Interpolated bounce-back for a wall at fraction `q` of the link `x -> x + c_i`, in a local
/// form: `pre[i]`, the population that arrived from `x - c_i`, stands for `f*_i(x - c_i)` (equal
/// at steady state), so everything is read at the cell itself and the scheme fits the in-place
/// AA pattern. Where `x - c_i` is solid too (a gap of one cell) the link uses the two-population
/// branch (BFL, q >= 1/2) or halfway bounce-back.
/// - BFL: `q < 1/2`: `2q f*_i(x) + (1 - 2q) f*_i(x - c_i)`;
///   `q >= 1/2`: `(f*_i(x) + (2q - 1) f*_opp(i)(x)) / (2q)`.
/// - CLI: `f*_i(x) + k (f*_i(x - c_i) - f*_opp(i)(x))`, `k = (1 - 2q)/(1 + 2q)`.
#[inline(always)]
pub(super) fn interpolated(
    b: Boundary,
    i: usize,
    q: f64,
    post: &[f64; Q],
    pre: &[f64; Q],
    pre_ok: bool,
) -> f64 {
    match b {
        Boundary::Halfway => post[i],
        Boundary::Bfl => {
            if q >= 0.5 {
                (post[i] + (2.0 * q - 1.0) * post[OPP[i]]) / (2.0 * q)
            } else if pre_ok {
                2.0 * q * post[i] + (1.0 - 2.0 * q) * pre[i]
            } else {
                post[i]
            }
        }
        Boundary::Cli => {
            if pre_ok {
                let k = (1.0 - 2.0 * q) / (1.0 + 2.0 * q);
                post[i] + k * (pre[i] - post[OPP[i]])
            } else {
                post[i]
            }
        }
    }
}
