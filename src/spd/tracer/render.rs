//! The testing procedure as a whole: every corner ray traced (rows shared
//! out to threads), four corners averaged per pixel, bracketed by
//! `tp_begin` / `tp_end`. Each corner's colour depends on its own rays
//! only, and counts are sums, so the image and every count are the same
//! whatever the number of threads.

use std::sync::atomic::{AtomicUsize, Ordering};

use glam::DVec3;

use crate::error::{Error, Result};
use crate::run::Accel;
use crate::spd::nff::NffScene;

use super::camera::Camera;
use super::ppm::Image;
use super::shading::to_rgb8;
use super::stats::RayStats;
use super::whitted::{Sink, TracedRay, Tracer, EPSILON, MAX_DEPTH};

/// How to run the testing procedure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// Image side N: (N + 1) x (N + 1) corner rays. 512 is the SPD's.
    pub size: u32,
    /// Threads that trace (at least 1).
    pub threads: usize,
    /// Maximum depth of the ray tree, the eye ray being 1. 5 is the SPD's.
    pub max_depth: u32,
    /// Offset of spawned rays relative to the scene diagonal.
    pub epsilon: f64,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            size: 512,
            threads: 1,
            max_depth: MAX_DEPTH,
            epsilon: EPSILON,
        }
    }
}

impl Options {
    /// The default options at image side `size`.
    pub fn with_size(size: u32) -> Options {
        Options {
            size,
            ..Options::default()
        }
    }
}

/// Largest image side accepted (about 67 million corner rays).
pub const MAX_SIZE: u32 = 8192;

/// The result of one run of the testing procedure.
#[derive(Debug, Clone)]
pub struct Render {
    pub image: Image,
    pub stats: RayStats,
    /// The absolute offset that spawned rays started off their surface.
    pub epsilon: f64,
}

fn check(scene: &NffScene, opts: &Options) -> Result<Camera> {
    if opts.size > MAX_SIZE {
        return Err(Error::invalid(format!(
            "image size {} exceeds the limit of {MAX_SIZE}",
            opts.size
        )));
    }
    if opts.threads == 0 {
        return Err(Error::invalid("thread count must be at least 1"));
    }
    let view = scene
        .view
        .as_ref()
        .ok_or_else(|| Error::invalid("the scene has no view ('v' entity)"))?;
    Camera::new(view, opts.size)
}

/// Runs the testing procedure on `scene` through `accel` (built over it),
/// with `tp_begin` before the first eye ray and `tp_end` after the last.
pub fn render(scene: &NffScene, accel: &Accel, opts: &Options) -> Result<Render> {
    let cam = check(scene, opts)?;
    let tracer = Tracer::new(scene, accel, opts.max_depth, opts.epsilon)?;
    let n = cam.corners() as usize;
    let threads = opts.threads.min(n);
    let next = AtomicUsize::new(0);

    accel.tp_begin();
    let per_thread: Vec<Result<Share>> = if threads == 1 {
        vec![trace_rows(&tracer, &cam, &next)]
    } else {
        std::thread::scope(|s| {
            let handles: Vec<_> = (0..threads)
                .map(|_| s.spawn(|| trace_rows(&tracer, &cam, &next)))
                .collect();
            handles
                .into_iter()
                .map(|h| {
                    h.join().unwrap_or_else(|_| {
                        Err(Error::new(
                            crate::error::Status::ErrInternal,
                            "a tracing thread panicked",
                        ))
                    })
                })
                .collect()
        })
    };
    let mut corners = vec![DVec3::ZERO; n * n];
    let mut stats = RayStats::default();
    for r in per_thread {
        let (rows, st) = r?;
        stats.add(&st);
        for (j, row) in rows {
            corners[j * n..(j + 1) * n].copy_from_slice(&row);
        }
    }
    let image = average(&corners, opts.size);
    accel.tp_end();
    Ok(Render {
        image,
        stats,
        epsilon: tracer.epsilon(),
    })
}

/// The corner colours of the rows one thread traced, by row index, and
/// its counts.
type Share = (Vec<(usize, Vec<DVec3>)>, RayStats);

/// One thread's share: rows taken from `next` until none is left. Stops
/// at the first error.
fn trace_rows(tracer: &Tracer<'_>, cam: &Camera, next: &AtomicUsize) -> Result<Share> {
    let n = cam.corners();
    let mut sink = Sink::default();
    let mut rows = Vec::new();
    loop {
        let j = next.fetch_add(1, Ordering::Relaxed);
        if j >= n as usize {
            break;
        }
        let mut row = Vec::with_capacity(n as usize);
        for i in 0..n {
            row.push(tracer.eye(&cam.ray(i, j as u32), &mut sink)?);
        }
        rows.push((j, row));
    }
    Ok((rows, sink.stats))
}

/// Pixel (x, y) is the mean of corners (x, y), (x+1, y), (x, y+1),
/// (x+1, y+1).
fn average(corners: &[DVec3], size: u32) -> Image {
    let n = size as usize + 1;
    let mut rgb = Vec::with_capacity(size as usize * size as usize * 3);
    for y in 0..size as usize {
        for x in 0..size as usize {
            let c = (corners[y * n + x]
                + corners[y * n + x + 1]
                + corners[(y + 1) * n + x]
                + corners[(y + 1) * n + x + 1])
                * 0.25;
            rgb.extend_from_slice(&to_rgb8(c));
        }
    }
    Image {
        width: size,
        height: size,
        rgb,
    }
}

/// Every query of the testing procedure at image side `size`, in the order
/// a single thread issues them: corner rows from the top, corners from the
/// left, and for each eye ray its ray tree depth first (the ray, then its
/// shadow rays in light order, then the reflection ray's tree, then the
/// refraction ray's tree). The queries are answered through `accel` (which
/// counts them) because the tree depends on the answers; no
/// `tp_begin`/`tp_end` bracket is set.
pub fn try_ray_list(scene: &NffScene, accel: &Accel, size: u32) -> Result<Vec<TracedRay>> {
    let opts = Options::with_size(size);
    let cam = check(scene, &opts)?;
    let tracer = Tracer::new(scene, accel, opts.max_depth, opts.epsilon)?;
    let mut sink = Sink::logging();
    for j in 0..cam.corners() {
        for i in 0..cam.corners() {
            tracer.eye(&cam.ray(i, j), &mut sink)?;
        }
    }
    Ok(sink.log.unwrap_or_default())
}

/// [`try_ray_list`] for a scene known to be traceable.
///
/// # Panics
///
/// When the scene cannot be traced (no view, an accel built over another
/// scene, a size of 0 or beyond [`MAX_SIZE`]).
pub fn ray_list(scene: &NffScene, accel: &Accel, size: u32) -> Vec<TracedRay> {
    try_ray_list(scene, accel, size).unwrap_or_else(|e| panic!("ray_list: {e}"))
}
