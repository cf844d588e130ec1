//! A sweep's figures: over two of its numeric axes, a heatmap of the fraction of runs that
//! walked, one per value of the categorical axes (a controller, a gait), in the basin PNGs'
//! style (viridis, `crate::chart`), with the thesis' disturbances marked;
//! and a page with all of them side by side. The other axes (and a sampled axis' points in one
//! cell) are pooled: a cell's colour is the fraction of its runs that walked.

use super::spec::{Field, SweepSpec, Values};
use super::table::Point;
use crate::chart::{self as plot, Heatmap, Marker};
use crate::{Error, Result};

/// Width and height of one map (the comparison page's panels too).
pub const MAP_SIZE: (u32, u32) = (900, 640);
/// A sampled axis gets about this many runs per cell, in at most [`MAX_BINS`] bins.
const RUNS_PER_CELL: f64 = 4.0;
const MAX_BINS: usize = 100;
/// The comparison page holds at most this many maps (a 4x4 page).
pub const MAX_PANELS: usize = 16;

/// The thesis' disturbances, each as the fields it sets (the others nominal): where a map's
/// two axes can place one, it is ringed and labelled.
const THESIS_DISTURBANCES: [(&[(Field, f64)], &str); 5] = [
    (&[(Field::PushForce, 40.0)], "40 N push, thesis §4.6"),
    (&[(Field::PushForce, 20.0)], "20 N push, thesis §5"),
    (
        &[(Field::TorsoMassScale, 2.0)],
        "torso mass x2, thesis Table 6.1",
    ),
    (&[(Field::Dq5dot, -0.4)], "q5' -0.4 rad/s, thesis §3.7"),
    (&[(Field::Dq5, 0.1)], "q5 +0.1 rad, thesis Fig. 4.2"),
];

/// Per cell, `(walked, runs)`: `cells[row][col]`.
type Counts = Vec<Vec<(u64, u64)>>;

/// One written figure: its file name in the sweep's folder, and the PNG.
pub struct Figure {
    pub file: String,
    pub png: Vec<u8>,
}

/// The value of a field where a disturbance leaves it alone; `None` for fields without one
/// (a seed, a step count).
fn nominal(field: Field) -> Option<f64> {
    match field {
        Field::PushForce
        | Field::PushOnsetPhase
        | Field::NoisePercent
        | Field::Dq5
        | Field::Dq5dot
        | Field::PushDirection => Some(0.0),
        Field::TorsoMassScale => Some(1.0),
        _ => None,
    }
}

/// An axis label with its unit.
pub fn label(field: Field) -> &'static str {
    match field {
        Field::PushForce => "push force (N)",
        Field::PushDirection => "push direction (deg, 0 forward, 90 up)",
        Field::PushOnsetPhase => "push onset: phase s of the step",
        Field::PushDuration => "push duration (s)",
        Field::PushStep => "push step",
        Field::TorsoMassScale => "torso mass scale (plant / model)",
        Field::NoisePercent => "input noise (%)",
        Field::Seed => "seed",
        Field::Dq5 => "q5 offset (rad)",
        Field::Dq5dot => "q5' offset (rad/s)",
        Field::Steps => "steps",
        Field::Controller => "controller",
        Field::Gait => "gait",
        Field::Stride => "stride layer",
        Field::Lean => "lean layer",
        Field::Robot => "robot",
    }
}

/// How one plotted axis maps values to cells.
struct Bins {
    axis: usize,
    /// Centres of the first and last cells.
    range: (f64, f64),
    /// The lower edge of cell 0 and the cell width.
    lo: f64,
    width: f64,
    count: usize,
}

impl Bins {
    fn cell(&self, x: f64) -> usize {
        if self.count == 1 {
            return 0;
        }
        (((x - self.lo) / self.width).floor().max(0.0) as usize).min(self.count - 1)
    }
}

fn bins(spec: &SweepSpec, axis: usize, sampled_plotted: usize) -> Result<Bins> {
    let a = &spec.axes[axis];
    let name = a.field.name();
    match &a.values {
        Values::Numbers(v) => {
            let mut v = v.clone();
            v.sort_by(f64::total_cmp);
            v.dedup();
            let (first, last) = (v[0], v[v.len() - 1]);
            if v.len() == 1 {
                return Ok(Bins {
                    axis,
                    range: (first, first),
                    lo: first,
                    width: 1.0,
                    count: 1,
                });
            }
            let step = (last - first) / (v.len() - 1) as f64;
            let even = v
                .iter()
                .enumerate()
                .all(|(k, x)| (x - (first + step * k as f64)).abs() <= 1e-6 * (last - first));
            if !even {
                return Err(Error::Input(format!(
                    "--plot: the values of `{name}` are not evenly spaced (a map needs a regular \
                     grid; give them as from/to/count)"
                )));
            }
            Ok(Bins {
                axis,
                range: (first, last),
                lo: first - step / 2.0,
                width: step,
                count: v.len(),
            })
        }
        Values::Sampled { from, to } => {
            let n = spec.sampling.map_or(1, |s| s.n) as f64;
            let count = ((n / RUNS_PER_CELL)
                .powf(1.0 / sampled_plotted as f64)
                .floor() as usize)
                .clamp(1, MAX_BINS);
            let width = (to - from) / count as f64;
            Ok(Bins {
                axis,
                range: (from + width / 2.0, to - width / 2.0),
                lo: *from,
                width,
                count,
            })
        }
        Values::Names(_) => Err(Error::Input(format!(
            "--plot: `{name}` is categorical; a map's axes are numeric (each of its values \
             gets a map of its own)"
        ))),
    }
}

/// The two plotted axes: the ones named, or the first two numeric axes. `Ok(None)` when the
/// sweep has fewer than two numeric axes and none were named.
fn plotted(spec: &SweepSpec, names: Option<(&str, &str)>) -> Result<Option<(usize, usize)>> {
    let index = |n: &str| {
        spec.axes
            .iter()
            .position(|a| a.field.name() == n)
            .ok_or_else(|| {
                let all: Vec<_> = spec.axes.iter().map(|a| a.field.name()).collect();
                Error::Input(format!(
                    "--plot: `{n}` is not an axis of this sweep (its axes: {})",
                    all.join(", ")
                ))
            })
    };
    match names {
        Some((x, y)) => {
            let (x, y) = (index(x)?, index(y)?);
            if x == y {
                return Err(Error::Input("--plot: name two different axes, X,Y".into()));
            }
            Ok(Some((x, y)))
        }
        None => {
            let numeric: Vec<usize> = (0..spec.axes.len())
                .filter(|&i| !spec.axes[i].field.categorical())
                .collect();
            Ok((numeric.len() >= 2).then(|| (numeric[0], numeric[1])))
        }
    }
}

/// Checks the axes `--plot` names before any run: both axes of the spec, numeric, on a
/// regular grid (or sampled).
pub fn check_axes(spec: &SweepSpec, names: (&str, &str)) -> Result<()> {
    let (x, y) = plotted(spec, Some(names))?.expect("named axes");
    let sampled = [x, y]
        .iter()
        .filter(|&&i| spec.axes[i].grid_len().is_none())
        .count();
    bins(spec, x, sampled)?;
    bins(spec, y, sampled)?;
    Ok(())
}

/// A file-name-safe form of a map's label.
fn slug(label: &str) -> String {
    let mut s: String = label
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '.' {
                c.to_ascii_lowercase()
            } else {
                '-'
            }
        })
        .collect();
    while s.contains("--") {
        s = s.replace("--", "-");
    }
    s.trim_matches('-').to_string()
}

/// The maps (and, with more than one, the comparison page) of the sweep whose every run is
/// `points`, over the axes `names` (default: the first two numeric axes). No figure for a
/// sweep of fewer than two numeric axes.
pub fn figures(
    spec: &SweepSpec,
    points: &[Point],
    names: Option<(&str, &str)>,
) -> Result<Vec<Figure>> {
    let Some((xi, yi)) = plotted(spec, names)? else {
        return Ok(Vec::new());
    };
    let sampled = [xi, yi]
        .iter()
        .filter(|&&i| spec.axes[i].grid_len().is_none())
        .count();
    let (bx, by) = (bins(spec, xi, sampled)?, bins(spec, yi, sampled)?);
    let categorical: Vec<usize> = (0..spec.axes.len())
        .filter(|&i| spec.axes[i].field.categorical())
        .collect();
    // Maps in the order their first run comes: the spec's order of the categorical values.
    let mut maps: Vec<(String, Counts)> = Vec::new();
    for p in points {
        let label = categorical
            .iter()
            .map(|&i| p.values[i].name().to_string())
            .collect::<Vec<_>>()
            .join(", ");
        let at = match maps.iter().position(|m| m.0 == label) {
            Some(k) => k,
            None => {
                maps.push((label, vec![vec![(0, 0); bx.count]; by.count]));
                maps.len() - 1
            }
        };
        let (c, r) = (
            bx.cell(p.values[bx.axis].number()),
            by.cell(p.values[by.axis].number()),
        );
        let cell = &mut maps[at].1[r][c];
        cell.0 += u64::from(p.walked);
        cell.1 += 1;
    }
    let (fx, fy) = (spec.axes[xi].field, spec.axes[yi].field);
    let marks: Vec<Marker> = THESIS_DISTURBANCES
        .iter()
        .filter_map(|(sets, text)| {
            let value = |f: Field| {
                sets.iter()
                    .find(|s| s.0 == f)
                    .map(|s| (s.1, true))
                    .or_else(|| nominal(f).map(|v| (v, false)))
            };
            let ((x, set_x), (y, set_y)) = (value(fx)?, value(fy)?);
            (set_x || set_y).then(|| Marker {
                x,
                y,
                label: text.to_string(),
            })
        })
        .collect();
    let extra = spec
        .push
        .filter(|_| fx.name().starts_with("push.") || fy.name().starts_with("push."))
        .map(|p| {
            if p.whole_step {
                format!(", push through step {}", p.step)
            } else {
                format!(", push {} s in step {}", p.duration_s, p.step)
            }
        })
        .unwrap_or_default();
    let heatmaps: Vec<(String, Heatmap)> = maps
        .into_iter()
        .map(|(name, cells)| {
            let (walked, runs) = cells
                .iter()
                .flatten()
                .fold((0, 0), |(w, n), c| (w + c.0, n + c.1));
            let title = format!(
                "{}: {:.0} % of {runs} runs walk {} steps{extra}",
                if name.is_empty() {
                    spec.base.controller.as_str()
                } else {
                    name.as_str()
                },
                100.0 * walked as f64 / runs.max(1) as f64,
                spec.base.steps,
            );
            let heat = Heatmap {
                title,
                x_label: label(fx).into(),
                y_label: label(fy).into(),
                x_range: bx.range,
                y_range: by.range,
                cells: cells
                    .iter()
                    .map(|row| {
                        row.iter()
                            .map(|&(w, n)| (100.0 * w as f64 / n.max(1) as f64).round() as u32)
                            .collect()
                    })
                    .collect(),
                max_value: 100,
                colorbar_label: "% of runs that walked".into(),
                highlight: None,
                marks: marks.clone(),
            };
            (name, heat)
        })
        .collect();
    let bad = |e: plot::PlotError| Error::Analysis(e.to_string());
    let (w, h) = MAP_SIZE;
    let mut out = Vec::new();
    for (name, heat) in &heatmaps {
        out.push(Figure {
            file: match slug(name).as_str() {
                "" => "_map.png".to_string(),
                s => format!("_map-{s}.png"),
            },
            png: plot::heatmap_png(heat, w, h).map_err(bad)?,
        });
    }
    if heatmaps.len() > 1 {
        let page: Vec<Heatmap> = heatmaps
            .into_iter()
            .take(MAX_PANELS)
            .map(|(_, h)| h)
            .collect();
        let cols = (page.len() as f64).sqrt().ceil() as usize;
        let rows = page.len().div_ceil(cols);
        out.push(Figure {
            file: "_comparison.png".into(),
            png: plot::heatmaps_png(&page, cols, w * cols as u32, h * rows as u32).map_err(bad)?,
        });
    }
    Ok(out)
}

/// Names `X,Y` of `--plot` as a pair.
pub fn parse_plot(text: &str) -> Result<(String, String)> {
    match text.split_once(',') {
        Some((x, y)) if !x.trim().is_empty() && !y.trim().is_empty() => {
            Ok((x.trim().to_string(), y.trim().to_string()))
        }
        _ => Err(Error::Input(format!(
            "--plot must name two axes as X,Y, e.g. push.force,push.onset_phase (got `{text}`)"
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slugs_are_file_names() {
        assert_eq!(slug("ctpd-sat"), "ctpd-sat");
        assert_eq!(
            slug("mpc-plus, assets/gaits/hzd-0.5.json"),
            "mpc-plus-assets-gaits-hzd-0.5.json"
        );
        assert_eq!(slug(""), "");
    }

    #[test]
    fn bins_cover_the_range() {
        let b = Bins {
            axis: 0,
            range: (-80.0, 80.0),
            lo: -82.0,
            width: 4.0,
            count: 41,
        };
        assert_eq!(b.cell(-80.0), 0);
        assert_eq!(b.cell(80.0), 40);
        assert_eq!(b.cell(0.0), 20);
        assert_eq!(b.cell(1e9), 40);
        assert_eq!(b.cell(-1e9), 0);
    }
}
