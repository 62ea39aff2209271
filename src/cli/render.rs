//! `puppetry render`: headless rendering to PNG, PNG sequences, GIF, APNG and contact sheets.

use anyhow::{Context, Result, anyhow, bail};
use clap::Args;
use puppetry_session::gpu::RgbaImage;
use puppetry_session::spec::Grid;
use puppetry_session::{Model, ModelSpec, PoseSpec, RenderSession, RenderSpec, demo};
use serde_json::json;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Most frames one `--frames A..B` renders.
pub const MAX_FRAMES: i64 = 100_000;
/// Largest `--fps`.
pub const MAX_FPS: f32 = 1000.0;

#[derive(Args, Debug)]
pub struct RenderArgs {
    /// The model (.glb, .gltf or .bvh motion capture); without it, the built-in demo character.
    pub model: Option<PathBuf>,
    #[command(flatten)]
    pub model_spec: ModelSpec,
    #[command(flatten)]
    pub pose: PoseSpec,
    #[command(flatten)]
    pub render: RenderSpec,
    /// Clip time in seconds, for one frame.
    #[arg(long, allow_negative_numbers = true, conflicts_with = "frames")]
    pub time: Option<f32>,
    /// Frames A..B (A included, B not; at most 100000) at --fps, for a sequence or an
    /// animated image.
    #[arg(long, value_name = "A..B", allow_hyphen_values = true)]
    pub frames: Option<String>,
    /// Frames per second for --frames (0 < fps <= 1000).
    #[arg(long, default_value_t = 30.0)]
    pub fps: f32,
    /// Frames in one PNG as a COLSxROWS grid (with --frames).
    #[arg(long, value_name = "COLSxROWS")]
    pub contact_sheet: Option<Grid>,
    /// The same frame under two values of one option, side by side in one labelled PNG:
    /// OPTION=A,B (e.g. skinning=linear,dual-quaternion or shading=lit,normals; values
    /// that contain commas are separated by `|`: background=0,0,0|1,1,1). Each value is
    /// read as --OPTION would read it; both panels share one framing unless the option is
    /// a camera one.
    #[arg(
        long,
        value_name = "OPTION=A,B",
        conflicts_with_all = ["frames", "contact_sheet"]
    )]
    pub compare: Option<Compare>,
    /// Print a JSON summary (adapter, files written, IK reports) on stdout.
    #[arg(long)]
    pub json: bool,
    /// Output: OUT.png, a folder or name_####.png for a sequence, OUT.gif, OUT.apng.
    #[arg(short, long)]
    pub output: PathBuf,
}

/// `A..B` with A < B and at most [`MAX_FRAMES`] frames, in checked arithmetic.
fn parse_frames(s: &str) -> Result<(i64, i64)> {
    let (a, b) = s
        .split_once("..")
        .ok_or_else(|| anyhow!("--frames `{s}`: expected A..B, e.g. 0..30"))?;
    let a: i64 = a
        .trim()
        .parse()
        .with_context(|| format!("--frames `{s}`: bad start"))?;
    let b: i64 = b
        .trim()
        .parse()
        .with_context(|| format!("--frames `{s}`: bad end"))?;
    if b <= a {
        bail!("--frames `{s}`: the end must be after the start (A..B renders A to B-1)");
    }
    let count = i128::from(b) - i128::from(a);
    if count > i128::from(MAX_FRAMES) {
        bail!("--frames `{s}`: {count} frames is more than the {MAX_FRAMES} one run renders");
    }
    Ok((a, b))
}

/// The clip times of `--frames A..B` at `fps` (each finite).
pub fn frame_times(frames: &str, fps: f32) -> Result<Vec<f32>> {
    let (a, b) = parse_frames(frames)?;
    if !(fps.is_finite() && fps > 0.0 && fps <= MAX_FPS) {
        bail!("--fps {fps}: expected a number of frames per second in (0, {MAX_FPS}]");
    }
    let times: Vec<f32> = (a..b).map(|i| i as f32 / fps).collect();
    if times.iter().any(|t| !t.is_finite()) {
        bail!("--frames `{frames}` at --fps {fps}: the times are not finite");
    }
    Ok(times)
}

enum Output {
    Single(PathBuf),
    Pattern {
        prefix: String,
        digits: usize,
        suffix: String,
    },
    Folder(PathBuf),
    Gif(PathBuf),
    Apng(PathBuf),
    Sheet {
        path: PathBuf,
        cols: u32,
        rows: u32,
    },
}

impl Output {
    fn choose(path: &Path, sequence: bool, sheet: Option<Grid>) -> Result<Self> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        let text = path.to_string_lossy().to_string();
        if let Some(Grid {
            width: cols,
            height: rows,
        }) = sheet
        {
            if ext.as_deref() != Some("png") {
                bail!("--contact-sheet writes one PNG: give -o NAME.png");
            }
            return Ok(Self::Sheet {
                path: path.to_owned(),
                cols,
                rows,
            });
        }
        match ext.as_deref() {
            Some("gif") => return Ok(Self::Gif(path.to_owned())),
            Some("apng") => return Ok(Self::Apng(path.to_owned())),
            _ => {}
        }
        if let Some(start) = text.find('#') {
            let digits = text[start..].chars().take_while(|&c| c == '#').count();
            return Ok(Self::Pattern {
                prefix: text[..start].to_owned(),
                digits,
                suffix: text[start + digits..].to_owned(),
            });
        }
        if path.is_dir() || text.ends_with('/') || ext.is_none() {
            return Ok(Self::Folder(path.to_owned()));
        }
        if ext.as_deref() != Some("png") {
            bail!(
                "{}: unknown output type; use .png, .gif, .apng, a folder, or name_####.png",
                path.display()
            );
        }
        if sequence {
            bail!(
                "{}: --frames renders several frames: use a folder, name_####.png, .gif, .apng or --contact-sheet",
                path.display()
            );
        }
        Ok(Self::Single(path.to_owned()))
    }
}

pub fn run(args: RenderArgs) -> Result<ExitCode> {
    if let Some(compare) = &args.compare {
        return run_compare(&args, compare);
    }
    let started = std::time::Instant::now();
    let model = Model::open(args.model.as_deref(), &args.model_spec).map_err(super::bad_input)?;
    let mut pose = args.pose.clone();
    let mut render = args.render.clone();
    let demo_defaults = model.is_demo() && demo::apply_defaults(&mut pose, &mut render);
    let times: Vec<f32> = match &args.frames {
        Some(f) => frame_times(f, args.fps).map_err(super::bad_input)?,
        None => vec![
            args.time
                .unwrap_or(if demo_defaults { demo::TIME } else { 0.0 }),
        ],
    };
    if times.iter().any(|t| !t.is_finite()) {
        return Err(super::bad_input(anyhow!(
            "--time must be a finite number of seconds"
        )));
    }
    let output = Output::choose(&args.output, args.frames.is_some(), args.contact_sheet)
        .map_err(super::bad_input)?;
    let mut session = RenderSession::new(model, &pose, &render, &times).map_err(classify)?;
    let info = session.adapter_info().clone();
    log::info!(
        "adapter: {} ({}), driver {}",
        info.name,
        info.backend,
        info.driver
    );
    let mut written = Vec::new();
    let mut reports_json = Vec::new();
    let progress = if times.len() > 1 {
        let bar = indicatif::ProgressBar::new(times.len() as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} frames, {eta} left")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        Some(bar)
    } else {
        None
    };
    let mut sink = Sink::open(&output, &args, times.len()).map_err(super::bad_input)?;
    for (i, &t) in times.iter().enumerate() {
        let (image, reports) = session.render(t).map_err(classify)?;
        if !reports.is_empty() {
            reports_json.push(json!({"time": t, "ik": reports}));
        }
        if let Some(path) = sink.frame(i, t, &image, &info).map_err(super::bad_input)? {
            written.push(path);
        }
        if i == 0 {
            log::info!("first frame after {:.3} s", started.elapsed().as_secs_f64());
        }
        if let Some(bar) = &progress {
            bar.inc(1);
        }
    }
    if let Some(bar) = progress {
        bar.finish_and_clear();
    }
    written.extend(sink.finish(&info).map_err(super::bad_input)?);
    if let Err(e) = session.save_pipeline_cache() {
        log::debug!("pipeline cache not saved: {e}");
    }
    let summary = json!({
        "adapter": {"name": info.name, "backend": info.backend, "driver": info.driver},
        "model": session.model().asset.source.display().to_string(),
        "clip": session.clip().map(|c| json!({"index": c, "name": session.model().asset.clips[c].name})),
        "times": times,
        "size": [render.size.width, render.size.height],
        "files": written.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
        "ik": reports_json,
        "seconds": started.elapsed().as_secs_f64(),
    });
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        for p in &written {
            eprintln!("wrote {}", p.display());
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// Setup problems caused by the input are bad input (exit 2); GPU failures are not.
fn classify(e: puppetry_session::RenderSessionError) -> anyhow::Error {
    if e.is_bad_input() {
        super::bad_input(e)
    } else {
        anyhow::Error::new(e)
    }
}

/// Where frames go, streamed: nothing but a contact sheet is held in memory.
enum Sink {
    Files(Output),
    Gif(
        image::codecs::gif::GifEncoder<std::io::BufWriter<std::fs::File>>,
        PathBuf,
        u32,
    ),
    Apng(png::Writer<std::io::BufWriter<std::fs::File>>, PathBuf),
    Sheet {
        path: PathBuf,
        cols: u32,
        rows: u32,
        sheet: RgbaImage,
        count: usize,
    },
}

impl Sink {
    fn open(output: &Output, args: &RenderArgs, frames: usize) -> Result<Self> {
        let create = |p: &Path| -> Result<std::io::BufWriter<std::fs::File>> {
            if let Some(parent) = p.parent().filter(|d| !d.as_os_str().is_empty()) {
                std::fs::create_dir_all(parent)
                    .with_context(|| format!("cannot create {}", parent.display()))?;
            }
            let f = std::fs::File::create(p)
                .with_context(|| format!("cannot write {}", p.display()))?;
            Ok(std::io::BufWriter::new(f))
        };
        let delay_ms = (1000.0 / args.fps).round().max(1.0) as u32;
        Ok(match output {
            Output::Gif(p) => {
                let mut enc = image::codecs::gif::GifEncoder::new_with_speed(create(p)?, 10);
                enc.set_repeat(image::codecs::gif::Repeat::Infinite)
                    .with_context(|| format!("{}: GIF encoder", p.display()))?;
                Self::Gif(enc, p.clone(), delay_ms)
            }
            Output::Apng(p) => {
                let (w, h) = (args.render.size.width, args.render.size.height);
                let mut enc = png::Encoder::new(create(p)?, w, h);
                enc.set_color(png::ColorType::Rgba);
                enc.set_depth(png::BitDepth::Eight);
                enc.set_animated(frames as u32, 0)
                    .with_context(|| format!("{}: APNG encoder", p.display()))?;
                let fps = args.fps.round().clamp(1.0, 1000.0) as u16;
                enc.set_frame_delay(1, fps)
                    .with_context(|| format!("{}: APNG encoder", p.display()))?;
                let writer = enc
                    .write_header()
                    .with_context(|| format!("{}: APNG header", p.display()))?;
                Self::Apng(writer, p.clone())
            }
            Output::Sheet { path, cols, rows } => {
                let (w, h) = (args.render.size.width, args.render.size.height);
                let (sw, sh) = (w.checked_mul(*cols), h.checked_mul(*rows));
                let (Some(sw), Some(sh)) = (sw, sh) else {
                    bail!("--contact-sheet is too large");
                };
                let max = puppetry_session::spec::MAX_IMAGE_SIDE;
                if sw > max || sh > max {
                    bail!(
                        "--contact-sheet {cols}x{rows} of {w}x{h} frames is {sw}x{sh}: each side must be at most {max}"
                    );
                }
                Self::Sheet {
                    path: path.clone(),
                    cols: *cols,
                    rows: *rows,
                    sheet: RgbaImage {
                        width: sw,
                        height: sh,
                        rgba8: vec![0; (sw * sh * 4) as usize],
                    },
                    count: 0,
                }
            }
            Output::Folder(d) => {
                std::fs::create_dir_all(d)
                    .with_context(|| format!("cannot create {}", d.display()))?;
                Self::Files(Output::Folder(d.clone()))
            }
            Output::Single(p) => {
                // The folder is made now, so an output that cannot be written is reported
                // before any frame is rendered.
                if let Some(parent) = p.parent().filter(|d| !d.as_os_str().is_empty()) {
                    std::fs::create_dir_all(parent)
                        .with_context(|| format!("cannot create {}", parent.display()))?;
                }
                Self::Files(Output::Single(p.clone()))
            }
            Output::Pattern {
                prefix,
                digits,
                suffix,
            } => Self::Files(Output::Pattern {
                prefix: prefix.clone(),
                digits: *digits,
                suffix: suffix.clone(),
            }),
        })
    }

    fn frame(
        &mut self,
        index: usize,
        time: f32,
        image: &RgbaImage,
        info: &puppetry_session::gpu::AdapterInfo,
    ) -> Result<Option<PathBuf>> {
        let time_text = format!("{time}");
        let extra = [("puppetry:time", time_text.as_str())];
        match self {
            Self::Files(out) => {
                let path = match out {
                    Output::Single(p) => p.clone(),
                    Output::Folder(d) => d.join(format!("frame_{index:04}.png")),
                    Output::Pattern {
                        prefix,
                        digits,
                        suffix,
                    } => PathBuf::from(format!("{prefix}{index:0width$}{suffix}", width = *digits)),
                    _ => unreachable!("files sink holds a file output"),
                };
                if let Some(parent) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
                    std::fs::create_dir_all(parent)
                        .with_context(|| format!("cannot create {}", parent.display()))?;
                }
                puppetry_session::gpu::write_png(&path, image, info, &extra)?;
                Ok(Some(path))
            }
            Self::Gif(enc, path, delay) => {
                let buf =
                    image::RgbaImage::from_raw(image.width, image.height, image.rgba8.clone())
                        .ok_or_else(|| anyhow!("frame buffer size mismatch"))?;
                let frame = image::Frame::from_parts(
                    buf,
                    0,
                    0,
                    image::Delay::from_numer_denom_ms(*delay, 1),
                );
                enc.encode_frame(frame)
                    .with_context(|| format!("{}: writing a GIF frame", path.display()))?;
                Ok(None)
            }
            Self::Apng(writer, path) => {
                writer
                    .write_image_data(&image.rgba8)
                    .with_context(|| format!("{}: writing an APNG frame", path.display()))?;
                Ok(None)
            }
            Self::Sheet {
                cols,
                rows,
                sheet,
                count,
                ..
            } => {
                if *count < (*cols * *rows) as usize {
                    let (c, r) = (*count as u32 % *cols, *count as u32 / *cols);
                    let (w, h) = (image.width, image.height);
                    for y in 0..h {
                        let src = (y * w * 4) as usize..((y + 1) * w * 4) as usize;
                        let dst_start = (((r * h + y) * sheet.width + c * w) * 4) as usize;
                        sheet.rgba8[dst_start..dst_start + (w * 4) as usize]
                            .copy_from_slice(&image.rgba8[src]);
                    }
                }
                *count += 1;
                Ok(None)
            }
        }
    }

    fn finish(self, info: &puppetry_session::gpu::AdapterInfo) -> Result<Vec<PathBuf>> {
        match self {
            Self::Files(_) => Ok(Vec::new()),
            Self::Gif(enc, path, _) => {
                drop(enc);
                Ok(vec![path])
            }
            Self::Apng(writer, path) => {
                writer
                    .finish()
                    .with_context(|| format!("{}: finishing the APNG", path.display()))?;
                Ok(vec![path])
            }
            Self::Sheet {
                path,
                sheet,
                count,
                cols,
                rows,
            } => {
                if count > (cols * rows) as usize {
                    log::warn!(
                        "{count} frames do not fit a {cols}x{rows} sheet; the first {} are shown",
                        cols * rows
                    );
                }
                puppetry_session::gpu::write_png(&path, &sheet, info, &[])?;
                Ok(vec![path])
            }
        }
    }
}

/// Longest `--compare` value, in bytes.
const MAX_COMPARE_LEN: usize = 4096;

/// `--compare OPTION=A,B`: a render option's long name and two values for it, as written
/// (each is read later by the option's own parser, see [`compare_variant`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Compare {
    /// The option's long name, without `--`.
    pub option: String,
    /// The two values, as written.
    pub values: [String; 2],
}

impl std::str::FromStr for Compare {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        if s.len() > MAX_COMPARE_LEN {
            return Err(format!(
                "bad compare: {} bytes; at most {MAX_COMPARE_LEN}",
                s.len()
            ));
        }
        let shape = || {
            format!("bad compare {s:?}: expected OPTION=A,B (e.g. skinning=linear,dual-quaternion)")
        };
        let (option, values) = s.split_once('=').ok_or_else(shape)?;
        let option = option.trim().trim_start_matches("--");
        let separator = if values.contains('|') { '|' } else { ',' };
        let parts: Vec<&str> = values.split(separator).map(str::trim).collect();
        let [a, b] = parts.as_slice() else {
            return Err(format!(
                "bad compare {s:?}: expected two values for {option}, got {} (separate values that contain commas with `|`)",
                parts.len()
            ));
        };
        if option.is_empty() || a.is_empty() || b.is_empty() {
            return Err(shape());
        }
        Ok(Self {
            option: option.to_owned(),
            values: [(*a).to_owned(), (*b).to_owned()],
        })
    }
}

/// Options `--compare` takes: every option of the pose and render specs, and `time`; not
/// `size` (the panels share one size).
fn comparable_options() -> Vec<String> {
    use clap::Args as _;
    let cmd = PoseSpec::augment_args(RenderSpec::augment_args(clap::Command::new("x")));
    let mut names: Vec<String> = cmd
        .get_arguments()
        .filter_map(|a| a.get_long().map(str::to_owned))
        .filter(|n| n != "size")
        .collect();
    names.push("time".to_owned());
    names
}

/// Options whose values move the camera: with them each panel frames itself.
const CAMERA_OPTIONS: [&str; 6] = ["camera", "eye", "look-at", "up", "fov", "ortho"];

/// The render arguments with `--OPTION VALUE` added to this process's own command line,
/// parsed again by the command line's own parser: the value means exactly what the
/// option means.
fn compare_variant(option: &str, value: &str) -> Result<RenderArgs> {
    let mut argv: Vec<std::ffi::OsString> = std::env::args_os().collect();
    argv.push(format!("--{option}").into());
    argv.push(value.into());
    let cli = <super::Cli as clap::Parser>::try_parse_from(argv).map_err(|e| {
        // clap's own message (first line), without its usage block.
        let text = e.to_string();
        let first = text
            .lines()
            .next()
            .unwrap_or_default()
            .trim_start_matches("error: ");
        anyhow!("--compare {option}={value}: {first}")
    })?;
    match cli.command {
        super::Command::Render(r) => Ok(r),
        _ => bail!("--compare is an option of render"),
    }
}

/// Renders the frame under both values into one PNG, two panels side by side, each
/// labelled `OPTION=VALUE` in its bottom-left corner.
fn run_compare(args: &RenderArgs, compare: &Compare) -> Result<ExitCode> {
    let option = compare.option.as_str();
    let options = comparable_options();
    if !options.iter().any(|o| o == option) {
        return Err(super::bad_input(anyhow!(
            "--compare {option}: not an option --compare takes; it takes {}",
            options.join(", ")
        )));
    }
    let given = std::env::args_os().any(|a| {
        let a = a.to_string_lossy();
        a == format!("--{option}") || a.starts_with(&format!("--{option}="))
    });
    if given {
        return Err(super::bad_input(anyhow!(
            "--compare {option}=… and --{option} both given: give its two values in --compare only"
        )));
    }
    if args
        .output
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        != Some("png".to_owned())
    {
        return Err(super::bad_input(anyhow!(
            "{}: --compare writes one PNG: give -o NAME.png",
            args.output.display()
        )));
    }
    let mut panels = Vec::with_capacity(2);
    for value in &compare.values {
        let variant = compare_variant(option, value).map_err(super::bad_input)?;
        let model =
            Model::open(variant.model.as_deref(), &variant.model_spec).map_err(super::bad_input)?;
        let mut pose = variant.pose.clone();
        let mut render = variant.render.clone();
        let demo_defaults = model.is_demo() && demo::apply_defaults(&mut pose, &mut render);
        let time = variant
            .time
            .unwrap_or(if demo_defaults { demo::TIME } else { 0.0 });
        if !time.is_finite() {
            return Err(super::bad_input(anyhow!(
                "--time must be a finite number of seconds"
            )));
        }
        let session = RenderSession::new(model, &pose, &render, &[time]).map_err(classify)?;
        panels.push((session, time, format!("{option}={value}")));
    }
    if !CAMERA_OPTIONS.contains(&option) {
        let bounds = panels[0].0.bounds().union(panels[1].0.bounds());
        for (session, _, _) in &mut panels {
            session.set_bounds(bounds);
        }
    }
    let output = Output::Sheet {
        path: args.output.clone(),
        cols: 2,
        rows: 1,
    };
    let mut sink = Sink::open(&output, args, 2).map_err(super::bad_input)?;
    let info = panels[0].0.adapter_info().clone();
    let label_scale = (args.render.size.height / 256).max(1);
    for (i, (session, time, label)) in panels.iter_mut().enumerate() {
        let (mut image, _) = session.render(*time).map_err(classify)?;
        let y = image.height.saturating_sub(12 * label_scale);
        puppetry_session::gpu::stamp_label(&mut image, 2 * label_scale, y, label, label_scale);
        sink.frame(i, *time, &image, &info)
            .map_err(super::bad_input)?;
    }
    for p in sink.finish(&info).map_err(super::bad_input)? {
        if args.json {
            outln!(
                "{}",
                serde_json::to_string_pretty(&json!({
                    "adapter": {"name": info.name, "backend": info.backend, "driver": info.driver},
                    "compare": {"option": option, "values": compare.values},
                    "files": [p.display().to_string()],
                }))?
            );
        } else {
            eprintln!("wrote {}", p.display());
        }
    }
    Ok(ExitCode::SUCCESS)
}
