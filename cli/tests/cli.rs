//! End-to-end tests of the `fixel` binary (package `fixel-cli`): the shipped scene files render to
//! pinned pixels, the S1 and S3 scene files give exactly the pixels of their Rust versions,
//! the plan matches the library's, the debug views and animations are written, and every
//! class of bad input is refused with its message and exit code, without a panic.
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
    let n = plan.tile_pixels;
    let mut color = vec![C::default(); n];
    let mut depth16 = vec![0u16; n];
    let mut shadow = vec![0u16; plan.shadow_texels];
    let mut environment = vec![0u16; plan.environment_texels];
    let mut band = vec![Rgb565::default(); plan.environment_band_texels];
    let mut env_depth = vec![0u16; plan.environment_band_texels];
    let mut sort = vec![fixel::order::SortEntry::EMPTY; plan.sort_entries];
    let mut buffers = SceneBuffers {
        color: &mut color,
        depth16: &mut depth16,
        depth32: &mut [],
        shadow: &mut shadow,
        environment: &mut environment,
        environment_band: &mut band,
        environment_depth: &mut env_depth,
        sort: &mut sort,
    };
    let mut fb = FrameBuffer::<C>::new(320, 240);
    fixel::scene::render(&scene, &plan, &mut buffers, &mut fb).unwrap();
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
        ("s1-gouraud", 0, 0x6357_8d16_e370_6da8),
        ("s3", 0, 0xd118_7c96_003e_bd21),
        ("showcase", 0, 0xfc66_4c84_2b89_f7d8),
        ("showcase", 30, 0xdefe_9f20_cd7a_9d52),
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

#[test]
fn plan_prints_the_library_plan_and_renders_nothing() {
    let stdout = ok(&["plan", "examples/scenes/s3.toml"]);
    let s3 = fixel::scenes::s3::scene(Effects::ALL).unwrap();
    let plan = Plan::new(&s3.scene(), 4).unwrap();
    assert!(stdout.contains(&plan.to_string()), "{stdout}\n---\n{plan}");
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
    assert_eq!(plan.memory.color_tile, 320 * 16 * 2);
    assert!(stdout.contains(&plan.to_string()), "{stdout}\n---\n{plan}");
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
        &["bad_value.toml:4:7: camera.fov: 200: a field of view must be between 0 and 180"],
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
    // The same from the command line names the flag.
    fails(
        &["plan", "examples/scenes/s1-flat.toml", "--tile", "320x400"],
        5,
        &["--tile 320x400: the tile height is 400; it must be at most the screen height 240"],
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
    fails(
        &[
            "render",
            "examples/scenes/s1-flat.toml",
            "-o",
            "/nonexistent-dir/x.png",
        ],
        6,
        &["/nonexistent-dir/x.png: cannot write the PNG"],
    );
}
