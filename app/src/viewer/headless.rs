//! Off-screen rendering: the camera and its egui context draw into an `Image`; frames are read
//! back with `Screenshot::image` and, on a background thread, written as PNG (atomically) and
//! encoded into the GIF or APNG animation.

use super::resources::{FrameClock, Headless, OffscreenTarget};
use bevy::prelude::*;
use bevy::render::render_resource::{PipelineCache, TextureFormat, TextureUsages};
use bevy::render::view::screenshot::{Screenshot, ScreenshotCaptured};
use bevy::render::{Render, RenderApp, RenderSystems};
use std::path::PathBuf;
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::{Arc, Mutex, mpsc};
use std::time::Instant;
use walker_sim::animation::{Animation, Format};

/// Warm-up frames before the first capture (shaders compile during the first ~10).
const WARMUP_FRAMES: u32 = 30;

/// What a headless run did, for the command line.
#[derive(Debug, Clone, Default)]
pub struct Report {
    /// PNG frames written.
    pub written: Vec<PathBuf>,
    /// Animations written.
    pub animations: Vec<Written>,
    /// Frames of an earlier, longer render in the same folder, removed.
    pub removed_stale: usize,
    /// Frames rendered per second of wall-clock time after the warm-up.
    pub fps: f64,
    pub error: Option<String>,
}

/// One animation written.
#[derive(Debug, Clone)]
pub struct Written {
    pub path: PathBuf,
    pub format: Format,
    pub frames: u32,
    /// Of them, frames dropped to keep time (a GIF frame shows for at least 2 cs).
    pub dropped: u32,
    /// Frames encoded per second of the encoder's own time.
    pub encode_fps: f64,
}

/// Shared with the app so the caller can read the report after `run`.
#[derive(Clone, Default)]
pub struct ReportHandle {
    report: Arc<Mutex<Report>>,
    writer: Arc<Mutex<Option<std::thread::JoinHandle<()>>>>,
}

impl ReportHandle {
    /// Waits for the frame writer to finish (the app, and with it the frame queue, must be
    /// gone) and returns the report.
    pub fn take(&self) -> Report {
        if let Some(h) = self.writer.lock().expect("writer lock").take() {
            let _ = h.join();
        }
        std::mem::take(&mut *self.report.lock().expect("report lock"))
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Report> {
        self.report.lock().expect("report lock")
    }
}

#[derive(Resource, Clone, Default)]
struct PipelinesSettled(Arc<AtomicU32>);

#[derive(Resource, Clone, Default)]
struct Saved(Arc<AtomicU32>);

/// Frames queued for the PNG thread; a bounded queue, so a renderer faster than the encoder
/// waits instead of holding every frame in memory.
const QUEUED_FRAMES: usize = 4;

/// A frame for the writer: where its PNG goes (if anywhere), its size and RGBA bytes.
type Frame = (Option<PathBuf>, u32, u32, Vec<u8>);

#[derive(Resource)]
struct FrameWriter(mpsc::SyncSender<Frame>);

#[derive(Resource)]
struct Progress(indicatif::ProgressBar);

#[derive(Resource, Default)]
struct Capture {
    warm: u32,
    next: u32,
    requested: u32,
    first: Option<Instant>,
    waiting: u32,
}

#[derive(Resource, Clone)]
struct Shared(ReportHandle);

pub fn install(app: &mut App, opts: Headless) -> ReportHandle {
    let report = ReportHandle::default();
    let settled = PipelinesSettled::default();
    let saved = Saved::default();
    let (tx, rx) = mpsc::sync_channel::<Frame>(QUEUED_FRAMES);
    let (saved_thread, report_thread, opts_thread) =
        (saved.0.clone(), report.clone(), opts.clone());
    let handle =
        std::thread::spawn(move || write_frames(rx, &opts_thread, &saved_thread, &report_thread));
    *report.writer.lock().expect("writer lock") = Some(handle);
    let bar = if opts.progress {
        let bar = indicatif::ProgressBar::new(opts.frames as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "rendering {bar:40} {pos}/{len} frames, {per_sec}, {eta} left",
            )
            .expect("progress template"),
        );
        bar
    } else {
        indicatif::ProgressBar::hidden()
    };
    app.insert_resource(opts)
        .insert_resource(settled.clone())
        .insert_resource(saved)
        .insert_resource(FrameWriter(tx))
        .insert_resource(Progress(bar))
        .insert_resource(Shared(report.clone()))
        .init_resource::<Capture>()
        .add_systems(PreStartup, create_target)
        .add_systems(Update, drive_capture);
    app.sub_app_mut(RenderApp)
        .insert_resource(settled)
        .add_systems(Render, watch_pipelines.after(RenderSystems::Render));
    report
}

/// The writer thread: each frame to its PNG and into the animations; the animations are
/// finished (moved into place) when the queue closes with the app. The first error stops
/// further writing and is reported.
fn write_frames(
    rx: mpsc::Receiver<Frame>,
    opts: &Headless,
    saved: &AtomicU32,
    report: &ReportHandle,
) {
    let captured = opts.frames.div_ceil(opts.every);
    let animation_fps = opts.fps / opts.every as f64;
    let mut animations = Vec::new();
    for (what, path, format) in [
        ("--gif", &opts.gif, Format::Gif),
        ("--apng", &opts.apng, Format::Apng),
    ] {
        if let Some(path) = path {
            match Animation::create(
                what,
                path,
                format,
                (opts.width, opts.height),
                animation_fps,
                captured,
            ) {
                Ok(a) => animations.push((path.clone(), format, a)),
                Err(e) => report.lock().error = Some(e.to_string()),
            }
        }
    }
    for (png, w, h, rgba) in rx {
        if report.lock().error.is_none() {
            let result = match &png {
                Some(path) => rgba_to_rgb(&rgba, w, h)
                    .and_then(|rgb| encode_png(&rgb))
                    .map_err(|e| format!("cannot encode {}: {e:#}", path.display()))
                    .and_then(|bytes| {
                        walker_sim::files::write_atomic("--out", path, &bytes)
                            .map_err(|e| e.to_string())
                    }),
                None => Ok(()),
            };
            let result = result.and_then(|()| {
                animations.iter_mut().try_for_each(|(path, _, a)| {
                    a.push(&rgba)
                        .map_err(|e| format!("cannot encode {}: {e}", path.display()))
                })
            });
            let mut r = report.lock();
            match (result, png) {
                (Ok(()), Some(path)) => r.written.push(path),
                (Ok(()), None) => {}
                (Err(e), _) => r.error = Some(e),
            }
        }
        saved.fetch_add(1, Ordering::SeqCst);
    }
    if report.lock().error.is_some() {
        return;
    }
    for (path, format, a) in animations {
        let (frames, dropped, encode_fps) = (a.frames(), a.dropped(), a.encode_fps());
        let result = a.finish();
        let mut r = report.lock();
        match result {
            Ok(()) => r.animations.push(Written {
                path,
                format,
                frames,
                dropped,
                encode_fps,
            }),
            Err(e) => r.error = Some(e.to_string()),
        }
    }
}

/// Drops the (opaque) alpha channel of a frame read back from the GPU.
fn rgba_to_rgb(rgba: &[u8], w: u32, h: u32) -> anyhow::Result<image::RgbImage> {
    anyhow::ensure!(
        rgba.len() == (w * h * 4) as usize,
        "frame of unexpected size"
    );
    let rgb: Vec<u8> = rgba
        .chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    image::RgbImage::from_raw(w, h, rgb).ok_or_else(|| anyhow::anyhow!("frame of unexpected size"))
}

/// Encodes an RGB image as PNG bytes, favouring speed over size (frames are many).
pub fn encode_png(img: &image::RgbImage) -> anyhow::Result<Vec<u8>> {
    use image::ImageEncoder;
    use image::codecs::png::{CompressionType, FilterType, PngEncoder};
    let mut bytes = Vec::new();
    PngEncoder::new_with_quality(&mut bytes, CompressionType::Fast, FilterType::Up).write_image(
        img.as_raw(),
        img.width(),
        img.height(),
        image::ExtendedColorType::Rgb8,
    )?;
    Ok(bytes)
}

fn watch_pipelines(cache: Res<PipelineCache>, settled: Res<PipelinesSettled>) {
    if cache.waiting_pipelines().next().is_none() {
        settled.0.fetch_add(1, Ordering::SeqCst);
    } else {
        settled.0.store(0, Ordering::SeqCst);
    }
}

fn create_target(
    mut commands: Commands,
    mut images: ResMut<Assets<Image>>,
    opts: Res<Headless>,
    mut clock: ResMut<FrameClock>,
) {
    let mut image =
        Image::new_target_texture(opts.width, opts.height, TextureFormat::Rgba8UnormSrgb, None);
    image.texture_descriptor.usage |= TextureUsages::COPY_SRC;
    commands.insert_resource(OffscreenTarget(images.add(image)));
    clock.hold = true;
}

#[allow(clippy::too_many_arguments)]
fn drive_capture(
    mut commands: Commands,
    opts: Res<Headless>,
    target: Res<OffscreenTarget>,
    settled: Res<PipelinesSettled>,
    saved: Res<Saved>,
    shared: Res<Shared>,
    mut state: ResMut<Capture>,
    mut clock: ResMut<FrameClock>,
    progress: Res<Progress>,
    mut exit: MessageWriter<AppExit>,
) {
    if clock.hold {
        state.warm += 1;
        // One throw-away capture so the screenshot pipeline is compiled before frame 0.
        if state.warm == 5 {
            commands.spawn(Screenshot::image(target.0.clone()));
        }
        if state.warm < WARMUP_FRAMES || settled.0.load(Ordering::SeqCst) < 10 {
            if state.warm > 5000 {
                shared.0.lock().error = Some("shaders never finished compiling".into());
                exit.write(AppExit::error());
            }
            return;
        }
        clock.hold = false;
        state.first = Some(Instant::now());
    }
    if state.next < opts.frames {
        let i = state.next;
        state.next += 1;
        progress.0.set_position(state.next as u64);
        if i.is_multiple_of(opts.every) {
            state.requested += 1;
            let path = opts
                .out
                .as_ref()
                .map(|d| d.join(format!("frame_{i:05}.png")));
            commands.spawn(Screenshot::image(target.0.clone())).observe(
                move |captured: On<ScreenshotCaptured>,
                      writer: Res<FrameWriter>,
                      saved: Res<Saved>| {
                    let img = &captured.image;
                    match &img.data {
                        Some(data) => {
                            let _ = writer.0.send((
                                path.clone(),
                                img.width(),
                                img.height(),
                                data.clone(),
                            ));
                        }
                        None => {
                            saved.0.fetch_add(1, Ordering::SeqCst);
                        }
                    }
                },
            );
        }
        return;
    }
    state.waiting += 1;
    if saved.0.load(Ordering::SeqCst) >= state.requested {
        let secs = state.first.map_or(0.0, |t| t.elapsed().as_secs_f64());
        progress.0.finish_and_clear();
        let mut r = shared.0.lock();
        r.fps = opts.frames as f64 / secs.max(1e-9);
        r.written.sort();
        let failed = r.error.is_some();
        drop(r);
        exit.write(if failed {
            AppExit::error()
        } else {
            AppExit::Success
        });
    } else if state.waiting > 5000 {
        shared.0.lock().error = Some("frames never arrived from the GPU".into());
        exit.write(AppExit::error());
    }
}
