//! tetra: a Sierpinski tetrahedron (the scene of Glassner and of Kay &
//! Kajiya, in the SPD's coordinates).
//!
//! The tetrahedron is the four corners of the cube [-1, 1]^3 whose
//! coordinates multiply to +1; it is replaced recursively by four
//! half-size tetrahedra at its corners, n - 1 times, giving 4^(n-1)
//! tetrahedra of four outward-facing equilateral triangles. View and light
//! are Kay's, transformed into these coordinates by the SPD.

use super::spdlib::*;
use crate::spd::nff::{NffScene, P3};

fn tetra(b: &mut Builder, depth: u32, center: [f64; 4]) {
    let dirs = [-1i32, 1];
    if depth <= 1 {
        let mut pt: [P3; 4] = [[0.0; 3]; 4];
        let mut k = 0;
        for x in dirs {
            for y in dirs {
                for z in dirs {
                    if x * y * z == 1 {
                        pt[k] = [
                            center[0] + x as f64 * center[3],
                            center[1] + y as f64 * center[3],
                            center[2] + z as f64 * center[3],
                        ];
                        k += 1;
                    }
                }
            }
        }
        for face in 0..4 {
            let mut ord = [face % 4, (face + 1) % 4, (face + 2) % 4];
            if face % 2 == 1 {
                ord.swap(0, 2);
            }
            b.polygon(&[pt[ord[0]], pt[ord[1]], pt[ord[2]]]);
        }
    } else {
        for x in dirs {
            for y in dirs {
                for z in dirs {
                    if x * y * z == 1 {
                        let sub = [
                            center[0] + x as f64 * center[3] / 2.0,
                            center[1] + y as f64 * center[3] / 2.0,
                            center[2] + z as f64 * center[3] / 2.0,
                            center[3] / 2.0,
                        ];
                        tetra(b, depth - 1, sub);
                    }
                }
            }
        }
    }
}

pub fn generate(n: u32) -> NffScene {
    let mut b = Builder::new(super::expected_count("tetra", n) as usize);
    b.background(SKY_BLUE);
    b.view(
        [1.022846, -3.177154, -2.174512],
        [-0.004103, -0.004103, 0.216539],
        [-0.816497, -0.816497, 0.816497],
        45.0,
        1.0,
        [512, 512],
    );
    b.light([2.0, -18.0, -5.0]);
    // red
    b.surface([1.0, 0.2, 0.2], 1.0, 0.0, 0.0, 0.0, 0.0);
    tetra(&mut b, n, [0.0, 0.0, 0.0, 1.0]);
    b.finish()
}
