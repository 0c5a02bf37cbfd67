//! Issue 18, findings 16-17: domain sizes are capped before anything is allocated, and a
//! domain whose values would not be finite is an error.

use ivp_functions::{decode, DomainError, IvPDomain, MAX_DOMAIN_POINTS, MAX_VAR_POINTS};

#[test]
fn issue_18_max_var_points_and_max_domain_points_are_errors() {
    let e = IvPDomain::new().with_var("speed", 0.0, 4.0, 2_147_483_647).expect_err("too big");
    assert!(matches!(e, DomainError::TooLarge { limit, .. } if limit == u64::from(MAX_VAR_POINTS)));
    let d = IvPDomain::new().with_var("x", 0.0, 1.0, 100_000).expect("one variable fits");
    let e = d.with_var("y", 0.0, 1.0, 100_000).expect_err("1e10 points");
    assert!(matches!(e, DomainError::TooLarge { limit, .. } if limit == MAX_DOMAIN_POINTS));
    // The issue's function string: decoding fails with the limit, no 20 GB allocation.
    let r = decode("H,0,,2,1,1,10,D,x;0;1;100000:y;0;1;100000,G,0,0,F,0,10,0,10,0,0,5.");
    let msg = r.expect_err("domain too large").to_string();
    assert!(msg.contains(&MAX_DOMAIN_POINTS.to_string()), "{msg}");
    // Ordinary helm domains stay fine.
    IvPDomain::new()
        .with_var("course", 0.0, 359.0, 360)
        .and_then(|d| d.with_var("speed", 0.0, 5.0, 51))
        .and_then(|d| d.with_var("depth", 0.0, 500.0, 501))
        .expect("a 3-D helm domain");
}

#[test]
fn issue_18_non_finite_domain_values_are_errors() {
    let e = IvPDomain::new().with_var("x", -1e308, 1e308, 11).expect_err("delta overflows");
    assert!(matches!(e, DomainError::BadRange { .. }), "{e:?}");
}
