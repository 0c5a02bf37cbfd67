//! PNG output of `missions::plot`: decoded with an independent inflate/PNG reader written
//! here (all three deflate block types, CRC and Adler checks, all five row filters).

use missions::plot::{Anchor, Chart, Color, Figure, Marker, PlotError, Style};

// ---------------------------------------------------------------- a small PNG decoder

struct Bits<'a> {
    d: &'a [u8],
    pos: usize,
}

impl Bits<'_> {
    fn bit(&mut self) -> Result<u32, String> {
        let byte = *self.d.get(self.pos / 8).ok_or("inflate: out of input")?;
        let b = (byte >> (self.pos % 8)) & 1;
        self.pos += 1;
        Ok(u32::from(b))
    }
    fn bits(&mut self, n: u32) -> Result<u32, String> {
        let mut v = 0;
        for i in 0..n {
            v |= self.bit()? << i;
        }
        Ok(v)
    }
}

struct Huff {
    counts: [i32; 16],
    symbols: Vec<u16>,
}

fn huff(lengths: &[u8]) -> Huff {
    let mut counts = [0i32; 16];
    for &l in lengths {
        counts[usize::from(l)] += 1;
    }
    counts[0] = 0;
    let mut offs = [0usize; 16];
    for l in 1..16 {
        offs[l] = offs[l - 1] + counts[l - 1] as usize;
    }
    let mut symbols = vec![0u16; lengths.len()];
    for (s, &l) in lengths.iter().enumerate() {
        if l != 0 {
            symbols[offs[usize::from(l)]] = s as u16;
            offs[usize::from(l)] += 1;
        }
    }
    Huff { counts, symbols }
}

fn decode(b: &mut Bits<'_>, h: &Huff) -> Result<u16, String> {
    let (mut code, mut first, mut index) = (0i32, 0i32, 0i32);
    for len in 1..16 {
        code |= b.bit()? as i32;
        let count = h.counts[len];
        if code - count < first {
            return Ok(h.symbols[(index + (code - first)) as usize]);
        }
        index += count;
        first += count;
        first <<= 1;
        code <<= 1;
    }
    Err("inflate: bad code".into())
}

const LBASE: [u32; 29] = [
    3, 4, 5, 6, 7, 8, 9, 10, 11, 13, 15, 17, 19, 23, 27, 31, 35, 43, 51, 59, 67, 83, 99, 115, 131,
    163, 195, 227, 258,
];
const LEXT: [u32; 29] =
    [0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2, 3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 0];
const DBASE: [u32; 30] = [
    1, 2, 3, 4, 5, 7, 9, 13, 17, 25, 33, 49, 65, 97, 129, 193, 257, 385, 513, 769, 1025, 1537,
    2049, 3073, 4097, 6145, 8193, 12289, 16385, 24577,
];
const DEXT: [u32; 30] = [
    0, 0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 5, 5, 6, 6, 7, 7, 8, 8, 9, 9, 10, 10, 11, 11, 12, 12, 13,
    13,
];

fn inflate(data: &[u8]) -> Result<Vec<u8>, String> {
    let mut b = Bits { d: data, pos: 0 };
    let mut out = Vec::new();
    loop {
        let last = b.bit()?;
        match b.bits(2)? {
            0 => {
                b.pos = b.pos.div_ceil(8) * 8;
                let i = b.pos / 8;
                let len = usize::from(u16::from_le_bytes([data[i], data[i + 1]]));
                let nlen = u16::from_le_bytes([data[i + 2], data[i + 3]]);
                if nlen != !(len as u16) {
                    return Err("stored block: bad NLEN".into());
                }
                out.extend_from_slice(data.get(i + 4..i + 4 + len).ok_or("stored: short")?);
                b.pos = (i + 4 + len) * 8;
            }
            t @ (1 | 2) => {
                let (lit, dist) = if t == 1 {
                    let mut l = [8u8; 288];
                    l[144..256].fill(9);
                    l[256..280].fill(7);
                    (huff(&l), huff(&[5u8; 30]))
                } else {
                    let hlit = b.bits(5)? as usize + 257;
                    let hdist = b.bits(5)? as usize + 1;
                    let hclen = b.bits(4)? as usize + 4;
                    const ORDER: [usize; 19] =
                        [16, 17, 18, 0, 8, 7, 9, 6, 10, 5, 11, 4, 12, 3, 13, 2, 14, 1, 15];
                    let mut cl = [0u8; 19];
                    for &o in ORDER.iter().take(hclen) {
                        cl[o] = b.bits(3)? as u8;
                    }
                    let ch = huff(&cl);
                    let mut lens = Vec::new();
                    while lens.len() < hlit + hdist {
                        let s = decode(&mut b, &ch)?;
                        match s {
                            0..=15 => lens.push(s as u8),
                            16 => {
                                let p = *lens.last().ok_or("repeat with no previous")?;
                                for _ in 0..3 + b.bits(2)? {
                                    lens.push(p);
                                }
                            }
                            17 => lens.extend(std::iter::repeat_n(0, 3 + b.bits(3)? as usize)),
                            _ => lens.extend(std::iter::repeat_n(0, 11 + b.bits(7)? as usize)),
                        }
                    }
                    (huff(&lens[..hlit]), huff(&lens[hlit..hlit + hdist]))
                };
                loop {
                    let s = decode(&mut b, &lit)?;
                    if s < 256 {
                        out.push(s as u8);
                    } else if s == 256 {
                        break;
                    } else {
                        let i = usize::from(s - 257);
                        let len = (LBASE.get(i).ok_or("bad length")? + b.bits(LEXT[i])?) as usize;
                        let d = usize::from(decode(&mut b, &dist)?);
                        let dist = (DBASE.get(d).ok_or("bad dist")? + b.bits(DEXT[d])?) as usize;
                        if dist > out.len() {
                            return Err("distance too far back".into());
                        }
                        for _ in 0..len {
                            out.push(out[out.len() - dist]);
                        }
                    }
                }
            }
            _ => return Err("reserved block type".into()),
        }
        if last == 1 {
            return Ok(out);
        }
    }
}

fn crc32(data: &[u8]) -> u32 {
    let mut c = 0xFFFF_FFFFu32;
    for &x in data {
        c ^= u32::from(x);
        for _ in 0..8 {
            c = if c & 1 != 0 { 0xEDB8_8320 ^ (c >> 1) } else { c >> 1 };
        }
    }
    !c
}

/// (width, height, rgb) of an 8-bit RGB PNG.
fn decode_png(png: &[u8]) -> Result<(u32, u32, Vec<u8>), String> {
    if png.get(..8) != Some(&[0x89, b'P', b'N', b'G', 0x0D, 0x0A, 0x1A, 0x0A][..]) {
        return Err("bad signature".into());
    }
    let mut i = 8;
    let (mut w, mut h) = (0u32, 0u32);
    let mut idat = Vec::new();
    let mut seen_end = false;
    while i + 12 <= png.len() {
        let len = u32::from_be_bytes(png[i..i + 4].try_into().map_err(|_| "len")?) as usize;
        let kind = &png[i + 4..i + 8];
        let body = png.get(i + 8..i + 8 + len).ok_or("chunk overruns file")?;
        let crc = u32::from_be_bytes(png[i + 8 + len..i + 12 + len].try_into().map_err(|_| "crc")?);
        if crc32(&png[i + 4..i + 8 + len]) != crc {
            return Err(format!("bad CRC in {}", String::from_utf8_lossy(kind)));
        }
        match kind {
            b"IHDR" => {
                w = u32::from_be_bytes(body[0..4].try_into().map_err(|_| "w")?);
                h = u32::from_be_bytes(body[4..8].try_into().map_err(|_| "h")?);
                if body[8..13] != [8, 2, 0, 0, 0] {
                    return Err(format!("unsupported IHDR {:?}", &body[8..13]));
                }
            }
            b"IDAT" => idat.extend_from_slice(body),
            b"IEND" => seen_end = true,
            _ => {}
        }
        i += 12 + len;
    }
    if !seen_end {
        return Err("no IEND".into());
    }
    if idat[0] & 0x0F != 8 || (u16::from(idat[0]) << 8 | u16::from(idat[1])) % 31 != 0 {
        return Err("bad zlib header".into());
    }
    let raw = inflate(&idat[2..])?;
    let (mut a, mut bsum) = (1u32, 0u32);
    for &x in &raw {
        a = (a + u32::from(x)) % 65521;
        bsum = (bsum + a) % 65521;
    }
    let adler = u32::from_be_bytes(idat[idat.len() - 4..].try_into().map_err(|_| "adler")?);
    if adler != (bsum << 16 | a) {
        return Err("bad Adler-32".into());
    }
    let stride = w as usize * 3;
    if raw.len() != (stride + 1) * h as usize {
        return Err(format!("{} bytes of image data for {w}x{h}", raw.len()));
    }
    let mut img = vec![0u8; stride * h as usize];
    for y in 0..h as usize {
        let f = raw[y * (stride + 1)];
        let src = &raw[y * (stride + 1) + 1..(y + 1) * (stride + 1)];
        for x in 0..stride {
            let a = if x >= 3 { img[y * stride + x - 3] } else { 0 };
            let b = if y > 0 { img[(y - 1) * stride + x] } else { 0 };
            let c = if x >= 3 && y > 0 { img[(y - 1) * stride + x - 3] } else { 0 };
            let pred = match f {
                0 => 0,
                1 => a,
                2 => b,
                3 => ((u16::from(a) + u16::from(b)) / 2) as u8,
                4 => {
                    let p = i16::from(a) + i16::from(b) - i16::from(c);
                    let (pa, pb, pc) = (
                        (p - i16::from(a)).abs(),
                        (p - i16::from(b)).abs(),
                        (p - i16::from(c)).abs(),
                    );
                    if pa <= pb && pa <= pc {
                        a
                    } else if pb <= pc {
                        b
                    } else {
                        c
                    }
                }
                _ => return Err(format!("bad filter {f}")),
            };
            img[y * stride + x] = src[x].wrapping_add(pred);
        }
    }
    Ok((w, h, img))
}

fn px(img: &[u8], w: u32, x: u32, y: u32) -> [u8; 3] {
    let i = (y as usize * w as usize + x as usize) * 3;
    [img[i], img[i + 1], img[i + 2]]
}

// ---------------------------------------------------------------- fixtures

fn training_chart() -> Chart {
    let gens: Vec<f64> = (0..40).map(f64::from).collect();
    let mean: Vec<f64> =
        gens.iter().map(|g| 40.0 * (1.0 - (-g / 9.0).exp()) + 3.0 * (g * 0.7).sin()).collect();
    let se: Vec<f64> = gens.iter().map(|g| 2.0 + 0.08 * g).collect();
    let mut c = Chart::new("Training curve: best team per generation");
    c.x_label("generation").y_label("G (swimmers rescued, mean ± s.e.)");
    c.line_band(
        &gens,
        &mean,
        &se,
        Style::new(Color::palette(0)).width(2.0).label("MOCIC (20 rollouts)"),
    )
    .unwrap();
    c.hline(22.5, Style::new(Color::BLACK).dashed().label("FollowCOM baseline"));
    c
}

fn map_chart() -> Chart {
    let region = [(-20.0, -10.0), (180.0, -10.0), (160.0, -130.0), (-30.0, -120.0)];
    let mut c = Chart::new("Mission 7: trajectories");
    c.x_label("x (m)").y_label("y (m)").equal_aspect(true);
    c.polygon(
        &region,
        Style::new(Color::GRAY).fill(Color::rgba(128, 128, 128, 28)).label("op region"),
    );
    for v in 0..4 {
        let track: Vec<(f64, f64)> = (0..300)
            .map(|i| {
                let t = f64::from(i) / 10.0;
                (
                    10.0 + 30.0 * f64::from(v) + 4.0 * t + 10.0 * (t / 3.0 + f64::from(v)).sin(),
                    -10.0 - 3.2 * t - 8.0 * (t / 5.0).cos(),
                )
            })
            .collect();
        let col = Color::palette(v as usize);
        c.line(&track, Style::new(col).width(2.0).label(format!("vehicle {}", v + 1)));
        c.scatter(&track[299..], Style::new(col).marker(Marker::Triangle).size(11.0));
    }
    for (i, &(x, y)) in
        [(40.0, -50.0), (90.0, -80.0), (120.0, -30.0), (10.0, -100.0)].iter().enumerate()
    {
        let st = if i % 2 == 0 {
            Style::new(Color::RED).fill(Color::RED.with_alpha(80))
        } else {
            Style::new(Color::GREEN).fill(Color::GREEN.with_alpha(80))
        };
        let st = if i == 0 {
            st.label("swimmer (unrescued)")
        } else if i == 1 {
            st.label("swimmer (rescued)")
        } else {
            st
        };
        c.circle((x, y), 3.0, st);
    }
    c.text((90.0, -86.0), "s2", Anchor::Middle, Style::new(Color::BLACK));
    c
}

fn pareto_chart(t: u32) -> Chart {
    // A deterministic cloud: golden-angle spiral inside a quarter disc.
    let pts: Vec<(f64, f64)> = (0..60)
        .map(|i| {
            let r = (f64::from(i) / 60.0).sqrt();
            let a = f64::from(i) * 2.399_963 % std::f64::consts::FRAC_PI_2;
            (r * a.cos() * f64::from(t) / 10.0, -10.0 + 10.0 * r * a.sin())
        })
        .collect();
    let mut front: Vec<(f64, f64)> = pts
        .iter()
        .copied()
        .filter(|&(x, y)| !pts.iter().any(|&(a, b)| a >= x && b >= y && (a > x || b > y)))
        .collect();
    front.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut c = Chart::new(format!("Pareto front at {t} s"));
    c.size(560, 460).x_label("swimmers rescued").y_label("-(collision count)");
    c.scatter(&pts, Style::new(Color::palette(7)).size(6.0).label("teams"));
    c.line(&front, Style::new(Color::RED).width(2.0).label("front"));
    c.scatter(&front, Style::new(Color::RED).marker(Marker::Diamond).size(9.0));
    c
}

// ---------------------------------------------------------------- tests

#[test]
fn png_decodes_to_the_expected_size_and_pixels() {
    let mut c = training_chart();
    c.size(640, 480);
    let png = c.to_png().unwrap();
    let (w, h, rgb) = decode_png(&png).unwrap();
    assert_eq!((w, h), (640, 480));
    assert_eq!(rgb, c.to_rgb().unwrap().data, "PNG pixels differ from the rendered image");
    // Flat plots compress: far below the 921 kB of raw RGB.
    assert!(png.len() < 120_000, "PNG is {} bytes", png.len());
}

#[test]
fn a_drawn_line_has_the_line_colour() {
    let mut c = Chart::new("line");
    c.x_range(0.0, 10.0).unwrap().y_range(0.0, 10.0).unwrap();
    c.grid(false);
    c.line(&[(1.0, 1.0), (9.0, 9.0)], Style::new(Color::RED).width(5.0));
    let area = c.plot_area().unwrap();
    let img = c.to_rgb().unwrap();
    let (x, y) = area.to_px(5.0, 5.0);
    assert_eq!(img.pixel(x as u32, y as u32), Some([214, 39, 40]));
    let (x, y) = area.to_px(8.0, 2.0);
    assert_eq!(img.pixel(x as u32, y as u32), Some([255, 255, 255]));
    // Through the PNG too.
    let (w, _, rgb) = decode_png(&c.to_png().unwrap()).unwrap();
    let (x, y) = area.to_px(3.0, 3.0);
    assert_eq!(px(&rgb, w, x as u32, y as u32), [214, 39, 40]);
}

#[test]
fn bands_are_translucent_and_dashes_leave_gaps() {
    let mut c = Chart::new("");
    c.x_range(0.0, 10.0).unwrap().y_range(0.0, 10.0).unwrap().grid(false);
    c.band(&[0.0, 10.0], &[2.0, 2.0], &[4.0, 4.0], Style::new(Color::BLUE)).unwrap();
    c.hline(8.0, Style::new(Color::BLACK).width(2.0).dashed());
    let area = c.plot_area().unwrap();
    let img = c.to_rgb().unwrap();
    let (x, y) = area.to_px(5.0, 3.0);
    let p = img.pixel(x as u32, y as u32).unwrap();
    assert!(p != [255, 255, 255] && p != [31, 119, 180], "band pixel {p:?}");
    assert!(p[2] > p[0], "band is bluish: {p:?}");
    let (_, y) = area.to_px(0.0, 8.0);
    let row: Vec<[u8; 3]> = (area.left as u32 + 2..(area.left + area.width) as u32 - 2)
        .map(|x| img.pixel(x, y as u32).unwrap())
        .collect();
    assert!(
        row.contains(&[0, 0, 0]) && row.contains(&[255, 255, 255]),
        "dashed line has dashes and gaps"
    );
}

#[test]
fn text_renders_ink() {
    let dark = |img: &missions::plot::RgbImage, y0: u32, y1: u32| {
        (y0..y1)
            .flat_map(|y| (0..img.width).map(move |x| (x, y)))
            .filter(|&(x, y)| img.pixel(x, y).is_some_and(|p| p[0] < 100))
            .count()
    };
    let mut with = Chart::new("Hello, Swimmers 123");
    with.size(400, 300);
    let mut without = Chart::new("");
    without.size(400, 300);
    let a = with.plot_area().unwrap();
    let img = with.to_rgb().unwrap();
    let ink = dark(&img, 0, a.top as u32 - 2);
    assert!(ink > 100, "title has {ink} dark pixels");
    // Tick labels below the axis.
    let below = dark(&img, (a.top + a.height) as u32 + 6, 300);
    assert!(below > 20, "tick labels have {below} dark pixels");
    assert_eq!(dark(&without.to_rgb().unwrap(), 0, 8), 0);
}

#[test]
fn empty_and_non_finite_data_render_without_panicking() {
    let mut empty = Chart::new("nothing");
    empty.x_label("x").y_label("y");
    assert_eq!(decode_png(&empty.to_png().unwrap()).unwrap().0, 900);
    let area = empty.plot_area().unwrap();
    assert_eq!((area.x_range, area.y_range), ((0.0, 1.0), (0.0, 1.0)));

    let nan = f64::NAN;
    let inf = f64::INFINITY;
    let mut c = Chart::new("non-finite everywhere");
    c.equal_aspect(true);
    c.line(&[(nan, 1.0), (2.0, inf), (nan, nan)], Style::new(Color::RED).label("bad"));
    c.scatter(&[(nan, nan)], Style::new(Color::BLUE));
    c.polygon(&[(nan, 0.0), (1.0, nan)], Style::new(Color::GRAY).fill(Color::GRAY));
    c.circle((nan, 0.0), 1.0, Style::new(Color::GREEN));
    c.circle((0.0, 0.0), nan, Style::new(Color::GREEN));
    c.hline(nan, Style::new(Color::BLACK));
    c.band(&[nan, 1.0], &[0.0, nan], &[1.0, 2.0], Style::new(Color::BLUE)).unwrap();
    c.text((nan, 0.0), "x", Anchor::Start, Style::new(Color::BLACK));
    c.to_png().unwrap();
    let svg = c.to_svg().unwrap();
    assert!(!svg.contains("NaN") && !svg.contains("inf"), "non-finite numbers leaked into SVG");

    // Single point, a degenerate range, a line broken by NaN, far-off data.
    let mut c = Chart::new("one point");
    c.scatter(&[(5.0, 5.0)], Style::new(Color::BLUE));
    c.line(
        &[(0.0, 0.0), (1.0, 1.0), (nan, 0.0), (2.0, 0.0), (1e300, -1e300)],
        Style::new(Color::RED),
    );
    c.to_png().unwrap();
    let mut c = Chart::new("zoomed");
    c.x_range(0.0, 1.0).unwrap().y_range(0.0, 1.0).unwrap();
    c.line(&[(-1e12, 0.5), (1e12, 0.5)], Style::new(Color::RED).width(3.0));
    let a = c.plot_area().unwrap();
    let (x, y) = a.to_px(0.5, 0.5);
    assert_eq!(c.to_rgb().unwrap().pixel(x as u32, y as u32), Some([214, 39, 40]));
}

#[test]
fn bad_requests_are_typed_errors() {
    let mut c = Chart::new("t");
    assert!(matches!(c.x_range(1.0, 1.0), Err(PlotError::BadRange { axis: "x", .. })));
    assert!(matches!(c.y_range(f64::NAN, 1.0), Err(PlotError::BadRange { axis: "y", .. })));
    assert!(matches!(
        c.band(&[1.0, 2.0], &[1.0], &[1.0, 2.0], Style::new(Color::RED)),
        Err(PlotError::LengthMismatch { first: 2, second: 1, .. })
    ));
    assert!(matches!(
        c.line_xy(&[1.0], &[], Style::new(Color::RED)),
        Err(PlotError::LengthMismatch { .. })
    ));
    c.size(0, 100);
    assert!(matches!(c.to_png(), Err(PlotError::BadSize { width: 0, .. })));
    assert!(matches!(c.to_svg(), Err(PlotError::BadSize { .. })));
    c.size(100_000, 100);
    assert!(matches!(c.plot_area(), Err(PlotError::BadSize { .. })));
    assert!(matches!(Figure::new("f").to_png(), Err(PlotError::EmptyFigure(_))));
    let mut ok = Chart::new("t");
    ok.size(200, 150);
    let missing = std::env::temp_dir().join("mmocic-plot-no-such-dir/sub/plot");
    match ok.save(&missing) {
        Err(e @ PlotError::Io { .. }) => {
            assert!(e.to_string().contains("mmocic-plot-no-such-dir"), "{e}")
        }
        other => panic!("expected an I/O error, got {other:?}"),
    }
}

#[test]
fn equal_aspect_gives_equal_scales() {
    let c = map_chart();
    let a = c.plot_area().unwrap();
    let sx = a.width / (a.x_range.1 - a.x_range.0);
    let sy = a.height / (a.y_range.1 - a.y_range.0);
    assert!((sx - sy).abs() < 1e-9 * sx, "{sx} vs {sy}");
    assert!(a.x_range.0 <= -30.0 && a.x_range.1 >= 180.0 && a.y_range.0 <= -130.0);
}

#[test]
fn figures_tile_charts_and_rendering_is_deterministic() {
    let mut f = Figure::new("Pareto fronts (rescued vs. collisions)");
    for t in [100, 200, 300] {
        f.push(pareto_chart(t));
    }
    let img = f.to_rgb().unwrap();
    assert_eq!(img.width, 3 * 560);
    assert!(img.height > 460);
    assert_eq!(f.to_png().unwrap(), f.to_png().unwrap());
    let mut g = f.clone();
    g.columns(2);
    let img2 = g.to_rgb().unwrap();
    assert_eq!((img2.width, img2.height), (2 * 560, img.height + 460));
}

/// Writes the sample plots (SVG + PNG) for eyeballing to the temp dir.
#[test]
fn sample_plots_are_written() {
    let dir = std::env::temp_dir().join("mmocic-plot-samples");
    std::fs::create_dir_all(&dir).unwrap();
    let mut f = Figure::new("Pareto fronts");
    for t in [100, 200, 300] {
        f.push(pareto_chart(t));
    }
    for (name, paths) in [
        ("training", training_chart().save(dir.join("training")).unwrap()),
        ("map", map_chart().save(dir.join("map")).unwrap()),
        ("pareto", f.save(dir.join("pareto.ext")).unwrap()),
    ] {
        let (svg, png) = paths;
        assert!(svg.extension().is_some_and(|e| e == "svg"), "{name}");
        let bytes = std::fs::read(&png).unwrap();
        decode_png(&bytes).unwrap();
        assert!(std::fs::read_to_string(&svg).unwrap().ends_with("</svg>\n"));
    }
}
