//! NodeRecord serialization/parsing against the golden strings and the authors' capture.

use behaviors::node_record::{double_to_string_x, NodeRecord, NodeRecordError};

use mmocic_tests::read_data as data;

fn golden_line(prefix: &str) -> String {
    let text = data("moos-ivp/golden/node_record_and_extrapolation.txt");
    text.lines()
        .find_map(|l| l.strip_prefix(prefix))
        .unwrap_or_else(|| panic!("line {prefix:?} missing in golden"))
        .trim()
        .to_string()
}

fn typical() -> NodeRecord {
    let mut r = NodeRecord::new("abe1");
    // Unrounded values: the spec must round them like printf("%.2f") + strip.
    r.x = Some(47.5912);
    r.y = Some(-49.4583);
    r.speed = Some(1.1249);
    r.heading = Some(122.1093);
    r.depth = Some(0.0);
    r.lat = Some(42.358001381);
    r.lon = Some(-71.086855794);
    r.vtype = "KAYAK".into();
    r.color = "yellow".into();
    r.group = "grp".into();
    r.mode = "MODE@ACTIVE:SURVEYING".into();
    r.allstop = "clear".into();
    r.index = 5734;
    r.time = Some(17515653577.7);
    r.length = Some(3.0);
    r
}

#[test]
fn golden_full_and_terse_specs() {
    let r = typical();
    assert_eq!(r.spec(false), golden_line("## NodeRecord spec: "));
    assert_eq!(r.spec(true), golden_line("## NodeRecord terse: "));
}

#[test]
fn number_format_rules() {
    assert_eq!(double_to_string_x(47.594, 2), "47.59");
    assert_eq!(double_to_string_x(0.0, 2), "0");
    assert_eq!(double_to_string_x(1.2, 2), "1.2");
    assert_eq!(double_to_string_x(-0.001, 2), "0");
    assert_eq!(double_to_string_x(-0.0, 2), "0");
    assert_eq!(double_to_string_x(100.0, 2), "100");
    assert_eq!(double_to_string_x(17515653577.7, 2), "17515653577.7");
    assert_eq!(double_to_string_x(-0.5604131, 7), "-0.5604131");
    assert_eq!(double_to_string_x(42.358436, 8), "42.358436");
    assert_eq!(double_to_string_x(3.0, 0), "3");
}

#[test]
fn golden_specs_parse_back() {
    for prefix in ["## NodeRecord spec: ", "## NodeRecord terse: "] {
        let line = golden_line(prefix);
        let r = NodeRecord::parse(&line).unwrap();
        assert_eq!(r.name, "abe1");
        assert_eq!(r.x, Some(47.59));
        assert_eq!(r.index, 5734);
        assert_eq!(r.group, "grp");
        assert!(r.is_valid());
        assert_eq!(r.spec(prefix.contains("terse")), line);
    }
}

#[test]
fn authors_alog_capture_round_trips() {
    let text = data("moos-ivp-learn/resources/test/alog.test");
    let mut n = 0;
    for line in text.lines().filter(|l| !l.starts_with('%') && !l.trim().is_empty()) {
        let cols: Vec<&str> = line.split_whitespace().collect();
        assert_eq!(cols.len(), 4, "alog line layout: {line}");
        assert_eq!(cols[1], "NODE_REPORT");
        let value = cols[3];
        let r = NodeRecord::parse(value).unwrap_or_else(|e| panic!("{value}: {e}"));
        assert_eq!(r.name, "abe");
        assert_eq!(r.vtype, "KAYAK");
        assert_eq!(r.mode, "MODE@ACTIVE:SURVEYING");
        assert_eq!(r.allstop, "clear");
        assert!(r.is_valid());
        assert!(r.index >= 5734);
        // YAW printed by the original comes from the unrounded heading; ours from the
        // parsed HDG. Everything else must round-trip byte for byte.
        let yaw_in = r.yaw.unwrap();
        let hdg = r.heading.unwrap();
        let yaw_from_hdg = behaviors::geom::heading_to_radians(hdg);
        assert!((yaw_in - yaw_from_hdg).abs() < 1e-4, "{value}");
        let strip_yaw =
            |s: &str| s.split(',').filter(|f| !f.starts_with("YAW=")).collect::<Vec<_>>().join(",");
        let out = r.spec(false);
        assert_eq!(strip_yaw(&out), strip_yaw(value));
        assert!(out.contains(",YAW="), "YAW kept in position");
        n += 1;
    }
    assert_eq!(n, 94, "the capture has 94 NODE_REPORT lines");
}

#[test]
fn aliases_unknown_keys_braces_and_json() {
    let r = NodeRecord::parse(
        "name=ben, utc_time=12.5, x=1, y=2, speed=0.5, heading=90, len=4, foo=bar, TRAJECTORY={a,b}",
    )
    .unwrap();
    assert_eq!(r.name, "ben");
    assert_eq!(r.time, Some(12.5));
    assert_eq!(r.speed, Some(0.5));
    assert_eq!(r.length, Some(4.0));
    assert_eq!(r.properties.get("foo").map(String::as_str), Some("bar"));
    assert_eq!(r.trajectory.as_deref(), Some("a,b"));
    assert_eq!(
        r.spec(false),
        "NAME=ben,X=1,Y=2,SPD=0.5,HDG=90,TIME=12.5,LENGTH=4,TRAJECTORY={a,b},foo=bar"
    );
    let j =
        NodeRecord::parse(r#"{"NAME":"cal","X":"3.5","Y":"-4","SPD":"1","HDG":"10","TIME":"7"}"#)
            .unwrap();
    assert_eq!(j.name, "cal");
    assert_eq!(j.x, Some(3.5));
    assert_eq!(j.time, Some(7.0));
    assert!(j.is_valid());
}

#[test]
fn malformed_reports_are_typed_errors() {
    assert_eq!(NodeRecord::parse("   "), Err(NodeRecordError::Empty));
    assert!(matches!(
        NodeRecord::parse("NAME=abe,X"),
        Err(NodeRecordError::MissingEquals { index: 1, .. })
    ));
    assert!(matches!(
        NodeRecord::parse("NAME=abe,=3"),
        Err(NodeRecordError::EmptyKey { index: 1, .. })
    ));
    assert!(matches!(
        NodeRecord::parse("NAME=abe,X=12abc"),
        Err(NodeRecordError::BadNumber { .. })
    ));
    assert!(matches!(
        NodeRecord::parse("NAME=abe,SPD=nan"),
        Err(NodeRecordError::BadNumber { .. })
    ));
    assert!(matches!(
        NodeRecord::parse("NAME=abe,INDEX=-3"),
        Err(NodeRecordError::BadIndex { .. })
    ));
    assert_eq!(
        NodeRecord::parse("NAME=abe,TRAJECTORY={1,2"),
        Err(NodeRecordError::UnbalancedBraces)
    );
    let msg = NodeRecord::parse("NAME=abe,HDG=north").unwrap_err().to_string();
    assert!(msg.contains("HDG") && msg.contains("north"), "{msg}");
    // Valid syntax but incomplete for a ledger:
    let r = NodeRecord::parse("NAME=abe,X=1").unwrap();
    assert!(!r.is_valid());
    let why = r.check_valid("name,time,x,y").unwrap_err();
    assert_eq!(why.missing, "time,y");
}

#[test]
fn type_fixing_and_lengths() {
    let mut r = NodeRecord::new("a");
    r.vtype = "UUV".into();
    assert_eq!(r.fixed_type(), "auv");
    r.vtype = "Kayak".into();
    assert_eq!(r.fixed_type(), "Kayak");
    r.vtype = "submarine".into();
    assert_eq!(r.fixed_type(), "ship");
    assert_eq!(NodeRecord::default_length_for_type("KAYAK"), Some(3.0));
    assert_eq!(NodeRecord::default_length_for_type("ship"), Some(12.0));
}
