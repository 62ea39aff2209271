//! `puppetry render`: headless rendering to PNG, PNG sequences, GIF, APNG and contact sheets.

use anyhow::{Context, Result, anyhow, bail};
use clap::Args;
use glam::Vec3;
use puppetry::gpu::{
    AdapterChoice, Background, CameraPreset, OverlayLayers, Projection, RgbaImage,
};
use puppetry::ik::Solver;
use puppetry::render::{CameraSpec, RenderSession, RenderSpec};
use puppetry::{ClipRef, IkSpec, Model};
use serde_json::json;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Args, Debug)]
pub struct RenderArgs {
    /// The model (.glb or .gltf); without it, the built-in demo character.
    pub model: Option<PathBuf>,
    /// Clip to play, by name or index.
    #[arg(long)]
    pub clip: Option<ClipRef>,
    /// Clip time in seconds, for one frame.
    #[arg(long, allow_negative_numbers = true, conflicts_with = "frames")]
    pub time: Option<f32>,
    /// Frames A..B (A included, B not) at --fps, for a sequence or an animated image.
    #[arg(long, value_name = "A..B")]
    pub frames: Option<String>,
    /// Frames per second for --frames.
    #[arg(long, default_value_t = 30.0)]
    pub fps: f32,
    /// Scene to render (default: the file's default scene).
    #[arg(long)]
    pub scene: Option<usize>,
    /// Rig file giving joint kinds and limits (TOML).
    #[arg(long)]
    pub rig: Option<PathBuf>,
    /// IK chain and world-space target: ROOT..EFFECTOR=X,Y,Z[@QX,QY,QZ,QW] (repeatable).
    #[arg(
        long,
        value_name = "ROOT..EFFECTOR=X,Y,Z[@Q]",
        allow_hyphen_values = true
    )]
    pub ik: Vec<IkSpec>,
    /// IK solver: two-bone, ccd, fabrik, jt, pinv, dls, sdls.
    #[arg(long, default_value = "dls")]
    pub solver: Solver,
    /// Blend weight of the IK result against the keyframe pose, 0..1.
    #[arg(long, default_value_t = 1.0)]
    pub ik_weight: f32,
    /// Rhai script moving IK targets and clip layers over time (see docs/scripting.md).
    #[arg(long)]
    pub script: Option<PathBuf>,
    /// Image size, WxH.
    #[arg(long, default_value = "512x512", value_parser = parse_size)]
    pub size: (u32, u32),
    /// Camera preset: front, back, left, right, top, three-quarter.
    #[arg(long, default_value = "three-quarter")]
    pub camera: CameraPreset,
    /// Explicit camera position X,Y,Z (world space, metres).
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
    pub eye: Option<Vec3>,
    /// Point the explicit camera looks at (default: the centre of the animated bounds).
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true, requires = "eye")]
    pub look_at: Option<Vec3>,
    /// Up direction of the explicit camera.
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true, requires = "eye")]
    pub up: Option<Vec3>,
    /// Vertical field of view in degrees.
    #[arg(long, default_value_t = 45.0)]
    pub fov: f32,
    /// Orthographic projection showing HEIGHT metres top to bottom.
    #[arg(long, value_name = "HEIGHT", conflicts_with = "fov")]
    pub ortho: Option<f32>,
    /// Overlay layers: skeleton,joints,axes,names,targets,bounds,wireframe,normals, all or none.
    #[arg(long, default_value = "none")]
    pub overlay: OverlayLayers,
    /// Background R,G,B,A (0–1, sRGB) or `transparent`.
    #[arg(long, value_parser = parse_background)]
    pub background: Option<Background>,
    /// Floor (grid and contact shadow): on or off.
    #[arg(long, default_value = "on", value_parser = parse_on_off)]
    pub floor: bool,
    /// Multisampling: 1 or 4.
    #[arg(long, default_value_t = 1)]
    pub msaa: u32,
    /// Adapter: auto, vulkan, gl, or part of an adapter name (e.g. llvmpipe).
    #[arg(long, default_value = "auto")]
    pub adapter: AdapterChoice,
    /// Frames in one PNG as a COLSxROWS grid (with --frames).
    #[arg(long, value_name = "COLSxROWS", value_parser = parse_size)]
    pub contact_sheet: Option<(u32, u32)>,
    /// Print a JSON summary (adapter, files written, IK reports) on stdout.
    #[arg(long)]
    pub json: bool,
    /// Output: OUT.png, a folder or name_####.png for a sequence, OUT.gif, OUT.apng.
    #[arg(short, long)]
    pub output: PathBuf,
}

pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let bad = || format!("`{s}`: expected WxH with positive integers, e.g. 256x256");
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let w: u32 = w.trim().parse().map_err(|_| bad())?;
    let h: u32 = h.trim().parse().map_err(|_| bad())?;
    if w == 0 || h == 0 || w > 16384 || h > 16384 {
        return Err(bad());
    }
    Ok((w, h))
}

fn parse_floats(s: &str, n: usize) -> Result<Vec<f32>, String> {
    let v: Vec<f32> = s
        .split(',')
        .map(|t| {
            t.trim()
                .parse::<f32>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| format!("`{t}` is not a finite number"))
        })
        .collect::<Result<_, _>>()?;
    if v.len() != n {
        return Err(format!("`{s}`: expected {n} comma-separated numbers"));
    }
    Ok(v)
}

pub fn parse_vec3(s: &str) -> Result<Vec3, String> {
    let v = parse_floats(s, 3)?;
    Ok(Vec3::new(v[0], v[1], v[2]))
}

pub fn parse_background(s: &str) -> Result<Background, String> {
    if s.trim().eq_ignore_ascii_case("transparent") {
        return Ok(Background::Transparent);
    }
    let v = parse_floats(s, 4).map_err(|e| format!("{e} (R,G,B,A in 0..1, or `transparent`)"))?;
    if v.iter().any(|x| !(0.0..=1.0).contains(x)) {
        return Err(format!("`{s}`: colour components must lie in 0..1"));
    }
    Ok(Background::Color([v[0], v[1], v[2], v[3]]))
}

pub fn parse_on_off(s: &str) -> Result<bool, String> {
    match s.trim().to_ascii_lowercase().as_str() {
        "on" | "true" | "yes" | "1" => Ok(true),
        "off" | "false" | "no" | "0" => Ok(false),
        _ => Err(format!("`{s}`: expected on or off")),
    }
}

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
    if b - a > 100_000 {
        bail!("--frames `{s}`: {} frames is too many", b - a);
    }
    Ok((a, b))
}

/// The model to render: a file, or the built-in demo.
pub fn load_model(
    path: Option<&Path>,
    scene: Option<usize>,
    rig: Option<&Path>,
) -> Result<(Model, bool)> {
    match path {
        Some(p) => Ok((Model::load(p, scene, rig).map_err(super::bad_input)?, false)),
        None => {
            let model = Model::demo(rig).map_err(super::bad_input)?;
            Ok((model, true))
        }
    }
}

/// The demo's defaults: the walk, the left hand reaching for a point in front of it.
pub const DEMO_CLIP: &str = "Walk";
/// The demo's IK request.
pub const DEMO_IK: &str = "LeftUpperArm..LeftHand=0.32,1.12,0.38";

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
    fn choose(path: &Path, sequence: bool, sheet: Option<(u32, u32)>) -> Result<Self> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        let text = path.to_string_lossy().to_string();
        if let Some((cols, rows)) = sheet {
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
    let started = std::time::Instant::now();
    let (model, demo) = load_model(args.model.as_deref(), args.scene, args.rig.as_deref())?;
    let mut clip = args.clip.clone();
    let mut ik = args.ik.clone();
    let mut overlay = args.overlay;
    if demo && clip.is_none() && ik.is_empty() && args.script.is_none() {
        clip = Some(ClipRef::Name(DEMO_CLIP.into()));
        ik.push(
            DEMO_IK
                .parse()
                .map_err(|e| anyhow!("built-in demo IK: {e}"))?,
        );
        overlay.targets = true;
    }
    let times: Vec<f32> = match &args.frames {
        Some(f) => {
            let (a, b) = parse_frames(f).map_err(super::bad_input)?;
            if !(args.fps.is_finite() && args.fps > 0.0) {
                return Err(super::bad_input(anyhow!("--fps must be a positive number")));
            }
            (a..b).map(|i| i as f32 / args.fps).collect()
        }
        None => vec![args.time.unwrap_or(if demo { 0.25 } else { 0.0 })],
    };
    if times.iter().any(|t| !t.is_finite()) {
        return Err(super::bad_input(anyhow!("times must be finite")));
    }
    let output = Output::choose(&args.output, args.frames.is_some(), args.contact_sheet)
        .map_err(super::bad_input)?;
    let projection = match args.ortho {
        Some(h) if h.is_finite() && h > 0.0 => Projection::Orthographic { height: h },
        Some(h) => {
            return Err(super::bad_input(anyhow!(
                "--ortho {h}: the height must be positive"
            )));
        }
        None if args.fov.is_finite() && args.fov > 0.0 && args.fov < 180.0 => {
            Projection::Perspective {
                fov_y_degrees: args.fov,
            }
        }
        None => {
            return Err(super::bad_input(anyhow!(
                "--fov {}: must lie between 0 and 180 degrees",
                args.fov
            )));
        }
    };
    let spec = RenderSpec {
        clip,
        size: args.size,
        camera: match args.eye {
            Some(eye) => CameraSpec::LookAt {
                eye,
                look_at: args.look_at,
                up: args.up.unwrap_or(Vec3::Y),
            },
            None => CameraSpec::Preset(args.camera),
        },
        projection,
        overlay,
        background: args.background.unwrap_or_default(),
        msaa: args.msaa,
        floor: args.floor,
        ik,
        solver: args.solver,
        ik_weight: args.ik_weight,
        adapter: args.adapter.clone(),
        extra_bound_times: times.clone(),
        script: args.script.clone(),
    };
    let mut session = RenderSession::new(model, spec).map_err(classify)?;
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
    let mut sink = Sink::open(&output, &args, times.len())?;
    for (i, &t) in times.iter().enumerate() {
        let (image, reports) = session.render(t).map_err(classify)?;
        if !reports.is_empty() {
            reports_json.push(json!({"time": t, "ik": reports}));
        }
        if let Some(path) = sink.frame(i, t, &image, &info)? {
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
    written.extend(sink.finish(&info)?);
    if let Err(e) = session.save_pipeline_cache() {
        log::debug!("pipeline cache not saved: {e}");
    }
    let summary = json!({
        "adapter": {"name": info.name, "backend": info.backend, "driver": info.driver},
        "model": session.model.asset.source.display().to_string(),
        "clip": session.clip().map(|c| json!({"index": c, "name": session.model.asset.clips[c].name})),
        "times": times,
        "size": [args.size.0, args.size.1],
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
fn classify(e: puppetry::render::RenderSessionError) -> anyhow::Error {
    use puppetry::render::RenderSessionError as E;
    match e {
        E::Model(_) | E::Settings(_) | E::Upload { .. } => super::bad_input(e),
        other => anyhow::Error::new(other),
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
                let (w, h) = args.size;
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
                let (w, h) = args.size;
                let (sw, sh) = (w.checked_mul(*cols), h.checked_mul(*rows));
                let (Some(sw), Some(sh)) = (sw, sh) else {
                    bail!("--contact-sheet is too large");
                };
                if u64::from(sw) * u64::from(sh) > 16384 * 16384 {
                    bail!("--contact-sheet {cols}x{rows} of {w}x{h} frames is too large");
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
            Output::Single(p) => Self::Files(Output::Single(p.clone())),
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
        info: &puppetry::gpu::AdapterInfo,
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
                puppetry::gpu::write_png(&path, image, info, &extra)?;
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

    fn finish(self, info: &puppetry::gpu::AdapterInfo) -> Result<Vec<PathBuf>> {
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
                puppetry::gpu::write_png(&path, &sheet, info, &[])?;
                Ok(vec![path])
            }
        }
    }
}
