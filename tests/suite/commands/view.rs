//! `stickleg view`: the page in a real browser (headless Chromium, Debian's
//! `chromium` package, which the README's test command installs), its
//! independence from the network, and its refusals of bad folders.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use crate::common::pages::quotes;
use crate::common::{expect_input_error, models, scratch_dir, succeed};

/// The flags of every browser start: no sandbox (CI runs as root), no GPU,
/// nothing that reaches the network, a fresh profile each time, and no
/// reliance on a large /dev/shm (containers often have 64 MB).
const CHROMIUM_FLAGS: [&str; 10] = [
    "--disable-dev-shm-usage",
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--hide-scrollbars",
];

fn chromium() -> &'static str {
    static FOUND: OnceLock<&'static str> = OnceLock::new();
    FOUND.get_or_init(|| {
        ["chromium", "chromium-browser", "google-chrome"]
            .into_iter()
            .find(|b| {
                Command::new(b)
                    .arg("--version")
                    .output()
                    .is_ok_and(|o| o.status.success())
            })
            .expect(
                "no Chromium found: these tests drive the page in a real browser; \
                 install Debian's `chromium` package (the README's test command does)",
            )
    })
}

/// What one headless page load gave: stderr's console lines and stdout.
struct Load {
    console: Vec<String>,
    stdout: String,
}

/// Loads `url` in a fresh headless Chromium with `extra` flags.
fn load(url: &str, extra: &[&str], profile: &Path) -> Load {
    let out = Command::new(chromium())
        .args(CHROMIUM_FLAGS)
        .arg(format!("--user-data-dir={}", profile.display()))
        .args([
            "--enable-logging=stderr",
            "--v=0",
            "--window-size=1200,1200",
        ])
        .args(extra)
        .arg(url)
        .output()
        .expect("chromium runs");
    assert!(out.status.success(), "chromium failed on {url}: {out:?}");
    let stderr = String::from_utf8_lossy(&out.stderr);
    Load {
        // Chromium logs every console message and uncaught exception of the
        // page as a `CONSOLE` line; the page itself logs nothing.
        console: stderr
            .lines()
            .filter(|l| l.contains("CONSOLE"))
            .map(String::from)
            .collect(),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
    }
}

fn file_url(path: &Path, fragment: &str) -> String {
    format!(
        "file://{}{fragment}",
        path.canonicalize().unwrap().display()
    )
}

/// A screenshot of the page at `fragment`, decoded: (width, RGBA bytes).
fn screenshot(page: &Path, fragment: &str, dir: &Path, name: &str) -> (usize, Vec<u8>) {
    let png = dir.join(format!("{name}.png"));
    let shot = format!("--screenshot={}", png.display());
    let l = load(
        &file_url(page, fragment),
        &[&shot],
        &dir.join(format!("profile-{name}")),
    );
    assert!(
        l.console.is_empty(),
        "console output at {fragment}: {:?}",
        l.console
    );
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&png).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    buf.truncate(info.buffer_size());
    let rgba: Vec<u8> = match info.color_type {
        png::ColorType::Rgba => buf,
        png::ColorType::Rgb => buf
            .chunks(3)
            .flat_map(|p| [p[0], p[1], p[2], 255])
            .collect(),
        other => panic!("unexpected PNG colour type {other:?}"),
    };
    (info.width as usize, rgba)
}

/// `stickleg run` of `scenario` (under models/) into `dir`/run with `flags`,
/// and its view as `dir`/view.html: (run folder, page).
fn run_and_view(dir: &Path, scenario: &str, flags: &[&str]) -> (PathBuf, PathBuf) {
    let run = dir.join("run");
    let scenario = models().join(scenario);
    let mut args = vec!["run", scenario.to_str().unwrap()];
    args.extend_from_slice(flags);
    args.extend(["--out", run.to_str().unwrap()]);
    succeed(&args);
    let page = dir.join("view.html");
    succeed(&[
        "view",
        run.to_str().unwrap(),
        "--out",
        page.to_str().unwrap(),
    ]);
    (run, page)
}

/// A forward run of 5 s and its view, made once for all tests here.
fn forward_view() -> &'static (PathBuf, PathBuf) {
    static VIEW: OnceLock<(PathBuf, PathBuf)> = OnceLock::new();
    VIEW.get_or_init(|| {
        run_and_view(
            &scratch_dir("view-forward"),
            "forward.json",
            &["--t-end-ms", "5000"],
        )
    })
}

/// The forward run's run.json.
fn forward_record() -> serde_json::Value {
    let (run, _) = forward_view();
    serde_json::from_str(&std::fs::read_to_string(run.join("run.json")).unwrap()).unwrap()
}

/// A scratch folder holding `files` copied from the forward run's folder.
fn folder_with(name: &str, files: &[&str]) -> PathBuf {
    let (run, _) = forward_view();
    let dir = scratch_dir(name);
    for f in files {
        std::fs::copy(run.join(f), dir.join(f)).unwrap();
    }
    dir
}

/// Records a made-up folder's files in its run.json again (as `run` would
/// have, had it written them), so that the view accepts them.
fn rerecord(dir: &Path) {
    let path = dir.join("run.json");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let o = v.as_object_mut().unwrap();
    o.remove("format");
    o.remove("files");
    stickleg::output::set::write_record(dir, "run.json", v).unwrap();
}

/// The `data-*` attribute `name` of the <html> element in dumped DOM text.
fn root_attribute(dom: &str, name: &str) -> Option<String> {
    let root = &dom[dom.find("<html")?..];
    let root = &root[..root.find('>')?];
    let key = format!("{name}=\"");
    let at = root.find(&key)? + key.len();
    Some(root[at..at + root[at..].find('"')?].to_string())
}

/// The time the page's clock shows [ms], from dumped DOM text.
fn clock_ms(dom: &str) -> f64 {
    let clock = &dom[dom.find("id=\"clock\">").expect("the page has a clock")..];
    shown_ms(clock)
}

/// The time in a clock text such as `t = 4450.0 ms · forward` [ms].
fn shown_ms(text: &str) -> f64 {
    let value = text.split("t = ").nth(1).expect("the clock shows a time");
    value.split(' ').next().unwrap().parse().unwrap()
}

/// The page's DOM after a headless load of `page` at `fragment` (with
/// `extra` flags), checked: no console output, and the page says it is ready.
fn ready_dom(page: &Path, fragment: &str, extra: &[&str], dir: &Path) -> String {
    let flags: Vec<&str> = extra.iter().copied().chain(["--dump-dom"]).collect();
    let l = load(&file_url(page, fragment), &flags, &dir.join("profile-dom"));
    assert!(
        l.console.is_empty(),
        "console output at {fragment}: {:?}",
        l.console
    );
    assert_eq!(
        root_attribute(&l.stdout, "data-view").as_deref(),
        Some("ready")
    );
    assert_eq!(root_attribute(&l.stdout, "data-errors"), None);
    l.stdout
}

#[test]
fn the_harness_sees_a_page_error() {
    // The console check below is only worth something if it can fail.
    let dir = scratch_dir("view-harness");
    let page = dir.join("broken.html");
    std::fs::write(
        &page,
        "<!doctype html><html><body><script>notDefined();</script></body></html>",
    )
    .unwrap();
    let l = load(&file_url(&page, ""), &["--dump-dom"], &dir.join("profile"));
    assert!(
        l.console.iter().any(|c| c.contains("notDefined")),
        "the uncaught error was not seen: {:?}",
        l.console
    );
}

#[test]
fn the_page_loads_without_console_output_and_reports_ready() {
    let (_, page) = forward_view();
    let dom = ready_dom(page, "#t=4450", &[], &scratch_dir("view-load"));
    assert_eq!(clock_ms(&dom), 4450.0, "the clock does not show #t=4450");
    // The page names the trace it shows by the sha256 run.json records.
    let record = forward_record();
    let sha = record["files"]["trace.csv"]["sha256"].as_str().unwrap();
    assert!(
        dom.contains(&format!("<code id=\"sha\">{sha}</code>")),
        "no sha256 {sha}"
    );
}

#[test]
fn the_leg_moves_between_two_moments_and_a_moment_draws_the_same_twice() {
    let (_, page) = forward_view();
    let dir = scratch_dir("view-shots");
    let dom = ready_dom(page, "#t=4200", &[], &dir);
    let rect: Vec<usize> = root_attribute(&dom, "data-leg-rect")
        .expect("the page reports where the leg is drawn")
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    let [x, y, w, h] = rect[..] else {
        panic!("{rect:?}")
    };
    let (width, early) = screenshot(page, "#t=4200", &dir, "early");
    let (_, late) = screenshot(page, "#t=4450", &dir, "late");
    let (_, again) = screenshot(page, "#t=4450", &dir, "again");
    assert!(again == late, "two screenshots at #t=4450 differ");
    let pixel = |img: &[u8], px: usize, py: usize| {
        let i = 4 * (py * width + px);
        img[i..i + 4].to_vec()
    };
    let mut changed = 0;
    for py in y..y + h {
        for px in x..(x + w).min(width) {
            if pixel(&early, px, py) != pixel(&late, px, py) {
                changed += 1;
            }
        }
    }
    eprintln!("{changed} of {} pixels of the leg area changed", w * h);
    // At 4200 ms the foot is on the ground at the end of a stance (α near
    // 127°), at 4450 ms it is lifted and protracted (α near 29°): the femur
    // alone covers thousands of pixels.
    assert!(
        changed > 5000,
        "only {changed} pixels of the leg area changed"
    );
}

#[test]
fn the_page_names_no_network_resource() {
    let (_, page) = forward_view();
    let html = std::fs::read_to_string(page).unwrap();
    for needle in [
        "://",
        "src=",
        "href=",
        "<link",
        "@import",
        "url(",
        "fetch(",
        "XMLHttpRequest",
        "WebSocket",
        "EventSource",
        "sendBeacon",
        "import(",
        "<iframe",
        "<img",
    ] {
        assert!(!html.contains(needle), "the page contains `{needle}`");
    }
    assert!(html.len() < 400_000, "a 5 s view is {} bytes", html.len());
}

#[test]
fn a_bad_folder_exits_2_naming_what_is_missing() {
    let (run, _) = forward_view();
    let dir = scratch_dir("view-bad");
    let s = |p: &Path| p.to_str().unwrap().to_string();
    // No trace.csv.
    let partial = folder_with("view-no-trace", &["spikes.csv", "run.json"]);
    expect_input_error(&["view", &s(&partial)], &["trace.csv"]);
    assert!(!partial.join("view.html").exists(), "a page was written");
    // A trace without the angles.
    let no_angles = folder_with("view-no-angles", &["spikes.csv", "run.json"]);
    std::fs::write(
        no_angles.join("trace.csv"),
        "t_ms,k_pro,k_ret,k_lev,k_dep\n0,1,1,1,1\n1,1,1,1,1\n",
    )
    .unwrap();
    rerecord(&no_angles);
    expect_input_error(&["view", &s(&no_angles)], &["alpha_deg", "beta_deg"]);
    // A run.json that is not this stickleg's run record: read back by the
    // record's own type, the missing block is named.
    let no_model = folder_with("view-no-model", &["trace.csv", "spikes.csv", "run.json"]);
    let path = no_model.join("run.json");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    v.as_object_mut().unwrap().remove("model");
    std::fs::write(&path, v.to_string()).unwrap();
    expect_input_error(
        &["view", &s(&no_model)],
        &[
            "run.json",
            "not a run record this stickleg writes",
            "missing field `model`",
        ],
    );
    v["format"] = "stickleg-sweeps/1".into();
    std::fs::write(&path, v.to_string()).unwrap();
    expect_input_error(
        &["view", &s(&no_model)],
        &["`format` must be", "stickleg-sweeps/1"],
    );
    // Not a folder at all, and a window outside the trace.
    expect_input_error(&["view", &s(&dir.join("nowhere"))], &["no such folder"]);
    expect_input_error(
        &["view", &s(run), "--from-ms", "500", "--to-ms", "100"],
        &["--from-ms: must be before --to-ms, got 500 and 100"],
    );
    expect_input_error(
        &["view", &s(run), "--from-ms", "6000"],
        &["--from-ms", "5000"],
    );
    expect_input_error(
        &["view", &s(run), "--from-ms", "300", "--to-ms", "200"],
        &["--to-ms"],
    );
    expect_input_error(&["view", &s(run), "--step-ms", "0"], &["--step-ms"]);
    expect_input_error(
        &["view", &s(run), "--gif-fps", "30"],
        &["--gif-fps", "1/100 s"],
    );
    expect_input_error(&["view", &s(run), "--gif-speed", "-1"], &["--gif-speed"]);
}

#[test]
fn play_in_the_fragment_starts_the_animation() {
    // Headless Chromium runs animation frames in virtual time; how many it
    // runs in a budget varies, so only the direction is checked: the clock
    // moved on from the fragment's moment and stayed inside the run.
    let (_, page) = forward_view();
    let dir = scratch_dir("view-play");
    let dom = ready_dom(
        page,
        "#t=4000&play&speed=0.5",
        &["--virtual-time-budget=500"],
        &dir,
    );
    let t = clock_ms(&dom);
    assert!(
        t > 4000.0 && t <= 5000.0,
        "after play the clock shows {t} ms"
    );
}

#[test]
fn gif_has_one_frame_per_step_of_simulated_time_and_the_leg_moves() {
    let (run, _) = forward_view();
    let dir = scratch_dir("view-gif");
    let gif = dir.join("leg.gif");
    let s = |p: &Path| p.to_str().unwrap().to_string();
    // 4200–4400 ms at 0.25× and 25 frames/s: a frame every 10 ms, 21 frames.
    succeed(&[
        "view",
        &s(run),
        "--from-ms",
        "4200",
        "--to-ms",
        "4400",
        "--out",
        &s(&dir.join("v.html")),
        "--gif",
        &s(&gif),
    ]);
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::RGBA);
    let mut decoder = options
        .read_info(std::fs::File::open(&gif).unwrap())
        .unwrap();
    assert_eq!((decoder.width(), decoder.height()), (1160, 370));
    let mut frames = Vec::new();
    while let Some(frame) = decoder.read_next_frame().unwrap() {
        assert_eq!(frame.delay, 4, "25 frames/s is 4/100 s per frame");
        frames.push(frame.buffer.to_vec());
    }
    assert_eq!(frames.len(), 21);
    assert!(
        frames[0] != frames[20],
        "the first and last frame are the same"
    );
    // Too many frames for a GIF: refused before anything is written.
    let long = dir.join("long.gif");
    // (5000 ms at 0.1× and 25 frames/s: 1250 frames.)
    expect_input_error(
        &["view", &s(run), "--gif", &s(&long), "--gif-speed", "0.1"],
        &["--gif", "1250 frames"],
    );
    assert!(!long.exists());
}

#[test]
fn the_trace_is_resampled_exactly_where_it_is_linear() {
    // A made-up run folder whose angles are linear in time, sampled every
    // 0.5 ms: the view's grid (0.3 ms here) must give the line back to the
    // page's resolution (0.01 deg).
    let dir = folder_with("view-linear", &["spikes.csv", "run.json"]);
    let mut trace = String::from("t_ms,alpha_deg,beta_deg,k_pro,k_ret,k_lev,k_dep\n");
    for i in 0..=200 {
        let t = 0.5 * i as f64;
        trace.push_str(&format!(
            "{t},{},{},25,429,900,800\n",
            30.0 + 0.9 * t,
            60.0 - 0.25 * t
        ));
    }
    std::fs::write(dir.join("trace.csv"), trace).unwrap();
    rerecord(&dir);
    let window = stickleg::output::view::Window {
        from_ms: Some(10.0),
        to_ms: Some(90.0),
        step_ms: 0.3,
    };
    let data = stickleg::session::view::read(&dir, window).unwrap();
    assert_eq!(data.t0_ms, 10.0);
    assert_eq!(data.samples, 267, "10 to 90 ms every 0.3 ms");
    let alpha = data.values("alpha_deg").unwrap();
    let beta = data.values("beta_deg").unwrap();
    for (i, (a, b)) in alpha.iter().zip(&beta).enumerate() {
        let t = 10.0 + 0.3 * i as f64;
        assert!(
            (a - (30.0 + 0.9 * t)).abs() <= 0.005 + 1e-9,
            "alpha at {t} ms: {a}"
        );
        assert!(
            (b - (60.0 - 0.25 * t)).abs() <= 0.005 + 1e-9,
            "beta at {t} ms: {b}"
        );
    }
    assert!(
        data.values("C1.V").is_none(),
        "an absent optional column is left out"
    );
}

#[test]
fn text_from_run_json_cannot_break_the_page() {
    // A scenario name and description that would end the data block, open
    // a script or be taken for a placeholder, if they were pasted in raw.
    let dir = folder_with("view-escape", &["trace.csv", "spikes.csv"]);
    let mut record = forward_record();
    let hostile = "</script><script>console.log('injected')</script> {{data}} <!-- & \"";
    record["scenario"]["file"]["name"] = hostile.into();
    record["scenario"]["file"]["description"] = hostile.into();
    std::fs::write(dir.join("run.json"), record.to_string()).unwrap();
    let page = dir.join("view.html");
    succeed(&["view", dir.to_str().unwrap()]);
    ready_dom(&page, "#t=100", &[], &dir);
}

/// A headless Chromium with one page, driven over the DevTools protocol:
/// key presses and script evaluation, as a user's browser would get them.
struct DevTools {
    child: std::process::Child,
    socket: tungstenite::WebSocket<tungstenite::stream::MaybeTlsStream<std::net::TcpStream>>,
    session: Option<String>,
    next_id: u64,
}

impl DevTools {
    fn open(url: &str, profile: &Path) -> DevTools {
        use std::io::BufRead;
        let mut child = Command::new(chromium())
            .args(CHROMIUM_FLAGS)
            .arg(format!("--user-data-dir={}", profile.display()))
            .args([
                "--remote-debugging-port=0",
                "--window-size=1200,1200",
                "about:blank",
            ])
            .stderr(std::process::Stdio::piped())
            .spawn()
            .expect("chromium starts");
        let mut stderr = std::io::BufReader::new(child.stderr.take().unwrap());
        let mut line = String::new();
        let ws = loop {
            line.clear();
            assert!(
                stderr.read_line(&mut line).unwrap() > 0,
                "chromium gave no DevTools address"
            );
            if let Some((_, url)) = line.split_once("DevTools listening on ") {
                break url.trim().to_string();
            }
        };
        // Keep draining stderr, or Chromium blocks once the pipe is full.
        std::thread::spawn(move || for _ in stderr.lines() {});
        let (socket, _) = tungstenite::connect(ws.as_str()).expect("DevTools connection");
        let mut d = DevTools {
            child,
            socket,
            session: None,
            next_id: 0,
        };
        let target = d.call("Target.createTarget", serde_json::json!({ "url": url }));
        let attach = serde_json::json!({ "targetId": target["targetId"], "flatten": true });
        let session = d.call("Target.attachToTarget", attach)["sessionId"].clone();
        d.session = Some(session.as_str().unwrap().to_string());
        d.until("the page to be ready", |d| {
            d.eval("document.documentElement.dataset.view") == "ready"
        });
        d
    }

    fn call(&mut self, method: &str, params: serde_json::Value) -> serde_json::Value {
        self.next_id += 1;
        let mut message =
            serde_json::json!({ "id": self.next_id, "method": method, "params": params });
        if let Some(s) = &self.session {
            message["sessionId"] = s.clone().into();
        }
        self.socket.send(message.to_string().into()).unwrap();
        loop {
            let text = self.socket.read().unwrap().into_text().unwrap();
            let reply: serde_json::Value = serde_json::from_str(&text).unwrap();
            if reply["id"] == self.next_id {
                assert!(reply.get("error").is_none(), "{method}: {reply}");
                return reply["result"].clone();
            }
        }
    }

    fn eval(&mut self, expression: &str) -> serde_json::Value {
        let params = serde_json::json!({ "expression": expression, "returnByValue": true });
        self.call("Runtime.evaluate", params)["result"]["value"].clone()
    }

    /// Presses and releases `key` (a DOM key name) with its key code.
    fn key(&mut self, key: &str, code: u32, shift: bool) {
        for kind in ["keyDown", "keyUp"] {
            let text = if key == " " && kind == "keyDown" {
                " "
            } else {
                ""
            };
            let event = serde_json::json!({
                "type": kind, "key": key, "windowsVirtualKeyCode": code,
                "modifiers": if shift { 8 } else { 0 }, "text": text,
            });
            self.call("Input.dispatchKeyEvent", event);
        }
    }

    /// (the clock's time [ms], the address's fragment).
    fn clock(&mut self) -> (f64, String) {
        let text = self.eval("document.getElementById('clock').textContent");
        let hash = self.eval("location.hash");
        (
            shown_ms(text.as_str().unwrap()),
            hash.as_str().unwrap().into(),
        )
    }

    /// Waits for `done`; after 120 s the test stops as hung (a guard
    /// against a page that never gets there, generous enough for a
    /// loaded machine: no verdict on speed).
    fn until(&mut self, what: &str, mut done: impl FnMut(&mut DevTools) -> bool) {
        let start = std::time::Instant::now();
        while !done(self) {
            assert!(start.elapsed().as_secs() < 120, "waited 120 s for {what}");
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
    }
}

impl Drop for DevTools {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

#[test]
fn keys_scrub_bar_and_address_move_the_clock() {
    let (_, page) = forward_view();
    let dir = scratch_dir("view-keys");
    let mut b = DevTools::open(&file_url(page, "#t=4450"), &dir.join("profile"));
    assert_eq!(b.clock(), (4450.0, "#t=4450".into()));
    let steps: [(&str, u32, bool, f64); 5] = [
        ("ArrowRight", 39, false, 4460.0),
        ("ArrowRight", 39, true, 4560.0),
        ("ArrowLeft", 37, false, 4550.0),
        ("Home", 36, false, 0.0),
        ("End", 35, false, 5000.0),
    ];
    for (key, code, shift, want) in steps {
        b.key(key, code, shift);
        assert_eq!(b.clock(), (want, format!("#t={want:.1}")), "after {key}");
    }
    // Another time typed into the address.
    b.eval("location.hash = '#t=1234.5'");
    b.until("the clock to follow the address", |b| b.clock().0 == 1234.5);
    // The scrub bar.
    b.eval("const s = document.getElementById('scrub'); s.value = '3000'; s.dispatchEvent(new Event('input')); s.dispatchEvent(new Event('change'));");
    assert_eq!(b.clock(), (3000.0, "#t=3000.0".into()));
    // Space plays, space pauses; the address then holds the paused time.
    b.key(" ", 32, false);
    assert_eq!(
        b.eval("document.getElementById('play').textContent"),
        "pause"
    );
    b.until("the clock to move", |b| b.clock().0 > 3050.0);
    b.key(" ", 32, false);
    assert_eq!(
        b.eval("document.getElementById('play').textContent"),
        "play"
    );
    let (t, hash) = b.clock();
    assert_eq!(hash, format!("#t={t:.1}"));
    assert!(b.eval("document.documentElement.dataset.errors").is_null());
}

/// docs/view.md's sizes: a 14 s run's page at the default grid and at
/// `--step-ms 0.5`, and the GIF of one step (4000–5000 ms).
#[test]
fn the_sizes_docs_view_md_quotes() {
    let dir = scratch_dir("view-sizes");
    let s = |p: &Path| p.to_str().unwrap().to_string();
    let run = dir.join("run");
    succeed(&["run", &s(&models().join("forward.json")), "--out", &s(&run)]);
    let size = |p: &Path| std::fs::metadata(p).unwrap().len() as f64;
    let page = |name: &str, extra: &[&str]| {
        let out = dir.join(name);
        succeed(&[&["view", &s(&run), "--out", &s(&out)][..], extra].concat());
        size(&out)
    };
    let (default, fine) = (page("a.html", &[]), page("b.html", &["--step-ms", "0.5"]));
    quotes(
        "docs/view.md",
        &format!(
            "A 14 s run's page is {:.0} kB ({:.0} kB at `--step-ms 0.5`",
            default / 1e3,
            fine / 1e3
        ),
    );
    let gif = dir.join("step.gif");
    let window = ["--from-ms", "4000", "--to-ms", "5000", "--gif", &s(&gif)];
    page("c.html", &window);
    let decoder = gif::DecodeOptions::new()
        .read_info(std::fs::File::open(&gif).unwrap())
        .unwrap();
    let (width, height) = (decoder.width(), decoder.height());
    let frames = decoder.into_iter().count();
    quotes(
        "docs/view.md",
        &format!(
            "{frames} frames of {width} × {height} px) is {:.1} MB",
            size(&gif) / 1e6
        ),
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The three-joint leg's page: a raster row for each of its further
/// motoneurons, a row of γ, and the side view's knee at the trace's γ.
#[test]
fn the_fti_leg_s_page_draws_its_third_joint() {
    let dir = scratch_dir("view-fti");
    let flags = ["--t-end-ms", "1500", "--no-metrics"];
    let (run, page) = run_and_view(&dir, "extensions/fti_forward.json", &flags);
    // γ at each output step, read once.
    let mut trace = stickleg::output::table::TraceReader::open(&run.join("trace.csv")).unwrap();
    let gamma = trace.header.iter().position(|c| c == "gamma_deg").unwrap();
    let (mut samples, mut row) = (Vec::new(), Vec::new());
    while trace.next_row(&mut row).unwrap() {
        samples.push((row[0], row[gamma]));
    }
    let gamma_at = |t: f64| samples.iter().find(|s| s.0 == t).unwrap().1;
    let mut knees = Vec::new();
    for t in [1200.0, 1400.0] {
        let dom = ready_dom(&page, &format!("#t={t}"), &[], &dir);
        let rows = root_attribute(&dom, "data-rows").unwrap();
        let rows: Vec<&str> = rows.split(',').collect();
        for key in ["MN_dep", "MN_flx", "MN_ext", "beta", "gamma_deg"] {
            assert!(rows.contains(&key), "no row {key}: {rows:?}");
        }
        let knee: f64 = root_attribute(&dom, "data-knee").unwrap().parse().unwrap();
        assert!(
            (knee - gamma_at(t)).abs() < 0.01,
            "knee {knee} deg at {t} ms, γ {}",
            gamma_at(t)
        );
        knees.push(knee);
    }
    // Mid-stance and mid-swing: the knee moved by tens of degrees.
    assert!((knees[0] - knees[1]).abs() > 20.0, "{knees:?}");
    // The paper's leg has no such rows, and its knee stays at 85°.
    let (_, paper) = forward_view();
    let dom = ready_dom(paper, "#t=4200", &[], &dir);
    assert!(!root_attribute(&dom, "data-rows")
        .unwrap()
        .contains("MN_flx"));
    assert_eq!(root_attribute(&dom, "data-knee").as_deref(), Some("85.00"));
}

/// A run record whose model lacks the paper's two joints is refused by
/// name, not drawn (the view reads α's and β's geometry from them); one of
/// the first model format reads as before.
#[test]
fn a_record_without_the_paper_s_joints_is_refused_and_an_old_one_is_read() {
    let whole = || stickleg::output::view::Window {
        from_ms: None,
        to_ms: None,
        step_ms: 2.0,
    };
    let dir = folder_with("view-no-joints", &["trace.csv", "spikes.csv", "run.json"]);
    let path = dir.join("run.json");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    v["model"]["file"]["joints"] = serde_json::json!([]);
    std::fs::write(&path, v.to_string()).unwrap();
    rerecord(&dir);
    let e = stickleg::session::view::read(&dir, whole())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("`model.file.joints`") && e.contains("got 0 entries"),
        "{e}"
    );
    // The record as a stickleg before the second format wrote it.
    let old: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string("tests/fixtures/leg_model1.json").unwrap())
            .unwrap();
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    v["model"]["file"] = old;
    std::fs::write(&path, v.to_string()).unwrap();
    rerecord(&dir);
    let data = stickleg::session::view::read(&dir, whole()).unwrap();
    assert!(data.samples > 100);
}

/// A body's page: the legs drawn from above along the body axis and each
/// leg's rasters and α, from the names that carry the leg; it loads without
/// console output, names a row per leg's motoneuron, moves between two
/// moments, and the footfall diagram is written beside it.
#[test]
fn a_body_s_page_draws_every_leg_and_its_rasters() {
    let dir = scratch_dir("view-body");
    let (run, page) = run_and_view(
        &dir,
        "../tests/fixtures/bodies/three_weak_pathways_forward.json",
        &["--t-end-ms", "1500"],
    );
    assert!(run.join("footfall.svg").is_file() && run.join("footfall.png").is_file());
    let dom = ready_dom(&page, "#t=600", &[], &dir);
    let rows = root_attribute(&dom, "data-rows").expect("the page lists its rows");
    for leg in ["front", "middle", "hind"] {
        for key in [
            format!("{leg}.MN_pro"),
            format!("{leg}.MN_dep"),
            format!("{leg}.alpha"),
        ] {
            assert!(rows.split(',').any(|r| r == key), "{key} in {rows}");
        }
    }
    let rect: Vec<usize> = root_attribute(&dom, "data-leg-rect")
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    let (width, early) = screenshot(&page, "#t=600", &dir, "early");
    let (_, late) = screenshot(&page, "#t=800", &dir, "late");
    let [x, y, w, h] = rect[..] else {
        panic!("{rect:?}")
    };
    let changed = (y..y + h)
        .flat_map(|py| (x..(x + w).min(width)).map(move |px| 4 * (py * width + px)))
        .filter(|&i| early[i..i + 4] != late[i..i + 4])
        .count();
    assert!(
        changed > 2000,
        "only {changed} pixels of the legs' area changed"
    );
    // The GIF draws one leg: refused for a body, naming why.
    expect_input_error(
        &[
            "view",
            run.to_str().unwrap(),
            "--gif",
            dir.join("v.gif").to_str().unwrap(),
        ],
        &["the GIF draws one leg"],
    );
}
