//! `std::sort` as GCC's libstdc++ performs it (bits/stl_algo.h and bits/stl_heap.h of GCC 12,
//! the compiler MOOS-IvP's goldens were built with), for orders that must match a C++ peer
//! element for element when the comparator has ties.
//!
//! libstdc++'s `std::sort` is an introsort: while a range holds more than 16 elements it is
//! partitioned around the median of its second, middle and last elements (an unguarded
//! Hoare partition), recursing into the right part and looping on the left; after
//! `2 * floor(log2 n)` levels a range is heap-sorted instead. A final insertion sort (guarded
//! over the first 16 elements, unguarded after them) finishes the job. For 16 elements or
//! fewer only the insertion sort runs, which keeps equal elements in their given order; above
//! 16 the order of equal elements is the partition's, which no stable sort reproduces.
//!
//! `less(a, b)` must be a strict weak ordering (the C++ comparator's contract). The unguarded
//! loops rely on it as the C++ does; where a broken comparator would make them run off the
//! range the port stops at the range's end instead, so it never panics or reads out of bounds.

/// libstdc++'s `_S_threshold`.
const THRESHOLD: usize = 16;

/// Sort `v` as `std::sort(v.begin(), v.end(), less)` does with libstdc++.
pub(super) fn sort<T: Copy, F: FnMut(&T, &T) -> bool>(v: &mut [T], mut less: F) {
    let n = v.len();
    if n == 0 {
        return;
    }
    introsort_loop(v, 0, n, 2 * floor_log2(n), &mut less);
    final_insertion_sort(v, 0, n, &mut less);
}

/// `std::__lg`: floor(log2(n)) for n >= 1.
fn floor_log2(n: usize) -> usize {
    (usize::BITS - 1 - n.leading_zeros()) as usize
}

/// `std::__introsort_loop`.
fn introsort_loop<T: Copy, F: FnMut(&T, &T) -> bool>(
    v: &mut [T],
    first: usize,
    mut last: usize,
    mut depth_limit: usize,
    less: &mut F,
) {
    while last - first > THRESHOLD {
        if depth_limit == 0 {
            // std::__partial_sort(first, last, last): __heap_select with an empty tail, then
            // __sort_heap.
            make_heap(v, first, last - first, less);
            sort_heap(v, first, last, less);
            return;
        }
        depth_limit -= 1;
        let cut = unguarded_partition_pivot(v, first, last, less);
        introsort_loop(v, cut, last, depth_limit, less);
        last = cut;
    }
}

/// `std::__unguarded_partition_pivot`: the median of `first + 1`, the middle and `last - 1`
/// moved to `first`, then the rest partitioned around it.
fn unguarded_partition_pivot<T: Copy, F: FnMut(&T, &T) -> bool>(
    v: &mut [T],
    first: usize,
    last: usize,
    less: &mut F,
) -> usize {
    let mid = first + (last - first) / 2;
    move_median_to_first(v, first, first + 1, mid, last - 1, less);
    unguarded_partition(v, first + 1, last, first, less)
}

/// `std::__move_median_to_first`.
fn move_median_to_first<T: Copy, F: FnMut(&T, &T) -> bool>(
    v: &mut [T],
    result: usize,
    a: usize,
    b: usize,
    c: usize,
    less: &mut F,
) {
    let pick = if less(&v[a], &v[b]) {
        if less(&v[b], &v[c]) {
            b
        } else if less(&v[a], &v[c]) {
            c
        } else {
            a
        }
    } else if less(&v[a], &v[c]) {
        a
    } else if less(&v[b], &v[c]) {
        c
    } else {
        b
    };
    v.swap(result, pick);
}

/// `std::__unguarded_partition` of `[first, last)` around the element at `pivot` (which lies
/// before `first` and does not move).
fn unguarded_partition<T: Copy, F: FnMut(&T, &T) -> bool>(
    v: &mut [T],
    mut first: usize,
    mut last: usize,
    pivot: usize,
    less: &mut F,
) -> usize {
    let end = last;
    loop {
        while first + 1 < end && less(&v[first], &v[pivot]) {
            first += 1;
        }
        last -= 1;
        while last > pivot && less(&v[pivot], &v[last]) {
            last -= 1;
        }
        if first >= last {
            return first;
        }
        v.swap(first, last);
        first += 1;
    }
}

/// `std::__final_insertion_sort`.
fn final_insertion_sort<T: Copy, F: FnMut(&T, &T) -> bool>(
    v: &mut [T],
    first: usize,
    last: usize,
    less: &mut F,
) {
    if last - first > THRESHOLD {
        insertion_sort(v, first, first + THRESHOLD, less);
        for i in first + THRESHOLD..last {
            unguarded_linear_insert(v, i, first, less);
        }
    } else {
        insertion_sort(v, first, last, less);
    }
}

/// `std::__insertion_sort`: an element below the first moves to the front in one step, any
/// other one is inserted by the unguarded linear insert.
fn insertion_sort<T: Copy, F: FnMut(&T, &T) -> bool>(
    v: &mut [T],
    first: usize,
    last: usize,
    less: &mut F,
) {
    if first == last {
        return;
    }
    for i in first + 1..last {
        if less(&v[i], &v[first]) {
            let val = v[i];
            v.copy_within(first..i, first + 1);
            v[first] = val;
        } else {
            unguarded_linear_insert(v, i, first, less);
        }
    }
}

/// `std::__unguarded_linear_insert` of the element at `last` into the sorted run before it
/// (`floor` only bounds a broken comparator).
fn unguarded_linear_insert<T: Copy, F: FnMut(&T, &T) -> bool>(
    v: &mut [T],
    mut last: usize,
    floor: usize,
    less: &mut F,
) {
    let val = v[last];
    while last > floor && less(&val, &v[last - 1]) {
        v[last] = v[last - 1];
        last -= 1;
    }
    v[last] = val;
}

/// `std::__make_heap` of the `len` elements from `base`.
fn make_heap<T: Copy, F: FnMut(&T, &T) -> bool>(
    v: &mut [T],
    base: usize,
    len: usize,
    less: &mut F,
) {
    if len < 2 {
        return;
    }
    let mut parent = (len - 2) / 2;
    loop {
        let value = v[base + parent];
        adjust_heap(v, base, parent, len, value, less);
        if parent == 0 {
            return;
        }
        parent -= 1;
    }
}

/// `std::__sort_heap` of the heap `[base, last)`.
fn sort_heap<T: Copy, F: FnMut(&T, &T) -> bool>(
    v: &mut [T],
    base: usize,
    mut last: usize,
    less: &mut F,
) {
    while last - base > 1 {
        last -= 1;
        // std::__pop_heap(base, last, last).
        let value = v[last];
        v[last] = v[base];
        adjust_heap(v, base, 0, last - base, value, less);
    }
}

/// `std::__adjust_heap`: sift the hole at `hole` down to a leaf, then push `value` up from
/// there (never above `hole`'s starting place).
fn adjust_heap<T: Copy, F: FnMut(&T, &T) -> bool>(
    v: &mut [T],
    base: usize,
    mut hole: usize,
    len: usize,
    value: T,
    less: &mut F,
) {
    let top = hole;
    let mut second = hole;
    while second < (len - 1) / 2 {
        second = 2 * (second + 1);
        if less(&v[base + second], &v[base + second - 1]) {
            second -= 1;
        }
        v[base + hole] = v[base + second];
        hole = second;
    }
    if len % 2 == 0 && second == (len - 2) / 2 {
        second = 2 * (second + 1);
        v[base + hole] = v[base + second - 1];
        hole = second - 1;
    }
    // std::__push_heap(base, hole, top, value).
    while hole > top {
        let parent = (hole - 1) / 2;
        if !less(&v[base + parent], &value) {
            break;
        }
        v[base + hole] = v[base + parent];
        hole = parent;
    }
    v[base + hole] = value;
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An element: a sort key with ties, and its starting place (what the tests compare).
    #[derive(Clone, Copy, Debug)]
    struct E {
        key: u32,
        idx: u32,
    }

    /// The keys the oracle program drew: a 64-bit LCG (Knuth's MMIX constants), high bits.
    fn draw(seed: u64, n: usize, m: u32) -> Vec<E> {
        let mut st = seed;
        (0..n)
            .map(|i| {
                st = st.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                E { key: ((st >> 33) as u32) % m, idx: i as u32 }
            })
            .collect()
    }

    /// FNV-1a over the little-endian bytes of the starting places, in sorted order.
    fn fnv(v: &[E]) -> u64 {
        let mut h = 1469598103934665603u64;
        for e in v {
            for b in e.idx.to_le_bytes() {
                h ^= u64::from(b);
                h = h.wrapping_mul(1099511628211);
            }
        }
        h
    }

    fn gt(a: &E, b: &E) -> bool {
        a.key > b.key
    }

    /// `(partial_sort?, n, modulus, digest)`: the permutations GCC 12.2's libstdc++ gives for
    /// `std::sort` (0) and for `std::partial_sort(first, last, last)` (1, the introsort's heap
    /// fallback) of `draw(n * 1000003 + m * 7 + kind, n, m)` by descending key. Recorded with a
    /// small C++ program on this machine (g++ 12.2, -O1 -std=c++11).
    const ORACLE: &[(u8, usize, u32, u64)] = &[
        (0, 0, 1, 0x14650fb0739d0383),
        (0, 0, 2, 0x14650fb0739d0383),
        (0, 0, 3, 0x14650fb0739d0383),
        (0, 0, 7, 0x14650fb0739d0383),
        (0, 0, 1000000, 0x14650fb0739d0383),
        (0, 1, 1, 0x315446a086a23133),
        (0, 1, 2, 0x315446a086a23133),
        (0, 1, 3, 0x315446a086a23133),
        (0, 1, 7, 0x315446a086a23133),
        (0, 1, 1000000, 0x315446a086a23133),
        (0, 2, 1, 0xa803617659589552),
        (0, 2, 2, 0x29034675a49f07c2),
        (0, 2, 3, 0xa803617659589552),
        (0, 2, 7, 0x29034675a49f07c2),
        (0, 2, 1000000, 0x29034675a49f07c2),
        (0, 5, 1, 0x9cdd9761e6ed8cf7),
        (0, 5, 2, 0x9cdd9761e6ed8cf7),
        (0, 5, 3, 0x5639ccf8613d6d47),
        (0, 5, 7, 0x33a5b587ddf84db7),
        (0, 5, 1000000, 0x09aef147d1cb2c67),
        (0, 16, 1, 0xcd8143dc1b884483),
        (0, 16, 2, 0x36b51ad7c5af7213),
        (0, 16, 3, 0xd6d75c77e7b83d93),
        (0, 16, 7, 0x6c9760757ec0c7c3),
        (0, 16, 1000000, 0xf4241280e39901a3),
        (0, 17, 1, 0x6c5d9f2ca9dc9ea3),
        (0, 17, 2, 0x857c654cae6edcf3),
        (0, 17, 3, 0x71e34f38bcbdceb3),
        (0, 17, 7, 0x4b7c2eb6406866d3),
        (0, 17, 1000000, 0x2e3c2591069fc2d3),
        (0, 18, 1, 0xa08167eaaeb41762),
        (0, 18, 2, 0xa6a5cae6d31ebd02),
        (0, 18, 3, 0x00bb451c0d124962),
        (0, 18, 7, 0xf4767d290f6cad42),
        (0, 18, 1000000, 0x55c6d94babb52132),
        (0, 31, 1, 0xfbc733005c428e5c),
        (0, 31, 2, 0x00d32296b5a77fcc),
        (0, 31, 3, 0x7c26467a8a38934c),
        (0, 31, 7, 0x60d932f3980876cc),
        (0, 31, 1000000, 0x481d6ace2687d33c),
        (0, 32, 1, 0x253f0b443b2f1e03),
        (0, 32, 2, 0x7aff279084ed9603),
        (0, 32, 3, 0x1f09e1b5a8ad7b43),
        (0, 32, 7, 0x79471493bb3dd093),
        (0, 32, 1000000, 0x67fdad302a579313),
        (0, 33, 1, 0x4e07664a83adf1e3),
        (0, 33, 2, 0x5d3779a1dfa6b7f3),
        (0, 33, 3, 0x6cd78fca080ee783),
        (0, 33, 7, 0x145c19a743685f43),
        (0, 33, 1000000, 0x6d3fbcc75b430393),
        (0, 64, 1, 0x7c09217c3a9a3883),
        (0, 64, 2, 0xeb45881c2c60bde3),
        (0, 64, 3, 0x6520b9d457f17193),
        (0, 64, 7, 0x9eb006570d8f27e3),
        (0, 64, 1000000, 0x033e19d93f509893),
        (0, 100, 1, 0xdc76c66d2d2d1d43),
        (0, 100, 2, 0x55f4090ce65d2363),
        (0, 100, 3, 0x54e29cec24b3bba3),
        (0, 100, 7, 0x7d400bf856c25a33),
        (0, 100, 1000000, 0xf8ad97c4d5875e03),
        (0, 257, 1, 0x6acfd083a33cb89c),
        (0, 257, 2, 0x3ee8b35926669ebc),
        (0, 257, 3, 0x178a6c9f1485071c),
        (0, 257, 7, 0x7fa3d294a9963948),
        (0, 257, 1000000, 0x3fcf61ed2a7632f8),
        (0, 1000, 1, 0x3668fbd99f89a103),
        (0, 1000, 2, 0x5cf79240ee49de9b),
        (0, 1000, 3, 0xdc4003a441f477f7),
        (0, 1000, 7, 0x19ba0be5e22c9d07),
        (0, 1000, 1000000, 0xf9cf2b7e542ee797),
        (0, 4099, 1, 0xbe79c4bdd398d14c),
        (0, 4099, 2, 0x8e4b0cb44c76178c),
        (0, 4099, 3, 0xf99b100c9052ee24),
        (0, 4099, 7, 0x45d134f2c23f441c),
        (0, 4099, 1000000, 0xe3c565726a07f908),
        (1, 0, 1, 0x14650fb0739d0383),
        (1, 0, 2, 0x14650fb0739d0383),
        (1, 0, 3, 0x14650fb0739d0383),
        (1, 0, 7, 0x14650fb0739d0383),
        (1, 0, 1000000, 0x14650fb0739d0383),
        (1, 1, 1, 0x315446a086a23133),
        (1, 1, 2, 0x315446a086a23133),
        (1, 1, 3, 0x315446a086a23133),
        (1, 1, 7, 0x315446a086a23133),
        (1, 1, 1000000, 0x315446a086a23133),
        (1, 2, 1, 0xa803617659589552),
        (1, 2, 2, 0xa803617659589552),
        (1, 2, 3, 0x29034675a49f07c2),
        (1, 2, 7, 0x29034675a49f07c2),
        (1, 2, 1000000, 0xa803617659589552),
        (1, 5, 1, 0xc432ae5910e1ee57),
        (1, 5, 2, 0x543719f6653f3ff7),
        (1, 5, 3, 0xc432ae5910e1ee57),
        (1, 5, 7, 0x9e051edcabb46e97),
        (1, 5, 1000000, 0xa09238ef2f9a3f77),
        (1, 16, 1, 0x45b279ddb2d2c993),
        (1, 16, 2, 0x3879baf8404aa233),
        (1, 16, 3, 0xd79eee197aca92b3),
        (1, 16, 7, 0x77c863a9ea277903),
        (1, 16, 1000000, 0xfdc5031c996b4683),
        (1, 17, 1, 0x8f7e27a2e93d7803),
        (1, 17, 2, 0x021c981c10d16c33),
        (1, 17, 3, 0xbcd62339fa0bb633),
        (1, 17, 7, 0x3ba9d306b4acabe3),
        (1, 17, 1000000, 0x5077011fc40c5193),
        (1, 18, 1, 0x1cfbefb5833a02c2),
        (1, 18, 2, 0x24f1052136f0cbd2),
        (1, 18, 3, 0x4397c3ce49e6cc22),
        (1, 18, 7, 0xffbdb1210532c762),
        (1, 18, 1000000, 0x366f2ae7d4fb4352),
        (1, 31, 1, 0xf762fbda0ef361dc),
        (1, 31, 2, 0x5ca3627d891df19c),
        (1, 31, 3, 0x691a64140a2916bc),
        (1, 31, 7, 0xbac3cfbd6881bd2c),
        (1, 31, 1000000, 0x38e41bbcfa63fb0c),
        (1, 32, 1, 0x3dbe39becea20d53),
        (1, 32, 2, 0xe95baa7fae612463),
        (1, 32, 3, 0xea05320ddfb2cf83),
        (1, 32, 7, 0x073d178fbd658af3),
        (1, 32, 1000000, 0x1b3443595abb5ec3),
        (1, 33, 1, 0x44fe82c659d1b473),
        (1, 33, 2, 0x4ed2cb5015686163),
        (1, 33, 3, 0x6c2e3e2564aaad53),
        (1, 33, 7, 0x6ac3a2fb38a15a03),
        (1, 33, 1000000, 0xf60f0ffc15826ad3),
        (1, 64, 1, 0x19500bda5f4b47b3),
        (1, 64, 2, 0xf4643a706a76f6f3),
        (1, 64, 3, 0x8d1ca06fc75e1c33),
        (1, 64, 7, 0xa7697a0055bca4b3),
        (1, 64, 1000000, 0x684538fc799c2353),
        (1, 100, 1, 0x4f57470d0e41cc73),
        (1, 100, 2, 0x42ea2a3721c78df3),
        (1, 100, 3, 0x025222def0f89783),
        (1, 100, 7, 0xf7e6e163d1225e73),
        (1, 100, 1000000, 0xcfe2747dc30ed0a3),
        (1, 257, 1, 0x8eae7aef82bdf55c),
        (1, 257, 2, 0x480c18c776602bfc),
        (1, 257, 3, 0x7c60086cba723b58),
        (1, 257, 7, 0xd70c5d2f44d37cbc),
        (1, 257, 1000000, 0x8fc5a74c79ca0f68),
        (1, 1000, 1, 0xee2fccf78b2f2197),
        (1, 1000, 2, 0x3f9ec925b0c46847),
        (1, 1000, 3, 0x951e1195516f6e5b),
        (1, 1000, 7, 0x7c9b003bf9900227),
        (1, 1000, 1000000, 0x0ae36fd8a644614b),
        (1, 4099, 1, 0xee1270246943ffdc),
        (1, 4099, 2, 0x8418fd2da3323c28),
        (1, 4099, 3, 0xc4da6d27ccb47df4),
        (1, 4099, 7, 0x8325ae5b30edcafc),
        (1, 4099, 1000000, 0x0a023ed3281d7560),
    ];

    /// `(shape, n, digest)` of `std::sort` by descending key on fixed key patterns: ascending
    /// `i` (0), a pyramid `min(i, n - i)` (1) and `(i * 7919) % 13` (2).
    const SHAPES: &[(u8, usize, u64)] = &[
        (0, 40, 0xf8ae48e9dd6fa903),
        (0, 300, 0x58cccc51941e34d7),
        (0, 5000, 0xbf10defc76078b93),
        (1, 40, 0x442923d61891b543),
        (1, 300, 0x89a18b118663e583),
        (1, 5000, 0x8160a7304e3188c7),
        (2, 40, 0x1d55ce92e0f05b73),
        (2, 300, 0x580021cb08f0880b),
        (2, 5000, 0xe7ed34d89772edfb),
    ];

    /// `(n, modulus, depth, digest)`: `std::__introsort_loop(first, last, depth)` then
    /// `std::__final_insertion_sort` of `draw(n * 31 + m + depth * 5, n, m)`, so that the heap
    /// fallback is taken inside the partitioning as well.
    const DEPTHS: &[(usize, u32, usize, u64)] = &[
        (17, 3, 0, 0x901ac07f8ce370f3),
        (17, 3, 1, 0xe07640662dd86bc3),
        (17, 3, 2, 0x5a675b48b5a8db03),
        (17, 3, 3, 0xa6669600f5199ce3),
        (17, 1000000, 0, 0x63e34b491c0baf53),
        (17, 1000000, 1, 0x687750be90f4c7b3),
        (17, 1000000, 2, 0x0da3886ea113fa23),
        (17, 1000000, 3, 0x61b429f7ebcb6463),
        (100, 3, 0, 0x982dc7742e33a7b3),
        (100, 3, 1, 0x225c0e0f7d27d4c3),
        (100, 3, 2, 0x138abd0080e4b473),
        (100, 3, 3, 0x3fc2a6b07c735773),
        (100, 1000000, 0, 0x10a698713c3519a3),
        (100, 1000000, 1, 0x0c2d10456c2a3913),
        (100, 1000000, 2, 0xc19f3894a6a97f23),
        (100, 1000000, 3, 0x4fe427fb96cd7693),
        (1000, 3, 0, 0xebe7f51d269caf53),
        (1000, 3, 1, 0x440c7932aabab24f),
        (1000, 3, 2, 0x1a94940e5e23d743),
        (1000, 3, 3, 0x88e2a94c17c34d03),
        (1000, 1000000, 0, 0x5ee0d8bc7b7bcf67),
        (1000, 1000000, 1, 0x1f225299dad3cc3f),
        (1000, 1000000, 2, 0x8989e0851b810983),
        (1000, 1000000, 3, 0x3b5859f505166fb3),
    ];

    #[test]
    fn sort_matches_libstdcxx_permutations() {
        for &(heap, n, m, want) in ORACLE {
            let mut v = draw(n as u64 * 1000003 + u64::from(m) * 7 + u64::from(heap), n, m);
            if heap == 1 {
                make_heap(&mut v, 0, n, &mut gt);
                sort_heap(&mut v, 0, n, &mut gt);
            } else {
                sort(&mut v, gt);
            }
            assert_eq!(fnv(&v), want, "kind {heap} n {n} m {m}");
            assert!(v.windows(2).all(|w| !gt(&w[1], &w[0])), "not sorted: n {n} m {m}");
        }
        assert_eq!(ORACLE.len(), 150);
    }

    #[test]
    fn sort_matches_libstdcxx_on_patterns() {
        for &(shape, n, want) in SHAPES {
            let mut v: Vec<E> = (0..n as u32)
                .map(|i| {
                    let key = match shape {
                        0 => i,
                        1 if i < n as u32 / 2 => i,
                        1 => n as u32 - i,
                        _ => (i * 7919) % 13,
                    };
                    E { key, idx: i }
                })
                .collect();
            sort(&mut v, gt);
            assert_eq!(fnv(&v), want, "shape {shape} n {n}");
        }
    }

    #[test]
    fn introsort_depth_limit_matches_libstdcxx() {
        for &(n, m, depth, want) in DEPTHS {
            let mut v = draw(n as u64 * 31 + u64::from(m) + depth as u64 * 5, n, m);
            introsort_loop(&mut v, 0, n, depth, &mut gt);
            final_insertion_sort(&mut v, 0, n, &mut gt);
            assert_eq!(fnv(&v), want, "n {n} m {m} depth {depth}");
        }
    }

    /// Up to 16 elements libstdc++ only insertion-sorts, which keeps ties in place; above 16
    /// it does not, which is why a stable sort cannot stand in for it.
    #[test]
    fn ties_stay_in_place_up_to_sixteen_only() {
        let mut small: Vec<E> = (0..16).map(|i| E { key: i % 2, idx: i }).collect();
        sort(&mut small, gt);
        let idx: Vec<u32> = small.iter().map(|e| e.idx).collect();
        assert_eq!(idx, [1, 3, 5, 7, 9, 11, 13, 15, 0, 2, 4, 6, 8, 10, 12, 14]);
        let mut big: Vec<E> = (0..40).map(|i| E { key: i % 2, idx: i }).collect();
        let mut stable = big.clone();
        stable.sort_by_key(|e| std::cmp::Reverse(e.key));
        sort(&mut big, gt);
        assert!(big.windows(2).all(|w| !gt(&w[1], &w[0])));
        assert_ne!(fnv(&big), fnv(&stable));
    }

    /// A comparator that is not a strict weak ordering ends the unguarded scans at the range's
    /// ends instead of running off the slice.
    #[test]
    fn broken_comparator_stays_in_bounds() {
        for n in [17, 40, 300] {
            let mut v = draw(n as u64, n, 5);
            sort(&mut v, |_, _| true);
            let mut w = draw(n as u64, n, 5);
            sort(&mut w, |a, b| a.key >= b.key);
            assert_eq!(v.len(), n);
        }
    }
}
