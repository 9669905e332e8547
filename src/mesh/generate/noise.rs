//! Value noise: random values on the integer lattice, seeded, blended
//! smoothly between, summed over octaves. It gives the bumps of the
//! spheres and the hills of the height field, in plain arithmetic, so that
//! a seed gives the same surface everywhere.

use super::rng::mix;

/// Noise of one seed.
#[derive(Debug, Clone, Copy)]
pub struct Noise {
    seed: u64,
}

impl Noise {
    pub fn new(seed: u64) -> Noise {
        Noise { seed: mix(seed) }
    }

    /// The lattice value at `(x, y, z)`, in [-1, 1].
    fn lattice(&self, x: i64, y: i64, z: i64) -> f64 {
        let h = mix(self.seed ^ mix(x as u64 ^ mix(y as u64 ^ mix(z as u64))));
        (h >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }

    /// One octave at `p`, in [-1, 1].
    pub fn at(&self, p: [f64; 3]) -> f64 {
        let cell = p.map(|c| c.floor());
        let f = [0, 1, 2].map(|k| {
            let t = p[k] - cell[k];
            t * t * (3.0 - 2.0 * t)
        });
        let c = cell.map(|c| c as i64);
        let mut sum = 0.0;
        for corner in 0..8 {
            let d = [corner & 1, (corner >> 1) & 1, (corner >> 2) & 1];
            let w: f64 = (0..3)
                .map(|k| if d[k] == 1 { f[k] } else { 1.0 - f[k] })
                .product();
            sum += w * self.lattice(c[0] + d[0], c[1] + d[1], c[2] + d[2]);
        }
        sum
    }

    /// `octaves` octaves, each of twice the frequency and half the
    /// amplitude of the one before, scaled back into [-1, 1].
    pub fn fractal(&self, p: [f64; 3], octaves: u32) -> f64 {
        let (mut sum, mut amp, mut norm, mut freq) = (0.0, 1.0, 0.0, 1.0);
        for _ in 0..octaves {
            sum += amp * self.at(p.map(|c| c * freq));
            norm += amp;
            amp *= 0.5;
            freq *= 2.0;
        }
        sum / norm
    }
}
