//! SVG output of `missions::plot`: well-formed (balanced tags, quoted attributes, escaped
//! text), carries the labels, and never prints non-finite numbers.

use missions::plot::{Anchor, Chart, Color, Figure, LegendPos, Marker, Style};

/// Checks tag balance and that character data has no raw `<` / stray `&`; returns the
/// element names in document order.
fn check_well_formed(svg: &str) -> Result<Vec<String>, String> {
    let mut stack: Vec<String> = Vec::new();
    let mut names = Vec::new();
    let mut rest = svg;
    let mut seen_root = false;
    while let Some(lt) = rest.find('<') {
        check_text(&rest[..lt])?;
        let after = &rest[lt..];
        let gt = after.find('>').ok_or("unterminated tag")?;
        let tag = &after[1..gt];
        rest = &after[gt + 1..];
        if tag.starts_with('?') {
            if !tag.ends_with('?') {
                return Err(format!("bad processing instruction <{tag}>"));
            }
            continue;
        }
        if tag.matches('"').count() % 2 != 0 {
            return Err(format!("unbalanced quotes in <{tag}>"));
        }
        if let Some(name) = tag.strip_prefix('/') {
            match stack.pop() {
                Some(open) if open == name => {}
                other => return Err(format!("</{name}> closes {other:?}")),
            }
            continue;
        }
        let name: String = tag.chars().take_while(|c| c.is_ascii_alphanumeric()).collect();
        if name.is_empty() {
            return Err(format!("bad tag <{tag}>"));
        }
        if stack.is_empty() {
            if seen_root {
                return Err("more than one root element".into());
            }
            seen_root = true;
        }
        names.push(name.clone());
        if !tag.ends_with('/') {
            stack.push(name);
        }
    }
    check_text(rest)?;
    if !stack.is_empty() {
        return Err(format!("unclosed {stack:?}"));
    }
    if !seen_root {
        return Err("no root".into());
    }
    Ok(names)
}

fn check_text(t: &str) -> Result<(), String> {
    let mut s = t;
    while let Some(i) = s.find('&') {
        let ent = &s[i..];
        if !["&amp;", "&lt;", "&gt;", "&quot;", "&apos;"].iter().any(|e| ent.starts_with(e)) {
            return Err(format!("unescaped & in {t:?}"));
        }
        s = &s[i + 1..];
    }
    Ok(())
}

fn curve() -> Chart {
    let xs: Vec<f64> = (0..20).map(f64::from).collect();
    let m: Vec<f64> = xs.iter().map(|x| x * 2.0).collect();
    let e = vec![1.0; 20];
    let mut c = Chart::new("Training curve");
    c.x_label("generation").y_label("G");
    c.line_band(&xs, &m, &e, Style::new(Color::palette(0)).label("best team")).unwrap();
    c.hline(10.0, Style::new(Color::BLACK).dashed().label("baseline"));
    c
}

#[test]
fn svg_is_well_formed_and_labelled() {
    let svg = curve().to_svg().unwrap();
    let names = check_well_formed(&svg).unwrap();
    assert_eq!(names[0], "svg");
    assert!(svg.contains(r#"width="900" height="600""#));
    for text in [
        ">Training curve<",
        ">generation<",
        ">G<",
        ">best team<",
        ">baseline<",
        ">0<",
        ">10<",
        ">20<",
    ] {
        assert!(svg.contains(text), "missing {text}");
    }
    // Band, line, dashed baseline, clip path.
    assert!(svg.contains("fill-opacity"));
    assert!(svg.contains("stroke-dasharray"));
    assert!(svg.contains("clip-path=\"url(#clip1)\""));
    // The y label is rotated.
    assert!(svg.contains("rotate(-90"));
}

#[test]
fn text_is_escaped() {
    let mut c = Chart::new("a < b & \"c\" > d");
    c.x_label("x's <unit>");
    c.scatter(&[(1.0, 2.0)], Style::new(Color::RED).label("R&D"));
    c.text((1.0, 2.0), "</svg>", Anchor::End, Style::new(Color::BLACK));
    let svg = c.to_svg().unwrap();
    check_well_formed(&svg).unwrap();
    assert!(svg.contains("a &lt; b &amp; &quot;c&quot; &gt; d"));
    assert!(svg.contains("x&apos;s &lt;unit&gt;"));
    assert!(svg.contains(">R&amp;D<"));
    assert!(svg.contains("&lt;/svg&gt;"));
    assert_eq!(svg.matches("</svg>").count(), 1);
}

#[test]
fn maps_and_figures_are_well_formed() {
    let mut map = Chart::new("map");
    map.equal_aspect(true).legend(LegendPos::TopLeft);
    map.polygon(
        &[(0.0, 0.0), (100.0, 0.0), (100.0, -50.0)],
        Style::new(Color::GRAY).fill(Color::LIGHT_GRAY).label("region"),
    );
    map.circle((50.0, -20.0), 5.0, Style::new(Color::RED).label("swimmer"));
    for m in [
        Marker::Circle,
        Marker::Square,
        Marker::Diamond,
        Marker::Triangle,
        Marker::Cross,
        Marker::Plus,
    ] {
        map.scatter(&[(10.0, -10.0)], Style::new(Color::BLUE).marker(m).label(format!("{m:?}")));
    }
    map.circle((60.0, -25.0), 5.0, Style::new(Color::RED).label("swimmer"));
    map.vline(30.0, Style::new(Color::GREEN));
    let svg = map.to_svg().unwrap();
    let names = check_well_formed(&svg).unwrap();
    assert!(names.iter().any(|n| n == "circle") && names.iter().any(|n| n == "path"));
    assert!(svg.contains(">Triangle<") && svg.contains(">region<"));
    assert_eq!(svg.matches(">swimmer<").count(), 1, "one legend entry per label");

    let mut f = Figure::new("three");
    f.push(curve()).push(map).push(Chart::new("empty"));
    let svg = f.to_svg().unwrap();
    let names = check_well_formed(&svg).unwrap();
    assert_eq!(names.iter().filter(|n| *n == "clipPath").count(), 3);
    assert!(svg.contains(">three<") && svg.contains(">empty<"));
    assert!(svg.contains(r#"width="2700""#));
}

#[test]
fn long_legend_labels_are_shortened() {
    let mut c = Chart::new("t");
    c.size(400, 300);
    let long = "a very long legend label that would squeeze the plot area to nothing at all";
    c.line(&[(0.0, 0.0), (1.0, 1.0)], Style::new(Color::RED).label(long));
    let svg = c.to_svg().unwrap();
    assert!(!svg.contains(long));
    assert!(svg.contains(">a very...<"), "{svg}");
    assert!(c.plot_area().unwrap().width > 150.0);
}

#[test]
fn empty_and_non_finite_svg_is_sensible() {
    let svg = Chart::new("").to_svg().unwrap();
    check_well_formed(&svg).unwrap();
    assert!(svg.contains(">0.0<") || svg.contains(">0<"), "empty axes still have ticks");
    let mut c = Chart::new("t");
    c.line(
        &[(f64::NAN, 0.0), (f64::INFINITY, 1.0), (0.0, f64::NEG_INFINITY)],
        Style::new(Color::RED),
    );
    c.scatter(&[(1e308, -1e308), (0.0, 0.0)], Style::new(Color::BLUE));
    let svg = c.to_svg().unwrap();
    check_well_formed(&svg).unwrap();
    let lower = svg.to_lowercase();
    assert!(!lower.contains("nan") && !lower.contains("inf"), "non-finite number in SVG");
}

/// `(x, y, text)` of every `<text>` element (its x, y attributes as written).
fn texts(svg: &str) -> Vec<(f64, f64, String)> {
    let mut out = Vec::new();
    for part in svg.split("<text ").skip(1) {
        let attr = |k: &str| -> f64 {
            let i = part.find(&format!("{k}=\"")).expect("attribute") + k.len() + 2;
            part[i..].split('"').next().unwrap().parse().unwrap()
        };
        let body = part.split_once('>').unwrap().1.split("</text>").next().unwrap();
        out.push((attr("x"), attr("y"), body.to_string()));
    }
    out
}

#[test]
fn issue_16_pareto_point_labels_do_not_overprint() {
    // Ten front points packed within a few pixels of each other, as the sweep's 300 s front.
    let mut c = Chart::new("front");
    let pts: Vec<(f64, f64)> =
        (0..10).map(|i| (0.1 * f64::from(i), 19.5 + 0.02 * f64::from(i))).collect();
    c.scatter(&pts, Style::new(Color::BLUE).size(6.0))
        .line(&[(0.0, 0.0), (40.0, 20.0)], Style::new(Color::GRAY));
    for (i, &p) in pts.iter().enumerate() {
        c.point_label(p, format!("{}0%", i), Style::new(Color::BLUE));
    }
    let svg = c.to_svg().unwrap();
    check_well_formed(&svg).unwrap();
    let labels: Vec<_> = texts(&svg).into_iter().filter(|t| t.2.ends_with('%')).collect();
    assert!(labels.len() >= 6, "most labels find a place: {labels:?}");
    // Boxes at scale 2: 12 px per character less the last gap, 14 px tall.
    for (i, a) in labels.iter().enumerate() {
        for b in &labels[i + 1..] {
            let (wa, wb) = (12.0 * a.2.len() as f64 - 2.0, 12.0 * b.2.len() as f64 - 2.0);
            let apart = a.0 + wa <= b.0 || b.0 + wb <= a.0 || (a.1 - b.1).abs() >= 14.0;
            assert!(apart, "labels overprint: {a:?} {b:?}");
        }
    }
}

#[test]
fn issue_16_generation_ticks_are_integers() {
    // Three generations: without integer ticks the axis reads 0.0, 0.5, 1.0, ...
    let mut c = Chart::new("Training curve");
    c.line(&[(0.0, 0.0), (1.0, 100.0), (2.0, 50.0)], Style::new(Color::BLUE)).integer_x(true);
    let svg = c.to_svg().unwrap();
    let ticks: Vec<String> =
        texts(&svg).into_iter().map(|t| t.2).filter(|t| t.parse::<f64>().is_ok()).collect();
    assert!(ticks.iter().any(|t| t == "1") && ticks.iter().any(|t| t == "2"), "{ticks:?}");
    assert!(ticks.iter().all(|t| !t.contains('.')), "fractional ticks: {ticks:?}");
}

#[test]
fn issue_16_mission_map_marks_encounters_rescuers_and_disruptive_agents() {
    use missions::plot::mission::{encounter_place, mission_map, vehicle_colors};
    use missions::runner::{MissionResult, TerminationCause, Trajectory};
    let track = |name: &str, rescue: bool, f: &dyn Fn(f64) -> (f64, f64)| Trajectory {
        name: name.into(),
        rescue,
        points: (0..=40).map(|i| f64::from(i) * 0.5).map(|t| (t, f(t).0, f(t).1)).collect(),
    };
    // abe1 east along y = 0, adv1 west along y = 3: closest (3 m) at t = 10 s near x = 10.
    let trajectories =
        vec![track("abe1", true, &|t| (t, 0.0)), track("adv1", false, &|t| (20.0 - t, 3.0))];
    let r = MissionResult {
        seed: 7,
        swimmers: vec![(5.0, 1.0), (30.0, -5.0)],
        swimmer_rescued: vec![true, false],
        swimmer_rescuer: vec!["abe1".into(), String::new()],
        rescued: 1,
        rescue_events: vec![(5.0, "01".into(), "abe1".into())],
        time_to_rescue_all: None,
        duration: 20.0,
        cause: TerminationCause::TimeLimit,
        distance: 20.0,
        close_encounters: 1,
        near_misses: 1,
        encounters: 2,
        close_encounter_times: vec![8.0],
        near_miss_times: vec![10.0],
        continuous_close_encounters: 1,
        continuous_near_misses: 1,
        out_of_bounds: 0,
        min_separation: 3.0,
        vehicles: Vec::new(),
        trajectories,
    };
    let place = encounter_place(&r.trajectories, 10.0).unwrap();
    assert!((place.0 - 10.0).abs() < 1e-9 && (place.1 - 1.5).abs() < 1e-9, "{place:?}");
    let region = [(-5.0, -10.0), (35.0, -10.0), (35.0, 10.0), (-5.0, 10.0)];
    let svg = mission_map("test", &region, &r).to_svg().unwrap();
    check_well_formed(&svg).unwrap();
    for want in [
        "test seed 7: 1/2 rescued in 20 s, 1 near miss<",
        "adv1 (disruptive)",
        "near miss (&lt; 4 m)",
        "close encounter (&lt; 8 m)",
        "swimmer not rescued",
        "rescued (by colour)",
    ] {
        assert!(svg.contains(want), "{want}");
    }
    // The rescued swimmer is filled with abe1's colour; adv1's track is dashed in its own.
    let colors = vehicle_colors(&r.trajectories);
    assert_ne!(colors[0], colors[1]);
    assert!(
        svg.contains(&format!("fill=\"{}\"", colors[0].hex())),
        "abe1's colour fills a swimmer"
    );
    assert!(svg.contains("stroke-dasharray"), "the disruptive agent is dashed");
}
