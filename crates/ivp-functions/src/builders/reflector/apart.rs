//! The plateau and basin regions made disjoint before they are subtracted from the uniform
//! tiles (ivp.md §6.8.3): MOOS-IvP's `RT_UniformX::handleOverlappingPlatBasins`, which runs
//! `makeRegionsApart` (lib_ivpbuild BuildUtils) on the regions and sorts the result back into
//! plateaus and basins.
//!
//! `makeRegionsApart`, step by step:
//! 1. Fewer than two regions are returned as given.
//! 2. The regions are sorted with `std::sort` (libstdc++'s introsort, [`cxx_sort`]) by the
//!    magnitude of their plat value, larger first, then by `IvPBox::size()`, larger first.
//!    `size()` is the sum over the dimensions of the box's **upper index**, not its volume:
//!    `course 0..359 x speed 0..5` (size 364, 2,160 points) goes before
//!    `course 100..200 x speed 6..30` (size 230, 2,525 points).
//! 3. The first region is the first "major"; the others queue up as "minors" in sorted order.
//! 4. The front minor is compared with the majors in order. If it meets none, it becomes a
//!    major (appended). If it meets one, it is cut around the first such major
//!    (`subtractBox`): the parts outside the major, generated dimension by dimension from 0
//!    up, the part above the major before the part below it (trimming the minor to the major's
//!    span before the next dimension), go to the **front** of the queue in that generation
//!    order (subtractBox prepends each part to its BoxSet, and the caller pops the set from
//!    its front and pushes each part to the front of the queue: two reversals). A minor inside
//!    the major leaves no part and is dropped. Parts keep the minor's plat value.
//! 5. The majors, in the order they were accepted, are the result.
//!
//! The regions then go back into plateaus (plat >= 0) and basins (plat < 0), each in result
//! order; the plateaus are subtracted from the tiles first, then the basins.
//!
//! Plat values: ours are +1 for a plateau and -1 for a basin. MOOS-IvP's regions from a
//! `plateau_region` string or from RefineryCPA carry plat 0. Both give every region the same
//! magnitude, so the order is decided by `size()` alone, as in the original.

use std::collections::VecDeque;

use super::{cxx_sort, IBox, B};
use crate::builders::BuildError;

/// Cuts allowed before the regions are refused. Every cut leaves parts disjoint from a major,
/// so the loop ends, but overlapping regions can fan out into many parts; this bounds the work.
const MAX_PASSES: usize = 100_000;

/// The plateau and basin regions made disjoint and ordered as RT_UniformX subtracts them:
/// plateaus first, then basins, each in `makeRegionsApart`'s order, with +1 for a plateau and
/// -1 for a basin.
///
/// Deviation: MOOS-IvP's `OF_Reflector::create` hands only its plateaus to RT_UniformX
/// (`setPlateaus`; `setBasins` is never called), so a `basin_region` is accepted and then has
/// no effect on the pieces. Ours cuts basins out of the tiles and adds them as pieces at the
/// known minimum, as the regions' documented meaning says. No MOOS-IvP behavior and none of
/// ours sets a basin.
pub(super) fn disjoint_regions(
    plateaus: &[IBox],
    basins: &[IBox],
) -> Result<Vec<(IBox, i8)>, BuildError> {
    let boxes: Vec<(IBox, i8)> = plateaus
        .iter()
        .map(|r| (r.clone(), 1i8))
        .chain(basins.iter().map(|r| (r.clone(), -1i8)))
        .collect();
    // handleOverlappingPlatBasins returns early below two regions.
    let apart = if boxes.len() < 2 { boxes } else { make_regions_apart(boxes)? };
    let mut order: Vec<(IBox, i8)> = Vec::with_capacity(apart.len());
    order.extend(apart.iter().filter(|(_, p)| *p >= 0).cloned());
    order.extend(apart.into_iter().filter(|(_, p)| *p < 0));
    Ok(order)
}

/// `IvPBox::size()`: the sum of the upper indices, as the C++ `unsigned int`.
fn cxx_size(b: &IBox) -> u32 {
    b.hi.iter().fold(0u32, |s, &h| s.wrapping_add(h as u32))
}

/// `makeRegionsApart` on regions tagged with their plat value.
fn make_regions_apart(boxes: Vec<(IBox, i8)>) -> Result<Vec<(IBox, i8)>, BuildError> {
    if boxes.len() < 2 {
        return Ok(boxes);
    }
    let dim = boxes[0].0.lo.len();
    if boxes.iter().any(|(b, _)| b.lo.len() != dim || b.hi.len() != dim) {
        return Ok(boxes);
    }
    // Part 3: sort by |plat| descending, then size() descending (the `greater_than_key`
    // comparator), with libstdc++'s std::sort.
    let keys: Vec<(u8, u32)> = boxes.iter().map(|(b, p)| (p.unsigned_abs(), cxx_size(b))).collect();
    let mut perm: Vec<usize> = (0..boxes.len()).collect();
    cxx_sort::sort(&mut perm, |&a, &b| {
        let (ka, kb) = (keys[a], keys[b]);
        if ka.0 != kb.0 {
            ka.0 > kb.0
        } else {
            ka.1 > kb.1
        }
    });
    let mut sorted = perm.iter().map(|&i| boxes[i].clone());
    // Part 4: the first region is the first major, the rest are minors in order.
    let mut majors: Vec<(IBox, i8)> = sorted.next().into_iter().collect();
    let mut minors: VecDeque<(IBox, i8)> = sorted.collect();
    // Part 5.
    let mut parts: Vec<IBox> = Vec::new();
    let mut passes = 0usize;
    while let Some((minor, plat)) = minors.pop_front() {
        passes += 1;
        if passes > MAX_PASSES {
            return Err(BuildError::invalid(B, "plateau_region", "too many overlapping regions"));
        }
        match majors.iter().position(|(m, _)| m.intersects(&minor)) {
            None => majors.push((minor, plat)),
            Some(i) => {
                parts.clear();
                subtract_box(&minor, &majors[i].0, &mut parts);
                for q in parts.drain(..).rev() {
                    minors.push_front((q, plat));
                }
            }
        }
    }
    Ok(majors)
}

/// `subtractBox(orig, sub)`: the parts of `orig` outside `sub`, appended to `out` in
/// generation order (dimension 0 first; in each dimension the part above `sub`, then the part
/// below it, `orig` being trimmed to `sub`'s span in that dimension before the next one).
/// Nothing if `sub` contains `orig`; `orig` itself if they do not meet.
fn subtract_box(orig: &IBox, sub: &IBox, out: &mut Vec<IBox>) {
    let dim = orig.lo.len();
    if (0..dim).all(|d| orig.lo[d] >= sub.lo[d] && orig.hi[d] <= sub.hi[d]) {
        return;
    }
    if !orig.intersects(sub) {
        out.push(orig.clone());
        return;
    }
    let mut src = orig.clone();
    for d in 0..dim {
        if sub.hi[d] < src.hi[d] {
            let mut part = src.clone();
            part.lo[d] = sub.hi[d] + 1;
            src.hi[d] = sub.hi[d];
            out.push(part);
        }
        if sub.lo[d] > src.lo[d] {
            let mut part = src.clone();
            part.hi[d] = sub.lo[d] - 1;
            src.lo[d] = sub.lo[d];
            out.push(part);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn b(lo: [i32; 2], hi: [i32; 2]) -> IBox {
        IBox { lo: lo.to_vec(), hi: hi.to_vec() }
    }

    fn plateaus(v: &[IBox]) -> Vec<IBox> {
        let out = disjoint_regions(v, &[]).unwrap();
        assert!(out.iter().all(|(_, p)| *p == 1));
        out.into_iter().map(|(r, _)| r).collect()
    }

    /// Disjoint regions out of order come out by size() descending.
    #[test]
    fn disjoint_regions_sorted_by_size() {
        let a = b([0, 0], [9, 2]); // size 11
        let bb = b([20, 10], [29, 12]); // size 41
        let c = b([50, 0], [52, 0]); // size 52
        assert_eq!(plateaus(&[a.clone(), bb.clone(), c.clone()]), [c, bb, a]);
    }

    /// size() is the sum of the upper indices, not the number of points.
    #[test]
    fn size_is_sum_of_upper_indices_not_volume() {
        let p = b([0, 0], [359, 5]); // size 364, 2160 points
        let q = b([100, 6], [200, 30]); // size 230, 2525 points
        assert_eq!(plateaus(&[q.clone(), p.clone()]), [p.clone(), q.clone()]);
        assert_eq!(plateaus(&[p.clone(), q.clone()]), [p, q]);
    }

    /// Equal keys keep their given order (std::sort is an insertion sort up to 16 elements).
    #[test]
    fn ties_keep_given_order_up_to_sixteen() {
        let a = b([0, 0], [3, 5]); // size 8
        let c = b([5, 0], [8, 0]); // size 8
        assert_eq!(plateaus(&[a.clone(), c.clone()]), [a.clone(), c.clone()]);
        assert_eq!(plateaus(&[c.clone(), a.clone()]), [c, a]);
    }

    /// A minor meeting a major is cut; its parts (generation order: dimension 0's part above,
    /// then its part below) go to the front of the queue, before the minors still waiting.
    #[test]
    fn cut_parts_go_to_the_front_in_generation_order() {
        let m = b([10, 0], [20, 30]); // size 50
        let n = b([5, 10], [25, 12]); // size 37
        let s = b([30, 0], [31, 0]); // size 31
                                     // Sorted: m, n, s. n - m = [21..25]x[10..12] (above), [5..9]x[10..12] (below).
        let want = [m.clone(), b([21, 10], [25, 12]), b([5, 10], [9, 12]), s.clone()];
        assert_eq!(plateaus(&[s.clone(), n.clone(), m.clone()]), want);
        // A region sorted between the major and the cut minor stays before the parts.
        let r = b([40, 0], [41, 0]); // size 41
        let want = [m.clone(), r.clone(), b([21, 10], [25, 12]), b([5, 10], [9, 12])];
        assert_eq!(plateaus(&[n, r, m]), want);
    }

    /// A minor inside a major leaves nothing.
    #[test]
    fn nested_minor_is_dropped() {
        let m = b([0, 0], [100, 30]); // size 130
        let n = b([10, 5], [20, 6]); // size 26
        assert_eq!(plateaus(&[n.clone(), m.clone()]), std::slice::from_ref(&m));
        assert_eq!(plateaus(&[m.clone(), n]), [m]);
    }

    /// The larger size() is kept whole even when it has fewer points; the other region is cut
    /// around every major it meets, its parts checked against all majors again.
    #[test]
    fn remainders_are_cut_again_by_later_majors() {
        let m1 = b([0, 0], [9, 30]); // size 39, 310 points
        let m2 = b([30, 0], [39, 30]); // size 69
        let n = b([5, 10], [34, 12]); // size 46, 90 points
                                      // Sorted: m2, n, m1. n - m2 = [5..29]x[10..12], which becomes a major. m1 meets it:
                                      // m1 - [5..29]x[10..12] = [0..4]x[0..30] (below in dim 0), then in dim 1 [5..9]x[13..30]
                                      // (above) and [5..9]x[0..9] (below).
        let want = [
            m2.clone(),
            b([5, 10], [29, 12]),
            b([0, 0], [4, 30]),
            b([5, 13], [9, 30]),
            b([5, 0], [9, 9]),
        ];
        assert_eq!(plateaus(&[m1.clone(), m2.clone(), n.clone()]), want);
        assert_eq!(plateaus(&[n, m1, m2]), want);
    }

    /// Plateaus and basins are ordered together, then split: plateaus first, then basins.
    #[test]
    fn basins_take_part_in_the_order_then_follow_the_plateaus() {
        let p = b([0, 0], [9, 30]); // size 39
        let q = b([5, 0], [14, 30]); // size 44
        let out = disjoint_regions(&[p], std::slice::from_ref(&q)).unwrap();
        assert_eq!(out, [(b([0, 0], [4, 30]), 1), (q, -1)]);
    }

    /// Above 16 regions ties follow libstdc++'s introsort. The expected permutation was
    /// recorded from `std::sort` of the same keys (g++ 12.2): a stable sort would list the
    /// size-60 regions as 2, 5, 8, 11, 14, 17.
    #[test]
    fn more_than_sixteen_regions_follow_libstdcxx() {
        // Point boxes on anti-diagonals: course 2i, speed key - 2i, so size() = key.
        let regions: Vec<IBox> = (0..20)
            .map(|i| {
                let key = 40 + 10 * ((i * 7) % 3);
                b([2 * i, key - 2 * i], [2 * i, key - 2 * i])
            })
            .collect();
        let want = [2, 17, 5, 14, 8, 11, 10, 19, 16, 13, 7, 4, 1, 0, 9, 12, 6, 15, 3, 18];
        let want: Vec<IBox> = want.iter().map(|&i| regions[i].clone()).collect();
        assert_eq!(plateaus(&regions), want);
    }

    /// Fewer than two regions are left alone; an empty list stays empty.
    #[test]
    fn fewer_than_two_regions_unchanged() {
        assert!(disjoint_regions(&[], &[]).unwrap().is_empty());
        let p = b([3, 4], [5, 6]);
        assert_eq!(disjoint_regions(&[], std::slice::from_ref(&p)).unwrap(), [(p, -1)]);
    }

    /// subtractBox's part order for a box sticking out on every side.
    #[test]
    fn subtract_box_generation_order() {
        let mut out = Vec::new();
        subtract_box(&b([0, 0], [10, 10]), &b([3, 4], [6, 7]), &mut out);
        assert_eq!(
            out,
            [b([7, 0], [10, 10]), b([0, 0], [2, 10]), b([3, 8], [6, 10]), b([3, 0], [6, 3])]
        );
    }

    /// The two overlapping region sets of the helm_tick situation (RefineryCPA boxes of
    /// avdcol_c02 and avdcol_c10). The region kept whole is the one with the larger sum of
    /// upper indices, not the one with more points, so one box is trimmed instead of another
    /// being cut in two: 3 regions each where the volume rule made 4, one piece fewer in each
    /// function (helm_tick: 949 -> 948 and 963 -> 962 pieces, 14,559 -> 14,557 in all).
    #[test]
    fn issue_19_helm_tick_overlaps_keep_the_larger_upper_index_sum() {
        let r1 = b([28, 19], [226, 30]); // size 256
        let r2 = b([31, 17], [224, 18]); // size 242, 388 points
        let r3 = b([44, 13], [214, 18]); // size 232, 1026 points
        let want = [r1.clone(), r2.clone(), b([44, 13], [214, 16])];
        assert_eq!(plateaus(&[r1, r2, r3]), want);

        let a = b([97, 22], [305, 30]); // size 335
        let bb = b([120, 11], [210, 21]); // size 231, 1001 points
        let c = b([99, 19], [301, 21]); // size 322, 609 points
        let want = [a.clone(), c.clone(), b([120, 11], [210, 18])];
        assert_eq!(plateaus(&[a, bb, c]), want);
    }
}
