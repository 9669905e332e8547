//! `rayshoot compare --format html` opened in a real browser (Debian's
//! headless Chromium): the page logs nothing to the console (its
//! Content-Security-Policy forbids every script and every load, so an
//! injected script or a reference to the network would be logged as a
//! violation; the same detection is first shown to catch both on a page
//! that has them), each chart is drawn with its bars, and a screenshot
//! shows the RSAs' colours. The inputs carry a CPU name and a file name
//! that are markup, to be shown as text.
//!
//! Needs `chromium`: installed with `apt-get install -y` when missing and
//! root, else the test prints `SKIPPED:` (and fails in CI).

#[path = "common/apt.rs"]
mod apt;
#[path = "common/small_table.rs"]
mod small_table;

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use rsa::compare::charts;
use rsa::compare::MEASURES;
use serde_json::Value;

fn rayshoot() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rayshoot"))
}

fn work() -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("compare_html");
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn ok(out: Output) -> Output {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// The table of three RSAs on three scenes, at the smallest settings.
fn table() -> PathBuf {
    small_table::run(&work(), "a")
}

/// A CPU name that runs a script if the page does not escape it.
const HOSTILE_CPU: &str = "<script>console.error(\"injected\")</script> & \"CPU\"";

/// Chromium, headless, on `page`, with `args`: its standard output and
/// error (through files, which never fill up as a pipe would). Gives up
/// after two minutes.
fn chromium(page: &Path, args: &[&str]) -> (String, String) {
    let profile = tempfile::tempdir_in(work()).unwrap();
    let out = profile.path().join("stdout");
    let err = profile.path().join("stderr");
    let mut child = Command::new("chromium")
        .args([
            "--headless=new",
            "--no-sandbox",
            "--disable-gpu",
            "--no-first-run",
            "--hide-scrollbars",
            "--enable-logging=stderr",
            "--v=0",
        ])
        .arg(format!("--user-data-dir={}", profile.path().display()))
        .args(args)
        .arg(page)
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&out).unwrap())
        .stderr(std::fs::File::create(&err).unwrap())
        .spawn()
        .unwrap();
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if start.elapsed() > Duration::from_secs(120) {
            let _ = child.kill();
            panic!("chromium on {} took over two minutes", page.display());
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let read = |p: &Path| String::from_utf8_lossy(&std::fs::read(p).unwrap()).into_owned();
    let (out, err) = (read(&out), read(&err));
    assert!(status.success(), "chromium: {status}: {err}");
    (out, err)
}

/// The console messages in Chromium's log: its lines `...:CONSOLE...] "message"`.
fn console(stderr: &str) -> Vec<&str> {
    stderr.lines().filter(|l| l.contains(":CONSOLE")).collect()
}

/// The pixels of a PNG as RGB.
fn pixels(png_file: &Path) -> Vec<[u8; 3]> {
    let file = std::io::BufReader::new(std::fs::File::open(png_file).unwrap());
    let mut reader = png::Decoder::new(file).read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    let step = match info.color_type {
        png::ColorType::Rgb => 3,
        png::ColorType::Rgba => 4,
        other => panic!("a screenshot in {other:?}"),
    };
    buf[..info.buffer_size()]
        .chunks_exact(step)
        .map(|p| [p[0], p[1], p[2]])
        .collect()
}

#[test]
fn the_html_report_opens_in_a_browser_without_errors_and_draws_its_charts() {
    let test = "compare_html";
    if !apt::require(test, "chromium", "chromium") {
        return;
    }
    let start = Instant::now();

    // The detection: a page with the report's policy, an inline script and
    // an image from the network is logged twice.
    let probe = work().join("probe.html");
    std::fs::write(
        &probe,
        format!(
            "<!DOCTYPE html><html><head><meta charset=\"utf-8\"><meta http-equiv=\"Content-Security-Policy\" content=\"{}\"><title>probe</title></head><body><script>console.error(\"probe\")</script><img src=\"http://example.invalid/x.png\" alt=\"\"></body></html>",
            rsa::compare::html::CSP
        ),
    )
    .unwrap();
    let (_, err) = chromium(&probe, &["--dump-dom"]);
    let logged = console(&err);
    assert_eq!(logged.len(), 2, "the probe's script and image: {err}");

    // Two inputs: the table, and a copy from "another CPU" named in markup
    // under a file name in markup, one entry short.
    let a = table();
    let mut doc: Value = serde_json::from_str(&std::fs::read_to_string(&a).unwrap()).unwrap();
    doc["conditions"]["cpu_model"] = HOSTILE_CPU.into();
    doc["rows"]
        .as_array_mut()
        .unwrap()
        .retain(|r| !(r["scene"] == "tetra6" && r["accel"] == "grid"));
    let b = work().join("b <i>&amp;.json");
    std::fs::write(&b, serde_json::to_string(&doc).unwrap()).unwrap();
    let page = work().join("report.html");
    ok(rayshoot()
        .arg("compare")
        .args([&a, &b])
        .args(["--baseline", "kdtree#1", "--format", "html", "-o"])
        .arg(&page)
        .output()
        .unwrap());
    let html = std::fs::read_to_string(&page).unwrap();

    // Self-contained: no script, nothing to load; the only address is the
    // SVG namespace.
    assert!(
        !html.contains("<script") && !html.contains("<i>"),
        "markup from an input"
    );
    assert!(html.contains(
        "&lt;script&gt;console.error(&quot;injected&quot;)&lt;/script&gt; &amp; &quot;CPU&quot;"
    ));
    assert!(html.contains("b &lt;i&gt;&amp;amp;.json"));
    for attr in ["src=", "href=", "url(", "@import"] {
        assert!(!html.contains(attr), "{attr} in the page");
    }
    assert_eq!(
        html.matches("http://").count() + html.matches("https://").count(),
        html.matches("xmlns=\"http://www.w3.org/2000/svg\"").count()
    );
    // What the Markdown says of the inputs, said here too.
    assert!(
        html.contains("<code>grid#2</code> on tetra6"),
        "the missing entry"
    );
    assert!(
        html.contains("withheld: HW (cpu_model)"),
        "the withheld ratios"
    );

    let (dom, err) = chromium(&page, &["--dump-dom"]);
    assert!(console(&err).is_empty(), "console: {:#?}", console(&err));
    assert!(dom.contains("</html>") && !dom.contains("<script"), "{dom}");
    assert!(
        dom.contains("&lt;script&gt;console.error"),
        "the CPU, as text"
    );
    // A chart per measure, each with its bars beside the background and
    // the legend's swatches (one per RSA of either input).
    let series = 6;
    let figures: Vec<&str> = dom.split("<figure id=\"chart-").skip(1).collect();
    let keys: Vec<&str> = figures
        .iter()
        .map(|f| f.split('"').next().unwrap())
        .collect();
    let all: Vec<&str> = MEASURES.iter().map(|m| m.key).collect();
    assert_eq!(keys, all);
    for (key, f) in keys.iter().zip(&figures) {
        let svg = &f[..f.find("</svg>").expect("an inline SVG")];
        let rects = svg.matches("<rect").count();
        assert!(rects > 1 + series, "{key}: {rects} rectangles: {svg}");
    }
    // Tables: the geometric means and the statistics, three scenes, the
    // RSAs of both inputs against themselves, the conditions.
    assert_eq!(dom.matches("<table").count(), 2 + 3 + 1 + 1);
    assert!(dom.contains("The same RSA in two inputs"), "{dom}");
    assert_eq!(dom.matches("vs baseline").count(), 3, "a row per scene");

    let shot = work().join("report.png");
    let (_, err) = chromium(
        &page,
        &[
            &format!("--screenshot={}", shot.display()),
            "--window-size=1200,2000",
        ],
    );
    assert!(console(&err).is_empty(), "console: {:#?}", console(&err));
    let px = pixels(&shot);
    assert_eq!(px.len(), 1200 * 2000, "the window's size");
    let ink = px.iter().filter(|p| p.iter().any(|c| *c < 200)).count();
    assert!(
        ink * 100 > px.len(),
        "{ink} of {} pixels not near white",
        px.len()
    );
    for i in 0..3 {
        let c = charts::colour(i);
        let near = |p: &&[u8; 3]| {
            [c.0, c.1, c.2]
                .iter()
                .zip(p.iter())
                .all(|(a, b)| a.abs_diff(*b) <= 3)
        };
        let n = px.iter().filter(near).count();
        assert!(
            n > 200,
            "the colour of series {i} in {n} pixels of the screenshot"
        );
    }
    eprintln!(
        "{test}: the browser's checks took {:.1} s",
        start.elapsed().as_secs_f64()
    );
}
