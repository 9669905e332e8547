//! `make install` at the repository root, into a fresh temporary prefix,
//! as a C user installs any library: the files and their links, the
//! soname, the header, then an example built and run against the
//! installed copy with `pkg-config --cflags --libs rsa` and with CMake's
//! `find_package(rsa)` (shared and static), `DESTDIR` staging, and
//! `make uninstall`. Installs the debug build (`PROFILE=dev`, what this
//! `cargo test` has just built) so that no release build is needed.

#[path = "common/apt.rs"]
mod apt;
#[path = "common/cbuild.rs"]
mod cbuild;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use cbuild::{root, spd_sources, text, work_dir, C_FLAGS};

const VERSION: &str = env!("CARGO_PKG_VERSION");

fn run(cmd: &mut Command) -> Output {
    let out = cmd
        .output()
        .unwrap_or_else(|e| panic!("cannot run {cmd:?}: {e}"));
    assert!(out.status.success(), "{cmd:?} failed:\n{}", text(&out));
    out
}

fn make(args: &[String]) -> Output {
    run(Command::new("make")
        .arg("-C")
        .arg(root())
        .args(args)
        .env("CARGO", env!("CARGO"))
        .env_remove("MAKEFLAGS"))
}

fn fresh(dir: &Path) -> PathBuf {
    let _ = std::fs::remove_dir_all(dir);
    std::fs::create_dir_all(dir).unwrap();
    dir.to_path_buf()
}

fn soname(file: &Path) -> String {
    let out = run(Command::new("readelf").arg("-d").arg(file));
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .find(|l| l.contains("SONAME"))
        .unwrap_or_else(|| panic!("{} has no SONAME", file.display()))
        .to_string()
}

fn needed(file: &Path) -> Vec<String> {
    let out = run(Command::new("readelf").arg("-d").arg(file));
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter(|l| l.contains("NEEDED"))
        .map(str::to_string)
        .collect()
}

fn scene(dir: &Path) -> PathBuf {
    let p = dir.join("tetra3.nff");
    let s = rsa::spd::generate::builtin("tetra3").unwrap().unwrap();
    std::fs::write(&p, rsa::spd::nff::write(&s)).unwrap();
    p
}

#[test]
fn make_install_into_a_fresh_prefix_and_build_against_it() {
    for (tool, pkg) in [
        ("make", "make"),
        ("pkg-config", "pkg-config"),
        ("cmake", "cmake"),
        ("readelf", "binutils"),
    ] {
        if !apt::require("make_install", tool, pkg) {
            return;
        }
    }
    let base = fresh(&work_dir("install").join(format!("run-{}", std::process::id())));
    let prefix = base.join("prefix");
    make(&[
        "install".into(),
        format!("PREFIX={}", prefix.display()),
        "PROFILE=dev".into(),
    ]);

    // the files, their links, the soname
    let lib = prefix.join("lib");
    let real = lib.join(format!("librsa.so.{VERSION}"));
    assert!(real.is_file(), "{} missing", real.display());
    let link =
        |name: &str| std::fs::read_link(lib.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
    assert_eq!(
        link("librsa.so.0"),
        PathBuf::from(format!("librsa.so.{VERSION}"))
    );
    assert_eq!(link("librsa.so"), PathBuf::from("librsa.so.0"));
    assert!(soname(&real).contains("[librsa.so.0]"), "{}", soname(&real));
    assert!(lib.join("librsa.a").is_file());
    assert_eq!(
        std::fs::read(prefix.join("include/rsa.h")).unwrap(),
        std::fs::read(root().join("include/rsa.h")).unwrap()
    );
    let pc = std::fs::read_to_string(lib.join("pkgconfig/rsa.pc")).unwrap();
    assert!(pc.contains(&format!("prefix={}", prefix.display())), "{pc}");
    assert!(pc.contains(&format!("Version: {VERSION}")), "{pc}");
    for f in ["rsaConfig.cmake", "rsaConfigVersion.cmake"] {
        let text = std::fs::read_to_string(lib.join("cmake/rsa").join(f)).unwrap();
        assert!(
            !text.contains('@'),
            "{f} has an unsubstituted @VAR@:\n{text}"
        );
    }
    let nff = scene(&base);

    // pkg-config
    let pkg = |args: &[&str]| {
        let out = run(Command::new("pkg-config")
            .args(args)
            .arg("rsa")
            .env("PKG_CONFIG_PATH", lib.join("pkgconfig")));
        String::from_utf8_lossy(&out.stdout).trim().to_string()
    };
    assert_eq!(pkg(&["--modversion"]), VERSION);
    let flags = pkg(&["--cflags", "--libs"]);
    assert!(
        flags.contains(&format!("-I{}", prefix.join("include").display())),
        "{flags}"
    );
    let exe = base.join("spdtrace-pkgconfig");
    let mut cc = Command::new("cc");
    cc.args(C_FLAGS)
        .args(["-ffp-contract=off", "-pthread"])
        .arg(root().join("c-examples/spdtrace.c"))
        .args(spd_sources())
        .arg("-o")
        .arg(&exe)
        .args(flags.split_whitespace())
        .arg("-lm");
    run(&mut cc);
    assert!(needed(&exe).iter().any(|l| l.contains("[librsa.so.0]")));
    let ldd = run(Command::new("ldd").arg(&exe).env("LD_LIBRARY_PATH", &lib));
    let ldd = String::from_utf8_lossy(&ldd.stdout).into_owned();
    assert!(
        ldd.lines()
            .any(|l| l.contains("librsa.so.0 => ") && l.contains(&lib.display().to_string())),
        "spdtrace does not load the installed librsa:\n{ldd}"
    );
    let out = run(Command::new(&exe)
        .arg(&nff)
        .args(["--size", "32", "--accel", "grid"])
        .env("LD_LIBRARY_PATH", &lib)
        .env_remove("RSA_ACCEL"));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("accel        grid:") && stdout.contains("N_rays"),
        "{stdout}"
    );
    println!(
        "pkg-config: {flags}; spdtrace ran against {}",
        lib.display()
    );

    // CMake's find_package(rsa)
    let build = base.join("cmake-build");
    let conf = run(Command::new("cmake")
        .arg("-S")
        .arg(root().join("c-examples"))
        .arg("-B")
        .arg(&build)
        .arg(format!("-DCMAKE_PREFIX_PATH={}", prefix.display())));
    let conf = String::from_utf8_lossy(&conf.stdout).into_owned();
    assert!(
        conf.contains(&format!(
            "librsa {VERSION}: {}",
            prefix.join("include").display()
        )),
        "CMake did not find the installed librsa:\n{conf}"
    );
    run(Command::new("cmake").arg("--build").arg(&build).args([
        "--target",
        "spdtrace",
        "cpp_example",
        "minimal_static",
        "--",
        "-j2",
    ]));
    // the imported target carries its RUNPATH: no LD_LIBRARY_PATH
    let out = run(Command::new(build.join("spdtrace"))
        .arg(&nff)
        .args(["--size", "32"])
        .env_remove("LD_LIBRARY_PATH")
        .env_remove("RSA_ACCEL"));
    assert!(String::from_utf8_lossy(&out.stdout).contains("N_rays"));
    let out = run(Command::new(build.join("cpp_example"))
        .arg("kdtree")
        .env_remove("LD_LIBRARY_PATH"));
    assert!(String::from_utf8_lossy(&out.stdout).contains("all answers right"));
    let static_exe = build.join("minimal_static");
    assert!(
        !needed(&static_exe).iter().any(|l| l.contains("librsa")),
        "minimal_static needs librsa.so"
    );
    let out = run(Command::new(&static_exe).arg("grid"));
    assert!(String::from_utf8_lossy(&out.stdout).contains("minimal: all "));
    println!(
        "CMake: find_package(rsa) found {VERSION}; spdtrace, cpp_example and minimal_static ran"
    );

    // DESTDIR stages the files; they still name the final prefix
    let stage = base.join("stage");
    let final_prefix = "/opt/rayshoot-staging-test";
    make(&[
        "install".into(),
        format!("PREFIX={final_prefix}"),
        format!("DESTDIR={}", stage.display()),
        "PROFILE=dev".into(),
    ]);
    let staged = stage.join(&final_prefix[1..]);
    assert!(staged.join(format!("lib/librsa.so.{VERSION}")).is_file());
    let pc = std::fs::read_to_string(staged.join("lib/pkgconfig/rsa.pc")).unwrap();
    assert!(pc.contains(&format!("prefix={final_prefix}\n")), "{pc}");
    let cfg = std::fs::read_to_string(staged.join("lib/cmake/rsa/rsaConfig.cmake")).unwrap();
    assert!(
        cfg.contains(&format!("{final_prefix}/lib/librsa.so.{VERSION}"))
            && !cfg.contains(&stage.display().to_string())
    );
    assert!(
        !Path::new(final_prefix).exists(),
        "DESTDIR installed outside the stage"
    );

    // uninstall removes what install put there
    make(&["uninstall".into(), format!("PREFIX={}", prefix.display())]);
    for f in [
        "lib/librsa.so",
        "lib/librsa.so.0",
        "lib/librsa.a",
        "include/rsa.h",
        "lib/pkgconfig/rsa.pc",
    ] {
        assert!(
            std::fs::symlink_metadata(prefix.join(f)).is_err(),
            "{f} is still there after make uninstall"
        );
    }
    let _ = std::fs::remove_dir_all(&base);
}
