//! pContactMgrV20 model: alert protocol strings, ranges (incl. the double extrapolation),
//! retirement and summaries.

use missions::{ContactMgr, ContactMgrConfig, ContactMgrError, Posting};

const REQUEST: &str =
    "id=avdcol_,var=CONTACT_INFO,val=\"name=$[VNAME] # contact=$[VNAME]\",alert_range=20,cpa_range=30";

fn rpt(name: &str, x: f64, y: f64, hdg: f64, spd: f64, t: f64) -> String {
    format!("NAME={name},X={x},Y={y},SPD={spd},HDG={hdg},TYPE=kayak,GROUP=grp,TIME={t}")
}

fn vals<'a>(p: &'a [Posting], var: &str) -> Vec<&'a str> {
    p.iter().filter(|x| x.var == var).filter_map(|x| x.as_str()).collect()
}

fn mgr() -> ContactMgr {
    let mut m = ContactMgr::new(ContactMgrConfig::mission("abe"));
    m.handle_alert_request(REQUEST).unwrap();
    m.set_ownship(0.0, 0.0, 90.0, 1.2);
    m
}

#[test]
fn worked_example_alert_on_and_off() {
    let mut m = mgr();
    let a = &m.alerts()["avdcol_"];
    assert!(a.valid());
    assert_eq!((a.range(), a.range_cpa()), (20.0, 30.0));
    m.handle_node_report(&rpt("ben", 25.0, 0.0, 270.0, 1.2, 10.0)).unwrap();
    // Held until the helm reports DRIVE.
    m.iterate(10.0);
    let p = m.take_postings();
    assert_eq!(vals(&p, "ALERT_VERBOSE"), ["new_contact=ben"]);
    assert!(vals(&p, "CONTACT_INFO").is_empty());
    assert_eq!(vals(&p, "CONTACTS_LIST"), ["ben"]);
    assert_eq!(vals(&p, "CONTACT_RANGES"), ["25"]);
    m.set_helm_state("DRIVE");
    m.iterate(10.0);
    let p = m.take_postings();
    assert_eq!(vals(&p, "CONTACT_INFO"), ["name=ben # contact=ben"]);
    assert_eq!(
        vals(&p, "ALERT_VERBOSE"),
        ["contact=ben,alert_id=avdcol_,off-->alerted,alert_range=20,alert_range_cpa=30,range_actual=25.0,range_cpa=0.0"]
    );
    assert_eq!(vals(&p, "CONTACTS_ALERTED"), ["(ben,avdcol_)"]);
    assert_eq!(p.iter().find(|x| x.var == "CONTACTS_COUNT").unwrap().as_num(), Some(1.0));
    // Still applies: no repeated flag.
    m.iterate(10.0);
    assert!(vals(&m.take_postings(), "CONTACT_INFO").is_empty());
    // Beyond the 30 m cpa range: off transition (no range_cpa field).
    m.handle_node_report(&rpt("ben", 31.0, 0.0, 270.0, 1.2, 11.0)).unwrap();
    m.iterate(11.0);
    let p = m.take_postings();
    assert_eq!(
        vals(&p, "ALERT_VERBOSE"),
        ["contact=ben,alert_id=avdcol_,alerted-->off,alert_range=20,alert_range_cpa=30,range_actual=31.0"]
    );
    assert_eq!(vals(&p, "CONTACTS_ALERTED"), [""]);
}

#[test]
fn range_and_cpa_criteria() {
    let mut m = mgr();
    m.set_helm_state("DRIVE");
    // 25 m away and moving away north-east: CPA = current range > 20 -> no alert.
    m.handle_node_report(&rpt("cal", 25.0, 0.0, 90.0, 2.0, 5.0)).unwrap();
    // 15 m away, parallel course (CPA 15 > ... but range <= 20) -> alert.
    m.handle_node_report(&rpt("deb", 0.0, 15.0, 90.0, 1.2, 5.0)).unwrap();
    m.iterate(5.0);
    let p = m.take_postings();
    assert_eq!(vals(&p, "CONTACT_INFO"), ["name=deb # contact=deb"]);
    assert_eq!(vals(&p, "CONTACT_RANGES"), ["15,25"]);
    assert_eq!(vals(&p, "CONTACT_CLOSEST"), ["deb"]);
    let recap = vals(&p, "CONTACTS_RECAP")[0];
    assert_eq!(recap, "vname=cal,range=25.00,age=0.00 # vname=deb,range=15.00,age=0.00");
}

#[test]
fn double_extrapolation_quirk() {
    let mut m = mgr();
    m.handle_node_report(&rpt("eve", 10.0, 0.0, 90.0, 1.0, 100.0)).unwrap();
    m.iterate(102.0);
    let (actual, extrap, _cpa) = m.ranges("eve").unwrap();
    // Ledger: 2 s along the heading (first report) -> x = 12; manager: again 2 s -> 14.
    assert!((actual - 12.0).abs() < 1e-9, "{actual}");
    assert!((extrap - 14.0).abs() < 1e-9, "{extrap}");
}

#[test]
fn retirement_ownship_and_realert() {
    let mut m = mgr();
    m.set_helm_state("DRIVE");
    m.handle_node_report(&rpt("abe", 1.0, 1.0, 0.0, 1.0, 1.0)).unwrap();
    assert_eq!(m.contacts().count(), 0, "ownship ignored");
    m.handle_node_report(&rpt("ben", 5.0, 0.0, 0.0, 0.0, 1.0)).unwrap();
    m.iterate(1.0);
    assert_eq!(vals(&m.take_postings(), "CONTACT_INFO").len(), 1);
    // 35 s max age: at 36.5 the contact is retired.
    m.iterate(36.5);
    let p = m.take_postings();
    assert_eq!(vals(&p, "CONTACTS_RETIRED"), ["ben"]);
    assert_eq!(vals(&p, "CONTACTS_LIST"), [""]);
    assert_eq!(m.contacts().count(), 0);
    // A new report brings it back and it can alert again.
    m.handle_node_report(&rpt("ben", 5.0, 0.0, 0.0, 0.0, 37.0)).unwrap();
    m.iterate(37.0);
    let p = m.take_postings();
    assert_eq!(vals(&p, "CONTACT_INFO"), ["name=ben # contact=ben"]);
    assert_eq!(vals(&p, "CONTACTS_RETIRED"), [""]);
}

#[test]
fn report_requests_and_bad_input() {
    let mut m = mgr();
    m.handle_node_report(&rpt("ben", 5.0, 0.0, 0.0, 0.0, 1.0)).unwrap();
    m.handle_node_report(&rpt("cal", 50.0, 0.0, 0.0, 0.0, 1.0)).unwrap();
    m.handle_report_request("var=BCM_CONTACTS_20,range=20", 1.0).unwrap();
    m.iterate(1.0);
    assert_eq!(vals(&m.take_postings(), "BCM_CONTACTS_20"), ["ben"]);
    m.iterate(1.5);
    assert!(vals(&m.take_postings(), "BCM_CONTACTS_20").is_empty(), "only on change");
    assert!(matches!(
        m.handle_report_request("range=20", 1.0),
        Err(ContactMgrError::BadReportRequest(_))
    ));
    assert!(matches!(
        m.handle_alert_request("id=x,alert_range=abc"),
        Err(ContactMgrError::BadAlert { .. })
    ));
    assert!(matches!(
        m.handle_alert_request("id=x,colour=red"),
        Err(ContactMgrError::BadAlert { .. })
    ));
    assert!(matches!(
        m.handle_alert_request("id=x,on_flag=NOVALUE"),
        Err(ContactMgrError::BadAlert { .. })
    ));
    assert!(!m.alerts().contains_key("x"), "a bad request is not half-applied");
    // Range invariants: setting cpa_range lowers alert_range.
    m.handle_alert_request("id=y,on_flag=A=1,alert_range=50,cpa_range=40").unwrap();
    assert_eq!((m.alerts()["y"].range(), m.alerts()["y"].range_cpa()), (40.0, 40.0));
    assert!(matches!(m.handle_node_report("X=1,Y=2"), Err(ContactMgrError::NoName)));
    assert!(matches!(m.handle_node_report("NAME=zed,X=1"), Err(ContactMgrError::Incomplete(_))));
}
