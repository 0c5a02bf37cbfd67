//! Auto peak refinement (MOOS-IvP `RT_AutoPeak`, ivp.md §6.8.7).

use super::pqueue::PQueue;
use super::regress::Regressor;
use super::{cut, fit_piece, Aof, Pieces};

/// `maxVal` of piece `i` (same operation order as the core's `IvPBox::max_val`).
fn piece_max(pcs: &Pieces, i: usize) -> f64 {
    let w = &pcs.wts[i * pcs.wtc..(i + 1) * pcs.wtc];
    if pcs.wtc == 1 {
        return w[0];
    }
    let (lo, hi) = (pcs.lo(i), pcs.hi(i));
    let mut v = w[pcs.dim];
    for d in 0..pcs.dim {
        v += if w[d] >= 0.0 { w[d] * f64::from(hi[d]) } else { w[d] * f64::from(lo[d]) };
    }
    v
}

/// Repeatedly split the piece with the largest `maxVal` along its longest dimension, with an
/// uneven split biased toward the side its slope rises to, until the best piece is a point box
/// or `max_pcs` (0 = unlimited) pieces were added. New pieces are appended.
///
/// Deviations: the original's 3:1 split leaves an empty piece for edges of 3 or 4 points; we
/// keep at least one point on each side. A popped empty queue slot (key -1, which the original
/// would dereference) ends the stage.
pub(super) fn auto_peak<A: Aof + ?Sized>(
    reg: &mut Regressor<'_, A>,
    pcs: &mut Pieces,
    aof: &A,
    max_pcs: u32,
    degree: u8,
) {
    let dim = pcs.dim;
    let wtc = pcs.wtc;
    let mut pq = PQueue::new(8);
    for i in 0..pcs.len() {
        pq.insert(i as i64, piece_max(pcs, i));
    }
    let mut added: u32 = 0;
    loop {
        let top = pq.remove_best();
        if top < 0 || top as usize >= pcs.len() {
            break;
        }
        let ti = top as usize;
        let (mut lo, mut hi) = (pcs.lo(ti).to_vec(), pcs.hi(ti).to_vec());
        if (0..dim).all(|d| lo[d] == hi[d]) {
            break;
        }
        let mut sd = 0;
        let mut sz = hi[0] - lo[0] + 1;
        for d in 1..dim {
            let s = hi[d] - lo[d] + 1;
            if s > sz {
                sz = s;
                sd = d;
            }
        }
        let split = if degree == 1 {
            // As the original: a slope below 1 (not 0) counts as "going down".
            let high = pcs.wts[ti * wtc + sd] >= 1.0;
            quarter(&mut lo, &mut hi, sd, high)
        } else {
            cut(&mut lo, &mut hi, sd)
        };
        if let Some((nlo, nhi)) = split {
            pcs.lo[ti * dim..(ti + 1) * dim].copy_from_slice(&lo);
            pcs.hi[ti * dim..(ti + 1) * dim].copy_from_slice(&hi);
            let plat = pcs.plat[ti];
            pcs.push(&nlo, &nhi, plat);
            let ni = pcs.len() - 1;
            fit_piece(reg, pcs, ti, aof, wtc, false);
            fit_piece(reg, pcs, ni, aof, wtc, false);
            pq.insert(top, piece_max(pcs, ti));
            pq.insert(ni as i64, piece_max(pcs, ni));
            added += 1;
        }
        if max_pcs > 0 && added >= max_pcs {
            break;
        }
    }
}

/// MOOS-IvP `quarterBox`: split dimension `d` roughly 3:1 (`high`) or 1:3; `lo..hi` keeps the
/// first part, the second is returned.
fn quarter(lo: &mut [i32], hi: &mut [i32], d: usize, high: bool) -> Option<(Vec<i32>, Vec<i32>)> {
    let len = hi[d] - lo[d] + 1;
    if len <= 1 {
        return None;
    }
    let mut nlo = lo.to_vec();
    let nhi = hi.to_vec();
    if len == 2 {
        hi[d] = lo[d];
        nlo[d] = nhi[d];
        return Some((nlo, nhi));
    }
    let frac = if high { 0.75 } else { 0.25 };
    let mut delta = (f64::from(len) * frac) as i32;
    if delta == 0 {
        delta = 1;
    }
    // Deviation (see auto_peak): keep the second part non-empty.
    if delta > len - 2 {
        delta = len - 2;
    }
    hi[d] = lo[d] + delta;
    nlo[d] = hi[d] + 1;
    Some((nlo, nhi))
}

#[cfg(test)]
mod tests {
    use super::quarter;

    #[test]
    fn quarter_splits_keep_both_parts() {
        for len in 2..12 {
            for high in [false, true] {
                let (mut lo, mut hi) = (vec![5], vec![5 + len - 1]);
                let (nlo, nhi) = quarter(&mut lo, &mut hi, 0, high).unwrap();
                assert!(lo[0] <= hi[0] && nlo[0] <= nhi[0], "len {len}");
                assert_eq!(hi[0] + 1, nlo[0]);
                assert_eq!(nhi[0], 5 + len - 1);
            }
        }
    }
}
