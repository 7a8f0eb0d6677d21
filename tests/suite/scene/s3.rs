//! Scene S3: the render plan lists exactly what the scene calls for, a disabled effect does
//! zero work, shadows fall where the geometry says (and nowhere else: no acne), the pane
//! blends exactly, and the painter's mode matches the z-buffer where no order is ambiguous.

use embedded_graphics_core::pixelcolor::{Rgb888, RgbColor};
use fixel::host::{render_scene, FrameBuffer};
use fixel::math::Mat4F;
use fixel::scene::{
    DepthMode, Effects, Lanes, LightingKind, Opacity, Pass, Plan, Scene, SceneError, SceneMaterial,
    Shading,
};
use fixel::scenes::s3;
use fixel::shade::blend::blend_channel;

fn frame(scene: &Scene<'_>) -> FrameBuffer<Rgb888> {
    render_scene(scene).expect("render").frame
}

fn effects_without(f: impl Fn(&mut Effects)) -> Effects {
    let mut e = Effects::ALL;
    f(&mut e);
    e
}

#[test]
fn plan_for_s3_lists_exactly_its_passes_lanes_and_buffers() {
    let s = s3::scene(Effects::ALL).unwrap();
    let plan = Plan::new(&s.scene(), 4).unwrap();
    assert_eq!(
        plan.passes(),
        &[
            Pass::Shadow {
                light: 0,
                size: 256,
                casters: 2
            },
            Pass::Opaque {
                draws: 3,
                sorted_triangles: 0
            },
            Pass::Transparent {
                draws: 1,
                sorted_triangles: 2
            },
        ]
    );
    let lanes: Vec<(LightingKind, Lanes)> =
        plan.draws().iter().map(|d| (d.lighting, d.lanes)).collect();
    let l = |light, normal_position, uv, light_space, n_dot_l, w| Lanes {
        color: 0,
        light,
        normal_position,
        uv,
        light_space,
        n_dot_l,
        w,
    };
    assert_eq!(
        lanes,
        vec![
            // Floor: Gouraud light, texture, shadow lookup with its n·l, w.
            (LightingKind::Gouraud, l(6, 0, 2, 3, 1, 1)),
            // Torus: Phong.
            (LightingKind::Phong, l(0, 6, 0, 0, 0, 1)),
            // Ball: reflection (normal and position), the static sky.
            (LightingKind::Reflect, l(0, 6, 0, 0, 0, 1)),
            // Pane: unlit, texture only.
            (LightingKind::Unlit, l(0, 0, 2, 0, 0, 1)),
        ]
    );
    assert_eq!(plan.shadow_texels(), 256 * 256);
    assert_eq!(plan.environment_texels(), 0);
    assert_eq!(plan.sort_entries(), 2);
    assert_eq!(plan.memory().shadow_maps, 131_072);
    assert_eq!(plan.memory().environment, 0);
    assert_eq!(plan.memory().sort, 16);
    assert_eq!(plan.memory().color_tile, 320 * 240 * 4);
    assert_eq!(plan.memory().depth_tile, 320 * 240 * 2);
    let text = plan.to_string();
    assert!(
        text.contains("shadow      light 0: 256x256 16-bit map, 2 casters"),
        "{text}"
    );
}

#[test]
fn each_effect_off_removes_its_pass_its_lanes_its_memory_and_its_work() {
    // Shadows off: no shadow pass, no map, no light-space lanes, zero texels written.
    let s = s3::scene(effects_without(|e| e.shadows = false)).unwrap();
    let out = render_scene(&s.scene()).unwrap();
    assert!(!out
        .plan
        .passes()
        .iter()
        .any(|p| matches!(p, Pass::Shadow { .. })));
    assert_eq!(out.plan.memory().shadow_maps, 0);
    assert_eq!(out.plan.draws()[0].lanes.light_space, 0);
    assert_eq!(out.stats.shadow_texels_written, 0);

    // With shadows the pass writes texels.
    let s = s3::scene(Effects::ALL).unwrap();
    let on = render_scene(&s.scene()).unwrap();
    assert_eq!(on.stats.shadow_texels_written, 2_915, "{:?}", on.stats);
    assert_eq!(on.stats.cube_faces_rendered, 0);
    assert_eq!(on.stats.sort_entries, 2);

    // Dynamic reflection: one environment pass, six faces rendered; off: none.
    let s = s3::scene_with(Effects::ALL, true).unwrap();
    let dynamic = render_scene(&s.scene()).unwrap();
    assert!(dynamic.plan.passes().contains(&Pass::Environment {
        object: 2,
        size: 64
    }));
    assert_eq!(
        dynamic.plan.memory().environment,
        6 * 64 * 64 * 2 + 64 * 16 * 4
    );
    assert_eq!(dynamic.stats.cube_faces_rendered, 6);
    let s = s3::scene_with(effects_without(|e| e.reflections = false), true).unwrap();
    let off = render_scene(&s.scene()).unwrap();
    assert_eq!(off.stats.cube_faces_rendered, 0);
    assert_eq!(off.plan.memory().environment, 0);
    assert_eq!(off.plan.draws()[2].lighting, LightingKind::Phong);

    // Transparency off: no transparent pass, no sort entries; the pane is cut out instead.
    let s = s3::scene(effects_without(|e| e.transparency = false)).unwrap();
    let out = render_scene(&s.scene()).unwrap();
    assert!(!out
        .plan
        .passes()
        .iter()
        .any(|p| matches!(p, Pass::Transparent { .. })));
    assert_eq!(out.plan.sort_entries(), 0);
    assert_eq!(out.stats.sort_entries, 0);
    assert_eq!(out.plan.draws()[3].opacity, Opacity::Cutout);

    // Textures off: no uv lanes anywhere.
    let s = s3::scene(effects_without(|e| e.textures = false)).unwrap();
    let plan = Plan::new(&s.scene(), 4).unwrap();
    assert!(plan.draws().iter().all(|d| d.lanes.uv == 0 && !d.textured));

    // Phong off: the torus is Gouraud.
    let s = s3::scene(effects_without(|e| e.phong = false)).unwrap();
    let plan = Plan::new(&s.scene(), 4).unwrap();
    assert_eq!(plan.draws()[1].lighting, LightingKind::Gouraud);

    // Everything off: one opaque pass of plain Gouraud draws, nothing else.
    let s = s3::scene(Effects::NONE).unwrap();
    let out = render_scene(&s.scene()).unwrap();
    assert_eq!(
        out.plan.passes(),
        &[Pass::Opaque {
            draws: 4,
            sorted_triangles: 0
        }]
    );
    assert_eq!(
        out.plan.memory().shadow_maps + out.plan.memory().environment + out.plan.memory().sort,
        0
    );
    assert_eq!(
        (
            out.stats.shadow_texels_written,
            out.stats.cube_faces_rendered,
            out.stats.sort_entries
        ),
        (0, 0, 0)
    );
}

/// The S3 camera's `projection · view` in f64 and the screen position of a world point.
fn project(p: [f64; 3]) -> (f64, f64) {
    let vp = Mat4F::perspective(60f32.to_radians(), 320.0 / 240.0, s3::NEAR, s3::FAR)
        .unwrap()
        .mul(&Mat4F::look_at(s3::EYE, s3::TARGET, [0.0, 1.0, 0.0]).unwrap());
    let m = vp.0.map(|r| r.map(|c| c as f64));
    let c: Vec<f64> = (0..4)
        .map(|r| m[r][0] * p[0] + m[r][1] * p[1] + m[r][2] * p[2] + m[r][3])
        .collect();
    ((c[0] / c[3] + 1.0) * 160.0, (1.0 - c[1] / c[3]) * 120.0)
}

/// The world point on the floor (`y = -1`) seen at the centre of pixel `(x, y)`.
fn floor_point(x: u32, y: u32) -> Option<[f64; 3]> {
    // Invert by bisection-free search: march the view ray through the pixel centre.
    let (eye, target) = (s3::EYE.map(|c| c as f64), s3::TARGET.map(|c| c as f64));
    let f = norm(sub(target, eye));
    let s = norm(cross(f, [0.0, 1.0, 0.0]));
    let u = cross(s, f);
    let t = (30f64.to_radians()).tan();
    let (nx, ny) = (
        ((x as f64 + 0.5) / 160.0 - 1.0) * t * 320.0 / 240.0,
        (1.0 - (y as f64 + 0.5) / 120.0) * t,
    );
    let d = [0, 1, 2].map(|k| f[k] + nx * s[k] + ny * u[k]);
    if d[1] >= 0.0 {
        return None;
    }
    let k = (-1.0 - eye[1]) / d[1];
    let p = [eye[0] + k * d[0], -1.0, eye[2] + k * d[2]];
    (p[0].abs() <= 3.0 && p[2].abs() <= 3.0).then_some(p)
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn norm(a: [f64; 3]) -> [f64; 3] {
    let l = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
    a.map(|c| c / l)
}

/// Signed distance from `p` to the shadow casters (torus and ball).
fn casters_distance(p: [f64; 3]) -> f64 {
    let q = sub(p, [-0.4, -0.35, 0.0]);
    let ring = (q[0] * q[0] + q[2] * q[2]).sqrt() - 0.6;
    let torus = (ring * ring + q[1] * q[1]).sqrt() - 0.25;
    let b = sub(p, [1.0, -0.5, -0.3]);
    let ball = (b[0] * b[0] + b[1] * b[1] + b[2] * b[2]).sqrt() - 0.5;
    torus.min(ball)
}

/// The smallest distance to the casters along the ray from `p` toward the light: negative
/// when the ray enters a caster (shadow), clearly positive when it passes well clear.
fn clearance(p: [f64; 3]) -> f64 {
    let l = norm([1.0, 2.0, 1.0]);
    let mut t = 0.0;
    let mut min = f64::MAX;
    while t < 4.0 {
        let q = [p[0] + t * l[0], p[1] + t * l[1], p[2] + t * l[2]];
        let d = casters_distance(q);
        min = min.min(d);
        if d < -0.01 {
            return d;
        }
        t += d.abs().clamp(0.002, 0.05);
    }
    min
}

#[test]
fn shadows_fall_where_the_geometry_says_and_the_floor_has_no_acne() {
    let lit = frame(
        &s3::scene(effects_without(|e| e.shadows = false))
            .unwrap()
            .scene(),
    );
    let shadowed = frame(&s3::scene(Effects::ALL).unwrap().scene());
    // Which pixels show the floor: the floor white, everything else black, no effects.
    let mut mask_scene = s3::scene(Effects::NONE).unwrap();
    for (i, o) in mask_scene.objects.iter_mut().enumerate() {
        let color = if i == 0 { Rgb888::WHITE } else { Rgb888::BLACK };
        o.material = SceneMaterial::new(Shading::Unlit, color);
        o.material.opacity = Opacity::Opaque;
    }
    let mask = frame(&mask_scene.scene());
    let (mut in_shadow, mut darker_in_shadow, mut clear_of_shadow, mut acne) = (0, 0, 0, 0);
    for y in 0..240 {
        for x in 0..320 {
            if mask.get(x, y) != Some(Rgb888::WHITE) {
                continue;
            }
            let Some(p) = floor_point(x, y) else { continue };
            let c = clearance(p);
            let (a, b) = (lit.get(x, y).unwrap(), shadowed.get(x, y).unwrap());
            if c < -0.01 {
                in_shadow += 1;
                if b.g() < a.g() {
                    darker_in_shadow += 1;
                }
            } else if c > 0.08 {
                // A direct view of the light, well clear of any penumbra: lit exactly.
                clear_of_shadow += 1;
                if a != b {
                    acne += 1;
                }
            }
        }
    }
    eprintln!(
        "floor pixels: {in_shadow} in shadow, {clear_of_shadow} with a clear view of the light"
    );
    assert_eq!(
        (in_shadow, clear_of_shadow),
        (1_195, 26_421),
        "floor pixels in shadow, with a clear view of the light"
    );
    assert_eq!(
        darker_in_shadow, in_shadow,
        "shadowed floor pixels that are not darker"
    );
    assert_eq!(
        acne, 0,
        "floor pixels with a view of the light drawn in shadow"
    );

    // A named pixel that is lit: the near right corner of the floor.
    let (cx, cy) = project([2.5, -1.0, 2.5]);
    assert_eq!(
        shadowed.get(cx as u32, cy as u32),
        lit.get(cx as u32, cy as u32)
    );
}

#[test]
fn the_pane_blends_its_texel_over_what_is_behind_it_exactly() {
    let all = s3::scene(Effects::ALL).unwrap();
    let with = frame(&all.scene());
    let without_scene = {
        let mut scene = all.scene();
        scene.objects = &all.objects[..3];
        scene
    };
    let without = frame(&without_scene);
    // The pane's centre and a point inside its border.
    let (x, y) = project([-1.3, -0.5, 0.9]);
    let (x, y) = (x as u32, y as u32);
    let bg = without.get(x, y).unwrap();
    let [r, g, b] = s3::PANE_COLOR;
    let want = Rgb888::new(
        blend_channel(r, bg.r(), 128),
        blend_channel(g, bg.g(), 128),
        blend_channel(b, bg.b(), 128),
    );
    assert_eq!(with.get(x, y), Some(want));
    // Pixels the pane does not cover are unchanged, and its transparent border changes
    // nothing either: only the pane's inner 24x24 texels differ.
    let changed = with
        .pixels()
        .iter()
        .zip(without.pixels())
        .filter(|(a, b)| a != b)
        .count();
    assert_eq!(changed, 2_321);
}

#[test]
fn painters_mode_equals_the_z_buffer_on_separated_convex_objects() {
    // Two copies of the mirror ball, one behind the other, Gouraud: convex, back faces culled,
    // no cycles, and object centres order them correctly.
    let s = s3::scene(Effects::NONE).unwrap();
    let near = s.objects[2];
    let mut far = near;
    far.model = Mat4F::translation([-0.6, 0.1, -1.5]).unwrap();
    let objects = [far, near];
    let z = {
        let mut scene = s.scene();
        scene.objects = &objects;
        scene
    };
    let mut painter = z;
    painter.settings.depth = DepthMode::Painter;
    let a = render_scene(&z).unwrap();
    let b = render_scene(&painter).unwrap();
    assert_eq!(b.plan.memory().depth_tile, 0);
    assert_eq!(b.stats.sort_entries, 912);
    let differ = a
        .frame
        .pixels()
        .iter()
        .zip(b.frame.pixels())
        .filter(|(x, y)| x != y)
        .count();
    assert_eq!(differ, 0);
}

#[test]
fn impossible_scenes_are_refused_with_the_limit() {
    let s = s3::scene(Effects::ALL).unwrap();
    let mut scene = s.scene();
    scene.settings.tile_width = 321;
    assert!(matches!(
        Plan::new(&scene, 4),
        Err(SceneError::BadSize { value: 321, .. })
    ));
    let mut scene = s.scene();
    scene.settings.width = 0;
    assert!(matches!(
        Plan::new(&scene, 4),
        Err(SceneError::BadSize { value: 0, .. })
    ));
    let mut scene = s.scene();
    scene.camera.near = f32::NAN;
    assert!(matches!(Plan::new(&scene, 4), Err(SceneError::Camera(_))));
    let lights = [s.lights[0]; 17];
    let mut scene = s.scene();
    scene.lights = &lights;
    assert!(matches!(
        Plan::new(&scene, 4),
        Err(SceneError::TooManyLights { count: 17, .. })
    ));
}

#[test]
fn interpolated_colour_is_screen_linear_only_at_the_affine_setting() {
    use fixel::scene::PerspectiveChoice;
    // S3 with every effect off: the floor, torus and ball are plain Gouraud draws.
    let mut s = s3::scene(Effects::NONE).unwrap();
    let lanes = |s: &s3::S3| Plan::new(&s.scene(), 4).unwrap().draws()[0].lanes;
    // Exact (the default), every 8 and every 16 px: the light lanes and `w` in the general
    // shader, stepped as its 7-lane class.
    for p in [
        PerspectiveChoice::Exact,
        PerspectiveChoice::Every8,
        PerspectiveChoice::Every16,
    ] {
        s.settings.perspective = p;
        let l = lanes(&s);
        assert_eq!((l.color, l.light, l.w, l.stepped()), (0, 6, 1, 7), "{p:?}");
    }
    // Affine: the three-lane screen-linear fast path.
    s.settings.perspective = PerspectiveChoice::Affine;
    let l = lanes(&s);
    assert_eq!((l.color, l.light, l.w, l.stepped()), (3, 0, 0, 3));
    // The two paths draw different pixels (screen-linear colour, saturated per vertex; the
    // general shader's corrected light, saturated per pixel), and the corrected ones are
    // within a few LSB of each other: every 16 px against exact.
    let diff = |a: &FrameBuffer<Rgb888>, b: &FrameBuffer<Rgb888>| {
        let mut n = 0;
        let mut worst = 0;
        for (a, b) in a.pixels().iter().zip(b.pixels()) {
            let d = [
                a.r().abs_diff(b.r()),
                a.g().abs_diff(b.g()),
                a.b().abs_diff(b.b()),
            ]
            .into_iter()
            .max()
            .unwrap();
            n += (d > 0) as usize;
            worst = worst.max(d);
        }
        (n, worst)
    };
    let affine = frame(&s.scene());
    s.settings.perspective = PerspectiveChoice::Exact;
    let exact = frame(&s.scene());
    s.settings.perspective = PerspectiveChoice::Every16;
    let every16 = frame(&s.scene());
    // Measured: 2,472 pixels differ between affine and exact; every 16 px is 1 LSB off exact
    // in 24.
    assert_eq!(diff(&affine, &exact).0, 2_472);
    assert_eq!(diff(&every16, &exact), (24, 1));
}
