//! Animations of rendered frames: GIF (`walker headless --gif`, the window's **record GIF**)
//! and APNG (`--apng`). The renderer hands over RGBA frames one by one; they are encoded as
//! they come, in memory bounded by two frames.
//!
//! **GIF.** A GIF frame holds at most 256 colours, so each frame is quantised on its own
//! (NeuQuant, `color_quant`, over the pixels that changed) into a local palette of 255 colours
//! plus one transparent index. Pixels equal to the previous frame's are transparent and the
//! frame is cropped to the rectangle that changed: the panel's static text costs nothing after
//! the first frame, and the palette is spent on what moves (the walker, the plot lines). A
//! frame with at most 255 distinct colours in its changed region gets them exactly. Delays
//! are whole centiseconds (the format's unit): frame k starts at `k / fps` rounded to the
//! centisecond, and shows until the next frame written, so the delays add up to the clip's
//! duration (4 cs each at 25 fps; 3, 3, 4 cs at 30 fps). Browsers show a delay under 2 cs as
//! 10 cs, so no frame is shown for less than 2 cs: above 50 fps, a frame that would start
//! less than 2 cs after the one before is dropped and that one shows longer (at 100 fps every
//! other frame is kept, at 1000 fps every twentieth), and the GIF plays in real time.
//!
//! **APNG** keeps every colour exactly (no palette), at a larger size; its delay is `1/fps` as
//! an exact fraction.
//!
//! Why not `gifski` (smaller files, better dithering): it depends on libimagequant, whose
//! licence (GPL-3.0) differs from ours. `image`'s GIF encoder quantises each full frame with
//! NeuQuant at its slowest setting, ten times slower than the encode budget (faster than the
//! render).

use crate::error::{Error, Result};
use crate::files::Output;
use color_quant::NeuQuant;
use std::io::Write;
use std::path::Path;
use std::time::{Duration, Instant};

/// Which kind of animation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Gif,
    Apng,
}

impl Format {
    pub fn name(self) -> &'static str {
        match self {
            Format::Gif => "GIF",
            Format::Apng => "APNG",
        }
    }
}

/// NeuQuant's largest sampling factor (1 looks at every pixel, 30 at every 30th, its
/// maximum).
const SAMPLE_FACTOR: i32 = 30;
/// The transparent index of every GIF frame; the palette is the 255 before it.
const TRANSPARENT: u8 = 255;

/// An animation being written to a file: [`Animation::create`], a [`Animation::push`] per
/// frame, then [`Animation::finish`] (the file appears only then, atomically).
pub struct Animation {
    encoder: Encoder,
    width: u32,
    height: u32,
    fps: f64,
    frames: u32,
    /// Wall-clock time spent encoding (the bench's encode rate).
    busy: Duration,
    what: String,
    path: String,
}

enum Encoder {
    Gif {
        encoder: gif::Encoder<Output>,
        /// The last frame written (what the pending one is drawn over).
        written: Option<Vec<u8>>,
        /// The pending frame's pixels (what the next one is drawn over once it is written).
        previous: Option<Vec<u8>>,
        /// The last frame kept, encoded, and its start (cs): written when the next one comes
        /// at least [`GIF_MIN_DELAY_CS`] later (its delay then known) or at the end. A frame
        /// that comes sooner takes its place (and its start): the newest picture is kept,
        /// so a clip's last frames (a fall's banner) are never the ones dropped.
        pending: Option<(gif::Frame<'static>, i64)>,
        /// Frames dropped to keep time.
        dropped: u32,
    },
    Apng {
        writer: png::Writer<Shared>,
        out: Shared,
    },
}

/// The file behind the APNG writer (`png::Writer` does not hand its writer back).
#[derive(Clone)]
struct Shared(std::sync::Arc<std::sync::Mutex<Option<Output>>>);

impl Write for Shared {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        match self.0.lock().expect("output lock").as_mut() {
            Some(out) => out.write(buf),
            None => Err(std::io::Error::other("the animation is finished")),
        }
    }

    fn flush(&mut self) -> std::io::Result<()> {
        match self.0.lock().expect("output lock").as_mut() {
            Some(out) => out.flush(),
            None => Ok(()),
        }
    }
}

/// The shortest delay a GIF frame is given (cs): browsers show 0 and 1 cs as 10 cs.
pub const GIF_MIN_DELAY_CS: i64 = 2;

/// When frame `k` of an animation at `fps` starts, in whole centiseconds (rounded).
pub fn gif_start_cs(k: u32, fps: f64) -> i64 {
    (k as f64 * 100.0 / fps).round() as i64
}

/// `1/fps` as a fraction `num/den` of seconds with both in `u16` (APNG's frame delay).
pub fn apng_delay(fps: f64) -> (u16, u16) {
    // fps is in [10, 1000] with at most three decimals that matter.
    let (mut num, mut den) = (1000u64, (fps * 1000.0).round() as u64);
    let g = gcd(num, den);
    (num, den) = (num / g, den / g);
    while den > u16::MAX as u64 {
        num = num.div_ceil(2);
        den /= 2;
    }
    (num as u16, den as u16)
}

fn gcd(a: u64, b: u64) -> u64 {
    if b == 0 { a } else { gcd(b, a % b) }
}

impl Animation {
    /// Starts an animation of `frames` frames of `width`x`height` at `fps` in `path` (`what`
    /// names the option in errors). Nothing is written to `path` until [`Animation::finish`].
    pub fn create(
        what: &str,
        path: &Path,
        format: Format,
        (width, height): (u32, u32),
        fps: f64,
        frames: u32,
    ) -> Result<Animation> {
        let out = Output::create(what, path)?;
        let fail = |e: String| Error::Write {
            what: what.to_string(),
            path: path.display().to_string(),
            message: e,
        };
        let encoder = match format {
            Format::Gif => {
                let (w, h) = (
                    u16::try_from(width).map_err(|_| fail("wider than a GIF can be".into()))?,
                    u16::try_from(height).map_err(|_| fail("taller than a GIF can be".into()))?,
                );
                let mut encoder =
                    gif::Encoder::new(out, w, h, &[]).map_err(|e| fail(e.to_string()))?;
                encoder
                    .set_repeat(gif::Repeat::Infinite)
                    .map_err(|e| fail(e.to_string()))?;
                Encoder::Gif {
                    encoder,
                    written: None,
                    previous: None,
                    pending: None,
                    dropped: 0,
                }
            }
            Format::Apng => {
                let shared = Shared(std::sync::Arc::new(std::sync::Mutex::new(Some(out))));
                let mut e = png::Encoder::new(shared.clone(), width, height);
                e.set_color(png::ColorType::Rgb);
                e.set_depth(png::BitDepth::Eight);
                e.set_compression(png::Compression::Fast);
                e.set_animated(frames.max(1), 0)
                    .map_err(|e| fail(e.to_string()))?;
                let (num, den) = apng_delay(fps);
                e.set_frame_delay(num, den)
                    .map_err(|e| fail(e.to_string()))?;
                Encoder::Apng {
                    writer: e.write_header().map_err(|e| fail(e.to_string()))?,
                    out: shared,
                }
            }
        };
        Ok(Animation {
            encoder,
            width,
            height,
            fps,
            frames: 0,
            busy: Duration::ZERO,
            what: what.to_string(),
            path: path.display().to_string(),
        })
    }

    /// Frames pushed so far.
    pub fn frames(&self) -> u32 {
        self.frames
    }

    /// Frames dropped so far to keep time (a GIF above 50 fps; never an APNG).
    pub fn dropped(&self) -> u32 {
        match &self.encoder {
            Encoder::Gif { dropped, .. } => *dropped,
            Encoder::Apng { .. } => 0,
        }
    }

    /// Frames encoded per second of encoding time.
    pub fn encode_fps(&self) -> f64 {
        self.frames as f64 / self.busy.as_secs_f64().max(1e-9)
    }

    /// Adds one frame (RGBA, row by row, alpha ignored: frames are opaque).
    pub fn push(&mut self, rgba: &[u8]) -> std::result::Result<(), String> {
        let (w, h) = (self.width as usize, self.height as usize);
        if rgba.len() != w * h * 4 {
            return Err(format!(
                "frame of {} bytes, expected {w}x{h} RGBA",
                rgba.len()
            ));
        }
        let begin = Instant::now();
        let k = self.frames;
        match &mut self.encoder {
            Encoder::Gif {
                encoder,
                written,
                previous,
                pending,
                dropped,
            } => {
                let start = gif_start_cs(k, self.fps);
                let from = match pending.take() {
                    // Too soon after the pending frame: this newer picture replaces it.
                    Some((_, from)) if start - from < GIF_MIN_DELAY_CS => {
                        *dropped += 1;
                        from
                    }
                    Some((mut frame, from)) => {
                        frame.delay = (start - from).min(u16::MAX as i64) as u16;
                        encoder.write_frame(&frame).map_err(|e| e.to_string())?;
                        std::mem::swap(written, previous);
                        start
                    }
                    None => start,
                };
                *pending = Some((gif_frame(rgba, written.as_deref(), w, h), from));
                match previous {
                    Some(p) => p.copy_from_slice(rgba),
                    None => *previous = Some(rgba.to_vec()),
                }
            }
            Encoder::Apng { writer, .. } => {
                let rgb: Vec<u8> = rgba
                    .chunks_exact(4)
                    .flat_map(|p| [p[0], p[1], p[2]])
                    .collect();
                writer.write_image_data(&rgb).map_err(|e| e.to_string())?;
            }
        }
        self.busy += begin.elapsed();
        self.frames += 1;
        Ok(())
    }

    /// Ends the animation and moves the file into place.
    pub fn finish(self) -> Result<()> {
        let fail = |message: String| Error::Write {
            what: self.what.clone(),
            path: self.path.clone(),
            message,
        };
        let out = match self.encoder {
            Encoder::Gif {
                mut encoder,
                pending,
                ..
            } => {
                // The last frame shows until the end of the clip (at least 1 cs).
                if let Some((mut frame, from)) = pending {
                    let end = gif_start_cs(self.frames, self.fps);
                    frame.delay = (end - from).clamp(1, u16::MAX as i64) as u16;
                    encoder
                        .write_frame(&frame)
                        .map_err(|e| fail(e.to_string()))?;
                }
                encoder.into_inner().map_err(|e| fail(e.to_string()))?
            }
            Encoder::Apng { writer, out } => {
                writer.finish().map_err(|e| {
                    fail(format!(
                        "{e} (the animation has fewer frames than announced)"
                    ))
                })?;
                let taken = out.0.lock().expect("output lock").take();
                taken.ok_or_else(|| fail("written twice".into()))?
            }
        };
        out.commit()
    }
}

/// A colour's index in a frame's palette.
type IndexOf = dyn Fn([u8; 3]) -> u8;

/// One GIF frame: the rectangle that differs from `previous`, quantised to a local palette,
/// unchanged pixels transparent.
/// Its delay is set when it is written.
fn gif_frame(rgba: &[u8], previous: Option<&[u8]>, w: usize, h: usize) -> gif::Frame<'static> {
    let px = |i: usize| [rgba[4 * i], rgba[4 * i + 1], rgba[4 * i + 2]];
    let changed = |i: usize| previous.is_none_or(|p| p[4 * i..4 * i + 3] != rgba[4 * i..4 * i + 3]);
    // The changed rectangle.
    let (mut x0, mut y0, mut x1, mut y1) = (w, h, 0, 0);
    for y in 0..h {
        for x in 0..w {
            if changed(y * w + x) {
                x0 = x0.min(x);
                x1 = x1.max(x + 1);
                y0 = y0.min(y);
                y1 = y1.max(y + 1);
            }
        }
    }
    if x0 >= x1 {
        // Nothing changed: one transparent pixel holds the delay.
        return gif::Frame {
            width: 1,
            height: 1,
            transparent: Some(TRANSPARENT),
            palette: Some(vec![0; 256 * 3]),
            buffer: vec![TRANSPARENT].into(),
            ..gif::Frame::default()
        };
    }
    let (fw, fh) = (x1 - x0, y1 - y0);
    let region = || (y0..y1).flat_map(move |y| (x0..x1).map(move |x| y * w + x));
    // The palette: the distinct changed colours if they fit, else NeuQuant's 255.
    let mut exact = ColourSet::default();
    for i in region().filter(|&i| changed(i)) {
        if !exact.insert(px(i)) {
            break;
        }
    }
    let (palette, index): (Vec<u8>, Box<IndexOf>) = if !exact.full {
        let mut palette: Vec<u8> = exact.colours.iter().flatten().copied().collect();
        palette.resize(256 * 3, 0);
        (palette, Box::new(move |c| exact.index(c)))
    } else {
        let sample: Vec<u8> = region()
            .filter(|&i| changed(i))
            .flat_map(|i| {
                let [r, g, b] = px(i);
                [r, g, b, 255]
            })
            .collect();
        // NeuQuant learns from about 10 000 of the changed pixels (all of a smaller region):
        // its training is the encoder's main cost, and on the walker's frames 50 000 samples
        // quantise no better (mean error 0.07-0.10/255 either way) at 1.5x the time.
        let factor = (sample.len() as i32 / 4 / 10_000).clamp(1, SAMPLE_FACTOR);
        let nq = NeuQuant::new(factor, TRANSPARENT as usize, &sample);
        let mut palette = nq.color_map_rgb();
        palette.resize(256 * 3, 0);
        // Colours repeat across a frame (flat fills, the same anti-aliased edge): look each up
        // once, in a table over 6 bits per channel.
        let table = std::cell::RefCell::new(vec![u16::MAX; 1 << 18]);
        (
            palette,
            Box::new(move |[r, g, b]: [u8; 3]| {
                let key = ((r as usize >> 2) << 12) | ((g as usize >> 2) << 6) | (b as usize >> 2);
                let mut t = table.borrow_mut();
                if t[key] == u16::MAX {
                    t[key] = nq.index_of(&[r, g, b, 255]) as u16;
                }
                t[key] as u8
            }),
        )
    };
    let buffer: Vec<u8> = region()
        .map(|i| {
            if changed(i) {
                index(px(i))
            } else {
                TRANSPARENT
            }
        })
        .collect();
    gif::Frame {
        dispose: gif::DisposalMethod::Keep,
        transparent: Some(TRANSPARENT),
        left: x0 as u16,
        top: y0 as u16,
        width: fw as u16,
        height: fh as u16,
        palette: Some(palette),
        buffer: buffer.into(),
        ..gif::Frame::default()
    }
}

/// Up to 255 distinct colours, by open addressing (a frame's changed pixels are many; a
/// general-purpose hash map would cost more than the rest of the encoding).
struct ColourSet {
    /// Packed colour + 1 (0 is empty) and its index, in 1024 slots.
    slots: Vec<(u32, u8)>,
    colours: Vec<[u8; 3]>,
    /// More than 255 colours were offered.
    full: bool,
}

impl Default for ColourSet {
    fn default() -> Self {
        ColourSet {
            slots: vec![(0, 0); 1024],
            colours: Vec::new(),
            full: false,
        }
    }
}

impl ColourSet {
    fn slot(&self, c: [u8; 3]) -> usize {
        let key = u32::from_le_bytes([c[0], c[1], c[2], 0]) + 1;
        let mut i = (key.wrapping_mul(0x9E37_79B1) >> 22) as usize;
        while self.slots[i].0 != 0 && self.slots[i].0 != key {
            i = (i + 1) & 1023;
        }
        i
    }

    /// Adds `c`; false once there are more than 255.
    fn insert(&mut self, c: [u8; 3]) -> bool {
        let i = self.slot(c);
        if self.slots[i].0 == 0 {
            if self.colours.len() == TRANSPARENT as usize {
                self.full = true;
                return false;
            }
            self.slots[i] = (
                u32::from_le_bytes([c[0], c[1], c[2], 0]) + 1,
                self.colours.len() as u8,
            );
            self.colours.push(c);
        }
        true
    }

    fn index(&self, c: [u8; 3]) -> u8 {
        self.slots[self.slot(c)].1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A frame `k` of `w`x`h` that differs from every other (a bar moving down the rows).
    fn moving_bar(k: u32, w: u32, h: u32) -> Vec<u8> {
        let mut v = vec![40u8; (w * h * 4) as usize];
        let row = (k % h) as usize;
        for x in 0..w as usize {
            let i = (row * w as usize + x) * 4;
            v[i..i + 4].copy_from_slice(&[250, (k % 251) as u8, 10, 255]);
        }
        v
    }

    /// A decoder of the GIF at `path` that gives every frame as RGBA.
    fn rgba_decoder(path: &Path) -> gif::Decoder<std::fs::File> {
        let mut options = gif::DecodeOptions::new();
        options.set_color_output(gif::ColorOutput::RGBA);
        options
            .read_info(std::fs::File::open(path).unwrap())
            .unwrap()
    }

    /// The delays (cs) of the GIF of `n` frames at `fps`, as decoded, and the frames dropped.
    fn gif_delays(n: u32, fps: f64) -> (Vec<u16>, u32) {
        let dir = std::env::temp_dir().join(format!("walker-delays-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(format!("{n}-{fps}.gif"));
        let (w, h) = (16u32, 12u32);
        let mut a = Animation::create("--gif", &path, Format::Gif, (w, h), fps, n).unwrap();
        for k in 0..n {
            a.push(&moving_bar(k, w, h)).unwrap();
        }
        let dropped = a.dropped();
        assert_eq!(a.frames(), n);
        a.finish().unwrap();
        let mut d = gif::DecodeOptions::new()
            .read_info(std::fs::File::open(&path).unwrap())
            .unwrap();
        let mut delays = Vec::new();
        while let Some(f) = d.read_next_frame().unwrap() {
            delays.push(f.delay);
        }
        std::fs::remove_file(&path).unwrap();
        (delays, dropped)
    }

    /// A GIF plays at the speed it says: its delays add up to the clip's duration within
    /// 1 cs at every frame rate (30 fps is 3.33 cs a frame: 3, 3, 4), no frame is shown for
    /// less than 2 cs (browsers would show it for 10), and above 50 fps frames are dropped to
    /// keep time (they were each given 1 cs: 200 fps played at half speed, 1000 fps ten times
    /// slow).
    #[test]
    fn gif_delays_add_up_to_the_clip_duration() {
        for (n, fps) in [
            (250, 25.0),
            (300, 30.0),
            (100, 29.97),
            (7, 30.0),
            (300, 60.0),
            (200, 100.0),
            (401, 200.0),
            (1000, 1000.0),
            (3, 1000.0),
            (95, 10.0),
        ] {
            let (delays, dropped) = gif_delays(n, fps);
            let total: i64 = delays.iter().map(|&d| d as i64).sum();
            let clip = n as f64 * 100.0 / fps;
            assert!(
                (total as f64 - clip).abs() <= 1.0,
                "{n} frames at {fps} fps: {total} cs for a clip of {clip:.2} cs"
            );
            assert_eq!(delays.len() as u32 + dropped, n, "{fps} fps");
            let last = delays.len() - 1;
            assert!(
                delays[..last].iter().all(|&d| d >= 2),
                "{fps} fps: {delays:?}"
            );
            assert_eq!(dropped == 0, fps <= 50.0, "{fps} fps: {dropped} dropped");
        }
        let (delays, _) = gif_delays(300, 30.0);
        assert_eq!(&delays[..3], &[3, 4, 3]);
        assert!(delays.iter().all(|&d| d == 3 || d == 4));
        let (delays, dropped) = gif_delays(1000, 1000.0);
        // One frame every 2 cs, each the newest picture of its slot; frame 995 starts at
        // 100 cs, the clip's end, and is shown 1 cs (the clip is 1 cs longer than 99).
        assert_eq!((delays.len(), dropped), (51, 949));
        assert!(delays[..50].iter().all(|&d| d == 2) && delays[50] == 1);
        assert_eq!(apng_delay(25.0), (1, 25));
        assert_eq!(apng_delay(29.97), (100, 2997));
    }

    /// Frames dropped to keep time are the older ones of a slot, never the clip's last: at
    /// 1000 fps the GIF ends on the last picture pushed (a fall's banner, say).
    #[test]
    fn a_fast_gif_ends_on_the_last_frame_pushed() {
        let dir = std::env::temp_dir().join(format!("walker-last-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("last.gif");
        let (w, h, n) = (16u32, 12u32, 1000u32);
        let mut a = Animation::create("--gif", &path, Format::Gif, (w, h), 1000.0, n).unwrap();
        for k in 0..n {
            a.push(&moving_bar(k, w, h)).unwrap();
        }
        a.finish().unwrap();
        let mut d = rgba_decoder(&path);
        // The last frame drawn holds the last picture's bar (row 999 % 12, its own colour).
        let mut last = None;
        while let Some(f) = d.read_next_frame().unwrap() {
            last = Some((
                f.top as u32,
                f.width as u32,
                f.height as u32,
                f.buffer.to_vec(),
            ));
        }
        let (top, fw, fh, buffer) = last.unwrap();
        let row = (n - 1) % h;
        assert!(
            (top..top + fh).contains(&row),
            "the last frame does not reach row {row}"
        );
        let bar = [250u8, ((n - 1) % 251) as u8, 10];
        let at = ((row - top) * fw * 4) as usize;
        let px = &buffer[at..at + 4];
        assert!(
            px[3] != 0 && px.iter().zip(bar).all(|(a, b)| a.abs_diff(b) <= 8),
            "the GIF's last picture is not frame {}: {px:?}",
            n - 1
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// A synthetic animation (a moving gradient square of 320 colours over a static
    /// background) decodes to the frame count and delays asked for, every frame's pixels
    /// within the quantisation error of the source.
    #[test]
    fn a_gif_decodes_to_its_frames_and_delays() {
        let dir = std::env::temp_dir().join(format!("walker-anim-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("a.gif");
        let (w, h) = (64u32, 48u32);
        let frame = |k: u32| -> Vec<u8> {
            let mut v = vec![0u8; (w * h * 4) as usize];
            for y in 0..h {
                for x in 0..w {
                    let i = ((y * w + x) * 4) as usize;
                    let inside = (k * 4..k * 4 + 16).contains(&x) && (10..30).contains(&y);
                    let c = if inside {
                        [(x * 4) as u8, (y * 5) as u8, 200]
                    } else {
                        [30, 30, 40]
                    };
                    v[i..i + 4].copy_from_slice(&[c[0], c[1], c[2], 255]);
                }
            }
            v
        };
        let mut a = Animation::create("--gif", &path, Format::Gif, (w, h), 25.0, 10).unwrap();
        for k in 0..10 {
            a.push(&frame(k)).unwrap();
        }
        assert!(!path.exists(), "nothing before finish");
        a.finish().unwrap();
        let mut d = rgba_decoder(&path);
        let mut canvas = vec![0u8; (w * h * 4) as usize];
        let mut k = 0;
        while let Some(f) = d.read_next_frame().unwrap() {
            assert_eq!(f.delay, 4);
            for y in 0..f.height as usize {
                for x in 0..f.width as usize {
                    let s = (y * f.width as usize + x) * 4;
                    if f.buffer[s + 3] != 0 {
                        let c = ((y + f.top as usize) * w as usize + x + f.left as usize) * 4;
                        canvas[c..c + 4].copy_from_slice(&f.buffer[s..s + 4]);
                    }
                }
            }
            let want = frame(k);
            let errors: Vec<u8> = canvas
                .iter()
                .zip(&want)
                .map(|(a, b)| a.abs_diff(*b))
                .collect();
            let worst = *errors.iter().max().unwrap();
            let mean = errors.iter().map(|&e| e as f64).sum::<f64>() / errors.len() as f64;
            // 321 colours in 255: NeuQuant merges neighbours of the gradient.
            assert!(
                worst <= 24 && mean <= 1.0,
                "frame {k}: worst {worst}, mean {mean}"
            );
            k += 1;
        }
        assert_eq!(k, 10);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
