//! No input makes the readers panic: seeded random mutations of the fixture files, plus
//! proptest strings, through the .moos, .bhv, nsplug, condition and check code paths.

mod common;

use std::path::{Path, PathBuf};

use mission_files::bhv::BhvFile;
use mission_files::check::{check_text, CheckOptions, FileKind};
use mission_files::logic::{LogicCondition, Value};
use mission_files::moos::{MoosFile, ReadOptions};
use mission_files::nsplug::{Nsplug, UndefinedMacros};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const TOKENS: &[&str] = &[
    "{",
    "}",
    "(",
    ")",
    "=",
    "==",
    "!=",
    "<",
    ">=",
    "$(",
    "%(",
    "$(VNAME)",
    "$(X=1)",
    "$(Y:=2)",
    "${",
    "${HOME}",
    "}",
    "#ifdef ",
    "#ifdef A || B && C",
    "#else",
    "#endif",
    "#elseifdef X",
    "#ifndef ",
    "#define ",
    "#define A",
    "#include ",
    "#include plugs.moos <pShare>",
    "<tag>",
    "<tag><x>",
    "//",
    "#",
    "\"",
    "\\",
    "\n",
    "\r\n",
    "\t",
    " ",
    ",",
    ":",
    "@",
    "~",
    " and ",
    " or ",
    "!",
    "ProcessConfig = ",
    "Behavior = BHV_X",
    "set MODE = A",
    "initialize ",
    "initialize_ X=1",
    "[if]",
    "condition = ",
    "name = ",
    "pwt = ",
    "é",
    "∞",
    "\u{0}",
    "Run = x @ a=b ~ y",
    "define: Q = 1",
    "templating = spawn",
    "endflag = ",
    "[",
    "]",
    "=\n",
    "{\n",
    "}\n",
];

fn mutate(rng: &mut ChaCha8Rng, text: &str) -> String {
    let mut s = text.to_string();
    for _ in 0..rng.gen_range(1..=4) {
        let boundaries: Vec<usize> = (0..=s.len()).filter(|i| s.is_char_boundary(*i)).collect();
        let pick = |rng: &mut ChaCha8Rng| boundaries[rng.gen_range(0..boundaries.len())];
        match rng.gen_range(0..6) {
            0 => {
                let at = pick(rng);
                s.insert_str(at, TOKENS[rng.gen_range(0..TOKENS.len())]);
            }
            1 => {
                let a = pick(rng);
                let b = boundaries.iter().copied().rfind(|b| *b >= a && *b <= a + 24).unwrap_or(a);
                s.replace_range(a..b, "");
            }
            2 | 3 | 5 => {
                let mut lines: Vec<String> = s.split('\n').map(String::from).collect();
                if lines.is_empty() {
                    continue;
                }
                let i = rng.gen_range(0..lines.len());
                let j = rng.gen_range(0..lines.len());
                match rng.gen_range(0..3) {
                    0 => {
                        let l = lines[i].clone();
                        lines.insert(j, l);
                    }
                    1 => {
                        lines.remove(i);
                    }
                    _ => lines.swap(i, j),
                }
                s = lines.join("\n");
            }
            _ => {
                let a = pick(rng);
                if let Some(c) = s[a..].chars().next() {
                    s.replace_range(a..a + c.len_utf8(), TOKENS[rng.gen_range(0..TOKENS.len())]);
                }
            }
        }
    }
    s
}

fn lookup(name: &str) -> Option<Value> {
    match name.len() % 3 {
        0 => Some(Value::Str("ACTIVE:SURVEYING".into())),
        1 => Some(Value::Num(2.5)),
        _ => None,
    }
}

fn exercise(text: &str, dir: &Path) {
    let p = Path::new("fuzz.moos");
    let ro = ReadOptions { use_env: false, ..ReadOptions::default() };
    let _ = MoosFile::parse_diagnostics(text, p, &ro);
    let _ = MoosFile::parse_with(
        text,
        p,
        &ReadOptions { verbatim_quoting: false, use_env: false, ..ReadOptions::default() },
    );
    let _ = BhvFile::parse_diagnostics(text, Path::new("fuzz.bhv"));
    for mode in [UndefinedMacros::Warn, UndefinedMacros::Lenient, UndefinedMacros::Strict] {
        let mut n = Nsplug::new().with_base_dir(dir);
        n.define_arg("VNAME=abe");
        n.define_arg("A");
        n.define_arg("X=");
        n.undefined = mode;
        if let Ok(e) = n.expand_str(text, Path::new("fuzz.txt")) {
            let _ = e.to_bytes();
            let _ = e.remap(&mission_files::Location::new("fuzz.txt", 3, 1));
        }
    }
    for l in text.lines().take(40) {
        if let Ok(c) = LogicCondition::parse(l) {
            let _ = c.eval(&lookup);
            let _ = c.var_names();
        }
        let _ = LogicCondition::parse_with(l, false);
    }
    let opts = CheckOptions { macros: vec!["VNAME=abe".into()], ..CheckOptions::default() };
    let _ = check_text(text, &dir.join("fuzz.moos"), FileKind::Moos, &opts);
    let _ = check_text(text, &dir.join("fuzz.bhv"), FileKind::Bhv, &CheckOptions::default());
}

#[test]
fn seeded_mutations_of_fixtures() {
    let files: Vec<PathBuf> = [
        "missions-moos-ivp/s1_alpha/alpha.moos",
        "missions-moos-ivp/s1_alpha/alpha.bhv",
        "moos-ivp-learn/missions/alpha_learn/meta_vehicle.moos",
        "moos-ivp-learn/missions/alpha_learn/meta_vehicle.bhv",
        "moos-ivp-learn/missions/alpha_learn/meta_shoreside.moos",
        "moos-ivp-learn/missions/alpha_learn/plugs.moos",
        "nsplug-cases/generated/main.txt",
        "nsplug-cases/upstream/test_macro_defaults.txt",
    ]
    .iter()
    .map(common::data_file)
    .collect();
    let mut rng = ChaCha8Rng::seed_from_u64(0x6d6d_6f63_6963);
    let mut cases = 0;
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        let dir = f.parent().unwrap();
        exercise(&text, dir);
        for _ in 0..60 {
            let m = mutate(&mut rng, &text);
            exercise(&m, dir);
            cases += 1;
        }
    }
    assert_eq!(cases, 60 * files.len());
}

fn weird_string() -> impl Strategy<Value = String> {
    proptest::collection::vec(
        prop_oneof![
            proptest::sample::select(TOKENS.to_vec()).prop_map(String::from),
            "[a-zA-Z0-9_ ]{0,6}",
            any::<char>().prop_map(|c| c.to_string()),
        ],
        0..40,
    )
    .prop_map(|v| v.concat())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, ..ProptestConfig::default() })]
    #[test]
    fn arbitrary_text_never_panics(s in weird_string()) {
        let dir = std::env::temp_dir();
        exercise(&s, &dir);
    }

    #[test]
    fn conditions_never_panic(s in "[ A-Z=!<>()$\"a-z0-9.:-]{0,30}") {
        if let Ok(c) = LogicCondition::parse(&s) {
            let _ = c.eval(&lookup);
        }
    }
}
