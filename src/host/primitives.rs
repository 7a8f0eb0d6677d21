//! Built-in primitive meshes in owned buffers: the generators of [`crate::mesh::generate`]
//! (cube, UV sphere, torus, subdivided plane, single quad) writing into `Vec`s, with `u32`
//! indices, and optional per-vertex colours from the normals.
//!
//! **Input:** a [`Shape`] (its parameters in `f64`, validated by the generator).
//! **Output:** a [`PrimitiveMesh`] whose [`PrimitiveMesh::mesh`] is a borrowed [`Mesh`].
//!
//! The vertices are the generator's, bit for bit: a scene file describing S1 or S3 gets the
//! same vertex bits as the Rust scenes' `static`s (tested against them). The shapes, their
//! counts and the bits are described in [`crate::mesh::generate`].

use crate::math::{Scalar, Vec3};
use crate::mesh::generate::{normal_color, IndicesMut, MeshSlices, Shape, ShapeError};
use crate::mesh::{Indices, Mesh, MeshError};
use embedded_graphics_core::pixelcolor::Rgb888;
use std::vec;
use std::vec::Vec;

/// An owned mesh made by a generator: positions, normals, optional uvs and colours, `u32`
/// triangles. Invariant (kept by the generators): every index names a vertex, every
/// attribute array has one entry per position, every value is within the mesh limits, so
/// [`PrimitiveMesh::mesh`] does not fail.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PrimitiveMesh {
    positions: Vec<Vec3>,
    normals: Vec<Vec3>,
    uvs: Option<Vec<[Scalar; 2]>>,
    colors: Option<Vec<Rgb888>>,
    indices: Vec<[u32; 3]>,
}

impl PrimitiveMesh {
    /// Generates `shape` into new buffers.
    ///
    /// ```
    /// use fixel::host::primitives::PrimitiveMesh;
    /// use fixel::mesh::generate::{Cube, Quad, Sphere};
    /// let s1 = PrimitiveMesh::generate(Sphere::DEFAULT).unwrap();
    /// assert_eq!(s1.positions(), &fixel::scenes::SPHERE_POSITIONS[..]);
    /// let cube = PrimitiveMesh::generate(Cube { size: 2.0, center: [0.0; 3] }).unwrap();
    /// assert_eq!((cube.positions().len(), cube.indices().len()), (24, 12));
    /// assert!(PrimitiveMesh::generate(Cube { size: 0.0, center: [0.0; 3] }).is_err());
    /// let pane = Quad { size: [1.0; 2], facing: [1.3, 0.0, 2.6], center: [-1.3, -0.5, 0.9] };
    /// let m = PrimitiveMesh::generate(pane).unwrap();
    /// assert_eq!(m.positions(), &fixel::scenes::s3::PANE_POSITIONS[..]);
    /// ```
    pub fn generate(shape: impl Into<Shape>) -> Result<PrimitiveMesh, ShapeError> {
        let shape = shape.into();
        let counts = shape.counts()?;
        let zero = Vec3::from_bits(0, 0, 0);
        let mut m = PrimitiveMesh {
            positions: vec![zero; counts.vertices],
            normals: vec![zero; counts.vertices],
            uvs: counts.uvs.then(|| vec![[Scalar::ZERO; 2]; counts.vertices]),
            colors: None,
            indices: vec![[0; 3]; counts.triangles],
        };
        shape.write(&mut MeshSlices {
            positions: &mut m.positions,
            normals: &mut m.normals,
            uvs: m.uvs.as_deref_mut(),
            indices: IndicesMut::U32(&mut m.indices),
        })?;
        Ok(m)
    }

    /// The borrowed, renderable mesh over this data.
    pub fn mesh(&self) -> Result<Mesh<'_>, MeshError> {
        let mut mesh =
            Mesh::new(&self.positions, Indices::U32(&self.indices))?.with_normals(&self.normals)?;
        if let Some(uvs) = &self.uvs {
            mesh = mesh.with_uvs(uvs)?;
        }
        if let Some(colors) = &self.colors {
            mesh = mesh.with_colors(colors)?;
        }
        Ok(mesh)
    }

    /// Adds per-vertex colours `normal·0.5 + 0.5`, each channel `round(255·c)`
    /// ([`normal_color`], S1's `gouraud` colours: for the unit sphere they equal
    /// `fixel::scenes::SPHERE_COLORS`, feature `scenes`).
    pub fn with_normal_colors(mut self) -> Self {
        self.colors = Some(self.normals.iter().map(|n| normal_color(*n)).collect());
        self
    }

    /// Vertex positions.
    pub fn positions(&self) -> &[Vec3] {
        &self.positions
    }

    /// Per-vertex normals (unit length up to the Q16.16 rounding).
    pub fn normals(&self) -> &[Vec3] {
        &self.normals
    }

    /// Per-vertex texture coordinates, when the shape has them.
    pub fn uvs(&self) -> Option<&[[Scalar; 2]]> {
        self.uvs.as_deref()
    }

    /// Per-vertex colours, after [`PrimitiveMesh::with_normal_colors`].
    pub fn colors(&self) -> Option<&[Rgb888]> {
        self.colors.as_deref()
    }

    /// Triangles, counter-clockwise from the front.
    pub fn indices(&self) -> &[[u32; 3]] {
        &self.indices
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::generate::{Cube, Plane, Quad, Sphere, Torus};
    use crate::scenes::{s3, SPHERE_COLORS, SPHERE_INDICES, SPHERE_POSITIONS};
    use std::string::ToString;

    fn f(v: Vec3) -> [f64; 3] {
        [v.x, v.y, v.z].map(|c| c.to_num::<f64>())
    }

    fn widen<T: Copy + Into<u32>>(idx: &[[T; 3]]) -> Vec<[u32; 3]> {
        idx.iter().map(|t| t.map(Into::into)).collect()
    }

    /// Every triangle is counter-clockwise seen from the side its vertex normals point to,
    /// and has a non-zero area; every index names a vertex. Returns the smallest
    /// `(b - a) × (c - a) · n̄`.
    fn check_orientation(m: &PrimitiveMesh) -> f64 {
        let mut least = f64::INFINITY;
        for (t, tri) in m.indices().iter().enumerate() {
            assert!(tri.iter().all(|&i| (i as usize) < m.positions().len()));
            let [a, b, c] = tri.map(|i| f(m.positions()[i as usize]));
            let n = tri.iter().fold([0.0; 3], |s, &i| {
                let n = f(m.normals()[i as usize]);
                [s[0] + n[0], s[1] + n[1], s[2] + n[2]]
            });
            let (u, v) = (
                [b[0] - a[0], b[1] - a[1], b[2] - a[2]],
                [c[0] - a[0], c[1] - a[1], c[2] - a[2]],
            );
            let x = [
                u[1] * v[2] - u[2] * v[1],
                u[2] * v[0] - u[0] * v[2],
                u[0] * v[1] - u[1] * v[0],
            ];
            let d = x[0] * n[0] + x[1] * n[1] + x[2] * n[2];
            assert!(d > 0.0, "triangle {t} {tri:?}: {d}");
            least = least.min(d);
        }
        m.mesh().unwrap();
        least
    }

    #[test]
    fn s1_sphere_is_bit_identical() {
        let m = PrimitiveMesh::generate(Sphere::default())
            .unwrap()
            .with_normal_colors();
        assert_eq!(m.positions(), &SPHERE_POSITIONS[..]);
        assert_eq!(m.indices(), &widen(&SPHERE_INDICES)[..]);
        assert_eq!(m.colors().unwrap(), &SPHERE_COLORS[..]);
        assert_eq!(m.normals(), &SPHERE_POSITIONS[..]);
        assert_eq!(m.uvs(), None);
        check_orientation(&m);
    }

    #[test]
    fn s3_meshes_are_bit_identical() {
        let torus = PrimitiveMesh::generate(Torus {
            center: [-0.4, -0.35, 0.0],
            ..Torus::default()
        })
        .unwrap();
        assert_eq!(torus.positions(), &s3::TORUS_POSITIONS[..]);
        assert_eq!(torus.normals(), &s3::TORUS_NORMALS[..]);
        assert_eq!(torus.indices(), &widen(&s3::TORUS_INDICES)[..]);
        let floor = PrimitiveMesh::generate(Plane {
            size: [6.0; 2],
            subdivisions: [8; 2],
            uv_repeat: [4.0; 2],
            center: [0.0, -1.0, 0.0],
        })
        .unwrap();
        assert_eq!(floor.positions(), &s3::FLOOR_POSITIONS[..]);
        assert_eq!(floor.normals(), &s3::FLOOR_NORMALS[..]);
        assert_eq!(floor.uvs().unwrap(), &s3::FLOOR_UVS[..]);
        assert_eq!(floor.indices(), &widen(&s3::FLOOR_INDICES)[..]);
        let pane = PrimitiveMesh::generate(Quad {
            size: [1.0; 2],
            facing: [1.3, 0.0, 2.6],
            center: [-1.3, -0.5, 0.9],
        })
        .unwrap();
        assert_eq!(pane.positions(), &s3::PANE_POSITIONS[..]);
        assert_eq!(pane.normals(), &s3::PANE_NORMALS[..]);
        assert_eq!(pane.uvs().unwrap(), &s3::PANE_UVS[..]);
        assert_eq!(pane.indices(), &widen(&s3::PANE_INDICES)[..]);
        let ball = PrimitiveMesh::generate(Sphere {
            radius: 0.5,
            stacks: 24,
            slices: 24,
            center: [1.0, -0.5, -0.3],
            seam: false,
        })
        .unwrap();
        assert_eq!(ball.normals(), &s3::BALL_NORMALS[..]);
        assert_eq!(ball.indices(), &widen(&s3::BALL_INDICES)[..]);
        let off: Vec<usize> = (0..s3::BALL_VERTICES)
            .filter(|&i| ball.positions()[i] != s3::BALL_POSITIONS[i])
            .collect();
        assert!(
            off.is_empty(),
            "{} ball vertices differ from s3::BALL_POSITIONS, first {:?}: {:?} vs {:?}",
            off.len(),
            off.first(),
            off.first().map(|&i| ball.positions()[i]),
            off.first().map(|&i| s3::BALL_POSITIONS[i]),
        );
    }

    #[test]
    fn counts_match_the_table() {
        for (stacks, slices) in [(2, 3), (3, 4), (7, 5), (32, 32)] {
            for seam in [false, true] {
                let s = Sphere {
                    stacks,
                    slices,
                    seam,
                    ..Sphere::default()
                };
                let m = PrimitiveMesh::generate(s).unwrap();
                let (st, sl) = (stacks as usize, slices as usize);
                let v = if seam {
                    (st - 1) * (sl + 1) + 2 * sl
                } else {
                    2 + (st - 1) * sl
                };
                assert_eq!(m.positions().len(), v, "{s:?}");
                assert_eq!(m.indices().len(), 2 * sl + 2 * (st - 2) * sl, "{s:?}");
                assert_eq!(m.uvs().map(|u| u.len()), seam.then_some(v));
                check_orientation(&m);
            }
        }
        for (ring, tube) in [(3, 3), (48, 24), (5, 9)] {
            for seam in [false, true] {
                let t = Torus {
                    ring_segments: ring,
                    tube_segments: tube,
                    seam,
                    ..Torus::default()
                };
                let m = PrimitiveMesh::generate(t).unwrap();
                let (r, u) = (ring as usize, tube as usize);
                let v = if seam { (r + 1) * (u + 1) } else { r * u };
                assert_eq!(m.positions().len(), v);
                assert_eq!(m.indices().len(), 2 * r * u);
                check_orientation(&m);
            }
        }
        for sub in [[1, 1], [3, 2], [8, 8]] {
            let m = PrimitiveMesh::generate(Plane {
                subdivisions: sub,
                ..Plane::default()
            })
            .unwrap();
            let (a, b) = (sub[0] as usize, sub[1] as usize);
            assert_eq!(m.positions().len(), (a + 1) * (b + 1));
            assert_eq!(m.indices().len(), 2 * a * b);
            check_orientation(&m);
        }
        let cube = PrimitiveMesh::generate(Cube::default()).unwrap();
        assert_eq!((cube.positions().len(), cube.indices().len()), (24, 12));
        // Unit squares: 2·area = 1 per triangle, times the sum of three unit normals.
        assert_eq!(check_orientation(&cube), 3.0);
        for facing in [
            [0.0, 0.0, 1.0],
            [0.0, 1.0, 0.0],
            [0.0, -2.0, 0.0],
            [1.0, 1.0, 1.0],
            [-3.0, 0.0, 0.0],
        ] {
            let q = PrimitiveMesh::generate(Quad {
                facing,
                ..Quad::default()
            })
            .unwrap();
            // Unit square: 2·area · 3 normals is 3 within the Q16.16 rounding.
            assert!((check_orientation(&q) - 3.0).abs() < 1e-3, "{facing:?}");
        }
    }

    #[test]
    fn cube_faces_point_outwards_with_upright_uvs() {
        let m = PrimitiveMesh::generate(Cube {
            size: 2.0,
            center: [1.0, 2.0, 3.0],
        })
        .unwrap();
        for face in 0..6 {
            let n = f(m.normals()[4 * face]);
            // Every corner of the face lies at centre + normal (the face plane).
            for k in 0..4 {
                let p = f(m.positions()[4 * face + k]);
                let d = (p[0] - 1.0) * n[0] + (p[1] - 2.0) * n[1] + (p[2] - 3.0) * n[2];
                assert_eq!(d, 1.0, "face {face}");
            }
            let uvs = &m.uvs().unwrap()[4 * face..4 * face + 4];
            let one = Scalar::ONE;
            assert_eq!(
                uvs,
                &[
                    [Scalar::ZERO, one],
                    [one, one],
                    [one, Scalar::ZERO],
                    [Scalar::ZERO; 2]
                ]
            );
        }
    }

    #[test]
    fn seam_uvs_run_left_to_right_from_outside() {
        let m = PrimitiveMesh::generate(Sphere {
            seam: true,
            stacks: 4,
            slices: 4,
            ..Sphere::default()
        })
        .unwrap();
        let uvs = m.uvs().unwrap();
        // Ring 2 (the equator) starts after the 4 north poles and ring 1 (5 vertices).
        let eq = 4 + 5;
        assert_eq!(f(m.positions()[eq]), [1.0, 0.0, 0.0]);
        assert_eq!(uvs[eq], [Scalar::ONE, Scalar::from_num(0.5)]);
        // Seen from +x (camera up +y), the right is -z: the next vertex (+z) has smaller u.
        assert_eq!(f(m.positions()[eq + 1]), [0.0, 0.0, 1.0]);
        assert_eq!(uvs[eq + 1][0], Scalar::from_num(0.75));
        // The duplicated seam vertex has the seam's position and u = 0.
        assert_eq!(m.positions()[eq + 4], m.positions()[eq]);
        assert_eq!(uvs[eq + 4][0], Scalar::ZERO);
    }

    #[test]
    fn bad_parameters_are_refused() {
        let e = PrimitiveMesh::generate(Sphere {
            radius: f64::NAN,
            ..Sphere::default()
        })
        .unwrap_err();
        assert!(matches!(e, ShapeError::BadSize { what: "radius", .. }));
        let e = PrimitiveMesh::generate(Sphere {
            stacks: 1,
            ..Sphere::default()
        })
        .unwrap_err();
        assert_eq!(
            e,
            ShapeError::Segments {
                what: "stacks",
                value: 1,
                min: 2
            }
        );
        assert_eq!(e.to_string(), "stacks is 1, it must be in 2..=1024");
        let e = PrimitiveMesh::generate(Torus {
            ring_segments: 1025,
            ..Torus::default()
        })
        .unwrap_err();
        assert!(matches!(e, ShapeError::Segments { value: 1025, .. }));
        assert!(PrimitiveMesh::generate(Torus {
            major: 0.2,
            minor: 0.25,
            ..Torus::default()
        })
        .is_err());
        assert_eq!(
            PrimitiveMesh::generate(Cube {
                size: 1.0,
                center: [16383.0, 0.0, 0.0]
            }),
            Err(ShapeError::OutOfRange)
        );
        assert_eq!(
            PrimitiveMesh::generate(Quad {
                facing: [0.0; 3],
                ..Quad::default()
            }),
            Err(ShapeError::BadVector { what: "facing" })
        );
        assert_eq!(
            PrimitiveMesh::generate(Plane {
                center: [0.0, f64::INFINITY, 0.0],
                ..Plane::default()
            }),
            Err(ShapeError::BadVector { what: "center" })
        );
        assert!(matches!(
            PrimitiveMesh::generate(Plane {
                subdivisions: [0, 1],
                ..Plane::default()
            }),
            Err(ShapeError::Segments { min: 1, .. })
        ));
    }

    #[test]
    fn error_messages() {
        let e = ShapeError::BadSize {
            what: "radius",
            value: -1.0,
        };
        assert_eq!(
            e.to_string(),
            "radius is -1, it must be a finite number above 0"
        );
        let e = ShapeError::Segments {
            what: "slices",
            value: 2,
            min: 3,
        };
        assert_eq!(e.to_string(), "slices is 2, it must be in 3..=1024");
        let e = ShapeError::BadVector { what: "facing" };
        assert_eq!(
            e.to_string(),
            "facing must be finite (and not zero for a direction)"
        );
        assert_eq!(
            ShapeError::OutOfRange.to_string(),
            "the shape reaches beyond ±16384, the largest coordinate a mesh admits"
        );
    }
}
