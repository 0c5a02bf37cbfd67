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
