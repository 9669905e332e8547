//! tree: a binary tree after Aono & Kunii (IEEE CG&A, May 1984), standing
//! on a 100 x 100 field.
//!
//! Each branch is a truncated cone from the origin to (0, 0, 1) of its own
//! frame, base radius 0.15 times its scale, apex radius 0.67 of that, with
//! a sphere of the apex radius at its top. Its two children start at the
//! top: in the parent's frame, the first is tilted 40 degrees about x,
//! then turned 90 degrees about z and shrunk to 0.65 of the parent's
//! length; the second is tilted 25 degrees, turned 230 degrees and shrunk
//! to 0.70. Each child's scale for the radii is 0.67 of its parent's
//! (independent of the length contraction, as in the SPD). Depth n gives
//! 2^(n+1) - 1 cones and as many spheres; the trunk's open base stands on
//! the field.

use super::spdlib::*;
use crate::spd::nff::NffScene;

const BR_ANGLE_0: f64 = 40.0;
const BR_ANGLE_1: f64 = 25.0;
const BR_CONTR_0: f64 = 0.65;
const BR_CONTR_1: f64 = 0.70;
const BR_DIAMETER: f64 = 0.67;
const DIV_ANGLE: f64 = 140.0;
const WIDTH_HEIGHT_RATIO: f64 = 0.15;

fn grow(b: &mut Builder, rst: &[M4; 2], mx: &M4, scale: f64, depth: u32) {
    let base = transform_point([0.0, 0.0, 0.0], mx);
    let base_r = scale * WIDTH_HEIGHT_RATIO;
    let apex = transform_point([0.0, 0.0, 1.0], mx);
    let apex_r = base_r * BR_DIAMETER;
    b.cone(base, base_r, apex, apex_r);
    b.sphere(apex, apex_r);
    if depth > 0 {
        for r in rst {
            grow(b, rst, &mul(r, mx), scale * BR_DIAMETER, depth - 1);
        }
    }
}

/// The two branching matrices: turn, shrink, move to the parent's top.
fn branch_matrices() -> [M4; 2] {
    let mut rst = [identity(); 2];
    for (i, r) in rst.iter_mut().enumerate() {
        let (angle, divergence, contraction) = if i == 0 {
            (BR_ANGLE_0, 90.0, BR_CONTR_0)
        } else {
            (BR_ANGLE_1, DIV_ANGLE + 90.0, BR_CONTR_1)
        };
        let rx = rotate(Axis::X, angle * PI / 180.0);
        let rz = rotate(Axis::Z, divergence * PI / 180.0);
        let rot = mul(&rx, &rz);
        let mut st = identity();
        st[0][0] = contraction;
        st[1][1] = contraction;
        st[2][2] = contraction;
        st[3][2] = 1.0;
        *r = mul(&rot, &st);
    }
    rst
}

pub fn generate(n: u32) -> NffScene {
    let mut b = Builder::new(super::expected_count("tree", n) as usize);
    b.background(SKY_BLUE);
    b.view(
        [4.5, 0.4, 2.0],
        [0.0, 0.0, 1.5],
        [0.0, 0.0, 1.0],
        45.0,
        1.0,
        [512, 512],
    );
    for l in [
        [-5.0, 5.0, 50.0],
        [30.0, -30.0, 30.0],
        [-40.0, -30.0, 20.0],
        [10.0, 30.0, 40.0],
        [-30.0, 40.0, 10.0],
        [50.0, 25.0, 20.0],
        [-10.0, -60.0, 30.0],
    ] {
        b.light(l);
    }
    // the field, green
    b.surface([0.2, 0.7, 0.2], 1.0, 0.0, 0.0, 0.0, 0.0);
    b.polygon(&[
        [50.0, 50.0, 0.0],
        [-50.0, 50.0, 0.0],
        [-50.0, -50.0, 0.0],
        [50.0, -50.0, 0.0],
    ]);
    // the tree, brown
    b.surface([0.55, 0.4, 0.2], 1.0, 0.0, 0.0, 0.0, 0.0);
    grow(&mut b, &branch_matrices(), &identity(), 1.0, n);
    b.finish()
}
