//! `stickleg view --gif`: the leg's two views as an animated GIF, for
//! slides. The same geometry as the page's script (top view from Fig. 4D,
//! side view from Fig. 4C, ground at the trigger angle, muscles shaded by k
//! on one log scale), drawn with plotters into frames that the `gif` crate
//! encodes; without the traces, which a slide shows better as a figure.

use std::f64::consts::PI;
use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::data::{Geometry, ViewData};
use crate::output::figures::{register_font, FAMILY};
use crate::output::AtomicFile;

/// Frame size \[px\]: the page's leg canvas and a line for the clock.
const SIZE: (u32, u32) = (1160, 370);
const RED: RGBColor = RGBColor(0xd6, 0x27, 0x28);
const BLUE: RGBColor = RGBColor(0x1f, 0x5f, 0xbf);
const INK: RGBColor = RGBColor(0x22, 0x22, 0x22);
const GREY: RGBColor = RGBColor(0x88, 0x88, 0x88);
const BODY: RGBColor = RGBColor(0xec, 0xe8, 0xdc);
const BONE: RGBColor = RGBColor(0xf4, 0xf1, 0xe8);

/// How the GIF plays: frames per second of the GIF, and simulated time
/// per real time (0.25: a 500 ms step lasts 2 s).
#[derive(Debug, Clone, Copy)]
pub struct GifPace {
    pub fps: u32,
    pub speed: f64,
}

impl GifPace {
    /// Simulated time between frames \[ms\].
    pub fn frame_ms(&self) -> f64 {
        self.speed * 1000.0 / self.fps as f64
    }
}

/// The series the frames need, decoded, and the time of each sample.
struct Frames<'a> {
    data: &'a ViewData,
    alpha: Vec<f64>,
    beta: Vec<f64>,
    k: [Vec<f64>; 4],
    /// The femur–tibia angle \[deg\] (the first joint after the paper's
    /// two, as the page draws it) and its mean posture, if there is one.
    knee: Option<(Vec<f64>, f64)>,
}

impl Frames<'_> {
    fn at(&self, v: &[f64], t: f64) -> f64 {
        let x = ((t - self.data.t0_ms) / self.data.step_ms).clamp(0.0, (v.len() - 1) as f64);
        let i = (x.floor() as usize).min(v.len().saturating_sub(2));
        let w = x - i as f64;
        v[i] + w * (v[(i + 1).min(v.len() - 1)] - v[i])
    }
}

/// Writes the GIF of `data` at `pace` (atomically); returns the number of frames.
pub fn write(data: &ViewData, path: &Path, pace: GifPace) -> std::io::Result<usize> {
    register_font();
    let series = |n: &str| data.values(n).expect("the required columns were checked");
    let frames = Frames {
        data,
        alpha: series("alpha_deg"),
        beta: series("beta_deg"),
        k: ["k_pro", "k_ret", "k_lev", "k_dep"].map(series),
        knee: data.joints.first().map(|j| {
            let rest = j.postures.iter().map(|p| p.1).sum::<f64>() / j.postures.len() as f64;
            (series(&j.column), rest)
        }),
    };
    let t1 = data.t0_ms + (data.samples - 1) as f64 * data.step_ms;
    let count = ((t1 - data.t0_ms) / pace.frame_ms()).floor() as usize + 1;
    let mut file = AtomicFile::create(path)?;
    {
        let mut encoder = gif::Encoder::new(&mut file, SIZE.0 as u16, SIZE.1 as u16, &[])
            .map_err(std::io::Error::other)?;
        encoder
            .set_repeat(gif::Repeat::Infinite)
            .map_err(std::io::Error::other)?;
        let mut rgb = vec![0u8; (SIZE.0 * SIZE.1 * 3) as usize];
        for i in 0..count {
            let t = data.t0_ms + i as f64 * pace.frame_ms();
            draw_frame(&frames, t, &mut rgb).map_err(std::io::Error::other)?;
            let mut frame = gif::Frame::from_rgb_speed(SIZE.0 as u16, SIZE.1 as u16, &rgb, 20);
            frame.delay = (100 / pace.fps).max(1) as u16;
            encoder.write_frame(&frame).map_err(std::io::Error::other)?;
        }
    }
    file.commit()?;
    Ok(count)
}

type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;
type Drawn = Result<(), String>;

fn err(e: impl std::fmt::Display) -> String {
    e.to_string()
}

fn line(area: &Area, a: (f64, f64), b: (f64, f64), color: RGBAColor, width: u32) -> Drawn {
    let p = |q: (f64, f64)| (q.0.round() as i32, q.1.round() as i32);
    area.draw(&PathElement::new(
        vec![p(a), p(b)],
        color.stroke_width(width),
    ))
    .map_err(err)
}

fn label(area: &Area, s: &str, at: (f64, f64), color: RGBColor) -> Drawn {
    let style = (FAMILY, 14).into_font().color(&color);
    area.draw(&Text::new(
        s.to_string(),
        (at.0 as i32, at.1 as i32 - 11),
        style,
    ))
    .map_err(err)
}

fn dot(area: &Area, at: (f64, f64), r: i32, filled: bool) -> Drawn {
    let c = (at.0.round() as i32, at.1.round() as i32);
    let fill = if filled { INK } else { WHITE };
    area.draw(&Circle::new(c, r, fill.filled())).map_err(err)?;
    area.draw(&Circle::new(c, r, INK.stroke_width(2)))
        .map_err(err)
}

/// The corners of a band of `width` from `a` to `b`.
fn band(a: (f64, f64), b: (f64, f64), width: f64) -> Vec<(i32, i32)> {
    let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt().max(1e-9);
    let n = (
        -(b.1 - a.1) / len * width / 2.0,
        (b.0 - a.0) / len * width / 2.0,
    );
    [(a, 1.0), (b, 1.0), (b, -1.0), (a, -1.0)]
        .iter()
        .map(|(p, s)| {
            (
                (p.0 + s * n.0).round() as i32,
                (p.1 + s * n.1).round() as i32,
            )
        })
        .collect()
}

/// A muscle from `a` to `b`: wider and more opaque as k rises (log scale
/// from 10 to 2000 mN/mm², as on the page).
fn muscle(area: &Area, a: (f64, f64), b: (f64, f64), color: RGBColor, k: f64) -> Drawn {
    let s = ((k / 10.0).ln() / 200f64.ln()).clamp(0.0, 1.0);
    let style = color.mix(0.25 + 0.75 * s).filled();
    area.draw(&Polygon::new(band(a, b, 3.0 + 11.0 * s), style))
        .map_err(err)
}

/// A segment drawn as a light rod with a dark outline.
fn rod(area: &Area, a: (f64, f64), b: (f64, f64), width: f64) -> Drawn {
    let mut corners = band(a, b, width);
    area.draw(&Polygon::new(corners.clone(), BONE.filled()))
        .map_err(err)?;
    corners.push(corners[0]);
    area.draw(&PathElement::new(corners, INK.stroke_width(2)))
        .map_err(err)
}

fn draw_frame(f: &Frames, t: f64, rgb: &mut [u8]) -> Drawn {
    let area = BitMapBackend::with_buffer(rgb, SIZE).into_drawing_area();
    area.fill(&WHITE).map_err(err)?;
    let g = &f.data.geometry;
    let k = f.k.each_ref().map(|v| f.at(v, t));
    let beta = f.at(&f.beta, t);
    let on_ground = beta < g.beta_trigger_deg;
    top_view(&area, g, f.at(&f.alpha, t), k, on_ground)?;
    let knee = (f.knee.as_ref()).map_or((KNEE_DEG, KNEE_DEG), |(v, rest)| (f.at(v, t), *rest));
    side_view(&area, g, (beta, knee), k, on_ground)?;
    let direction = f
        .data
        .commands
        .iter()
        .rfind(|c| c.t_ms <= t)
        .map_or(String::new(), |c| format!(" · {}", c.direction));
    label(
        &area,
        &format!("t = {t:.1} ms{direction}"),
        (40.0, 358.0),
        INK,
    )?;
    area.present().map_err(err)
}

/// As the page: anterior up, α from the anterior body axis, the muscles
/// from r in front of and behind the joint to d along the femur.
fn top_view(area: &Area, g: &Geometry, alpha: f64, k: [f64; 4], on_ground: bool) -> Drawn {
    let (j, mm, femur, tibia) = ((150.0, 196.0), 24.0, 125.0, 65.0);
    let dir = |a: f64| ((a * PI / 180.0).sin(), -(a * PI / 180.0).cos());
    let along = |o: (f64, f64), u: (f64, f64), len: f64| (o.0 + len * u.0, o.1 + len * u.1);
    area.draw(&Rectangle::new([(40, 30), (150, 320)], BODY.filled()))
        .map_err(err)?;
    line(area, (j.0, 30.0), (j.0, 320.0), INK.to_rgba(), 2)?;
    for a in [g.alpha_protracted_deg, g.alpha_retracted_deg] {
        line(
            area,
            j,
            along(j, dir(a), femur + tibia + 10.0),
            RGBColor(0xbb, 0xbb, 0xbb).to_rgba(),
            1,
        )?;
    }
    let u = dir(alpha);
    let insertion = along(j, u, g.pr_d_mm * mm);
    muscle(area, (j.0, j.1 - g.pr_r_mm * mm), insertion, RED, k[0])?;
    muscle(area, (j.0, j.1 + g.pr_r_mm * mm), insertion, BLUE, k[1])?;
    let knee = along(j, u, femur);
    limb(area, j, knee, along(knee, u, tibia), on_ground)?;
    let muscles = [("protractor", k[0], RED), ("retractor", k[1], BLUE)];
    let title = "top view: protraction ↔ retraction";
    readout(
        area,
        (40.0, 400.0),
        title,
        &format!("α = {alpha:.1}°"),
        muscles,
    )
}

/// The femur as a rod from the joint to the knee, the tibia on to the foot,
/// the joint, and the foot (filled on the ground).
fn limb(
    area: &Area,
    joint: (f64, f64),
    knee: (f64, f64),
    foot: (f64, f64),
    on_ground: bool,
) -> Drawn {
    rod(area, joint, knee, 10.0)?;
    area.draw(&Polygon::new(band(knee, foot, 3.0), GREY.filled()))
        .map_err(err)?;
    dot(area, joint, 5, true)?;
    dot(area, foot, 7, on_ground)
}

/// A view's title at `x.0`, and its angle and two moduli at `x.1`.
fn readout(
    area: &Area,
    x: (f64, f64),
    title: &str,
    angle: &str,
    muscles: [(&str, f64, RGBColor); 2],
) -> Drawn {
    label(area, title, (x.0, 18.0), INK)?;
    label(area, angle, (x.1, 60.0), INK)?;
    for ((name, k, color), y) in muscles.into_iter().zip([84.0, 104.0]) {
        label(area, &format!("{name} k = {k:.0} mN/mm²"), (x.1, y), color)?;
    }
    Ok(())
}

/// The knee's inner angle \[deg\] drawn for a leg without a femur–tibia joint.
const KNEE_DEG: f64 = 85.0;

/// As the page: β from the stretched joint, levator above, depressor
/// below, the ground where the foot is at the trigger angle with the knee
/// at `knee.1`; the tibia at the knee's inner angle `knee.0` \[deg\].
fn side_view(
    area: &Area,
    g: &Geometry,
    (beta, knee): (f64, (f64, f64)),
    k: [f64; 4],
    on_ground: bool,
) -> Drawn {
    let (ox, b) = (600.0, (730.0, 120.0));
    let (coxa, femur, tibia, mm, cx) = (70.0, 170.0, 150.0, 9.0, -40f64.to_radians());
    let polar = |o: (f64, f64), a: f64, len: f64| (o.0 + len * a.cos(), o.1 - len * a.sin());
    let body = polar(b, cx + PI, coxa);
    let foot_at = |deg: f64| {
        let a = cx + deg.to_radians();
        polar(polar(b, a, femur), a - (180.0 - knee.1).to_radians(), tibia)
    };
    let ground = foot_at(g.beta_trigger_deg).1;
    area.draw(&Rectangle::new(
        [(610, 30), (body.0 as i32, 230)],
        BODY.filled(),
    ))
    .map_err(err)?;
    let soil = if on_ground {
        RGBColor(0x8a, 0x7a, 0x5a)
    } else {
        RGBColor(0xcf, 0xc6, 0xb0)
    };
    area.draw(&Rectangle::new(
        [(610, ground as i32), (1150, ground as i32 + 4)],
        soil.filled(),
    ))
    .map_err(err)?;
    let fa = cx + beta.to_radians();
    let knee_at = polar(b, fa, femur);
    let mut foot = polar(knee_at, fa - (180.0 - knee.0).to_radians(), tibia);
    if foot.1 > ground {
        let w = (ground - knee_at.1) / (foot.1 - knee_at.1);
        foot = (knee_at.0 + w * (foot.0 - knee_at.0), ground);
    }
    let r = g.ld_r_mm * mm;
    let off = |p: (f64, f64), a: f64, s: f64| (p.0 - s * r * a.sin(), p.1 - s * r * a.cos());
    let (on_coxa, on_femur) = (polar(b, cx + PI, 45.0), polar(b, fa, 45.0));
    muscle(
        area,
        off(on_coxa, cx, 1.0),
        off(on_femur, fa, 1.0),
        BLUE,
        k[2],
    )?;
    muscle(
        area,
        off(on_coxa, cx, -1.0),
        off(on_femur, fa, -1.0),
        RED,
        k[3],
    )?;
    rod(area, body, b, 9.0)?;
    limb(area, b, knee_at, foot, on_ground)?;
    let muscles = [("levator", k[2], BLUE), ("depressor", k[3], RED)];
    let title = "side view: levation ↔ depression";
    readout(
        area,
        (ox + 10.0, ox + 360.0),
        title,
        &format!("β = {beta:.1}°"),
        muscles,
    )
}
