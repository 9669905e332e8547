use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use crate::error::{Error, Result, Status};
use crate::geometry::{Hit, Primitive, Ray};
use crate::report::{Output, Queries};
use crate::scene::Scene;
use crate::stats::{Counting, Ctx, NoCount, QueryKind, ThreadCounters};

use super::spec::{self, Mode, RunOptions};
use super::DynRsa;

/// How many accels this process has built: the second and later ones that
/// take a file name from the environment get `.1`, `.2`, ... appended.
static BUILT: AtomicUsize = AtomicUsize::new(0);

fn numbered(path: &str, nth: usize) -> String {
    if nth == 0 {
        path.to_string()
    } else {
        format!("{path}.{nth}")
    }
}

/// Bracket of the testing procedure.
#[derive(Default, Clone, Copy)]
struct Tp {
    begin: Option<Instant>,
    end: Option<Instant>,
}

/// A built RSA with everything a run needs: the primitives it tests, its
/// counters and clocks, and its run options. Shared by any number of
/// shooting threads.
pub struct Accel {
    prims: Arc<[Primitive]>,
    rsa: Box<dyn DynRsa>,
    run: RunOptions,
    report_path: Option<String>,
    counters: ThreadCounters,
    t_b: f64,
    built_at: Instant,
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
        let spec = spec::parse(accel, super::DEFAULT, env)?;
        let entry = super::find(&spec.name)?;
        if spec.run.mode != Mode::Normal {
            return Err(Error::new(
                Status::ErrUnavailable,
                format!(
                    "mode '{}' is not available in this version (only 'normal')",
                    spec.run.mode.name()
                ),
            ));
        }
        let start = Instant::now();
        let rsa = (entry.build)(scene, &spec.options)?;
        let built_at = Instant::now();
        let nth = BUILT.fetch_add(1, Ordering::Relaxed);
        let report_path = spec.run.report.clone().map(|p| {
            if spec.run.report_from_option {
                p
            } else {
                numbered(&p, nth)
            }
        });
        Ok(Accel {
            prims: scene.primitives().into(),
            rsa,
            run: spec.run,
            report_path,
            counters: ThreadCounters::new(),
            t_b: (built_at - start).as_secs_f64(),
            built_at,
            tp: Mutex::new(Tp::default()),
        })
    }

    pub fn primitives(&self) -> &[Primitive] {
        &self.prims
    }

    /// Bytes of the data structure beyond the primitives, when the RSA
    /// knows them.
    pub fn memory_bytes(&self) -> Option<usize> {
        self.rsa.memory_bytes()
    }

    /// T_B: seconds spent building the data structure.
    pub fn build_seconds(&self) -> f64 {
        self.t_b
    }

    fn check(&self, ray: &Ray) -> Result<()> {
        match ray.invalid_reason() {
            None => Ok(()),
            Some(why) => {
                self.counters.add_invalid(1);
                Err(Error::invalid(why))
            }
        }
    }

    /// Count `n` invalid queries that have no ray to check (a NULL ray or
    /// hit pointer at the C ABI).
    pub fn count_invalid(&self, n: u64) {
        self.counters.add_invalid(n);
    }

    /// The closest hit, or `Err` for an invalid query (counted as such).
    pub fn closest(&self, ray: &Ray) -> Result<Option<Hit>> {
        self.check(ray)?;
        Ok(self.closest_valid(ray))
    }

    #[inline]
    fn closest_valid(&self, ray: &Ray) -> Option<Hit> {
        if self.run.count {
            let start = Instant::now();
            let mut ctx = Ctx::<Counting>::new(&self.prims, self.run.k);
            let hit = self.rsa.closest_counted(ray, &mut ctx);
            self.counters
                .add_query(QueryKind::Closest, hit.is_some(), &ctx.inst);
            self.counters.add_inside(start.elapsed().as_nanos() as u64);
            hit
        } else {
            let mut ctx = Ctx::<NoCount>::new(&self.prims, self.run.k);
            let hit = self.rsa.closest_fast(ray, &mut ctx);
            self.counters
                .add_uncounted(QueryKind::Closest, 1, hit.is_some() as u64);
            hit
        }
    }

    /// Whether anything blocks the ray, or `Err` for an invalid query.
    pub fn occluded(&self, ray: &Ray) -> Result<bool> {
        self.check(ray)?;
        if self.run.count {
            let start = Instant::now();
            let mut ctx = Ctx::<Counting>::new(&self.prims, self.run.k);
            let hit = self.rsa.occluded_counted(ray, &mut ctx);
            self.counters.add_query(QueryKind::Any, hit, &ctx.inst);
            self.counters.add_inside(start.elapsed().as_nanos() as u64);
            Ok(hit)
        } else {
            let mut ctx = Ctx::<NoCount>::new(&self.prims, self.run.k);
            let hit = self.rsa.occluded_fast(ray, &mut ctx);
            self.counters.add_uncounted(QueryKind::Any, 1, hit as u64);
            Ok(hit)
        }
    }

    /// Closest hits of a batch; a miss or an invalid ray gives
    /// [`Hit::none`]. Fails, after answering every valid ray, naming the
    /// first invalid one.
    pub fn closest_n(&self, rays: &[Ray], hits: &mut [Hit]) -> Result<()> {
        let mut first_bad = None;
        for (i, (ray, out)) in rays.iter().zip(hits.iter_mut()).enumerate() {
            *out = match self.closest(ray) {
                Ok(h) => h.unwrap_or_else(Hit::none),
                Err(e) => {
                    first_bad.get_or_insert((i, e));
                    Hit::none()
                }
            };
        }
        match first_bad {
            None => Ok(()),
            Some((i, e)) => Err(e.context(&format!("ray {i} of {}", rays.len()))),
        }
    }

    pub fn tp_begin(&self) {
        let mut tp = self.tp.lock().unwrap_or_else(|e| e.into_inner());
        *tp = Tp {
            begin: Some(Instant::now()),
            end: None,
        };
    }

    pub fn tp_end(&self) {
        let mut tp = self.tp.lock().unwrap_or_else(|e| e.into_inner());
        if tp.begin.is_some() {
            tp.end = Some(Instant::now());
        }
    }

    /// T_R: the bracketed testing procedure when there is one, else from
    /// the end of the build to now.
    fn t_r(&self) -> f64 {
        let tp = *self.tp.lock().unwrap_or_else(|e| e.into_inner());
        match (tp.begin, tp.end) {
            (Some(b), Some(e)) => (e - b).as_secs_f64(),
            (Some(b), None) => b.elapsed().as_secs_f64(),
            _ => self.built_at.elapsed().as_secs_f64(),
        }
    }

    /// The report so far.
    pub fn output(&self) -> Output {
        let t = self.counters.merged();
        let all = t.all();
        let sigma = self.rsa.sigma();
        let n = all.queries as f64;
        let counting = self.run.count;
        let per = |x: u64| {
            if counting && all.queries > 0 {
                x as f64 / n
            } else {
                f64::NAN
            }
        };
        let tests = all.succ + all.fail;
        let r_itm = if counting && all.hits > 0 {
            tests as f64 / all.hits as f64
        } else {
            f64::NAN
        };
        let mut accel = self.rsa.describe();
        if self.run.k != 1 {
            accel.push_str(&format!(";k={}", self.run.k));
        }
        if !counting {
            accel.push_str(";count=off");
        }
        Output {
            accel,
            n_obj: self.prims.len() as u64,
            n_g: sigma.n_g,
            n_e: sigma.n_e,
            n_ee: sigma.n_ee,
            n_er: sigma.n_er,
            r_itm,
            n_ts: per(all.steps),
            n_ets: per(all.elementary),
            n_eets: per(all.empty),
            theta_a: f64::NAN,
            theta_it: f64::NAN,
            theta_ts: f64::NAN,
            t_b: self.t_b,
            t_r: self.t_r(),
            n_rays: all.queries,
            n_hits: all.hits,
            n_it_succ: if counting { all.succ } else { 0 },
            n_it_fail: if counting { all.fail } else { 0 },
            n_invalid: t.invalid,
            r_si: if all.queries > 0 {
                all.hits as f64 / n
            } else {
                f64::NAN
            },
            mode: self.run.mode as u32,
            k: self.run.k,
            mode_name: self.run.mode.name().to_string(),
            counting,
            t_inside: t.inside_ns as f64 * 1e-9,
            it_succ_per_query: per(all.succ),
            it_fail_per_query: per(all.fail),
            queries: Queries {
                closest: *t.closest(),
                any: *t.any(),
            },
            valid: true,
            details: self.rsa.details(),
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
            Some(p) => crate::report::write_whole(
                std::path::Path::new(p),
                self.output().to_json().as_bytes(),
            ),
        }
    }
}
