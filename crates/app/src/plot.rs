//! The joint plot of a motion: position, velocity and acceleration of every
//! joint over time, in the units people read (degrees, metres), with each
//! joint's limits as a band — drawn with `plotters` into a PNG.

use std::path::Path;
use std::sync::Once;

use plotters::prelude::*;
use rprkin_kin::{Kinematics, Trajectory};
use rprkin_render::{Image, PngCompression, RenderError};

use crate::error::{AppError, Result};

/// Refuses a joint-plot path whose name does not end in `.png`.
///
/// # Errors
/// [`AppError::InvalidOption`] naming the path.
pub fn check_png_path(path: &Path) -> Result<()> {
    require_png(path, "path", "the joint plot")
}

/// Refuses `path` (given as `option`) unless its name ends in `.png`, for a
/// picture described as `what`.
pub(crate) fn require_png(path: &Path, option: &'static str, what: &str) -> Result<()> {
    if path
        .extension()
        .is_none_or(|e| !e.eq_ignore_ascii_case("png"))
    {
        return Err(AppError::option(
            option,
            path.display(),
            format!("{what} is a PNG: its name must end in .png"),
        ));
    }
    Ok(())
}

/// Size of the joint plot, pixels.
pub const PLOT_SIZE: (u32, u32) = (960, 720);

/// The plot is drawn this many times larger in each direction and averaged down.
const SUPERSAMPLE: u32 = 2;

const COLORS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
];

fn plot_err(e: impl std::fmt::Display) -> AppError {
    AppError::Render(RenderError::Encode {
        what: "joint plot",
        message: e.to_string(),
    })
}

/// The joint plot of `traj` for `arm` as an image of [`PLOT_SIZE`]: three
/// rows (position, velocity, acceleration; velocity and acceleration by
/// central differences of the samples), one column per unit (degrees for
/// rotational joints, metres for prismatic ones), a line per joint with a
/// legend, and each joint's limits as a translucent band in its colour.
///
/// # Errors
/// [`AppError::Render`] when drawing fails.
pub fn joint_plot(arm: &(impl Kinematics + ?Sized), traj: &Trajectory) -> Result<Image> {
    static FONT: Once = Once::new();
    FONT.call_once(|| {
        // Without it text is left out; the plot is still drawn.
        let _ =
            plotters::style::register_font("sans-serif", FontStyle::Normal, rprkin_render::FONT);
    });
    let (w, h) = PLOT_SIZE;
    let joints = arm.joints();
    let groups: Vec<(bool, Vec<usize>)> = [true, false]
        .into_iter()
        .map(|rot| {
            let members = (0..joints.len())
                .filter(|&i| joints[i].kind.is_rotational() == rot)
                .collect::<Vec<_>>();
            (rot, members)
        })
        .filter(|(_, m)| !m.is_empty())
        .collect();
    let t = &traj.t;
    let t_end = t.last().copied().unwrap_or(0.0).max(1e-9);
    // Per joint: position, velocity, acceleration in display units.
    let series: Vec<[Vec<f64>; 3]> = (0..joints.len())
        .map(|i| {
            let unit = joints[i].display_unit();
            let p: Vec<f64> = traj.q.iter().map(|q| unit.from_si(q[i])).collect();
            let v = rprkin_kin::derivative(t, &p);
            let a = rprkin_kin::derivative(t, &v);
            [p, v, a]
        })
        .collect();
    // Drawn at SUPERSAMPLE times the size and averaged down: plotters draws
    // lines without anti-aliasing and places each glyph on whole pixels.
    let (sw, sh) = (w * SUPERSAMPLE, h * SUPERSAMPLE);
    let px = |n: u32| n * SUPERSAMPLE;
    let mut buf = vec![255u8; (sw * sh * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (sw, sh)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_err)?;
        let areas = root.split_evenly((3, groups.len()));
        for (row, quantity) in ["position", "velocity", "acceleration"].iter().enumerate() {
            for (col, (rot, members)) in groups.iter().enumerate() {
                let area = &areas[row * groups.len() + col];
                let unit = match (rot, row) {
                    (true, 0) => "°",
                    (true, 1) => "°/s",
                    (true, _) => "°/s²",
                    (false, 0) => "m",
                    (false, 1) => "m/s",
                    (false, _) => "m/s²",
                };
                let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
                for &i in members {
                    for v in &series[i][row] {
                        lo = lo.min(*v);
                        hi = hi.max(*v);
                    }
                }
                if !(lo.is_finite() && hi.is_finite()) {
                    (lo, hi) = (-1.0, 1.0);
                }
                let pad = ((hi - lo) * 0.08).max(1e-6 * hi.abs().max(1.0)).max(1e-9);
                let (lo, hi) = (lo - pad, hi + pad);
                let mut chart = ChartBuilder::on(area)
                    .caption(format!("{quantity} ({unit})"), ("sans-serif", px(15)))
                    .margin(px(6))
                    .x_label_area_size(px(if row == 2 { 38 } else { 26 }))
                    .y_label_area_size(px(58))
                    .build_cartesian_2d(0.0..t_end, lo..hi)
                    .map_err(plot_err)?;
                chart
                    .configure_mesh()
                    .x_desc(if row == 2 { "t (s)" } else { "" })
                    .label_style(("sans-serif", px(11)))
                    .y_label_formatter(&|v| tick_label(*v, hi - lo))
                    .bold_line_style(BLACK.mix(0.2).stroke_width(px(1)))
                    .light_line_style(RGBColor(238, 238, 238).stroke_width(px(1)))
                    .axis_style(BLACK.stroke_width(px(1)))
                    .set_all_tick_mark_size(px(5))
                    .max_light_lines(2)
                    .draw()
                    .map_err(plot_err)?;
                for &i in members {
                    let color = COLORS[i % COLORS.len()];
                    if row == 0 {
                        let unit = joints[i].display_unit();
                        let l = joints[i].limits;
                        if l.lower.is_finite() && l.upper.is_finite() {
                            let (a, b) =
                                (unit.from_si(l.lower).max(lo), unit.from_si(l.upper).min(hi));
                            if a < b {
                                chart
                                    .draw_series(std::iter::once(Rectangle::new(
                                        [(0.0, a), (t_end, b)],
                                        color.mix(0.08).filled(),
                                    )))
                                    .map_err(plot_err)?;
                            }
                        }
                    }
                    let line = chart
                        .draw_series(LineSeries::new(
                            t.iter().copied().zip(series[i][row].iter().copied()),
                            color.stroke_width(px(2)),
                        ))
                        .map_err(plot_err)?;
                    if row == 0 {
                        line.label(joints[i].display_name().to_owned())
                            .legend(move |(x, y)| {
                                PathElement::new(
                                    [(x, y), (x + px(16) as i32, y)],
                                    color.stroke_width(px(2)),
                                )
                            });
                    }
                }
                if row == 0 {
                    chart
                        .configure_series_labels()
                        .background_style(WHITE.mix(0.85))
                        .border_style(RGBColor(200, 200, 200).stroke_width(px(1)))
                        .margin(px(10))
                        .legend_area_size(px(30))
                        .label_font(("sans-serif", px(11)))
                        .position(SeriesLabelPosition::UpperRight)
                        .draw()
                        .map_err(plot_err)?;
                }
            }
        }
        root.present().map_err(plot_err)?;
    }
    let rgba = downsample(&buf, w, h);
    Ok(Image {
        width: w,
        height: h,
        rgba,
    })
}

/// A tick label as plotters writes it, with a tick that is zero up to
/// rounding (the sum of steps from `lo`, over an axis `span` long) written
/// `0.0` rather than `-0.0`.
fn tick_label(v: f64, span: f64) -> String {
    use plotters::coord::ranged1d::ValueFormatter;
    use plotters::coord::types::RangedCoordf64;
    let v = if v.abs() <= 1e-9 * span { 0.0 } else { v };
    RangedCoordf64::format(&v)
}

/// The RGBA image of `w` × `h` pixels whose each pixel is the mean of a
/// [`SUPERSAMPLE`]-wide square of the RGB buffer `rgb`.
fn downsample(rgb: &[u8], w: u32, h: u32) -> Vec<u8> {
    let (s, w, h) = (SUPERSAMPLE as usize, w as usize, h as usize);
    let row = w * s * 3;
    let n = (s * s) as u32;
    let mut out = Vec::with_capacity(w * h * 4);
    for y in 0..h {
        for x in 0..w {
            let mut sum = [0u32; 3];
            for dy in 0..s {
                let start = (y * s + dy) * row + x * s * 3;
                for px in rgb[start..start + 3 * s].chunks_exact(3) {
                    for (acc, v) in sum.iter_mut().zip(px) {
                        *acc += u32::from(*v);
                    }
                }
            }
            // Rounded to nearest: a uniform square keeps its exact colour.
            out.extend(sum.map(|v| ((v + n / 2) / n) as u8));
            out.push(255);
        }
    }
    out
}

/// Writes [`joint_plot`] of `traj` to `path` as a PNG (as given: write into
/// a staging path and commit it, as [`write_outputs`](crate::write_outputs) does).
///
/// # Errors
/// As [`joint_plot`], and [`AppError::Render`] when the file cannot be written.
pub fn write_joint_plot(
    arm: &(impl Kinematics + ?Sized),
    traj: &Trajectory,
    path: &Path,
) -> Result<()> {
    joint_plot(arm, traj)?
        .save_png(path, PngCompression::Fast)
        .map_err(AppError::Render)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;
    use rprkin_kin::{Profile, Rpr, Timing, joint_trajectory};

    #[test]
    fn the_plot_is_drawn_whole_and_smooth() {
        let arm = Rpr::default();
        let timing = Timing {
            samples: 60,
            duration: 2.0,
        };
        let traj = joint_trajectory(
            &arm,
            &[0.0, 1.0, 0.0],
            &[1.0, 1.6, 0.6],
            &Profile::Quintic,
            timing,
        )
        .unwrap();
        let img = joint_plot(&arm, &traj).unwrap();
        assert_eq!((img.width, img.height), PLOT_SIZE);
        let px: Vec<[u8; 3]> = img
            .rgba
            .chunks_exact(4)
            .map(|c| [c[0], c[1], c[2]])
            .collect();
        let white = px.iter().filter(|p| **p == [255; 3]).count();
        // Mostly white paper, but not blank.
        assert!(
            white > px.len() / 2 && white < px.len() * 19 / 20,
            "{white}"
        );
        // Each rotational joint's line is drawn in its own colour (the
        // centre of a 4-pixel stroke drawn at twice the size keeps it exactly).
        for c in [COLORS[0], COLORS[2]] {
            assert!(px.contains(&[c.0, c.1, c.2]), "{c:?} missing");
        }
        // Averaged down: the lines' edges are blends, not a few flat colours.
        let mut colours: Vec<[u8; 3]> = px.clone();
        colours.sort_unstable();
        colours.dedup();
        // (2802 colours drawn this way, 748 drawn at the final size.)
        assert!(colours.len() > 1500, "{} colours", colours.len());
    }

    #[test]
    fn a_tick_at_zero_up_to_rounding_reads_zero() {
        assert_eq!(tick_label(-1.1e-16, 2.0), "0.0");
        assert_eq!(tick_label(-0.2, 2.0), "-0.2");
        assert_eq!(tick_label(90.0, 100.0), "90.0");
    }
}
