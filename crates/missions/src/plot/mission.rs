//! The trajectory map of one in-process mission (`mmocic run --plot`): the op region, every
//! vehicle's track (rescue vehicles in colour, disruptive agents in dark dashed lines), each
//! rescued swimmer in the colour of the vehicle that rescued it, the swimmers left, and a
//! marker at every close encounter (< 8 m) and near miss (< 4 m) where the two closest
//! vehicles were at that moment. The title gives the rescues and the time to rescue all.

use super::{Chart, Color, Marker, Style};
use crate::runner::{MissionResult, Trajectory};

/// Rescue vehicles' colours: the categorical palette without its red (near misses, swimmers
/// left) and gray (the region).
const RESCUE: [usize; 8] = [0, 1, 2, 4, 5, 6, 8, 9];

/// Disruptive agents' colours: dark, drawn dashed.
const DISRUPTIVE: [Color; 8] = [
    Color::rgb(0, 0, 0),
    Color::rgb(95, 95, 95),
    Color::rgb(55, 55, 120),
    Color::rgb(120, 50, 50),
    Color::rgb(40, 100, 40),
    Color::rgb(120, 95, 30),
    Color::rgb(85, 40, 115),
    Color::rgb(30, 100, 110),
];

/// Close-encounter marker colour.
pub const CLOSE_ENCOUNTER: Color = Color::rgb(200, 0, 200);
/// Near-miss marker colour.
pub const NEAR_MISS: Color = Color::rgb(214, 39, 40);

/// Colour of each trajectory, in order: rescue vehicles from [`RESCUE`], disruptive agents
/// from [`DISRUPTIVE`].
pub fn vehicle_colors(trajectories: &[Trajectory]) -> Vec<Color> {
    let (mut r, mut d) = (0, 0);
    trajectories
        .iter()
        .map(|t| {
            if t.rescue {
                r += 1;
                Color::palette(RESCUE[(r - 1) % RESCUE.len()])
            } else {
                d += 1;
                DISRUPTIVE[(d - 1) % DISRUPTIVE.len()]
            }
        })
        .collect()
}

/// Position of a trajectory at time `t` (the last sample at or before it).
fn at(t: &Trajectory, time: f64) -> Option<(f64, f64)> {
    let i = t.points.partition_point(|p| p.0 <= time);
    t.points.get(i.saturating_sub(1)).map(|&(_, x, y)| (x, y))
}

/// Where an encounter at `time` happened: the midpoint of the two closest vehicles then.
pub fn encounter_place(trajectories: &[Trajectory], time: f64) -> Option<(f64, f64)> {
    let pos: Vec<(f64, f64)> = trajectories.iter().filter_map(|t| at(t, time)).collect();
    let mut best: Option<(f64, (f64, f64))> = None;
    for i in 0..pos.len() {
        for j in i + 1..pos.len() {
            let (a, b) = (pos[i], pos[j]);
            let d = (a.0 - b.0).hypot(a.1 - b.1);
            if best.is_none_or(|(bd, _)| d < bd) {
                best = Some((d, ((a.0 + b.0) / 2.0, (a.1 + b.1) / 2.0)));
            }
        }
    }
    best.map(|(_, p)| p)
}

/// The map of mission `r` of scenario `name` in `region`.
pub fn mission_map(name: &str, region: &[(f64, f64)], r: &MissionResult) -> Chart {
    let n = r.swimmers.len();
    let when = match r.time_to_rescue_all {
        Some(t) => format!("all rescued at {t:.0} s"),
        None => format!("{}/{n} rescued in {:.0} s", r.rescued, r.duration),
    };
    // Short enough for the title's full size; the encounters are marked on the map.
    let misses = match r.near_misses {
        1 => "1 near miss".to_string(),
        k => format!("{k} near misses"),
    };
    let title = format!("{name} seed {}: {when}, {misses}", r.seed);
    let mut map = Chart::new(title);
    map.x_label("x (m)").y_label("y (m)").equal_aspect(true);
    map.polygon(
        region,
        Style::new(Color::GRAY).fill(Color::rgba(128, 128, 128, 30)).label("op region"),
    );
    let colors = vehicle_colors(&r.trajectories);
    for (t, &color) in r.trajectories.iter().zip(&colors) {
        let pts: Vec<(f64, f64)> = t.points.iter().map(|&(_, x, y)| (x, y)).collect();
        let style = if t.rescue {
            Style::new(color).width(1.5).label(t.name.clone())
        } else {
            Style::new(color).width(1.2).dashed().label(format!("{} (disruptive)", t.name))
        };
        map.line(&pts, style);
        if let Some(first) = pts.first() {
            let m = if t.rescue { Marker::Square } else { Marker::Diamond };
            map.scatter(&[*first], Style::new(color).marker(m).size(6.0));
        }
    }
    let finder = |i: usize| {
        let f = r.swimmer_rescuer.get(i)?;
        r.trajectories.iter().position(|t| &t.name == f)
    };
    let mut first_rescued = true;
    let mut first_left = true;
    for (i, (&p, &ok)) in r.swimmers.iter().zip(&r.swimmer_rescued).enumerate() {
        if ok {
            let c = finder(i).map_or(Color::GREEN, |k| colors[k]);
            let mut st = Style::new(Color::BLACK).width(0.8).fill(c.with_alpha(200));
            if std::mem::take(&mut first_rescued) {
                st = st.label("rescued (by colour)");
            }
            map.circle(p, 1.5, st);
        } else {
            let mut st = Style::new(NEAR_MISS).marker(Marker::Cross).size(8.0);
            if std::mem::take(&mut first_left) {
                st = st.label("swimmer not rescued");
            }
            map.scatter(&[p], st);
        }
    }
    let places = |times: &[f64]| -> Vec<(f64, f64)> {
        times.iter().filter_map(|&t| encounter_place(&r.trajectories, t)).collect()
    };
    let close = places(&r.close_encounter_times);
    if !close.is_empty() {
        map.scatter(
            &close,
            Style::new(CLOSE_ENCOUNTER)
                .marker(Marker::Triangle)
                .size(9.0)
                .label("close encounter (< 8 m)"),
        );
    }
    let near = places(&r.near_miss_times);
    if !near.is_empty() {
        map.scatter(
            &near,
            Style::new(NEAR_MISS).marker(Marker::Diamond).size(11.0).label("near miss (< 4 m)"),
        );
    }
    map
}
