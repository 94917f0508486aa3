//! The stressing model (DESIGN 3.5a, `docs/stressing_model.md`): what an aggregate caught in a
//! logged mill contact receives.
//!
//! A contact of kind c (bead-bead, bead-chamber, bead-stirrer) has the reduced radius `R`
//! (`R1 R2/(R1+R2)`; the bead's radius against a flat wall), reduced mass `m*`, contact modulus
//! `E* = 1/((1-nu1^2)/E1 + (1-nu2^2)/E2)` (real moduli) and the normal onset energy
//! `SE = 1/2 m* v_n^2` that the mill DEM logs (after its squeeze-film deceleration). At the
//! closest approach the Hertz overlap is `delta = (15 SE / (8 E* sqrt R))^(2/5)`, the contact
//! radius `a = sqrt(R delta)`, and the surface gap at lateral offset r is zero for `r <= a` and
//! (Johnson 1985, Contact Mechanics, section 4.2)
//! `h(r) = [a sqrt(r^2 - a^2) - (2 a^2 - r^2) arccos(a/r)] / (pi R)` for `r > a`,
//! which tends to `r^2/(2R) - delta` far from the contact.
//!
//! An aggregate of capture size `x` is caught where the undeformed gap `r^2/(2R)` is below x:
//! the active volume `V_act = int_0^{r_x} 2 pi r r^2/(2R) dr = pi R x^2` (`r_x^2 = 2 R x`;
//! `(pi/4) d x^2` for two equal beads, twice that against a wall). Captured aggregates are taken
//! uniformly in that volume: the offset density is `2u du` in `u = r^2/(2 R x)`. At offset r an
//! aggregate of height H is compressed to the strain `eps_geo = 1 - h(r)/H` (0 when h >= H) if
//! the beads have the energy for it; the work the DEM measured to reach a strain, `W(eps)`, is
//! the energy check: it receives `eps = min(eps_geo, W^-1(SE))`. Heavy mill beads
//! (`SE >> W`) are displacement-controlled, light beads energy-limited, and the cross-over
//! follows from the same `SE`, `W` and gap.

use reduced_models::NodeCurves;

/// The geometry and mechanics of one kind of mill contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactGeometry {
    /// Reduced radius of curvature `R` (m).
    pub r_eff_m: f64,
    /// Reduced mass `m*` (kg).
    pub m_eff_kg: f64,
    /// Contact modulus `E*` (Pa).
    pub e_star_pa: f64,
    /// Diameter of the equal-bead pair with the same `R` (`4 R`, m): the capture table's bead
    /// diameter for this contact (the squeeze flow depends on the gap `r^2/(2R)`).
    pub capture_diameter_m: f64,
}

impl ContactGeometry {
    /// Two equal beads of diameter `d_m` (m), density (kg/m^3), Young's modulus (Pa), Poisson.
    pub fn bead_bead(d_m: f64, density_kg_m3: f64, youngs_pa: f64, poisson: f64) -> Self {
        let m = density_kg_m3 * std::f64::consts::PI / 6.0 * d_m.powi(3);
        let e_star = 1.0 / (2.0 * (1.0 - poisson * poisson) / youngs_pa);
        Self {
            r_eff_m: d_m / 4.0,
            m_eff_kg: m / 2.0,
            e_star_pa: e_star,
            capture_diameter_m: d_m,
        }
    }

    /// A bead of diameter `d_m` against a flat wall (chamber or stirrer) that does not move
    /// along the normal with the impact: `R = d/2`, `m* = m`; moduli of bead and wall (Pa).
    pub fn bead_wall(
        d_m: f64,
        density_kg_m3: f64,
        bead_youngs_pa: f64,
        bead_poisson: f64,
        wall_youngs_pa: f64,
        wall_poisson: f64,
    ) -> Self {
        let m = density_kg_m3 * std::f64::consts::PI / 6.0 * d_m.powi(3);
        let e_star = 1.0
            / ((1.0 - bead_poisson * bead_poisson) / bead_youngs_pa
                + (1.0 - wall_poisson * wall_poisson) / wall_youngs_pa);
        Self {
            r_eff_m: d_m / 2.0,
            m_eff_kg: m,
            e_star_pa: e_star,
            capture_diameter_m: 2.0 * d_m,
        }
    }

    /// Normal onset velocity of a contact of normal energy `se_j` (m/s).
    pub fn velocity_m_s(&self, se_j: f64) -> f64 {
        (2.0 * se_j / self.m_eff_kg).sqrt()
    }

    /// Largest Hertz overlap when the whole normal energy `se_j` (J) is stored elastically:
    /// `(8/15) E* sqrt(R) delta^(5/2) = SE` (m).
    pub fn max_overlap_m(&self, se_j: f64) -> f64 {
        (15.0 * se_j.max(0.0) / (8.0 * self.e_star_pa * self.r_eff_m.sqrt())).powf(0.4)
    }

    /// Active volume `pi R x^2` of an aggregate of capture size `x_m` (m^3).
    pub fn active_volume_m3(&self, x_m: f64) -> f64 {
        std::f64::consts::PI * self.r_eff_m * x_m * x_m
    }

    /// Surface gap (m) at lateral offset `r_m` from the line of centres at overlap `delta_m`.
    pub fn gap_m(&self, r_m: f64, delta_m: f64) -> f64 {
        hertz_gap(r_m, delta_m, self.r_eff_m)
    }
}

/// The Hertz surface separation at offset `r` (m) for overlap `delta` (m) and reduced radius `R`
/// (m): 0 inside the contact radius `a = sqrt(R delta)`, Johnson's expression outside it (the
/// undeformed `r^2/(2R)` when `delta = 0`).
pub fn hertz_gap(r: f64, delta: f64, r_eff: f64) -> f64 {
    if delta <= 0.0 {
        return r * r / (2.0 * r_eff);
    }
    let a2 = r_eff * delta;
    let a = a2.sqrt();
    if r <= a {
        return 0.0;
    }
    let h = (a * (r * r - a2).sqrt() - (2.0 * a2 - r * r) * (a / r).acos())
        / (std::f64::consts::PI * r_eff);
    h.max(0.0)
}

/// Offsets of the quadrature over the active volume: midpoints in `u = r^2/(2 R x)`.
pub const OFFSET_POINTS: usize = 256;

/// What the aggregates caught in one contact receive, averaged over their offsets.
#[derive(Debug, Clone, PartialEq)]
pub struct Received {
    /// Mean `P_B` over the offsets (1).
    pub p_b: f64,
    /// The part of `p_b` from strains above the table's top strain node, where `P_B` there is
    /// below 1, from the runs that had not stopped at their monolayer by then (their state
    /// beyond is not measured: outside the table) (1).
    pub p_b_outside: f64,
    /// `p_b` split over the strain nodes (the fragment distributions to mix): sums to `p_b`.
    pub strain_node_weights: Vec<f64>,
    /// Mean received strain (1).
    pub mean_strain: f64,
    /// Share of the offsets where the energy, not the gap, set the strain (1).
    pub energy_limited_share: f64,
}

/// Averages `P_B` over the offsets of the captured aggregates in one contact of geometry `g`
/// and normal energy `se_j` (J), for capture size `size_m` (m) and the node curves `c` (its
/// height, `P_B(eps)`, `W(eps)`).
pub fn receive(g: &ContactGeometry, se_j: f64, size_m: f64, c: &NodeCurves) -> Received {
    let nq = c.strain.len();
    let mut weights = vec![0.0; nq];
    let delta = g.max_overlap_m(se_j);
    // The energy limit: the strain at which the aggregate has taken the whole normal energy.
    let eps_energy = c.strain_of_work(se_j);
    let top = c.strain[nq - 1];
    // Every run broken at the top node (a blend of ones may round to 1 - 1e-16).
    let saturated = c.p_b[nq - 1] >= 1.0 - 1e-12;
    let (mut p, mut p_out, mut e_mean, mut limited) = (0.0, 0.0, 0.0, 0.0);
    let du = 1.0 / OFFSET_POINTS as f64;
    for k in 0..OFFSET_POINTS {
        let u = (k as f64 + 0.5) * du;
        let w = 2.0 * u * du;
        let r = (2.0 * g.r_eff_m * size_m * u).sqrt();
        let h = g.gap_m(r, delta);
        let eps_geo = (1.0 - h / c.height_m).clamp(0.0, 1.0);
        let eps = match eps_energy {
            Some(e) if e < eps_geo => {
                limited += w;
                e
            }
            _ => eps_geo,
        };
        let pb = c.p_b_at(eps);
        p += w * pb;
        e_mean += w * eps;
        if eps > top && !saturated {
            p_out += w * pb * (1.0 - c.settled_top);
        }
        for (i, f) in c.fragment_weights(eps) {
            weights[i] += w * pb * f;
        }
    }
    Received {
        p_b: p,
        p_b_outside: p_out,
        strain_node_weights: weights,
        mean_strain: e_mean,
        energy_limited_share: limited,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hertz_gap_is_continuous_and_tends_to_the_rigid_gap() {
        let (r_eff, delta): (f64, f64) = (7.5e-4, 4e-7);
        let a = (r_eff * delta).sqrt();
        // Zero at the contact edge (the expression's first term and arccos(1) vanish).
        assert_eq!(hertz_gap(a, delta, r_eff), 0.0);
        assert!(hertz_gap(a * (1.0 + 1e-9), delta, r_eff) < 1e-15);
        // Far out: r^2/(2R) - delta + (4/3) a^3/(pi R r) + O(a^5/r^3) (Johnson's series).
        for f in [10.0, 30.0, 100.0] {
            let r = f * a;
            let far = r * r / (2.0 * r_eff) - delta
                + 4.0 * a.powi(3) / (3.0 * std::f64::consts::PI * r_eff * r);
            let h = hertz_gap(r, delta, r_eff);
            // The next term is O(a^5/(R r^3)); relative to delta it is ~f^-3.
            // The next term, (2/15) a^5/(pi R r^3) = 0.042 delta/f^3, is what is left.
            assert!(
                (h - far).abs() < 0.1 * delta / (f * f * f),
                "f {f}: {h} vs {far}"
            );
        }
        // Monotone outside the contact.
        let mut last = 0.0;
        for k in 1..200 {
            let h = hertz_gap(a * (1.0 + 0.05 * k as f64), delta, r_eff);
            assert!(h > last);
            last = h;
        }
    }

    #[test]
    fn hertz_overlap_stores_the_energy() {
        let g = ContactGeometry::bead_bead(3e-3, 6000.0, 2e11, 0.3);
        let se = 2e-7;
        let d = g.max_overlap_m(se);
        let u = 8.0 / 15.0 * g.e_star_pa * g.r_eff_m.sqrt() * d.powf(2.5);
        assert!((u / se - 1.0).abs() < 1e-14);
        // Two equal beads: V_act = (pi/4) d x^2; a bead on a wall: twice that.
        let x = 3e-6;
        let vbb = std::f64::consts::FRAC_PI_4 * 3e-3 * x * x;
        assert!((g.active_volume_m3(x) / vbb - 1.0).abs() < 1e-15);
        let w = ContactGeometry::bead_wall(3e-3, 6000.0, 2e11, 0.3, 2e11, 0.3);
        assert!((w.active_volume_m3(x) / vbb - 2.0).abs() < 1e-15);
    }
}
