//! BHV_OpRegionV24 state logic against moos-ivp/golden/opregion_trace.txt:
//! start inside at (50,0), drive NE (45 deg, 1.2 m/s), 4 Hz helm. The rows
//! give state_ok (halt rule) and whether a recovery function is produced
//! (outside the save polygon after having been inside, halt rule ok).

mod core_common;

use behaviors::geom::project_point;
use behaviors::opregion::{HaltPolyMonitor, OpRegionPolys, SavePolyTracker};
use behaviors::polygon::Polygon;
use core_common::{close_printed, read_golden};

/// Same core as the geometry golden (pav90 rounded to 2 decimals).
const CORE: &str = "pts={60,10:-75.54,-54.26:-36.99,-135.58:98.55,-71.32}";

#[test]
fn opregion_trace_golden() {
    let text = read_golden("moos-ivp/golden/opregion_trace.txt");
    let rows: Vec<&str> = text.lines().filter(|l| l.trim_start().starts_with("t=")).collect();
    assert!(rows.len() >= 30);
    let polys =
        OpRegionPolys::from_core(Polygon::parse(CORE).expect("core"), 2.0, 15.0).expect("polys");
    let mut halt = HaltPolyMonitor::default();
    let mut save = SavePolyTracker::default();
    let mut ri = 0;
    let mut first_fn: Option<f64> = None;
    let mut first_breach: Option<f64> = None;
    for k in 0..=(30 * 4) {
        let t = k as f64 * 0.25;
        let (x, y) = project_point(45.0, 1.2 * t, 50.0, 0.0);
        let ok = halt.verify(polys.in_halt(x, y), t);
        let ipf = ok && save.update(polys.in_save(x, y)).builds_function();
        if ipf && first_fn.is_none() {
            first_fn = Some(t);
        }
        if !ok && first_breach.is_none() {
            first_breach = Some(t);
        }
        let row = rows[ri];
        let rt: f64 =
            row.trim_start()[2..].split_whitespace().next().expect("t").parse().expect("t");
        if (rt - t).abs() < 1e-9 {
            let pos = &row[row.find("pos=(").expect("pos") + 5..];
            let (px, py) = pos[..pos.find(')').expect(")")].split_once(',').expect("x,y");
            assert!(close_printed(x, px.parse().expect("x"), 2), "t={t} x={x}");
            assert!(close_printed(y, py.parse().expect("y"), 2), "t={t} y={y}");
            assert_eq!(row.contains("state_ok=1"), ok, "t={t}: state_ok");
            assert_eq!(row.contains("ipf=yes"), ipf, "t={t}: ipf");
            ri += 1;
            if ri == rows.len() {
                break;
            }
        }
    }
    assert_eq!(ri, rows.len(), "all rows checked");
    // Leaves the 2 m save polygon between t=13 and t=14, breaches 0.5 s
    // after leaving the 15 m halt polygon, between t=24 and t=25.
    let f = first_fn.expect("recovery function");
    assert!(f > 13.0 && f <= 14.0, "first function at {f}");
    let b = first_breach.expect("breach");
    assert!(b > 24.0 && b <= 25.0, "breach at {b}");
}
