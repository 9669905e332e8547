//! The paper's Table 1 (Havran & Purgathofer 2000), its published
//! values, so that every table of `rayshoot table` can set ours beside
//! them and the default scenes are the paper's.

use super::Params;

/// A row of the paper's Table 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperRow {
    pub scene: &'static str,
    pub params: Params,
}

macro_rules! paper {
    ($($s:literal $o:literal $g:literal $e:literal $ee:literal $er:literal $itm:literal $ts:literal $ets:literal $eets:literal $a:literal $it:literal $tts:literal $tb:literal $tr:literal;)*) => {
        &[$(PaperRow { scene: $s, params: Params { n_obj: $o, n_g: Some($g), n_e: Some($e), n_ee: Some($ee), n_er: Some($er),
            r_itm: $itm, n_ts: $ts, n_ets: $ets, n_eets: $eets, theta_a: $a, theta_it: $it,
            theta_ts: $tts, t_b: $tb, t_r: $tr } }),*]
    };
}

/// Havran & Purgathofer (2000), Table 1: a kd-tree, Pentium II 466 MHz.
/// (The paper spells the sombrero "sombbrero2".)
pub const PAPER: &[PaperRow] = paper! {
    "balls4"    7382 7892 7893 1479 17323 12.79 27.13 5.34 1.61 5.67 2.83 8.00 1.22 14.69;
    "gears4"    9345 27471 27472 964 53681 7.55 21.85 3.29 0.68 5.70 2.48 5.97 1.67 20.10;
    "jacks4"    5265 17878 17879 4883 25902 21.04 39.51 7.20 3.08 2.33 4.46 7.40 1.13 13.05;
    "lattice12" 8281 42904 42905 5197 49876 4.94 42.78 6.85 3.12 4.80 3.17 5.82 1.58 27.03;
    "mount6"    8196 13191 13192 5649 12237 6.57 20.73 3.71 1.69 8.19 4.17 6.51 0.93 11.89;
    "rings7"    8401 14951 14952 2527 35894 19.32 37.40 6.67 2.90 3.06 7.44 6.50 1.45 40.29;
    "sombrero2" 7938 13927 13928 7677 10234 6.05 18.88 3.51 2.39 4.17 1.18 5.21 0.87 2.43;
    "teapot12"  9264 23502 23503 6337 38220 12.01 28.97 5.50 3.33 9.33 3.18 10.97 1.50 9.16;
    "tetra6"    4096 2971 2972 1948 4096 10.47 14.83 2.79 2.31 29.00 6.37 22.30 0.31 1.73;
    "tree11"    8191 4369 4370 1743 11327 22.24 14.94 3.70 0.91 31.38 41.02 9.98 1.38 10.71;
};

/// The paper's row of a scene.
pub fn paper_row(scene: &str) -> Option<&'static PaperRow> {
    PAPER.iter().find(|r| r.scene == scene)
}
