//! Issue 18, findings 14-15: nsplug expansion is bounded (line size, total size, include
//! count, regular files of bounded size) and linear; each bound is an error at FILE:LINE:COL.
//! Every expansion runs in a thread with a deadline, so a regression shows as a failure,
//! not a hung test run.

use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::Duration;

use mission_files::nsplug::{Nsplug, NsplugError, MAX_EXPANDED_LINE, MAX_INCLUDES};

fn within<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    rx.recv_timeout(Duration::from_secs(60)).expect("expansion did not finish (hang)")
}

fn expand(defs: &[(&str, &str)], text: &str) -> Result<String, String> {
    let mut n = Nsplug::new();
    for (k, v) in defs {
        n.define(k, Some(v));
    }
    let text = text.to_string();
    within(move || match n.expand_str(&text, Path::new("m.moos")) {
        Ok(e) => Ok(e.to_text()),
        Err(e) => Err(e.to_string()),
    })
}

fn tmpdir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("nsplug-h18-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("tmp dir");
    d
}

#[test]
fn issue_18_max_expanded_line_self_referential_macro_is_an_error() {
    let e = expand(&[("X", "$(X)$(X)")], "a = 1\nk = $(X)\n").expect_err("must not expand");
    assert!(e.starts_with("m.moos:2:1:"), "{e}");
    assert!(e.contains(&MAX_EXPANDED_LINE.to_string()), "{e}");
    let e = expand(&[], "#define A $(A)$(A)\nv = $(A)\n").expect_err("must not expand");
    assert!(e.starts_with("m.moos:2:1:"), "{e}");
}

#[test]
fn issue_18_max_expanded_line_exponential_define_chain() {
    // Depth 13 fits (8 KiB per line); depth 24 would be 16 MiB per line: an error.
    let chain = |depth: usize| {
        let mut t = "#define A0 x\n".to_string();
        for i in 1..=depth {
            t.push_str(&format!("#define A{i} $(A{})$(A{})\n", i - 1, i - 1));
        }
        t.push_str(&format!("v = $(A{depth})\n"));
        t
    };
    let ok = expand(&[], &chain(13)).expect("depth 13 expands");
    assert_eq!(ok.trim_end().len(), "v = ".len() + (1 << 13));
    let e = expand(&[], &chain(24)).expect_err("depth 24 is too big");
    assert!(e.starts_with("m.moos:26:1:"), "{e}");
}

#[test]
fn issue_18_linear_replacement_many_unclosed_macros() {
    let line = format!("k = {}\n", "$(".repeat(200_000));
    let out = expand(&[("Y", "1")], &line).expect("expands");
    assert_eq!(out.trim_end(), line.trim_end());
}

#[test]
fn issue_18_max_includes_fan_out_is_an_error() {
    let d = tmpdir("fan");
    for i in 0..18 {
        let next = format!("#include f{}.moos\n#include f{}.moos\n", i + 1, i + 1);
        std::fs::write(d.join(format!("f{i}.moos")), next).expect("write");
    }
    std::fs::write(d.join("f18.moos"), "x = 1\n").expect("write");
    let top = d.join("f0.moos");
    let dir = d.to_string_lossy().into_owned();
    let e = within(move || {
        let mut n = Nsplug::new();
        n.add_path(&dir);
        n.expand_file(&top).map(|_| ()).map_err(|e| e.to_string())
    })
    .expect_err("2^18 includes");
    assert!(e.contains(&MAX_INCLUDES.to_string()) && e.contains(":1:1:"), "{e}");
}

#[test]
fn issue_18_max_file_bytes_include_only_regular_files() {
    let d = tmpdir("zero");
    std::fs::write(d.join("m.moos"), "a = 1\n#include /dev/zero\n").expect("write");
    let top = d.join("m.moos");
    let r = within(move || Nsplug::new().expand_file(&top).map(|_| ()));
    match r {
        Err(NsplugError::At(diag)) => {
            let text = diag.to_string();
            assert!(text.contains(":2:1:") && text.contains("not a regular file"), "{text}")
        }
        other => panic!("#include /dev/zero: {other:?}"),
    }
}
