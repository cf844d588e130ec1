//! The figures of the analyses, drawn with [`crate::chart`]: the zero dynamics of a
//! gait (V_zero(θ) and the restricted Poincaré map, thesis 3.46–3.50) and the basin of
//! attraction (thesis Fig. 6.1).

use crate::chart::{self as plot, Heatmap, Marker, Panel, PlotError, Series};
use walker_control::gait::zero_dynamics::ZeroDynamics;
use walker_control::stability::basin::Basin;

const BLUE: (u8, u8, u8) = (40, 90, 200);
const RED: (u8, u8, u8) = (200, 60, 50);
const GREY: (u8, u8, u8) = (120, 120, 120);

/// V_zero(θ) (3.46) beside ρ(ζ) = δ²ζ − V_zero(θ-) (3.48) against the identity, with the fixed
/// point ζ* (3.50), as a `width` x `height` PNG.
pub fn zero_dynamics(
    zd: &ZeroDynamics,
    gait_name: &str,
    width: u32,
    height: u32,
) -> Result<Vec<u8>, PlotError> {
    let v: Vec<(f64, f64)> = zd
        .theta
        .iter()
        .copied()
        .zip(zd.v_zero.iter().copied())
        .collect();
    let has_fixed_point = zd.zeta_star.is_finite() && zd.zeta_star > 0.0;
    let zmax = if has_fixed_point {
        2.0 * zd.zeta_star
    } else {
        1000.0
    };
    let zs: Vec<f64> = (0..=100).map(|i| zmax * i as f64 / 100.0).collect();
    let rho: Vec<(f64, f64)> = zs.iter().map(|&z| (z, zd.rho(z))).collect();
    let identity: Vec<(f64, f64)> = zs.iter().map(|&z| (z, z)).collect();
    let markers = if has_fixed_point {
        vec![Marker {
            x: zd.zeta_star,
            y: zd.zeta_star,
            label: format!("ζ* = {:.1}", zd.zeta_star),
        }]
    } else {
        vec![]
    };
    let line = |name: &str, points, color| Series {
        name: name.into(),
        points,
        color,
        markers: false,
    };
    let panels = [
        Panel {
            title: format!(
                "V_zero(θ), gait {gait_name}: V(θ-) = {:.1}, V_max = {:.1}",
                zd.v_zero_minus, zd.v_zero_max
            ),
            x_label: "phase θ (rad)".into(),
            y_label: "V_zero".into(),
            series: vec![line("V_zero", v, BLUE)],
            markers: vec![],
        },
        Panel {
            title: format!(
                "restricted map ρ(ζ) = δ²ζ − V(θ-), δ² = {:.4}",
                zd.delta_zero_sq
            ),
            x_label: "ζ at step k (pre-impact)".into(),
            y_label: "ζ at step k+1".into(),
            series: vec![line("ρ(ζ)", rho, RED), line("ζ (identity)", identity, GREY)],
            markers,
        },
    ];
    plot::line_charts_png(&panels, width, height)
}

/// Steps completed before the fall over the (q5, q5') offsets, the nominal point ringed, as a
/// `width` x `height` PNG.
pub fn basin(
    basin: &Basin,
    controller: &str,
    width: u32,
    height: u32,
) -> Result<Vec<u8>, PlotError> {
    let spec = &basin.spec;
    let heat = Heatmap {
        title: format!(
            "Basin of attraction: {controller}, {} steps ({:.0} % walk)",
            spec.steps,
            100.0 * basin.fraction_walked()
        ),
        x_label: "q5 offset (rad)".into(),
        y_label: "q5' offset (rad/s)".into(),
        x_range: spec.q5_range,
        y_range: spec.dq5dot_range,
        cells: basin.steps_grid(),
        max_value: spec.steps as u32,
        colorbar_label: "steps before fall".into(),
        highlight: Some((0.0, 0.0)),
        marks: Vec::new(),
    };
    plot::heatmap_png(&heat, width, height)
}
