//! Property tests: NODE_REPORT serialization is a fixed point of parse ∘ spec, and parsing
//! never panics on arbitrary input.

use behaviors::node_record::NodeRecord;
use proptest::prelude::*;

fn record() -> impl Strategy<Value = NodeRecord> {
    (
        "[a-z][a-z0-9_]{0,7}",
        (-5000.0f64..5000.0, -5000.0f64..5000.0),
        (0.0f64..10.0, 0.0f64..360.0),
        (proptest::option::of(0.0f64..100.0), proptest::option::of(-90.0f64..90.0)),
        (0u64..100_000, 0.0f64..2.0e10, proptest::bool::ANY),
        proptest::option::of("[A-Za-z]{1,6}"),
    )
        .prop_map(|(name, (x, y), (spd, hdg), (dep, lat), (index, time, yaw), group)| {
            let mut r = NodeRecord::new(name);
            r.x = Some(x);
            r.y = Some(y);
            r.speed = Some(spd);
            r.heading = Some(hdg);
            r.depth = dep;
            r.lat = lat;
            r.lon = lat.map(|l| l - 100.0);
            r.index = index;
            r.time = Some(time);
            r.yaw = yaw.then_some(0.0);
            r.vtype = "KAYAK".into();
            r.group = group.unwrap_or_default();
            r.mode = "MODE@ACTIVE:SURVEYING".into();
            r.length = Some(3.0);
            r
        })
}

proptest! {
    #[test]
    fn spec_parse_spec_is_stable(r in record(), terse in proptest::bool::ANY) {
        // YAW is printed from the (unrounded) heading, so the first re-serialization may
        // differ in YAW only; from then on the string is a fixed point.
        let s1 = r.spec(terse);
        let s2 = NodeRecord::parse(&s1).unwrap().spec(terse);
        let no_yaw = |s: &str| {
            s.split(',').filter(|f| !f.starts_with("YAW=")).collect::<Vec<_>>().join(",")
        };
        prop_assert_eq!(no_yaw(&s2), no_yaw(&s1));
        let s3 = NodeRecord::parse(&s2).unwrap().spec(terse);
        prop_assert_eq!(s3, s2);
    }

    #[test]
    fn parse_never_panics(s in "\\PC{0,200}") {
        let _ = NodeRecord::parse(&s);
    }

    #[test]
    fn parse_never_panics_on_report_like_text(
        s in "(NAME|X|Y|SPD|HDG|TIME|INDEX|TRAJECTORY)=[-0-9.a-z{}]{0,6}(,[A-Z]{1,4}=[-0-9.{}]{0,6}){0,6}"
    ) {
        let _ = NodeRecord::parse(&s);
    }
}
