//! `walker.render`: a frame of a scenario at a time, from the headless renderer of `walker
//! headless`, as an RGB numpy array. The renderer (Bevy on wgpu; Mesa's CPU Vulkan driver
//! where there is no GPU) stays out of this module: it runs as a child process of the `walker`
//! command line. Why: one renderer per process is what Bevy and wgpu support well, a Python
//! process renders many frames, and the module stays small (no Bevy, `tests/architecture.rs`).
//! A run's frame needs the run as a scenario: `Episode.recording()` gives one.

use crate::scenario::scenario_arg;
use numpy::IntoPyArray;
use numpy::ndarray::Array3;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

static RENDERS: AtomicUsize = AtomicUsize::new(0);

/// The `walker` executable: `walker` (an argument), `$WALKER_BIN`, or `walker` on the `PATH`.
fn executable(given: Option<PathBuf>) -> PyResult<PathBuf> {
    let found = given
        .or_else(|| std::env::var_os("WALKER_BIN").map(PathBuf::from))
        .or_else(|| {
            std::env::var_os("PATH").and_then(|paths| {
                std::env::split_paths(&paths)
                    .map(|d| d.join("walker"))
                    .find(|p| p.is_file())
            })
        });
    match found {
        Some(p) if p.is_file() => Ok(p),
        Some(p) => Err(PyValueError::new_err(format!(
            "walker: {} is not the walker executable",
            p.display()
        ))),
        None => Err(PyRuntimeError::new_err(
            "render: needs the `walker` command line (cargo install --path app, or cargo build \
             --release and set WALKER_BIN=target/release/walker)",
        )),
    }
}

/// The frame of `scenario` at simulated time `t` (s), `height x width x 3` uint8 RGB: the
/// window's view (scene, panels, the teaching views named in `overlays`), rendered by `walker
/// headless`. `walker` is the executable (default `$WALKER_BIN`, then the `PATH`).
#[pyfunction]
#[pyo3(signature = (scenario, t = 0.0, width = 1280, height = 720, overlays = None, walker = None))]
pub fn render<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    t: f64,
    width: u32,
    height: u32,
    overlays: Option<Vec<String>>,
    walker: Option<PathBuf>,
) -> PyResult<Bound<'py, PyAny>> {
    let spec = scenario_arg(Some(scenario))?;
    if !(t.is_finite() && t >= 0.0) {
        return Err(PyValueError::new_err(format!(
            "t: must be a finite time >= 0 s (got {t})"
        )));
    }
    let exe = executable(walker)?;
    let dir = std::env::temp_dir().join(format!(
        "walker-render-{}-{}",
        std::process::id(),
        RENDERS.fetch_add(1, Ordering::Relaxed)
    ));
    // Written to `dir/scenario.toml`: its paths as read from there.
    let text = spec
        .to_toml_at(&dir.join("scenario.toml"))
        .map_err(PyValueError::new_err)?;
    let result = py.detach(|| render_in(&dir, &exe, &text, t, width, height, overlays));
    let _ = std::fs::remove_dir_all(&dir);
    let (w, h, rgb) = result?;
    Ok(Array3::from_shape_vec((h, w, 3), rgb)
        .expect("h x w x 3")
        .into_pyarray(py)
        .into_any())
}

fn render_in(
    dir: &Path,
    exe: &Path,
    scenario: &str,
    t: f64,
    width: u32,
    height: u32,
    overlays: Option<Vec<String>>,
) -> PyResult<(usize, usize, Vec<u8>)> {
    let io = |e: std::io::Error| PyRuntimeError::new_err(format!("render: {e}"));
    std::fs::create_dir_all(dir).map_err(io)?;
    let file = dir.join("scenario.toml");
    std::fs::write(&file, scenario).map_err(io)?;
    let frames = dir.join("frames");
    let mut cmd = std::process::Command::new(exe);
    cmd.arg("headless")
        .arg("--scenario")
        .arg(&file)
        .args(["--from", &t.to_string(), "--frames", "1"])
        .args(["--size", &format!("{width}x{height}")])
        .arg("--out")
        .arg(&frames);
    if let Some(views) = overlays.filter(|v| !v.is_empty()) {
        cmd.args(["--overlay", &views.join(",")]);
    }
    let out = cmd.output().map_err(io)?;
    if !out.status.success() {
        let message = String::from_utf8_lossy(&out.stderr);
        let message = message.trim().trim_start_matches("error: ");
        let err = if out.status.code() == Some(2) {
            PyValueError::new_err(message.to_string())
        } else {
            PyRuntimeError::new_err(format!("render: walker headless failed: {message}"))
        };
        return Err(err);
    }
    decode(&frames.join("frame_00000.png"))
}

/// An 8-bit RGB or RGBA PNG as RGB bytes.
fn decode(path: &Path) -> PyResult<(usize, usize, Vec<u8>)> {
    let err = |e: String| PyRuntimeError::new_err(format!("render: {}: {e}", path.display()));
    let file = std::fs::File::open(path).map_err(|e| err(e.to_string()))?;
    let mut reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .map_err(|e| err(e.to_string()))?;
    let mut buf = vec![
        0;
        reader
            .output_buffer_size()
            .ok_or_else(|| err("too large".into()))?
    ];
    let info = reader
        .next_frame(&mut buf)
        .map_err(|e| err(e.to_string()))?;
    let (w, h) = (info.width as usize, info.height as usize);
    let rgb = match (info.color_type, info.bit_depth) {
        (png::ColorType::Rgb, png::BitDepth::Eight) => buf[..w * h * 3].to_vec(),
        (png::ColorType::Rgba, png::BitDepth::Eight) => buf[..w * h * 4]
            .chunks_exact(4)
            .flat_map(|p| [p[0], p[1], p[2]])
            .collect(),
        other => return Err(err(format!("unexpected PNG format {other:?}"))),
    };
    Ok((w, h, rgb))
}
