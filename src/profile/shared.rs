//! The replays that several RSAs' profiles of one program share: the
//! ideal RSA of a program and its input does not depend on the RSA whose
//! record gave its answers, so where two records gave the same answers
//! their replays are runs of one program, and every RSA's `T_RSA_MIN` and
//! `T_app` come from all of them. The RSAs' Thetas are then ratios to the
//! same denominator, which is what makes them comparable.

use crate::report::profile::Profile;
use crate::report::run_report::RunReport;

use super::analysis::with_shared_replays;

/// At most this share of the queries may differ between two records
/// whose replays are shared: ties at equal distance answered otherwise
/// (gears4: 8 queries of 2.9 million), which change the replayed program
/// by far less than the noise of any run.
pub const SHARED_REPLAY_TOLERANCE: f64 = 1e-4;

/// Whether the replays of two records run the same program, within
/// [`SHARED_REPLAY_TOLERANCE`]: as many queries and hits, and (when both
/// traces are read and as long) the same answers, within it. An
/// unreadable trace shares nothing.
pub fn same_program(a: (&RunReport, Option<&[u32]>), b: (&RunReport, Option<&[u32]>)) -> bool {
    let (Some(ia), Some(ib)) = (a.1, b.1) else {
        return false;
    };
    let near = |x: u64, y: u64| x.abs_diff(y) as f64 <= SHARED_REPLAY_TOLERANCE * x.max(y) as f64;
    if !near(a.0.n_rays, b.0.n_rays) || !near(a.0.n_hits, b.0.n_hits) {
        return false;
    }
    if ia.len() != ib.len() {
        // Queries differ in number: the counts above bound the change.
        return true;
    }
    let differ = ia.iter().zip(ib).filter(|(x, y)| x != y).count();
    differ as f64 <= SHARED_REPLAY_TOLERANCE * ia.len() as f64
}

/// Each of `profs` (of the RSAs `names`, whose records answered
/// `answers`, `None` where the trace could not be read) solved again with
/// the replays of every other whose record ran the same program.
pub fn share_replays(
    profs: &[Profile],
    names: &[String],
    answers: &[Option<Vec<u32>>],
) -> Vec<Profile> {
    (0..profs.len())
        .map(|i| {
            let same: Vec<(&str, &Profile)> = (0..profs.len())
                .filter(|&j| {
                    j != i
                        && same_program(
                            (&profs[i].record, answers[i].as_deref()),
                            (&profs[j].record, answers[j].as_deref()),
                        )
                })
                .map(|j| (names[j].as_str(), &profs[j]))
                .collect();
            if same.is_empty() {
                profs[i].clone()
            } else {
                with_shared_replays(&profs[i], &same)
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rec(n_rays: u64, n_hits: u64) -> RunReport {
        RunReport {
            n_rays,
            n_hits,
            ..Default::default()
        }
    }

    #[test]
    fn replays_are_shared_by_records_that_differ_at_a_few_ties_only() {
        let ids: Vec<u32> = (0..100_000).collect();
        let r = rec(100_000, 50_000);
        assert!(same_program((&r, Some(&ids)), (&r, Some(&ids))));
        let mut tie = ids.clone();
        tie[7] = 8;
        assert!(same_program((&r, Some(&ids)), (&r, Some(&tie))));
        let mut many = ids.clone();
        for x in many.iter_mut().take(20) {
            *x += 1;
        }
        assert!(!same_program((&r, Some(&ids)), (&r, Some(&many))));
        // Another number of queries: within the tolerance, or not.
        let short: Vec<u32> = (0..99_995).collect();
        let (a, b) = (rec(99_995, 49_998), rec(99_000, 49_998));
        assert!(same_program((&r, Some(&ids)), (&a, Some(&short))));
        assert!(!same_program((&r, Some(&ids)), (&b, Some(&short))));
        assert!(!same_program((&r, Some(&ids)), (&r, None)));
    }
}
