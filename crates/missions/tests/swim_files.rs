//! Swim-file parsing against the authors' fixtures, and typed errors for bad files.

mod common;

use missions::{SwimFile, SwimFileError, SwimmerError, SwimmerKind};

fn fixtures() -> Vec<String> {
    let base = "moos-ivp-learn/missions/alpha_learn";
    let mut v: Vec<String> = ["00", "01", "02", "03", "05", "06", "rand"]
        .iter()
        .map(|n| format!("{base}/mit_{n}.txt"))
        .collect();
    for c in 1..=5 {
        v.push(format!("{base}/test_swim_files/swimmers.5.c{c}.txt"));
    }
    v
}

#[test]
fn all_author_swim_files_parse() {
    for rel in fixtures() {
        let text = common::read_data(&rel);
        let sf = SwimFile::parse(&text, &rel).unwrap_or_else(|e| panic!("{e}"));
        let lines: Vec<&str> = text.lines().filter(|l| l.starts_with("swimmer")).collect();
        assert_eq!(sf.swimmers.len(), lines.len(), "{rel}");
        let unreg = lines.iter().filter(|l| l.contains("type=unreg")).count();
        assert_eq!(
            sf.swimmers.iter().filter(|s| s.kind == SwimmerKind::Unreg).count(),
            unreg,
            "{rel}"
        );
        let region = sf.region.as_ref().expect("region");
        assert_eq!(region.size(), 4);
        assert!(region.is_convex());
        // Every generated swimmer lies inside its region.
        for s in &sf.swimmers {
            assert!(region.contains(s.curr_x, s.curr_y), "{rel}: {}", s.name);
        }
        // Loading from disk gives the same.
        let from_disk = SwimFile::load(common::data_dir().join(&rel)).unwrap();
        assert_eq!(from_disk, sf);
    }
}

#[test]
fn mit_00_contents() {
    let rel = "moos-ivp-learn/missions/alpha_learn/mit_00.txt";
    let sf = SwimFile::parse(&common::read_data(rel), rel).unwrap();
    let region = sf.region.unwrap();
    assert_eq!(
        region.vertices(),
        vec![(60.0, 10.0), (-75.5402, -54.2561), (-36.9866, -135.58), (98.5536, -71.3241)]
    );
    assert_eq!(region.spec_x(1), "pts={60,10:-75.5,-54.3:-37,-135.6:98.6,-71.3}");
    let names: Vec<&str> = sf.swimmers.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, ["p01", "p02", "p03", "p04", "p05"]);
    assert_eq!((sf.swimmers[0].curr_x, sf.swimmers[0].curr_y), (64.7, -39.7));
    assert_eq!(sf.swimmers[3].start_y, -91.0);
    assert!(sf.swimmers.iter().all(|s| s.kind == SwimmerKind::Reg));
}

#[test]
fn trainer_style_full_precision_and_types() {
    let text = "poly = pts={0,0:10,0:10,10:0,10}\n\
                swimmer = name=a, x=1.2345678901234567, y=2.5\n\
                swimmer = type=floater, name=b, x=3, y=4 // comment\n\
                swimmer = Type=Person, NAME=c, x=5, y=6, state=rescued, savior=abe";
    let sf = SwimFile::parse(text, "inline").unwrap();
    assert_eq!(sf.swimmers[0].curr_x, 1.2345678901234567);
    assert_eq!(sf.swimmers[1].kind, SwimmerKind::Unreg);
    assert_eq!(sf.swimmers[2].kind, SwimmerKind::Reg);
    assert!(sf.swimmers[2].rescued);
    assert_eq!(sf.swimmers[2].savior.as_deref(), Some("abe"));
}

#[test]
fn bad_swim_files_are_typed_errors() {
    let e = SwimFile::parse("poly = pts={0,0:10,10:10,0:0,10}\n", "bowtie").unwrap_err();
    assert!(matches!(e, SwimFileError::NotConvex { line: 1, .. }), "{e}");
    let e = SwimFile::parse("swimmer = name=p01, x=1, y=2\nswimmer = name=p01, x=3, y=4\n", "dup")
        .unwrap_err();
    assert!(matches!(e, SwimFileError::DuplicateName { line: 2, .. }), "{e}");
    let e = SwimFile::parse("swimmer = name=p01, x=abc, y=2\n", "num").unwrap_err();
    assert!(matches!(e, SwimFileError::BadSwimmer { line: 1, .. }), "{e}");
    assert!(e.to_string().contains("num:1"), "{e}");
    assert_eq!(e.to_string(), "swim file num:1: bad swimmer: x=\"abc\" is not a number");
    assert!(matches!(e, SwimFileError::BadSwimmer { reason: SwimmerError::NotNumber { .. }, .. }));
    let e = SwimFile::parse("swimmer = x=1, y=2\n", "noname").unwrap_err();
    assert!(matches!(e, SwimFileError::BadSwimmer { .. }), "{e}");
    let e = SwimFile::parse("swimmer = name=a, x=1\n", "noy").unwrap_err();
    assert!(matches!(e, SwimFileError::BadSwimmer { .. }), "{e}");
    let e = SwimFile::parse("swimmer = name=a, x=1, y=2, color=red\n", "key").unwrap_err();
    assert!(e.to_string().contains("color"), "{e}");
    let e = SwimFile::parse("vehicle = abe\n", "param").unwrap_err();
    assert!(matches!(e, SwimFileError::UnknownParam { .. }), "{e}");
    let e = SwimFile::parse("just words\n", "eq").unwrap_err();
    assert!(matches!(e, SwimFileError::NotAssignment { line: 1, .. }), "{e}");
    let e = SwimFile::parse("// only a comment\n\n", "empty").unwrap_err();
    assert!(matches!(e, SwimFileError::Empty { .. }), "{e}");
    let e = SwimFile::parse("poly = pts={0,0:1}\n", "poly").unwrap_err();
    assert!(matches!(e, SwimFileError::BadPolygon { .. }), "{e}");
    let e = SwimFile::load("/nonexistent/swim.txt").unwrap_err();
    assert!(matches!(e, SwimFileError::Io { .. }), "{e}");
    // A vehicle positions file is not a swim file.
    let rel = "moos-ivp-learn/missions/alpha_learn/default-vpositions.txt";
    let e = SwimFile::parse(&common::read_data(rel), rel).unwrap_err();
    assert!(matches!(e, SwimFileError::UnknownParam { .. }), "{e}");
}
