//! Op-region geometry against moos-ivp/golden/opregion_geometry_example.txt:
//! the pav90 core polygon buffered by 2 m and 15 m (15° corner arcs), point
//! containment, distance to the polygon and the per-course ray range cache.

mod core_common;

use behaviors::polygon::{Polygon, RangeCache, TurnCommitment};
use core_common::{close_printed, read_golden};

/// The core polygon the golden was generated with. Its printed bounding-box
/// centre (11.5050, -62.7900) and the buffer vertices show that the harness
/// used the pav90 vertices rounded to two decimals (mmocic.md §8.3 lists
/// 60,10 : -75.5402,-54.2561 : -36.9866,-135.58 : 98.5536,-71.3241).
const CORE: &str = "pts={60,10:-75.54,-54.26:-36.99,-135.58:98.55,-71.32}";

fn after<'a>(s: &'a str, key: &str) -> &'a str {
    let i = s.find(key).unwrap_or_else(|| panic!("{key} missing in {s:?}")) + key.len();
    let r = &s[i..];
    let e = r.find(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-')).unwrap_or(r.len());
    &r[..e]
}

#[test]
fn opregion_geometry_golden() {
    let text = read_golden("moos-ivp/golden/opregion_geometry_example.txt");
    let lines: Vec<&str> = text.lines().collect();
    let core = Polygon::parse(CORE).expect("core");
    // Header: convexity, orientation, centre.
    let h = lines[0];
    assert!(h.contains("convex=1") && core.is_convex());
    assert_eq!(h.contains("clockwise=1"), core.is_clockwise());
    let (cx, cy) = core.center();
    let cen = &h[h.find("centroid=(").expect("centroid") + 10..];
    let (gx, gy) = cen.trim_end_matches(')').split_once(',').expect("x,y");
    assert!(close_printed(cx, gx.parse().expect("x"), 4), "cx {cx}");
    assert!(close_printed(cy, gy.parse().expect("y"), 4), "cy {cy}");

    let mut checked_buffers = 0;
    let mut save: Option<Polygon> = None;
    for (i, l) in lines.iter().enumerate() {
        if let Some(rest) = l.strip_prefix("buffer ") {
            let d: f64 = after(rest, "").parse().expect("dist");
            let n: usize = after(rest, "nverts=").parse().expect("nverts");
            let verts: Vec<(f64, f64)> = lines[i + 1]
                .trim()
                .split(':')
                .map(|p| {
                    let (x, y) = p.split_once(',').expect("x,y");
                    (x.parse().expect("x"), y.parse().expect("y"))
                })
                .collect();
            assert_eq!(verts.len(), n);
            let b = core.buffered(d, 15.0).expect("convex core");
            assert!(b.is_convex(), "buffer {d} convex");
            assert_eq!(b.size(), n, "buffer {d}: vertex count");
            for (k, ((x, y), (wx, wy))) in b.vertices().iter().zip(&verts).enumerate() {
                assert!(
                    close_printed(*x, *wx, 3) && close_printed(*y, *wy, 3),
                    "buffer {d} vertex {k}: ({x:.4},{y:.4}) vs ({wx},{wy})"
                );
            }
            if d == 2.0 {
                save = Some(b);
            }
            checked_buffers += 1;
        }
    }
    assert_eq!(checked_buffers, 2);
    let save = save.expect("save polygon (buffer 2)");

    // "contains core(70,10)=0 save=0; dist_to_poly(save)=7.0361 ray@osh=-1.0000"
    let l = lines.iter().find(|l| l.starts_with("contains core(")).expect("contains line");
    let (ox, oy) = (
        after(l, "core(").parse::<f64>().expect("x"),
        after(l, "core(70,").parse::<f64>().expect("y"),
    );
    assert_eq!(core.contains(ox, oy), after(l, ")=") == "1");
    assert_eq!(save.contains(ox, oy), after(l, "save=") == "1");
    let raw = after(l, "dist_to_poly(save)=");
    assert!(close_printed(save.dist_to_point(ox, oy), raw.parse().expect("d"), 4), "dist_to_poly");

    // Range cache from (70,10) toward the save polygon.
    let rc = RangeCache::new(&save, ox, oy);
    let l = lines.iter().find(|l| l.starts_with("closest=")).expect("closest line");
    assert!(
        close_printed(rc.min_dist, after(l, "closest=").parse().expect("c"), 4),
        "closest {}",
        rc.min_dist
    );
    assert!(
        close_printed(rc.max_dist, after(l, "farthest=").parse().expect("f"), 4),
        "farthest {}",
        rc.max_dist
    );
    let hits: Vec<usize> = rc.hitting().collect();
    assert_eq!(hits.first().copied(), Some(after(l, "first=").parse().expect("first")));
    assert_eq!(hits.last().copied(), Some(after(l, "last=").parse().expect("last")));
    let l = lines.iter().find(|l| l.starts_with("norm range vals:")).expect("norm line");
    let mut n = 0;
    for tok in l["norm range vals:".len()..].split_whitespace() {
        // 180:86.240(d=16.426)
        let (h, rest) = tok.split_once(':').expect("h:v");
        let h: usize = h.parse().expect("h");
        let v = &rest[..rest.find('(').expect("(")];
        let d = after(rest, "d=");
        assert!(close_printed(rc.norm[h], v.parse().expect("v"), 3), "norm[{h}] {}", rc.norm[h]);
        assert!(close_printed(rc.dist[h], d.parse().expect("d"), 3), "dist[{h}] {}", rc.dist[h]);
        n += 1;
    }
    assert_eq!(n, 10);

    // Turn commitment: heading 45 (driving out NE) misses the polygon; the
    // closest hitting course is 160 (a starboard turn of 115 deg).
    assert_eq!(save.dist_along_ray(ox, oy, 45.0), -1.0);
    let c = rc.update_commitment(&save, ox, oy, 45.0, TurnCommitment::None);
    assert_eq!(c, TurnCommitment::Right);
    let v = rc.course_values(45.0, c);
    assert_eq!(v[250], 0.0, "port turn from 45 masked");
    assert!(rc.norm[250] > 0.0);
    assert_eq!(v[200], rc.norm[200], "starboard turn from 45 kept");
    assert_eq!(rc.update_commitment(&save, ox, oy, 200.0, c), TurnCommitment::None);
}
