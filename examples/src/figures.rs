//! Fig. 2, Fig. 3 and the CSV of the Sec. VII.B scenario from the two run logs.

use crate::scenario::{Log, NJ, Sample};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::io::Write;
use std::path::Path;

/// Errors of writing the figures.
#[derive(Debug, thiserror::Error)]
pub enum FigureError {
    #[error("writing {path}: {reason}")]
    Io { path: String, reason: String },
    #[error("plotting: {0}")]
    Plot(String),
    #[error("empty log")]
    Empty,
}

fn plot_err<E: std::fmt::Debug>(e: E) -> FigureError {
    FigureError::Plot(format!("{e:?}"))
}

const LEG: [&str; 2] = ["left", "right"];
const JOINT: [&str; 3] = ["hip", "knee", "ankle"];

/// (min, max) of the values within `bounds` (a fall can blow the desired values up), with
/// a 5 % margin.
fn range(v: impl Iterator<Item = f64>, bounds: (f64, f64)) -> (f64, f64) {
    let (lo, hi) = v
        .filter(|x| x.is_finite())
        .map(|x| x.clamp(bounds.0, bounds.1))
        .fold((f64::MAX, f64::MIN), |(a, b), x| (a.min(x), b.max(x)));
    if lo > hi {
        return (-1.0, 1.0);
    }
    let m = 0.05 * (hi - lo).max(1e-6);
    (lo - m, hi + m)
}

/// Fig. 2: desired normal force of the left (top) and right (bottom) foot, QP red, MPC blue.
pub fn fig2(path: &Path, qp: &Log, mpc: &Log) -> Result<(), FigureError> {
    let root = SVGBackend::new(path, (900, 700)).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    let t_end = qp.duration().max(mpc.duration());
    for (panel, area) in root.split_evenly((2, 1)).iter().enumerate() {
        let i = if panel == 0 { 0 } else { 1 };
        let all = qp
            .samples
            .iter()
            .chain(&mpc.samples)
            .map(|s| s.w_d[3 * i + 1]);
        let (lo, hi) = range(all, (-0.5 * qp.weight, 2.0 * qp.weight));
        let caption = format!("{} foot: desired normal force", LEG[i]);
        let mut chart = time_chart(area, &caption, 18, (t_end, lo, hi), "f_z [N]")?;
        for (log, color, name) in [(qp, RED, "QP"), (mpc, BLUE, "MPC")] {
            chart
                .draw_series(LineSeries::new(
                    log.samples.iter().map(|s| (s.t, s.w_d[3 * i + 1])),
                    color.stroke_width(2),
                ))
                .map_err(plot_err)?
                .label(name)
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], color));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(plot_err)?;
    }
    root.present().map_err(plot_err)
}

/// Fig. 3: desired (dashed) and realized joint torques of the right (top) and left (middle)
/// leg, and the motor torques tau_m (bottom); the QP run on the left, the MPC run on the right.
pub fn fig3(path: &Path, qp: &Log, mpc: &Log) -> Result<(), FigureError> {
    let root = SVGBackend::new(path, (1400, 1000)).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    let t_end = qp.duration().max(mpc.duration());
    let cells = root.split_evenly((3, 2));
    for (i, area) in cells.iter().enumerate() {
        let log = if i % 2 == 0 { qp } else { mpc };
        torque_panel(area, log, i / 2, t_end)?;
    }
    root.present().map_err(plot_err)
}

type TimeChart<'a, 'b> =
    ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// A captioned chart over t in [0, t_end] and y in [lo, hi] with its mesh drawn.
fn time_chart<'a, 'b>(
    area: &'a DrawingArea<SVGBackend<'b>, plotters::coord::Shift>,
    caption: &str,
    font: u32,
    (t_end, lo, hi): (f64, f64, f64),
    y_desc: &str,
) -> Result<TimeChart<'a, 'b>, FigureError> {
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", font))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..t_end, lo..hi)
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .x_desc("t [s]")
        .y_desc(y_desc)
        .draw()
        .map_err(plot_err)?;
    Ok(chart)
}

/// One logged signal of joint `j`.
type Signal = fn(&Sample, usize) -> f64;

/// One panel of Fig. 3: 0 right leg tau_d and tau, 1 the left leg, 2 the motor torques.
fn torque_panel(
    area: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    log: &Log,
    panel: usize,
    t_end: f64,
) -> Result<(), FigureError> {
    let colors = [RED, BLUE, GREEN];
    let (title, joints): (&str, [usize; 3]) = match panel {
        0 => ("right leg: tau_d (dashed), tau", [3, 4, 5]),
        1 => ("left leg: tau_d (dashed), tau", [0, 1, 2]),
        _ => ("motor torque tau_m (solid left, dashed right)", [0, 1, 2]),
    };
    let vals: Vec<f64> = log
        .samples
        .iter()
        .flat_map(|s| {
            if panel < 2 {
                joints
                    .iter()
                    .flat_map(|&j| [s.tau_d[j], s.tau[j]])
                    .collect::<Vec<_>>()
            } else {
                s.tau_m.to_vec()
            }
        })
        .collect();
    let bound = if panel < 2 { 250.0 } else { 450.0 };
    let (lo, hi) = range(vals.into_iter(), (-bound, bound));
    let caption = format!("{title} [{:?}]", log.distribution);
    let mut chart = time_chart(area, &caption, 16, (t_end, lo, hi), "N m")?;
    for (k, &j) in joints.iter().enumerate() {
        let c = colors[k];
        let series = |f: Signal, j: usize| -> Vec<(f64, f64)> {
            log.samples.iter().map(|s| (s.t, f(s, j))).collect()
        };
        let dashed = |v: Vec<(f64, f64)>| DashedLineSeries::new(v, 6, 4, c.stroke_width(1));
        let solid = |v: Vec<(f64, f64)>| LineSeries::new(v, c.stroke_width(2));
        let (full, dash): (Signal, Signal) = if panel < 2 {
            (|s, j| s.tau[j], |s, j| s.tau_d[j])
        } else {
            (|s, j| s.tau_m[j], |s, j| s.tau_m[j + 3])
        };
        chart
            .draw_series(solid(series(full, j)))
            .map_err(plot_err)?
            .label(JOINT[k])
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], c));
        chart
            .draw_series(dashed(series(dash, j)))
            .map_err(plot_err)?;
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(plot_err)
}

/// Column names of one run's signals (without the run prefix).
fn columns() -> Vec<String> {
    let mut c = Vec::new();
    for leg in LEG {
        for a in ["fx", "fz", "my"] {
            c.push(format!("{leg}.{a}_desired"));
        }
    }
    for kind in ["plan1", "plan_end", "true"] {
        for leg in LEG {
            for a in ["fx", "fz", "my"] {
                c.push(format!("{leg}.{a}_{kind}"));
            }
        }
    }
    for kind in ["base_task", "base_desired", "base_plan1"] {
        for a in ["x", "z", "pitch"] {
            c.push(format!("{kind}.{a}"));
        }
    }
    for sig in [
        "tau_d",
        "tau_ref",
        "tau_d_next",
        "tau",
        "tau_m",
        "theta_dot",
    ] {
        for leg in LEG {
            for j in JOINT {
                c.push(format!("{leg}_{j}.{sig}"));
            }
        }
    }
    for n in [
        "com_x",
        "com_z",
        "com_goal_x",
        "com_goal_z",
        "base_x",
        "base_z",
        "base_pitch",
        "left_sole_x",
        "left_sole_z",
        "left_sole_pitch",
        "right_sole_x",
        "right_sole_z",
        "right_sole_pitch",
        "right_goal_z",
        "limit_violation",
        "fallback",
        "tick_error",
        "tick_us",
        "mpc_slack_sum",
    ] {
        c.push(n.into());
    }
    c
}

fn values(s: &Sample, out: &mut Vec<f64>) {
    out.clear();
    out.extend_from_slice(&s.w_d);
    out.extend_from_slice(&s.w_plan1);
    out.extend_from_slice(&s.w_plan_end);
    out.extend_from_slice(&s.w_true);
    for v in [&s.base_task, &s.base_d, &s.base_plan1] {
        out.extend_from_slice(v);
    }
    for v in [
        &s.tau_d,
        &s.tau_ref,
        &s.tau_d_next,
        &s.tau,
        &s.tau_m,
        &s.theta_dot,
    ] {
        out.extend_from_slice(&v[..NJ]);
    }
    out.extend_from_slice(&s.com);
    out.extend_from_slice(&s.com_goal);
    out.extend_from_slice(&s.base);
    out.extend_from_slice(&s.left_sole);
    out.extend_from_slice(&s.right_sole);
    out.push(s.right_goal_z);
    for b in [s.limit_violation, s.fallback, s.tick_error] {
        out.push(if b { 1.0 } else { 0.0 });
    }
    out.push(s.tick_s * 1e6);
    out.push(s.mpc_slack_sum);
}

/// CSV with a header row: time, then every signal of the QP run (`qp.` prefix) and of the
/// MPC run (`mpc.`), one row per tick; a run that ended early leaves its cells empty.
pub fn csv(path: &Path, qp: &Log, mpc: &Log) -> Result<(), FigureError> {
    let io = |e: std::io::Error| FigureError::Io {
        path: path.display().to_string(),
        reason: e.to_string(),
    };
    let file = std::fs::File::create(path).map_err(io)?;
    let mut w = std::io::BufWriter::new(file);
    let cols = columns();
    let mut header = vec!["t".to_string()];
    for p in ["qp", "mpc"] {
        header.extend(cols.iter().map(|c| format!("{p}.{c}")));
    }
    writeln!(w, "{}", header.join(",")).map_err(io)?;
    let rows = qp.samples.len().max(mpc.samples.len());
    if rows == 0 {
        return Err(FigureError::Empty);
    }
    let mut buf = Vec::new();
    for k in 0..rows {
        let t = qp
            .samples
            .get(k)
            .or(mpc.samples.get(k))
            .map_or(0.0, |s| s.t);
        let mut line = format!("{t:.4}");
        for log in [qp, mpc] {
            match log.samples.get(k) {
                Some(s) => {
                    values(s, &mut buf);
                    for v in &buf {
                        line.push_str(&format!(",{v:.6e}"));
                    }
                }
                None => line.push_str(&",".repeat(cols.len())),
            }
        }
        writeln!(w, "{line}").map_err(io)?;
    }
    w.flush().map_err(io)
}

/// Number of columns per run in [`csv`] (for checks).
pub fn csv_columns_per_run() -> usize {
    columns().len()
}
