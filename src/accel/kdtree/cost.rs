//! The cost model of the surface area heuristic (MacDonald & Booth 1990;
//! the form of Wald & Havran 2006): the expected cost of a node for a ray
//! that crosses its box, with the probability of crossing a child taken as
//! the ratio of the surface areas.
//!
//! `leaf(n) = c_it * n`, and a split into children of area ratios `p_l`,
//! `p_r` holding `n_l`, `n_r` objects costs
//! `lambda * (c_ts + c_it * (p_l * n_l + p_r * n_r))`, where
//! `lambda = 1 - empty_bonus` when one child is empty and has volume (the
//! split cuts off empty space), 1 otherwise.

/// The constants of the cost model, in one place.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cost {
    /// Cost of one traversal step.
    pub c_ts: f64,
    /// Cost of one ray-object intersection test.
    pub c_it: f64,
    /// The fraction of the cost taken off a split that cuts off empty space.
    pub empty_bonus: f64,
}

impl Cost {
    /// The defaults: see the module docs of `kdtree` for why.
    pub const DEFAULT: Cost = Cost {
        c_ts: 1.0,
        c_it: 1.5,
        empty_bonus: 0.08,
    };

    /// Making a leaf of `n` objects.
    #[inline]
    pub fn leaf(&self, n: usize) -> f64 {
        self.c_it * n as f64
    }

    /// Splitting, relative to the parent's area (`p_l`, `p_r` are the area
    /// ratios of the children).
    #[inline]
    pub fn split(&self, p_l: f64, p_r: f64, n_l: usize, n_r: usize, cuts_empty: bool) -> f64 {
        let c = self.c_ts + self.c_it * (p_l * n_l as f64 + p_r * n_r as f64);
        if cuts_empty {
            c * (1.0 - self.empty_bonus)
        } else {
            c
        }
    }
}
