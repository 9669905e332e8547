//! One measurement: a set of RSAs and Embree on one scene and one ray list.
//!
//! 1. Build each RSA `build_rounds` times, single-threaded, in interleaved
//!    rounds (T_B samples); keep the last build, with counting off.
//! 2. Build each again with counting on, and Embree straight (no wrapper).
//! 3. Check every answer of every one of them against Embree's, before any
//!    timing.
//! 4. Time the whole list through each (counting off, from two threads at
//!    once, straight Embree, and counting on and off chunk by chunk) in
//!    `rounds` interleaved rounds.
//! 5. Ratios are taken round by round against Embree's time of the same
//!    round, then reduced to medians and spreads.

use std::panic::{catch_unwind, AssertUnwindSafe};

use serde::Serialize;

use crate::accel::embree::{Embree, Geometry};
use crate::embree::Config as EmbreeConfig;
use crate::error::{Error, Result, Status};
use crate::run::Accel;
use crate::scene::Scene;

use super::check::{self, Answer, Check};
use super::rays::RayList;
use super::shoot::Target;
use super::timing::{interleave, ratios, timed, Spread};

/// The label of the straight Embree row.
pub const DIRECT: &str = "embree (direct)";

/// One RSA to measure.
#[derive(Debug, Clone)]
pub struct Subject {
    /// How the tables name it: the accelerator string as given.
    pub label: String,
    /// The accelerator string built: the label with a single-threaded
    /// build asked for when the RSA has a `threads` option.
    pub spec: String,
}

impl Subject {
    /// The subject for an accelerator string, checked against the
    /// registry.
    pub fn new(text: &str) -> Result<Subject> {
        let text = text.trim();
        let (head, run) = match text.split_once(';') {
            Some((h, r)) => (h, Some(r)),
            None => (text, None),
        };
        let (name, opts) = match head.split_once(':') {
            Some((n, o)) => (n.trim(), o.trim()),
            None => (head.trim(), ""),
        };
        let entry = crate::accel::find(name)?;
        let has_threads = opts
            .split(',')
            .any(|kv| kv.split('=').next().map(str::trim) == Some("threads"));
        let mut spec = name.to_string();
        let mut opts = opts.to_string();
        if entry.about.contains("threads=") && !has_threads {
            if !opts.is_empty() {
                opts.push(',');
            }
            opts.push_str("threads=1");
        }
        if !opts.is_empty() {
            spec.push(':');
            spec.push_str(&opts);
        }
        if let Some(r) = run {
            spec.push(';');
            spec.push_str(r);
        }
        Ok(Subject {
            label: text.to_string(),
            spec,
        })
    }

    /// The registry name (before any `:`).
    pub fn name(&self) -> &str {
        self.label.split([':', ';']).next().unwrap_or("")
    }
}

/// What to measure.
#[derive(Debug, Clone)]
pub struct Plan {
    pub rounds: usize,
    pub build_rounds: usize,
    /// Also time with counting on.
    pub counting: bool,
    /// Also time from two threads at once.
    pub two_threads: bool,
    /// Also time Embree without the library's wrapper.
    pub direct: bool,
}

/// Raw samples, one per round, in seconds.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Samples {
    pub build: Vec<f64>,
    /// The shooting thread's CPU time: what another process does on the
    /// shared machine only counts when it slows the thread down, not when
    /// it takes the core away.
    pub count_off: Vec<f64>,
    /// Counting on, and off in the same run: [`Target::shoot_counting_paired`]
    /// (their ratio is the counting cost; `count_off` is the whole list
    /// timed at once, for T_RSA).
    pub count_on: Vec<f64>,
    pub count_on_paired_off: Vec<f64>,
    /// From two threads at once, and from one in the same run:
    /// [`Target::shoot_threads_paired`] (wall-clock time, the only one
    /// that can measure two threads).
    pub two_threads: Vec<f64>,
    pub two_threads_paired_one: Vec<f64>,
}

/// The results of one RSA on one list.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    /// The label (the accelerator string as given, `embree`, or
    /// [`DIRECT`]).
    pub rsa: String,
    /// The accelerator with its options in effect.
    pub accel: String,
    /// Whether this is Embree, the reference of the ratios.
    pub reference: bool,
    /// Why it was not measured (a build or a query failed).
    pub error: Option<String>,
    pub n_obj: usize,
    pub queries: usize,
    /// T_B, seconds, single-threaded build.
    pub build: Option<Spread>,
    /// T_RSA, seconds for the whole list, counting off.
    pub t_rsa: Option<Spread>,
    /// The same with counting on.
    pub t_counting: Option<Spread>,
    /// Millions of queries per second, counting off.
    pub mrays: Option<Spread>,
    /// T_RSA / Embree's T_RSA through the library's `Accel` wrapper,
    /// round by round (a diagnostic: the wrapper's own cost is in it).
    pub vs_embree: Option<Spread>,
    /// T_RSA / the T_RSA of Embree called straight (`DIRECT`), round by
    /// round: the headline, when that row was measured.
    pub vs_direct: Option<Spread>,
    /// T_B / Embree's T_B, round by round.
    pub build_vs_embree: Option<Spread>,
    /// T_RSA counting on / counting off, round by round.
    pub counting_ratio: Option<Spread>,
    /// Throughput from two threads at once / from one, round by round.
    pub two_threads: Option<Spread>,
    /// `memory_bytes()` of the structure, when the RSA knows it.
    pub memory_bytes: Option<usize>,
    pub bytes_per_prim: Option<f64>,
    /// Its answers against Embree's.
    pub check: Option<Check>,
    /// Timed runs whose hit count differed from the checked answers'.
    pub unstable_runs: usize,
    /// The RSA's own facts (`details` of the report).
    pub details: serde_json::Value,
    pub samples: Samples,
}

impl Row {
    /// The ratio to Embree that headlines: to Embree called straight when
    /// it was measured, else to Embree through the wrapper.
    pub fn vs_reference(&self) -> Option<Spread> {
        self.vs_direct.or(self.vs_embree)
    }
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Run {
    Off,
    On,
    Two,
}

struct Slot {
    label: String,
    spec: Option<String>,
    reference: bool,
    off: Option<Target>,
    /// Whether `off` is also timed with counting on: the same built
    /// structure switched to its counting instantiation, so that the
    /// on / off ratio compares code paths and not two builds' memory
    /// layouts.
    counting: bool,
    error: Option<String>,
    check: Option<Check>,
    hits: Option<u64>,
    unstable: usize,
    samples: Samples,
}

impl Slot {
    /// Keep the seconds of the two sides of a paired run (`a`, `b`: seconds
    /// and hits) in the series `into` picks; a side whose hits are not the
    /// checked answers' marks the run unstable.
    fn record_pair(
        &mut self,
        a: (f64, u64),
        b: (f64, u64),
        into: fn(&mut Samples) -> (&mut Vec<f64>, &mut Vec<f64>),
    ) {
        if self.hits.is_some_and(|h| h != a.1 || h != b.1) {
            self.unstable += 1;
        }
        let (sa, sb) = into(&mut self.samples);
        sa.push(a.0);
        sb.push(b.0);
    }

    fn new(label: &str, spec: Option<String>, reference: bool) -> Slot {
        Slot {
            label: label.to_string(),
            spec,
            reference,
            off: None,
            counting: false,
            error: None,
            check: None,
            hits: None,
            unstable: 0,
            samples: Samples::default(),
        }
    }

    fn fail(&mut self, why: String) {
        self.error.get_or_insert(why);
        self.off = None;
        self.counting = false;
    }
}

fn no_env(_: &str) -> Option<String> {
    None
}

fn panic_text(p: Box<dyn std::any::Any + Send>) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        format!("panicked: {s}")
    } else if let Some(s) = p.downcast_ref::<String>() {
        format!("panicked: {s}")
    } else {
        "panicked".to_string()
    }
}

/// Build with no environment (so that `RSA_*` variables of the shell do
/// not change the runs), a panic becoming an error.
fn build(scene: &Scene, spec: &str) -> std::result::Result<Accel, String> {
    match catch_unwind(AssertUnwindSafe(|| {
        Accel::build_with_env(scene, Some(spec), &no_env)
    })) {
        Ok(Ok(a)) => Ok(a),
        Ok(Err(e)) => Err(e.message),
        Err(p) => Err(panic_text(p)),
    }
}

fn answers(t: &Target, list: &RayList) -> std::result::Result<Vec<Answer>, String> {
    catch_unwind(AssertUnwindSafe(|| t.answers(&list.queries))).map_err(panic_text)
}

/// Measure `subjects` and the Embree `reference` on `list` over `scene`.
/// Rows come in the order of `subjects`, then Embree, then straight
/// Embree. Fails only when Embree itself cannot be built or queried: there
/// is nothing to compare with then.
pub fn measure(
    scene: &Scene,
    list: &RayList,
    subjects: &[Subject],
    reference: &Subject,
    plan: &Plan,
    progress: &mut dyn FnMut(&str),
) -> Result<Vec<Row>> {
    let n_obj = scene.len();
    let mut slots: Vec<Slot> = subjects
        .iter()
        .map(|s| Slot::new(&s.label, Some(s.spec.clone()), false))
        .collect();
    let r = slots.len();
    slots.push(Slot::new(
        &reference.label,
        Some(reference.spec.clone()),
        true,
    ));

    // 1. Builds, interleaved; the last one of each is kept.
    interleave(plan.build_rounds.max(1), slots.len(), |i, _| {
        let s = &mut slots[i];
        let Some(spec) = s.spec.clone() else { return };
        if s.error.is_some() {
            return;
        }
        s.off = None;
        match build(scene, &format!("{spec};count=off")) {
            Ok(a) => {
                s.samples.build.push(a.build_seconds());
                s.off = Some(Target::Accel(Box::new(a)));
            }
            Err(e) => s.fail(format!("build failed: {e}")),
        }
    });
    if let Some(e) = &slots[r].error {
        return Err(Error::new(Status::ErrUnavailable, format!("embree: {e}")));
    }

    // 2. Counting on, and straight Embree.
    if plan.counting {
        for s in slots.iter_mut().filter(|s| s.error.is_none()) {
            s.counting = s.off.as_mut().is_some_and(|t| t.set_counting(false));
        }
    }
    if plan.direct {
        let mut s = Slot::new(DIRECT, None, false);
        let cfg = EmbreeConfig {
            threads: 1,
            ..EmbreeConfig::default()
        };
        match Embree::new(scene, Geometry::Native, &cfg) {
            Ok(embree) => {
                let es = embree.embree_scene();
                let as_is = list.queries.iter().all(|q| es.takes_as_is(&q.ray));
                s.off = Some(Target::Direct { embree, as_is });
            }
            Err(e) => s.fail(format!("build failed: {}", e.message)),
        }
        slots.push(s);
    }

    // 3. Check everything against Embree before any timing.
    let Some(embree) = slots[r].off.as_ref() else {
        let e = slots[r].error.clone().unwrap_or_default();
        return Err(Error::new(Status::ErrUnavailable, format!("embree: {e}")));
    };
    let scale = check::scale_of(&scene.bounds());
    let want = answers(embree, list)
        .map_err(|e| Error::new(Status::ErrInternal, format!("embree: {e}")))?;
    for s in slots.iter_mut() {
        let mut worst: Option<Check> = None;
        let sides: &[bool] = if s.counting { &[false, true] } else { &[false] };
        for &on in sides {
            let Some(t) = s.off.as_mut() else { break };
            t.set_counting(on);
            let got = answers(t, list);
            t.set_counting(false);
            match got {
                Ok(got) => {
                    let c = check::compare(&list.queries, &got, &want, scale);
                    if worst.as_ref().is_none_or(|w| c.differ > w.differ) {
                        worst = Some(c);
                    }
                }
                Err(e) => {
                    worst = None;
                    s.error.get_or_insert(format!("a query {e}"));
                    break;
                }
            }
        }
        if s.error.is_some() {
            let e = s.error.take().unwrap_or_default();
            s.fail(e);
            continue;
        }
        if let Some(c) = &worst {
            s.hits = Some(c.hits);
            if c.differ > 0 {
                progress(&format!(
                    "{}: {} answers differ from Embree's ({}):\n    {}",
                    s.label,
                    c.differ,
                    c.verdict(),
                    c.examples.join("\n    ")
                ));
            }
        }
        s.check = worst;
    }
    if slots[r].off.is_none() {
        return Err(Error::new(
            Status::ErrInternal,
            format!("embree: {}", slots[r].error.clone().unwrap_or_default()),
        ));
    }

    // 4. The timed runs, interleaved.
    // The runs of one subject are kept together, as one block a round.
    // Its ratios (counting on / off, two threads / one) each come from one
    // run that times both sides chunk by chunk, a moment apart
    // (`Target::shoot_counting_paired`, `Target::shoot_threads_paired`),
    // so that a slow spell of the shared machine falls on both sides of
    // them rather than on one. The blocks rotate from round to
    // round, and each block's order reverses (two, on, off, two; two,
    // off, on, two). Two threads / one is timed twice a round, at the two
    // ends of the block, for a median of twice as many samples: it needs
    // both cores free of other tenants at once, and a slow spell that
    // took one core for a whole run took it down by a fifth in 2 of 5
    // rounds of the same subject.
    let blocks: Vec<(usize, Vec<Run>)> = slots
        .iter()
        .enumerate()
        .filter(|(_, s)| s.off.is_some())
        .map(|(i, s)| {
            let mut b = Vec::new();
            if plan.two_threads {
                b.push(Run::Two);
            }
            if s.counting {
                b.push(Run::On);
            }
            b.push(Run::Off);
            if plan.two_threads {
                b.push(Run::Two);
            }
            (i, b)
        })
        .collect();
    for round in 0..plan.rounds {
        let mut runs: Vec<(usize, Run)> = Vec::new();
        for b in super::timing::order(blocks.len(), round) {
            let (i, inner) = &blocks[b];
            let at = runs.len();
            runs.extend(inner.iter().map(|&run| (*i, run)));
            if round % 2 == 1 {
                runs[at..].reverse();
            }
        }
        for (i, run) in runs {
            let s = &mut slots[i];
            match run {
                Run::Off => {
                    let ((_, cpu), hits) =
                        timed(|| s.off.as_ref().map_or(0, |t| t.shoot(&list.queries)));
                    if s.hits.is_some_and(|h| h != hits) {
                        s.unstable += 1;
                    }
                    s.samples.count_off.push(cpu);
                }
                Run::On => {
                    if let Some(p) = s
                        .off
                        .as_mut()
                        .and_then(|t| t.shoot_counting_paired(&list.queries))
                    {
                        s.record_pair(p.on, p.off, |x| {
                            (&mut x.count_on, &mut x.count_on_paired_off)
                        });
                    }
                }
                Run::Two => {
                    if let Some(p) = s
                        .off
                        .as_ref()
                        .map(|t| t.shoot_threads_paired(&list.queries))
                    {
                        s.record_pair(p.two, p.one, |x| {
                            (&mut x.two_threads, &mut x.two_threads_paired_one)
                        });
                    }
                }
            }
        }
        progress(&format!("round {}/{} done", round + 1, plan.rounds));
    }

    // 5. Rows.
    let ref_off = slots[r].samples.count_off.clone();
    let ref_build = slots[r].samples.build.clone();
    let direct_off = slots
        .iter()
        .find(|s| s.label == DIRECT && s.error.is_none())
        .map(|s| s.samples.count_off.clone());
    let queries = list.len();
    let rows = slots
        .into_iter()
        .map(|s| {
            let accel = s.off.as_ref().and_then(Target::accel);
            let memory = accel.and_then(Accel::memory_bytes);
            let out = accel.map(Accel::output);
            let t_rsa = Spread::of(&s.samples.count_off);
            Row {
                accel: match (&out, &s.off) {
                    (Some(o), _) => o.accel.trim_end_matches(";count=off").to_string(),
                    (None, Some(Target::Direct { as_is, .. })) => format!(
                        "embree:geometry=native via rtcIntersect1/rtcOccluded1, no wrapper{}",
                        if *as_is {
                            ""
                        } else {
                            ", the binding's range checks at each call"
                        }
                    ),
                    _ => s.spec.clone().unwrap_or_default(),
                },
                rsa: s.label,
                reference: s.reference,
                error: s.error,
                n_obj,
                queries,
                build: Spread::of(&s.samples.build),
                t_counting: Spread::of(&s.samples.count_on),
                mrays: t_rsa.map(|t| t.map_decreasing(|x| queries as f64 / x / 1e6)),
                t_rsa,
                vs_embree: Spread::of(&ratios(&s.samples.count_off, &ref_off)),
                vs_direct: direct_off
                    .as_ref()
                    .and_then(|d| Spread::of(&ratios(&s.samples.count_off, d))),
                build_vs_embree: Spread::of(&ratios(&s.samples.build, &ref_build)),
                counting_ratio: Spread::of(&ratios(
                    &s.samples.count_on,
                    &s.samples.count_on_paired_off,
                )),
                two_threads: Spread::of(&ratios(
                    &s.samples.two_threads_paired_one,
                    &s.samples.two_threads,
                )),
                memory_bytes: memory,
                bytes_per_prim: memory.map(|m| m as f64 / n_obj.max(1) as f64),
                check: s.check,
                unstable_runs: s.unstable,
                details: out.map_or(serde_json::Value::Null, |o| o.details),
                samples: s.samples,
            }
        })
        .collect();
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn single_threaded_builds_are_asked_for() {
        assert_eq!(Subject::new("bvh").unwrap().spec, "bvh:threads=1");
        assert_eq!(
            Subject::new("bvh:width=4").unwrap().spec,
            "bvh:width=4,threads=1"
        );
        assert_eq!(
            Subject::new("bvh:threads=2;k=2").unwrap().spec,
            "bvh:threads=2;k=2"
        );
        assert_eq!(Subject::new("grid").unwrap().spec, "grid");
        assert_eq!(Subject::new("grid:mailbox=off").unwrap().name(), "grid");
        assert!(Subject::new("nope").is_err());
    }
}
