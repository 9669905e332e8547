//! Running out of memory is an error, not an abort (API.md, "Scenes"): a
//! C program lowers its own address-space limit (`setrlimit(RLIMIT_AS)`)
//! to a little above what it uses, then adds two million triangles and
//! builds accels; every call that cannot allocate returns
//! `RSA_ERR_NO_MEMORY`, changes nothing, and the same call succeeds once
//! the limit is lifted.

#[path = "common/cbuild.rs"]
mod cbuild;

use std::path::PathBuf;
use std::sync::OnceLock;

const PROGRAM: &str = r#"
#include <rsa.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <math.h>
#include <sys/resource.h>
#include <unistd.h>

/* The address space in use now, in bytes. */
static size_t vsize(void) {
    unsigned long pages = 0;
    FILE *f = fopen("/proc/self/statm", "r");
    if (!f || fscanf(f, "%lu", &pages) != 1) {
        perror("/proc/self/statm");
        exit(2);
    }
    fclose(f);
    return (size_t)pages * (size_t)sysconf(_SC_PAGESIZE);
}

/* Allow `mb` more megabytes than are in use now (0: no limit). */
static void limit(size_t mb) {
    struct rlimit rl;
    getrlimit(RLIMIT_AS, &rl);
    rl.rlim_cur = mb ? (rlim_t)(vsize() + mb * 1024 * 1024) : rl.rlim_max;
    if (setrlimit(RLIMIT_AS, &rl) != 0) {
        perror("setrlimit");
        exit(2);
    }
}

static const char *name(rsa_status s) {
    return s == RSA_OK ? "ok" : s == RSA_ERR_NO_MEMORY ? "no-memory" : "other";
}

int main(int argc, char **argv) {
    if (argc != 5) {
        fprintf(stderr, "usage: %s TRIANGLES ADD_MB BUILD_MB ACCEL\n", argv[0]);
        return 2;
    }
    size_t n = strtoul(argv[1], NULL, 10);
    size_t add_mb = strtoul(argv[2], NULL, 10), build_mb = strtoul(argv[3], NULL, 10);
    const char *accel = argv[4];
    /* A strip of n triangles in z = 0, 1 wide. */
    size_t nv = n + 2;
    float *xyz = malloc(nv * 3 * sizeof(float));
    uint32_t *idx = malloc(n * 3 * sizeof(uint32_t));
    if (!xyz || !idx) {
        return 2;
    }
    for (size_t i = 0; i < nv; i++) {
        xyz[3 * i] = (float)(i / 2) * 1e-3f;
        xyz[3 * i + 1] = (float)(i % 2);
        xyz[3 * i + 2] = 0.0f;
    }
    for (size_t t = 0; t < n; t++) {
        idx[3 * t] = (uint32_t)t;
        idx[3 * t + 1] = (uint32_t)t + 1;
        idx[3 * t + 2] = (uint32_t)t + 2;
    }
    rsa_scene *scene = rsa_scene_new();

    limit(add_mb);
    rsa_status s = rsa_scene_add_triangles(scene, xyz, nv, idx, n, NULL);
    limit(0);
    printf("add %s %zu: %s\n", name(s), rsa_scene_size(scene), s ? rsa_last_error() : "");
    if (s != RSA_OK) {
        s = rsa_scene_add_triangles(scene, xyz, nv, idx, n, NULL);
        printf("add again %s %zu\n", name(s), rsa_scene_size(scene));
    }

    rsa_accel *a = NULL;
    limit(build_mb);
    s = rsa_build(scene, accel, &a);
    limit(0);
    printf("build %s %s: %s\n", accel, name(s), s ? rsa_last_error() : "");
    if (s != RSA_OK) {
        s = rsa_build(scene, accel, &a);
        printf("build again %s\n", name(s));
    }
    if (s == RSA_OK) {
        rsa_ray ray = {{0.5f, 0.5f, 1.0f}, 0.0f, {0.0f, 0.0f, -1.0f}, INFINITY};
        rsa_hit hit;
        bool h = rsa_shoot(a, &ray, &hit);
        printf("shoot %s %g\n", h ? "hit" : "miss", hit.t);
    }
    rsa_free(a);
    rsa_scene_free(scene);
    free(xyz);
    free(idx);
    printf("done\n");
    return 0;
}
"#;

fn program() -> &'static PathBuf {
    static EXE: OnceLock<PathBuf> = OnceLock::new();
    EXE.get_or_init(|| {
        let dir = cbuild::work_dir("no_memory");
        let src = dir.join("oom.c");
        std::fs::write(&src, PROGRAM).unwrap();
        let exe = dir.join(format!("oom-{}", std::process::id()));
        let mut flags = cbuild::C_FLAGS.to_vec();
        // POSIX (sysconf, setrlimit) beside C99.
        flags.push("-D_POSIX_C_SOURCE=200809L");
        cbuild::compile("cc", &flags, &[src], &exe, &["-lrsa", "-lm"]);
        exe
    })
}

/// Runs the program; its output, after checking that it ran to its end.
fn run(triangles: u32, add_mb: u32, build_mb: u32, accel: &str) -> String {
    let out = cbuild::command(program())
        .args([
            triangles.to_string(),
            add_mb.to_string(),
            build_mb.to_string(),
            accel.to_string(),
        ])
        .output()
        .unwrap();
    let text = cbuild::text(&out);
    assert!(
        out.status.success() && text.contains("done"),
        "{accel} under a limit: the program did not run to its end ({}):\n{text}",
        out.status
    );
    text
}

const TRIANGLES: u32 = 2_000_000;

/// Under limits that fail at different allocations, from the first on:
/// each call either succeeds or says no memory, and after a refusal the
/// scene is as it was.
#[test]
fn adding_triangles_without_the_memory_returns_no_memory() {
    for mb in [8, 48, 96, 160] {
        let text = run(TRIANGLES, mb, 0, "bvh");
        if mb == 8 {
            assert!(text.contains("add no-memory 0: "), "{text}");
        }
        if text.contains("add no-memory") {
            assert!(
                text.contains("add no-memory 0: rsa_scene_add_triangles: cannot allocate"),
                "{text}"
            );
            assert!(text.contains("add again ok 2000000"), "{text}");
        } else {
            assert!(text.contains("add ok 2000000"), "{text}");
        }
        assert!(text.contains("build bvh ok"), "{text}");
        assert!(text.contains("shoot hit 1"), "{text}");
    }
}

/// Builds `accel` under limits that fail at different allocations (the
/// accel's copy of the primitives first, then the structure's own): each
/// build succeeds or says no memory, and a refused one succeeds once the
/// limit is lifted.
fn build_under_limits(accel: &str) {
    let mut refused = 0;
    for mb in [8, 96, 256, 600] {
        let text = run(TRIANGLES, 0, mb, accel);
        assert!(text.contains("add ok 2000000"), "{text}");
        if text.contains(&format!("build {accel} no-memory")) {
            assert!(
                text.contains(&format!("build {accel} no-memory: rsa_build: ")),
                "{text}"
            );
            assert!(text.contains("build again ok"), "{text}");
            refused += 1;
        } else {
            assert!(
                text.contains(&format!("build {accel} ok")),
                "{accel} under {mb} MB more:\n{text}"
            );
        }
        assert!(text.contains("shoot hit 1"), "{text}");
        eprintln!(
            "{accel}, {mb} MB more: {}",
            text.lines().find(|l| l.starts_with("build ")).unwrap_or("")
        );
    }
    assert!(refused > 0, "{accel}: never out of memory");
}

#[test]
fn building_a_bvh_without_the_memory_returns_no_memory() {
    build_under_limits("bvh");
    build_under_limits("bvh:width=4,threads=1");
}

#[test]
fn building_a_kdtree_without_the_memory_returns_no_memory() {
    build_under_limits("kdtree");
}

#[test]
fn building_a_grid_without_the_memory_returns_no_memory() {
    build_under_limits("grid");
}

/// A build's thread pool whose threads the system cannot start (their
/// stacks do not fit under the limit) is no memory too, the message
/// naming the pool, and the same build succeeds once the limit is lifted.
#[test]
fn a_thread_pool_that_cannot_start_is_no_memory() {
    for accel in ["bvh:threads=256", "kdtree:threads=256"] {
        let text = run(4000, 0, 64, accel);
        assert!(
            text.contains(&format!("build {accel} no-memory: rsa_build: ")),
            "{text}"
        );
        assert!(
            text.contains("cannot start a thread pool of 256 build threads"),
            "{text}"
        );
        assert!(text.contains("build again ok"), "{text}");
        assert!(text.contains("shoot hit 1"), "{text}");
    }
}
