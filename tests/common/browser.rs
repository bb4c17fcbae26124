//! Headless Chromium for the tests that open the harness's pages: WebGL through SwiftShader,
//! a fresh profile per call, no network services, and a time limit.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// /usr/bin/chromium, or None with a printed reason; with CI=true its absence fails.
pub fn chromium() -> Option<PathBuf> {
    let p = PathBuf::from("/usr/bin/chromium");
    if p.exists() {
        return Some(p);
    }
    // CI (.ci/run installs the Debian package `chromium`) must render the pages.
    if std::env::var("CI").is_ok_and(|v| v == "true" || v == "1") {
        panic!("/usr/bin/chromium is missing and CI=true requires it (apt-get install chromium)");
    }
    eprintln!("SKIPPED: /usr/bin/chromium not found; the page is not opened");
    None
}

/// What one Chromium run printed: stdout (e.g. `--dump-dom`) and stderr (its log, with the
/// page's console messages as `CONSOLE` lines).
pub struct BrowserRun {
    /// Standard output.
    pub stdout: String,
    /// Standard error.
    pub stderr: String,
}

impl BrowserRun {
    /// The page's console messages (any message counts: a clip logs nothing when all is well).
    pub fn console(&self) -> Vec<&str> {
        self.stderr
            .lines()
            .filter(|l| l.contains(":CONSOLE"))
            .collect()
    }
}

/// Opens `url` in headless Chromium with `extra` arguments (`--screenshot=...`,
/// `--dump-dom`, `--window-size=...`) and waits for it to finish (180 s at most).
pub fn open(chromium: &Path, url: &str, extra: &[String]) -> BrowserRun {
    let profile = tempfile::tempdir().unwrap();
    let out = tempfile::NamedTempFile::new().unwrap();
    let err = tempfile::NamedTempFile::new().unwrap();
    let mut child = std::process::Command::new(chromium)
        .args([
            "--headless",
            "--no-sandbox",
            "--use-angle=swiftshader",
            "--enable-unsafe-swiftshader",
            "--disable-gpu-sandbox",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--no-first-run",
            "--enable-logging=stderr",
            "--v=0",
        ])
        .arg(format!("--user-data-dir={}", profile.path().display()))
        .args(extra)
        .arg(url)
        .stdout(out.reopen().unwrap())
        .stderr(err.reopen().unwrap())
        .spawn()
        .expect("start chromium");
    let started = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if started.elapsed() > Duration::from_secs(180) {
            let _ = child.kill();
            let _ = child.wait();
            panic!("chromium did not finish within 180 s: {url}");
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    BrowserRun {
        stdout: std::fs::read_to_string(out.path()).unwrap_or_default(),
        stderr: std::fs::read_to_string(err.path()).unwrap_or_default(),
    }
}

/// A decoded screenshot: width, height, channels per pixel and the pixels.
pub struct Shot {
    /// Width, px.
    pub width: u32,
    /// Height, px.
    pub height: u32,
    /// Samples per pixel (3 RGB or 4 RGBA).
    pub channels: usize,
    /// Row-major pixels.
    pub pixels: Vec<u8>,
}

/// Reads a PNG screenshot.
pub fn read_png(path: &Path) -> Shot {
    let file = std::fs::File::open(path).expect("chromium wrote a screenshot");
    let decoder = png::Decoder::new(std::io::BufReader::new(file));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    buf.truncate(info.buffer_size());
    Shot {
        width: info.width,
        height: info.height,
        channels: info.color_type.samples(),
        pixels: buf,
    }
}

impl Shot {
    /// The pixels (x, y) for which `test` of their RGB holds.
    pub fn matching(&self, test: impl Fn(u8, u8, u8) -> bool) -> Vec<(u32, u32)> {
        let mut out = Vec::new();
        for (i, px) in self.pixels.chunks(self.channels).enumerate() {
            if test(px[0], px[1], px[2]) {
                let i = i as u32;
                out.push((i % self.width, i / self.width));
            }
        }
        out
    }

    /// How many distinct colours the first pixels hold, up to `limit`.
    pub fn colours(&self, limit: usize) -> usize {
        let mut seen = std::collections::HashSet::new();
        for px in self.pixels.chunks(self.channels) {
            seen.insert(px.to_vec());
            if seen.len() >= limit {
                break;
            }
        }
        seen.len()
    }
}
