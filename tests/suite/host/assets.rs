//! Host-side assets (`fixel::host::assets`): PNG to texels, OBJ to meshes, errors, baking.
//!
//! Every test asserts exact values: pixels, texels, Q16.16 bits, error variants with their
//! fields, and whole generated source files.
use embedded_graphics_core::pixelcolor::raw::{RawData, RawU16};
use embedded_graphics_core::pixelcolor::{Gray8, GrayColor, Rgb565, Rgb888};
use fixel::host::assets::{
    bake_mesh, bake_name, bake_texture, BakeNameError, Image, ImageError, MeshData, ObjAttribute,
    ObjError, PngError, TexelEncoding, Texels, TooManyColors, MAX_TEXTURE_SIZE,
};
use fixel::math::{FloatError, Scalar, Vec3};
use fixel::mesh::Indices;
use std::path::{Path, PathBuf};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

fn tmp(name: &str) -> PathBuf {
    Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("assets-{name}"))
}

const ONE: i32 = 1 << 16;

/// The 4x4 pixels of `tests/data/checker.png` (written by `tests/data/make_pngs.py`).
const CHECKER: [[[u8; 3]; 4]; 4] = [
    [[255, 0, 0], [0, 255, 0], [0, 0, 255], [255, 255, 255]],
    [[255, 128, 0], [0, 0, 0], [128, 128, 128], [12, 34, 56]],
    [[255, 0, 0], [0, 0, 0], [255, 0, 0], [0, 0, 0]],
    [[0, 0, 0], [255, 0, 0], [0, 0, 0], [255, 0, 0]],
];

fn checker_rgba() -> Vec<[u8; 4]> {
    CHECKER
        .iter()
        .flatten()
        .map(|[r, g, b]| [*r, *g, *b, 255])
        .collect()
}

fn eg565(r: u8, g: u8, b: u8) -> u16 {
    let raw: RawU16 = Rgb565::from(Rgb888::new(r, g, b)).into();
    raw.into_inner()
}

// ------------------------------------------------------------------------------------------
// PNG input
// ------------------------------------------------------------------------------------------

#[test]
fn png_written_by_write_png_loads_back_exactly() {
    let (w, h) = (5u32, 3u32);
    let rgb: Vec<u8> = (0..w * h * 3).map(|i| (i * 17 % 256) as u8).collect();
    let path = tmp("roundtrip.png");
    fixel::host::write_png(&path, w, h, &rgb).unwrap();
    let image = Image::load_png(&path).unwrap();
    assert_eq!((image.width(), image.height()), (w, h));
    let expected: Vec<[u8; 4]> = rgb.chunks(3).map(|p| [p[0], p[1], p[2], 255]).collect();
    assert_eq!(image.pixels(), &expected[..]);
    assert_eq!(image.pixel(4, 2), Some([rgb[42], rgb[43], rgb[44], 255]));
    assert_eq!(image.pixel(5, 0), None);
    assert_eq!(image.origin(), path.as_path());
}

#[test]
fn rgba_png_keeps_alpha() {
    let path = tmp("rgba.png");
    let file = std::io::BufWriter::new(std::fs::File::create(&path).unwrap());
    let mut enc = png::Encoder::new(file, 2, 1);
    enc.set_color(png::ColorType::Rgba);
    enc.set_depth(png::BitDepth::Eight);
    let mut writer = enc.write_header().unwrap();
    writer
        .write_image_data(&[1, 2, 3, 0, 250, 251, 252, 128])
        .unwrap();
    writer.finish().unwrap();
    let image = Image::load_png(&path).unwrap();
    assert_eq!(image.pixels(), &[[1, 2, 3, 0], [250, 251, 252, 128]]);
}

#[test]
fn committed_checker_png_has_the_known_pixels() {
    let image = Image::load_png(data("checker.png")).unwrap();
    assert_eq!((image.width(), image.height()), (4, 4));
    assert_eq!(image.pixels(), &checker_rgba()[..]);
}

#[test]
fn palette_png_with_trns_expands_to_rgba() {
    // 3x2, 2-bit palette [(10,20,30), (200,100,50), (0,255,0)], tRNS makes entry 0 transparent.
    let image = Image::load_png(data("indexed.png")).unwrap();
    let (p0, p1, p2) = ([10, 20, 30, 0], [200, 100, 50, 255], [0, 255, 0, 255]);
    assert_eq!(image.pixels(), &[p0, p1, p2, p2, p1, p0]);
}

#[test]
fn gray16_png_keeps_the_high_byte() {
    // Samples 0x1234 and 0xABFF: STRIP_16 keeps 0x12 and 0xAB (truncation, not rounding).
    let image = Image::load_png(data("gray16.png")).unwrap();
    assert_eq!(
        image.pixels(),
        &[[0x12, 0x12, 0x12, 255], [0xAB, 0xAB, 0xAB, 255]]
    );
}

#[test]
fn decode_png_from_bytes_names_the_label() {
    let bytes = std::fs::read(data("checker.png")).unwrap();
    let image = Image::decode_png(&bytes, "in-memory checker").unwrap();
    assert_eq!(image.pixels(), &checker_rgba()[..]);
    let err = Image::decode_png(&bytes[..40], "in-memory checker").unwrap_err();
    assert!(matches!(err, PngError::Decode { .. }), "{err:?}");
    assert!(err
        .to_string()
        .starts_with("in-memory checker: not a valid PNG"));
}

#[test]
fn image_size_limits() {
    let max = MAX_TEXTURE_SIZE;
    assert_eq!(max, 4096);
    for (w, h) in [(0, 1), (1, 0), (max + 1, 1), (1, max + 1)] {
        let err = Image::from_rgba(w, h, vec![], "sized").unwrap_err();
        assert!(
            matches!(err, ImageError::Size { width, height, .. } if (width, height) == (w, h)),
            "{err:?}"
        );
    }
    let ok = Image::from_rgba(max, 1, vec![[0; 4]; max as usize], "sized").unwrap();
    assert_eq!(ok.width(), max);
    let err = Image::from_rgba(2, 2, vec![[0; 4]; 3], "short").unwrap_err();
    assert!(matches!(
        err,
        ImageError::PixelCount {
            expected: 4,
            actual: 3,
            ..
        }
    ));

    // A PNG whose header says 4097 wide is rejected from the header.
    let path = tmp("wide.png");
    let file = std::io::BufWriter::new(std::fs::File::create(&path).unwrap());
    let mut enc = png::Encoder::new(file, max + 1, 1);
    enc.set_color(png::ColorType::Grayscale);
    let mut writer = enc.write_header().unwrap();
    writer.write_image_data(&vec![7; max as usize + 1]).unwrap();
    writer.finish().unwrap();
    let err = Image::load_png(&path).unwrap_err();
    assert!(matches!(
        err,
        PngError::Size {
            width: 4097,
            height: 1,
            ..
        }
    ));
    assert!(err.to_string().contains("wide.png: image is 4097x1"));
}

// ------------------------------------------------------------------------------------------
// Texel formats
// ------------------------------------------------------------------------------------------

fn one(p: [u8; 4], format: TexelEncoding) -> Texels {
    Image::from_rgba(1, 1, vec![p], "px")
        .unwrap()
        .to_texture(format)
        .unwrap()
        .texels()
        .clone()
}

#[test]
fn rgb565_known_values() {
    let cases: [([u8; 4], u16); 6] = [
        ([255, 128, 0, 255], 0xFC00),
        ([255, 0, 0, 255], 0xF800),
        ([0, 255, 0, 255], 0x07E0),
        ([0, 0, 255, 0], 0x001F), // alpha is dropped
        ([255, 255, 255, 255], 0xFFFF),
        ([12, 34, 56, 255], 0x0907),
    ];
    for (p, want) in cases {
        assert_eq!(
            one(p, TexelEncoding::Rgb565),
            Texels::Rgb565(vec![want]),
            "{p:?}"
        );
        assert_eq!(eg565(p[0], p[1], p[2]), want);
    }
}

#[test]
fn rgb565_matches_embedded_graphics_for_every_channel_value() {
    let pixels: Vec<[u8; 4]> = (0..=255u8)
        .flat_map(|v| {
            [
                [v, 0, 0, 255],
                [0, v, 0, 255],
                [0, 0, v, 255],
                [v, 255 - v, v / 3, 9],
            ]
        })
        .collect();
    let n = pixels.len() as u32;
    let t = Image::from_rgba(n, 1, pixels.clone(), "sweep")
        .unwrap()
        .to_texture(TexelEncoding::Rgb565)
        .unwrap();
    let want: Vec<u16> = pixels.iter().map(|p| eg565(p[0], p[1], p[2])).collect();
    assert_eq!(t.texels(), &Texels::Rgb565(want));
}

#[test]
fn gray8_matches_embedded_graphics_luma() {
    // (77 r + 150 g + 29 b + 128) >> 8: (255, 128, 0) -> (19635 + 19200 + 128) >> 8 = 152.
    assert_eq!(
        one([255, 128, 0, 255], TexelEncoding::Gray8),
        Texels::Gray8(vec![152])
    );
    assert_eq!(
        one([255, 255, 255, 0], TexelEncoding::Gray8),
        Texels::Gray8(vec![255])
    );
    let pixels: Vec<[u8; 4]> = (0..=255u8)
        .flat_map(|v| {
            [
                [v, 0, 0, 255],
                [0, v, 0, 255],
                [0, 0, v, 255],
                [v, 255 - v, v / 3, 9],
            ]
        })
        .collect();
    let t = Image::from_rgba(pixels.len() as u32, 1, pixels.clone(), "sweep")
        .unwrap()
        .to_texture(TexelEncoding::Gray8)
        .unwrap();
    let want: Vec<u8> = pixels
        .iter()
        .map(|p| Gray8::from(Rgb888::new(p[0], p[1], p[2])).luma())
        .collect();
    assert_eq!(t.texels(), &Texels::Gray8(want));
    // The stated bound: within 1 LSB of exact BT.601.
    let Texels::Gray8(gray) = t.texels() else {
        unreachable!()
    };
    for (p, l) in pixels.iter().zip(gray) {
        let exact = 0.299 * p[0] as f64 + 0.587 * p[1] as f64 + 0.114 * p[2] as f64;
        assert!((*l as f64 - exact).abs() < 1.0, "{p:?}: {l} vs {exact}");
    }
}

#[test]
fn byte_formats_copy_channels() {
    let p = [255, 128, 0, 77];
    assert_eq!(
        one(p, TexelEncoding::Rgb888),
        Texels::Rgb888(vec![255, 128, 0])
    );
    assert_eq!(
        one(p, TexelEncoding::Rgba8888),
        Texels::Rgba8888(vec![255, 128, 0, 77])
    );
}

#[test]
fn argb4444_known_values() {
    // round(c / 17): 8 -> 0, 9 -> 1, 128 -> 8, 255 -> 15.
    let cases: [([u8; 4], u16); 5] = [
        ([255, 128, 0, 255], 0xFF80),
        ([8, 9, 0, 0], 0x0010),
        ([255, 255, 255, 255], 0xFFFF),
        ([0, 0, 0, 128], 0x8000),
        ([17, 34, 51, 68], 0x4123),
    ];
    for (p, want) in cases {
        assert_eq!(
            one(p, TexelEncoding::Argb4444),
            Texels::Argb4444(vec![want]),
            "{p:?}"
        );
    }
}

#[test]
fn palette8_orders_colours_by_first_appearance() {
    let image = Image::load_png(data("checker.png")).unwrap();
    let t = image.to_texture(TexelEncoding::Palette8).unwrap();
    let palette = vec![
        [255, 0, 0, 255],
        [0, 255, 0, 255],
        [0, 0, 255, 255],
        [255, 255, 255, 255],
        [255, 128, 0, 255],
        [0, 0, 0, 255],
        [128, 128, 128, 255],
        [12, 34, 56, 255],
    ];
    let indices = vec![0, 1, 2, 3, 4, 5, 6, 7, 0, 5, 0, 5, 5, 0, 5, 0];
    assert_eq!(t.texels(), &Texels::Palette8 { indices, palette });
    assert_eq!(t.flash_bytes(), 16 + 8 * 4);
}

#[test]
fn palette8_accepts_256_colours_and_rejects_257() {
    let colours =
        |n: u32| -> Vec<[u8; 4]> { (0..n).map(|i| [i as u8, (i >> 8) as u8, 7, 255]).collect() };
    let t = Image::from_rgba(256, 1, colours(256), "p256")
        .unwrap()
        .to_texture(TexelEncoding::Palette8)
        .unwrap();
    let Texels::Palette8 { indices, palette } = t.texels() else {
        panic!("not a palette")
    };
    assert_eq!(palette.len(), 256);
    assert_eq!(indices[255], 255);

    // 17x16 = 272 distinct colours, from a PNG file so the error names it.
    let rgb: Vec<u8> = (0..272u32)
        .flat_map(|i| [i as u8, (i >> 8) as u8, 0])
        .collect();
    let path = tmp("many_colours.png");
    fixel::host::write_png(&path, 17, 16, &rgb).unwrap();
    let image = Image::load_png(&path).unwrap();
    let err = image.to_texture(TexelEncoding::Palette8).unwrap_err();
    assert!(matches!(err, TooManyColors { found: 257, .. }), "{err:?}");
    let msg = err.to_string();
    assert!(
        msg.starts_with(&format!(
            "{}: at least 257 distinct colours",
            path.display()
        )),
        "{msg}"
    );
    // Other formats do not care.
    assert!(image.to_texture(TexelEncoding::Rgb565).is_ok());
}

#[test]
fn formats_sizes_and_names() {
    let image = Image::load_png(data("checker.png")).unwrap();
    let bytes = [32, 48, 16, 64, 32, 16 + 32];
    for (format, want) in TexelEncoding::ALL.into_iter().zip(bytes) {
        let t = image.to_texture(format).unwrap();
        assert_eq!((t.width(), t.height(), t.format()), (4, 4, format));
        assert_eq!(t.flash_bytes(), want, "{format:?}");
        assert_eq!(TexelEncoding::from_name(format.name()), Some(format));
    }
    assert_eq!(TexelEncoding::from_name("rgb555"), None);
}

// ------------------------------------------------------------------------------------------
// OBJ input
// ------------------------------------------------------------------------------------------

#[test]
fn quad_obj_loads_as_two_triangles_with_exact_attributes() {
    let quad = MeshData::load_obj(data("quad.obj")).unwrap();
    assert_eq!(
        quad.positions(),
        &[
            Vec3::from_bits(-ONE, -ONE, 0),
            Vec3::from_bits(ONE, -ONE, 0),
            Vec3::from_bits(ONE, ONE, 0),
            Vec3::from_bits(-ONE, ONE, 0),
        ]
    );
    assert_eq!(quad.normals(), Some(&[Vec3::from_bits(0, 0, ONE); 4][..]));
    // OBJ vt (0,0) (1,0) (1,1) (0,1) with v flipped: v_fixel = 1 - v_obj.
    let s = Scalar::from_bits;
    assert_eq!(
        quad.uvs(),
        Some(
            &[
                [s(0), s(ONE)],
                [s(ONE), s(ONE)],
                [s(ONE), s(0)],
                [s(0), s(0)],
            ][..]
        )
    );
    assert_eq!(quad.indices(), &[[0, 1, 2], [0, 2, 3]]);
    assert_eq!(quad.flash_bytes(), 4 * 12 + 4 * 12 + 4 * 8 + 2 * 6);

    let mesh = quad.mesh().unwrap();
    assert_eq!((mesh.vertex_count(), mesh.triangle_count()), (4, 2));
    assert!(matches!(mesh.indices(), Indices::U32(t) if t == [[0, 1, 2], [0, 2, 3]]));
    let v2 = mesh.vertex(2).unwrap();
    assert_eq!(v2.position, Vec3::from_bits(ONE, ONE, 0));
    assert_eq!(v2.normal, Some(Vec3::from_bits(0, 0, ONE)));
    assert_eq!(v2.uv, Some([s(ONE), s(0)]));
}

#[test]
fn uv_flip_is_exact_in_fixed_point() {
    // 0.3 rounds to 19661 raw units; 1 - that is 45875 exactly.
    let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0.3 0.3\nvt 2.5 -1.25\nf 1/1 2/2 3/1\n";
    let m = MeshData::parse_obj(text, "uv.obj").unwrap();
    let s = Scalar::from_bits;
    assert_eq!(
        m.uvs(),
        Some(
            &[
                [s(19661), s(ONE - 19661)],
                [s(5 * ONE / 2), s(9 * ONE / 4)],
                [s(19661), s(ONE - 19661)],
            ][..]
        )
    );
}

#[test]
fn several_objects_merge_with_offset_indices() {
    // Two objects; the second uses a relative index (-1 = the last vertex so far).
    let text = "o a\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n\
                o b\nv 0 0 1\nv 1 0 1\nv 0 1 1\nf 4 5 -1\n";
    let m = MeshData::parse_obj(text, "two.obj").unwrap();
    assert_eq!(m.positions().len(), 6);
    assert_eq!(m.positions()[3], Vec3::from_bits(0, 0, ONE));
    assert_eq!(m.positions()[5], Vec3::from_bits(0, ONE, ONE));
    assert_eq!(m.indices(), &[[0, 1, 2], [3, 4, 5]]);
    assert_eq!((m.normals(), m.uvs()), (None, None));
}

#[test]
fn polygons_are_fans_and_lines_points_are_dropped() {
    let text = "v 0 0 0\nv 1 0 0\nv 2 1 0\nv 1 2 0\nv 0 1 0\n\
                f 1 2 3 4 5\nl 1 2 3 4\nl 1 2\nf 1 2\nf 3\n";
    let m = MeshData::parse_obj(text, "fan.obj").unwrap();
    assert_eq!(m.indices(), &[[0, 1, 2], [0, 2, 3], [0, 3, 4]]);
    // `v x y z w` divides by w, like tobj.
    let m = MeshData::parse_obj("v 2 4 6 2\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "w.obj").unwrap();
    assert_eq!(m.positions()[0], Vec3::from_bits(ONE, 2 * ONE, 3 * ONE));
}

#[test]
fn read_obj_from_a_reader() {
    let bytes = std::fs::read(data("quad.obj")).unwrap();
    let m = MeshData::read_obj(&bytes[..], "reader").unwrap();
    assert_eq!(
        m,
        MeshData::parse_obj(std::str::from_utf8(&bytes).unwrap(), "reader").unwrap()
    );
    let file = MeshData::load_obj(data("quad.obj")).unwrap();
    assert_eq!(
        (m.positions(), m.normals(), m.uvs(), m.indices()),
        (file.positions(), file.normals(), file.uvs(), file.indices())
    );
    assert_eq!(m.origin(), Path::new("reader"));
}

// ------------------------------------------------------------------------------------------
// Errors
// ------------------------------------------------------------------------------------------

fn message_names(err: &dyn std::error::Error, path: &Path) -> String {
    let msg = err.to_string();
    assert!(
        msg.starts_with(&format!("{}: ", path.display())),
        "message does not start with the path: {msg}"
    );
    msg
}

#[test]
fn missing_files_are_io_errors() {
    let path = data("no-such-file.png");
    let err = Image::load_png(&path).unwrap_err();
    assert!(
        matches!(&err, PngError::Io { error, .. } if error.kind() == std::io::ErrorKind::NotFound)
    );
    message_names(&err, &path);
    assert!(std::error::Error::source(&err).is_some());
    let path = data("no-such-file.obj");
    let err = MeshData::load_obj(&path).unwrap_err();
    assert!(matches!(err, ObjError::Io { .. }));
    message_names(&err, &path);
}

#[test]
fn truncated_and_garbage_png_are_decode_errors() {
    for name in ["truncated.png", "garbage.png"] {
        let path = data(name);
        let err = Image::load_png(&path).unwrap_err();
        assert!(matches!(err, PngError::Decode { .. }), "{name}: {err:?}");
        let msg = message_names(&err, &path);
        assert!(msg.contains("not a valid PNG"), "{msg}");
    }
}

#[test]
fn obj_with_bad_index_names_line_and_index() {
    let path = data("bad_index.obj");
    let err = MeshData::load_obj(&path).unwrap_err();
    assert!(
        matches!(
            err,
            ObjError::IndexOutOfRange {
                line: 5,
                attribute: ObjAttribute::Position,
                index: 4,
                count: 3,
                ..
            }
        ),
        "{err:?}"
    );
    let msg = message_names(&err, &path);
    assert!(
        msg.ends_with(
            "line 5: face index 4 names a position (`v`) that does not exist (3 defined so far)"
        ),
        "{msg}"
    );

    // Zero, relative indices past the start, texcoords and normals that do not exist.
    let cases: [(&str, ObjAttribute, i64, usize); 5] = [
        (
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n",
            ObjAttribute::Position,
            0,
            3,
        ),
        (
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -4 1 2\n",
            ObjAttribute::Position,
            -4,
            3,
        ),
        (
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1 2/1 3/1\n",
            ObjAttribute::TexCoord,
            1,
            0,
        ),
        (
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/-2 3/1\n",
            ObjAttribute::TexCoord,
            -2,
            1,
        ),
        (
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//2 3//1\n",
            ObjAttribute::Normal,
            2,
            1,
        ),
    ];
    for (text, attr, idx, n) in cases {
        let err = MeshData::parse_obj(text, "case.obj").unwrap_err();
        let want_line = text.lines().count();
        assert!(
            matches!(err, ObjError::IndexOutOfRange { line, attribute, index, count, .. }
                if line == want_line && attribute == attr && index == idx && count == n),
            "{text:?}: {err:?}"
        );
    }
    // A face may only name vertices defined before it.
    let err = MeshData::parse_obj("v 0 0 0\nv 1 0 0\nf 1 2 3\nv 0 1 0\n", "late.obj").unwrap_err();
    assert!(matches!(
        err,
        ObjError::IndexOutOfRange {
            line: 3,
            index: 3,
            count: 2,
            ..
        }
    ));
}

#[test]
fn obj_with_nan_names_line_and_vertex() {
    let path = data("nan.obj");
    let err = MeshData::load_obj(&path).unwrap_err();
    assert!(
        matches!(
            err,
            ObjError::BadCoordinate {
                line: Some(3),
                attribute: ObjAttribute::Position,
                element: 2,
                error: FloatError::NotANumber,
                ..
            }
        ),
        "{err:?}"
    );
    let msg = message_names(&err, &path);
    assert!(
        msg.ends_with("line 3: a coordinate of position (`v`) 2 is NaN"),
        "{msg}"
    );

    let tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
    let cases: [(String, usize, ObjAttribute, usize, FloatError); 6] = [
        (
            format!("{tri}v inf 0 0\nf 1 2 3\n"),
            4,
            ObjAttribute::Position,
            4,
            FloatError::Infinite,
        ),
        (
            format!("{tri}v 0 0 16384.5\nf 1 2 3\n"),
            4,
            ObjAttribute::Position,
            4,
            FloatError::OutOfRange,
        ),
        (
            format!("{tri}v 1 1 1 0.00001\nf 1 2 3\n"),
            4,
            ObjAttribute::Position,
            4,
            FloatError::OutOfRange,
        ),
        (
            format!("{tri}vn 0 NaN 1\nf 1//1 2//1 3//1\n"),
            4,
            ObjAttribute::Normal,
            1,
            FloatError::NotANumber,
        ),
        (
            format!("{tri}vt 0 0\nvt 20000 0\nf 1/1 2/2 3/1\n"),
            5,
            ObjAttribute::TexCoord,
            2,
            FloatError::OutOfRange,
        ),
        // v = -16383.5 flips to 16384.5, beyond the varying limit.
        (
            format!("{tri}vt 0 -16383.5\nf 1/1 2/1 3/1\n"),
            4,
            ObjAttribute::TexCoord,
            1,
            FloatError::OutOfRange,
        ),
    ];
    for (text, want_line, attr, n, e) in cases {
        let err = MeshData::parse_obj(&text, "case.obj").unwrap_err();
        assert!(
            matches!(err, ObjError::BadCoordinate { line: Some(l), attribute, element, error, .. }
                if l == want_line && attribute == attr && element == n && error == e),
            "{text:?}: {err:?}"
        );
    }
    // -16383 flips to exactly 16384: admitted.
    let ok =
        MeshData::parse_obj(&format!("{tri}vt 0 -16383\nf 1/1 2/1 3/1\n"), "edge.obj").unwrap();
    assert_eq!(ok.uvs().unwrap()[0][1], Scalar::from_bits(16384 << 16));
}

#[test]
fn empty_obj_is_an_empty_mesh() {
    let path = data("empty.obj");
    let err = MeshData::load_obj(&path).unwrap_err();
    assert!(matches!(err, ObjError::EmptyMesh { .. }), "{err:?}");
    assert!(message_names(&err, &path).ends_with("the mesh has no triangle"));
    for text in ["", "# nothing\n", "v 0 0 0\nl 1 1\n"] {
        let err = MeshData::parse_obj(text, "e.obj").unwrap_err();
        assert!(
            matches!(err, ObjError::EmptyMesh { .. }),
            "{text:?}: {err:?}"
        );
    }
}

#[test]
fn tobj_parse_errors_carry_the_line() {
    let cases = [
        (
            "v 0 0 0\nv 1 0\nv 0 1 0\nf 1 2 3\n",
            2,
            "position parse error",
        ),
        (
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt x 0\nf 1 2 3\n",
            4,
            "texcoord parse error",
        ),
        (
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 three\n",
            4,
            "face parse error",
        ),
        (
            "v 0 0 0\r\nv 1 0 0 0\r\nv 0 1 0\r\nf 1 2 3\r\n",
            2,
            "scaling (w) by zero",
        ),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf\n", 4, "face with no vertices"),
    ];
    for (text, want_line, want) in cases {
        let err = MeshData::parse_obj(text, "p.obj").unwrap_err();
        assert!(
            matches!(&err, ObjError::Parse { line: Some(l), message, .. } if *l == want_line && message == want),
            "{text:?}: {err:?}"
        );
        assert_eq!(err.to_string(), format!("p.obj: line {want_line}: {want}"));
    }
    let err = MeshData::read_obj(&b"v 0 0 0\nv 1 \xFF 0\n"[..], "bin.obj").unwrap_err();
    assert!(
        matches!(err, ObjError::Parse { line: Some(2), .. }),
        "{err:?}"
    );
    assert_eq!(err.to_string(), "bin.obj: line 2: not UTF-8 text");
}

#[test]
fn normals_or_uvs_on_some_vertices_only_is_an_error() {
    let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3\n";
    let err = MeshData::parse_obj(text, "mixed.obj").unwrap_err();
    assert!(
        matches!(
            err,
            ObjError::MissingAttribute {
                attribute: ObjAttribute::TexCoord,
                present: 2,
                vertices: 3,
                ..
            }
        ),
        "{err:?}"
    );
    assert_eq!(
        err.to_string(),
        "mixed.obj: 2 of 3 vertices have a texture coordinate (`vt`); all or none must"
    );
    let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2 3//1\n";
    let err = MeshData::parse_obj(text, "mixed.obj").unwrap_err();
    assert!(matches!(
        err,
        ObjError::MissingAttribute {
            attribute: ObjAttribute::Normal,
            present: 2,
            ..
        }
    ));
}

// ------------------------------------------------------------------------------------------
// Baking
// ------------------------------------------------------------------------------------------

#[test]
fn baked_texture_golden() {
    let image = Image::from_rgba(
        3,
        2,
        vec![
            [255, 128, 0, 255],
            [0, 0, 255, 255],
            [255, 128, 0, 255],
            [1, 2, 3, 4],
            [0, 0, 255, 255],
            [1, 2, 3, 4],
        ],
        "tiny",
    )
    .unwrap();
    let rgb565 = bake_texture("TINY", &image.to_texture(TexelEncoding::Rgb565).unwrap()).unwrap();
    assert_eq!(
        rgb565,
        "\
// Generated by fixel::host::assets::bake_texture; do not edit.
// TINY: 3x2 Rgb565 texture, flash 12 bytes.

/// Width of TINY in texels.
pub const TINY_WIDTH: u32 = 3;
/// Height of TINY in texels.
pub const TINY_HEIGHT: u32 = 2;
/// TINY texels, Rgb565 (r:5 g:6 b:5), row-major from the top row.
pub static TINY_TEXELS: [u16; 6] = [
    0xFC00, 0x001F, 0xFC00,
    0x0000, 0x001F, 0x0000,
];
"
    );
    let palette =
        bake_texture("TINY", &image.to_texture(TexelEncoding::Palette8).unwrap()).unwrap();
    assert_eq!(
        palette,
        "\
// Generated by fixel::host::assets::bake_texture; do not edit.
// TINY: 3x2 Palette8 texture, flash 18 bytes.

/// Width of TINY in texels.
pub const TINY_WIDTH: u32 = 3;
/// Height of TINY in texels.
pub const TINY_HEIGHT: u32 = 2;
/// TINY palette, [r, g, b, a] per entry.
pub static TINY_PALETTE: [[u8; 4]; 3] = [
    [0xFF, 0x80, 0x00, 0xFF], [0x00, 0x00, 0xFF, 0xFF], [0x01, 0x02, 0x03, 0x04],
];
/// TINY texels, indices into TINY_PALETTE, row-major from the top row.
pub static TINY_TEXELS: [u8; 6] = [
    0, 1, 0,
    2, 1, 2,
];
"
    );
    let rgb888 = bake_texture("TINY", &image.to_texture(TexelEncoding::Rgb888).unwrap()).unwrap();
    assert!(rgb888.ends_with(
        "pub static TINY_TEXELS: [u8; 18] = [
    0xFF, 0x80, 0x00, 0x00, 0x00, 0xFF, 0xFF, 0x80, 0x00,
    0x01, 0x02, 0x03, 0x00, 0x00, 0xFF, 0x01, 0x02, 0x03,
];
"
    ));
}

#[test]
fn baked_mesh_golden() {
    let text = "v 0.5 -0.25 3\nv 1 0 0\nv 0 1 0\nvt 0.25 0\nvt 1 1\nvn 0 0 -1\n\
                f 1/1/1 2/2/1 3/1/1\n";
    let m = MeshData::parse_obj(text, "tri.obj").unwrap();
    assert_eq!(
        bake_mesh("TRI", &m).unwrap(),
        "\
// Generated by fixel::host::assets::bake_mesh; do not edit.
// TRI: vertices 3, triangles 1, flash 102 bytes.
use fixel::math::{Scalar, Vec3};

/// TRI vertex positions, Q16.16 bits.
pub static TRI_POSITIONS: [Vec3; 3] = [
    Vec3::from_bits(32768, -16384, 196608),
    Vec3::from_bits(65536, 0, 0),
    Vec3::from_bits(0, 65536, 0),
];
/// TRI vertex normals, Q16.16 bits.
pub static TRI_NORMALS: [Vec3; 3] = [
    Vec3::from_bits(0, 0, -65536),
    Vec3::from_bits(0, 0, -65536),
    Vec3::from_bits(0, 0, -65536),
];
/// TRI texture coordinates [u, v], Q16.16 bits (v = 0 is the top row).
pub static TRI_UVS: [[Scalar; 2]; 3] = [
    [Scalar::from_bits(16384), Scalar::from_bits(65536)],
    [Scalar::from_bits(65536), Scalar::from_bits(0)],
    [Scalar::from_bits(16384), Scalar::from_bits(65536)],
];
/// TRI triangles, indices into TRI_POSITIONS.
pub static TRI_INDICES: [[u16; 3]; 1] = [
    [0, 1, 2],
];
"
    );
}

/// A strip of `n` vertices and `n - 2` triangles, every vertex used.
fn strip(n: usize) -> String {
    let mut text = String::new();
    for i in 0..n {
        text.push_str(&format!("v {} {} 0\n", i % 1000, i / 1000));
    }
    for i in 1..=n - 2 {
        text.push_str(&format!("f {} {} {}\n", i, i + 1, i + 2));
    }
    text
}

#[test]
fn index_width_switches_to_u32_past_65536_vertices() {
    let m = MeshData::parse_obj(&strip(65536), "strip").unwrap();
    assert!(m.fits_u16());
    assert_eq!(m.flash_bytes(), 65536 * 12 + 65534 * 6);
    assert!(bake_mesh("STRIP", &m)
        .unwrap()
        .contains("pub static STRIP_INDICES: [[u16; 3]; 65534] = [\n"));
    let m = MeshData::parse_obj(&strip(65537), "strip").unwrap();
    assert!(!m.fits_u16());
    assert_eq!(m.flash_bytes(), 65537 * 12 + 65535 * 12);
    let baked = bake_mesh("STRIP", &m).unwrap();
    assert!(baked.contains("pub static STRIP_INDICES: [[u32; 3]; 65535] = [\n"));
    assert!(baked.ends_with("    [65533, 65534, 65535],\n    [65534, 65535, 65536],\n];\n"));
}

#[test]
fn bake_names_are_checked() {
    let t = Image::from_rgba(1, 1, vec![[0; 4]], "n")
        .unwrap()
        .to_texture(TexelEncoding::Gray8)
        .unwrap();
    for bad in ["", "_", "floor", "9LIVES", "A-B", "ÄPFEL"] {
        let err = bake_texture(bad, &t).unwrap_err();
        assert!(
            matches!(&err, BakeNameError { name } if name == bad),
            "{bad:?}"
        );
    }
    for good in ["A", "_9", "FLOOR_2"] {
        assert!(bake_texture(good, &t).is_ok(), "{good}");
    }
    assert_eq!(bake_name("tests/data/checker.png"), "CHECKER");
    assert_eq!(bake_name("a b.c.obj"), "A_B_C");
    assert_eq!(bake_name("9.png"), "_9");
    assert_eq!(bake_name(""), "ASSET");
}
