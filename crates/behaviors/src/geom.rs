//! Angle and planar geometry helpers with the exact semantics of MOOS-IvP's
//! `lib_geometry` (`AngleUtils`, `GeomUtils`).
//!
//! Conventions (behaviors.md §1, sim.md): local grid with **x east, y north**,
//! metres; headings/courses in **degrees, 0 = north, clockwise**. A vehicle
//! with heading `h` and speed `v` moves with velocity `(v·sin h, v·cos h)`.
//!
//! Every function here reproduces the branch structure of the original
//! (special cases for axis-aligned angles, `while` loops for the wrapping,
//! clamping rules), so that integer-degree boundaries and exact zeros come
//! out bit-identical to MOOS-IvP.

use std::f64::consts::PI;

/// Maps an angle in degrees to `[0, 360)` by repeated ±360 (MOOS `angle360`).
///
/// Non-finite input is returned unchanged (the original would loop forever
/// on ±inf; deliberate deviation: we never hang).
pub fn angle360(mut deg: f64) -> f64 {
    if !deg.is_finite() {
        // Deviation from MOOS-IvP: `angle360(inf)` never terminates there.
        return deg;
    }
    if !(0.0..360.0).contains(&deg) {
        // Large magnitudes: reduce first so the loops stay short; for
        // |deg| < 2^52·360 the subtraction sequence below is what the
        // original computes for ordinary (small) inputs.
        if deg.abs() > 1.0e6 {
            deg %= 360.0;
        }
        while deg >= 360.0 {
            deg -= 360.0;
        }
        while deg < 0.0 {
            deg += 360.0;
        }
    }
    deg
}

/// Maps an angle in degrees to `(-180, 180]` by repeated ±360 (MOOS `angle180`).
///
/// Non-finite input is returned unchanged (deviation: the original hangs).
pub fn angle180(mut deg: f64) -> f64 {
    if !deg.is_finite() {
        // Deviation from MOOS-IvP: `angle180(inf)` never terminates there.
        return deg;
    }
    if deg.abs() > 1.0e6 {
        deg %= 360.0;
    }
    while deg > 180.0 {
        deg -= 360.0;
    }
    while deg <= -180.0 {
        deg += 360.0;
    }
    deg
}

/// Degrees to radians, `(deg / 180) · π` (MOOS `degToRadians`, `M_PI` of `<cmath>`).
#[inline]
pub fn deg_to_rad(deg: f64) -> f64 {
    (deg / 180.0) * PI
}

/// Radians to degrees, `(rad / π) · 180` (MOOS `radToDegrees`).
#[inline]
pub fn rad_to_deg(rad: f64) -> f64 {
    (rad / PI) * 180.0
}

/// Wraps a radian value once into `[-π, π]` (MOOS `radAngleWrap`: a single ±2π step).
pub fn rad_angle_wrap(rad: f64) -> f64 {
    if (-PI..=PI).contains(&rad) {
        rad
    } else if rad > PI {
        rad - 2.0 * PI
    } else {
        rad + 2.0 * PI
    }
}

/// Compass heading (degrees, clockwise from north) to a mathematical angle in
/// radians (counter-clockwise from east), wrapped by [`rad_angle_wrap`]
/// (MOOS `headingToRadians`).
pub fn heading_to_radians(deg: f64) -> f64 {
    rad_angle_wrap((90.0 - deg) * PI / 180.0)
}

/// Mathematical angle in radians (counter-clockwise from east) to a compass
/// heading in `[0, 360)` (MOOS `radToHeading`).
pub fn rad_to_heading(rad: f64) -> f64 {
    angle360(90.0 - (rad / PI) * 180.0)
}

/// Compass bearing from point a to point b in `[0, 360)` (MOOS `relAng`).
///
/// Identical points give 0. Exactly vertical / horizontal offsets return
/// exactly 0, 90, 180 or 270; otherwise `atan(|dy|/|dx|)` in degrees placed
/// in the right quadrant.
pub fn rel_ang(xa: f64, ya: f64, xb: f64, yb: f64) -> f64 {
    if xa == xb && ya == yb {
        return 0.0;
    }
    let mut w = 0.0;
    let mut sop = 0.0;
    if xa < xb {
        if ya == yb {
            return 90.0;
        }
        w = 90.0;
    }
    if xa > xb {
        if ya == yb {
            return 270.0;
        }
        w = 270.0;
    }
    if ya < yb {
        if xa == xb {
            return 0.0;
        }
        sop = if xb > xa { -1.0 } else { 1.0 };
    }
    if yb < ya {
        if xa == xb {
            return 180.0;
        }
        sop = if xb > xa { 1.0 } else { -1.0 };
    }
    let ydiff = (yb - ya).abs();
    let xdiff = (xb - xa).abs();
    let aval_deg = rad_to_deg((ydiff / xdiff).atan());
    angle360(aval_deg * sop + w)
}

/// Relative bearing of point `(cnx, cny)` seen from `(osx, osy)` with heading
/// `osh`: `angle360(relAng(os→cn) − osh)`, in `[0, 360)` (MOOS `relBearing`).
pub fn rel_bearing(osx: f64, osy: f64, osh: f64, cnx: f64, cny: f64) -> f64 {
    angle360(rel_ang(osx, osy, cnx, cny) - osh)
}

/// Absolute relative bearing `|angle180(relBearing)|` in `[0, 180]` (MOOS `absRelBearing`).
pub fn abs_rel_bearing(osx: f64, osy: f64, osh: f64, cnx: f64, cny: f64) -> f64 {
    angle180(rel_bearing(osx, osy, osh, cnx, cny)).abs()
}

/// Sum of both absolute relative bearings, in `[0, 360]` (MOOS `totAbsRelBearing`).
pub fn tot_abs_rel_bearing(osx: f64, osy: f64, osh: f64, cnx: f64, cny: f64, cnh: f64) -> f64 {
    abs_rel_bearing(osx, osy, osh, cnx, cny) + abs_rel_bearing(cnx, cny, cnh, osx, osy)
}

/// Speed of a vehicle (heading `osh`, speed `osv`) in the direction `heading`
/// (MOOS `speedInHeading`): `osv·cos(osh − heading)` with exact results for
/// deltas of 0°, 90° and 180° and for zero speed.
pub fn speed_in_heading(osh: f64, osv: f64, heading: f64) -> f64 {
    if osv == 0.0 {
        return 0.0;
    }
    let delta = angle180(osh - heading).abs();
    if delta == 0.0 {
        return osv;
    }
    if delta == 180.0 {
        return -osv;
    }
    if delta == 90.0 {
        return 0.0;
    }
    deg_to_rad(delta).cos() * osv
}

/// Unsigned difference of two angles in `[0, 180]` (MOOS `angleDiff`).
pub fn angle_diff(a1: f64, a2: f64) -> f64 {
    let a1 = angle360(a1);
    let a2 = angle360(a2);
    let mut diff = if a2 > a1 { a2 - a1 } else { a1 - a2 };
    if diff >= 180.0 {
        diff = 360.0 - diff;
    }
    diff
}

/// Difference between two aspect (undirected line) angles in `[0, 90]` (MOOS `aspectDiff`).
pub fn aspect_diff(a1: f64, a2: f64) -> f64 {
    let d1 = angle_diff(a1, a2);
    let d2 = angle_diff(a1, a2 + 180.0);
    if d1 < d2 {
        d1
    } else {
        d2
    }
}

/// True if `q` lies in the (shorter) angular range spanned by `a` and `b`
/// (MOOS `containsAngle`; a 180° span contains everything).
pub fn contains_angle(a: f64, b: f64, q: f64) -> bool {
    let mut a = angle360(a);
    let mut b = angle360(b);
    if a == b {
        return q == b;
    }
    if (b - a).abs() == 180.0 {
        return true;
    }
    if a > b {
        std::mem::swap(&mut a, &mut b);
    }
    if b - a > 180.0 {
        q >= b || q <= a
    } else {
        q >= a && q <= b
    }
}

/// Interior angle (degrees) at point 1 of the triangle (1, 2, 3), by the law
/// of cosines; 0 for a degenerate triangle (MOOS `angleFromThreePoints`).
pub fn angle_from_three_points(x1: f64, y1: f64, x2: f64, y2: f64, x3: f64, y3: f64) -> f64 {
    let a = (x2 - x3).hypot(y2 - y3);
    let b = (x1 - x3).hypot(y1 - y3);
    let c = (x1 - x2).hypot(y1 - y2);
    let num = b * b + c * c - a * a;
    let den = 2.0 * b * c;
    if den == 0.0 {
        return 0.0;
    }
    ((num / den).acos() / PI) * 180.0
}

/// True if point 2 lies to the left of the directed line 0 → 1, i.e. the
/// path 0 → 1 → 2 turns left: the cross product `(p2 − p0) × (p1 − p0)` is
/// negative (MOOS `threePointTurnLeft`).
pub fn three_point_turn_left(x0: f64, y0: f64, x1: f64, y1: f64, x2: f64, y2: f64) -> bool {
    let ax = x2 - x0;
    let ay = y2 - y0;
    let bx = x1 - x0;
    let by = y1 - y0;
    (ax * by) - (bx * ay) < 0.0
}

/// True if reaching `hdg` from `osh` is a port (counter-clockwise) turn:
/// false iff `0 < (hdg − osh) mod 360 < 180` (behaviors.md §1). `port_turn(h, h)`
/// is true and a 180° turn counts as port.
pub fn port_turn(osh: f64, hdg: f64) -> bool {
    let d = angle360(hdg - osh);
    !(d > 0.0 && d < 180.0)
}

/// True if going from heading `old` to `new` is a clockwise turn of less
/// than 180°: `0 < (new − old) mod 360 < 180` (behaviors.md §2.4).
pub fn turns_right(old: f64, new: f64) -> bool {
    let d = angle360(new - old);
    d > 0.0 && d < 180.0
}

/// True if going from heading `old` to `new` is a counter-clockwise turn:
/// `(new − old) mod 360 > 180` (behaviors.md §2.4).
pub fn turns_left(old: f64, new: f64) -> bool {
    angle360(new - old) > 180.0
}

/// Euclidean distance between two points (MOOS `distPointToPoint`, `hypot`).
#[inline]
pub fn dist_point_to_point(x1: f64, y1: f64, x2: f64, y2: f64) -> f64 {
    (x1 - x2).hypot(y1 - y2)
}

/// The point at distance `dist` from `(cx, cy)` in compass direction `deg`
/// (MOOS `projectPoint`): `(cx + d·sin h, cy + d·cos h)`, with exact results
/// for 0, 90, 180 and 270 degrees. The heading is first reduced by [`angle360`].
pub fn project_point(deg: f64, dist: f64, cx: f64, cy: f64) -> (f64, f64) {
    let deg = if !(0.0..360.0).contains(&deg) { angle360(deg) } else { deg };
    if deg == 0.0 {
        (cx, cy + dist)
    } else if deg == 90.0 {
        (cx + dist, cy)
    } else if deg == 180.0 {
        (cx, cy - dist)
    } else if deg == 270.0 {
        (cx - dist, cy)
    } else {
        let r = deg_to_rad(deg);
        (cx + r.sin() * dist, cy + r.cos() * dist)
    }
}

/// Velocity components `(vx, vy)` (east, north) of a vehicle with compass
/// heading `heading` (degrees) and speed `speed`: `(v·sin h, v·cos h)`.
#[inline]
pub fn heading_speed_to_velocity(heading: f64, speed: f64) -> (f64, f64) {
    let r = deg_to_rad(heading);
    (speed * r.sin(), speed * r.cos())
}

/// Compass heading `[0, 360)` and speed of a velocity `(vx, vy)`; the heading
/// is `relAng((0,0) → (vx, vy))`, so a zero velocity gives heading 0.
pub fn velocity_to_heading_speed(vx: f64, vy: f64) -> (f64, f64) {
    (rel_ang(0.0, 0.0, vx, vy), vx.hypot(vy))
}

/// Point on segment (x1,y1)–(x2,y2) closest to `(qx, qy)` (MOOS
/// `perpSegIntPt`, including its near-vertical / near-horizontal (1e-7)
/// special cases and the per-axis clamping of the general case).
pub fn perp_seg_int_pt(x1: f64, y1: f64, x2: f64, y2: f64, qx: f64, qy: f64) -> (f64, f64) {
    let dx = if x1 < x2 { x2 - x1 } else { x1 - x2 };
    let dy = if y1 < y2 { y2 - y1 } else { y1 - y2 };
    if dx < 0.0000001 {
        let ry = if y2 > y1 {
            if qy > y2 {
                y2
            } else if qy < y1 {
                y1
            } else {
                qy
            }
        } else if qy > y1 {
            y1
        } else if qy < y2 {
            y2
        } else {
            qy
        };
        return (x1, ry);
    }
    if dy < 0.0000001 {
        let rx = if x2 > x1 {
            if qx > x2 {
                x2
            } else if qx < x1 {
                x1
            } else {
                qx
            }
        } else if qx > x1 {
            x1
        } else if qx < x2 {
            x2
        } else {
            qx
        };
        return (rx, y1);
    }
    let seg_m = (y2 - y1) / (x2 - x1);
    let seg_b = y1 - seg_m * x1;
    let oth_m = -1.0 / seg_m;
    let oth_b = qy - oth_m * qx;
    let mut ix = (oth_b - seg_b) / (seg_m - oth_m);
    let mut iy = oth_m * ix + oth_b;
    if x2 > x1 {
        if ix < x1 {
            ix = x1;
        }
        if ix > x2 {
            ix = x2;
        }
    } else {
        if ix < x2 {
            ix = x2;
        }
        if ix > x1 {
            ix = x1;
        }
    }
    if y2 > y1 {
        if iy < y1 {
            iy = y1;
        }
        if iy > y2 {
            iy = y2;
        }
    } else {
        if iy < y2 {
            iy = y2;
        }
        if iy > y1 {
            iy = y1;
        }
    }
    (ix, iy)
}

/// Foot of the perpendicular from `(qx, qy)` onto the infinite line through
/// (x1,y1),(x2,y2) (MOOS `perpLineIntPt`, with its 1e-4 axis special cases).
pub fn perp_line_int_pt(x1: f64, y1: f64, x2: f64, y2: f64, qx: f64, qy: f64) -> (f64, f64) {
    if (x1 - x2).abs() < 0.0001 {
        return (x1, qy);
    }
    if (y1 - y2).abs() < 0.0001 {
        return (qx, y1);
    }
    let seg_m = (y2 - y1) / (x2 - x1);
    let seg_b = y1 - seg_m * x1;
    let oth_m = -1.0 / seg_m;
    let oth_b = qy - oth_m * qx;
    let rx = (oth_b - seg_b) / (seg_m - oth_m);
    (rx, oth_m * rx + oth_b)
}

/// Distance from `(px, py)` to the segment (x1,y1)–(x2,y2) (MOOS `distPointToSeg`).
pub fn dist_point_to_seg(x1: f64, y1: f64, x2: f64, y2: f64, px: f64, py: f64) -> f64 {
    let (ix, iy) = perp_seg_int_pt(x1, y1, x2, y2, px, py);
    dist_point_to_point(px, py, ix, iy)
}

/// Signed turn angle at vertex 2 of the path 1 → 2 → 3, in `(-180, 180]`,
/// positive = clockwise (MOOS `segmentAngle`); 0 if a leg is degenerate.
pub fn segment_angle(x1: f64, y1: f64, x2: f64, y2: f64, x3: f64, y3: f64) -> f64 {
    if (x1 == x2 && y1 == y2) || (x2 == x3 && y2 == y3) {
        return 0.0;
    }
    let mut a1 = rel_ang(x1, y1, x2, y2);
    if a1 > 180.0 {
        a1 -= 360.0;
    }
    let mut a2 = rel_ang(x2, y2, x3, y3);
    if a2 > 180.0 {
        a2 -= 360.0;
    }
    let mut r = a2 - a1;
    if r > 180.0 {
        r -= 360.0;
    }
    if r <= -180.0 {
        r += 360.0;
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wraps() {
        assert_eq!(angle360(360.0), 0.0);
        assert_eq!(angle360(-90.0), 270.0);
        assert_eq!(angle360(725.0), 5.0);
        assert_eq!(angle180(180.0), 180.0);
        assert_eq!(angle180(-180.0), 180.0);
        assert_eq!(angle180(190.0), -170.0);
        assert!(angle360(f64::INFINITY).is_infinite());
    }

    #[test]
    fn rel_ang_axes_and_quadrants() {
        assert_eq!(rel_ang(0.0, 0.0, 0.0, 0.0), 0.0);
        assert_eq!(rel_ang(0.0, 0.0, 0.0, 5.0), 0.0);
        assert_eq!(rel_ang(0.0, 0.0, 5.0, 0.0), 90.0);
        assert_eq!(rel_ang(0.0, 0.0, 0.0, -5.0), 180.0);
        assert_eq!(rel_ang(0.0, 0.0, -5.0, 0.0), 270.0);
        assert!((rel_ang(0.0, 0.0, 1.0, 1.0) - 45.0).abs() < 1e-12);
        assert!((rel_ang(0.0, 0.0, 1.0, -1.0) - 135.0).abs() < 1e-12);
        assert!((rel_ang(0.0, 0.0, -1.0, -1.0) - 225.0).abs() < 1e-12);
        assert!((rel_ang(0.0, 0.0, -1.0, 1.0) - 315.0).abs() < 1e-12);
        // Worked example of behaviors.md §2.
        assert!((rel_ang(0.0, 0.0, 2.0, 18.0) - 6.3402).abs() < 1e-4);
    }

    #[test]
    fn turns_and_projection() {
        assert!(port_turn(10.0, 10.0));
        assert!(port_turn(0.0, 180.0));
        assert!(!port_turn(0.0, 179.0));
        assert!(turns_right(350.0, 10.0));
        assert!(turns_left(10.0, 350.0));
        assert_eq!(project_point(90.0, 3.0, 1.0, 1.0), (4.0, 1.0));
        assert_eq!(project_point(-90.0, 3.0, 1.0, 1.0), (-2.0, 1.0));
        let (x, y) = project_point(45.0, 2f64.sqrt(), 0.0, 0.0);
        assert!((x - 1.0).abs() < 1e-12 && (y - 1.0).abs() < 1e-12);
        assert_eq!(speed_in_heading(0.0, 2.0, 90.0), 0.0);
        assert_eq!(speed_in_heading(0.0, 2.0, 180.0), -2.0);
        assert_eq!(dist_point_to_seg(0.0, 0.0, 10.0, 0.0, 5.0, 3.0), 3.0);
        assert_eq!(dist_point_to_seg(0.0, 0.0, 10.0, 0.0, 13.0, 4.0), 5.0);
    }
}
