//! Scene S4: each variant's frames show its effects, a renderer compiled for a variant's
//! features draws exactly what the full renderer draws, and one compiled without a feature the
//! plan needs refuses the frame before drawing.

use embedded_graphics_core::pixelcolor::raw::{RawData, RawU16};
use embedded_graphics_core::pixelcolor::Rgb565;
use fixel::host::{render_scene_rgb565, FrameBuffer};
use fixel::order::SortEntry;
use fixel::scene::{
    render_with, Features, Plan, Profile, SceneBuffers, SceneError, SceneRenderError,
};
use fixel::scenes::s4::{self, Variant};

/// The frame's pixels as the firmware streams them: little-endian Rgb565, row by row.
pub fn bytes(frame: &FrameBuffer<Rgb565>) -> Vec<u8> {
    frame
        .pixels()
        .iter()
        .flat_map(|&c| RawU16::from(c).into_inner().to_le_bytes())
        .collect()
}

fn host_frame(v: Variant, frame: u32) -> Vec<u8> {
    let s4 = s4::scene(v).unwrap();
    bytes(&render_scene_rgb565(&s4.scene(frame)).unwrap().frame)
}

#[test]
fn each_variant_shows_its_effects() {
    let all = host_frame(Variant::All, 0);
    let differs = |a: &[u8], b: &[u8]| a.chunks(2).zip(b.chunks(2)).filter(|(x, y)| x != y).count();
    for v in [
        Variant::NoShadow,
        Variant::NoReflection,
        Variant::NoTransparency,
        Variant::NoTexture,
        Variant::NoPhong,
        Variant::None,
    ] {
        let n = differs(&all, &host_frame(v, 0));
        assert!(n > 100, "{}: only {n} pixels differ from s4-all", v.name());
    }
    let none = host_frame(Variant::None, 0);
    assert!(differs(&none, &host_frame(Variant::NoPhong, 0)) > 100);
    // The orbit moves the camera.
    assert!(differs(&all, &host_frame(Variant::All, 50)) > 10_000);
}

/// S4 with every effect off, compiled for exactly its features.
struct PlainLit;
impl Profile for PlainLit {
    const FEATURES: Features = Variant::None.features();
}

/// [`PlainLit`] without the vertex cache: every vertex shaded per triangle.
struct PlainLitUncached;
impl Profile for PlainLitUncached {
    const FEATURES: Features = Variant::None.features();
    const VERTEX_CACHE: bool = false;
}

fn render_profile<P: Profile>(
    plan: &Plan<'_>,
) -> Result<FrameBuffer<Rgb565>, SceneRenderError<core::convert::Infallible>> {
    let n = plan.tile_pixels();
    let (mut color, mut depth) = (vec![Rgb565::default(); n], vec![0u16; n]);
    let mut shadow = vec![0u16; plan.shadow_texels()];
    let mut sort = vec![SortEntry::EMPTY; plan.sort_entries()];
    let mut buffers = SceneBuffers::new(&mut color)
        .with_depth16(&mut depth)
        .with_shadow(&mut shadow)
        .with_sort(&mut sort);
    let mut frame = FrameBuffer::<Rgb565>::new(s4::WIDTH, s4::HEIGHT);
    render_with::<P, _, _>(plan, &mut buffers, &mut frame)?;
    Ok(frame)
}

#[test]
fn a_variant_profile_draws_what_the_full_renderer_draws() {
    let s4 = s4::scene(Variant::None).unwrap();
    for frame in s4::FRAMES {
        let scene = s4.scene(frame);
        let plan = Plan::new(&scene, 2).unwrap();
        let own = render_profile::<PlainLit>(&plan).unwrap();
        let host = host_frame(Variant::None, frame);
        assert!(bytes(&own) == host, "frame {frame}");
        let uncached = render_profile::<PlainLitUncached>(&plan).unwrap();
        assert!(
            bytes(&uncached) == host,
            "frame {frame} without the vertex cache"
        );
    }
}

#[test]
fn a_profile_without_a_needed_feature_refuses_the_frame() {
    for v in Variant::ALL {
        let s4 = s4::scene(v).unwrap();
        let scene = s4.scene(0);
        let plan = Plan::new(&scene, 2).unwrap();
        let missing = v.features().without(PlainLit::FEATURES);
        match render_profile::<PlainLit>(&plan) {
            Ok(_) => assert!(missing.is_empty(), "{} rendered", v.name()),
            Err(SceneRenderError::Scene(SceneError::NotCompiled { missing: m })) => {
                assert_eq!(m, missing, "{}", v.name())
            }
            Err(e) => panic!("{}: {e:?}", v.name()),
        }
    }
}

#[test]
fn every_tile_size_renders_the_same_frame() {
    // Tiles skip the triangles outside them before shading: no tile size may change a pixel.
    for v in [Variant::All, Variant::None] {
        let s4 = s4::scene(v).unwrap();
        for frame in [0, 50] {
            let mut scene = s4.scene(frame);
            let banded = bytes(&render_scene_rgb565(&scene).unwrap().frame);
            for (w, h) in [(240, 240), (48, 40), (7, 240)] {
                scene.settings.tile_width = w;
                scene.settings.tile_height = h;
                let other = bytes(&render_scene_rgb565(&scene).unwrap().frame);
                assert!(
                    banded == other,
                    "{} frame {frame}: {w}x{h} tiles differ",
                    v.name()
                );
            }
        }
    }
}

#[test]
fn the_plan_text_names_the_features_it_needs() {
    let s3 = fixel::scenes::s3::scene(fixel::scene::Effects::ALL).unwrap();
    let text = Plan::new(&s3.scene(), 4).unwrap().to_string();
    assert!(
        text.ends_with(
            "renderer features: UNLIT | GOURAUD | PHONG | SHADOWS | SHADOW_PCF2X2 | \
             STATIC_REFLECTION | BLEND | TEXTURE_RGB565 | TEXTURE_RGBA8888 | BILINEAR | REPEAT | \
             CLAMP | EXACT | Z16"
        ),
        "{text}"
    );
}
