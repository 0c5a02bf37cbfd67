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
        // Within half a step above low: nearest is 0 (getDiscreteVal's `dval > ival` test).
        (0.03, 0, 1, 0),
        (0.05, 0, 1, 0),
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

#[test]
fn problem_domain_rules_and_reuse() {
    use ivp_functions::IvPProblem;
    let helm = IvPDomain::from_moos_string("course,0,359,360:speed,0,3,31").unwrap();
    let crs = helm.sub_domain(&["course"]).unwrap();
    let f = IvPFunction::new(
        PdMap::new(crs.clone(), vec![IvPBox::linear(&[(0, 359)], &[1.0], 0.0).unwrap()]).unwrap(),
    )
    .with_pwt(2.0);
    // Helm rule: only the used variable.
    let mut p = IvPProblem::with_helm_domain(helm.clone());
    p.add_function(f.clone());
    let d = p.solve().unwrap();
    assert_eq!(d.domain.to_moos_string(), "course,0,359,360");
    assert_eq!(d.point, vec![359]);
    // Range 359 > 100: normalized to [0, 100], then weighted by 2.
    assert_eq!(d.utility, 200.0);
    // Exact domain: the unused speed resolves to its highest index.
    let mut p = IvPProblem::with_domain(helm.clone());
    p.add_function(f.clone());
    let d = p.solve().unwrap();
    assert_eq!(d.point, vec![359, 30]);
    assert_eq!(d.value_of("speed"), Some(3.0));
    // Reusing the mutated function (as MOOS-IvP does): normalized back to [0, 100], weighted
    // again.
    let back = p.take_functions();
    assert_eq!(back.len(), 1);
    assert_eq!(back[0].domain(), &helm);
    assert_eq!(back[0].pdmap().max_wt(), 200.0);
    p.add_function(back[0].clone());
    assert_eq!(p.solve().unwrap().utility, 200.0);
    // pwt <= 0 is ignored; no function -> error.
    let mut p = IvPProblem::new();
    assert!(!p.add_function(f.clone().with_pwt(0.0)));
    assert!(p.solve().is_err());
    // A function over a variable the exact domain lacks cannot be aligned.
    let other = IvPDomain::new().with_var("depth", 0.0, 10.0, 11).unwrap();
    let g = IvPFunction::new(
        PdMap::new(other, vec![IvPBox::constant(&[(0, 10)], 1.0).unwrap()]).unwrap(),
    );
    let mut p = IvPProblem::with_domain(helm.clone());
    p.add_function(g);
    assert!(p.solve().is_err());
    assert_eq!(IvPBox::universe(&helm).unwrap().bound(1).hi, 30);
}

#[test]
fn box_intersection_and_embedding() {
    use ivp_functions::Bound;
    let a = IvPBox::linear(&[(0, 10), (0, 5)], &[1.0, -1.0], 2.0).unwrap();
    let b = IvPBox::linear(&[(10, 20), (5, 9)], &[0.5, 0.0], 1.0).unwrap();
    let c = a.intersect(&b).unwrap();
    assert_eq!(c.bounds(), &[Bound::incl(10, 10), Bound::incl(5, 5)]);
    assert_eq!(c.weights(), &[1.5, -1.0, 3.0]);
    // Touching at an exclusive end does not intersect.
    let mut e = b;
    e.set_bound(0, Bound { lo: 10, hi: 20, lo_incl: false, hi_incl: true }).unwrap();
    assert!(a.intersect(&e).is_none());
    // maxVal / maxPt: zero slope picks the high end.
    let mut pt = [0; 2];
    c.max_pt(&mut pt);
    assert_eq!(pt, [10, 5]);
    assert_eq!(a.max_val(), 12.0);
    assert_eq!(a.min_val(), -3.0);
    // Embedding a 1-D box as dimension 1 of a 2-D domain.
    let s = IvPBox::linear(&[(3, 4)], &[60.0], -800.0).unwrap();
    let em = s.embed(&[1], &[360, 31]).unwrap();
    assert_eq!(em.bounds(), &[Bound::incl(0, 359), Bound::incl(3, 4)]);
    assert_eq!(em.weights(), &[0.0, 60.0, -800.0]);
    // Empty or degenerate intervals are rejected.
    assert!(IvPBox::linear(&[(5, 4)], &[0.0], 0.0).is_err());
    assert!(IvPBox::new(vec![Bound { lo: 3, hi: 3, lo_incl: false, hi_incl: true }], 0, vec![1.0])
        .is_err());
    assert!(IvPBox::linear(&[(0, 1); 5], &[0.0; 5], 0.0).is_err());
}
