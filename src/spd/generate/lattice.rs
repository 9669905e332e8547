//! lattice: a cubic lattice of shiny spheres joined by matte cylinders (by
//! Antonio Costa).
//!
//! (n+1)^3 spheres of radius 1/(4n) on a grid filling the unit cube, and
//! 3 n (n+1)^2 cylinders of radius 1/(16n) between neighbours, red, green
//! or blue by axis. A cylinder ends a little inside its two spheres (its
//! ends are pulled in by 0.99 of the depth at which it meets the sphere).
//! Unlike the other generators, the camera moves with n: it sits at
//! x = ((n >> 1) + 0.5) / n (0.5 + 1/(2n) for even n, 0.5 for odd n),
//! y = 1, z = 1 - 1/(2n), inside the lattice, looking at
//! (x, -1, -1 - 1/(2n)). (The SPD folder's README gives 0.5 + 1/(2n) for
//! x, which is the even case only; the generator's integer halving is
//! what is reproduced here.) The SPD writes an `f` line before every
//! primitive; here they become four deduplicated materials.

use super::spdlib::*;
use crate::spd::nff::NffScene;

pub fn generate(n: u32) -> NffScene {
    let mut b = Builder::new(super::expected_count("lattice", n) as usize);
    let sf = n as f64;
    let inv = 1.0 / sf;
    let radius1 = (1.0 / 4.0) / sf;
    let radius2 = (1.0 / 16.0) / sf;
    let delta = (radius1 * (1.0 - ((1.0 / 16.0) / (1.0 / 4.0f64)).sqrt())) * 0.99;

    b.background(SKY_BLUE);
    let x = ((n >> 1) as f64 + 0.5) * inv;
    b.view(
        [x, 1.0, 1.0 - 1.0 / (n << 1) as f64],
        [x, -1.0, -1.0 - 1.0 / (n << 1) as f64],
        [0.2, 1.0, 0.0],
        60.0,
        0.0,
        [512, 512],
    );
    for l in [
        [2.0, 0.5, 0.5],
        [-1.0, 0.5, 0.5],
        [0.5, 2.0, 0.5],
        [0.5, -1.0, 0.5],
        [0.5, 0.5, 2.0],
        [0.5, 0.5, -1.0],
    ] {
        b.light(l);
    }

    for x in 0..=n {
        let x0 = x as f64 / sf;
        for y in 0..=n {
            let y0 = y as f64 / sf;
            for z in 0..=n {
                let z0 = z as f64 / sf;
                b.surface([0.9, 0.9, 0.9], 0.5, 0.5, 37.0, 0.0, 0.0);
                b.sphere([x0, y0, z0], radius1);
                if x != n {
                    b.surface([0.9, 0.1, 0.1], 0.99, 0.0, 0.0, 0.0, 0.0);
                    b.cone(
                        [x0 + delta, y0, z0],
                        radius2,
                        [x0 + inv - delta, y0, z0],
                        radius2,
                    );
                }
                if y != n {
                    b.surface([0.1, 0.9, 0.1], 0.99, 0.0, 0.0, 0.0, 0.0);
                    b.cone(
                        [x0, y0 + delta, z0],
                        radius2,
                        [x0, y0 + inv - delta, z0],
                        radius2,
                    );
                }
                if z != n {
                    b.surface([0.1, 0.1, 0.9], 0.99, 0.0, 0.0, 0.0, 0.0);
                    b.cone(
                        [x0, y0, z0 + delta],
                        radius2,
                        [x0, y0, z0 + inv - delta],
                        radius2,
                    );
                }
            }
        }
    }
    b.finish()
}
