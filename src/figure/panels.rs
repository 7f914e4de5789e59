//! Building blocks of the figures' panels: time series per parameter level, scatter points,
//! fitted power laws (single and two-regime) and guide lines.

use super::num;
use super::study::StudyRun;
use crate::analysis::{fit_broken_power_law, fit_power_law, BrokenPowerLawFit, PowerLawFit, Table};
use crate::plot::{power_law_line, Axis, Mark, Panel, Series};

/// One line per level of `key` (the first analysed replicate at that level): `y` maps the
/// run's time series to points; `label` names the level in the legend.
pub fn per_level(
    runs: &[StudyRun],
    key: &str,
    levels: &[f64],
    label: impl Fn(f64) -> String,
    y: impl Fn(&Table, &StudyRun) -> Vec<(f64, f64)>,
) -> Vec<Series> {
    levels
        .iter()
        .enumerate()
        .filter_map(|(i, &lv)| {
            let run = runs
                .iter()
                .find(|r| r.param(key) == lv && r.analysis.is_ok())?;
            let ts = run.timeseries().ok()?;
            Some(Series {
                label: Some(label(lv)),
                points: y(&ts, run),
                mark: Mark::Line,
                color: i + 1,
            })
        })
        .collect()
}

/// Points (x, y) of one column against time.
pub fn column(ts: &Table, name: &str) -> Vec<(f64, f64)> {
    match (ts.column("time"), ts.column(name)) {
        (Ok(t), Ok(y)) => t.iter().copied().zip(y.iter().copied()).collect(),
        _ => Vec::new(),
    }
}

/// A scatter series.
pub fn points(label: &str, pts: Vec<(f64, f64)>, color: usize) -> Series {
    Series {
        label: Some(label.into()),
        points: pts,
        mark: Mark::Points,
        color,
    }
}

/// A dashed vertical line at x over [y0, y1] (no legend entry unless `label`).
pub fn vline(x: f64, y0: f64, y1: f64, label: Option<String>, color: usize) -> Series {
    Series {
        label,
        points: vec![(x, y0), (x, y1)],
        mark: Mark::Dashed,
        color,
    }
}

/// A dashed horizontal line at y over [x0, x1].
pub fn hline(y: f64, x0: f64, x1: f64, label: Option<String>, color: usize) -> Series {
    Series {
        label,
        points: vec![(x0, y), (x1, y)],
        mark: Mark::Dashed,
        color,
    }
}

/// Range of the finite (and, for `positive`, positive) values.
pub fn extent(v: impl Iterator<Item = f64>, positive: bool) -> Option<(f64, f64)> {
    let (lo, hi) = v
        .filter(|x| x.is_finite() && (!positive || *x > 0.0))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x), b.max(x))
        });
    (lo <= hi).then_some((lo, hi))
}

/// A log–log panel that falls back to linear axes where no point is positive (a quick run
/// whose lid never lifted), saying so in the title.
pub fn loglog(title: &str, x: &str, y: &str, series: Vec<Series>) -> Panel {
    let pos = |f: fn(&(f64, f64)) -> f64| {
        series
            .iter()
            .flat_map(|s| s.points.iter())
            .any(|p| f(p) > 0.0 && f(p).is_finite())
    };
    let (xl, yl) = (pos(|p| p.0), pos(|p| p.1));
    let mut t = title.to_string();
    if !(xl && yl) {
        t.push_str(" (no positive value: linear axes)");
    }
    Panel {
        title: Some(t),
        x: if xl { Axis::log(x) } else { Axis::linear(x) },
        y: if xl && yl {
            Axis::log(y)
        } else {
            Axis::linear(y)
        },
        series,
    }
}

/// A fit of y against x in log–log space: two-regime when there are at least 6 positive
/// points, a single power law from 3, none below.
#[derive(Debug, Clone)]
pub enum LogFit {
    Broken(BrokenPowerLawFit),
    Single(PowerLawFit),
    None(String),
}

/// Fits the positive points of `pts` (two-regime if `broken` and there are enough).
pub fn log_fit(pts: &[(f64, f64)], broken: bool) -> LogFit {
    let good: Vec<(f64, f64)> = pts
        .iter()
        .copied()
        .filter(|(x, y)| *x > 0.0 && *y > 0.0 && x.is_finite() && y.is_finite())
        .collect();
    let x: Vec<f64> = good.iter().map(|p| p.0).collect();
    let y: Vec<f64> = good.iter().map(|p| p.1).collect();
    let distinct = {
        let mut d = x.clone();
        d.sort_by(f64::total_cmp);
        d.dedup();
        d.len()
    };
    if broken && good.len() >= 6 && distinct >= 4 {
        if let Ok(f) = fit_broken_power_law(&x, &y) {
            return LogFit::Broken(f);
        }
    }
    if good.len() >= 3 && distinct >= 2 {
        return match fit_power_law(&x, &y) {
            Ok(f) => LogFit::Single(f),
            Err(e) => LogFit::None(e.to_string()),
        };
    }
    LogFit::None(format!(
        "{} positive point(s) at {distinct} distinct x: too few for a fit",
        good.len()
    ))
}

/// The high-side exponent with its 95 % interval (Student t at n − 4 degrees of freedom for
/// the two-regime fit, whose breakpoint is a fourth parameter; n − 2 for a single law).
pub fn high_exponent(f: &LogFit) -> Option<(f64, [f64; 2])> {
    match f {
        LogFit::Broken(b) => {
            let h = crate::analysis::fit::student_t_quantile((b.n - 4).max(1)) * b.exponent_high_se;
            Some((b.exponent_high, [b.exponent_high - h, b.exponent_high + h]))
        }
        LogFit::Single(s) => Some((s.exponent, s.exponent_ci)),
        LogFit::None(_) => None,
    }
}

/// The dashed fit line(s) of `f` over [x0, x1] with a legend naming the exponents.
pub fn fit_series(f: &LogFit, x0: f64, x1: f64, color: usize) -> Vec<Series> {
    match f {
        LogFit::Broken(b) => {
            let (lo, hi) = (x0.min(b.breakpoint), x1.max(b.breakpoint));
            let line = |a: f64, z: f64, beta: f64| {
                power_law_line(
                    b.value_at_breakpoint * b.breakpoint.powf(-beta),
                    beta,
                    a,
                    z,
                    30,
                )
            };
            let e = high_exponent(f).expect("broken fit");
            let mut pts = line(lo, b.breakpoint, b.exponent_low);
            pts.extend(line(b.breakpoint, hi, b.exponent_high));
            vec![Series {
                label: Some(format!(
                    "fit: {} below, {} [{}, {}] above {} Pa",
                    num(b.exponent_low),
                    num(e.0),
                    num(e.1[0]),
                    num(e.1[1]),
                    num(b.breakpoint)
                )),
                points: pts,
                mark: Mark::Dashed,
                color,
            }]
        }
        LogFit::Single(s) => vec![Series {
            label: Some(format!(
                "fit: exponent {} [{}, {}]",
                num(s.exponent),
                num(s.exponent_ci[0]),
                num(s.exponent_ci[1])
            )),
            points: power_law_line(s.prefactor, s.exponent, x0, x1, 30),
            mark: Mark::Dashed,
            color,
        }],
        LogFit::None(_) => Vec::new(),
    }
}

/// A reference slope through the geometric centre of `pts` (theory guide), dotted.
pub fn guide(pts: &[(f64, f64)], slope: f64, label: &str, color: usize) -> Option<Series> {
    let good: Vec<&(f64, f64)> = pts.iter().filter(|(x, y)| *x > 0.0 && *y > 0.0).collect();
    if good.len() < 2 {
        return None;
    }
    let n = good.len() as f64;
    let lx = good.iter().map(|p| p.0.ln()).sum::<f64>() / n;
    let ly = good.iter().map(|p| p.1.ln()).sum::<f64>() / n;
    let (x0, x1) = extent(good.iter().map(|p| p.0), true)?;
    let a = (ly - slope * lx).exp();
    Some(Series {
        label: Some(label.into()),
        points: power_law_line(a, slope, x0, x1, 20),
        mark: Mark::Dashed,
        color,
    })
}
