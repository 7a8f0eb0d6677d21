//! The render plan cannot be misused: it carries the scene it was made for, and
//! `Plan::new` refuses, with the limit and the value, every scene a frame could not render
//! as planned (an index, a lane or a byte count out of range) before a pixel is drawn.

use embedded_graphics_core::pixelcolor::Rgb888;
use fixel::host::{render_scene, FrameBuffer};
use fixel::math::{FloatError, Mat4F, MatrixError, Scalar};
use fixel::mesh::{Indices, Mesh};
use fixel::order::SortEntry;
use fixel::scene::{
    render, AttributePrecision, Effects, Lanes, PerspectiveChoice, Plan, SceneBuffers, SceneError,
    SceneRenderError,
};
use fixel::scenes::s3;

/// S3 with object `i` moved by `t` (every S3 model is the identity).
fn moved(s: &s3::S3, i: usize, t: [f32; 3]) -> [fixel::scene::Object<'static>; 4] {
    let mut objects = s.objects;
    objects[i].model = Mat4F::translation(t).unwrap();
    objects
}

/// A scene with fewer objects than S3 renders with its own plan: a plan holds its scene, so
/// `render` cannot index one scene's objects with another's draws.
#[test]
fn a_plan_renders_the_scene_it_was_made_for() {
    let s = s3::scene(Effects::ALL).unwrap();
    let full = Plan::new(&s.scene(), 4).unwrap();
    let one = [s.objects[1]];
    let small = {
        let mut scene = s.scene();
        scene.objects = &one;
        scene
    };
    let plan = Plan::new(&small, 4).unwrap();
    assert_eq!(full.scene().objects.len(), 4);
    assert_eq!(plan.scene().objects.len(), 1);
    assert_eq!(plan.draws().len(), 1);
    // Rendered through `render` with the plan's buffers: the frame of `render_scene`.
    let n = plan.tile_pixels();
    let (mut color, mut depth) = (vec![Rgb888::default(); n], vec![0u16; n]);
    let mut sort = vec![SortEntry::EMPTY; plan.sort_entries()];
    let mut buffers = SceneBuffers::new(&mut color)
        .with_depth16(&mut depth)
        .with_sort(&mut sort);
    let mut frame = FrameBuffer::<Rgb888>::new(320, 240);
    let stats = render(&plan, &mut buffers, &mut frame).unwrap();
    let reference = render_scene(&small).unwrap();
    assert_eq!(frame.pixels(), reference.frame.pixels());
    assert_eq!(stats, reference.stats);
    assert_eq!(stats.passes, 1);
}

/// The general shader corrects world positions with 5 bits of headroom: beyond 512 units
/// they would saturate (the torus is Phong: normal and position lanes).
#[test]
fn world_positions_beyond_the_headroom_are_refused() {
    let s = s3::scene(Effects::ALL).unwrap();
    let far = moved(&s, 1, [600.0, 0.0, 0.0]);
    let scene = {
        let mut scene = s.scene();
        scene.objects = &far;
        scene
    };
    assert_eq!(
        Plan::new(&scene, 4).err(),
        Some(SceneError::LaneRange {
            object: 1,
            what: "world position",
            reach: 601,
            limit: 512,
        })
    );
    // Within the headroom: planned.
    let near = moved(&s, 1, [500.0, 0.0, 0.0]);
    let scene = {
        let mut scene = s.scene();
        scene.objects = &near;
        scene
    };
    assert!(Plan::new(&scene, 4).is_ok());
    // Q16 lanes (no headroom) hold them, and so does the affine mode, which corrects nothing.
    let scene = {
        let mut scene = s.scene();
        scene.objects = &far;
        scene
    };
    let mut q16 = scene;
    q16.settings.precision = AttributePrecision::Q16;
    assert!(Plan::new(&q16, 4).is_ok());
    let mut affine = scene;
    affine.settings.perspective = PerspectiveChoice::Affine;
    assert!(Plan::new(&affine, 4).is_ok());
}

/// A lit vertex beyond the position limit (16384 units) would be dropped by the vertex
/// shader without a word.
#[test]
fn world_positions_beyond_the_position_limit_are_refused() {
    let s = s3::scene(Effects::NONE).unwrap();
    let far = moved(&s, 0, [20_000.0, 0.0, 0.0]);
    let mut scene = {
        let mut scene = s.scene();
        scene.objects = &far;
        scene
    };
    scene.settings.perspective = PerspectiveChoice::Affine;
    assert_eq!(
        Plan::new(&scene, 4).err(),
        Some(SceneError::LaneRange {
            object: 0,
            what: "world position",
            reach: 20_003,
            limit: 16_384,
        })
    );
}

/// Texture coordinates are corrected lanes too: with clamping they are not rebased, so a
/// pane whose `u` runs to 600 would saturate.
#[test]
fn texture_coordinates_beyond_the_headroom_are_refused() {
    let s = s3::scene(Effects::ALL).unwrap();
    let uvs = s3::PANE_UVS.map(|[u, v]| [u * Scalar::from_num(600), v]);
    let mesh = Mesh::new(&s3::PANE_POSITIONS, Indices::U16(&s3::PANE_INDICES))
        .unwrap()
        .with_normals(&s3::PANE_NORMALS)
        .unwrap()
        .with_uvs(&uvs)
        .unwrap();
    let mut objects = s.objects;
    objects[3].mesh = mesh;
    let scene = {
        let mut scene = s.scene();
        scene.objects = &objects;
        scene
    };
    assert_eq!(
        Plan::new(&scene, 4).err(),
        Some(SceneError::LaneRange {
            object: 3,
            what: "texture coordinate",
            reach: 600,
            limit: 512,
        })
    );
}

/// Buffer sizes are counted in `usize` without overflow.
#[test]
fn buffer_bytes_that_do_not_fit_usize_are_refused() {
    let s = s3::scene(Effects::ALL).unwrap();
    assert_eq!(
        Plan::new(&s.scene(), usize::MAX).err(),
        Some(SceneError::MemoryOverflow {
            what: "colour tile"
        })
    );
    // The plain sum of the lane counts cannot overflow.
    let l = Lanes {
        color: 255,
        light: 255,
        normal_position: 255,
        uv: 255,
        light_space: 255,
        n_dot_l: 255,
        w: 255,
    };
    assert_eq!(l.total(), 7 * 255);
    assert_eq!(l.stepped(), 13);
}

/// Values the passes convert (a model matrix, the ambient light) are refused by the plan,
/// not halfway through a frame.
#[test]
fn unusable_values_are_refused_by_the_plan() {
    let s = s3::scene(Effects::ALL).unwrap();
    let mut objects = s.objects;
    objects[2].model.0[0][3] = f32::NAN;
    let scene = {
        let mut scene = s.scene();
        scene.objects = &objects;
        scene
    };
    assert_eq!(
        Plan::new(&scene, 4).err(),
        Some(SceneError::Camera(MatrixError::Float(
            FloatError::NotANumber
        )))
    );
    let mut scene = s.scene();
    scene.ambient = f32::INFINITY;
    assert_eq!(
        Plan::new(&scene, 4).err(),
        Some(SceneError::Float(FloatError::Infinite))
    );
}

/// A buffer shorter than the plan says is refused before anything is drawn.
#[test]
fn short_buffers_are_refused_by_name() {
    let s = s3::scene(Effects::NONE).unwrap();
    let plan = Plan::new(&s.scene(), 4).unwrap();
    let n = plan.tile_pixels();
    let (mut color, mut depth) = (vec![Rgb888::default(); n], vec![0u16; n - 1]);
    let mut buffers = SceneBuffers::new(&mut color).with_depth16(&mut depth);
    let mut frame = FrameBuffer::<Rgb888>::new(320, 240);
    let e = render(&plan, &mut buffers, &mut frame).unwrap_err();
    assert!(matches!(
        e,
        SceneRenderError::BufferTooSmall {
            what: "16-bit depth tile",
            needed: 76_800,
            given: 76_799
        }
    ));
    assert_eq!(
        e.to_string(),
        "the 16-bit depth tile buffer holds 76799 elements, the plan needs 76800"
    );
    assert!(frame.pixels().iter().all(|p| *p == Rgb888::default()));
}
