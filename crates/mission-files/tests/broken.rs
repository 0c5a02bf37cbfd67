//! Deliberately broken files (tests/broken/): each yields exactly one error, at the expected
//! line (and column), with the expected words. Header lines:
//! `// EXPECT LINE[:COL] words`, optionally `// MACROS A=1 B=2` (check) or `// ARGS ...` (nsplug).

use std::path::{Path, PathBuf};

use mission_files::check::{check_file, CheckOptions};
use mission_files::nsplug;

struct Expect {
    line: u32,
    col: Option<u32>,
    words: String,
    macros: Vec<String>,
    args: Vec<String>,
}

fn expectation(path: &Path) -> Expect {
    let text = std::fs::read_to_string(path).unwrap();
    let mut e = Expect { line: 0, col: None, words: String::new(), macros: vec![], args: vec![] };
    for l in text.lines() {
        if let Some(r) = l.strip_prefix("// EXPECT ") {
            let (pos, words) = r.split_once(' ').unwrap();
            let mut it = pos.split(':');
            e.line = it.next().unwrap().parse().unwrap();
            e.col = it.next().map(|c| c.parse().unwrap());
            e.words = words.to_string();
        }
        if let Some(r) = l.strip_prefix("// MACROS ") {
            e.macros = r.split_whitespace().map(String::from).collect();
        }
        if let Some(r) = l.strip_prefix("// ARGS ") {
            e.args = r.split_whitespace().map(String::from).collect();
        }
    }
    assert!(e.line > 0, "{}: no '// EXPECT' header", path.display());
    e
}

fn corpus(sub: &str) -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/broken").join(sub);
    let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
        .collect();
    v.sort();
    v
}

#[test]
fn broken_moos_and_bhv_files() {
    let files = corpus("");
    assert!(files.len() >= 35, "corpus too small: {}", files.len());
    let mut failures = Vec::new();
    for f in &files {
        let e = expectation(f);
        let opts = CheckOptions { macros: e.macros.clone(), ..CheckOptions::default() };
        let diags = check_file(f, &opts);
        let errors: Vec<_> = diags.iter().filter(|d| d.is_error()).collect();
        let ok = errors.len() == 1
            && errors[0].location.line == e.line
            && e.col.is_none_or(|c| errors[0].location.col == c)
            && errors[0].message.contains(&e.words)
            && *errors[0].location.file == **f;
        if !ok {
            failures.push(format!(
                "{}: expected one error at {}:{} containing '{}', got {:?}",
                f.file_name().unwrap().to_string_lossy(),
                e.line,
                e.col.map(|c| c.to_string()).unwrap_or("*".into()),
                e.words,
                errors.iter().map(|d| d.to_string()).collect::<Vec<_>>()
            ));
        }
    }
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
}

#[test]
fn broken_nsplug_inputs() {
    let files = corpus("nsplug");
    assert!(files.len() >= 5);
    let out_dir = std::env::temp_dir().join(format!("mmocic-mf-broken-{}", std::process::id()));
    std::fs::create_dir_all(&out_dir).unwrap();
    let mut failures = Vec::new();
    for f in &files {
        let e = expectation(f);
        let name = f.file_name().unwrap().to_string_lossy().into_owned();
        let out = out_dir.join(format!("{name}.out"));
        let mut args = vec![name.clone(), out.to_string_lossy().into_owned(), "-f".to_string()];
        args.extend(e.args.clone());
        let a = nsplug::parse_args_in(&args, f.parent().unwrap()).unwrap();
        let err = a.expander.expand_file(Path::new(&name)).unwrap_err().to_string();
        let want = format!("{name}:{}:", e.line);
        let ok = err.starts_with(&want)
            && e.col.is_none_or(|c| err.starts_with(&format!("{want}{c}:")))
            && err.contains(&e.words);
        if !ok {
            failures.push(format!("{name}: expected {want}{:?} '{}', got '{err}'", e.col, e.words));
        }
        // Through the CLI: exit code 1 and no output file.
        let mut msg = Vec::new();
        assert_eq!(nsplug::run_cli_in(&args, f.parent().unwrap(), &mut msg), 1, "{name}");
        assert!(!out.exists(), "{name}: an output file was written despite the error");
    }
    let _ = std::fs::remove_dir_all(&out_dir);
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
}
