//! The kd-tree's Sigma and Delta on the ten SPD scenes, printed beside the
//! values of the paper's Table 1 (Havran & Purgathofer 2000, whose kd-tree
//! made them): N_G, N_E, N_EE, N_ER, r_ITM, N_TS, N_ETS, N_EETS. The
//! default run uses a reduced image; the full 513 x 513 procedure is
//! `cargo test --release --test table1 -- --ignored --nocapture`.

use rsa::run::Accel;
use rsa::spd::{load, tracer};

/// Table 1 of the paper: N_OBJ, N_G, N_E, N_EE, N_ER, r_ITM, N_TS, N_ETS,
/// N_EETS.
const PAPER: [(&str, [f64; 9]); 10] = [
    (
        "balls4",
        [
            7382.0, 7892.0, 7893.0, 1479.0, 17323.0, 12.79, 27.13, 5.34, 1.61,
        ],
    ),
    (
        "gears4",
        [
            9345.0, 27471.0, 27472.0, 964.0, 53681.0, 7.55, 21.85, 3.29, 0.68,
        ],
    ),
    (
        "jacks4",
        [
            5265.0, 17878.0, 17879.0, 4883.0, 25902.0, 21.04, 39.51, 7.20, 3.08,
        ],
    ),
    (
        "lattice12",
        [
            8281.0, 42904.0, 42905.0, 5197.0, 49876.0, 4.94, 42.78, 6.85, 3.12,
        ],
    ),
    (
        "mount6",
        [
            8196.0, 13191.0, 13192.0, 5649.0, 12237.0, 6.57, 20.73, 3.71, 1.69,
        ],
    ),
    (
        "rings7",
        [
            8401.0, 14951.0, 14952.0, 2527.0, 35894.0, 19.32, 37.40, 6.67, 2.90,
        ],
    ),
    (
        "sombrero2",
        [
            7938.0, 13927.0, 13928.0, 7677.0, 10234.0, 6.05, 18.88, 3.51, 2.39,
        ],
    ),
    (
        "teapot12",
        [
            9264.0, 23502.0, 23503.0, 6337.0, 38220.0, 12.01, 28.97, 5.50, 3.33,
        ],
    ),
    (
        "tetra6",
        [
            4096.0, 2971.0, 2972.0, 1948.0, 4096.0, 10.47, 14.83, 2.79, 2.31,
        ],
    ),
    (
        "tree11",
        [
            8191.0, 4369.0, 4370.0, 1743.0, 11327.0, 22.24, 14.94, 3.70, 0.91,
        ],
    ),
];

const COLUMNS: [&str; 8] = [
    "N_G", "N_E", "N_EE", "N_ER", "r_ITM", "N_TS", "N_ETS", "N_EETS",
];

fn beside_table1(size: u32) {
    println!("kdtree (ours) / Table 1 (paper), SPD testing procedure at {size} x {size} pixels");
    print!("{:<10}", "scene");
    for c in COLUMNS {
        print!(" {:>20}", c);
    }
    println!();
    for (name, paper) in PAPER {
        let nff = load::load(name).unwrap();
        let scene = load::to_scene(&nff).unwrap();
        assert_eq!(scene.len() as f64, paper[0], "{name}: N_OBJ");
        let accel = Accel::build(&scene, Some("kdtree")).unwrap();
        let opts = tracer::Options {
            size,
            threads: 2,
            ..Default::default()
        };
        tracer::render(&nff, &accel, &opts).unwrap();
        let o = accel.output();
        let ours = [
            o.n_g as f64,
            o.n_e as f64,
            o.n_ee as f64,
            o.n_er as f64,
            o.r_itm,
            o.n_ts,
            o.n_ets,
            o.n_eets,
        ];
        print!("{name:<10}");
        for (i, (x, p)) in ours.iter().zip(&paper[1..]).enumerate() {
            // Sigma columns are counts; Delta columns per-query averages.
            let cell = if i < 4 {
                format!("{x:.0} / {p}")
            } else {
                format!("{x:.2} / {p:.2}")
            };
            print!(" {cell:>20}");
        }
        println!();
        assert!(
            o.n_ee <= o.n_e && o.n_er >= o.n_obj - o.n_degenerate,
            "{name}: Sigma invariants"
        );
        assert!(
            o.n_eets <= o.n_ets && o.n_ets <= o.n_ts && o.r_itm >= 1.0,
            "{name}: Delta"
        );
    }
}

#[test]
fn kdtree_beside_table1_reduced() {
    beside_table1(64);
}

#[test]
#[ignore]
fn kdtree_beside_table1_full() {
    beside_table1(512);
}
