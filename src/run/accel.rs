//! [`Accel`]: a built RSA with its counters, its clocks and the mode of the
//! run (normal, record, replay, verify; K), shared by any number of
//! shooting threads.
//!
//! The mode is decided once, at build, into a [`Path`]; every query then
//! makes one `match` on it. The normal paths (counting or not) are the
//! RSA's traversal and nothing else but the in-library clock (two reads of
//! a raw time-stamp counter per call, [`crate::stats::clock`]); record,
//! replay and verify take the other arm. K is not a mode of its own: it is
//! the repetition factor of the one intersection test, [`Ctx::test`], in
//! every mode.

use std::sync::{Arc, Mutex};
use std::time::Instant;

use serde_json::{Map, Value};

use crate::accel::ideal::{ideal_closest, ideal_occluded, IdealRsa};
use crate::accel::PACKET;
use crate::accel::{self, DynRsa};
use crate::error::{try_vec, Error, Result};
use crate::geometry::{Hit, Primitive, Ray, NO_HIT};
use crate::ideal::shim::{self, Recorder, Replayer, Verifier};
use crate::ideal::Trace;
use crate::report::output::{make_output, output_json, OutputParts};
use crate::report::Output;
use crate::scene::Scene;
use crate::stats::clock::{self, InsideClock};
use crate::stats::{Counting, Ctx, NoCount, QueryKind, ThreadCounters};

use super::procedure::{next_number, numbered, process_cpu, trace_path, Tp};
use super::spec::{self, Mode, Replay, RunOptions};

/// The error of an invalid query with `ray`.
#[cold]
#[inline(never)]
fn invalid_ray(ray: &Ray) -> Error {
    Error::invalid(
        ray.invalid_reason()
            .unwrap_or_else(|| "invalid ray".to_string()),
    )
}

/// What [`answer_batch`] did: queries answered and hit, and the first
/// invalid ray with the number of invalid ones.
#[derive(Default)]
struct Batch {
    answered: u64,
    found: u64,
    bad: Option<(usize, u64)>,
}

/// What a batch writes for each ray: its hit record (a closest-hit
/// batch), or whether it is occluded (an any-hit one); and the queries of
/// that kind, so that one batch serves both.
trait Answer: Copy {
    /// What the RSA's query gives.
    type Found: Copy;
    /// The found value of no hit, which starts a packet's buffer.
    const NOTHING: Self::Found;
    const KIND: QueryKind;
    /// The answer of a miss and of an invalid ray.
    fn none() -> Self;
    fn of(found: Self::Found) -> Self;
    fn is_hit(found: &Self::Found) -> bool;
    fn packet(rsa: &dyn DynRsa, rays: &[Ray], out: &mut [Self::Found]) -> bool;
    fn fast(rsa: &dyn DynRsa, ray: &Ray, ctx: &mut Ctx<'_, NoCount>) -> Self::Found;
    fn counted(rsa: &dyn DynRsa, ray: &Ray, ctx: &mut Ctx<'_, Counting>) -> Self::Found;
    /// The query through the mode (record, replay, verify).
    fn moded(accel: &Accel, ray: &Ray) -> Result<Self::Found>;
}

impl Answer for Hit {
    type Found = Option<Hit>;
    const NOTHING: Option<Hit> = None;
    const KIND: QueryKind = QueryKind::Closest;
    #[inline(always)]
    fn packet(rsa: &dyn DynRsa, rays: &[Ray], out: &mut [Option<Hit>]) -> bool {
        rsa.closest_packet(rays, out)
    }
    #[inline(always)]
    fn fast(rsa: &dyn DynRsa, ray: &Ray, ctx: &mut Ctx<'_, NoCount>) -> Option<Hit> {
        rsa.closest_fast(ray, ctx)
    }
    #[inline(always)]
    fn counted(rsa: &dyn DynRsa, ray: &Ray, ctx: &mut Ctx<'_, Counting>) -> Option<Hit> {
        rsa.closest_counted(ray, ctx)
    }
    fn moded(accel: &Accel, ray: &Ray) -> Result<Option<Hit>> {
        accel.closest_inner(ray)
    }
    fn none() -> Hit {
        Hit::none()
    }
    #[inline(always)]
    fn of(found: Option<Hit>) -> Hit {
        found.unwrap_or_else(Hit::none)
    }
    #[inline(always)]
    fn is_hit(found: &Option<Hit>) -> bool {
        found.is_some()
    }
}

impl Answer for bool {
    type Found = bool;
    const NOTHING: bool = false;
    const KIND: QueryKind = QueryKind::Any;
    #[inline(always)]
    fn packet(rsa: &dyn DynRsa, rays: &[Ray], out: &mut [bool]) -> bool {
        rsa.occluded_packet(rays, out)
    }
    #[inline(always)]
    fn fast(rsa: &dyn DynRsa, ray: &Ray, ctx: &mut Ctx<'_, NoCount>) -> bool {
        rsa.occluded_fast(ray, ctx)
    }
    #[inline(always)]
    fn counted(rsa: &dyn DynRsa, ray: &Ray, ctx: &mut Ctx<'_, Counting>) -> bool {
        rsa.occluded_counted(ray, ctx)
    }
    fn moded(accel: &Accel, ray: &Ray) -> Result<bool> {
        accel.occluded_inner(ray)
    }
    fn none() -> bool {
        false
    }
    #[inline(always)]
    fn of(found: bool) -> bool {
        found
    }
    #[inline(always)]
    fn is_hit(found: &bool) -> bool {
        *found
    }
}

/// Answer the valid rays of a batch by `query` (misses and invalid rays
/// give [`Answer::none`]).
#[inline(always)]
fn answer_batch<T: Answer>(
    rays: &[Ray],
    answers: &mut [T],
    mut query: impl FnMut(&Ray) -> T::Found,
) -> Batch {
    let mut b = Batch::default();
    for (i, (ray, out)) in rays.iter().zip(answers.iter_mut()).enumerate() {
        if ray.is_valid() {
            let h = query(ray);
            b.answered += 1;
            b.found += T::is_hit(&h) as u64;
            *out = T::of(h);
        } else {
            let (_, n) = b.bad.get_or_insert((i, 0));
            *n += 1;
            *out = T::none();
        }
    }
    b
}

/// [`answer_batch`], with the rays taken [`PACKET`] at a time by
/// `packet` wherever a whole packet is valid and the RSA takes it (a
/// packet is answered as its rays would be one by one), ray by ray
/// otherwise.
#[inline(always)]
fn answer_batch_packets<T: Answer>(
    rays: &[Ray],
    answers: &mut [T],
    packet: impl Fn(&[Ray], &mut [T::Found]) -> bool,
    mut query: impl FnMut(&Ray) -> T::Found,
) -> Batch {
    let mut b = Batch::default();
    let mut found = [T::NOTHING; PACKET];
    for (k, (rs, hs)) in rays
        .chunks(PACKET)
        .zip(answers.chunks_mut(PACKET))
        .enumerate()
    {
        let out = &mut found[..rs.len()];
        if rs.iter().all(Ray::is_valid) && packet(rs, out) {
            for (h, o) in hs.iter_mut().zip(out.iter()) {
                b.found += T::is_hit(o) as u64;
                *h = T::of(*o);
            }
            b.answered += rs.len() as u64;
            continue;
        }
        let part = answer_batch(rs, hs, &mut query);
        b.answered += part.answered;
        b.found += part.found;
        if let Some((i, n)) = part.bad {
            let (_, total) = b.bad.get_or_insert((k * PACKET + i, 0));
            *total += n;
        }
    }
    b
}

/// What a query does, decided at build.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Path {
    /// Normal mode, the non-counting traversal.
    Fast,
    /// Normal mode, the counting traversal.
    Counted,
    /// Record, replay or verify.
    Shim,
}

/// What the mode does besides answering.
enum Shim {
    None,
    Record(Box<Recorder>),
    Replay(Arc<Replayer>),
    Verify(Box<Verifier>),
}

/// A built RSA with everything a run needs: the primitives it tests, its
/// counters and clocks, and its run options. Shared by any number of
/// shooting threads.
pub struct Accel {
    prims: Vec<Primitive>,
    /// Zero-area primitives among `prims`, for the report.
    n_degenerate: u64,
    rsa: Box<dyn DynRsa>,
    path: Path,
    shim: Shim,
    run: RunOptions,
    report_path: Option<String>,
    counters: ThreadCounters,
    inside: InsideClock,
    t_b: f64,
    built_at: Instant,
    built_cpu: std::time::Duration,
    tp: Mutex<Tp>,
}

impl Accel {
    /// Build with the accelerator string of API.md (`None` or "" means
    /// `RSA_ACCEL`, else the default), run options from the environment.
    pub fn build(scene: &Scene, accel: Option<&str>) -> Result<Accel> {
        Self::build_with_env(scene, accel, &|k| std::env::var(k).ok())
    }

    /// As [`Accel::build`], with the environment given (for tests).
    pub fn build_with_env(
        scene: &Scene,
        accel: Option<&str>,
        env: &dyn Fn(&str) -> Option<String>,
    ) -> Result<Accel> {
        let spec = spec::parse(accel, accel::DEFAULT, env)?;
        let entry = accel::find(&spec.name)?;
        let run = spec.run;
        // Calibrated once per process, before anything is timed.
        clock::clock();
        let n_obj = scene.len() as u64;
        // The accel's own copy of the primitives (the scene may be freed).
        let mut prims = try_vec(scene.len(), "the accel's primitives")?;
        prims.extend_from_slice(scene.primitives());
        let start = Instant::now();
        let (rsa, shim, nth): (Box<dyn DynRsa>, Shim, usize) = match run.mode {
            Mode::Replay => {
                // The ideal RSA has no data structure: its build is
                // reading the trace, so T_B is the time to load it.
                let nth = next_number();
                let path = trace_path(&run, nth)?;
                let trace = shim::load(&path, scene.hash(), n_obj)?;
                let r = Arc::new(Replayer::new(&path, trace, run.replay == Replay::Keyed));
                let ideal = Box::new(IdealRsa {
                    replayer: r.clone(),
                });
                (ideal, Shim::Replay(r), nth)
            }
            _ => {
                let rsa = (entry.build)(scene, &spec.options)?;
                (rsa, Shim::None, next_number())
            }
        };
        let built_at = Instant::now();
        let shim = match run.mode {
            Mode::Normal | Mode::Replay => shim,
            Mode::Record => {
                let path = trace_path(&run, nth)?;
                Shim::Record(Box::new(Recorder::create(
                    std::path::Path::new(&path),
                    scene.hash(),
                    n_obj,
                    &rsa.describe(),
                )?))
            }
            Mode::Verify => {
                let path = trace_path(&run, nth)?;
                let trace: Trace = shim::load(&path, scene.hash(), n_obj)?;
                Shim::Verify(Box::new(Verifier::new(&path, trace)))
            }
        };
        let report_path = run.report.clone().map(|p| {
            if run.report_from_option {
                p
            } else {
                numbered(&p, nth)
            }
        });
        let path = match (&shim, run.count) {
            (Shim::None, true) => Path::Counted,
            (Shim::None, false) => Path::Fast,
            _ => Path::Shim,
        };
        let inside = if run.clock {
            InsideClock::new()
        } else {
            InsideClock::off()
        };
        Ok(Accel {
            prims,
            n_degenerate: scene.degenerate_count(),
            rsa,
            path,
            shim,
            run,
            report_path,
            counters: ThreadCounters::new(),
            inside,
            t_b: (built_at - start).as_secs_f64(),
            // T_R without a bracket starts when the accel is ready, after
            // the trace is open or loaded.
            built_at: Instant::now(),
            built_cpu: process_cpu(),
            tp: Mutex::new(Tp::default()),
        })
    }

    /// Switch a normal-mode accel between the counting and the fast
    /// instantiation of its traversal, on the same built structure; whether
    /// it could (record, replay and verify keep theirs). For measuring what
    /// counting costs without two builds whose memory lies differently.
    pub fn set_counting(&mut self, on: bool) -> bool {
        if self.path == Path::Shim {
            return false;
        }
        self.run.count = on;
        self.path = if on { Path::Counted } else { Path::Fast };
        true
    }

    pub fn primitives(&self) -> &[Primitive] {
        &self.prims
    }

    /// Bytes of the data structure beyond the primitives, when the RSA
    /// knows them.
    pub fn memory_bytes(&self) -> Option<usize> {
        self.rsa.memory_bytes()
    }

    /// T_B: seconds spent building the data structure (in replay mode,
    /// loading the trace).
    pub fn build_seconds(&self) -> f64 {
        self.t_b
    }

    /// The mode of this run.
    pub fn mode(&self) -> Mode {
        self.run.mode
    }

    #[inline(always)]
    fn check(&self, ray: &Ray) -> Result<()> {
        if ray.is_valid() {
            Ok(())
        } else {
            self.refuse(ray)
        }
    }

    #[cold]
    #[inline(never)]
    fn refuse(&self, ray: &Ray) -> Result<()> {
        self.counters.add_invalid(1);
        Err(invalid_ray(ray))
    }

    /// Count `n` invalid queries that have no ray to check (a NULL ray or
    /// hit pointer at the C ABI).
    pub fn count_invalid(&self, n: u64) {
        self.counters.add_invalid(n);
    }

    /// The closest hit, or `Err` for an invalid query (counted as such) or
    /// a replay that diverged. This and what it calls on the normal paths
    /// inline into the caller (`rsa_shoot`), with record, replay and
    /// verify out of line: a call that is not inlined costs its stores and
    /// reloads of the ray and the answer (docs/measurements.md, "The fixed
    /// cost of a call, cut").
    #[inline(always)]
    pub fn closest(&self, ray: &Ray) -> Result<Option<Hit>> {
        let start = self.inside.start();
        let hit = self.closest_inner(ray);
        self.inside.stop(start, 1);
        hit
    }

    #[inline(always)]
    fn closest_inner(&self, ray: &Ray) -> Result<Option<Hit>> {
        self.check(ray)?;
        match self.path {
            Path::Fast => Ok(self.closest_fast(ray)),
            Path::Counted => Ok(self.closest_counted(ray)),
            Path::Shim => self.closest_shim(ray),
        }
    }

    #[inline(always)]
    fn closest_fast(&self, ray: &Ray) -> Option<Hit> {
        let mut ctx = Ctx::<NoCount>::new(&self.prims, self.run.k);
        let hit = self.rsa.closest_fast(ray, &mut ctx);
        self.counters
            .add_uncounted(QueryKind::Closest, 1, hit.is_some() as u64);
        hit
    }

    #[inline(always)]
    fn closest_counted(&self, ray: &Ray) -> Option<Hit> {
        let mut ctx = Ctx::<Counting>::new(&self.prims, self.run.k);
        let hit = self.rsa.closest_counted(ray, &mut ctx);
        self.counters
            .add_query(QueryKind::Closest, hit.is_some(), &ctx.inst);
        hit
    }

    /// The RSA's own answer, counting or not as the run says.
    #[inline]
    fn closest_rsa(&self, ray: &Ray) -> Option<Hit> {
        if self.run.count {
            self.closest_counted(ray)
        } else {
            self.closest_fast(ray)
        }
    }

    #[inline(never)]
    fn closest_shim(&self, ray: &Ray) -> Result<Option<Hit>> {
        match &self.shim {
            Shim::Replay(r) => {
                if self.run.count {
                    let mut ctx = Ctx::<Counting>::new(&self.prims, self.run.k);
                    let hit = ideal_closest(r, ray, &mut ctx)?;
                    self.counters
                        .add_query(QueryKind::Closest, hit.is_some(), &ctx.inst);
                    Ok(hit)
                } else {
                    let mut ctx = Ctx::<NoCount>::new(&self.prims, self.run.k);
                    let hit = ideal_closest(r, ray, &mut ctx)?;
                    self.counters
                        .add_uncounted(QueryKind::Closest, 1, hit.is_some() as u64);
                    Ok(hit)
                }
            }
            Shim::Record(rec) => {
                let hit = self.closest_rsa(ray);
                let (id, t) = hit.map_or((NO_HIT, f32::NAN), |h| (h.id, h.t));
                rec.push(ray, QueryKind::Closest, id, t);
                Ok(hit)
            }
            Shim::Verify(v) => {
                let hit = self.closest_rsa(ray);
                let (id, t) = hit.map_or((NO_HIT, f32::NAN), |h| (h.id, h.t));
                v.check(ray, QueryKind::Closest, id, t);
                Ok(hit)
            }
            Shim::None => Ok(self.closest_rsa(ray)),
        }
    }

    /// Whether anything blocks the ray, or `Err` for an invalid query or a
    /// replay that diverged (inlined as [`Accel::closest`] is).
    #[inline(always)]
    pub fn occluded(&self, ray: &Ray) -> Result<bool> {
        let start = self.inside.start();
        let hit = self.occluded_inner(ray);
        self.inside.stop(start, 1);
        hit
    }

    /// [`Accel::closest`] without the in-library clock, for a caller that
    /// times its own entry point and adds the time to
    /// [`Accel::inside_clock`] (the Embree 3 shim, whose conversion of each
    /// call is the library's time too).
    #[inline]
    pub fn closest_untimed(&self, ray: &Ray) -> Result<Option<Hit>> {
        self.closest_inner(ray)
    }

    /// [`Accel::occluded`] without the in-library clock, as
    /// [`Accel::closest_untimed`].
    #[inline]
    pub fn occluded_untimed(&self, ray: &Ray) -> Result<bool> {
        self.occluded_inner(ray)
    }

    /// The in-library clock whose time the report gives as `t_inside`.
    pub fn inside_clock(&self) -> &InsideClock {
        &self.inside
    }

    #[inline(always)]
    fn occluded_inner(&self, ray: &Ray) -> Result<bool> {
        self.check(ray)?;
        match self.path {
            Path::Fast => Ok(self.occluded_fast(ray)),
            Path::Counted => Ok(self.occluded_counted(ray)),
            Path::Shim => self.occluded_shim(ray),
        }
    }

    #[inline(always)]
    fn occluded_fast(&self, ray: &Ray) -> bool {
        let mut ctx = Ctx::<NoCount>::new(&self.prims, self.run.k);
        let hit = self.rsa.occluded_fast(ray, &mut ctx);
        self.counters.add_uncounted(QueryKind::Any, 1, hit as u64);
        hit
    }

    #[inline(always)]
    fn occluded_counted(&self, ray: &Ray) -> bool {
        let mut ctx = Ctx::<Counting>::new(&self.prims, self.run.k);
        let hit = self.rsa.occluded_counted(ray, &mut ctx);
        self.counters.add_query(QueryKind::Any, hit, &ctx.inst);
        hit
    }

    #[inline]
    fn occluded_rsa(&self, ray: &Ray) -> bool {
        if self.run.count {
            self.occluded_counted(ray)
        } else {
            self.occluded_fast(ray)
        }
    }

    /// An object that blocks `ray` (the closest one), found without
    /// counting: what record mode writes for an any-hit query, so that the
    /// ideal RSA has one object to test.
    fn blocker(&self, ray: &Ray) -> (u32, f32) {
        let mut ctx = Ctx::<NoCount>::new(&self.prims, 1);
        match self.rsa.closest_fast(ray, &mut ctx) {
            Some(h) => (h.id, h.t),
            None => (NO_HIT, f32::NAN),
        }
    }

    #[inline(never)]
    fn occluded_shim(&self, ray: &Ray) -> Result<bool> {
        match &self.shim {
            Shim::Replay(r) => {
                if self.run.count {
                    let mut ctx = Ctx::<Counting>::new(&self.prims, self.run.k);
                    let hit = ideal_occluded(r, ray, &mut ctx)?;
                    self.counters.add_query(QueryKind::Any, hit, &ctx.inst);
                    Ok(hit)
                } else {
                    let mut ctx = Ctx::<NoCount>::new(&self.prims, self.run.k);
                    let hit = ideal_occluded(r, ray, &mut ctx)?;
                    self.counters.add_uncounted(QueryKind::Any, 1, hit as u64);
                    Ok(hit)
                }
            }
            Shim::Record(rec) => {
                let hit = self.occluded_rsa(ray);
                let (id, t) = if hit {
                    self.blocker(ray)
                } else {
                    (NO_HIT, f32::NAN)
                };
                rec.push(ray, QueryKind::Any, id, t);
                Ok(hit)
            }
            Shim::Verify(v) => {
                let hit = self.occluded_rsa(ray);
                v.check(ray, QueryKind::Any, if hit { 0 } else { NO_HIT }, f32::NAN);
                Ok(hit)
            }
            Shim::None => Ok(self.occluded_rsa(ray)),
        }
    }

    /// Closest hits of a batch; a miss or an invalid ray gives
    /// [`Hit::none`]. Fails, after answering every valid ray, naming the
    /// first invalid one. The in-library clock is read once for the batch.
    pub fn closest_n(&self, rays: &[Ray], hits: &mut [Hit]) -> Result<()> {
        self.batch_n(rays, hits)
    }

    /// [`Accel::closest_n`] without the clock, for a caller that times a
    /// larger batch of its own in parts (the C entry point): the first
    /// invalid ray's index in `rays` and its error. In normal mode the
    /// batch takes the RSA's query ray by ray, in one context, and adds to
    /// the counters once, not once a ray (docs/measurements.md, "A batch
    /// through `rsa_shoot_n`").
    pub fn closest_batch(&self, rays: &[Ray], hits: &mut [Hit]) -> Option<(usize, Error)> {
        self.batch(rays, hits)
    }

    /// Whether each ray of a batch is occluded; an invalid ray gives
    /// false. As [`Accel::closest_n`].
    pub fn occluded_n(&self, rays: &[Ray], occluded: &mut [bool]) -> Result<()> {
        self.batch_n(rays, occluded)
    }

    /// [`Accel::occluded_n`] without the clock, as
    /// [`Accel::closest_batch`].
    pub fn occluded_batch(&self, rays: &[Ray], occluded: &mut [bool]) -> Option<(usize, Error)> {
        self.batch(rays, occluded)
    }

    fn batch_n<T: Answer>(&self, rays: &[Ray], answers: &mut [T]) -> Result<()> {
        let start = self.inside.start();
        let bad = self.batch(rays, answers);
        self.inside.stop(start, rays.len() as u64);
        match bad {
            None => Ok(()),
            Some((i, e)) => Err(e.context(&format!("ray {i} of {}", rays.len()))),
        }
    }

    fn batch<T: Answer>(&self, rays: &[Ray], answers: &mut [T]) -> Option<(usize, Error)> {
        let rsa = &*self.rsa;
        let b = match self.path {
            Path::Fast => {
                let mut ctx = Ctx::<NoCount>::new(&self.prims, self.run.k);
                // Packets only without repetitions: K repeats each test of
                // the single-ray traversal, which a packet does not make.
                let b = if self.run.k == 1 && rsa.takes_packets() {
                    answer_batch_packets(
                        rays,
                        answers,
                        |rs, out| T::packet(rsa, rs, out),
                        |r| T::fast(rsa, r, &mut ctx),
                    )
                } else {
                    answer_batch(rays, answers, |r| T::fast(rsa, r, &mut ctx))
                };
                self.counters.add_uncounted(T::KIND, b.answered, b.found);
                b
            }
            Path::Counted => {
                // One context for the batch: its counts are the batch's sum.
                let mut ctx = Ctx::<Counting>::new(&self.prims, self.run.k);
                let b = answer_batch(rays, answers, |r| T::counted(rsa, r, &mut ctx));
                self.counters
                    .add_queries(T::KIND, b.answered, b.found, &ctx.inst);
                b
            }
            Path::Shim => {
                let mut first_bad = None;
                for (i, (ray, out)) in rays.iter().zip(answers.iter_mut()).enumerate() {
                    *out = match T::moded(self, ray) {
                        Ok(h) => T::of(h),
                        Err(e) => {
                            first_bad.get_or_insert((i, e));
                            T::none()
                        }
                    };
                }
                return first_bad;
            }
        };
        b.bad.map(|(i, n)| {
            self.counters.add_invalid(n);
            (i, invalid_ray(&rays[i]))
        })
    }

    pub fn tp_begin(&self) {
        self.tp.lock().unwrap_or_else(|e| e.into_inner()).begin();
    }

    pub fn tp_end(&self) {
        self.tp.lock().unwrap_or_else(|e| e.into_inner()).end();
    }

    /// T_R: the bracketed testing procedure when there is one, else from
    /// the end of the build to now.
    fn t_r(&self) -> f64 {
        let tp = *self.tp.lock().unwrap_or_else(|e| e.into_inner());
        tp.seconds(self.built_at)
    }

    /// Whether the run so far is valid: a replay that diverged is not, nor
    /// a record whose trace could not be written.
    pub fn valid(&self) -> bool {
        match &self.shim {
            Shim::Replay(r) => r.valid(),
            Shim::Record(r) => r.valid(),
            _ => true,
        }
    }

    /// The report so far.
    pub fn output(&self) -> Output {
        let totals = self.counters.merged();
        let t_inside = self.inside.seconds(totals.all().queries + totals.invalid);
        let mut out = make_output(OutputParts {
            accel: self.rsa.describe(),
            n_obj: self.prims.len() as u64,
            n_degenerate: self.n_degenerate,
            sigma: self.rsa.sigma(),
            totals,
            t_inside,
            counting: self.run.count,
            t_b: self.t_b,
            t_r: self.t_r(),
            mode: self.run.mode as u32,
            mode_name: self.run.mode.name(),
            k: self.run.k,
            valid: self.valid(),
            details: self.rsa.details(),
        });
        if !self.inside.is_on() {
            out.accel.push_str(";clock=off");
        }
        out
    }

    /// The facts of the mode for the JSON report: the trace, and in verify
    /// mode `differences` and `ties`, in replay mode `diverged_at`.
    pub fn mode_facts(&self) -> Map<String, Value> {
        let mut m = match &self.shim {
            Shim::None => Map::new(),
            Shim::Record(r) => r.facts(),
            Shim::Replay(r) => {
                let mut m = r.facts();
                m.insert(
                    "replay_tests".into(),
                    crate::ideal::shim::test_kinds(&self.prims).into(),
                );
                m
            }
            Shim::Verify(v) => v.facts(),
        };
        let t = self.counters.merged();
        m.insert(
            "t_inside_timed_queries".into(),
            self.inside
                .sampled()
                .min(t.all().queries + t.invalid)
                .into(),
        );
        let cpu = self
            .tp
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .cpu_seconds(self.built_cpu);
        m.insert("t_r_cpu".into(), cpu.into());
        m.insert("t_inside_threads".into(), self.inside.threads().into());
        m.insert(
            "clock".into(),
            if self.inside.is_on() { "on" } else { "off" }.into(),
        );
        m.insert("clock_sample".into(), clock::sample_rate().into());
        m.insert("clock_overhead_ns".into(), clock::overhead_ns().into());
        m
    }

    /// The JSON report: [`Accel::output`] with [`Accel::mode_facts`].
    pub fn report_json(&self) -> String {
        output_json(&self.output(), self.mode_facts())
    }

    /// Verify mode: answers that differ from the trace, and ties.
    pub fn verify_counts(&self) -> Option<(u64, u64)> {
        match &self.shim {
            Shim::Verify(v) => Some((v.differences(), v.ties())),
            _ => None,
        }
    }

    /// Record mode: write what is buffered and close the trace under its
    /// final name (also done when the accel is dropped). Returns the
    /// queries written; `Ok(0)` in other modes.
    pub fn close_trace(&self) -> Result<u64> {
        match &self.shim {
            Shim::Record(r) => r.close(),
            _ => Ok(0),
        }
    }

    /// Where the JSON report goes (`RSA_REPORT` or `report=`), if anywhere.
    pub fn report_path(&self) -> Option<&str> {
        self.report_path.as_deref()
    }

    /// Write the JSON report to the report path, when there is one.
    pub fn write_report(&self) -> Result<()> {
        match &self.report_path {
            None => Ok(()),
            Some(p) => {
                crate::report::write_whole(std::path::Path::new(p), self.report_json().as_bytes())
            }
        }
    }
}
