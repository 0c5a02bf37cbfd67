//! Bounded-time mutation fuzzing of every parser and of the MOOS wire codec (issue 18).
//!
//! Each target starts from a corpus seeded from the golden files in `../shared/data` (plus the
//! repository's own mission files where a format has few goldens) and feeds deterministic
//! mutations of it to the parser. A case must not panic, must finish within a deadline (a hang
//! guard, not a speed check) and must not allocate more than a memory bound on its thread.
//!
//! Time per target: `MMOCIC_FUZZ_SECS` (default 3 s, the CI setting; e.g. `MMOCIC_FUZZ_SECS=600
//! cargo test --release -p mmocic-tests --test fuzz_parsers` for a long run). The mutation
//! sequence is fixed by `MMOCIC_FUZZ_SEED` (default 0x18), so a failure is reproducible: the
//! failing input is written to `target/fuzz-failures/<target>-<case>.bin` and the message names
//! the case. `MMOCIC_FUZZ_VERBOSE=1` prints each case's number before it runs (to find the case
//! behind an abort on the memory limit).
//!
//! Each target runs in a child process (this binary's ignored `fuzz_worker` test) under
//! `ulimit -v`, so a runaway allocation ends only the child; the child's peak resident memory
//! is bounded too.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

// ---------------------------------------------------------------------------------------------
// Memory: each target runs in a child process (this test binary again, its ignored
// `fuzz_worker` test) under `ulimit -v`, so a runaway allocation aborts the child, never the
// machine; the child's peak RSS (VmHWM) must stay below a bound.

/// Address-space limit of a fuzz child (KiB for `ulimit -v`).
const CHILD_VMEM_KIB: u64 = 4 << 20;
/// Peak resident memory a fuzz child may reach.
const CHILD_PEAK_RSS_KIB: u64 = 1 << 20;

fn vm_hwm_kib() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let l = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    l.split_whitespace().nth(1)?.parse().ok()
}

// ---------------------------------------------------------------------------------------------
// A small deterministic mutator.

/// The mutator's draws: the shared SplitMix64 stream.
type Rng = mmocic_tests::SplitMix64;

/// Tokens every text target gets inserted (numbers at the edges of every bound, separators,
/// the preprocessor's and the readers' syntax).
const COMMON_TOKENS: &[&str] = &[
    "0",
    "-1",
    "1e308",
    "-1e308",
    "1e-320",
    "nan",
    "NaN",
    "inf",
    "-inf",
    "1000000000",
    "4294967296",
    "9223372036854775807",
    "18446744073709551616",
    "2147483647",
    "0x10",
    "",
    " ",
    "\t",
    "\n",
    "\r\n",
    "\0",
    "é",
    "∞",
    "\u{feff}",
    "=",
    ",",
    ";",
    ":",
    "{",
    "}",
    "[",
    "]",
    "(",
    ")",
    "\"",
    "'",
    "\\",
    "//",
    "#",
    "$(",
    "$(X)",
    "${",
    "%(",
    "@",
    "~",
    "!",
    "==",
    "<",
    ">",
];

/// At most this many bytes per mutated input.
const MAX_INPUT: usize = 64 * 1024;

fn mutate(rng: &mut Rng, corpus: &[Vec<u8>], tokens: &[&[u8]]) -> Vec<u8> {
    let mut s = corpus[rng.below(corpus.len())].clone();
    for _ in 0..1 + rng.below(6) {
        let at = rng.below(s.len() + 1);
        match rng.below(10) {
            // Insert a token.
            0 | 1 => {
                let t: &[u8] = if rng.below(2) == 0 {
                    tokens[rng.below(tokens.len())]
                } else {
                    COMMON_TOKENS[rng.below(COMMON_TOKENS.len())].as_bytes()
                };
                s.splice(at..at, t.iter().copied());
            }
            // Replace a short run with a token.
            2 => {
                let end = (at + 1 + rng.below(8)).min(s.len());
                let t = COMMON_TOKENS[rng.below(COMMON_TOKENS.len())].as_bytes();
                if at <= end {
                    s.splice(at..end, t.iter().copied());
                }
            }
            // Delete a range.
            3 => {
                let end = (at + 1 + rng.below(64)).min(s.len());
                if at < end {
                    s.drain(at..end);
                }
            }
            // Duplicate a range somewhere else.
            4 => {
                let end = (at + 1 + rng.below(256)).min(s.len());
                if at < end {
                    let chunk = s[at..end].to_vec();
                    let to = rng.below(s.len() + 1);
                    s.splice(to..to, chunk);
                }
            }
            // Flip a bit / set an interesting byte.
            5 if !s.is_empty() => {
                let i = rng.below(s.len());
                s[i] ^= 1 << rng.below(8);
            }
            6 if !s.is_empty() => {
                let i = rng.below(s.len());
                s[i] = [0, 0xff, 0x7f, 0x80, b'\n', b'=', b'0', b'9'][rng.below(8)];
            }
            // Splice in a piece of another corpus file.
            7 => {
                let other = &corpus[rng.below(corpus.len())];
                let a = rng.below(other.len() + 1);
                let b = (a + rng.below(512)).min(other.len());
                s.splice(at..at, other[a..b].iter().copied());
            }
            // Swap two lines.
            8 => {
                let mut lines: Vec<Vec<u8>> =
                    s.split(|&b| b == b'\n').map(<[u8]>::to_vec).collect();
                let (i, j) = (rng.below(lines.len()), rng.below(lines.len()));
                lines.swap(i, j);
                s = lines.join(&b'\n');
            }
            // Truncate.
            _ => s.truncate(at),
        }
        if s.len() > MAX_INPUT {
            s.truncate(MAX_INPUT);
        }
    }
    s
}

// ---------------------------------------------------------------------------------------------
// The driver.

fn env_u64(name: &str, default: u64) -> u64 {
    std::env::var(name).ok().and_then(|v| v.trim().parse().ok()).unwrap_or(default)
}

fn fnv(s: &str) -> u64 {
    s.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| (h ^ b as u64).wrapping_mul(0x0100_0000_01b3))
}

/// Fuzzes `run` for the configured time: the corpus itself first, then mutations. Returns the
/// number of cases run.
fn fuzz(
    target: &'static str,
    corpus: Vec<Vec<u8>>,
    tokens: &'static [&'static [u8]],
    run: fn(&[u8]),
) -> u64 {
    assert!(!corpus.is_empty(), "{target}: empty corpus");
    let secs = env_u64("MMOCIC_FUZZ_SECS", 3);
    let case_deadline = Duration::from_secs(env_u64("MMOCIC_FUZZ_CASE_SECS", 30));
    let seed = env_u64("MMOCIC_FUZZ_SEED", 0x18) ^ fnv(target);
    let verbose = std::env::var_os("MMOCIC_FUZZ_VERBOSE").is_some();

    let epoch = Instant::now();
    let case_started = Arc::new(AtomicU64::new(0)); // ms since epoch, +1 (0 = between cases)
    let case_no = Arc::new(AtomicU64::new(0));
    let stop = Arc::new(AtomicBool::new(false));
    let current: Arc<Mutex<Vec<u8>>> = Arc::new(Mutex::new(Vec::new()));
    let failure: Arc<Mutex<Option<String>>> = Arc::new(Mutex::new(None));

    let worker = {
        let (case_started, case_no, stop, current, failure) =
            (case_started.clone(), case_no.clone(), stop.clone(), current.clone(), failure.clone());
        std::thread::Builder::new()
            .name(format!("fuzz-{target}"))
            .stack_size(64 << 20)
            .spawn(move || {
                let mut rng = Rng::new(seed);
                let budget = Duration::from_secs(secs);
                let mut n = 0u64;
                loop {
                    let input = if (n as usize) < corpus.len() {
                        corpus[n as usize].clone()
                    } else {
                        if epoch.elapsed() >= budget || stop.load(Ordering::Relaxed) {
                            break;
                        }
                        mutate(&mut rng, &corpus, tokens)
                    };
                    if verbose {
                        eprintln!("fuzz {target}: case {n} ({} bytes)", input.len());
                    }
                    *current.lock().unwrap() = input.clone();
                    case_no.store(n, Ordering::Relaxed);
                    case_started.store(epoch.elapsed().as_millis() as u64 + 1, Ordering::Relaxed);
                    let r = std::panic::catch_unwind(|| run(&input));
                    case_started.store(0, Ordering::Relaxed);
                    let peak =
                        if n % 64 == 0 || r.is_err() { vm_hwm_kib().unwrap_or(0) } else { 0 };
                    let problem = match r {
                        Err(_) => Some("panicked".to_string()),
                        Ok(()) if peak > CHILD_PEAK_RSS_KIB => {
                            Some(format!("the process peaked at {} MiB resident", peak >> 10))
                        }
                        Ok(()) => None,
                    };
                    if let Some(p) = problem {
                        *failure.lock().unwrap() = Some(format!("case {n}: {p}"));
                        break;
                    }
                    n += 1;
                }
                n
            })
            .expect("spawning the fuzz worker")
    };

    // Watchdog: a case running past the deadline is a hang.
    loop {
        if worker.is_finished() {
            break;
        }
        let started = case_started.load(Ordering::Relaxed);
        if started != 0 {
            let now = epoch.elapsed().as_millis() as u64 + 1;
            if now.saturating_sub(started) > case_deadline.as_millis() as u64 {
                stop.store(true, Ordering::Relaxed);
                let n = case_no.load(Ordering::Relaxed);
                let input = current.lock().map(|c| c.clone()).unwrap_or_default();
                let file = save_failure(target, n, &input);
                panic!(
                    "fuzz {target}: case {n} still running after {case_deadline:?} (hang); input in {}",
                    file.display()
                );
            }
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let n = worker.join().expect("the fuzz worker itself never panics");
    if let Some(f) = failure.lock().unwrap().take() {
        let case: u64 = case_no.load(Ordering::Relaxed);
        let input = current.lock().map(|c| c.clone()).unwrap_or_default();
        let file = save_failure(target, case, &input);
        panic!("fuzz {target}: {f}; input in {}", file.display());
    }
    let peak = vm_hwm_kib().unwrap_or(0);
    assert!(
        peak <= CHILD_PEAK_RSS_KIB,
        "fuzz {target}: the process peaked at {} MiB resident",
        peak >> 10
    );
    eprintln!(
        "fuzz {target}: {n} cases in {:.1} s, no panic, hang or runaway memory (peak RSS {} MiB)",
        epoch.elapsed().as_secs_f64(),
        peak >> 10
    );
    assert!(n > 0);
    n
}

fn save_failure(target: &str, case: u64, input: &[u8]) -> PathBuf {
    let dir = mmocic_tests::repo_root().join("target/fuzz-failures");
    let _ = std::fs::create_dir_all(&dir);
    let f = dir.join(format!("{target}-{case}.bin"));
    let _ = std::fs::write(&f, input);
    f
}

// ---------------------------------------------------------------------------------------------
// Corpora.

fn files_under(dir: &Path, accept: &dyn Fn(&Path) -> bool, out: &mut Vec<PathBuf>) {
    let Ok(rd) = std::fs::read_dir(dir) else { return };
    let mut entries: Vec<PathBuf> = rd.filter_map(|e| e.ok().map(|e| e.path())).collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            files_under(&p, accept, out);
        } else if accept(&p) && std::fs::metadata(&p).map(|m| m.len() <= 1 << 20).unwrap_or(false) {
            out.push(p);
        }
    }
}

fn ext_is(p: &Path, exts: &[&str]) -> bool {
    p.extension().and_then(|e| e.to_str()).is_some_and(|e| exts.contains(&e))
}

/// Files under `../shared/data` (which must exist) and, when `repo` is set, under the
/// repository's `missions/`, with one of `exts`.
fn corpus_files(exts: &[&str], repo: bool) -> Vec<PathBuf> {
    let mut out = Vec::new();
    files_under(&mmocic_tests::data_dir(), &|p| ext_is(p, exts), &mut out);
    if repo {
        files_under(&mmocic_tests::repo_root().join("missions"), &|p| ext_is(p, exts), &mut out);
    }
    out
}

fn read_all(files: &[PathBuf]) -> Vec<Vec<u8>> {
    files
        .iter()
        .map(|f| std::fs::read(f).unwrap_or_else(|e| panic!("{}: {e}", f.display())))
        .collect()
}

fn text(b: &[u8]) -> std::borrow::Cow<'_, str> {
    String::from_utf8_lossy(b)
}

// ---------------------------------------------------------------------------------------------
// Targets.

const MOOS_TOKENS: &[&[u8]] = &[
    b"ProcessConfig = ",
    b"ProcessConfig = ANTLER\n{\n",
    b"Run = pHelmIvP @ NewConsole = false ~ p",
    b"ServerPort = ",
    b"${HOME}",
    b"${X}",
    b"MOOSTimeWarp = ",
    b"AppTick = ",
    b"ServerHost = 0.0.0.0",
    b"#include ",
    b"#define A $(A)$(A)",
    b"#ifdef A || B && C\n",
    b"#else\n",
    b"#endif\n",
];

const BHV_TOKENS: &[&[u8]] = &[
    b"Behavior = BHV_Waypoint\n{\n",
    b"initialize ",
    b"set MODE = ACTIVE {\n",
    b"condition = ",
    b" and ",
    b" or ",
    b"pwt = ",
    b"points = 0,0:10,10",
    b"speed = ",
    b"templating = spawn",
    b"updates = ",
    b"endflag = ",
    b"<tag>",
];

fn moos(b: &[u8]) {
    use mission_files::check::{check_text, CheckOptions, FileKind};
    use mission_files::moos::{MoosFile, ReadOptions};
    let t = text(b);
    let ro = ReadOptions { use_env: false, ..ReadOptions::default() };
    let _ = MoosFile::parse_with(&t, Path::new("fuzz.moos"), &ro);
    let dir = std::env::temp_dir().join("mmocic-fuzz-none");
    let opts = CheckOptions { macros: vec!["VNAME=abe".into()], ..CheckOptions::default() };
    let _ = check_text(&t, &dir.join("fuzz.moos"), FileKind::Moos, &opts);
}

fn bhv(b: &[u8]) {
    use mission_files::bhv::BhvFile;
    use mission_files::check::{check_text, CheckOptions, FileKind};
    let t = text(b);
    let _ = BhvFile::parse_diagnostics(&t, Path::new("fuzz.bhv"));
    let dir = std::env::temp_dir().join("mmocic-fuzz-none");
    let _ = check_text(&t, &dir.join("fuzz.bhv"), FileKind::Bhv, &CheckOptions::default());
    for l in t.lines().take(50) {
        if let Ok(c) = mission_files::logic::LogicCondition::parse(l) {
            let _ = c.eval(&|n: &str| match n.len() % 3 {
                0 => Some(mission_files::logic::Value::Num(1.5)),
                1 => Some(mission_files::logic::Value::Str("A".into())),
                _ => None,
            });
        }
    }
}

fn nsplug(b: &[u8]) {
    use mission_files::nsplug::{Nsplug, UndefinedMacros};
    let t = text(b);
    // Includes resolve in the nsplug goldens' folder (real files to include).
    let dir = mmocic_tests::data_dir().join("nsplug-cases/generated");
    for mode in [UndefinedMacros::Warn, UndefinedMacros::Lenient, UndefinedMacros::Strict] {
        let mut n = Nsplug::new().with_base_dir(&dir);
        n.define_arg("VNAME=abe");
        n.define_arg("A");
        n.define_arg("X=$(Y)");
        n.undefined = mode;
        if let Ok(e) = n.expand_str(&t, Path::new("fuzz.txt")) {
            let _ = e.to_bytes();
        }
    }
}

const IVP_TOKENS: &[&[u8]] = &[
    b"H,0,,1,4,1,10,D,",
    b"D,speed;0;3;31",
    b"course;0;359;360",
    b":x;0;1;100000",
    b"G,",
    b"F,",
    b",0,",
    b",999999999999999999999999999999,",
    b"2147483647",
];

fn ivp(b: &[u8]) {
    let t = text(b);
    if let Ok(f) = ivp_functions::decode(&t) {
        if let Ok(s) = ivp_functions::encode(&f) {
            let _ = ivp_functions::decode(&s);
        }
    }
    // Packets, one a line, joined again (the BHV_IPF transport).
    let parts: Vec<&str> = t.lines().collect();
    if let Ok(joined) = ivp_functions::unpacketize(&parts) {
        let _ = ivp_functions::decode(&joined);
    }
}

fn alog(b: &[u8]) {
    let r = mission_files::alog::AlogReader::new(std::io::Cursor::new(b));
    if let Ok(r) = r {
        for item in r.take(100_000) {
            if item.is_err() {
                break;
            }
        }
    }
}

const ALOG_TOKENS: &[&[u8]] = &[
    b"%% LOGSTART ",
    b"%% LOG FILE: ",
    b"%%%%%%%%%%%%%%%%%%%%%%%%%%%%\n",
    b"  NAV_X  pNodeReporter  ",
    b"12.345 DB_TIME MOOSDB_x 1.0\n",
    b"binary_data",
];

const YAML_TOKENS: &[&[u8]] = &[
    b"population_size: ",
    b"num_rollouts_per_team: ",
    b"neural_network_structure: [",
    b"neural_network_action_bounds: [[",
    b"swimmer_spawner: random\n",
    b"swimmer_spawner.random.num: ",
    b"num_swimmer_sectors: ",
    b"&a [*a, *a]",
    b"- ",
    b": ",
    b"!!binary",
    b"{x: 1, y: 2}",
];

fn yaml(b: &[u8]) {
    let _ = trainer::TrainConfig::parse(&text(b), "fuzz.yaml");
}

const SCENARIO_TOKENS: &[&[u8]] = &[
    b"rescue_vehicles = ",
    b"disruptive_vehicles = ",
    b"swimmers = ",
    b"swimmer_sectors = ",
    b"start_pos = x=0,y=0,heading=90",
    b"swim_file = swim.txt",
    b"region = pts={0,0:10,0:10,10}",
    b"time_limit = ",
    b"ProcessConfig = MMOCIC_RUN\n{\n",
];

fn scenario(b: &[u8]) {
    let t = text(b);
    let missions = mmocic_tests::repo_root().join("missions");
    let read = |f: &str| -> Result<String, missions::runner::ScenarioError> {
        match f {
            "rescue.bhv" | "disruptive.bhv" => std::fs::read_to_string(missions.join(f))
                .map_err(|e| missions::runner::ScenarioError::Parse(e.to_string())),
            "swim.txt" => Ok("swimmer = name=p1, x=1, y=2\nswimmer = name=p2, x=3, y=4\n".into()),
            other => Err(missions::runner::ScenarioError::Parse(format!("no file {other}"))),
        }
    };
    if let Ok(s) = missions::runner::Scenario::parse(&t, Path::new("fuzz.moos"), &read) {
        let _ = s.start_poses();
        let _ = s.vehicle_names();
    }
}

fn network_csv(b: &[u8]) {
    let _ = behaviors::Network::parse_csv(&text(b), "fuzz.csv");
}

const CSV_TOKENS: &[&[u8]] = &[b",", b"\n", b"16,10,5,2", b"0,1,-180,180", b"1e400", b"-0.000"];

/// The bytes of each connection direction of a `moos-wire/*.hex` capture (client streams
/// without their 32-byte banner).
fn wire_streams() -> Vec<Vec<u8>> {
    let mut out = Vec::new();
    for f in corpus_files(&["hex"], false) {
        let text = std::fs::read_to_string(&f).unwrap();
        let mut conns: Vec<(Vec<u8>, Vec<u8>)> = Vec::new();
        for line in text.lines() {
            if line.starts_with("#@conn") {
                conns.push((Vec::new(), Vec::new()));
                continue;
            }
            let (dir, hex) = match line.split_at_checked(2) {
                Some(("> ", h)) => (0, h),
                Some(("< ", h)) => (1, h),
                _ => continue,
            };
            if conns.is_empty() {
                conns.push((Vec::new(), Vec::new()));
            }
            let bytes: Vec<u8> = (0..hex.len() / 2)
                .filter_map(|i| u8::from_str_radix(&hex[2 * i..2 * i + 2], 16).ok())
                .collect();
            let c = conns.last_mut().unwrap();
            if dir == 0 {
                c.0.extend(bytes);
            } else {
                c.1.extend(bytes);
            }
        }
        for (to_db, from_db) in conns {
            if to_db.len() > 32 {
                out.push(to_db[32..].to_vec());
            }
            if !from_db.is_empty() {
                out.push(from_db);
            }
        }
    }
    out.retain(|s| s.len() <= MAX_INPUT);
    out
}

const WIRE_TOKENS: &[&[u8]] = &[
    &[0xff, 0xff, 0xff, 0x7f],
    &[0, 0, 0, 0x80],
    &[0x3b, 0, 0, 0],
    &[0xfe, 0xff, 0xff, 0xff],
    b"ALL",
    b"DB_CLEAR",
    b"VAR_SUMMARY",
    &[0, 0, 0, 0, 0, 0, 0xf0, 0x7f],
];

fn wire(b: &[u8]) {
    use moos_bridge::codec::{decode_message, encode_packet, PacketDecoder};
    // Fed in uneven chunks, as TCP delivers it.
    let mut d = PacketDecoder::with_max_packet_len(1 << 20);
    let mut at = 0;
    let mut step = 1 + b.len() % 7;
    while at < b.len() {
        let end = (at + step).min(b.len());
        d.extend_from_slice(&b[at..end]);
        at = end;
        step = step * 3 % 97 + 1;
        loop {
            match d.decode() {
                Ok(Some(p)) => {
                    let mut buf = bytes::BytesMut::new();
                    if encode_packet(p.messages.iter(), &mut buf).is_ok() {
                        let mut again = PacketDecoder::new();
                        again.extend_from_slice(&buf);
                        assert_eq!(
                            again.decode().ok().flatten().map(|q| q.messages),
                            Some(p.messages.clone()),
                            "a decoded packet re-encodes to the same messages"
                        );
                    }
                }
                Ok(None) => break,
                Err(_) => return,
            }
        }
    }
    // Each 4-byte-aligned offset as the start of a message.
    for off in (0..b.len().min(4096)).step_by(4) {
        let _ = decode_message(&b[off..]);
    }
}

fn target_moos() {
    fuzz("moos", read_all(&corpus_files(&["moos"], true)), MOOS_TOKENS, moos);
}

fn target_bhv() {
    fuzz("bhv", read_all(&corpus_files(&["bhv"], true)), BHV_TOKENS, bhv);
}

fn target_nsplug() {
    let mut files = corpus_files(&["moos", "bhv"], false);
    let mut txt = Vec::new();
    files_under(&mmocic_tests::data_dir().join("nsplug-cases"), &|p| ext_is(p, &["txt"]), &mut txt);
    files.extend(txt);
    fuzz("nsplug", read_all(&files), MOOS_TOKENS, nsplug);
}

fn target_ivp() {
    // Every quoted IvP function string in the IvP goldens.
    let mut corpus = Vec::new();
    for f in
        corpus_files(&["csv"], false).iter().filter(|f| f.to_string_lossy().contains("ivp-golden"))
    {
        // Function strings (`H,...`); the packets of one function (`P,...`) joined by lines.
        let mut packets = String::new();
        for part in std::fs::read_to_string(f).unwrap().split('"') {
            if part.starts_with("H,") && part.len() <= MAX_INPUT {
                corpus.push(part.as_bytes().to_vec());
            } else if part.starts_with("P,") {
                packets.push_str(part);
                packets.push('\n');
            }
        }
        if !packets.is_empty() {
            corpus.push(packets.into_bytes());
        }
    }
    assert!(corpus.len() >= 6, "IvP strings in ivp-golden: {}", corpus.len());
    fuzz("ivp", corpus, IVP_TOKENS, ivp);
}

fn target_alog() {
    let mut files = vec![mmocic_tests::data_path("moos-ivp-learn/resources/test/alog.test")];
    files_under(&mmocic_tests::data_dir(), &|p| ext_is(p, &["alog"]), &mut files);
    let corpus: Vec<Vec<u8>> = read_all(&files)
        .into_iter()
        .map(|mut b| {
            b.truncate(MAX_INPUT);
            b
        })
        .collect();
    fuzz("alog", corpus, ALOG_TOKENS, alog);
}

fn target_yaml() {
    fuzz("yaml", read_all(&corpus_files(&["yaml", "yml"], true)), YAML_TOKENS, yaml);
}

fn target_scenario() {
    let mut files = Vec::new();
    files_under(&mmocic_tests::repo_root().join("missions"), &|p| ext_is(p, &["moos"]), &mut files);
    files.retain(|f| std::fs::read_to_string(f).is_ok_and(|t| t.contains("MMOCIC_RUN")));
    assert!(!files.is_empty());
    // The goldens' .moos files (no scenario block) too.
    files.extend(corpus_files(&["moos"], false));
    fuzz("scenario", read_all(&files), SCENARIO_TOKENS, scenario);
}

fn target_network_csv() {
    let mut files = corpus_files(&["csv"], true);
    files.retain(|f| {
        f.file_name().is_some_and(|n| n.to_string_lossy().starts_with("neural_network"))
    });
    assert!(!files.is_empty(), "no neural_network*.csv in ../shared/data or missions/");
    fuzz("network_csv", read_all(&files), CSV_TOKENS, network_csv);
}

fn target_wire() {
    let corpus = wire_streams();
    assert!(corpus.len() >= 10, "byte streams from moos-wire/*.hex: {}", corpus.len());
    fuzz("wire", corpus, WIRE_TOKENS, wire);
}

// ---------------------------------------------------------------------------------------------
// One test per target, each running the target in a memory-limited child process.

/// Runs `target` in a child: this test binary, its `fuzz_worker` test, under `ulimit -v`.
fn supervise(target: &str) {
    let exe = std::env::current_exe().expect("the test binary");
    let secs = env_u64("MMOCIC_FUZZ_SECS", 3);
    let mut child = std::process::Command::new("sh")
        .arg("-c")
        .arg(format!("ulimit -v {CHILD_VMEM_KIB} && exec \"$0\" \"$@\""))
        .arg(&exe)
        .args(["fuzz_worker", "--exact", "--ignored", "--nocapture", "--test-threads=1"])
        .env("MMOCIC_FUZZ_TARGET", target)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("spawning the fuzz child");
    // Corpus cases + the time budget + each case's own deadline, with room for a loaded machine.
    let limit = Duration::from_secs(secs + env_u64("MMOCIC_FUZZ_CASE_SECS", 30) * 2 + 120);
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().expect("waiting for the fuzz child") {
            break s;
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("fuzz {target}: the child did not finish within {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let mut err = String::new();
    if let Some(mut e) = child.stderr.take() {
        let _ = std::io::Read::read_to_string(&mut e, &mut err);
    }
    let mut out = String::new();
    if let Some(mut o) = child.stdout.take() {
        let _ = std::io::Read::read_to_string(&mut o, &mut out);
    }
    assert!(status.success(), "fuzz {target}: child failed ({status}):\n{out}\n{err}");
    assert!(
        err.contains(&format!("fuzz {target}: ")),
        "fuzz {target}: no report from the child:\n{out}\n{err}"
    );
    for l in err.lines().filter(|l| l.starts_with("fuzz ")) {
        eprintln!("{l}");
    }
}

/// The child side of [`supervise`]: runs the target named by `MMOCIC_FUZZ_TARGET` (nothing
/// without it, so `cargo test -- --ignored` passes through).
#[test]
#[ignore = "run by the fuzz_* tests in a memory-limited child process"]
fn fuzz_worker() {
    let Ok(target) = std::env::var("MMOCIC_FUZZ_TARGET") else { return };
    match target.as_str() {
        "moos" => target_moos(),
        "bhv" => target_bhv(),
        "nsplug" => target_nsplug(),
        "ivp" => target_ivp(),
        "alog" => target_alog(),
        "yaml" => target_yaml(),
        "scenario" => target_scenario(),
        "network_csv" => target_network_csv(),
        "wire" => target_wire(),
        other => panic!("unknown fuzz target {other}"),
    }
}

#[test]
fn fuzz_moos_files() {
    supervise("moos");
}

#[test]
fn fuzz_bhv_files() {
    supervise("bhv");
}

#[test]
fn fuzz_nsplug() {
    supervise("nsplug");
}

#[test]
fn fuzz_ivp_function_strings() {
    supervise("ivp");
}

#[test]
fn fuzz_alog_reader() {
    supervise("alog");
}

#[test]
fn fuzz_trainer_yaml() {
    supervise("yaml");
}

#[test]
fn fuzz_scenario_files() {
    supervise("scenario");
}

#[test]
fn fuzz_network_csv() {
    supervise("network_csv");
}

#[test]
fn fuzz_moos_wire_codec() {
    supervise("wire");
}
