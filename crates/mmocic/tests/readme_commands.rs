//! Issue 15: every command that README.md, missions/README.md and docs/*.md show a new user is
//! taken from the text itself and run, from a fresh-clone layout (`T/repo` with the files a
//! clone has, `T/shared` beside it), with `mmocic` on PATH as after `cargo install`.
//!
//! Each command the documents show must have an entry in [`PLANS`] (and every entry must
//! still be in a document), so a README edit that adds or changes a command fails here until
//! it is run too. A plan runs the command as written where that takes seconds; long commands
//! get shortening flags appended (`--missions 1 --time-limit 60`: a debug build runs a 60 s
//! mission in a few seconds), placeholders (`DIR`) and fixed ports (9000, 8080) are replaced
//! by what a user would type, each replacement asserted to apply. Commands that cannot run
//! here (a release build, apt-get, MPI, the test suite itself) are listed with the reason.
//! Key outputs are asserted: the README's "wrong results" examples must rescue swimmers and
//! travel, plots and alogs must be written, servers must serve.

mod common;

use std::collections::BTreeSet;
use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;

/// The documents whose commands a new user runs.
const DOCS: &[&str] = &["README.md", "missions/README.md", "docs/mpi.md", "docs/neural-network.md"];

/// One command as a document shows it.
#[derive(Debug, Clone)]
struct DocCommand {
    doc: &'static str,
    line: usize,
    /// Working directory relative to the repository root (a `cd` earlier in its block).
    cwd: String,
    text: String,
}

fn repo() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

/// Cuts a shell comment (`#` after a blank, outside quotes).
fn strip_comment(line: &str) -> &str {
    let (mut sq, mut dq, mut prev) = (false, false, ' ');
    for (i, c) in line.char_indices() {
        match c {
            '\'' if !dq => sq = !sq,
            '"' if !sq => dq = !dq,
            '#' if !sq && !dq && prev.is_whitespace() => return line[..i].trim_end(),
            _ => {}
        }
        prev = c;
    }
    line.trim_end()
}

/// The commands of one document: the lines of its indented code blocks (`\` continuations
/// joined, comments cut, `cd DIR` applied to the rest of the block) and inline code spans
/// that are commands (`mmocic ...`, `cargo ...`, `RUST_LOG=... mmocic ...` with arguments).
fn extract(doc: &'static str, text: &str) -> Vec<DocCommand> {
    let lines: Vec<&str> = text.lines().collect();
    let mut out = Vec::new();
    let mut i = 0;
    let mut in_block = false;
    let mut cwd = String::new();
    while i < lines.len() {
        let l = lines[i];
        let blank_before = i == 0 || lines[i - 1].trim().is_empty();
        if l.starts_with("    ") && (in_block || blank_before) {
            if !in_block {
                cwd.clear();
            }
            in_block = true;
            let start = i;
            let mut cmd = String::new();
            let mut cur = l.trim_start();
            loop {
                let s = strip_comment(cur);
                if let Some(s) = s.strip_suffix('\\') {
                    cmd.push_str(s.trim_end());
                    cmd.push(' ');
                    i += 1;
                    cur = lines.get(i).map(|s| s.trim_start()).unwrap_or("");
                } else {
                    cmd.push_str(s);
                    break;
                }
            }
            i += 1;
            let cmd = cmd.split_whitespace().collect::<Vec<_>>().join(" ");
            if cmd.is_empty() {
                continue;
            }
            if let Some(d) = cmd.strip_prefix("cd ") {
                cwd = d.trim().to_string();
                continue;
            }
            out.push(DocCommand { doc, line: start + 1, cwd: cwd.clone(), text: cmd });
            continue;
        }
        if !l.trim().is_empty() {
            in_block = false;
        }
        i += 1;
    }
    // Inline spans, over each paragraph joined (a span may wrap).
    let mut para = String::new();
    let mut para_line = 1;
    for (n, l) in lines.iter().chain(std::iter::once(&"")).enumerate() {
        if l.trim().is_empty() || l.starts_with("    ") {
            let parts: Vec<&str> = para.split('`').collect();
            for span in parts.iter().skip(1).step_by(2) {
                let s = span.split_whitespace().collect::<Vec<_>>().join(" ");
                let words: Vec<&str> = s.split(' ').collect();
                let prog = words.iter().position(|w| !w.contains('=')).unwrap_or(0);
                let is_cmd = matches!(words[prog], "mmocic" | "cargo") && words.len() > prog + 2;
                if is_cmd {
                    out.push(DocCommand { doc, line: para_line, cwd: String::new(), text: s });
                }
            }
            para.clear();
            para_line = n + 2;
        } else {
            para.push_str(l);
            para.push(' ');
        }
    }
    out
}

fn all_commands() -> Vec<DocCommand> {
    DOCS.iter()
        .flat_map(|d| {
            let p = repo().join(d);
            let t = std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            extract(d, &t)
        })
        .collect()
}

/// How a documented command is run here.
enum Plan {
    /// Not run, and why.
    Skip(&'static str),
    /// Run (`bash -c`), after the edits; then the check.
    Run { edits: &'static [(&'static str, &'static str)], check: fn(&mut Ctx, &Output) },
    /// Run by a function of its own (servers, background jobs); gets the edited text.
    Custom { edits: &'static [(&'static str, &'static str)], run: fn(&mut Ctx, &str) },
}

use Plan::*;

/// Appended to the end of a command.
const END: &str = "$";

/// The plan of every documented command, by (document, text).
const PLANS: &[(&str, &str, Plan)] = &[
    // ---- README.md
    ("README.md", "cargo run --release -p mmocic -- run paper-4v-adv1 --plot runs/demo", Run {
        edits: &[("cargo run --release -p mmocic -- ", "mmocic "), (END, " --missions 1 --time-limit 60")],
        check: check_demo,
    }),
    ("README.md", "cargo test --workspace --locked", Skip("the test suite this test is part of")),
    ("README.md", "cargo fmt --check", Skip("a CI step (.ci/run)")),
    ("README.md", "cargo install --path crates/mmocic", Skip(
        "installs the binary that this test puts on PATH from target/ (the next command checks it)",
    )),
    ("README.md", "mmocic --help", Run { edits: &[], check: check_help }),
    ("README.md", "apt-get install libopenmpi-dev openmpi-bin libclang-dev clang pkg-config",
        Skip("system packages (root)")),
    ("README.md", "cargo build --release -p mmocic --features mpi",
        Skip("needs Open MPI; tests/mpi_cli.rs runs the MPI commands when built with it")),
    ("README.md", "mpirun -np 4 target/release/mmocic train missions/nets/team4/train.yaml --out runs/team4",
        Skip("needs the mpi build; a full training takes hours (mpi_cli.rs runs a small one)")),
    ("README.md", "bash missions/launch/launch.sh paper-4v-adv1 --log runs/logs &", Custom {
        edits: &[(" &", " --port-base PORT_BASE")],
        run: start_launch,
    }),
    ("README.md", "mmocic view --moos_port 9000 --http 127.0.0.1:8080", Custom {
        edits: &[("9000", "PORT_BASE"), ("127.0.0.1:8080", "127.0.0.1:0")],
        run: view_live_then_stop_launch,
    }),
    ("README.md", "mmocic run paper-4v-adv1 --missions 1 --alog runs/alog", Run {
        edits: &[(END, " --time-limit 30")],
        check: check_alog_run,
    }),
    ("README.md", "mmocic view --replay runs/alog/paper-4v-adv1_seed1", Custom {
        edits: &[(END, " --http 127.0.0.1:0")],
        run: |c, t| view_replay(c, t, 5),
    }),
    ("README.md", "mmocic view --replay runs/logs", Custom {
        edits: &[(END, " --http 127.0.0.1:0")],
        run: |c, t| view_replay(c, t, 5),
    }),
    ("README.md", "mmocic alog info runs/alog/paper-4v-adv1_seed1/LOG_ABE1.alog", Run {
        edits: &[],
        check: |_, o| {
            let s = stdout(o);
            assert!(s.contains("NAV_X") && s.contains("DESIRED_HEADING"), "{s}");
        },
    }),
    ("README.md", "mmocic alog grep runs/alog/paper-4v-adv1_seed1/XLOG_SHORESIDE.alog RESCUED_SWIMMER", Run {
        edits: &[],
        check: |_, o| {
            let s = stdout(o);
            let hits = s.lines().filter(|l| l.contains(" RESCUED_SWIMMER ")).count();
            assert!(hits > 0, "no RESCUED_SWIMMER line in 30 s:\n{s}");
        },
    }),
    ("README.md", "mmocic alog csv runs/alog/paper-4v-adv1_seed1/LOG_ABE1.alog NAV_X NAV_Y DESIRED_HEADING", Run {
        edits: &[],
        check: |_, o| {
            let s = stdout(o);
            let mut l = s.lines();
            let head = l.next().unwrap_or("");
            assert!(head.contains("NAV_X") && head.contains("DESIRED_HEADING"), "{head}");
            assert!(l.count() > 10, "{s}");
        },
    }),
    ("README.md", "mmocic <COMMAND> --help", Skip("a placeholder (the next command runs --help)")),
    ("README.md", "mmocic ivp eval", Skip("a command named in prose")),
    ("README.md", "cargo test -p missions --features browser-tests --test view_browser",
        Skip("needs chromium and chromedriver; .ci/run installs them and runs it")),
    ("README.md", "mmocic run paper-4v-adv1 --policy baseline", Run {
        edits: &[(END, " --missions 1 --time-limit 30")],
        check: |_, o| assert!(stdout(o).contains("policy: baseline"), "{}", stdout(o)),
    }),
    ("README.md", "mmocic run paper-4v-adv1 --nets ../shared/data/moos-ivp-learn/missions/alpha_learn/net-bv/2025_09_04", Run {
        edits: &[(END, " --missions 1 --time-limit 60 --json")],
        check: |_, o| assert_moves_and_rescues(o),
    }),
    ("README.md", "mmocic run missions/paper-4v-adv1.moos", Run {
        edits: &[(END, " --missions 1 --time-limit 60 --json")],
        check: |c, o| {
            assert_moves_and_rescues(o);
            c.paths_json = Some(json(o)["missions"].clone());
        },
    }),
    ("README.md", "mmocic run paper-4v-adv1.moos", Custom {
        // "from `missions/`", as the README says.
        edits: &[(END, " --missions 1 --time-limit 60 --json")],
        run: |c, t| {
            let o = c.sh_in("missions", t);
            assert_moves_and_rescues(&o);
            let from_root = c.paths_json.clone().expect("the run from the root ran first");
            assert_eq!(json(&o)["missions"], from_root, "same team from missions/ and the root");
        },
    }),
    ("README.md", "mmocic train missions/train-small.yaml --out runs/small", Run {
        edits: &[],
        check: |c, _| assert!(c.root().join("runs/small").is_dir(), "no runs/small"),
    }),
    ("README.md", "mmocic sweep --resume", Skip("a flag named in prose")),
    ("README.md", "mmocic train CONFIG --out DIR --curve", Run {
        edits: &[("CONFIG", "missions/train-small.yaml"), ("DIR", "runs/small")],
        check: |c, _| assert_plots(&c.root().join("runs/small")),
    }),
    ("README.md", "mmocic plot DIR --baseline", Skip(
        "the baseline needs a run on the mission or dynamic model (train-small is kinematic)",
    )),
    ("README.md", "RUST_LOG=debug mmocic run paper-8v", Run {
        edits: &[(END, " --missions 1 --time-limit 2")],
        check: |_, o| {
            assert!(stderr(o).contains("mmocic run: [1/1] seed 1: rescued"), "{}", stderr(o));
            assert!(stdout(o).contains("scenario: paper-8v"), "{}", stdout(o));
        },
    }),
    ("README.md", "RUST_LOG=moos_bridge=debug,warn mmocic helm vehicle.moos",
        Skip("an example of a filter on a vehicle file of one's own")),
    // ---- missions/README.md
    ("missions/README.md", "mmocic run paper-4v-adv1 --policy baseline --missions 50 --seed 1", Run {
        edits: &[("--missions 50", "--missions 2"), (END, " --time-limit 30")],
        check: |_, o| {
            let s = stdout(o);
            assert!(s.contains("policy: baseline") && s.contains("missions: 2"), "{s}");
        },
    }),
    ("missions/README.md", "mmocic run missions/paper-8v.moos --policy coevolved --nets DIR --json", Run {
        // The issue's example: the authors' 8-vehicle team (missions/README names it).
        edits: &[("DIR", "../shared/data/moos-ivp-learn/missions/alpha_learn/net-bv/2025_09_09"),
                 (END, " --missions 1 --time-limit 30")],
        check: |_, o| assert_moves_and_rescues(o),
    }),
    ("missions/README.md", "mmocic run paper-12v --plot out/", Run {
        edits: &[(END, " --missions 1 --time-limit 10")],
        check: |c, _| assert_plots(&c.root().join("out")),
    }),
    ("missions/README.md", "cargo install --path crates/mmocic", Skip("see README.md's")),
    ("missions/README.md", "missions/launch/launch.sh paper-4v-adv1 --warp 10 --until-finished", Run {
        // A full rescue of 20 swimmers takes minutes: launch_script.rs runs the summary and
        // --until-finished on a short mission; here the options are checked.
        edits: &[(END, " --dry-run")],
        check: |_, o| assert_dry_run(o, 6),
    }),
    ("missions/README.md", "missions/launch/launch.sh paper-4v-adv1 --policy baseline", Run {
        edits: &[(END, " --dry-run")],
        check: |_, o| {
            assert_dry_run(o, 6);
            assert!(stdout(o).contains("FollowCOM"), "{}", stdout(o));
        },
    }),
    ("missions/README.md", "missions/launch/launch.sh paper-8v --dry-run", Run {
        edits: &[],
        check: |_, o| assert_dry_run(o, 9),
    }),
    ("missions/README.md", "mmocic scope --port 9000 RESCUED_SWIMMER UFRM_LEADER NODE_REPORT",
        Skip("needs a launched experiment; launch_script.rs watches one with scope")),
    ("missions/README.md", "mmocic launch shoreside.moos SHORE_PORT=9000 WARP=10 SWIM_FILE=swim-pav60-20.txt PORT_ABE1=9001 PORT_ABE2=9002 PORT_ABE3=9003 PORT_ABE4=9004 PORT_ADV1=9005 &", Run {
        edits: &[(" &", " --dry-run")],
        check: |_, o| assert!(stdout(o).contains("uFldRescueMgr"), "{}", stdout(o)),
    }),
    ("missions/README.md", "mmocic launch vehicle.moos VNAME=abe1 VROLE=rescue MOOS_PORT=9001 SHORE_PORT=9000 WARP=10 START_X=31.42 START_Y=-9.08 START_HEADING=154.64 REGION='pts={60,10:-30.3602,-32.8374:-4.6578,-87.0535:85.7024,-44.2161}' COLREGS_WEIGHT=350 PRIMARY_BEHAVIOR=FollowCOM PRIMARY_BEHAVIOR_WEIGHT=100 SWIMMER_SECTORS=8 VEHICLE_SECTORS=8 R_SENSE_VEHICLES=yes OBSERVATION_RADIUS=100 TIMER_SCRIPT=no &", Run {
        edits: &[(" &", " --dry-run")],
        check: |_, o| assert!(stdout(o).contains("pHelmIvP"), "{}", stdout(o)),
    }),
    ("missions/README.md", "mmocic launch --dry-run", Skip("a flag named in prose (run below)")),
    ("missions/README.md", "mmocic poke --port 9000 DEPLOY_ALL=true MOOS_MANUAL_OVERRIDE_ALL=false",
        Skip("needs the communities of the two launches above running (launch_missions.rs)")),
    ("missions/README.md", "mmocic check vehicle.moos <the macros> START_POS=<x>,<y>",
        Skip("placeholders; launch_missions.rs checks every vehicle this way")),
    // ---- docs/mpi.md
    ("docs/mpi.md", "apt-get install libopenmpi-dev openmpi-bin libclang-dev clang pkg-config",
        Skip("system packages (root)")),
    ("docs/mpi.md", "cargo build --release -p mmocic --features mpi", Skip("needs Open MPI")),
    ("docs/mpi.md", "mpirun -np 8 target/release/mmocic train missions/nets/team4/train.yaml --out runs/team4",
        Skip("needs the mpi build; hours")),
    ("docs/mpi.md", "mpirun -np 8 target/release/mmocic sweep --scenario paper-12v --out runs/sweep",
        Skip("needs the mpi build; hours")),
    ("docs/mpi.md", "mmocic: stopped by signal 15 during generation 7 in runs/team4/trial_0 on 3 ranks: rank 2 (pid 7745) ended. ...",
        Skip("an example of a message")),
    ("docs/mpi.md", "sbatch docs/train.sbatch missions/nets/team4/train.yaml runs/team4", Skip("needs SLURM")),
    // ---- docs/neural-network.md
    ("docs/neural-network.md", "mmocic check minimal.moos", Run {
        edits: &[],
        check: |_, o| assert!(o.status.success()),
    }),
    ("docs/neural-network.md", "mmocic check MISSION.moos", Skip("a placeholder (run below on minimal.moos)")),
    ("docs/neural-network.md", "mmocic sense --example", Run {
        edits: &[],
        check: |_, o| assert!(stdout(o).contains("num_swimmer_sectors"), "{}", stdout(o)),
    }),
    ("docs/neural-network.md", "mmocic launch minimal.moos &", Custom {
        edits: &[(" &", "")],
        run: start_minimal,
    }),
    ("docs/neural-network.md", "mmocic poke --moos_port=9000 MOOS_MANUAL_OVERRIDE=false", Custom {
        edits: &[("9000", "PORT_BASE")],
        run: |c, t| {
            // The DB may still be starting: the same poke again until it answers.
            let t0 = Instant::now();
            loop {
                let o = c.sh_in("missions/minimal", t);
                if o.status.success() {
                    break;
                }
                assert!(t0.elapsed() < Duration::from_secs(30), "poke: {}", stderr(&o));
                std::thread::sleep(Duration::from_millis(300));
            }
        },
    }),
    ("docs/neural-network.md", "mmocic scope --moos_port=9000 NAV_X NAV_Y DESIRED_HEADING SECTOR_SENSOR_READING", Custom {
        edits: &[("9000", "PORT_BASE"), (END, " --duration 6")],
        run: |c, t| {
            let o = c.sh_in("missions/minimal", t);
            let s = stdout(&o);
            for v in ["NAV_X", "DESIRED_HEADING", "SECTOR_SENSOR_READING"] {
                assert!(s.contains(v), "scope shows {v}:\n{s}\n{}", stderr(&o));
            }
            c.stop_background("minimal.moos");
        },
    }),
];

/// What one document's commands share while they run.
struct Ctx {
    /// `T`, holding `repo/` and `shared`.
    top: PathBuf,
    /// The directory of the binary under test (put first on PATH).
    bin_dir: PathBuf,
    /// Consecutive free loopback ports for the launches (PORT_BASE).
    port_base: u16,
    /// Background jobs by name, with their captured stderr.
    background: Vec<(String, Child)>,
    /// `run missions/paper-4v-adv1.moos --json` from the root, to compare with missions/.
    paths_json: Option<Value>,
}

impl Ctx {
    /// A fresh-clone layout: the documents' files (README.md, docs/, missions/) under
    /// `T/repo`, the golden data at `T/shared`, like `../shared` beside a clone.
    fn new(tag: &str) -> Ctx {
        let top = std::env::temp_dir().join(format!("mmocic_readme_{tag}_{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&top);
        let root = top.join("repo");
        std::fs::create_dir_all(&root).unwrap();
        for d in ["README.md", "missions", "docs"] {
            let st = Command::new("cp")
                .arg("-r")
                .arg("--parents")
                .arg(d)
                .arg(&root)
                .current_dir(repo())
                .status()
                .unwrap();
            assert!(st.success(), "copy {d}");
        }
        let shared = mmocic_tests::data_dir().join("..").canonicalize().unwrap();
        std::os::unix::fs::symlink(shared, top.join("shared")).unwrap();
        let bin_dir = Path::new(common::BIN).parent().unwrap().to_path_buf();
        Ctx { top, bin_dir, port_base: free_port_run(8), background: Vec::new(), paths_json: None }
    }

    fn root(&self) -> PathBuf {
        self.top.join("repo")
    }

    fn command(&self, cwd: &str, text: &str) -> Command {
        let mut c = Command::new("bash");
        let path =
            format!("{}:{}", self.bin_dir.display(), std::env::var("PATH").unwrap_or_default());
        c.arg("-c")
            .arg(exec(text))
            .current_dir(self.root().join(cwd))
            .env("PATH", path)
            .env_remove("MMOCIC")
            .env_remove("RUST_LOG")
            .stdin(Stdio::null());
        c
    }

    /// Runs `text` in `cwd` with a timeout and returns its output (success asserted by the
    /// caller where it matters).
    fn sh_in(&self, cwd: &str, text: &str) -> Output {
        let mut child = self
            .command(cwd, text)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap_or_else(|e| panic!("{text}: {e}"));
        let (mut so, mut se) = (child.stdout.take().unwrap(), child.stderr.take().unwrap());
        let to = std::thread::spawn(move || {
            let mut b = Vec::new();
            let _ = so.read_to_end(&mut b);
            b
        });
        let te = std::thread::spawn(move || {
            let mut b = Vec::new();
            let _ = se.read_to_end(&mut b);
            b
        });
        let t0 = Instant::now();
        let status = loop {
            if let Some(s) = child.try_wait().unwrap() {
                break s;
            }
            if t0.elapsed() > Duration::from_secs(120) {
                let _ = child.kill();
                panic!("{text}: no exit within 120 s");
            }
            std::thread::sleep(Duration::from_millis(20));
        };
        Output { status, stdout: to.join().unwrap(), stderr: te.join().unwrap() }
    }

    /// Starts `text` in `cwd` in the background, in its own session and process group (so
    /// that a failed test can kill every app of it), stdout and stderr to `T/NAME.log`.
    fn spawn_background(&mut self, name: &str, cwd: &str, text: &str) {
        let log = self.top.join(format!("{name}.log"));
        let f = std::fs::File::create(&log).unwrap();
        let path =
            format!("{}:{}", self.bin_dir.display(), std::env::var("PATH").unwrap_or_default());
        // setsid(1) execs (the test is no group leader), so the pid is the job's.
        let child = Command::new("setsid")
            .args(["bash", "-c", &exec(text)])
            .current_dir(self.root().join(cwd))
            .env("PATH", path)
            .env_remove("MMOCIC")
            .env_remove("RUST_LOG")
            .stdin(Stdio::null())
            .stdout(f.try_clone().unwrap())
            .stderr(f)
            .spawn()
            .unwrap();
        self.background.push((name.to_string(), child));
    }

    /// SIGTERM a background job, wait (at most 20 s, then SIGKILL its group and fail) and
    /// return what it printed.
    fn stop_background(&mut self, name: &str) -> String {
        let i = self.background.iter().position(|(n, _)| n == name).expect("background job");
        let (_, mut child) = self.background.remove(i);
        let _ = Command::new("kill").arg("-TERM").arg(child.id().to_string()).status();
        let t0 = Instant::now();
        while child.try_wait().unwrap().is_none() {
            if t0.elapsed() > Duration::from_secs(20) {
                kill_group(child.id());
                let _ = child.wait();
                panic!("{name} did not stop within 20 s of SIGTERM");
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        // Its apps leave with it; anything left in its group is killed.
        std::thread::sleep(Duration::from_millis(300));
        kill_group(child.id());
        std::fs::read_to_string(self.top.join(format!("{name}.log"))).unwrap_or_default()
    }
}

impl Drop for Ctx {
    fn drop(&mut self) {
        for (_, c) in &mut self.background {
            let _ = Command::new("kill").arg("-TERM").arg(c.id().to_string()).status();
        }
        std::thread::sleep(Duration::from_millis(500));
        for (_, c) in &mut self.background {
            kill_group(c.id());
            let _ = c.wait();
        }
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.top);
        }
    }
}

/// `exec TEXT` (so the job's pid is the command's), through env(1) when it starts with
/// `VAR=value` words.
fn exec(text: &str) -> String {
    let first = text.split_whitespace().next().unwrap_or("");
    if first.contains('=') {
        format!("exec env {text}")
    } else {
        format!("exec {text}")
    }
}

fn kill_group(pid: u32) {
    let _ = Command::new("kill")
        .args(["-KILL", "--", &format!("-{pid}")])
        .stderr(Stdio::null())
        .status();
}

/// A base port with `n` consecutive free loopback ports (launch.sh's --port-base).
fn free_port_run(n: u16) -> u16 {
    let seed = std::process::id() as u64 * 7919 + Instant::now().elapsed().as_nanos() as u64;
    for k in 0..200u64 {
        let base = 20000 + ((seed + k * 977) % 40000) as u16;
        let ok = (0..n).all(|i| std::net::TcpListener::bind(("127.0.0.1", base + i)).is_ok());
        if ok {
            return base;
        }
    }
    panic!("no {n} consecutive free ports");
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn json(o: &Output) -> Value {
    serde_json::from_slice(&o.stdout)
        .unwrap_or_else(|e| panic!("not JSON ({e}):\n{}\n{}", stdout(o), stderr(o)))
}

/// The README's "wrong results" rule: the rescue vehicles travel and rescue.
fn assert_moves_and_rescues(o: &Output) {
    let j = json(o);
    let m = &j["missions"][0];
    let (rescued, dist) = (m["rescued"].as_f64().unwrap(), m["distance"].as_f64().unwrap());
    assert!(rescued > 0.0 && dist > 0.0, "rescued {rescued}, distance {dist} m: {j}");
}

fn assert_plots(dir: &Path) {
    let names: Vec<String> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    for ext in [".svg", ".png"] {
        assert!(names.iter().any(|n| n.ends_with(ext)), "no {ext} in {}: {names:?}", dir.display());
    }
}

fn assert_dry_run(o: &Output, communities: usize) {
    let s = stdout(o);
    let dbs = s.lines().filter(|l| l.contains(" db ") || l.ends_with(" db")).count();
    assert!(dbs >= communities, "{communities} MOOSDBs expected:\n{s}");
}

fn check_demo(c: &mut Ctx, o: &Output) {
    let s = stdout(o);
    assert!(s.contains("scenario: paper-4v-adv1") && s.contains("mean"), "{s}");
    assert_plots(&c.root().join("runs/demo"));
}

fn check_help(_: &mut Ctx, o: &Output) {
    let s = stdout(o);
    for cmd in ["run", "train", "sweep", "view", "launch", "check"] {
        assert!(s.contains(cmd), "--help lists {cmd}:\n{s}");
    }
}

fn check_alog_run(c: &mut Ctx, _: &Output) {
    let d = c.root().join("runs/alog/paper-4v-adv1_seed1");
    for f in ["LOG_ABE1.alog", "LOG_ADV1.alog", "XLOG_SHORESIDE.alog"] {
        assert!(d.join(f).is_file(), "{}", d.join(f).display());
    }
}

/// One HTTP GET on loopback (timeouts on every step).
fn http_get(addr: &str, path: &str) -> String {
    let mut s = TcpStream::connect(addr).unwrap_or_else(|e| panic!("{addr}: {e}"));
    s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    write!(s, "GET {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\r\n").unwrap();
    let mut r = String::new();
    s.read_to_string(&mut r).unwrap();
    r.split_once("\r\n\r\n").map(|(_, b)| b.to_string()).unwrap_or_default()
}

/// Starts `mmocic view ...` and returns the child with the address it printed.
fn spawn_view(c: &Ctx, text: &str) -> (Child, String) {
    let mut child =
        c.command("", text).stdout(Stdio::piped()).stderr(Stdio::null()).spawn().unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    let out = child.stdout.take().unwrap();
    std::thread::spawn(move || {
        for l in BufReader::new(out).lines().map_while(Result::ok) {
            if let Some(a) = l.strip_prefix("mmocic view: open http://") {
                let _ = tx.send(a.trim_end_matches('/').to_string());
            }
        }
    });
    let addr = match rx.recv_timeout(Duration::from_secs(30)) {
        Ok(a) => a,
        Err(_) => {
            let _ = child.kill();
            panic!("{text}: no address printed in 30 s");
        }
    };
    (child, addr)
}

fn start_launch(c: &mut Ctx, text: &str) {
    let t = text.replace("PORT_BASE", &c.port_base.to_string());
    c.spawn_background("launch.sh", "", &t);
}

/// The README's live view of the launched experiment: every vehicle is served; then the
/// launch is stopped (Ctrl-C / SIGTERM) and prints its summary.
fn view_live_then_stop_launch(c: &mut Ctx, text: &str) {
    let t = text.replace("PORT_BASE", &c.port_base.to_string());
    let (mut view, addr) = spawn_view(c, &t);
    assert!(http_get(&addr, "/").contains("<svg"), "the page");
    let t0 = Instant::now();
    let moved = loop {
        let s: Value = serde_json::from_str(&http_get(&addr, "/state")).unwrap();
        let v = s["vehicles"].as_object().cloned().unwrap_or_default();
        if v.len() == 5 && v.values().any(|v| v["speed"].as_f64().unwrap_or(0.0) > 0.1) {
            break v;
        }
        assert!(t0.elapsed() < Duration::from_secs(60), "live view after 60 s: {s}");
        std::thread::sleep(Duration::from_millis(500));
    };
    assert!(moved.contains_key("abe1") && moved.contains_key("adv1"), "{moved:?}");
    let _ = view.kill();
    let _ = view.wait();
    // Let pLogger write a few seconds, then stop as Ctrl-C would.
    std::thread::sleep(Duration::from_secs(2));
    let log = c.stop_background("launch.sh");
    assert!(log.contains("launch.sh summary: rescued"), "{log}");
}

/// `mmocic view --replay ...`: serves the replay of every vehicle.
fn view_replay(c: &mut Ctx, text: &str, vehicles: usize) {
    let (mut view, addr) = spawn_view(c, text);
    let info: Value = serde_json::from_str(&http_get(&addr, "/info")).unwrap();
    assert_eq!(info["mode"], "replay", "{info}");
    let (a, b) = (info["start"].as_f64().unwrap(), info["end"].as_f64().unwrap());
    assert!(b > a, "{info}");
    let s: Value = serde_json::from_str(&http_get(&addr, &format!("/state?t={b}"))).unwrap();
    let n = s["vehicles"].as_object().map(|v| v.len()).unwrap_or(0);
    let _ = view.kill();
    let _ = view.wait();
    assert_eq!(n, vehicles, "{s}");
}

fn start_minimal(c: &mut Ctx, text: &str) {
    let f = c.root().join("missions/minimal/minimal.moos");
    let moos = std::fs::read_to_string(&f).unwrap();
    let port = format!("ServerPort   = {}", c.port_base);
    assert!(moos.contains("ServerPort   = 9000"), "minimal.moos's port");
    std::fs::write(&f, moos.replace("ServerPort   = 9000", &port)).unwrap();
    c.spawn_background("minimal.moos", "missions/minimal", text);
}

/// Applies a plan's edits (each must apply: a README change shows here).
fn edit(text: &str, edits: &[(&str, &str)], port_base: u16) -> String {
    let mut t = text.to_string();
    for (from, to) in edits {
        if *from == END {
            t.push_str(to);
        } else {
            assert!(t.contains(from), "{text:?}: the test's edit {from:?} no longer applies");
            t = t.replacen(from, to, 1);
        }
    }
    t.replace("PORT_BASE", &port_base.to_string())
}

fn plan_of(c: &DocCommand) -> Option<&'static Plan> {
    PLANS.iter().find(|(d, t, _)| *d == c.doc && *t == c.text).map(|(_, _, p)| p)
}

/// Runs the commands of `doc` in document order.
fn run_doc(doc: &str) {
    let cmds: Vec<DocCommand> = all_commands().into_iter().filter(|c| c.doc == doc).collect();
    assert!(!cmds.is_empty(), "{doc}: no commands found");
    let mut ctx = Ctx::new(&doc.replace(['/', '.'], "_"));
    let mut seen = BTreeSet::new();
    for c in &cmds {
        if !seen.insert(c.text.clone()) {
            continue;
        }
        let plan =
            plan_of(c).unwrap_or_else(|| panic!("{}:{}: no plan for {:?}", c.doc, c.line, c.text));
        let t0 = Instant::now();
        match plan {
            Skip(why) => {
                eprintln!("{}:{}: not run ({why}): {}", c.doc, c.line, c.text);
                continue;
            }
            Run { edits, check } => {
                let t = edit(&c.text, edits, ctx.port_base);
                let o = ctx.sh_in(&c.cwd, &t);
                assert!(
                    o.status.success(),
                    "{}:{}: `{t}` failed ({}):\n{}\n{}",
                    c.doc,
                    c.line,
                    o.status,
                    stdout(&o),
                    stderr(&o)
                );
                check(&mut ctx, &o);
            }
            Custom { edits, run } => {
                let t = edit(&c.text, edits, ctx.port_base);
                run(&mut ctx, &t);
            }
        }
        eprintln!("{}:{}: {:.1} s  {}", c.doc, c.line, t0.elapsed().as_secs_f64(), c.text);
    }
}

#[test]
fn issue_15_every_documented_command_has_a_plan_and_every_plan_a_command() {
    let cmds = all_commands();
    let missing: Vec<String> = cmds
        .iter()
        .filter(|c| plan_of(c).is_none())
        .map(|c| format!("{}:{}: {:?} (cwd {:?})", c.doc, c.line, c.text, c.cwd))
        .collect();
    assert!(missing.is_empty(), "documented commands without a plan here:\n{}", missing.join("\n"));
    let stale: Vec<String> = PLANS
        .iter()
        .filter(|(d, t, _)| !cmds.iter().any(|c| c.doc == *d && c.text == *t))
        .map(|(d, t, _)| format!("{d}: {t:?}"))
        .collect();
    assert!(
        stale.is_empty(),
        "plans for commands the documents no longer show:\n{}",
        stale.join("\n")
    );
    // The README's two commands, and the ones a new user types first, are really run.
    for t in [
        "cargo run --release -p mmocic -- run paper-4v-adv1 --plot runs/demo",
        "mmocic run missions/paper-4v-adv1.moos",
        "mmocic run missions/paper-8v.moos --policy coevolved --nets DIR --json",
    ] {
        assert!(matches!(PLANS.iter().find(|p| p.1 == t), Some((_, _, Run { .. }))), "{t}");
    }
}

#[test]
fn issue_15_the_readme_commands_run_as_written() {
    run_doc("README.md");
}

#[test]
fn issue_15_the_missions_readme_commands_run_as_written() {
    run_doc("missions/README.md");
}

#[test]
fn issue_15_the_docs_commands_run_as_written() {
    run_doc("docs/mpi.md");
    run_doc("docs/neural-network.md");
}
