//! End-to-end tests of the `fixel` binary (package `fixel-cli`): the shipped scene files render to
//! pinned pixels, the S1 and S3 scene files give exactly the pixels of their Rust versions,
//! the plan matches the library's, the debug views and animations are written, and every
//! class of bad input is refused with its message and exit code, without a panic; `export`
//! checks `fixel export` (the module for the committed scene file and its refusals) and the
//! simulator's PNG of that scene file that the firmware test expects of the exported image.
//!
//! Hashes are FNV-1a 64 of the PNG's packed RGB pixels. If a renderer change moves pixels on
//! purpose, the failure prints the new hash to paste here (the S1/S3 equality tests do not
//! depend on the renderer's output, only on the scene files describing the same scenes).

use embedded_graphics_core::geometry::Size;
use embedded_graphics_core::pixelcolor::{Rgb565, Rgb888, RgbColor};
use fixel::host::{fnv1a64, read_png, FrameBuffer};
use fixel::pipeline::{Depth16, RenderState, Renderer, SubPixelBits, Viewport};
use fixel::scene::{Effects, Plan, SceneBuffers};
use fixel::scenes::{s1_mvp, sphere_mesh, S1_FLAT_COLOR};
use fixel::shade::{ConstantColor, GouraudFs, GouraudVs, TransformVs};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod export;

/// The repository root, where `examples/scenes/` is (the scene files are shared with the
/// library's documentation); this package is `cli/` in it.
fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// A fresh directory for one test's output.
fn out_dir(test: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("cli")
        .join(test);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs the binary from the repository root (scene paths as the README gives them).
fn fixel(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_fixel"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("the fixel binary runs")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// Runs and asserts success; returns stdout.
fn ok(args: &[&str]) -> String {
    let out = fixel(args);
    assert!(
        out.status.success(),
        "fixel {args:?} failed ({:?}):\n{}",
        out.status.code(),
        text(&out.stderr)
    );
    text(&out.stdout)
}

/// Runs and asserts failure with `code`, a message containing every one of `needles`, and no
/// panic; returns stderr.
fn fails(args: &[&str], code: i32, needles: &[&str]) -> String {
    let out = fixel(args);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(code), "fixel {args:?}:\n{err}");
    assert!(!err.contains("panicked"), "fixel {args:?} panicked:\n{err}");
    for n in needles {
        assert!(err.contains(n), "fixel {args:?}: {n:?} not in:\n{err}");
    }
    err
}

fn rgb(path: &Path) -> (u32, u32, Vec<u8>) {
    read_png(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// S1 frame `frame` at 320x240 in one tile, as the Rust version renders it.
fn s1_reference(frame: u32, gouraud: bool) -> Vec<u8> {
    let vp = Viewport::new(320, 240, SubPixelBits::DEFAULT).unwrap();
    let mut color = vec![Rgb888::BLACK; 320 * 240];
    let mut depth = vec![0u16; 320 * 240];
    let mut r =
        Renderer::<Rgb888, Depth16>::new(vp, Size::new(320, 240), &mut color, &mut depth).unwrap();
    let mesh = sphere_mesh().unwrap();
    let mvp = s1_mvp(frame, 320, 240).unwrap();
    let state = RenderState::default();
    let mut fb = FrameBuffer::<Rgb888>::new(320, 240);
    if gouraud {
        r.render(&mut fb, |t| {
            t.draw(&mesh, &GouraudVs { mvp }, &GouraudFs, &state)
        })
        .unwrap();
    } else {
        let fs = ConstantColor(S1_FLAT_COLOR);
        r.render(&mut fb, |t| {
            t.draw(&mesh, &TransformVs { mvp }, &fs, &state)
        })
        .unwrap();
    }
    fb.to_rgb8()
}

/// S3 as `fixel::scenes::s3` renders it through `fixel::scene`, with `tile` and colour `C`.
fn s3_reference<C>(effects: Effects, tile: (u32, u32)) -> Vec<u8>
where
    C: embedded_graphics_core::pixelcolor::PixelColor
        + Default
        + From<Rgb888>
        + Into<Rgb888>
        + fixel::shade::blend::Blend,
{
    let mut s3 = fixel::scenes::s3::scene(effects).unwrap();
    s3.settings.tile_width = tile.0;
    s3.settings.tile_height = tile.1;
    let scene = s3.scene();
    let plan = Plan::new(&scene, core::mem::size_of::<C>()).unwrap();
    let n = plan.tile_pixels();
    let mut color = vec![C::default(); n];
    let mut depth16 = vec![0u16; n];
    let mut shadow = vec![0u16; plan.shadow_texels()];
    let mut environment = vec![0u16; plan.environment_texels()];
    let mut band = vec![Rgb565::default(); plan.environment_band_texels()];
    let mut env_depth = vec![0u16; plan.environment_band_texels()];
    let mut sort = vec![fixel::order::SortEntry::EMPTY; plan.sort_entries()];
    let mut buffers = SceneBuffers::new(&mut color)
        .with_depth16(&mut depth16)
        .with_shadow(&mut shadow)
        .with_environment(&mut environment, &mut band, &mut env_depth)
        .with_sort(&mut sort);
    let mut fb = FrameBuffer::<C>::new(320, 240);
    fixel::scene::render(&plan, &mut buffers, &mut fb).unwrap();
    fb.to_rgb8()
}

/// Asserts two RGB frames are equal, naming the first differing pixels.
fn same_pixels(what: &str, got: &[u8], want: &[u8]) {
    assert_eq!(got.len(), want.len(), "{what}: size");
    let diff: Vec<usize> = (0..got.len() / 3)
        .filter(|&i| got[3 * i..3 * i + 3] != want[3 * i..3 * i + 3])
        .collect();
    assert!(
        diff.is_empty(),
        "{what}: {} pixels differ, first at {:?}",
        diff.len(),
        diff.iter()
            .take(5)
            .map(|i| (i % 320, i / 320))
            .collect::<Vec<_>>()
    );
}

// ---- the shipped scenes ----

#[test]
fn s1_flat_scene_file_gives_the_rust_pixels_frame_by_frame() {
    let d = out_dir("s1_flat");
    let out = d.join("s1.png");
    let anim = d.join("anim.png");
    let stdout = ok(&[
        "render",
        "examples/scenes/s1-flat.toml",
        "-o",
        p(&out),
        "--frames",
        "36..=38",
        "--apng",
        p(&anim),
    ]);
    for frame in 36..=38 {
        let (w, h, got) = rgb(&d.join(format!("s1-{frame:04}.png")));
        assert_eq!((w, h), (320, 240));
        same_pixels(
            &format!("s1 flat frame {frame}"),
            &got,
            &s1_reference(frame, false),
        );
    }
    assert!(!out.exists(), "numbered frames only");
    // The animated PNG holds 3 frames: acTL's num_frames.
    let bytes = std::fs::read(&anim).unwrap();
    let at = bytes.windows(4).position(|w| w == b"acTL").unwrap();
    assert_eq!(&bytes[at + 4..at + 8], &3u32.to_be_bytes());
    assert!(stdout.contains("rendered 3 frames (36..39)"), "{stdout}");
    assert!(stdout.contains("ms per frame"), "{stdout}");
    assert!(stdout.contains("1,984 triangles"), "{stdout}");
}

#[test]
fn s1_gouraud_scene_file_gives_the_rust_pixels() {
    // `benches/s1.rs` draws screen-linear Gouraud colour: the scene path's affine setting.
    // (At the default, exact, setting the scene corrects colour for perspective; its hash
    // is pinned below.)
    let d = out_dir("s1_gouraud");
    let out = d.join("g.png");
    ok(&[
        "render",
        "examples/scenes/s1-gouraud.toml",
        "-o",
        p(&out),
        "--frames",
        "150",
        "--perspective",
        "affine",
        "-q",
    ]);
    same_pixels(
        "s1 gouraud frame 150",
        &rgb(&out).2,
        &s1_reference(150, true),
    );
}

#[test]
fn s3_scene_file_gives_the_rust_pixels() {
    let d = out_dir("s3");
    let out = d.join("s3.png");
    ok(&["render", "examples/scenes/s3.toml", "-o", p(&out), "-q"]);
    same_pixels(
        "s3",
        &rgb(&out).2,
        &s3_reference::<Rgb888>(Effects::ALL, (320, 240)),
    );
}

#[test]
fn s3_scene_file_gives_the_rust_pixels_in_bands_rgb565_and_with_effects_off() {
    let d = out_dir("s3_variants");
    let out = d.join("band.png");
    ok(&[
        "render",
        "examples/scenes/s3.toml",
        "-o",
        p(&out),
        "--format",
        "rgb565",
        "--tile",
        "320x16",
        "-q",
    ]);
    same_pixels(
        "s3 rgb565 320x16",
        &rgb(&out).2,
        &s3_reference::<Rgb565>(Effects::ALL, (320, 16)),
    );
    let out = d.join("off.png");
    ok(&[
        "render",
        "examples/scenes/s3.toml",
        "-o",
        p(&out),
        "--no-shadows",
        "--no-reflections",
        "--no-transparency",
        "--no-textures",
        "--no-phong",
        "-q",
    ]);
    same_pixels(
        "s3 all effects off",
        &rgb(&out).2,
        &s3_reference::<Rgb888>(Effects::NONE, (320, 240)),
    );
}

/// Frame 0 (and a later frame for animations) of every shipped scene, pinned by hash.
#[test]
fn shipped_scenes_render_to_their_pinned_hashes() {
    const PINNED: &[(&str, u32, u64)] = &[
        ("s1-flat", 0, 0xcdb1_002e_9116_6909),
        ("s1-gouraud", 0, 0xce8b_ad48_4914_e384),
        ("s3", 0, 0x4b78_860d_02cc_fb1e),
        ("showcase", 0, 0x6d45_9486_0cbe_2711),
        ("showcase", 30, 0xf490_c813_93f7_9c57),
    ];
    let d = out_dir("hashes");
    let mut listed: Vec<String> = std::fs::read_dir(root().join("examples/scenes"))
        .unwrap()
        .filter_map(|e| {
            let name = e.ok()?.file_name().into_string().ok()?;
            name.strip_suffix(".toml").map(str::to_owned)
        })
        .collect();
    listed.sort();
    let mut pinned: Vec<String> = PINNED.iter().map(|(n, _, _)| n.to_string()).collect();
    pinned.dedup();
    pinned.sort();
    assert_eq!(listed, pinned, "every shipped scene is pinned here");
    let mut wrong = Vec::new();
    for (name, frame, hash) in PINNED {
        let out = d.join(format!("{name}-{frame}.png"));
        let frames = frame.to_string();
        ok(&[
            "render",
            &format!("examples/scenes/{name}.toml"),
            "-o",
            p(&out),
            "--frames",
            &frames,
            "-q",
        ]);
        let got = fnv1a64(&rgb(&out).2);
        if got != *hash {
            wrong.push(format!("(\"{name}\", {frame}, {got:#018x})"));
        }
    }
    assert!(wrong.is_empty(), "new hashes: {}", wrong.join(", "));
}

/// The library's plan text of S3 with the objects named as `s3.toml` names them.
fn s3_names(plan: &Plan<'_>) -> String {
    let mut text = plan.to_string();
    for (i, name) in ["floor", "torus", "ball", "pane"].iter().enumerate() {
        text = text.replace(
            &format!("  object {i}: "),
            &format!("  \"{name}\" (objects[{i}]): "),
        );
    }
    text
}

#[test]
fn plan_prints_the_library_plan_and_renders_nothing() {
    let stdout = ok(&["plan", "examples/scenes/s3.toml"]);
    let s3 = fixel::scenes::s3::scene(Effects::ALL).unwrap();
    let plan = Plan::new(&s3.scene(), 4).unwrap();
    let named = s3_names(&plan);
    assert!(stdout.contains(&named), "{stdout}\n---\n{named}");
    assert!(stdout.contains("4 objects, 1,791 vertices, 3,538 triangles, 1 light"));
    // A 320x16 Rgb565 band on the microcontroller.
    let stdout = ok(&[
        "plan",
        "examples/scenes/s3.toml",
        "--format",
        "rgb565",
        "--tile",
        "320x16",
    ]);
    let mut s3 = s3;
    s3.settings.tile_height = 16;
    let plan = Plan::new(&s3.scene(), 2).unwrap();
    assert_eq!(plan.memory().color_tile, 320 * 16 * 2);
    let named = s3_names(&plan);
    assert!(stdout.contains(&named), "{stdout}\n---\n{named}");
    // `render --plan` is the same and writes no image.
    let d = out_dir("plan");
    let out = d.join("never.png");
    let stdout = ok(&["render", "examples/scenes/s3.toml", "--plan", "-o", p(&out)]);
    assert!(stdout.contains("passes:"), "{stdout}");
    assert!(!out.exists());
}

#[test]
fn debug_views_show_depth_overdraw_and_tiles() {
    let d = out_dir("debug");
    let out = d.join("s1.png");
    ok(&[
        "render",
        "examples/scenes/s1-flat.toml",
        "-o",
        p(&out),
        "--tile",
        "320x16",
        "--debug",
        "depth,overdraw,tiles",
        "-q",
    ]);
    let covered = 35_156; // S1 frame 0 (tests/suite/golden.rs)
    let (_, _, depth) = rgb(&d.join("s1.depth.png"));
    let grey: Vec<u8> = depth.chunks(3).map(|c| c[0]).collect();
    assert_eq!(grey.iter().filter(|g| **g > 0).count(), covered);
    assert_eq!(grey.iter().max(), Some(&255), "the nearest pixel is white");
    assert_eq!(grey[0], 0, "nothing drawn is black");
    // The nearest point of the sphere is its centre, the farthest covered ones its rim.
    assert!(grey[120 * 320 + 160] > 250 && grey[120 * 320 + 55] < 120);
    // A convex mesh with back faces culled: exactly one fragment per covered pixel.
    let (_, _, heat) = rgb(&d.join("s1.overdraw.png"));
    let one = heat.chunks(3).filter(|c| *c == [0, 0, 170]).count();
    let none = heat.chunks(3).filter(|c| *c == [0, 0, 0]).count();
    assert_eq!((one, none), (covered, 320 * 240 - covered));
    // 320x16 bands: a magenta line on the first row of every band.
    let (_, _, tiles) = rgb(&d.join("s1.tiles.png"));
    for band in 0..15 {
        let i = 3 * (band * 16 * 320 + 100);
        assert_eq!(&tiles[i..i + 3], &[255, 0, 255], "band {band}");
    }
    // S3's top band has no geometry: flushed with fill_solid and dimmed to a third.
    let out = d.join("s3.png");
    ok(&[
        "render",
        "examples/scenes/s3.toml",
        "-o",
        p(&out),
        "--tile",
        "64x16",
        "--debug",
        "tiles",
        "-q",
    ]);
    let (_, _, tiles) = rgb(&d.join("s3.tiles.png"));
    let i = 3 * (5 * 320 + 5);
    assert_eq!(&tiles[i..i + 3], &[90 / 3, 110 / 3, 160 / 3]);
}

// ---- bad input: one test per class, message and exit code ----

#[test]
fn missing_scene_file_is_exit_3() {
    fails(
        &["render", "cli/tests/cli_data/no_such_scene.toml"],
        3,
        &["cli/tests/cli_data/no_such_scene.toml: cannot read the scene file"],
    );
}

#[test]
fn toml_syntax_error_names_file_line_and_column() {
    fails(
        &["render", "cli/tests/cli_data/bad_syntax.toml"],
        3,
        &[
            "cli/tests/cli_data/bad_syntax.toml:3:1: TOML syntax:",
            "3 | target = [0, 0, 0]",
        ],
    );
}

#[test]
fn wrong_type_names_the_key_path_and_line() {
    fails(
        &["render", "cli/tests/cli_data/bad_type.toml"],
        3,
        &[
            "cli/tests/cli_data/bad_type.toml:6:26: objects[0].mesh.sphere.radius: invalid type: string \"big\"",
        ],
    );
}

#[test]
fn unknown_key_is_named_with_the_accepted_ones() {
    fails(
        &["plan", "cli/tests/cli_data/unknown_key.toml"],
        3,
        &[
            "cli/tests/cli_data/unknown_key.toml:10:1: objects[0].material.colour: unknown field `colour`",
            "`color`",
        ],
    );
}

#[test]
fn out_of_range_value_names_key_and_limit() {
    fails(
        &["render", "cli/tests/cli_data/bad_value.toml"],
        3,
        &["bad_value.toml:4:7: camera.fov: 200: a field of view must be at least 0.01 and below 180 degrees"],
    );
}

#[test]
fn missing_obj_names_the_file_and_where_the_scene_names_it() {
    fails(
        &["render", "cli/tests/cli_data/missing_obj.toml"],
        4,
        &[
            "cli/tests/cli_data/no_such_teapot.obj: cannot read",
            "named by objects[0].mesh at cli/tests/cli_data/missing_obj.toml:7:1",
        ],
    );
}

#[test]
fn malformed_obj_names_the_file_line_and_problem() {
    fails(
        &["render", "cli/tests/cli_data/bad_obj.toml"],
        4,
        &["cli/tests/cli_data/broken.obj: line 5: face index 4 names a position"],
    );
}

#[test]
fn missing_png_names_the_file() {
    fails(
        &["render", "cli/tests/cli_data/missing_png.toml"],
        4,
        &[
            "cli/tests/cli_data/no_such_texture.png: cannot read",
            "objects[0].material.texture.file at cli/tests/cli_data/missing_png.toml:9:20",
        ],
    );
}

#[test]
fn malformed_png_names_the_file_and_problem() {
    fails(
        &["render", "cli/tests/cli_data/bad_png.toml"],
        4,
        &["cli/tests/cli_data/not_a.png: not a valid PNG"],
    );
}

#[test]
fn tile_larger_than_the_screen_is_refused_with_the_limit() {
    fails(
        &["render", "cli/tests/cli_data/tile_too_big.toml"],
        5,
        &["tile_too_big.toml:4:8: render.tile: 200x16: the tile width is 200; it must be at most the screen width 160"],
    );
}

#[test]
fn zero_and_huge_sizes_are_refused_with_the_limit() {
    fails(
        &["render", "cli/tests/cli_data/zero_size.toml"],
        5,
        &["zero_size.toml:2:9: render.width: 0: the width is 0; it must be 1..=4096"],
    );
    fails(
        &[
            "render",
            "examples/scenes/s1-flat.toml",
            "--size",
            "5000x100",
        ],
        5,
        &["--size 5000: the width is 5000; it must be 1..=4096"],
    );
    fails(
        &["render", "examples/scenes/s3.toml", "--shadow-map", "0"],
        5,
        &["--shadow-map 0: the shadow map size is 0; it must be 1..=4096"],
    );
}

#[test]
fn too_many_lights_are_refused_with_the_limit() {
    fails(
        &["render", "cli/tests/cli_data/too_many_lights.toml"],
        5,
        &["lights[16]: 17 lights; a scene has at most 16"],
    );
}

#[test]
fn a_material_its_mesh_cannot_feed_is_refused() {
    fails(
        &["render", "cli/tests/cli_data/no_uvs.toml"],
        5,
        &["objects[0]: object \"ball\": it is textured and the mesh has no texture coordinates"],
    );
}

#[test]
fn usage_errors_are_exit_2() {
    let out = fixel(&["render", "examples/scenes/s1-flat.toml", "--frames", "9..3"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("empty range of frames"));
    let out = fixel(&[
        "render",
        "examples/scenes/s1-flat.toml",
        "--format",
        "rgb444",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("\"rgb444\" is not one of rgb888, rgb565"));
}

#[test]
fn unwritable_output_is_exit_6() {
    // The directory cannot be made: its parent is a file.
    fails(
        &[
            "render",
            "cli/tests/cli_data/small.toml",
            "-o",
            "cli/tests/cli_data/small.toml/x.png",
        ],
        6,
        &["cli/tests/cli_data/small.toml: cannot create the directory for cli/tests/cli_data/small.toml/x.png"],
    );
    // The file cannot be written: a directory of that name is in the way.
    let d = out_dir("unwritable");
    std::fs::create_dir_all(d.join("x-0000.png")).unwrap();
    fails(
        &[
            "render",
            "cli/tests/cli_data/small.toml",
            "-o",
            p(&d.join("x.png")),
            "--frames",
            "0..2",
            "-q",
        ],
        6,
        &["x-0000.png: cannot write the PNG"],
    );
}

// ---- the command line never ignores what it is given ----

/// Runs with `stdin` as standard input, from the repository root.
fn fixel_stdin(args: &[&str], stdin: &[u8]) -> Output {
    use std::io::Write as _;
    let mut child = Command::new(env!("CARGO_BIN_EXE_fixel"))
        .args(args)
        .current_dir(root())
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("the fixel binary runs");
    child.stdin.take().unwrap().write_all(stdin).unwrap();
    child.wait_with_output().unwrap()
}

#[test]
fn an_existing_directory_as_output_gets_the_scene_name() {
    let d = out_dir("into_dir");
    let stdout = ok(&["render", "cli/tests/cli_data/small.toml", "-o", p(&d)]);
    let file = d.join("small.png");
    assert_eq!(rgb(&file).0, 64);
    assert!(
        stdout.contains(&format!("wrote {}", file.display())),
        "{stdout}"
    );
    assert!(!d.with_extension("png").exists(), "nothing beside it");
    // Numbered frames go into it too, and a name ending in / is a directory (created).
    let fresh = format!("{}/", d.join("new").display());
    ok(&[
        "render",
        "cli/tests/cli_data/small.toml",
        "-o",
        &fresh,
        "--frames",
        "3..5",
        "-q",
    ]);
    assert!(d.join("new/small-0003.png").exists() && d.join("new/small-0004.png").exists());
}

#[test]
fn missing_output_directories_are_created() {
    let d = out_dir("mkdir");
    let out = d.join("out/deeper/s1.png");
    let anim = d.join("anim/a.png");
    ok(&[
        "render",
        "cli/tests/cli_data/small.toml",
        "-o",
        p(&out),
        "--apng",
        p(&anim),
        "-q",
    ]);
    assert!(out.exists() && anim.exists());
}

#[test]
fn an_output_that_is_not_png_is_refused() {
    let d = out_dir("jpg");
    let out = d.join("out.jpg");
    fails(
        &["render", "cli/tests/cli_data/small.toml", "-o", p(&out)],
        2,
        &[&format!(
            "-o {}: fixel writes PNG files only; name the file .png (or give no extension)",
            out.display()
        )],
    );
    assert!(!d.join("out.png").exists() && !out.exists());
    fails(
        &[
            "render",
            "cli/tests/cli_data/small.toml",
            "--apng",
            p(&d.join("a.gif")),
        ],
        2,
        &["a.gif: fixel writes PNG files only; name the file .png or .apng"],
    );
    // No extension: .png is added.
    ok(&[
        "render",
        "cli/tests/cli_data/small.toml",
        "-o",
        p(&d.join("plain")),
        "-q",
    ]);
    assert!(d.join("plain.png").exists());
}

#[test]
fn dash_writes_the_png_to_stdout_and_reads_the_scene_from_stdin() {
    let d = out_dir("stdio");
    let file = d.join("file.png");
    ok(&[
        "render",
        "cli/tests/cli_data/small.toml",
        "-o",
        p(&file),
        "-q",
    ]);
    let out = fixel(&["render", "cli/tests/cli_data/small.toml", "-o", "-"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert!(out.stdout.starts_with(b"\x89PNG\r\n\x1a\n"));
    // The summary goes to stderr when stdout is the image.
    assert!(
        text(&out.stderr).contains("rendered frame 0"),
        "{}",
        text(&out.stderr)
    );
    let piped = d.join("piped.png");
    std::fs::write(&piped, &out.stdout).unwrap();
    assert_eq!(rgb(&piped), rgb(&file));
    fails(
        &[
            "render",
            "cli/tests/cli_data/small.toml",
            "-o",
            "-",
            "--frames",
            "0..3",
        ],
        2,
        &["-o - writes one frame to standard output and 3 frames are asked for"],
    );
    fails(
        &[
            "render",
            "cli/tests/cli_data/small.toml",
            "-o",
            "-",
            "--debug",
            "tiles",
        ],
        2,
        &["-o -: the debug views are written as files"],
    );
    // The scene from stdin: its texture path is relative to the current directory (the
    // repository root here).
    let scene = std::fs::read(root().join("cli/tests/cli_data/textures_assets.toml")).unwrap();
    let from_stdin = d.join("stdin.png");
    let out = fixel_stdin(&["render", "-", "-o", p(&from_stdin), "-q"], &scene);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert_eq!(rgb(&from_stdin).0, 32);
    // Its messages name <stdin>.
    let bad = std::fs::read(root().join("cli/tests/cli_data/bad_value.toml")).unwrap();
    let out = fixel_stdin(&["plan", "-"], &bad);
    assert_eq!(out.status.code(), Some(3));
    assert!(
        text(&out.stderr).contains("<stdin>:4:7: camera.fov: 200"),
        "{}",
        text(&out.stderr)
    );
}

#[test]
fn frame_ranges_beyond_the_limit_are_refused() {
    let d = out_dir("many");
    let out = d.join("f.png");
    fails(
        &[
            "render",
            "cli/tests/cli_data/small.toml",
            "--frames",
            "0..4000000000",
            "-o",
            p(&out),
        ],
        2,
        &["--frames 0..4000000000: 4,000,000,000 frames; one run renders at most 10,000 frames unless --allow-many-frames is given"],
    );
    assert_eq!(std::fs::read_dir(&d).unwrap().count(), 0, "nothing written");
    // The flag lifts the limit (here only planned, not rendered).
    ok(&[
        "render",
        "cli/tests/cli_data/small.toml",
        "--frames",
        "0..4000000000",
        "--allow-many-frames",
        "--plan",
    ]);
}

#[test]
fn progress_is_shown_on_stderr_unless_quiet() {
    let d = out_dir("progress");
    let args = |quiet: bool| {
        let mut a = vec![
            "render".to_string(),
            "cli/tests/cli_data/small.toml".into(),
            "-o".into(),
            p(&d.join("p.png")).into(),
            "--frames".into(),
            "0..2".into(),
        ];
        if quiet {
            a.push("-q".into());
        }
        a
    };
    let run = |a: Vec<String>| fixel(&a.iter().map(String::as_str).collect::<Vec<_>>());
    // stderr is a pipe here: plain lines, the first when the first frame starts.
    let out = run(args(false));
    assert!(out.status.success());
    let err = text(&out.stderr);
    assert!(
        err.contains("rendering frame 0 (1 of 2), tile row 1 of 6"),
        "{err}"
    );
    let out = run(args(true));
    assert!(out.status.success());
    assert_eq!(text(&out.stderr), "", "quiet");
}

#[test]
fn settings_without_effect_on_the_scene_are_warned_about() {
    let d = out_dir("no_effect");
    let out = fixel(&[
        "render",
        "cli/tests/cli_data/small.toml",
        "-o",
        p(&d.join("w.png")),
        "--shadow-map",
        "512",
        "--environment",
        "32",
        "--filter",
        "nearest",
        "--fps",
        "10",
        "--orbit",
        "90",
        "-q",
    ]);
    assert_eq!(out.status.code(), Some(0));
    let err = text(&out.stderr);
    for warning in [
        "warning: --shadow-map 512 has no effect: this scene renders no shadow map (no light has shadows = true, or shadows are switched off)",
        "warning: --environment 32 has no effect: this scene renders no environment map (no object has reflection = \"dynamic\", or reflections are switched off)",
        "warning: --filter nearest has no effect: no object is textured",
        "warning: --fps 10 has no effect without --apng",
        "warning: --orbit 90 has no effect on a single frame",
    ] {
        assert!(err.contains(warning), "{warning:?} not in:\n{err}");
    }
    // S3 has a shadow map (and `plan` warns too): only the environment has no effect, and
    // with shadows switched off the shadow map has none either.
    let out = fixel(&[
        "plan",
        "examples/scenes/s3.toml",
        "--shadow-map",
        "128",
        "--environment",
        "32",
    ]);
    let err = text(&out.stderr);
    assert!(!err.contains("--shadow-map"), "{err}");
    assert!(
        err.contains("warning: --environment 32 has no effect"),
        "{err}"
    );
    let out = fixel(&[
        "plan",
        "examples/scenes/s3.toml",
        "--shadow-map",
        "128",
        "--no-shadows",
    ]);
    assert!(text(&out.stderr).contains("warning: --shadow-map 128 has no effect"));
}

#[test]
fn invalid_utf8_is_reported_with_line_column_and_byte_offset() {
    let d = out_dir("utf8");
    let scene = d.join("latin1.toml");
    std::fs::write(
        &scene,
        b"[camera]\neye = [0, 0, 3]\n# caf\xe9\ntarget = [0, 0, 0]\n",
    )
    .unwrap();
    fails(
        &["render", p(&scene)],
        3,
        &[&format!(
            "{}:3:6: the scene file is not UTF-8 text: byte 0xe9 at byte offset 30 (line 3, column 6)",
            scene.display()
        )],
    );
}

#[test]
fn a_tiny_field_of_view_is_reported_against_the_camera() {
    let err = fails(
        &["render", "cli/tests/cli_data/tiny_fov.toml"],
        3,
        &["tiny_fov.toml:4:7: camera.fov: 1e-40: a field of view must be at least 0.01 and below 180 degrees"],
    );
    assert!(!err.contains("objects[0]"), "{err}");
}

#[test]
fn the_first_error_in_the_file_is_reported_not_the_first_key_alphabetically() {
    let err = fails(
        &["plan", "cli/tests/cli_data/two_errors.toml"],
        3,
        &["two_errors.toml:2:12: render.subpixel: 9: sub-pixel bits must be 0..=8"],
    );
    assert!(!err.contains("camera.fov"), "{err}");
}

#[test]
fn a_tile_larger_than_a_smaller_size_is_clamped() {
    // The showcase's 320x16 bands at 160x120: clamped to 160x16, silently.
    let d = out_dir("clamp");
    let out = d.join("small.png");
    let o = fixel(&[
        "render",
        "examples/scenes/showcase.toml",
        "--size",
        "160x120",
        "-o",
        p(&out),
        "-q",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert_eq!(text(&o.stderr), "");
    assert_eq!(rgb(&out).0, 160);
    // An explicit --tile larger than the screen is clamped with a note.
    let o = fixel(&["plan", "examples/scenes/s1-flat.toml", "--tile", "320x400"]);
    assert_eq!(o.status.code(), Some(0));
    assert!(
        text(&o.stderr).contains(
            "note: --tile 320x400 is larger than the 320x240 screen; rendering in 320x240 tiles"
        ),
        "{}",
        text(&o.stderr)
    );
    assert!(
        text(&o.stdout).contains("tile 320x240 (1 tile)"),
        "{}",
        text(&o.stdout)
    );
}

#[test]
fn eye_target_and_orbit_move_the_camera() {
    let d = out_dir("camera");
    let hash = |name: &str, extra: &[&str]| {
        let out = d.join(name);
        let mut args = vec![
            "render",
            "cli/tests/cli_data/unnamed.toml",
            "-o",
            p(&out),
            "-q",
        ];
        args.extend_from_slice(extra);
        ok(&args);
        fnv1a64(&rgb(&out).2)
    };
    let plain = hash("plain.png", &[]);
    assert_eq!(
        plain,
        hash("same.png", &["--eye", "0,0,4", "--target", "0,0,0"])
    );
    assert_ne!(plain, hash("moved.png", &["--eye", "1,0.5,4"]));
    assert_ne!(plain, hash("aimed.png", &["--target", "0.5,0,0"]));
    // Frame 0 of an orbit is the unturned camera; the next frames turn.
    ok(&[
        "render",
        "cli/tests/cli_data/unnamed.toml",
        "-o",
        p(&d.join("orbit.png")),
        "--frames",
        "0..2",
        "--orbit",
        "-90",
        "-q",
    ]);
    assert_eq!(fnv1a64(&rgb(&d.join("orbit-0000.png")).2), plain);
    assert_ne!(fnv1a64(&rgb(&d.join("orbit-0001.png")).2), plain);
    fails(
        &["render", "cli/tests/cli_data/unnamed.toml", "--eye", "1,2"],
        2,
        &["\"1,2\" is not X,Y,Z"],
    );
    fails(
        &["plan", "cli/tests/cli_data/unnamed.toml", "--eye", "0,0,0"],
        5,
        &["camera (moved by --eye/--target): the camera is degenerate"],
    );
}

#[test]
fn plan_names_objects_by_name_or_mesh() {
    let stdout = ok(&["plan", "cli/tests/cli_data/unnamed.toml"]);
    for line in [
        "  \"box\" (objects[0]): ",
        "  sphere (objects[1]): ",
        "  ../../../examples/scenes/models/gem.obj (objects[2]): ",
    ] {
        assert!(stdout.contains(line), "{line:?} not in:\n{stdout}");
    }
    assert!(!stdout.contains("  object "), "{stdout}");
}
