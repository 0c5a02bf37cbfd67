//! Reader for the annotated capture files of `shared/data/moos-wire/*.hex` (format in that
//! folder's README). Shared by the codec and DB replay tests.
#![allow(dead_code)]

use std::path::PathBuf;

pub(crate) use mmocic_tests::moos_wire::CAPTURES;

/// The `moos-wire` capture directory (fails the test when missing).
pub(crate) fn data_dir() -> PathBuf {
    mmocic_tests::moos_wire::dir()
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Dir {
    /// `>` client → DB
    ToDb,
    /// `<` DB → client
    ToClient,
}

/// A decoded string value from a comment: either full bytes or a truncated binary preview.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum ShownBytes {
    Exact(Vec<u8>),
    /// `<N bytes: hexprefix...>`
    Preview {
        len: usize,
        prefix: Vec<u8>,
    },
}

impl ShownBytes {
    pub(crate) fn matches(&self, actual: &[u8]) -> bool {
        match self {
            Self::Exact(v) => v == actual,
            Self::Preview { len, prefix } => actual.len() == *len && actual.starts_with(prefix),
        }
    }
}

/// The fields a `msg[i] ...` comment gives.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ShownMsg {
    pub index: usize,
    pub len: i64,
    pub id: i64,
    pub kind: u8,
    pub dtype: u8,
    pub src: ShownBytes,
    pub aux: ShownBytes,
    pub comm: ShownBytes,
    pub key: ShownBytes,
    pub time: f64,
    pub dval: f64,
    pub dval2: f64,
    pub sval: ShownBytes,
    /// `(!! declared len X, parsed Y)`
    pub lie: Option<(i64, i64)>,
}

#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Note {
    Banner(Vec<u8>),
    Header {
        total: i64,
        count: i64,
        flag: i64,
    },
    Msg(Box<ShownMsg>),
    /// undecodable / trailing / unparsed bytes
    Malformed(String),
}

#[derive(Debug, Clone)]
pub(crate) struct Block {
    pub dir: Dir,
    pub note: Note,
    pub bytes: Vec<u8>,
    /// The `# t=...` line that preceded this block's group (time in s since capture start).
    pub t: f64,
}

#[derive(Debug, Clone, Default)]
pub(crate) struct Connection {
    pub number: usize,
    /// Time of the client's SYN (s since capture start).
    pub syn: f64,
    pub blocks: Vec<Block>,
    /// comment lines about TCP events (`client sends TCP FIN`, `DB sends TCP RST`, ...)
    pub events: Vec<(f64, String)>,
}

impl Connection {
    pub(crate) fn stream(&self, dir: Dir) -> Vec<u8> {
        self.blocks.iter().filter(|b| b.dir == dir).flat_map(|b| b.bytes.iter().copied()).collect()
    }
}

#[derive(Debug, Clone)]
pub(crate) struct Capture {
    pub name: String,
    pub header: Vec<String>,
    pub connections: Vec<Connection>,
}

pub(crate) fn load(name: &str) -> Capture {
    let path = data_dir().join(format!("{name}.hex"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| {
        panic!("capture {} is missing or unreadable ({e}); golden data is required", path.display())
    });
    parse(name, &text)
}

fn hexbytes(s: &str) -> Vec<u8> {
    let s = s.trim();
    assert!(s.len() % 2 == 0, "odd hex length in {s:?}");
    (0..s.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&s[i..i + 2], 16).unwrap_or_else(|_| panic!("bad hex {s:?}")))
        .collect()
}

pub(crate) fn parse(name: &str, text: &str) -> Capture {
    let mut cap = Capture { name: name.to_string(), header: Vec::new(), connections: Vec::new() };
    let mut cur: Option<Connection> = None;
    let mut pending: Option<Note> = None;
    let mut t = 0.0;
    for line in text.lines() {
        if let Some(rest) = line.strip_prefix("#@conn ") {
            if let Some(c) = cur.take() {
                cap.connections.push(c);
            }
            cur = Some(Connection {
                number: rest.trim().parse().expect("conn number"),
                ..Default::default()
            });
            continue;
        }
        if let Some(c) = line.strip_prefix('#') {
            let c = c.trim();
            // A malformation note without data lines (e.g. "packet ends early") still marks
            // the current packet as malformed.
            if let (Some(Note::Malformed(m)), Some(conn)) = (&pending, cur.as_mut()) {
                let dir = conn.blocks.last().map(|b| b.dir).unwrap_or(Dir::ToDb);
                conn.blocks.push(Block {
                    dir,
                    note: Note::Malformed(m.clone()),
                    bytes: Vec::new(),
                    t,
                });
                pending = None;
            }
            let Some(conn) = cur.as_mut() else {
                cap.header.push(c.to_string());
                continue;
            };
            if let Some(p) = c.find("SYN at t=") {
                let v: String =
                    c[p + 9..].chars().take_while(|ch| ch.is_ascii_digit() || *ch == '.').collect();
                conn.syn = v.parse().expect("SYN time");
            } else if let Some(r) = c.strip_prefix("t=") {
                let (ts, what) = r.split_once(' ').unwrap_or((r, ""));
                t = ts.parse().expect("time");
                if what.contains("TCP") {
                    conn.events.push((t, what.to_string()));
                }
            } else if let Some(r) = c.strip_prefix("protocol banner") {
                let q = r.find('"').expect("banner quote");
                let (s, _) = parse_quoted(&r[q..]);
                pending = Some(Note::Banner(s));
            } else if let Some(r) = c.strip_prefix("packet header:") {
                let mut vals = [0i64; 3];
                for (i, k) in ["total_len=", "num_msgs=", "compressed_flag="].iter().enumerate() {
                    let p = r.find(k).expect("header field") + k.len();
                    let v: String =
                        r[p..].chars().take_while(|c| *c == '-' || c.is_ascii_digit()).collect();
                    vals[i] = v.parse().expect("header int");
                }
                pending = Some(Note::Header { total: vals[0], count: vals[1], flag: vals[2] });
            } else if c.starts_with("msg[") {
                pending = Some(Note::Msg(Box::new(parse_msg(c))));
            } else if c.starts_with("undecodable")
                || c.starts_with("trailing bytes")
                || c.starts_with("unparsed bytes")
            {
                pending = Some(Note::Malformed(c.to_string()));
            }
            continue;
        }
        let (dir, hex) = if let Some(h) = line.strip_prefix("> ") {
            (Dir::ToDb, h)
        } else if let Some(h) = line.strip_prefix("< ") {
            (Dir::ToClient, h)
        } else if line.trim().is_empty() {
            continue;
        } else {
            panic!("{name}: unexpected line {line:?}");
        };
        let conn = cur.as_mut().expect("data before #@conn");
        let bytes = hexbytes(hex);
        match pending.take() {
            Some(note) => conn.blocks.push(Block { dir, note, bytes, t }),
            None => {
                let last = conn.blocks.last_mut().expect("continuation without block");
                assert_eq!(last.dir, dir, "{name}: direction changes inside a block");
                last.bytes.extend(bytes);
            }
        }
    }
    if let Some(c) = cur.take() {
        cap.connections.push(c);
    }
    cap
}

/// Parses a C-style quoted string starting at `s[0] == '"'`; returns bytes and the rest.
fn parse_quoted(s: &str) -> (Vec<u8>, &str) {
    let b = s.as_bytes();
    assert_eq!(b[0], b'"', "expected quote in {s:?}");
    let mut out = Vec::new();
    let mut i = 1;
    while i < b.len() {
        match b[i] {
            b'"' => return (out, &s[i + 1..]),
            b'\\' => {
                i += 1;
                match b[i] {
                    b'n' => out.push(b'\n'),
                    b't' => out.push(b'\t'),
                    b'r' => out.push(b'\r'),
                    b'0' => out.push(0),
                    b'x' => {
                        out.push(u8::from_str_radix(&s[i + 1..i + 3], 16).expect("\\x escape"));
                        i += 2;
                    }
                    other => out.push(other),
                }
                i += 1;
            }
            other => {
                out.push(other);
                i += 1;
            }
        }
    }
    panic!("unterminated string in {s:?}")
}

fn parse_shown(s: &str) -> (ShownBytes, &str) {
    if s.starts_with('"') {
        let (v, rest) = parse_quoted(s);
        // Long strings are shown as `"<prefix>...(N bytes total)"`.
        if v.ends_with(b" bytes total)") {
            if let Some(p) = v.windows(4).rposition(|w| w == b"...(") {
                let n: String = String::from_utf8_lossy(&v[p + 4..v.len() - 13]).into();
                if let Ok(len) = n.parse::<usize>() {
                    let prefix = v[..p].to_vec();
                    return (ShownBytes::Preview { len, prefix }, rest);
                }
            }
        }
        (ShownBytes::Exact(v), rest)
    } else if let Some(r) = s.strip_prefix('<') {
        let end = r.find('>').expect("binary preview end");
        let inner = &r[..end];
        let (n, hex) = inner.split_once(" bytes: ").expect("binary preview");
        let len: usize = n.parse().expect("binary len");
        let (hex, truncated) = match hex.strip_suffix("...") {
            Some(h) => (h, true),
            None => (hex, false),
        };
        let bytes = hexbytes(hex);
        let v = if truncated {
            ShownBytes::Preview { len, prefix: bytes }
        } else {
            assert_eq!(bytes.len(), len);
            ShownBytes::Exact(bytes)
        };
        (v, &r[end + 1..])
    } else {
        panic!("unknown value syntax {s:?}")
    }
}

fn after<'a>(s: &'a str, key: &str) -> &'a str {
    let p = s.find(key).unwrap_or_else(|| panic!("missing {key} in {s:?}"));
    &s[p + key.len()..]
}

fn word(s: &str) -> (&str, &str) {
    let end = s.find(' ').unwrap_or(s.len());
    (&s[..end], &s[end..])
}

fn char_code(s: &str) -> (u8, &str) {
    // 'X'(NAME) or '\xNN'(...)
    let s = s.strip_prefix('\'').expect("char quote");
    let (c, rest) = if let Some(h) = s.strip_prefix("\\x") {
        (u8::from_str_radix(&h[..2], 16).expect("hex char"), &h[2..])
    } else if let Some(h) = s.strip_prefix('\\') {
        (h.as_bytes()[0], &h[1..])
    } else {
        (s.as_bytes()[0], &s[1..])
    };
    let rest = rest.strip_prefix('\'').expect("char end quote");
    (c, rest)
}

fn parse_msg(c: &str) -> ShownMsg {
    let index: usize = c[4..c.find(']').expect("]")].parse().expect("msg index");
    let (len, r) = word(after(c, " len="));
    let (id, r) = word(after(r, " id="));
    let (kind, r) = char_code(after(r, " type="));
    let (dtype, r) = char_code(after(r, " dtype="));
    let (src, r) = parse_shown(after(r, " src="));
    let (aux, r) = parse_shown(after(r, " aux="));
    let (comm, r) = parse_shown(after(r, " comm="));
    let (key, r) = parse_shown(after(r, " key="));
    let (time, r) = word(after(r, " time="));
    let (dval, r) = word(after(r, " dval="));
    let (dval2, r) = word(after(r, " dval2="));
    let (sval, r) = parse_shown(after(r, " sval="));
    let lie = r.find("(!! declared len ").map(|p| {
        let t = &r[p + "(!! declared len ".len()..];
        let (d, t) = t.split_once(", parsed ").expect("lie");
        let pz: String = t.chars().take_while(|c| c.is_ascii_digit()).collect();
        (d.parse().expect("lie d"), pz.parse().expect("lie p"))
    });
    ShownMsg {
        index,
        len: len.parse().expect("len"),
        id: id.parse().expect("id"),
        kind,
        dtype,
        src,
        aux,
        comm,
        key,
        time: time.parse().expect("time"),
        dval: dval.parse().expect("dval"),
        dval2: dval2.parse().expect("dval2"),
        sval,
        lie,
    }
}

/// Printed doubles: `time` has 6 decimals, others are shortest round-trip reprs.
pub(crate) fn close(printed: f64, actual: f64) -> bool {
    if printed.is_nan() {
        return actual.is_nan();
    }
    if printed == 0.0 {
        return printed.to_bits() == actual.to_bits();
    }
    printed == actual || (printed - actual).abs() <= 1e-6 + 1e-15 * printed.abs()
}
