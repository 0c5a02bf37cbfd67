//! Basic behavior of the core types (ivp.md §2-§4).

use ivp_functions::{IvPBox, IvPDomain, IvPFunction, PdMap, Snap};

fn speed() -> IvPDomain {
    IvPDomain::new().with_var("speed", 0.0, 3.0, 31).unwrap()
}

#[test]
fn domain_basics_and_snap_table() {
    let d = speed();
    assert_eq!(d.size(), 1);
    assert_eq!(d.index_of("speed"), Some(0));
    assert_eq!(d.value_of(0, 3), Some(0.30000000000000004));
    assert_eq!(d.value_of(0, 31), None);
    // ivp.md §2.3 worked example.
    let rows = [
        (1.27, 12, 13, 13),
        (1.25, 12, 13, 12),
        (1.35, 13, 14, 13),
        (2.95, 29, 30, 30),
        (-4.0, 0, 0, 0),
    ];
    for (v, f, c, n) in rows {
        assert_eq!(d.discrete_index(0, v, Snap::Floor), f, "floor {v}");
        assert_eq!(d.discrete_index(0, v, Snap::Ceil), c, "ceil {v}");
        assert_eq!(d.discrete_index(0, v, Snap::Nearest), n, "nearest {v}");
    }
}

#[test]
fn domain_rejections() {
    let mut d = speed();
    assert!(d.add_var("speed", 0.0, 1.0, 2).is_err());
    assert!(d.add_var("a", 2.0, 1.0, 2).is_err());
    assert!(d.add_var("b", 0.0, 1.0, 0).is_err());
    assert!(d.add_var("c", 0.0, 1.0, 1).is_err());
    assert!(d.add_var("e", 1.0, 1.0, 1).is_ok());
    assert_eq!(d.size(), 2);
}

#[test]
fn domain_strings() {
    let d = IvPDomain::from_moos_string("course,0,359,360:speed,0,3,31").unwrap();
    assert_eq!(d.to_moos_string(), "course,0,359,360:speed,0,3,31");
    let d2 = IvPDomain::from_moos_string("x,-1.5,2.25,4").unwrap();
    assert_eq!(d2.to_moos_string(), "x,-1.5,2.25,4");
    assert!(IvPDomain::from_moos_string("course,0,359").is_err());
    let mut h = IvPDomain::new();
    assert!(!h.add_helm_entry("course:0:359:360").unwrap());
    assert!(h.add_helm_entry("speed,0,4,delta=0.1,optional").unwrap());
    assert_eq!(h.points(1), 41);
}

#[test]
fn box_eval_and_pdmap_cover_rules() {
    let d = speed();
    let pcs = vec![
        IvPBox::linear(&[(0, 13)], &[0.0], 20.0).unwrap(),
        IvPBox::linear(&[(14, 15)], &[60.0], -800.0).unwrap(),
        IvPBox::linear(&[(15, 30)], &[0.0], 5.0).unwrap(),
    ];
    let m = PdMap::new(d, pcs).unwrap();
    assert_eq!(m.eval(&[3]), 20.0);
    assert_eq!(m.eval(&[14]), 40.0);
    assert_eq!(m.eval(&[15]), 0.0, "doubly covered point evaluates to 0");
    assert_eq!(m.eval_covered(&[15]), None);
    let f = IvPFunction::new(m);
    assert_eq!(f.pwt(), 10.0);
    assert_eq!(f.eval(&[20]), 5.0);
}
