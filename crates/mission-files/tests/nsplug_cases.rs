//! nsplug conformance: every case under shared/data/nsplug-cases/.

mod common;

use std::path::{Path, PathBuf};

use mission_files::nsplug::{self, Nsplug, UndefinedMacros};

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mmocic-mf-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `generated/`: `nsplug main.txt out_default.txt -f VNAME=abe SPD=2.5`, byte for byte.
#[test]
fn generated_default_and_lenient_byte_exact() {
    let dir = common::data_dir().join("nsplug-cases/generated");
    let expected =
        std::fs::read(common::data_file("nsplug-cases/generated/out_default.txt")).unwrap();
    let expected_l =
        std::fs::read(common::data_file("nsplug-cases/generated/out_lenient.txt")).unwrap();

    // Library API.
    let mut n = Nsplug::new().with_base_dir(&dir);
    n.define_arg("VNAME=abe");
    n.define_arg("SPD=2.5");
    let e = n.expand_file(Path::new("main.txt")).unwrap();
    assert_eq!(String::from_utf8_lossy(&e.to_bytes()), String::from_utf8_lossy(&expected));
    assert_eq!(e.to_bytes(), expected);
    // The undefined macro and the mixed logic are reported.
    assert!(e.warnings.iter().any(|w| w.location.line == 9 && w.message.contains("UNDEFINED_ONE")));
    assert!(e.warnings.iter().any(|w| w.location.line == 27 && w.message.contains("mixed")));
    // Origins: the included line maps back to inc_part.bhv.
    let speed =
        e.lines().find(|l| String::from_utf8_lossy(l.text).contains("speed = 2.5")).unwrap();
    assert_eq!(speed.file, Path::new("inc_part.bhv"));
    assert_eq!(speed.line, 5);

    n.undefined = UndefinedMacros::Lenient;
    let e = n.expand_file(Path::new("main.txt")).unwrap();
    assert_eq!(e.to_bytes(), expected_l);

    // Strict mode aborts at the undefined macro.
    n.undefined = UndefinedMacros::Strict;
    let err = n.expand_file(Path::new("main.txt")).unwrap_err().to_string();
    assert!(err.starts_with("main.txt:9:"), "{err}");
}

/// The same through the command line, with --path for the include and the output file written.
#[test]
fn generated_through_cli() {
    let dir = common::data_dir().join("nsplug-cases/generated");
    let out_dir = temp_dir("cli");
    let out = out_dir.join("out.txt");
    let args: Vec<String> = [
        dir.join("main.txt").to_string_lossy().into_owned(),
        out.to_string_lossy().into_owned(),
        "-f".into(),
        "VNAME=abe".into(),
        "SPD=2.5".into(),
        format!("--path={}", dir.display()),
    ]
    .into();
    let mut err = Vec::new();
    assert_eq!(
        nsplug::run_cli_in(&args, &out_dir, &mut err),
        0,
        "{}",
        String::from_utf8_lossy(&err)
    );
    let expected = std::fs::read(dir.join("out_default.txt")).unwrap();
    assert_eq!(std::fs::read(&out).unwrap(), expected);
    // Without -f an existing output is refused and left alone.
    let args2: Vec<String> = args.iter().filter(|a| *a != "-f").cloned().collect();
    let mut err = Vec::new();
    assert_eq!(nsplug::run_cli_in(&args2, &out_dir, &mut err), 1);
    assert!(String::from_utf8_lossy(&err).contains("exists"));
    // --lenient through the CLI.
    let mut args3 = args.clone();
    args3.push("--lenient".into());
    let mut err = Vec::new();
    assert_eq!(nsplug::run_cli_in(&args3, &out_dir, &mut err), 0);
    assert_eq!(std::fs::read(&out).unwrap(), std::fs::read(dir.join("out_lenient.txt")).unwrap());
    let _ = std::fs::remove_dir_all(&out_dir);
}

struct Block {
    name: String,
    args: Option<String>,
    body: String,
}

/// Split an upstream test file into its `File:` blocks.
fn blocks(text: &str) -> Vec<Block> {
    let mut out: Vec<Block> = Vec::new();
    let mut cur: Option<Block> = None;
    for line in text.split('\n') {
        if line.starts_with("//====") || line.starts_with("//----") {
            out.extend(cur.take());
            continue;
        }
        if let Some(name) = line.strip_prefix("File:") {
            out.extend(cur.take());
            cur = Some(Block { name: name.trim().to_string(), args: None, body: String::new() });
            continue;
        }
        if let Some(b) = cur.as_mut() {
            if b.args.is_none() && b.body.is_empty() {
                if let Some(a) = line.strip_prefix("Args:") {
                    b.args = Some(a.trim().to_string());
                    continue;
                }
            }
            b.body.push_str(line);
            b.body.push('\n');
        }
    }
    out.extend(cur);
    out
}

/// `diff -B -b` equivalence: blank lines ignored, runs of blanks equal, trailing blanks ignored.
fn normalize(text: &str) -> Vec<String> {
    text.lines()
        .map(|l| l.split_whitespace().collect::<Vec<_>>().join(" "))
        .map(|l| l.to_string())
        .filter(|l| !l.is_empty())
        .collect()
}

#[test]
fn upstream_cases() {
    let dir = common::data_dir().join("nsplug-cases/upstream");
    let mut files: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().path()).collect();
    files.sort();
    assert!(files.len() >= 8, "expected the upstream test files in {}", dir.display());
    let mut pairs = 0;
    for f in files {
        let text = std::fs::read_to_string(&f).unwrap();
        let bl = blocks(&text);
        let work = temp_dir(&format!("up-{}", f.file_stem().unwrap().to_string_lossy()));
        for b in &bl {
            std::fs::write(work.join(&b.name), &b.body).unwrap();
        }
        for b in bl.iter().filter(|b| b.name.ends_with("_beg.txt")) {
            let stem = b.name.trim_end_matches("_beg.txt");
            let tar = bl
                .iter()
                .find(|t| t.name == format!("{stem}_tar.txt"))
                .unwrap_or_else(|| panic!("{}: no target for {}", f.display(), b.name));
            let mut args = vec![b.name.clone(), format!("{stem}_out.txt"), "-f".to_string()];
            args.extend(b.args.clone().unwrap_or_default().split_whitespace().map(String::from));
            let mut err = Vec::new();
            let code = nsplug::run_cli_in(&args, &work, &mut err);
            assert_eq!(code, 0, "{}: {}: {}", f.display(), b.name, String::from_utf8_lossy(&err));
            let got = std::fs::read_to_string(work.join(format!("{stem}_out.txt"))).unwrap();
            assert_eq!(normalize(&got), normalize(&tar.body), "{}: case {stem}", f.display());
            pairs += 1;
        }
        let _ = std::fs::remove_dir_all(&work);
    }
    assert_eq!(pairs, 14, "the README promises 14 upstream pairs");
}
