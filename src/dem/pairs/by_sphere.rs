//! The pair forces added to the spheres on several threads, with the arithmetic of the
//! one-thread sum in pair order.
//!
//! The pair list is sorted with `i < j` in each pair, so a sphere's terms as the second sphere of
//! a pair (`(i', s)`, `i' < s`) all come before its terms as the first (`(s, j')`), and the
//! touching pairs whose first sphere lies in a block of spheres form one range of the touching
//! list. Each block of spheres adds its second-sphere terms in pair order, bucketed by a pass
//! over the touching list, then its first-sphere range: per sphere the one-thread order.

use super::PairForce;
use crate::par::SyncPtr;
use nalgebra::Vector3;
use rayon::prelude::*;

type V3 = Vector3<f64>;

/// Touching pairs per task of the bucketing passes.
const T_CHUNK: usize = 4096;

/// Spheres per block (per task of the sums).
const S_BLOCK: usize = 1024;

/// Scratch of the per-block sums (no allocation once grown).
#[derive(Debug, Default)]
pub(super) struct BlockSums {
    /// Per chunk of touching pairs and block of spheres (chunk-major): how many of the chunk's
    /// pairs have their second sphere in the block, then the first place of those in `second`.
    counts: Vec<u32>,
    /// Per block of spheres: where its entries of `second` start (blocks + 1 values).
    start: Vec<u32>,
    /// Places in the touching list, grouped by the block of the pair's second sphere, each
    /// group in pair order.
    second: Vec<u32>,
}

impl BlockSums {
    /// Adds touching pair `t`'s force `out[t].force` to its first sphere and its opposite to
    /// its second, and `-(r - half_delta) n x Ft` to the torque of each, on the rayon pool.
    /// `touching[t]` indexes `pairs`. Returns false, having added nothing, when the touching
    /// pairs are not in sorted order with `i < j` (the order [`crate::dem::neighbor`] makes).
    pub(super) fn add(
        &mut self,
        pairs: &[(u32, u32)],
        touching: &[u32],
        out: &[PairForce],
        radius: &[f64],
        force: &mut [V3],
        torque: &mut [V3],
    ) -> bool {
        let (nt, n) = (touching.len(), force.len());
        let (chunks, blocks) = (nt.div_ceil(T_CHUNK), n.div_ceil(S_BLOCK));
        let ends = |t: usize| pairs[touching[t] as usize];
        self.counts.clear();
        self.counts.resize(chunks * blocks, 0);
        // Pass 1 per chunk of touching pairs: the order checked, the second spheres counted.
        let sorted = self
            .counts
            .par_chunks_mut(blocks.max(1))
            .enumerate()
            .map(|(c, row)| {
                let t0 = c * T_CHUNK;
                let mut prev = if t0 > 0 { ends(t0 - 1).0 } else { 0 };
                let mut ok = true;
                for t in t0..(t0 + T_CHUNK).min(nt) {
                    let (i, j) = ends(t);
                    ok &= prev <= i && i < j && (j as usize) < n;
                    prev = i;
                    row[(j as usize / S_BLOCK).min(blocks - 1)] += 1;
                }
                ok
            })
            .reduce(|| true, |a, b| a && b);
        if !sorted {
            return false;
        }
        // Each block's group, and each chunk's place within it.
        self.start.clear();
        let mut at = 0u32;
        for b in 0..blocks {
            self.start.push(at);
            for c in 0..chunks {
                let m = &mut self.counts[c * blocks + b];
                let count = *m;
                *m = at;
                at += count;
            }
        }
        self.start.push(at);
        // Pass 2 per chunk: the places written into the groups, in pair order.
        self.second.clear();
        self.second.resize(nt, 0);
        let second = SyncPtr(self.second.as_mut_ptr());
        self.counts
            .par_chunks_mut(blocks.max(1))
            .enumerate()
            .for_each(|(c, row)| {
                for t in c * T_CHUNK..((c + 1) * T_CHUNK).min(nt) {
                    let place = &mut row[ends(t).1 as usize / S_BLOCK];
                    // SAFETY: the chunks' places are disjoint ranges of the groups, within `nt`.
                    unsafe { *second.get().add(*place as usize) = t as u32 };
                    *place += 1;
                }
            });
        // Per block of spheres: the second-sphere terms, then the first-sphere range.
        let (start, second) = (&self.start, &self.second);
        force
            .par_chunks_mut(S_BLOCK)
            .zip(torque.par_chunks_mut(S_BLOCK))
            .enumerate()
            .for_each(|(b, (fs, ts))| {
                let s0 = b * S_BLOCK;
                for &t in &second[start[b] as usize..start[b + 1] as usize] {
                    let (t, s) = (t as usize, ends(t as usize).1 as usize);
                    let o = &out[t];
                    fs[s - s0] -= o.force;
                    ts[s - s0] -= o.lever_torque(radius[s]);
                }
                let first =
                    |s: usize| touching.partition_point(|&k| (pairs[k as usize].0 as usize) < s);
                let (t0, t1) = (first(s0), first(s0 + fs.len()));
                for (&k, o) in touching[t0..t1].iter().zip(&out[t0..t1]) {
                    let s = pairs[k as usize].0 as usize;
                    fs[s - s0] += o.force;
                    ts[s - s0] -= o.lever_torque(radius[s]);
                }
            });
        true
    }
}
