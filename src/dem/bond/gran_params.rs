//! The parameters of LIGGGHTS `bond_style gran` ([`LiggghtsGran`]) and the per-bond constants
//! derived from them, one bond at a time ([`GranConstants`]) and in blocks of [`LANES`] bonds
//! ([`GranTable`]), shared by the scalar law (`liggghts_gran`) and the batched one
//! (`gran_lanes`).

use super::{ConstantTable, LANES};
use nalgebra::Vector3;
use std::f64::consts::PI;

/// Parameters of a `bond_coeff` line (SI units).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LiggghtsGran {
    /// Bond radius factor ro: r_out = ro min(Ri, Rj).
    pub ro: f64,
    /// Hollow-bond factor ri: r_in = ri min(Ri, Rj) (0 = solid).
    pub ri: f64,
    /// Bond Young's modulus Yb (Pa).
    pub youngs_pa: f64,
    /// Bond shear modulus Gb (Pa).
    pub shear_pa: f64,
    /// Damping ratio beta of damp_type 1 (0 = damp_type 0).
    pub beta: f64,
    /// Tensile strength sigma_max (Pa).
    pub sigma_max_pa: f64,
    /// Shear strength tau_max (Pa).
    pub tau_max_pa: f64,
}

/// Cross-section of a bond: outer and inner radius (m), area A (m^2), polar and bending
/// moments of area J, I (m^4).
#[derive(Debug, Clone, Copy)]
pub(super) struct Section {
    pub(super) r_out: f64,
    pub(super) r_in: f64,
    pub(super) a: f64,
    pub(super) j: f64,
    pub(super) i: f64,
}

/// Per-bond constants: stiffnesses, damping coefficients and the stress factors. LIGGGHTS
/// recomputes them every step from the same inputs; computing them once gives the same numbers.
#[derive(Debug, Clone, Copy)]
pub struct GranConstants {
    pub(super) kn: f64,
    pub(super) kt: f64,
    pub(super) ktor: f64,
    pub(super) kben: f64,
    /// `2 beta sqrt(Me K)` for the four springs.
    pub(super) damp_n: f64,
    pub(super) damp_t: f64,
    pub(super) damp_tor: f64,
    pub(super) damp_ben: f64,
    pub(super) inv_a: f64,
    /// `(r_out - r_in) / J`.
    pub(super) lever_over_j: f64,
    /// `1 / (2 K)` of the shear, twisting and bending springs, for their energies.
    pub(super) half_inv_kt: f64,
    pub(super) half_inv_ktor: f64,
    pub(super) half_inv_kben: f64,
}

impl LiggghtsGran {
    /// The `bond_coeff` line of the LIGGGHTS reference cases c1, c3 and d
    /// (`1 0.5 0.0 1.0e9 4.0e8 1 0.5 1 5.0e6 5.0e6`): ro 0.5, Yb 1 GPa, Gb 0.4 GPa, beta 0.5,
    /// sigma = tau = 5 MPa. An input of those cases, used by tests and benchmarks.
    pub const REFERENCE_CASES: LiggghtsGran = LiggghtsGran {
        ro: 0.5,
        ri: 0.0,
        youngs_pa: 1e9,
        shear_pa: 4e8,
        beta: 0.5,
        sigma_max_pa: 5e6,
        tau_max_pa: 5e6,
    };

    /// The elastic force (N) on the first sphere of a bond and the bond's moment (N m), as
    /// LIGGGHTS's `compute property/local bforce*`, `btorque*` report them: the normal spring
    /// at the centre distance `d_m` (first minus second sphere, m) plus the stored shear force,
    /// and the stored twisting plus bending moment (no damping).
    pub fn elastic_load(
        &self,
        d_m: Vector3<f64>,
        r1_m: f64,
        r2_m: f64,
        l0_m: f64,
        state: &super::BondState,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let kn = self.youngs_pa * self.section(r1_m, r2_m).a / l0_m;
        let r = d_m.norm();
        let f_n = if r > 0.0 {
            -kn * (r - l0_m) * (d_m / r)
        } else {
            Vector3::zeros()
        };
        (f_n + state.ft, state.mn + state.mt)
    }

    /// The cross-section of a bond between spheres of radii `r1`, `r2` (m).
    pub(super) fn section(&self, r1: f64, r2: f64) -> Section {
        let rmin = r1.min(r2);
        let r_out = self.ro * rmin;
        let r_in = self.ri * rmin;
        let a = PI * (r_out * r_out - r_in * r_in);
        let j = PI / 2.0 * (r_out.powi(4) - r_in.powi(4));
        Section {
            r_out,
            r_in,
            a,
            j,
            i: j / 2.0,
        }
    }
}

/// The constants of [`LANES`] consecutive bonds, one array per field (see [`GranConstants`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[repr(C, align(64))]
pub struct GranBlock {
    /// Normal stiffness Kn (N/m).
    pub kn: [f64; LANES],
    /// Shear stiffness Kt (N/m).
    pub kt: [f64; LANES],
    /// Twisting stiffness Ktor (N m/rad).
    pub ktor: [f64; LANES],
    /// Bending stiffness Kben (N m/rad).
    pub kben: [f64; LANES],
    /// Normal damping coefficient `2 beta sqrt(Me Kn)` (N s/m).
    pub damp_n: [f64; LANES],
    /// Shear damping coefficient (N s/m).
    pub damp_t: [f64; LANES],
    /// Twisting damping coefficient (N m s/rad).
    pub damp_tor: [f64; LANES],
    /// Bending damping coefficient (N m s/rad).
    pub damp_ben: [f64; LANES],
    /// 1 / A (1/m^2).
    pub inv_a: [f64; LANES],
    /// (r_out - r_in) / J (1/m^3).
    pub lever_over_j: [f64; LANES],
    /// 1 / (2 Kt) (m/N).
    pub half_inv_kt: [f64; LANES],
    /// 1 / (2 Ktor) (1/(N m)).
    pub half_inv_ktor: [f64; LANES],
    /// 1 / (2 Kben) (1/(N m)).
    pub half_inv_kben: [f64; LANES],
}

/// Constants of every bond of a scene for [`LiggghtsGran`]: bond `b` in lane `b % LANES` of
/// block `b / LANES`.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GranTable {
    /// The blocks.
    pub blocks: Vec<GranBlock>,
    /// Bonds in the table.
    pub len: usize,
}

impl ConstantTable<GranConstants> for GranTable {
    fn push_bond(&mut self, c: GranConstants) {
        let k = self.len % LANES;
        if k == 0 {
            self.blocks.push(GranBlock::default());
        }
        let b = self.blocks.last_mut().expect("a block was pushed");
        b.kn[k] = c.kn;
        b.kt[k] = c.kt;
        b.ktor[k] = c.ktor;
        b.kben[k] = c.kben;
        b.damp_n[k] = c.damp_n;
        b.damp_t[k] = c.damp_t;
        b.damp_tor[k] = c.damp_tor;
        b.damp_ben[k] = c.damp_ben;
        b.inv_a[k] = c.inv_a;
        b.lever_over_j[k] = c.lever_over_j;
        b.half_inv_kt[k] = c.half_inv_kt;
        b.half_inv_ktor[k] = c.half_inv_ktor;
        b.half_inv_kben[k] = c.half_inv_kben;
        self.len += 1;
    }

    fn bonds(&self) -> usize {
        self.len
    }

    fn get(&self, b: usize) -> GranConstants {
        let (blk, k) = (&self.blocks[b / LANES], b % LANES);
        GranConstants {
            kn: blk.kn[k],
            kt: blk.kt[k],
            ktor: blk.ktor[k],
            kben: blk.kben[k],
            damp_n: blk.damp_n[k],
            damp_t: blk.damp_t[k],
            damp_tor: blk.damp_tor[k],
            damp_ben: blk.damp_ben[k],
            inv_a: blk.inv_a[k],
            lever_over_j: blk.lever_over_j[k],
            half_inv_kt: blk.half_inv_kt[k],
            half_inv_ktor: blk.half_inv_ktor[k],
            half_inv_kben: blk.half_inv_kben[k],
        }
    }

    fn clear_bonds(&mut self) {
        self.blocks.clear();
        self.len = 0;
    }
}
