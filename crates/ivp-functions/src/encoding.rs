//! MOOS-IvP string encoding of IvP functions (`IvPFunctionToString` / `StringToIvPFunction`)
//! and the helm's `BHV_IPF` packetizing (ivp.md §9).

use std::fmt::Write as _;

use thiserror::Error;

use crate::domain::{compact_fixed5, parse_tuples, DomainError};
use crate::function::IvPFunction;
use crate::pbox::{Bound, IvPBox};
use crate::pdmap::{PdMap, PdMapError};

/// Packet size the helm uses for `BHV_IPF` postings.
pub const HELM_PACKET_SIZE: usize = 2000;

/// Why a function could not be encoded.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum EncodeError {
    /// The context string contains a comma, which the format cannot carry.
    #[error("context string '{0}' contains a comma")]
    CommaInContext(String),
    /// A weight or the pwt is NaN or infinite (MOOS-IvP would print garbage).
    #[error("piece {piece}, weight {weight}: value {value} is not finite")]
    NonFinite {
        /// Piece index (`usize::MAX` for the pwt).
        piece: usize,
        /// Weight index.
        weight: usize,
        /// The value.
        value: f64,
    },
    /// A piece bound is negative (the format has no sign for bounds).
    #[error("piece {piece}: negative bound {value}")]
    NegativeBound {
        /// Piece index.
        piece: usize,
        /// The bound.
        value: i32,
    },
    /// A function without pieces (MOOS-IvP reads piece 0 unconditionally).
    #[error("function has no pieces")]
    NoPieces,
    /// Packetizing needs an ASCII text (chunks are cut at byte offsets).
    #[error("encoded function is not ASCII; it cannot be split into packets")]
    NonAscii,
    /// Packet size too small for the id.
    #[error("packet size {size} leaves no room for a body with id '{id}'")]
    PacketTooSmall {
        /// Requested packet size.
        size: usize,
        /// Function id.
        id: String,
    },
}

/// Why an encoded function could not be decoded. `pos` is the byte offset in the input.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DecodeError {
    /// Syntax error at a byte offset.
    #[error("malformed IvP function string at byte {pos}: {reason}")]
    Syntax {
        /// Byte offset.
        pos: usize,
        /// What was expected or wrong.
        reason: String,
    },
    /// The embedded domain is invalid.
    #[error("malformed IvP function string: bad domain at byte {pos}: {source}")]
    Domain {
        /// Byte offset of the domain field.
        pos: usize,
        /// Details.
        source: DomainError,
    },
    /// The pieces do not form a valid map (dimension, range).
    #[error("malformed IvP function string: piece {piece} at byte {pos}: {source}")]
    Piece {
        /// Piece index.
        piece: usize,
        /// Byte offset of the piece.
        pos: usize,
        /// Details.
        source: PdMapError,
    },
    /// A packet that is not `P,<id>,<count>,<index>,<chunk>`, or an incomplete set.
    #[error("bad BHV_IPF packet: {0}")]
    Packet(String),
}

/// Format one weight as MOOS-IvP's encoder does (ivp.md §9.1): 4 decimals by
/// `trunc(|w| * 10000 + 0.5)`, trailing zero decimals dropped but the `.` kept, exact zero as `0`,
/// a non-zero value that rounds to zero as `0.0000`.
///
/// The rounded value `t` is an integral double; below 2^64 it is printed from its exact `u64`
/// (`t as u64` is exact there), so no general float formatting runs. Beyond that (and for a
/// NaN or an infinity, which [`encode`] refuses before formatting) the text is
/// [`format_weight_reference`]'s. Tested against it on every number of the IvP goldens and on
/// millions of random and tie values.
pub fn format_weight(w: f64, out: &mut String) {
    // The encoder's own writer (one weight after a `,`), so this is the code it runs.
    let mut buf = PieceBuf::<64>::new();
    if buf.weight(w) {
        // Only ASCII digits, '.' and '-' were written.
        out.push_str(std::str::from_utf8(&buf.buf[1..buf.n]).unwrap_or_default());
    } else {
        format_weight_reference(w, out);
    }
}

/// "00", "01", ..., "99".
const PAIRS: [u8; 200] = {
    let mut t = [0u8; 200];
    let mut i = 0;
    while i < 100 {
        t[2 * i] = b'0' + (i / 10) as u8;
        t[2 * i + 1] = b'0' + (i % 10) as u8;
        i += 1;
    }
    t
};

/// [`format_weight`] by general float formatting (`{:.0}` of the rounded value, which prints an
/// integral double exactly): the formatter it replaced, kept as its reference and for values
/// of 2^64 and beyond.
pub fn format_weight_reference(w: f64, out: &mut String) {
    if w < 0.0 {
        out.push('-');
    }
    let a = w.abs();
    if a == 0.0 {
        out.push('0');
        return;
    }
    let t = (a * 10000.0 + 0.5).trunc();
    // `{:.0}` prints an integral f64 exactly, for any magnitude (MOOS-IvP casts to `long`, which
    // overflows for |w| > ~9.2e14; deliberate deviation: we keep printing the right digits).
    let digits = format!("{t:.0}");
    let digits = if digits.len() < 5 { format!("{digits:0>5}") } else { digits };
    let (int, frac) = digits.split_at(digits.len() - 4);
    out.push_str(int);
    out.push('.');
    if t == 0.0 {
        out.push_str(frac);
    } else {
        out.push_str(frac.trim_end_matches('0'));
    }
}

/// Encode a function in MOOS-IvP's string format (`IvPFunctionToString`), byte for byte.
pub fn encode(f: &IvPFunction) -> Result<String, EncodeError> {
    let mut s = String::new();
    encode_into(f, &mut s)?;
    Ok(s)
}

/// [`encode`] into `s` (cleared first), so a caller can keep one buffer across iterations. On
/// an error `s` holds a partial text.
pub fn encode_into(f: &IvPFunction, s: &mut String) -> Result<(), EncodeError> {
    let degree_at = encode_header(f, s)?;
    // The pieces: written through a stack buffer into the bytes of `s` (ASCII only).
    let mut bytes = std::mem::take(s).into_bytes();
    let r = encode_pieces(f.pdmap(), &mut bytes).map(|degree| {
        // The map's degree (the highest of its pieces, 0 or 1), found while writing them.
        if let Some(c) = bytes.get_mut(degree_at) {
            *c = b'0' + degree;
        }
    });
    // Everything written is ASCII or came from a `str`, so this never takes the lossy arm.
    *s = String::from_utf8(bytes)
        .unwrap_or_else(|e| String::from_utf8_lossy(e.as_bytes()).into_owned());
    r
}

/// Everything up to and including the `F` before the pieces, into `s` (cleared first), with
/// `0` for the degree; returns where the degree digit is, for [`encode_into`] to write the
/// degree [`encode_pieces`] finds (a piece's degree is 0 or 1: one digit).
fn encode_header(f: &IvPFunction, s: &mut String) -> Result<usize, EncodeError> {
    s.clear();
    let m = f.pdmap();
    let ctx = f.context();
    if ctx.contains(',') {
        return Err(EncodeError::CommaInContext(ctx.to_string()));
    }
    if m.is_empty() {
        return Err(EncodeError::NoPieces);
    }
    if !f.pwt().is_finite() {
        return Err(EncodeError::NonFinite { piece: usize::MAX, weight: 0, value: f.pwt() });
    }
    let dom = m.domain();
    let dim = dom.size();
    s.reserve(64 + m.len() * (dim * 8 + (dim + 1) * 9));
    // (Writing into a `String` cannot fail.)
    let _ = write!(s, "H,{},{ctx},{dim},{},", ctx.len(), m.len());
    let degree_at = s.len();
    s.push_str("0,");
    push_compact5(f.pwt(), s);
    s.push_str(",D,");
    // The domain as `IvPDomain::to_string_with_sep(';')` writes it.
    for (i, v) in dom.vars().iter().enumerate() {
        if i > 0 {
            s.push(':');
        }
        s.push_str(v.name());
        s.push(';');
        push_compact5(v.low(), s);
        s.push(';');
        push_compact5(v.high(), s);
        let _ = write!(s, ";{}", v.points());
    }
    s.push_str(",G,");
    for g in m.gel_box() {
        let _ = write!(s, "{g},");
    }
    s.push('F');
    Ok(degree_at)
}

/// [`compact_fixed5`] of `x` appended to `out`. An integral value below 2^63 in magnitude is
/// printed from its integer (`{:.5}` gives its digits and `.00000`, which the compaction drops;
/// `-0` becomes `0` either way), without general float formatting.
fn push_compact5(x: f64, out: &mut String) {
    if x.abs() < FAST_WEIGHT_LIMIT {
        let i = x as i64;
        if i as f64 == x {
            let _ = write!(out, "{i}");
            return;
        }
    }
    out.push_str(&compact_fixed5(x));
}

/// [`encode_header`] by general formatting (`compact_fixed5`, `to_string`,
/// `IvPDomain::to_string_with_sep`): the header [`encode_reference`] writes.
fn encode_header_reference(f: &IvPFunction, s: &mut String) -> Result<(), EncodeError> {
    // The same checks, in the same order.
    encode_header(f, s)?;
    s.clear();
    let m = f.pdmap();
    let ctx = f.context();
    s.push_str("H,");
    s.push_str(&ctx.len().to_string());
    s.push(',');
    s.push_str(ctx);
    s.push(',');
    s.push_str(&m.domain().size().to_string());
    s.push(',');
    s.push_str(&m.len().to_string());
    s.push(',');
    s.push_str(&m.degree().to_string());
    s.push(',');
    s.push_str(&compact_fixed5(f.pwt()));
    s.push_str(",D,");
    s.push_str(&m.domain().to_string_with_sep(';'));
    s.push_str(",G,");
    for g in m.gel_box() {
        s.push_str(&g.to_string());
        s.push(',');
    }
    s.push('F');
    Ok(())
}

/// [`push_compact5`] for tests: its text and [`compact_fixed5`]'s.
#[doc(hidden)]
pub fn compact5_pair(x: f64) -> (String, String) {
    let mut s = String::new();
    push_compact5(x, &mut s);
    (s, compact_fixed5(x))
}

/// Decimal text of 0..=1023 packed for one unaligned 8-byte store: the digits in the low bytes
/// (little-endian order), the digit count in the top byte.
const SMALL: [u64; 1024] = {
    let mut t = [0u64; 1024];
    let mut v = 0;
    while v < 1024 {
        let nd = if v < 10 {
            1
        } else if v < 100 {
            2
        } else if v < 1000 {
            3
        } else {
            4
        };
        let mut x = v;
        let mut k = nd;
        let mut packed = 0u64;
        while k > 0 {
            k -= 1;
            packed |= ((b'0' + (x % 10) as u8) as u64) << (8 * k);
            x /= 10;
        }
        t[v] = packed | ((nd as u64) << 56);
        v += 1;
    }
    t
};

/// A weight's `.` and 4 fraction digits for each fraction 0..=9999 of the rounded value, packed
/// for one unaligned store: the text `.dddd` in the low 5 bytes (little-endian order), in the
/// top byte how many of those bytes are printed (`.` and the digits up to the last non-zero
/// one: trailing zeros dropped, the `.` kept). A value that rounds to 0 prints all 5
/// (`0.0000`); the writer handles that case.
static FRAC: [u64; 10_000] = {
    let mut t = [0u64; 10_000];
    let mut f = 0;
    while f < 10_000 {
        let digits = [f / 1000, f / 100 % 10, f / 10 % 10, f % 10];
        let mut packed = b'.' as u64;
        let mut k = 0;
        let mut len = 1;
        while k < 4 {
            packed |= ((b'0' + digits[k] as u8) as u64) << (8 * (k + 1));
            if digits[k] != 0 {
                len = k + 2;
            }
            k += 1;
        }
        t[f] = packed | ((len as u64) << 56);
        f += 1;
    }
    t
};

/// Below this the rounded weight `x = |w| * 10^4 + 0.5` is converted with one signed
/// conversion (`x as i64` is `trunc(x)` exactly for 0 <= x < 2^63); a NaN fails the test.
const FAST_WEIGHT_LIMIT: f64 = 9_223_372_036_854_775_808.0;

/// The encoder's output chunk: pieces are written into it without per-number capacity checks
/// (a piece is at most [`PieceBuf::PIECE_MAX`] bytes) and it is appended to the output when it
/// has less than that left.
struct PieceBuf<const CAP: usize> {
    buf: [u8; CAP],
    n: usize,
}

/// The encoder's chunk size.
const CHUNK: usize = 4096;

impl<const CAP: usize> PieceBuf<CAP> {
    /// The longest piece text: 2 x MAX_DIM bounds of `,X` + 10 digits, MAX_DIM + 1 weights of
    /// `,-` + 20 digits + `.` + 4 digits, and 16 bytes of slack for the packed stores.
    const PIECE_MAX: usize = 2 * crate::pbox::MAX_DIM * 12 + (crate::pbox::MAX_DIM + 1) * 27 + 16;

    fn new() -> Self {
        PieceBuf { buf: [0; CAP], n: 0 }
    }

    #[inline]
    fn flush(&mut self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.buf[..self.n]);
        self.n = 0;
    }

    /// 8 bytes at `at` (the text is the low bytes; the rest is overwritten by what follows).
    #[inline(always)]
    fn put8(&mut self, at: usize, v: u64) {
        self.buf[at..at + 8].copy_from_slice(&v.to_le_bytes());
    }

    /// An unsigned number in decimal at `at`; returns the end.
    #[inline(always)]
    fn uint_at(&mut self, at: usize, v: u64) -> usize {
        if v < 1024 {
            let p = SMALL[v as usize];
            self.put8(at, p);
            at + (p >> 56) as usize
        } else {
            self.uint_long(at, v)
        }
    }

    #[inline(never)]
    fn uint_long(&mut self, at: usize, v: u64) -> usize {
        // At most 20 digits, written from the end of a scratch array.
        let mut t = [0u8; 20];
        let mut k = t.len();
        let mut v = v;
        while v >= 100 {
            let d = (v % 100) as usize * 2;
            v /= 100;
            t[k - 2] = PAIRS[d];
            t[k - 1] = PAIRS[d + 1];
            k -= 2;
        }
        if v >= 10 {
            let d = v as usize * 2;
            t[k - 2] = PAIRS[d];
            t[k - 1] = PAIRS[d + 1];
            k -= 2;
        } else {
            t[k - 1] = b'0' + v as u8;
            k -= 1;
        }
        let digits = &t[k..];
        self.buf[at..at + digits.len()].copy_from_slice(digits);
        at + digits.len()
    }

    /// `,` then `X` if the bound is exclusive, then the index (uncached path).
    #[inline]
    fn bound(&mut self, incl: bool, v: u32) {
        self.buf[self.n] = b',';
        self.buf[self.n + 1] = b'X';
        let at = self.n + 1 + usize::from(!incl);
        self.n = self.uint_at(at, u64::from(v));
    }

    /// 16 packed bytes (text in the low 15, its length in the top byte) at the end.
    #[inline(always)]
    fn packed(&mut self, t: u128) {
        let n = self.n;
        self.buf[n..n + 16].copy_from_slice(&t.to_le_bytes());
        self.n = n + (t >> 120) as usize;
    }

    /// `,` then the weight as [`format_weight`] prints it. False, with nothing written, when
    /// the fast path does not cover it (a rounded value of 2^63 and beyond, a NaN or an
    /// infinity).
    #[inline(always)]
    fn weight(&mut self, w: f64) -> bool {
        let n = self.n;
        // One range check for the whole weight (at most 27 bytes and an 8-byte store); the
        // writes below index a window of known length.
        let Some(win) = self.buf.get_mut(n..n + 40) else { return false };
        let a = w.abs();
        if a == 0.0 {
            // Either zero, -0.0 included: `0`.
            win[0] = b',';
            win[1] = b'0';
            self.n = n + 2;
            return true;
        }
        let x = a * 10000.0 + 0.5;
        // (A NaN is not `Less`.)
        if x.partial_cmp(&FAST_WEIGHT_LIMIT) != Some(std::cmp::Ordering::Less) {
            return false;
        }
        // `x as i64` truncates toward zero: `trunc(x)` exactly for 0 <= x < 2^63, without a
        // call to `f64::trunc` (a libm call on baseline x86-64).
        let v = x as i64 as u64;
        win[0] = b',';
        win[1] = b'-';
        let at = 1 + usize::from(w.is_sign_negative());
        let int = v / 10_000;
        // `.` and the 4 fraction digits as one 5-byte text, and how much of it is printed.
        let f = FRAC[(v % 10_000) as usize];
        // A non-zero value that rounds to 0 keeps `0.0000`.
        let len = if v == 0 { 5 } else { (f >> 56) as usize };
        if int < 1000 {
            // Up to 3 integer digits and the 5 bytes of the fraction: one 8-byte store (the
            // length byte of `f` is shifted out: there is at least one integer digit).
            let p = SMALL[int as usize];
            let nd = (p >> 56) as usize & 3;
            let t = (p & 0xff_ffff) | f << (8 * nd);
            win[at..at + 8].copy_from_slice(&t.to_le_bytes());
            self.n = n + at + nd + len;
        } else {
            let e = self.uint_at(n + at, int);
            self.put8(e, f & 0xff_ffff_ffff);
            self.n = e + len;
        }
        true
    }
}

/// The text `,[X]lo,[X]hi` of a piece's interval in one dimension, packed as
/// [`PieceBuf::packed`] writes it: the pieces of a function share few distinct intervals per
/// dimension (a uniform grid and a few refined regions), so they are cached, one slot per
/// (dimension, low index), holding the last interval seen with that low index; the slots stay
/// from one function to the next of the same layout (see [`IntervalTexts::prepare`]).
///
/// A slot is the packed text itself with the interval's key (see [`IntervalTexts::key`]) in
/// bytes 12 and 13, which the text never reaches (at most `,X1023,X1023`, 12 bytes): one load
/// and one compare find it, and the key bytes written past the text's end are overwritten by
/// what follows.
struct IntervalTexts {
    /// Slot `offset[d] + lo`: 0 (empty) or the cached text with its key.
    slots: Vec<u128>,
    offset: [usize; crate::pbox::MAX_DIM],
    /// Low indices below `limit[d]` are cached.
    limit: [u32; crate::pbox::MAX_DIM],
}

impl IntervalTexts {
    /// Indices up to this (exclusive) are cached (their digits come from [`SMALL`]).
    const MAX_INDEX: u32 = 1024;
    /// Where the key sits in a slot.
    const KEY_SHIFT: u32 = 96;

    /// No slots (every [`Self::prepare`] of a non-empty domain sets them up).
    const fn empty() -> Self {
        IntervalTexts {
            slots: Vec::new(),
            offset: [0; crate::pbox::MAX_DIM],
            limit: [0; crate::pbox::MAX_DIM],
        }
    }

    /// Set the slots up for `m`'s domain. The slots of the previous function are kept when
    /// its layout (each dimension's first slot and cached index count) is the same: a slot
    /// then stands for the same dimension and low index, and a text is a function of its low
    /// index and its key alone (both indices and flags), so a kept slot whose key matches
    /// holds the very text [`Self::text`] would write. Otherwise every slot starts empty.
    fn prepare(&mut self, m: &PdMap) {
        let dom = m.domain();
        let mut offset = [0; crate::pbox::MAX_DIM];
        let mut limit = [0; crate::pbox::MAX_DIM];
        let mut total = 0usize;
        for d in 0..dom.size().min(crate::pbox::MAX_DIM) {
            offset[d] = total;
            limit[d] = dom.points(d).min(Self::MAX_INDEX);
            total += limit[d] as usize;
        }
        if offset != self.offset || limit != self.limit || self.slots.len() != total {
            self.slots.clear();
            self.slots.resize(total, 0);
            self.offset = offset;
            self.limit = limit;
        }
    }

    /// The high index, the two flags of an interval and a set bit (14 bits, never 0; the low
    /// index is the slot).
    #[inline(always)]
    fn key(b: &Bound) -> u32 {
        (b.hi as u32) << 3 | u32::from(b.lo_incl) << 2 | u32::from(b.hi_incl) << 1 | 1
    }

    /// The packed text of `b` (both indices below [`Self::MAX_INDEX`]): each index's digits
    /// are stored as a whole 8-byte word (no copy of a variable length) and the bytes past
    /// the text are masked off.
    fn text(b: &Bound) -> u128 {
        let mut t = [0u8; 24];
        let mut k = 0;
        for (incl, v) in [(b.lo_incl, b.lo), (b.hi_incl, b.hi)] {
            t[k] = b',';
            t[k + 1] = b'X';
            k += 1 + usize::from(!incl);
            let p = SMALL[(v as usize) & 1023];
            t[k..k + 8].copy_from_slice(&p.to_le_bytes());
            k += (p >> 56) as usize;
        }
        // At most `,X1023,X1023`: 12 bytes.
        let mut head = [0u8; 16];
        head.copy_from_slice(&t[..16]);
        let text = u128::from_le_bytes(head) & ((1u128 << (8 * k)) - 1);
        text | (k as u128) << 120
    }

    /// Write `b` of dimension `d`; false (nothing written) for a negative bound.
    #[inline(always)]
    fn write<const CAP: usize>(&mut self, d: usize, b: &Bound, out: &mut PieceBuf<CAP>) -> bool {
        // (A negative index, as a `u32`, fails both tests.)
        let (lo, hi) = (b.lo as u32, b.hi as u32);
        if lo < self.limit[d] && hi < Self::MAX_INDEX {
            let key = Self::key(b);
            let Some(e) = self.slots.get_mut(self.offset[d] + lo as usize) else {
                // (Never: the slots cover every index below the limits.)
                out.bound(b.lo_incl, lo);
                out.bound(b.hi_incl, hi);
                return true;
            };
            if (*e >> Self::KEY_SHIFT) as u32 & 0x3fff != key {
                *e = Self::text(b) | u128::from(key) << Self::KEY_SHIFT;
            }
            out.packed(*e);
        } else {
            if (b.lo | b.hi) < 0 {
                return false;
            }
            out.bound(b.lo_incl, lo);
            out.bound(b.hi_incl, hi);
        }
        true
    }
}

/// The `,lo,hi,...,w0,w1,...` fields of every piece (the part after `F`); returns the highest
/// degree of the pieces (`PdMap::degree`, without a pass of its own).
fn encode_pieces(m: &PdMap, out: &mut Vec<u8>) -> Result<u8, EncodeError> {
    let Some(first) = m.boxes().first() else { return Ok(1) };
    // Unrolled for the piece shape of the first piece (dimensions, weight count); a piece of
    // another shape takes the general writer.
    match (first.dim(), first.weights().len()) {
        (1, 1) => pieces::<1, 1>(m, out),
        (1, 2) => pieces::<1, 2>(m, out),
        (2, 1) => pieces::<2, 1>(m, out),
        (2, 3) => pieces::<2, 3>(m, out),
        (3, 1) => pieces::<3, 1>(m, out),
        (3, 4) => pieces::<3, 4>(m, out),
        (4, 1) => pieces::<4, 1>(m, out),
        (4, 5) => pieces::<4, 5>(m, out),
        _ => pieces::<0, 0>(m, out),
    }
}

/// [`encode_pieces`] for pieces of `D` dimensions and `W` weights (`D = 0`: any shape).
fn pieces<const D: usize, const W: usize>(m: &PdMap, out: &mut Vec<u8>) -> Result<u8, EncodeError> {
    // The kept texts taken out for this function (a local again, as the loop wants it) and
    // put back after it.
    let mut texts = TEXTS.with(std::cell::Cell::take);
    let r = pieces_with::<D, W>(m, &mut texts, out);
    TEXTS.with(|cell| cell.set(texts));
    r
}

thread_local! {
    /// The interval texts of the last function this thread encoded, kept for the next one
    /// (the helm encodes every function of every iteration over one domain): no slot array
    /// to allocate and zero per function, and the texts found again (see
    /// [`IntervalTexts::prepare`]).
    static TEXTS: std::cell::Cell<IntervalTexts> =
        const { std::cell::Cell::new(IntervalTexts::empty()) };
}

impl Default for IntervalTexts {
    fn default() -> Self {
        Self::empty()
    }
}

/// [`pieces`] with the interval texts `texts`.
#[inline(always)]
fn pieces_with<const D: usize, const W: usize>(
    m: &PdMap,
    texts: &mut IntervalTexts,
    out: &mut Vec<u8>,
) -> Result<u8, EncodeError> {
    texts.prepare(m);
    let mut d = PieceBuf::<CHUNK>::new();
    let mut degree = 0u8;
    for (i, b) in m.boxes().iter().enumerate() {
        if d.n > CHUNK - PieceBuf::<CHUNK>::PIECE_MAX {
            d.flush(out);
        }
        let shaped = if D == 0 {
            None
        } else {
            <&[Bound; D]>::try_from(b.bounds()).ok().zip(<&[f64; W]>::try_from(b.weights()).ok())
        };
        let r = match shaped {
            Some((bounds, ws)) => {
                // `W` weights: degree 1 for `D + 1` of them, 0 for one.
                degree |= u8::from(W > 1);
                d.piece(texts, bounds, ws)
            }
            None => {
                degree = degree.max(b.degree());
                d.piece(texts, b.bounds(), b.weights())
            }
        };
        if let Err(bad) = r {
            d.flush(out);
            piece_error(b, i, bad, out)?;
        }
    }
    d.flush(out);
    Ok(degree)
}

/// What stopped [`PieceBuf::piece`]: a negative bound, or a weight the fast writer does not
/// cover (its index; the weights before it are written).
enum PieceStop {
    Negative(i32),
    Weight(usize),
}

/// The rest of piece `i` after a [`PieceStop`]: an error, or the remaining weights by the
/// reference formatter.
#[cold]
#[inline(never)]
fn piece_error(
    b: &IvPBox,
    i: usize,
    stop: PieceStop,
    out: &mut Vec<u8>,
) -> Result<(), EncodeError> {
    let j0 = match stop {
        PieceStop::Negative(value) => return Err(EncodeError::NegativeBound { piece: i, value }),
        PieceStop::Weight(j) => j,
    };
    let mut t = String::new();
    for (j, &w) in b.weights().iter().enumerate().skip(j0) {
        if !w.is_finite() {
            return Err(EncodeError::NonFinite { piece: i, weight: j, value: w });
        }
        t.push(',');
        format_weight_reference(w, &mut t);
    }
    out.extend_from_slice(t.as_bytes());
    Ok(())
}

impl<const CAP: usize> PieceBuf<CAP> {
    /// One piece: its intervals from `texts`, then its weights. The bounds and weights come as
    /// arrays when the shape is known (the loops unroll) or as slices.
    #[inline(always)]
    fn piece<B, Wt>(
        &mut self,
        texts: &mut IntervalTexts,
        bounds: &B,
        ws: &Wt,
    ) -> Result<(), PieceStop>
    where
        B: AsRef<[Bound]> + ?Sized,
        Wt: AsRef<[f64]> + ?Sized,
    {
        for (k, bd) in bounds.as_ref().iter().enumerate() {
            if !texts.write(k, bd, self) {
                return Err(PieceStop::Negative(if bd.lo < 0 { bd.lo } else { bd.hi }));
            }
        }
        for (j, &w) in ws.as_ref().iter().enumerate() {
            if !self.weight(w) {
                return Err(PieceStop::Weight(j));
            }
        }
        Ok(())
    }
}

/// [`encode`] by general formatting (`to_string` of every bound, [`format_weight_reference`]
/// of every weight): the straightforward encoder the fast piece writer is tested against.
#[doc(hidden)]
pub fn encode_reference(f: &IvPFunction) -> Result<String, EncodeError> {
    let mut s = String::new();
    encode_header_reference(f, &mut s)?;
    for (i, b) in f.pdmap().boxes().iter().enumerate() {
        for bd in b.bounds() {
            for (incl, v) in [(bd.lo_incl, bd.lo), (bd.hi_incl, bd.hi)] {
                if v < 0 {
                    return Err(EncodeError::NegativeBound { piece: i, value: v });
                }
                s.push(',');
                if !incl {
                    s.push('X');
                }
                s.push_str(&v.to_string());
            }
        }
        for (j, &w) in b.weights().iter().enumerate() {
            if !w.is_finite() {
                return Err(EncodeError::NonFinite { piece: i, weight: j, value: w });
            }
            s.push(',');
            format_weight_reference(w, &mut s);
        }
    }
    Ok(s)
}

/// Byte cursor over the encoded text.
struct Cur<'a> {
    b: &'a [u8],
    i: usize,
}

impl<'a> Cur<'a> {
    fn err<T>(&self, reason: impl Into<String>) -> Result<T, DecodeError> {
        Err(DecodeError::Syntax { pos: self.i, reason: reason.into() })
    }

    fn expect(&mut self, lit: &str) -> Result<(), DecodeError> {
        if self.b[self.i..].starts_with(lit.as_bytes()) {
            self.i += lit.len();
            Ok(())
        } else {
            self.err(format!("expected '{lit}'"))
        }
    }

    /// Field up to (not including) the next comma, consuming the comma.
    fn field(&mut self, what: &str) -> Result<(usize, &'a str), DecodeError> {
        let start = self.i;
        let rest = &self.b[start..];
        let Some(k) = rest.iter().position(|&c| c == b',') else {
            return self.err(format!("missing ',' after {what}"));
        };
        self.i = start + k + 1;
        let s = std::str::from_utf8(&rest[..k]).map_err(|_| DecodeError::Syntax {
            pos: start,
            reason: format!("{what} is not UTF-8"),
        })?;
        Ok((start, s))
    }

    fn uint(&mut self, what: &str) -> Result<u64, DecodeError> {
        let (pos, s) = self.field(what)?;
        parse_uint(s).ok_or_else(|| DecodeError::Syntax {
            pos,
            reason: format!("{what} '{s}' is not an unsigned integer"),
        })
    }

    /// A bound: optional `X` then digits, then a comma.
    fn bound(&mut self, what: &str) -> Result<(bool, i32), DecodeError> {
        let incl = if self.b.get(self.i) == Some(&b'X') {
            self.i += 1;
            false
        } else {
            true
        };
        let (pos, s) = self.field(what)?;
        let v = parse_uint(s).and_then(|v| i32::try_from(v).ok()).ok_or_else(|| {
            DecodeError::Syntax { pos, reason: format!("{what} '{s}' is not a valid index") }
        })?;
        Ok((incl, v))
    }

    /// A signed decimal weight ending at a comma or at the end of the text.
    fn weight(&mut self, last: bool) -> Result<f64, DecodeError> {
        let start = self.i;
        let rest = &self.b[start..];
        let k = rest.iter().position(|&c| c == b',');
        let end = match (k, last) {
            (Some(k), false) => k,
            (None, true) => rest.len(),
            (Some(_), true) => {
                let k = k.unwrap_or(0);
                return Err(DecodeError::Syntax {
                    pos: start + k,
                    reason: "unexpected data after the last weight".into(),
                });
            }
            (None, false) => {
                return Err(DecodeError::Syntax {
                    pos: start + rest.len(),
                    reason: "text ends before all pieces were read".into(),
                })
            }
        };
        self.i = start + end + usize::from(!last);
        moos_decimal(&rest[..end], true).ok_or_else(|| DecodeError::Syntax {
            pos: start,
            reason: format!(
                "weight '{}' is not a decimal number",
                String::from_utf8_lossy(&rest[..end])
            ),
        })
    }
}

fn parse_uint(s: &str) -> Option<u64> {
    if s.is_empty() || !s.bytes().all(|c| c.is_ascii_digit()) {
        return None;
    }
    s.parse().ok()
}

/// Decimal reader of MOOS-IvP's decoder: integer digits accumulated as `v*10 + d`, fraction
/// digits added as `d * frac` with `frac` starting at 0.1 and divided by 10 each time. Reproduced
/// (rather than a correctly rounded parse) so decoded weights equal the original bit for bit.
fn moos_decimal(s: &[u8], signed: bool) -> Option<f64> {
    let (neg, body) = match s.first() {
        Some(b'-') if signed => (true, &s[1..]),
        _ => (false, s),
    };
    if body.is_empty() {
        return None;
    }
    let mut v = 0.0f64;
    let mut frac = 0.1f64;
    let mut left = true;
    let mut digits = 0usize;
    for &c in body {
        match c {
            b'.' if left => left = false,
            b'0'..=b'9' => {
                let d = f64::from(c - b'0');
                if left {
                    v = v * 10.0 + d;
                } else {
                    v += d * frac;
                    frac /= 10.0;
                }
                digits += 1;
            }
            _ => return None,
        }
    }
    if digits == 0 {
        return None;
    }
    Some(if neg { -v } else { v })
}

/// Decode a MOOS-IvP encoded function (`StringToIvPFunction`). Every malformation is reported
/// with its byte offset (the original reads out of bounds or loops instead).
pub fn decode(text: &str) -> Result<IvPFunction, DecodeError> {
    let mut c = Cur { b: text.as_bytes(), i: 0 };
    c.expect("H,")?;
    let ctx_len = c.uint("context length")?;
    let (ctx_pos, ctx) = c.field("context")?;
    if ctx.len() as u64 != ctx_len {
        // The original ignores the declared length and reads up to the comma; so do we.
        tracing::warn!(
            pos = ctx_pos,
            ctx_len,
            actual = ctx.len(),
            "IvP function context length mismatch"
        );
    }
    let dim_pos = c.i;
    let dim = c.uint("dimension count")? as usize;
    let pcs_pos = c.i;
    let pcs = c.uint("piece count")?;
    let deg_pos = c.i;
    let deg = c.uint("degree")?;
    if deg > 1 {
        // Deliberate deviation: degree 2 ("experimental, unused by the helm") is not supported.
        return Err(DecodeError::Syntax {
            pos: deg_pos,
            reason: format!("unsupported degree {deg}"),
        });
    }
    let (pwt_pos, pwt_s) = c.field("priority weight")?;
    let pwt = moos_decimal(pwt_s.as_bytes(), false).ok_or_else(|| DecodeError::Syntax {
        pos: pwt_pos,
        reason: format!("priority weight '{pwt_s}' is not an unsigned decimal"),
    })?;
    c.expect("D,")?;
    let (dom_pos, dom_s) = c.field("domain")?;
    let domain = parse_tuples(dom_s, ';', dom_pos)
        .map_err(|e| DecodeError::Domain { pos: dom_pos, source: e })?;
    if domain.size() != dim {
        return Err(DecodeError::Syntax {
            pos: dim_pos,
            reason: format!("header says {dim} dimensions, domain has {}", domain.size()),
        });
    }
    c.expect("G,")?;
    let mut gel = Vec::with_capacity(dim);
    for _ in 0..dim {
        let p = c.i;
        let g = c.uint("gel size")?;
        let g = i32::try_from(g).map_err(|_| DecodeError::Syntax {
            pos: p,
            reason: format!("gel size {g} too large"),
        })?;
        gel.push(g);
    }
    c.expect("F,")?;
    // Guard against absurd piece counts before allocating: each piece needs at least
    // 2*dim+wtc fields of >= 2 bytes.
    let wtc = deg as usize * dim + 1;
    let min_bytes = (2 * dim + wtc) as u64 * 2 - 1;
    if pcs == 0 || pcs.saturating_mul(min_bytes) > (text.len() - c.i + 1) as u64 {
        return Err(DecodeError::Syntax {
            pos: pcs_pos,
            reason: format!("piece count {pcs} does not match the text length"),
        });
    }
    let mut boxes = Vec::with_capacity(pcs as usize);
    let mut starts = Vec::with_capacity(pcs as usize);
    for i in 0..pcs as usize {
        let start = c.i;
        starts.push(start);
        let mut bounds = Vec::with_capacity(dim);
        for _ in 0..dim {
            let (lo_incl, lo) = c.bound("low bound")?;
            let (hi_incl, hi) = c.bound("high bound")?;
            bounds.push(Bound { lo, hi, lo_incl, hi_incl });
        }
        let mut w = Vec::with_capacity(wtc);
        for j in 0..wtc {
            let last = i + 1 == pcs as usize && j + 1 == wtc;
            w.push(c.weight(last)?);
        }
        let b = IvPBox::new(bounds, deg as u8, w).map_err(|e| DecodeError::Piece {
            piece: i,
            pos: start,
            source: PdMapError::Box(e),
        })?;
        boxes.push(b);
    }
    let mut m = PdMap::new(domain, boxes).map_err(|e| {
        let piece = match &e {
            PdMapError::PieceDim { piece, .. } | PdMapError::OutOfDomain { piece, .. } => *piece,
            _ => 0,
        };
        DecodeError::Piece { piece, pos: starts.get(piece).copied().unwrap_or(0), source: e }
    })?;
    m.set_gel_box(gel).map_err(|e| DecodeError::Piece { piece: 0, pos: 0, source: e })?;
    let mut f = IvPFunction::new(m);
    f.set_pwt(pwt);
    f.set_context(ctx);
    Ok(f)
}

/// Split an encoded function into `BHV_IPF` packets (`IvPFunctionToVector`): body size
/// `packet_size - (len(id) + 50)`, `count = len / body + 1`, packet `k` is
/// `P,<id>,<count>,<k>,<chunk>`. (As in the original, a length that is an exact multiple of
/// the body size yields a final empty chunk.)
pub fn packetize(encoded: &str, id: &str, packet_size: usize) -> Result<Vec<String>, EncodeError> {
    let header = id.len() + 50;
    if packet_size <= header {
        return Err(EncodeError::PacketTooSmall { size: packet_size, id: id.to_string() });
    }
    if !encoded.is_ascii() {
        // Chunks are cut at byte offsets, as in the original; a non-ASCII text could be cut
        // inside a character, so it is refused instead of being corrupted.
        return Err(EncodeError::NonAscii);
    }
    let body = packet_size - header;
    let len = encoded.len();
    let count = len / body + 1;
    let mut out = Vec::with_capacity(count);
    let mut head = String::with_capacity(id.len() + 24);
    head.push_str("P,");
    head.push_str(id);
    head.push(',');
    head.push_str(&count.to_string());
    head.push(',');
    for k in 0..count {
        let a = (k * body).min(len);
        let b = ((k + 1) * body).min(len);
        // ASCII, so every byte offset is a character boundary.
        let chunk = encoded.get(a..b).unwrap_or_default();
        // The index written in place (no string of its own per packet).
        let index_len = (k + 1).checked_ilog10().unwrap_or(0) as usize + 1;
        let mut p = String::with_capacity(head.len() + index_len + 1 + chunk.len());
        p.push_str(&head);
        push_uint(&mut p, k + 1);
        p.push(',');
        p.push_str(chunk);
        out.push(p);
    }
    Ok(out)
}

/// `v` in decimal appended to `s` (from [`SMALL`] below 1024, no formatting machinery).
fn push_uint(s: &mut String, v: usize) {
    match SMALL.get(v) {
        Some(&p) => {
            let digits = p.to_le_bytes();
            for &c in &digits[..(p >> 56) as usize] {
                s.push(char::from(c));
            }
        }
        None => {
            let _ = write!(s, "{v}");
        }
    }
}

/// Reassemble packets of one function (any order) into the encoded string.
pub fn unpacketize<S: AsRef<str>>(packets: &[S]) -> Result<String, DecodeError> {
    let mut id: Option<String> = None;
    let mut count = 0usize;
    let mut chunks: Vec<Option<String>> = Vec::new();
    for p in packets {
        let p = p.as_ref();
        let rest = p
            .strip_prefix("P,")
            .ok_or_else(|| DecodeError::Packet(format!("'{p}' does not start with 'P,'")))?;
        let mut it = rest.splitn(4, ',');
        let pid = it.next().unwrap_or_default();
        let cnt: usize = it
            .next()
            .and_then(|s| s.parse().ok())
            .ok_or_else(|| DecodeError::Packet(format!("bad packet count in '{p}'")))?;
        let idx: usize = it
            .next()
            .and_then(|s| s.parse().ok())
            .ok_or_else(|| DecodeError::Packet(format!("bad packet index in '{p}'")))?;
        let chunk = it.next().unwrap_or_default();
        match &id {
            None => {
                if cnt == 0 || cnt > packets.len() {
                    return Err(DecodeError::Packet(format!(
                        "packet count {cnt} but {} packets given",
                        packets.len()
                    )));
                }
                id = Some(pid.to_string());
                count = cnt;
                chunks = vec![None; cnt];
            }
            Some(i) if i != pid || cnt != count => {
                return Err(DecodeError::Packet(format!(
                    "packet '{p}' belongs to another function"
                )));
            }
            _ => {}
        }
        if idx == 0 || idx > count {
            return Err(DecodeError::Packet(format!("packet index {idx} out of 1..={count}")));
        }
        chunks[idx - 1] = Some(chunk.to_string());
    }
    let mut s = String::new();
    for (k, c) in chunks.into_iter().enumerate() {
        s.push_str(&c.ok_or_else(|| DecodeError::Packet(format!("packet {} missing", k + 1)))?);
    }
    if id.is_none() {
        return Err(DecodeError::Packet("no packets".into()));
    }
    Ok(s)
}
