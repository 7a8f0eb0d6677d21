//! The two commands: `plan` prints what a frame will run and needs; `render` runs the frames,
//! writes the PNGs (and the debug views, and an animated PNG), shows progress and a summary.

use crate::build::{self, Overrides, Resolved};
use crate::debug::{self, Recorder};
use crate::error::{CliError, Exit};
use crate::load::{self, Loaded};
use crate::progress::Progress;
use crate::schema::ColorFormat;
use crate::RenderArgs;
use embedded_graphics_core::pixelcolor::{PixelColor, Rgb565, Rgb888};
use fixel::scene::{self, DepthMode, Plan, SceneBuffers, SceneError, SceneRenderError, SceneStats};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Which frames to render.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrameSpec {
    /// `start..end` (end excluded).
    Range(u32, u32),
    /// Every frame of the scene's animation, `0..frames`.
    All,
}

/// Parses `N`, `A..B`, `A..=B` or `all`.
pub fn parse_frames(s: &str) -> Result<FrameSpec, String> {
    let num = |v: &str| {
        v.trim()
            .parse::<u32>()
            .map_err(|_| format!("{v:?} is not a frame number"))
    };
    if s == "all" {
        return Ok(FrameSpec::All);
    }
    let (a, b) = if let Some((a, b)) = s.split_once("..=") {
        let b = num(b)?;
        (
            num(a)?,
            b.checked_add(1).ok_or("the last frame is too large")?,
        )
    } else if let Some((a, b)) = s.split_once("..") {
        (num(a)?, num(b)?)
    } else {
        let a = num(s)?;
        (a, a.checked_add(1).ok_or("the frame number is too large")?)
    };
    if b <= a {
        return Err(format!("{s:?} is an empty range of frames"));
    }
    Ok(FrameSpec::Range(a, b))
}

/// Parses the degrees of `--orbit`: a finite number.
pub fn parse_degrees(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(d) if d.is_finite() => Ok(d),
        _ => Err(format!("{s:?} is not a number of degrees")),
    }
}

/// The most frames one run renders without `--allow-many-frames`.
pub const MAX_FRAMES: u32 = 10_000;

/// A debug view.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum DebugView {
    /// The depth buffer as grey (near is white).
    Depth,
    /// Fragments per pixel as a heat map.
    Overdraw,
    /// The tile grid, empty tiles dimmed.
    Tiles,
}

impl DebugView {
    fn suffix(self) -> &'static str {
        match self {
            DebugView::Depth => "depth",
            DebugView::Overdraw => "overdraw",
            DebugView::Tiles => "tiles",
        }
    }
}

/// `fixel plan`.
pub fn plan(path: &Path, overrides: &Overrides) -> Result<(), CliError> {
    let loaded = load::load(path)?;
    let resolved = build::resolve(&loaded, overrides);
    let views = build::views(&loaded)?;
    let objects = build::objects(&loaded, &views, 0)?;
    let lights = build::lights(&loaded);
    let scene = build::scene(&loaded, &objects, &lights, resolved.settings, resolved.pose);
    let plan = make_plan(&loaded, &resolved, &scene, 0)?;
    notes(&resolved, overrides, &plan);
    print!("{}", describe(&loaded, &resolved, &scene, &plan));
    println!("{}", named_plan(&loaded, &plan));
    Ok(())
}

/// Prints the notes of `resolve` and a warning for every setting given on the command line
/// that has no effect on this scene.
fn notes(resolved: &Resolved, o: &Overrides, plan: &Plan<'_>) {
    for n in &resolved.notes {
        eprintln!("{n}");
    }
    let no_shadow_map = "this scene renders no shadow map (no light has shadows = true, or \
                         shadows are switched off)";
    if let (Some(v), 0) = (o.shadow_map, plan.shadow_texels()) {
        eprintln!("warning: --shadow-map {v} has no effect: {no_shadow_map}");
    }
    if let (Some(f), 0) = (o.shadow_filter, plan.shadow_texels()) {
        eprintln!(
            "warning: --shadow-filter {} has no effect: {no_shadow_map}",
            f.name()
        );
    }
    if let (Some(v), 0) = (o.environment, plan.environment_texels()) {
        eprintln!(
            "warning: --environment {v} has no effect: this scene renders no environment map \
             (no object has reflection = \"dynamic\", or reflections are switched off)"
        );
    }
    if let Some(f) = o.filter {
        if !plan.draws().iter().any(|d| d.textured) {
            eprintln!(
                "warning: --filter {} has no effect: no object is textured (or textures are \
                 switched off)",
                f.name()
            );
        }
    }
}

/// How the plan and messages name object `i`: its `name`, else its mesh (the OBJ file or
/// the shape), with its key path.
fn object_name(loaded: &Loaded, i: usize) -> String {
    let key = format!("objects[{i}]");
    let Some(o) = loaded.file.objects.get_ref().get(i) else {
        return key;
    };
    let o = o.get_ref();
    match &o.name {
        Some(n) => format!("{n:?} ({key})"),
        None => format!("{} ({key})", o.mesh.get_ref().describe()),
    }
}

/// The library's plan text with every object named (`object 2:` becomes
/// `"ball" (objects[2]):`).
fn named_plan(loaded: &Loaded, plan: &Plan<'_>) -> String {
    let text = plan.to_string();
    let mut out = String::with_capacity(text.len() + 64);
    for (k, line) in text.lines().enumerate() {
        if k > 0 {
            out.push('\n');
        }
        let named = ["  environment object ", "  object "]
            .iter()
            .find_map(|prefix| {
                let rest = line.strip_prefix(prefix)?;
                let (index, tail) = rest.split_once(':')?;
                let i: usize = index.parse().ok()?;
                let head = prefix.trim_end_matches("object ");
                Some(format!("{head}{}:{tail}", object_name(loaded, i)))
            });
        out.push_str(named.as_deref().unwrap_or(line));
    }
    out
}

fn color_bytes(format: ColorFormat) -> usize {
    match format {
        ColorFormat::Rgb565 => core::mem::size_of::<Rgb565>(),
        ColorFormat::Rgb888 => core::mem::size_of::<Rgb888>(),
    }
}

/// The plan of `scene` (frame `frame`), or the scene file's problem: a model matrix that does
/// not fit with the camera's is reported at its object, as [`build::check_transforms`] does.
pub(crate) fn make_plan<'a>(
    loaded: &Loaded,
    resolved: &Resolved,
    scene: &scene::Scene<'a>,
    frame: u32,
) -> Result<Plan<'a>, CliError> {
    Plan::new(scene, color_bytes(resolved.format)).map_err(|e| {
        if let (SceneError::Camera(_), Ok(_)) = (e, debug::view_projection(scene)) {
            if let Err(e) = build::check_transforms(loaded, scene, frame) {
                return e;
            }
        }
        build::refusal(loaded, resolved, e)
    })
}

fn thousands(n: u64) -> String {
    let s = n.to_string();
    let mut out = String::new();
    for (i, c) in s.chars().enumerate() {
        if i > 0 && (s.len() - i) % 3 == 0 {
            out.push(',');
        }
        out.push(c);
    }
    out
}

fn plural(n: usize, what: &str) -> String {
    format!(
        "{} {what}{}",
        thousands(n as u64),
        if n == 1 { "" } else { "s" }
    )
}

fn lower(v: impl core::fmt::Debug) -> String {
    format!("{v:?}").to_lowercase()
}

/// The scene and settings in a few lines (the head of `plan` and of the summary).
fn describe(loaded: &Loaded, r: &Resolved, scene: &scene::Scene<'_>, plan: &Plan<'_>) -> String {
    let s = &r.settings;
    let triangles: usize = scene.objects.iter().map(|o| o.mesh.triangle_count()).sum();
    let vertices: usize = scene.objects.iter().map(|o| o.mesh.vertex_count()).sum();
    let tiles = s.width.div_ceil(s.tile_width) * s.height.div_ceil(s.tile_height);
    let flash: usize = loaded
        .objects
        .iter()
        .map(|o| o.mesh.flash_bytes() + o.texture.as_ref().map_or(0, |t| t.flash_bytes()))
        .sum();
    let mut out = String::new();
    let _ = writeln!(out, "scene: {}", loaded.source.path.display());
    let _ = writeln!(
        out,
        "  {}, {} vertices, {} triangles, {}",
        plural(scene.objects.len(), "object"),
        thousands(vertices as u64),
        thousands(triangles as u64),
        plural(scene.lights.len(), "light")
    );
    let _ = writeln!(
        out,
        "  {}x{} {}, tile {}x{} ({}), depth {}, perspective {}, subpixel {} bits, filter {}, \
         shadow map {}x{} {}",
        s.width,
        s.height,
        r.format.name(),
        s.tile_width,
        s.tile_height,
        plural(tiles as usize, "tile"),
        match s.depth {
            DepthMode::Painter => "painter (sorted, no depth buffer)".to_string(),
            other => lower(other),
        },
        lower(s.perspective),
        s.subpixel.get(),
        lower(s.filter),
        s.shadow_map_size,
        s.shadow_map_size,
        lower(s.shadow_filter),
    );
    let fx = s.effects;
    let on = |b: bool| if b { "on" } else { "off" };
    let _ = writeln!(
        out,
        "  effects: shadows {}, reflections {}, transparency {}, textures {}, phong {}",
        on(fx.shadows),
        on(fx.reflections),
        on(fx.transparency),
        on(fx.textures),
        on(fx.phong)
    );
    let _ = writeln!(
        out,
        "  RAM on a microcontroller: {} bytes of buffers; meshes and textures in flash: {} bytes",
        thousands(plan.memory().total() as u64),
        thousands(flash as u64)
    );
    out
}

/// The output file of `frame` (with a frame number when there are several), and of a debug
/// view.
fn frame_path(base: &Path, frame: u32, numbered: bool, view: Option<DebugView>) -> PathBuf {
    let stem = base
        .file_stem()
        .map_or_else(|| "frame".into(), |s| s.to_string_lossy().into_owned());
    let mut name = stem;
    if numbered {
        let _ = write!(name, "-{frame:04}");
    }
    if let Some(v) = view {
        let _ = write!(name, ".{}", v.suffix());
    }
    name.push_str(".png");
    base.with_file_name(name)
}

fn write_png(path: &Path, w: u32, h: u32, rgb: &[u8]) -> Result<(), CliError> {
    fixel::host::write_png(path, w, h, rgb).map_err(|e| {
        CliError::new(
            Exit::Output,
            format!("{}: cannot write the PNG: {e}", path.display()),
        )
    })
}

/// Totals over the frames rendered.
#[derive(Default)]
struct Totals {
    frames: u32,
    times: Vec<Duration>,
    stats: SceneStats,
    overdraw_fragments: u64,
    covered: u64,
    max_overdraw: u32,
    tiles: u32,
    solid_tiles: u32,
    written: Vec<PathBuf>,
}

fn add(t: &mut SceneStats, s: &SceneStats) {
    let f = &mut t.frame;
    let g = &s.frame;
    f.triangles_in += g.triangles_in;
    f.triangles_rejected += g.triangles_rejected;
    f.triangles_clipped += g.triangles_clipped;
    f.triangles_outside += g.triangles_outside;
    f.triangles_culled += g.triangles_culled;
    f.triangles_degenerate += g.triangles_degenerate;
    f.triangles_rasterized += g.triangles_rasterized;
    f.fragments_tested += g.fragments_tested;
    f.fragments_passed += g.fragments_passed;
    f.tiles_flushed += g.tiles_flushed;
    f.tiles_solid += g.tiles_solid;
    t.shadow_texels_written += s.shadow_texels_written;
    t.cube_faces_rendered += s.cube_faces_rendered;
    t.sort_entries += s.sort_entries;
    t.passes += s.passes;
}

/// `fixel render`.
pub fn render(args: &RenderArgs) -> Result<(), CliError> {
    let loaded = load::load(&args.scene)?;
    let resolved = build::resolve(&loaded, &args.settings);
    match resolved.format {
        ColorFormat::Rgb565 => render_as::<Rgb565>(args, &loaded, &resolved),
        ColorFormat::Rgb888 => render_as::<Rgb888>(args, &loaded, &resolved),
    }
}

/// The frame buffers a plan asks for.
struct Buffers<C> {
    color: Vec<C>,
    depth16: Vec<u16>,
    depth32: Vec<u32>,
    shadow: Vec<u16>,
    environment: Vec<u16>,
    environment_band: Vec<Rgb565>,
    environment_depth: Vec<u16>,
    sort: Vec<fixel::order::SortEntry>,
}

impl<C: Copy + Default> Buffers<C> {
    fn new(plan: &Plan<'_>, depth: DepthMode) -> Self {
        let n = plan.tile_pixels();
        Buffers {
            color: vec![C::default(); n],
            depth16: if depth == DepthMode::Z16 {
                vec![0; n]
            } else {
                Vec::new()
            },
            depth32: if depth == DepthMode::Z32 {
                vec![0; n]
            } else {
                Vec::new()
            },
            shadow: vec![0; plan.shadow_texels()],
            environment: vec![0; plan.environment_texels()],
            environment_band: vec![Rgb565::default(); plan.environment_band_texels()],
            environment_depth: vec![0; plan.environment_band_texels()],
            sort: vec![fixel::order::SortEntry::EMPTY; plan.sort_entries()],
        }
    }

    fn scene_buffers(&mut self) -> SceneBuffers<'_, C> {
        SceneBuffers::new(&mut self.color)
            .with_depth16(&mut self.depth16)
            .with_depth32(&mut self.depth32)
            .with_shadow(&mut self.shadow)
            .with_environment(
                &mut self.environment,
                &mut self.environment_band,
                &mut self.environment_depth,
            )
            .with_sort(&mut self.sort)
    }
}

fn render_failed<E: core::fmt::Display>(e: SceneRenderError<E>) -> CliError {
    let message = match e {
        SceneRenderError::BufferTooSmall { .. } => format!("internal: {e}"),
        e => e.to_string(),
    };
    CliError::new(Exit::Render, message)
}

/// Where the frames go.
enum Output {
    /// Files named after this base path (`frame_path`).
    Files(PathBuf),
    /// The one frame to standard output.
    Stdout,
    /// Only the animated PNG.
    Nothing,
}

fn usage(message: String) -> CliError {
    CliError::new(Exit::Usage, message)
}

/// The scene file's name without extension (`scene` for standard input).
fn scene_stem(scene: &Path) -> String {
    if scene == Path::new("-") {
        return "scene".into();
    }
    scene
        .file_stem()
        .map_or_else(|| "frame".into(), |s| s.to_string_lossy().into_owned())
}

/// Refuses an output name whose extension is not one of `allowed` (no extension is fine).
fn check_extension(flag: &str, path: &Path, allowed: &[&str]) -> Result<(), CliError> {
    match path.extension() {
        Some(e) if !allowed.iter().any(|a| e.eq_ignore_ascii_case(a)) => Err(usage(format!(
            "{flag} {}: fixel writes PNG files only; name the file .{} (or give no extension)",
            path.display(),
            allowed.join(" or .")
        ))),
        _ => Ok(()),
    }
}

/// Creates the directory `path` is to be written in, if it is missing.
fn create_parent(path: &Path) -> Result<(), CliError> {
    match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() && !dir.is_dir() => std::fs::create_dir_all(dir)
            .map_err(|e| {
                CliError::new(
                    Exit::Output,
                    format!(
                        "{}: cannot create the directory for {}: {e}",
                        dir.display(),
                        path.display()
                    ),
                )
            }),
        _ => Ok(()),
    }
}

/// Where `-o` sends the frames of a run of `count`.
fn output(args: &RenderArgs, count: u32) -> Result<Output, CliError> {
    let Some(o) = &args.output else {
        return Ok(match args.apng {
            Some(_) => Output::Nothing,
            None => Output::Files(PathBuf::from(scene_stem(&args.scene))),
        });
    };
    if o == Path::new("-") {
        if count > 1 {
            return Err(usage(format!(
                "-o - writes one frame to standard output and {count} frames are asked for; \
                 write files (-o NAME.png) or an animated PNG (--apng NAME.png)"
            )));
        }
        if !args.debug.is_empty() {
            return Err(usage(
                "-o -: the debug views are written as files next to the frame; give a file \
                 name (-o NAME.png)"
                    .into(),
            ));
        }
        if std::io::IsTerminal::is_terminal(&std::io::stdout()) {
            return Err(usage(
                "-o -: standard output is a terminal; redirect it to a file or a program \
                 (fixel render SCENE -o - > out.png)"
                    .into(),
            ));
        }
        return Ok(Output::Stdout);
    }
    let text = o.to_string_lossy();
    if o.is_dir() || text.ends_with('/') || text.ends_with(std::path::MAIN_SEPARATOR) {
        return Ok(Output::Files(o.join(scene_stem(&args.scene))));
    }
    check_extension("-o", o, &["png"])?;
    Ok(Output::Files(o.clone()))
}

fn write_stdout(w: u32, h: u32, rgb: &[u8]) -> Result<(), CliError> {
    let fail = |e: &dyn std::fmt::Display| {
        CliError::new(
            Exit::Output,
            format!("-o -: cannot write the PNG to standard output: {e}"),
        )
    };
    let stdout = std::io::stdout().lock();
    let mut enc = png::Encoder::new(std::io::BufWriter::new(stdout), w, h);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut writer = enc.write_header().map_err(|e| fail(&e))?;
    writer.write_image_data(rgb).map_err(|e| fail(&e))?;
    writer.finish().map_err(|e| fail(&e))
}

fn render_as<C>(args: &RenderArgs, loaded: &Loaded, resolved: &Resolved) -> Result<(), CliError>
where
    C: PixelColor
        + Default
        + From<Rgb888>
        + Into<Rgb888>
        + fixel::shade::blend::Blend
        + core::fmt::Debug,
{
    let views = build::views(loaded)?;
    let lights = build::lights(loaded);
    let settings = resolved.settings;
    let (w, h) = (settings.width, settings.height);
    let first = build::objects(loaded, &views, 0)?;
    let plan = make_plan(
        loaded,
        resolved,
        &build::scene(loaded, &first, &lights, settings, resolved.pose),
        0,
    )?;
    notes(resolved, &args.settings, &plan);
    if args.plan {
        let scene = build::scene(loaded, &first, &lights, settings, resolved.pose);
        print!("{}", describe(loaded, resolved, &scene, &plan));
        println!("{}", named_plan(loaded, &plan));
        return Ok(());
    }
    if args.debug.contains(&DebugView::Depth) && settings.depth == DepthMode::Painter {
        return Err(CliError::new(
            Exit::Settings,
            "--debug depth: painter's mode (depth = \"painter\") has no depth buffer to show",
        ));
    }
    let (start, end) = match args.frames {
        None => (0, 1),
        Some(FrameSpec::Range(a, b)) => (a, b),
        Some(FrameSpec::All) => (0, resolved.frames),
    };
    let count = end - start;
    if count > MAX_FRAMES && !args.allow_many_frames {
        let asked = match args.frames {
            Some(FrameSpec::All) => format!("all ([render] frames = {})", resolved.frames),
            _ => format!("{start}..{end}"),
        };
        return Err(usage(format!(
            "--frames {asked}: {} frames; one run renders at most {} frames \
             unless --allow-many-frames is given",
            thousands(count as u64),
            thousands(MAX_FRAMES as u64)
        )));
    }
    let numbered = count > 1;
    let out = output(args, count)?;
    if let Some(d) = args.orbit.filter(|_| count == 1) {
        eprintln!(
            "warning: --orbit {d} has no effect on a single frame: the camera turns over the \
             frames of --frames"
        );
    }
    if let (Some(fps), None) = (args.fps, &args.apng) {
        eprintln!("warning: --fps {fps} has no effect without --apng");
    }
    if let Output::Files(base) = &out {
        create_parent(base)?;
    }
    let mut apng = match &args.apng {
        Some(p) => {
            check_extension("--apng", p, &["png", "apng"])?;
            create_parent(p)?;
            Some(Apng::create(p, w, h, count, args.fps.unwrap_or(25))?)
        }
        None => None,
    };
    // With the image on stdout, the text goes to stderr.
    let say = |text: &str| {
        if matches!(out, Output::Stdout) {
            eprint!("{text}");
        } else {
            print!("{text}");
        }
    };
    let mut buffers = Buffers::<C>::new(&plan, settings.depth);
    // The depth view reads the depth tile after a full-screen frame.
    let depth_view = args.debug.contains(&DebugView::Depth);
    let full_screen = settings.tile_width == w && settings.tile_height == h;
    let mut full = if depth_view && !full_screen {
        let mut s = settings;
        s.tile_width = w;
        s.tile_height = h;
        let scene = build::scene(loaded, &first, &lights, s, resolved.pose);
        let p = make_plan(loaded, resolved, &scene, 0)?;
        let b = Buffers::<C>::new(&p, s.depth);
        Some((s, b))
    } else {
        None
    };
    if !args.quiet {
        let objects = build::objects(loaded, &views, start)?;
        let scene = build::scene(loaded, &objects, &lights, settings, resolved.pose);
        say(&describe(loaded, resolved, &scene, &plan));
    }
    let mut progress = Some(Progress::new(
        args.quiet,
        count,
        w.div_ceil(settings.tile_width.max(1)),
        h.div_ceil(settings.tile_height.max(1)),
    ));
    let mut totals = Totals::default();
    for frame in start..end {
        let index = frame - start;
        let pose = match args.orbit {
            Some(d) => resolved.pose.orbit(d * f64::from(index) / f64::from(count)),
            None => resolved.pose,
        };
        let objects = build::objects(loaded, &views, frame)?;
        let scene = build::scene(loaded, &objects, &lights, settings, pose);
        build::check_transforms(loaded, &scene, frame)?;
        // Every frame's scene is planned (and checked) again: a plan renders its own scene.
        // The buffers of the first frame's plan fit every frame (the same objects, lights
        // and settings; only the matrices and the camera move).
        let frame_plan = make_plan(loaded, resolved, &scene, frame)?;
        let mut target = Recorder::<C>::new(w, h);
        if let Some(p) = &mut progress {
            p.frame(index, frame);
        }
        target.progress = progress.take();
        let t0 = Instant::now();
        let result = scene::render(&frame_plan, &mut buffers.scene_buffers(), &mut target);
        progress = target.progress.take();
        let stats = result.map_err(render_failed)?;
        totals.times.push(t0.elapsed());
        totals.frames += 1;
        add(&mut totals.stats, &stats);
        totals.tiles += target.flushes.len() as u32;
        totals.solid_tiles += target.flushes.iter().filter(|(_, s)| *s).count() as u32;
        let rgb = target.frame.to_rgb8();
        let counts = debug::overdraw_counts(&scene)
            .map_err(|e| CliError::new(Exit::Render, format!("overdraw count: {e}")))?;
        for &n in &counts {
            if n > 0 {
                totals.covered += 1;
                totals.overdraw_fragments += n as u64;
                totals.max_overdraw = totals.max_overdraw.max(n);
            }
        }
        match &out {
            Output::Nothing => {}
            Output::Stdout => {
                write_stdout(w, h, &rgb)?;
                totals.written.push(PathBuf::from("standard output"));
            }
            Output::Files(base) => {
                let path = frame_path(base, frame, numbered, None);
                write_png(&path, w, h, &rgb)?;
                totals.written.push(path);
                for view in &args.debug {
                    let path = frame_path(base, frame, numbered, Some(*view));
                    let image = match view {
                        DebugView::Tiles => debug::tile_grid(&rgb, w, h, &target.flushes),
                        DebugView::Overdraw => debug::heat_map(&counts),
                        DebugView::Depth => {
                            let b = match &mut full {
                                Some((s, b)) => {
                                    let scene = build::scene(loaded, &objects, &lights, *s, pose);
                                    let p = make_plan(loaded, resolved, &scene, frame)?;
                                    let mut sink = Recorder::<C>::new(w, h);
                                    scene::render(&p, &mut b.scene_buffers(), &mut sink)
                                        .map_err(render_failed)?;
                                    &*b
                                }
                                None => &buffers,
                            };
                            let pixels = (w * h) as usize;
                            match settings.depth {
                                DepthMode::Z32 => {
                                    debug::depth_grey(&b.depth32[..pixels], u32::MAX).0
                                }
                                _ => debug::depth_grey(&b.depth16[..pixels], u16::MAX).0,
                            }
                        }
                    };
                    write_png(&path, w, h, &image)?;
                    totals.written.push(path);
                }
            }
        }
        if let Some(a) = &mut apng {
            a.frame(&rgb)?;
        }
    }
    if let Some(p) = progress {
        p.finish();
    }
    if let Some(a) = apng {
        let path = a.path.clone();
        a.finish()?;
        totals.written.push(path);
    }
    if !args.quiet {
        say(&summary(&totals, start, end, &plan));
    }
    Ok(())
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1000.0
}

fn summary(t: &Totals, start: u32, end: u32, plan: &Plan<'_>) -> String {
    let n = t.frames.max(1) as u64;
    let per = |v: u32| thousands(v as u64 / n);
    let f = &t.stats.frame;
    let mut out = String::new();
    let total: Duration = t.times.iter().sum();
    let min = t.times.iter().min().copied().unwrap_or_default();
    let max = t.times.iter().max().copied().unwrap_or_default();
    let frames = if end - start == 1 {
        format!("frame {start}")
    } else {
        format!("{} frames ({start}..{end})", t.frames)
    };
    let _ = writeln!(
        out,
        "rendered {frames}: {:.3} ms per frame (min {:.3}, max {:.3}), {:.1} frames/s",
        ms(total) / n as f64,
        ms(min),
        ms(max),
        if total.is_zero() {
            0.0
        } else {
            t.frames as f64 / total.as_secs_f64()
        }
    );
    let _ = writeln!(
        out,
        "  triangles per frame: {} in, {} rasterized, {} culled, {} clipped, {} outside, {} \
         degenerate, {} rejected (summed over tiles)",
        per(f.triangles_in),
        per(f.triangles_rasterized),
        per(f.triangles_culled),
        per(f.triangles_clipped),
        per(f.triangles_outside),
        per(f.triangles_degenerate),
        per(f.triangles_rejected),
    );
    let overdraw = if t.covered == 0 {
        0.0
    } else {
        t.overdraw_fragments as f64 / t.covered as f64
    };
    let _ = writeln!(
        out,
        "  fragments per frame: {} depth-tested, {} written; {} pixels covered, overdraw {:.2} \
         fragments per covered pixel (max {})",
        per(f.fragments_tested),
        per(f.fragments_passed),
        thousands(t.covered / n),
        overdraw,
        t.max_overdraw
    );
    let _ = writeln!(
        out,
        "  tiles per frame: {} flushed, {} empty (fill_solid); passes per frame: {}; shadow \
         texels {}, cube faces {}, sort entries {}",
        thousands(t.tiles as u64 / n),
        thousands(t.solid_tiles as u64 / n),
        per(t.stats.passes),
        per(t.stats.shadow_texels_written),
        per(t.stats.cube_faces_rendered),
        per(t.stats.sort_entries),
    );
    let m = &plan.memory();
    let _ = writeln!(
        out,
        "  memory: colour tile {}, depth tile {}, shadow maps {}, environment {}, sort {}: {} \
         bytes",
        thousands(m.color_tile as u64),
        thousands(m.depth_tile as u64),
        thousands(m.shadow_maps as u64),
        thousands(m.environment as u64),
        thousands(m.sort as u64),
        thousands(m.total() as u64)
    );
    match t.written.len() {
        0 => {}
        1..=4 => {
            let names: Vec<String> = t.written.iter().map(|p| p.display().to_string()).collect();
            let _ = writeln!(out, "wrote {}", names.join(", "));
        }
        k => {
            let _ = writeln!(
                out,
                "wrote {k} files: {} ... {}",
                t.written[0].display(),
                t.written[k - 1].display()
            );
        }
    }
    out
}

/// An animated PNG written frame by frame.
struct Apng {
    path: PathBuf,
    writer: png::Writer<std::io::BufWriter<std::fs::File>>,
}

impl Apng {
    fn create(path: &Path, w: u32, h: u32, frames: u32, fps: u16) -> Result<Apng, CliError> {
        let fail = |e: &dyn std::fmt::Display| {
            CliError::new(
                Exit::Output,
                format!("{}: cannot write the animated PNG: {e}", path.display()),
            )
        };
        let file = std::fs::File::create(path).map_err(|e| fail(&e))?;
        let mut enc = png::Encoder::new(std::io::BufWriter::new(file), w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_animated(frames, 0).map_err(|e| fail(&e))?;
        enc.set_frame_delay(1, fps).map_err(|e| fail(&e))?;
        let writer = enc.write_header().map_err(|e| fail(&e))?;
        Ok(Apng {
            path: path.to_path_buf(),
            writer,
        })
    }

    fn frame(&mut self, rgb: &[u8]) -> Result<(), CliError> {
        self.writer.write_image_data(rgb).map_err(|e| {
            CliError::new(
                Exit::Output,
                format!(
                    "{}: cannot write the animated PNG: {e}",
                    self.path.display()
                ),
            )
        })
    }

    fn finish(self) -> Result<(), CliError> {
        let path = self.path;
        self.writer.finish().map_err(|e| {
            CliError::new(
                Exit::Output,
                format!("{}: cannot write the animated PNG: {e}", path.display()),
            )
        })
    }
}
