//! The committed example output of `cargo run --example bake_assets` (the baked pair in
//! `firmware/common/src/baked`): it must compile, and it must equal what baking produces now.
use embedded_graphics_core::pixelcolor::raw::{RawData, RawU16};
use embedded_graphics_core::pixelcolor::{Rgb565, Rgb888};
use fixel::host::assets::{bake_mesh, bake_texture, Image, MeshData, TexelEncoding, Texels};
use fixel::mesh::Indices;
use std::path::{Path, PathBuf};

mod baked_checker {
    include!("../../firmware/common/src/baked/checker.rs");
}
mod baked_quad {
    include!("../../firmware/common/src/baked/quad.rs");
}

/// A file of the library's test data, `tests/data` (in the published crate).
fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../tests/data")
        .join(name)
}

/// The 4x4 pixels of `tests/data/checker.png` (written by `tests/data/make_pngs.py`).
const CHECKER: [[[u8; 3]; 4]; 4] = [
    [[255, 0, 0], [0, 255, 0], [0, 0, 255], [255, 255, 255]],
    [[255, 128, 0], [0, 0, 0], [128, 128, 128], [12, 34, 56]],
    [[255, 0, 0], [0, 0, 0], [255, 0, 0], [0, 0, 0]],
    [[0, 0, 0], [255, 0, 0], [0, 0, 0], [255, 0, 0]],
];

fn eg565(r: u8, g: u8, b: u8) -> u16 {
    let raw: RawU16 = Rgb565::from(Rgb888::new(r, g, b)).into();
    raw.into_inner()
}

#[test]
fn committed_baked_pair_is_current_and_round_trips() {
    let texture = Image::load_png(data("checker.png"))
        .unwrap()
        .to_texture(TexelEncoding::Rgb565)
        .unwrap();
    assert_eq!(
        bake_texture("CHECKER", &texture).unwrap(),
        include_str!("../../firmware/common/src/baked/checker.rs"),
        "regenerate with `cargo run --example bake_assets -- tests/data/checker.png tests/data/quad.obj firmware/common/src/baked`"
    );
    let Texels::Rgb565(texels) = texture.texels() else {
        panic!("not Rgb565")
    };
    assert_eq!(&baked_checker::CHECKER_TEXELS[..], &texels[..]);
    assert_eq!(
        (baked_checker::CHECKER_WIDTH, baked_checker::CHECKER_HEIGHT),
        (4, 4)
    );
    let want: Vec<u16> = CHECKER
        .iter()
        .flatten()
        .map(|[r, g, b]| eg565(*r, *g, *b))
        .collect();
    assert_eq!(&baked_checker::CHECKER_TEXELS[..], &want[..]);

    let quad = MeshData::load_obj(data("quad.obj")).unwrap();
    assert_eq!(
        bake_mesh("QUAD", &quad).unwrap(),
        include_str!("../../firmware/common/src/baked/quad.rs")
    );
    assert_eq!(&baked_quad::QUAD_POSITIONS[..], quad.positions());
    assert_eq!(Some(&baked_quad::QUAD_NORMALS[..]), quad.normals());
    assert_eq!(Some(&baked_quad::QUAD_UVS[..]), quad.uvs());
    let wide: Vec<[u32; 3]> = baked_quad::QUAD_INDICES
        .iter()
        .map(|t| t.map(u32::from))
        .collect();
    assert_eq!(&wide[..], quad.indices());
    // The flash data makes a valid mesh directly.
    let mesh = fixel::mesh::Mesh::new(
        &baked_quad::QUAD_POSITIONS,
        Indices::U16(&baked_quad::QUAD_INDICES),
    )
    .unwrap()
    .with_normals(&baked_quad::QUAD_NORMALS)
    .unwrap()
    .with_uvs(&baked_quad::QUAD_UVS)
    .unwrap();
    assert_eq!(mesh.triangle_count(), 2);
}
