//! The passthrough run's report and trace at exit: the counts, the
//! clock's estimate of the time inside Embree, and what Embree does not
//! expose reported unknown.

use std::path::Path;
use std::sync::atomic::Ordering;

use rsa::report::output::{make_output, output_json, OutputParts};
use rsa::run::procedure::process_cpu;
use rsa::stats::{clock, KindTotals, Sigma, Totals};
use serde_json::{json, Map, Value};

use crate::base::counts::totals;
use crate::base::real::LIBRARY;

use super::run::{lock, PMode, Pass, Shim};

impl Pass {
    pub(super) fn valid(&self) -> bool {
        lock(&self.error).is_none()
            && match self.shim.get() {
                Some(Shim::Record(r)) => r.valid(),
                Some(Shim::Replay(r)) => r.valid(),
                _ => true,
            }
    }

    /// The JSON report, in librsa's form (`RunReport::from_json` reads it).
    pub fn report_json(&self) -> String {
        let s = totals();
        let (c, ch, a, ah) = (s.closest, s.closest_hits, s.any, s.any_hits);
        let (cs, cf, as_, af) = (s.closest_succ, s.closest_fail, s.any_succ, s.any_fail);
        let sampled = s.sampled;
        // The timed calls' time, each standing for the calls of its gap
        // (the clock's reads off), scaled to the calls after the last
        // timed ones and those that interrupted calls would have stood
        // for (the nested calls are inside these).
        let stood = s.stood;
        let calls = stood + s.stood_interrupted + s.tail;
        let inside_ns =
            clock::net_ns(s.inside_weighted, s.stood) as f64 * calls as f64 / stood.max(1) as f64;
        let counting = self.mode == PMode::Replay && self.run.count;
        let kind = |queries, hits, succ, fail| KindTotals {
            queries,
            hits,
            succ,
            fail,
            ..Default::default()
        };
        let totals = Totals {
            by_kind: [kind(c, ch, cs, cf), kind(a, ah, as_, af)],
            ..Default::default()
        };
        let (t_r, t_r_cpu, t_b, n_obj) = match self.started.get() {
            Some(st) => (
                st.at.elapsed().as_secs_f64(),
                process_cpu().saturating_sub(st.cpu).as_secs_f64(),
                st.t_b,
                st.n_obj,
            ),
            None => (
                self.loaded.0.elapsed().as_secs_f64(),
                process_cpu().saturating_sub(self.loaded.1).as_secs_f64(),
                0.0,
                0,
            ),
        };
        let accel = format!("embree (passthrough to {LIBRARY})");
        let accel = if self.mode == PMode::Replay {
            format!("ideal({accel})")
        } else {
            accel
        };
        let unknown = "unknown: Embree does not expose its data structure, its traversal steps \
                       nor its intersection tests";
        let mut out = make_output(OutputParts {
            accel: accel.clone(),
            n_obj,
            // Embree's own scene: what it makes of zero-area triangles is
            // not seen from here.
            n_degenerate: 0,
            sigma: Sigma::default(),
            totals,
            t_inside: if self.mode == PMode::Normal || stood == 0 {
                f64::NAN
            } else {
                inside_ns * 1e-9
            },
            counting,
            t_b,
            t_r,
            mode: self.run.mode as u32,
            mode_name: self.run.mode.name(),
            k: self.run.k,
            valid: self.valid(),
            details: json!({
                "passthrough": LIBRARY,
                "sigma": if self.mode == PMode::Replay {
                    "the ideal RSA: no data structure".to_string()
                } else {
                    unknown.to_string()
                },
            }),
        });
        // The name without librsa's ";count=off": Embree's counting is
        // never on.
        out.accel = if self.run.k == 1 {
            accel
        } else {
            format!("{accel};k={}", self.run.k)
        };
        if self.mode == PMode::Replay {
            // The ideal RSA has no traversal.
            out.n_ts = 0.0;
        }
        let mut facts = match self.shim.get() {
            Some(Shim::Record(r)) => r.facts(),
            Some(Shim::Replay(r)) => {
                let mut m = r.facts();
                let tests: Vec<&str> = lock(&self.test_kinds).iter().copied().collect();
                m.insert("replay_tests".into(), tests.into());
                m
            }
            Some(Shim::Verify(v)) => v.facts(),
            _ => Map::new(),
        };
        facts.insert("t_r_cpu".into(), t_r_cpu.into());
        facts.insert("embree_query_calls".into(), s.forwarded.into());
        if self.tracks() {
            facts.insert("scene_tables_at_exit".into(), self.tables_held().into());
            facts.insert(
                "geometries_tracked_at_exit".into(),
                self.geometries_tracked().into(),
            );
        }
        facts.insert(
            "tests_repeatable".into(),
            (self.mode == PMode::Replay).into(),
        );
        if self.mode != PMode::Replay {
            facts.insert("n_ts_note".into(), unknown.into());
            facts.insert("n_it_succ".into(), Value::Null);
            facts.insert("n_it_fail".into(), Value::Null);
        }
        if self.mode != PMode::Normal {
            facts.insert("clock_overhead_ns".into(), clock::overhead_ns().into());
            facts.insert("clock_sample".into(), (self.clock_mask + 1).into());
            facts.insert("t_inside_timed_queries".into(), sampled.into());
            facts.insert("t_inside_interrupted_calls".into(), s.interrupted.into());
            facts.insert("t_inside_nested_calls".into(), s.nested.into());
        }
        if let Some(e) = lock(&self.error).as_ref() {
            facts.insert("error".into(), e.clone().into());
        }
        output_json(&out, facts)
    }

    /// At exit: close the trace, write the report.
    pub fn finish(&self) {
        if self.finished.swap(true, Ordering::AcqRel) {
            return;
        }
        if let Some(Shim::Record(r)) = self.shim.get() {
            if let Err(e) = r.close() {
                eprintln!("rsa_embree3: closing the trace: {}", e.message);
            }
        }
        let Some(path) = self.run.report.as_deref() else {
            return;
        };
        if let Err(e) = rsa::report::write_whole(Path::new(path), self.report_json().as_bytes()) {
            eprintln!("rsa_embree3: writing the report: {}", e.message);
        }
    }
}
