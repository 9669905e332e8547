//! A triangle mesh (OBJ, PLY) as an SPD scene, so that everything that
//! takes an NFF file (`rayshoot trace`, `bench`, `table`) takes a mesh
//! file too. Triangle `i` of the file becomes NFF object `i`, a polygon of
//! its three vertices with the default matte surface, so that ids follow
//! the file; what a mesh lacks, the view and a light, is made from its
//! bounds: the camera looks at the centre from above one corner, far
//! enough for the whole mesh to fit in its 45 degrees, and the light
//! stands above and behind the camera.

use crate::error::{try_vec, Result};
use crate::mesh::Mesh;

use super::nff::{Light, Material, NffScene, Object, Shape, View, P3};

/// The SPD's sky blue, the background of its scenes.
const BACKGROUND: P3 = [0.078, 0.361, 0.753];

/// The scene of `mesh`, its view and light made from its bounds.
pub fn scene(mesh: &Mesh) -> Result<NffScene> {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for t in &mesh.triangles {
        for &i in t {
            let v = mesh.vertices.get(i as usize).copied().unwrap_or_default();
            for k in 0..3 {
                lo[k] = lo[k].min(v[k] as f64);
                hi[k] = hi[k].max(v[k] as f64);
            }
        }
    }
    if !(lo[0] <= hi[0]) {
        (lo, hi) = ([-1.0; 3], [1.0; 3]);
    }
    let at: P3 = [0, 1, 2].map(|k| 0.5 * (lo[k] + hi[k]));
    let size = (0..3)
        .map(|k| (hi[k] - lo[k]).powi(2))
        .sum::<f64>()
        .sqrt()
        .max(1e-3);
    // 1.4 diagonals away: the bounding sphere (half a diagonal) within
    // the 22.5 degrees either side of the view's axis.
    let dir: P3 = [0.5, -0.7, 0.5];
    let norm = dir.iter().map(|d| d * d).sum::<f64>().sqrt();
    let from: P3 = [0, 1, 2].map(|k| at[k] + 1.4 * size * dir[k] / norm);
    let light: P3 = [from[0] - 0.3 * size, from[1], from[2] + 0.8 * size];
    let mut objects = try_vec(mesh.triangles.len(), "the objects")?;
    for t in &mesh.triangles {
        let verts = t
            .iter()
            .map(|&i| {
                let v = mesh.vertices.get(i as usize).copied().unwrap_or_default();
                v.map(f64::from)
            })
            .collect();
        objects.push(Object {
            shape: Shape::Polygon { verts },
            material: 0,
        });
    }
    Ok(NffScene {
        background: BACKGROUND,
        view: Some(View {
            from,
            at,
            up: [0.0, 0.0, 1.0],
            angle: 45.0,
            hither: 1e-3 * size,
            resolution: [512, 512],
        }),
        lights: vec![Light {
            pos: light,
            color: None,
        }],
        materials: vec![Material::DEFAULT],
        objects,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::generate;
    use crate::spd::load::to_scene;

    #[test]
    fn a_mesh_is_a_scene_of_its_triangles_in_order_seen_whole() {
        let m = generate::generate("stadium", 2_000, 1).unwrap();
        let nff = scene(&m).unwrap();
        let s = to_scene(&nff).unwrap();
        assert_eq!(s.len(), m.triangles.len());
        assert_eq!(s.degenerate_count(), m.zero_area_count() as u64);
        let last = m.triangles.len() - 1;
        let want: Vec<P3> = m.triangles[last]
            .iter()
            .map(|&i| m.vertices[i as usize].map(f64::from))
            .collect();
        assert_eq!(nff.objects[last].shape, Shape::Polygon { verts: want });
        // Every vertex within the view's cone of 22.5 degrees.
        let v = nff.view.unwrap();
        let axis: Vec<f64> = (0..3).map(|k| v.at[k] - v.from[k]).collect();
        let len = axis.iter().map(|a| a * a).sum::<f64>().sqrt();
        for p in &m.vertices {
            let d: Vec<f64> = (0..3).map(|k| p[k] as f64 - v.from[k]).collect();
            let dl = d.iter().map(|a| a * a).sum::<f64>().sqrt();
            let cos = d.iter().zip(&axis).map(|(a, b)| a * b).sum::<f64>() / (dl * len);
            assert!(cos > (22.5f64).to_radians().cos(), "{p:?}");
        }
    }
}
