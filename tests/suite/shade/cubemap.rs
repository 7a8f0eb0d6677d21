//! Cube maps: face selection and face coordinates (the OpenGL table) on the axes, the 12 edge
//! directions and the 8 corners, the stated error bound elsewhere, sampling, construction
//! errors, and the procedural sky's colours.

use embedded_graphics_core::pixelcolor::{IntoStorage, Rgb565, Rgb888};
use fixel::math::{Scalar, Vec3};
use fixel::scenes::sky::{fill_sky, SkyFaces, SKY_BOTTOM, SKY_SIZE, SKY_TOP, SUN};
use fixel::shade::cubemap::{face_coords, CubeMap, CubeMapError, Face, FaceCoords};
use fixel::shade::texture::{format, Rgba8, Texture, TextureError};

const HALF: i32 = 1 << 15;
const ONE: i32 = 1 << 16;

fn dir(x: i32, y: i32, z: i32) -> Vec3 {
    Vec3::from_bits(x, y, z)
}

fn coords(face: Face, s: i32, t: i32) -> FaceCoords {
    FaceCoords {
        face,
        s: Scalar::from_bits(s),
        t: Scalar::from_bits(t),
    }
}

/// Unit-free directions (components -1, 0, 1) with their face and `(s, t)` in raw units,
/// written out from the OpenGL table and the tie-break (x over y over z).
fn table() -> Vec<([i32; 3], Face, i32, i32)> {
    use Face::*;
    vec![
        // The 6 axes: the centre of each face.
        ([1, 0, 0], PosX, HALF, HALF),
        ([-1, 0, 0], NegX, HALF, HALF),
        ([0, 1, 0], PosY, HALF, HALF),
        ([0, -1, 0], NegY, HALF, HALF),
        ([0, 0, 1], PosZ, HALF, HALF),
        ([0, 0, -1], NegZ, HALF, HALF),
        // The 12 edges. |x| == |y|: X (+X: sc = -z, tc = -y; -X: sc = z, tc = -y).
        ([1, 1, 0], PosX, HALF, 0),
        ([1, -1, 0], PosX, HALF, ONE),
        ([-1, 1, 0], NegX, HALF, 0),
        ([-1, -1, 0], NegX, HALF, ONE),
        // |x| == |z|: X.
        ([1, 0, 1], PosX, 0, HALF),
        ([1, 0, -1], PosX, ONE, HALF),
        ([-1, 0, 1], NegX, ONE, HALF),
        ([-1, 0, -1], NegX, 0, HALF),
        // |y| == |z|: Y (+Y: sc = x, tc = z; -Y: sc = x, tc = -z).
        ([0, 1, 1], PosY, HALF, ONE),
        ([0, 1, -1], PosY, HALF, 0),
        ([0, -1, 1], NegY, HALF, 0),
        ([0, -1, -1], NegY, HALF, ONE),
        // The 8 corners: all X.
        ([1, 1, 1], PosX, 0, 0),
        ([1, 1, -1], PosX, ONE, 0),
        ([1, -1, 1], PosX, 0, ONE),
        ([1, -1, -1], PosX, ONE, ONE),
        ([-1, 1, 1], NegX, ONE, 0),
        ([-1, 1, -1], NegX, 0, 0),
        ([-1, -1, 1], NegX, ONE, ONE),
        ([-1, -1, -1], NegX, 0, ONE),
    ]
}

#[test]
fn axes_edges_and_corners_at_every_scale() {
    let table = table();
    assert_eq!(table.len(), 6 + 12 + 8);
    // Lengths from one raw unit to the whole i32 range; the shifted reciprocal path (|ma| >=
    // 2^15) is exact for these directions too.
    let scales: [i64; 9] = [
        1,
        3,
        100,
        (1 << 15) - 1,
        1 << 15,
        ONE as i64,
        3 << 16,
        1 << 30,
        i32::MAX as i64,
    ];
    for (d, face, s, t) in &table {
        for k in scales {
            let c = d.map(|v| (v as i64 * k) as i32);
            assert_eq!(
                face_coords(dir(c[0], c[1], c[2])),
                coords(*face, *s, *t),
                "{c:?}"
            );
        }
        // i32::MIN components: magnitude 2^31 on the negative side.
        if d.iter().all(|&v| v <= 0) {
            let c = d.map(|v| if v < 0 { i32::MIN } else { 0 });
            assert_eq!(
                face_coords(dir(c[0], c[1], c[2])),
                coords(*face, *s, *t),
                "{c:?}"
            );
        }
    }
}

#[test]
fn the_zero_vector_is_the_centre_of_positive_x() {
    assert_eq!(face_coords(dir(0, 0, 0)), coords(Face::PosX, HALF, HALF));
}

#[test]
fn off_axis_directions_follow_the_opengl_table() {
    // Written out: +Y with x = 0.5, z = -0.25: s = 0.75, t = 0.375.
    let c = face_coords(dir(HALF, ONE, -(1 << 14)));
    assert_eq!(c, coords(Face::PosY, 3 << 14, 3 << 13));
    // -Z with x = 0.5, y = 0.25 (|ma| = 2): sc = -x, tc = -y: s = 0.375, t = 0.4375.
    let c = face_coords(dir(HALF, 1 << 14, -2 * ONE));
    assert_eq!(c, coords(Face::NegZ, 3 << 13, 7 << 12));
    // -Y: tc = -z.
    let c = face_coords(dir(0, -ONE, HALF));
    assert_eq!(c, coords(Face::NegY, HALF, 1 << 14));
    // +Z: sc = x, tc = -y.
    let c = face_coords(dir(-HALF, -HALF, ONE));
    assert_eq!(c, coords(Face::PosZ, 1 << 14, 3 << 14));
}

/// The exact `(face, s·2^16, t·2^16)` in `f64`/`i128` terms.
fn reference(x: i32, y: i32, z: i32) -> (Face, f64, f64) {
    let (ax, ay, az) = (x.unsigned_abs(), y.unsigned_abs(), z.unsigned_abs());
    let (face, sc, tc, ma) = if ax >= ay && ax >= az {
        if x >= 0 {
            (Face::PosX, -(z as f64), -(y as f64), ax)
        } else {
            (Face::NegX, z as f64, -(y as f64), ax)
        }
    } else if ay >= az {
        if y >= 0 {
            (Face::PosY, x as f64, z as f64, ay)
        } else {
            (Face::NegY, x as f64, -(z as f64), ay)
        }
    } else if z >= 0 {
        (Face::PosZ, x as f64, -(y as f64), az)
    } else {
        (Face::NegZ, -(x as f64), -(y as f64), az)
    };
    let m = ma as f64;
    (face, (sc / m + 1.0) * 32768.0, (tc / m + 1.0) * 32768.0)
}

#[test]
fn any_direction_is_within_the_stated_error() {
    let mut rng = 0x0123_4567_89AB_CDEFu64;
    let mut next = || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        rng
    };
    let mut worst: f64 = 0.0;
    for n in 0..300_000 {
        // Components of every magnitude: each one scaled down by a random shift.
        let comp = |r: u64| (r as u32 as i32) >> ((r >> 32) % 32);
        let (x, y, z) = (comp(next()), comp(next()), comp(next()));
        let got = face_coords(dir(x, y, z));
        if x == 0 && y == 0 && z == 0 {
            assert_eq!(got, coords(Face::PosX, HALF, HALF));
            continue;
        }
        let (face, s, t) = reference(x, y, z);
        assert_eq!(got.face, face, "{x} {y} {z}");
        let (gs, gt) = (got.s.to_bits() as f64, got.t.to_bits() as f64);
        let small = x.unsigned_abs().max(y.unsigned_abs()).max(z.unsigned_abs()) < 1 << 15;
        if small {
            // |ma| < 2^15: exactly floor(2^16·s).
            assert_eq!((gs, gt), (s.floor(), t.floor()), "{n}: {x} {y} {z}");
        } else {
            assert!(
                (gs - s).abs() < 3.0 && (gt - t).abs() < 3.0,
                "{n}: {x} {y} {z}: {gs} {s} {gt} {t}"
            );
        }
        assert!((0..=ONE).contains(&got.s.to_bits()) && (0..=ONE).contains(&got.t.to_bits()));
        worst = worst.max((gs - s).abs()).max((gt - t).abs());
    }
    println!("worst error: {worst} raw units");
    assert!(
        worst > 1.0,
        "the sweep reaches the shifted path's error ({worst})"
    );
}

/// A cube map of `n x n` Rgba8888 faces whose texel `(x, y)` of face `f` is `(f, x, y, 255)`.
fn coded(n: u32) -> Vec<Vec<u8>> {
    (0..6)
        .map(|f| {
            (0..n * n)
                .flat_map(|i| [f as u8, (i % n) as u8, (i / n) as u8, 255])
                .collect()
        })
        .collect()
}

fn cube(data: &[Vec<u8>], n: u32) -> CubeMap<'_, format::Rgba8888> {
    let face = |f: usize| Texture::rgba8888(n, n, &data[f]).unwrap();
    CubeMap::new([face(0), face(1), face(2), face(3), face(4), face(5)]).unwrap()
}

#[test]
fn sampling_picks_the_face_and_texel() {
    let data = coded(4);
    let cube = cube(&data, 4);
    assert_eq!(cube.size(), 4);
    for (d, face, s, t) in table() {
        let v = dir(d[0] * ONE, d[1] * ONE, d[2] * ONE);
        // Nearest: texel floor(s·4), clamped (s = 1 is the last texel).
        let texel = |c: i32| ((c as u32 * 4) >> 16).min(3) as u8;
        let want = Rgba8::new(face.index() as u8, texel(s), texel(t), 255);
        assert_eq!(cube.nearest(v), want, "{d:?}");
        // Bilinear, clamped at the face edges: the four texels around (s·4 - 1/2, t·4 - 1/2).
        let taps = |c: i32| match c {
            0 => (0u32, 0u32),
            HALF => (1, 2),
            _ => (3, 3),
        };
        let ((x0, x1), (y0, y1)) = (taps(s), taps(t));
        // The coded channels are linear in x and y, so the rounded mean is the mean of the
        // ends (rounded up on a half).
        let mean = |a: u32, b: u32| (a + b).div_ceil(2) as u8;
        let want = Rgba8::new(face.index() as u8, mean(x0, x1), mean(y0, y1), 255);
        assert_eq!(cube.bilinear(v), want, "{d:?}");
    }
    // The zero vector samples the centre of +X.
    assert_eq!(cube.nearest(Vec3::default()), Rgba8::new(0, 2, 2, 255));
    assert_eq!(cube.bilinear(Vec3::default()), Rgba8::new(0, 2, 2, 255));
    assert_eq!(
        cube.face(Face::NegZ).texel(1, 2),
        Some(Rgba8::new(5, 1, 2, 255))
    );
}

#[test]
fn constant_faces_are_exact_under_bilinear() {
    let data: Vec<Vec<u8>> = (0..6).map(|f| vec![10 * f as u8 + 3; 5 * 5]).collect();
    let face = |f: usize| Texture::gray8(5, 5, &data[f]).unwrap();
    let cube = CubeMap::new([face(0), face(1), face(2), face(3), face(4), face(5)]).unwrap();
    let mut r = 99u64;
    for _ in 0..20_000 {
        r = r
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let (x, y, z) = (
            (r >> 40) as i32 - (1 << 23),
            (r >> 16) as i16 as i32,
            r as u16 as i32 - 30000,
        );
        let f = face_coords(dir(x, y, z)).face.index() as u8;
        let want = Rgba8::opaque(10 * f + 3, 10 * f + 3, 10 * f + 3);
        assert_eq!(cube.bilinear(dir(x, y, z)), want);
        assert_eq!(cube.nearest(dir(x, y, z)), want);
    }
}

#[test]
fn construction_errors() {
    let a = [0u8; 16];
    let b = [0u8; 8];
    let sq = Texture::gray8(4, 4, &a).unwrap();
    let wide = Texture::gray8(8, 2, &a).unwrap();
    let small = Texture::gray8(2, 2, &b[..4]).unwrap();
    assert_eq!(
        CubeMap::new([sq, sq, sq, wide, sq, sq]).unwrap_err(),
        CubeMapError::NotSquare {
            face: Face::NegY,
            width: 8,
            height: 2
        }
    );
    assert_eq!(
        CubeMap::new([sq, sq, sq, sq, sq, small]).unwrap_err(),
        CubeMapError::SizeMismatch {
            face: Face::NegZ,
            size: 2,
            expected: 4
        }
    );
    assert_eq!(
        CubeMap::new([wide, sq, sq, sq, sq, sq]).unwrap_err(),
        CubeMapError::NotSquare {
            face: Face::PosX,
            width: 8,
            height: 2
        }
    );
    let faces = [[0u16; 16]; 6];
    assert!(CubeMap::rgb565(&faces, 4).is_ok());
    assert_eq!(
        CubeMap::rgb565(&faces, 3).unwrap_err(),
        CubeMapError::Texture(TextureError::Length {
            expected: 9,
            actual: 16
        })
    );
    assert_eq!(
        CubeMap::rgb565(&faces, 0).unwrap_err(),
        CubeMapError::Texture(TextureError::Size {
            width: 0,
            height: 0
        })
    );
}

fn raw565(c: Rgb888) -> u16 {
    Rgb565::from(c).into_storage()
}

fn sky() -> Box<SkyFaces> {
    let mut faces: Box<SkyFaces> = vec![[0u16; 64 * 64]; 6]
        .into_boxed_slice()
        .try_into()
        .unwrap();
    fill_sky(&mut faces, SKY_SIZE).unwrap();
    faces
}

#[test]
fn sky_has_the_stated_colours() {
    let faces = sky();
    let at = |f: Face, i: usize, j: usize| faces[f.index()][j * 64 + i];
    // The sun: 16x16 texels 24..40 on +X, (255, 230, 80).
    for j in 0..64 {
        for i in 0..64 {
            let sun = (24..40).contains(&i) && (24..40).contains(&j);
            assert_eq!(at(Face::PosX, i, j) == raw565(SUN), sun, "({i}, {j})");
        }
    }
    assert_eq!(raw565(SUN), 0xFF2A);
    // Straight up and down: the end colours (the texels nearest the poles are within half
    // an 8-bit step of them before Rgb565 rounding).
    assert_eq!(raw565(SKY_TOP), 0xAE3F);
    assert_eq!(raw565(SKY_BOTTOM), 0x29EF);
    for (i, j) in [(31, 31), (31, 32), (32, 31), (32, 32)] {
        assert_eq!(at(Face::PosY, i, j), 0xAE3F);
        assert_eq!(at(Face::NegY, i, j), 0x29EF);
    }
    // Worked values of the formula (see `fill_sky`): +Z column 31, rows 0, 31 (just above the
    // horizon: (106, 131, 189)), 32 (just below: (104, 129, 186)) and 63; a +Y corner; -Z (10, 20).
    assert_eq!(at(Face::PosZ, 31, 0), raw565(Rgb888::new(151, 179, 235)));
    assert_eq!(at(Face::PosZ, 31, 31), raw565(Rgb888::new(106, 131, 189)));
    assert_eq!(at(Face::PosZ, 31, 32), raw565(Rgb888::new(104, 129, 186)));
    assert_eq!(at(Face::PosZ, 31, 63), raw565(Rgb888::new(59, 81, 140)));
    assert_eq!(at(Face::PosY, 0, 0), raw565(Rgb888::new(143, 171, 227)));
    assert_eq!(at(Face::NegZ, 10, 20), raw565(Rgb888::new(124, 150, 207)));
    assert_eq!(at(Face::PosX, 23, 32), raw565(Rgb888::new(104, 129, 186)));
}

#[test]
fn sky_gradient_follows_world_y() {
    let faces = sky();
    let side = [Face::PosX, Face::NegX, Face::PosZ, Face::NegZ];
    let sun = |f: Face, i: usize, j: usize| {
        f == Face::PosX && (24..40).contains(&i) && (24..40).contains(&j)
    };
    for j in 0..64 {
        for i in 0..64 {
            // The colour depends on y only: the four side faces agree (outside the sun), and
            // each is symmetric left to right.
            let c = faces[Face::PosZ.index()][j * 64 + i];
            for f in side {
                if !sun(f, i, j) {
                    assert_eq!(faces[f.index()][j * 64 + i], c, "{f:?} ({i}, {j})");
                }
            }
            assert_eq!(faces[Face::PosZ.index()][j * 64 + 63 - i], c);
            // Top and bottom faces are symmetric under the cube's rotations about y.
            for f in [Face::PosY, Face::NegY] {
                let g = &faces[f.index()];
                let v = g[j * 64 + i];
                assert_eq!(g[i * 64 + 63 - j], v, "{f:?} ({i}, {j})");
                assert_eq!(g[(63 - j) * 64 + (63 - i)], v, "{f:?} ({i}, {j})");
            }
            // Brighter upwards (each Rgb565 field is monotonic in y).
            if j > 0 {
                let above = faces[Face::PosZ.index()][(j - 1) * 64 + i];
                for (shift, mask) in [(11, 31), (5, 63), (0, 31)] {
                    assert!((above >> shift) & mask >= (c >> shift) & mask, "({i}, {j})");
                }
            }
        }
        // Across each vertical edge between side faces the texels agree (the horizon and
        // every other row are continuous): +X's left column (s = 0, z = +1) meets +Z's right
        // column (s = 1, x = +1), and so on around.
        let col = |f: Face, i: usize| faces[f.index()][j * 64 + i];
        assert_eq!(col(Face::PosX, 0), col(Face::PosZ, 63));
        assert_eq!(col(Face::PosX, 63), col(Face::NegZ, 0));
        assert_eq!(col(Face::NegX, 0), col(Face::NegZ, 63));
        assert_eq!(col(Face::NegX, 63), col(Face::PosZ, 0));
    }
    // The horizon runs between rows 31 and 32 of every side face: row 31 is above the mean
    // colour, row 32 below.
    let r8 = |raw: u16| {
        Rgb888::from(Rgb565::from(
            embedded_graphics_core::pixelcolor::raw::RawU16::new(raw),
        ))
    };
    use embedded_graphics_core::pixelcolor::RgbColor;
    let (above, below) = (
        r8(faces[Face::NegX.index()][31 * 64 + 5]),
        r8(faces[Face::NegX.index()][32 * 64 + 5]),
    );
    assert!(above.b() >= below.b() && above.r() >= below.r());
}

#[test]
fn sky_through_the_cube_map() {
    let faces = sky();
    let cube = CubeMap::rgb565(&faces, SKY_SIZE).unwrap();
    assert_eq!(
        Rgb565::from(cube.nearest(dir(ONE, 0, 0))).into_storage(),
        raw565(SUN)
    );
    assert_eq!(
        Rgb565::from(cube.nearest(dir(0, ONE, 0))).into_storage(),
        0xAE3F
    );
    assert_eq!(
        Rgb565::from(cube.nearest(dir(0, -ONE, 0))).into_storage(),
        0x29EF
    );
    // Away from the sun along the horizon, slightly above it: row 31 of a side face.
    assert_eq!(
        Rgb565::from(cube.nearest(dir(0, 100, -ONE))).into_storage(),
        faces[Face::NegZ.index()][31 * 64 + 32]
    );
}

#[test]
fn sky_size_errors() {
    let mut small = [[0u16; 16]; 6];
    assert!(fill_sky(&mut small, 4).is_ok());
    assert_eq!(
        fill_sky(&mut small, 5).unwrap_err(),
        CubeMapError::Texture(TextureError::Length {
            expected: 25,
            actual: 16
        })
    );
    assert_eq!(
        fill_sky(&mut small, 0).unwrap_err(),
        CubeMapError::Texture(TextureError::Size {
            width: 0,
            height: 0
        })
    );
    assert_eq!(
        fill_sky(&mut small, 4097).unwrap_err(),
        CubeMapError::Texture(TextureError::Size {
            width: 4097,
            height: 4097
        })
    );
    // A 4x4 sky has a 1x1 sun at texel (1, 1) of +X (lo = (4 - 1)/2 = 1).
    assert_eq!(small[0][4 + 1], raw565(SUN));
    assert_ne!(small[0][0], raw565(SUN));
    let mut one = [[0u16; 1]; 6];
    fill_sky(&mut one, 1).unwrap();
    // S = 1: no sun (S/4 = 0); the single texel of a side face looks at the horizon.
    assert_eq!(one[0][0], raw565(Rgb888::new(105, 130, 188)));
}

/// The sky can be built at compile time, into flash.
static SMALL_SKY: [[u16; 64]; 6] = {
    let mut f = [[0u16; 64]; 6];
    match fill_sky(&mut f, 8) {
        Ok(()) => f,
        Err(_) => panic!("bad sky"),
    }
};

#[test]
fn const_sky_equals_runtime_sky() {
    let mut f = [[0u16; 64]; 6];
    fill_sky(&mut f, 8).unwrap();
    assert_eq!(SMALL_SKY, f);
}
