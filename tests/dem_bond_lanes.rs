//! The batched (four bonds at a time) LIGGGHTS bond law gives the numbers of the one-bond law
//! to the last bit: forces, torques, stresses, energies, breaks and the updated history, over
//! random states (stretched and compressed, spinning, with and without history, breaking and
//! not), with broken bonds and a partial last block.

use comminute::dem::bond::{
    BlockTopology, BondEnds, BondHistory, BondLaw, BondResponse, BondState, ConstantTable,
    HistoryBlock, LiggghtsGran, SphereView, LANES,
};
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};

fn vec3(rng: &mut impl Rng, s: f64) -> Vector3<f64> {
    Vector3::new(
        rng.gen_range(-s..s),
        rng.gen_range(-s..s),
        rng.gen_range(-s..s),
    )
}

/// Bitwise equality of two f64 (NaN never expected).
fn same(a: f64, b: f64, what: &str) {
    assert_eq!(a.to_bits(), b.to_bits(), "{what}: {a:e} vs {b:e}");
}

fn same_v(a: &Vector3<f64>, b: &Vector3<f64>, what: &str) {
    for c in 0..3 {
        same(a[c], b[c], what);
    }
}

#[test]
fn four_bonds_at_once_give_the_one_bond_numbers() {
    let law = LiggghtsGran::REFERENCE_CASES;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let (mut breaks, mut evaluated) = (0, 0);
    for trial in 0..400 {
        // 1..=LANES bonds between 2 LANES spheres of radius 0.4-0.6 mm.
        let nb = 1 + trial % LANES;
        let n = 2 * LANES;
        let radius: Vec<f64> = (0..n).map(|_| rng.gen_range(0.4e-3..0.6e-3)).collect();
        let mass: Vec<f64> = radius
            .iter()
            .map(|r| 2500.0 * 4.0 / 3.0 * std::f64::consts::PI * r * r * r)
            .collect();
        let pos: Vec<Vector3<f64>> = (0..n).map(|_| vec3(&mut rng, 1e-3)).collect();
        let vel: Vec<Vector3<f64>> = (0..n).map(|_| vec3(&mut rng, 1.0)).collect();
        let omega: Vec<Vector3<f64>> = (0..n).map(|_| vec3(&mut rng, 3e3)).collect();
        let (mut bi, mut bj, mut l0) = (Vec::new(), Vec::new(), Vec::new());
        let mut table = <LiggghtsGran as BondLaw>::Table::default();
        let mut block = HistoryBlock::default();
        let mut active = [false; LANES];
        for k in 0..nb {
            let (i, j) = (2 * k, 2 * k + 1);
            let r = (pos[i] - pos[j]).norm();
            // Stretch or compression up to 0.5 %: some bonds break, most do not.
            let len = r * (1.0 + rng.gen_range(-5e-3..5e-3));
            bi.push(i as u32);
            bj.push(j as u32);
            l0.push(len);
            table.push_bond(law.constants(radius[i], radius[j], mass[i], mass[j], len));
            // History: none (first step), or stored forces and moments of bond size.
            if rng.gen_bool(0.8) {
                block.set(
                    k,
                    &BondState {
                        ft: vec3(&mut rng, 1.0),
                        mn: if rng.gen_bool(0.9) {
                            vec3(&mut rng, 1e-4)
                        } else {
                            Vector3::zeros()
                        },
                        mt: vec3(&mut rng, 1e-4),
                        n_prev: Vector3::zeros(),
                    },
                );
            }
            active[k] = rng.gen_bool(0.9);
        }
        let before = block;
        let spheres = SphereView {
            pos: &pos,
            vel: &vel,
            omega: &omega,
            radius: &radius,
        };
        let topo = BlockTopology {
            i: &bi,
            j: &bj,
            l0: &l0,
            active,
        };
        let dt = 1e-8;
        let mut got: Vec<(usize, BondResponse)> = Vec::new();
        law.evaluate_block(&table, 0, topo, &spheres, &mut block, dt, |k, r| {
            got.push((k, *r))
        });
        let expected_lanes: Vec<usize> = (0..nb).filter(|&k| active[k]).collect();
        assert_eq!(
            got.iter().map(|g| g.0).collect::<Vec<_>>(),
            expected_lanes,
            "lanes handed over, in order"
        );
        for (k, res) in &got {
            let k = *k;
            let (i, j) = (bi[k] as usize, bj[k] as usize);
            let ends = BondEnds {
                d: pos[i] - pos[j],
                v_rel: vel[i] - vel[j],
                omega_i: omega[i],
                omega_j: omega[j],
                r_i: radius[i],
                r_j: radius[j],
            };
            let mut s = before.get(k);
            let one = law.evaluate(
                &table.get(k),
                &ends,
                BondHistory {
                    l0: l0[k],
                    ft: &mut s.ft,
                    mn: &mut s.mn,
                    mt: &mut s.mt,
                    n_prev: &mut s.n_prev,
                },
                dt,
            );
            same_v(&res.force_i, &one.force_i, "force");
            same_v(&res.torque_i, &one.torque_i, "torque i");
            same_v(&res.torque_j, &one.torque_j, "torque j");
            same(res.sigma, one.sigma, "sigma");
            same(res.tau, one.tau, "tau");
            same(res.elastic_energy, one.elastic_energy, "elastic energy");
            same(res.dissipated, one.dissipated, "dissipated");
            assert_eq!(res.broke, one.broke);
            let h = block.get(k);
            same_v(&h.ft, &s.ft, "shear force history");
            same_v(&h.mn, &s.mn, "twisting moment history");
            same_v(&h.mt, &s.mt, "bending moment history");
            breaks += usize::from(one.broke.is_some());
            evaluated += 1;
        }
        // Lanes not evaluated (broken bonds, past the last bond) keep their history.
        for k in (0..LANES).filter(|&k| k >= nb || !active[k]) {
            assert_eq!(block.get(k), before.get(k), "lane {k} not evaluated");
        }
    }
    // Both outcomes were exercised.
    assert!(
        breaks > 20 && breaks < evaluated - 20,
        "{breaks} of {evaluated} broke"
    );
}
