//! The book (`docs/`, mdBook with KaTeX rendered at build time): it builds without a warning, every
//! internal link, anchor and image of the built HTML resolves, every command shown in it runs, and
//! headless Chromium renders its mathematics with the self-hosted KaTeX fonts.
//!
//! The tools: `mdbook` and `mdbook-katex` from `$TETHER_BOOK_TOOLS/bin` (default `target/book-tools/bin`,
//! where `docs/tools.sh` installs the pinned versions) or the PATH; `chromium` from `$TETHER_CHROMIUM` or
//! the PATH. Where one is missing the test prints why and passes, unless `TETHER_BOOK_REQUIRED=1` (set
//! by `docs/ci.sh`, which installs them), where it fails; `TETHER_BOOK_DEFERRED=1` (set by `.ci/run` for
//! its `cargo test --release`, which precedes `docs/ci.sh`) skips them there so they run once. The
//! commands marked `# [slow: ...]` are listed by `book_commands_run` and run by the ignored
//! `book_slow_commands` (those that need a cluster, GNU parallel or PyPI are only listed).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn required() -> bool {
    std::env::var("TETHER_BOOK_REQUIRED").is_ok_and(|v| v == "1")
}

/// Skip (print the reason and return None) or, where the tools are required, fail.
fn missing<T>(why: String) -> Option<T> {
    if required() {
        panic!("TETHER_BOOK_REQUIRED=1 but {why}");
    }
    eprintln!("skipped: {why}");
    None
}

/// The folder holding mdbook and mdbook-katex, or None (skipped).
fn tools() -> Option<PathBuf> {
    if !required() && std::env::var("TETHER_BOOK_DEFERRED").is_ok_and(|v| v == "1") {
        eprintln!("skipped: TETHER_BOOK_DEFERRED=1 (.ci/run runs the book's tests in docs/ci.sh)");
        return None;
    }
    let cached = std::env::var_os("TETHER_BOOK_TOOLS")
        .map(PathBuf::from)
        .unwrap_or_else(|| repo().join("target/book-tools"))
        .join("bin");
    if cached.join("mdbook").is_file() && cached.join("mdbook-katex").is_file() {
        return Some(cached);
    }
    for dir in std::env::split_paths(&std::env::var_os("PATH").unwrap_or_default()) {
        if dir.join("mdbook").is_file() && dir.join("mdbook-katex").is_file() {
            return Some(dir);
        }
    }
    missing(format!(
        "mdbook and mdbook-katex are neither in {} nor on the PATH (docs/tools.sh installs them)",
        cached.display()
    ))
}

/// The built book: (the HTML folder, mdbook's stderr), built once per test process into a folder of
/// this process (the tests run in parallel; `docs/book/` is the user's).
fn built() -> Option<&'static (PathBuf, String)> {
    static BOOK: OnceLock<Option<(PathBuf, String)>> = OnceLock::new();
    BOOK.get_or_init(|| {
        let bin = tools()?;
        let dest = repo().join(format!("target/book-test-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dest);
        let path = std::env::join_paths(std::iter::once(bin.clone()).chain(std::env::split_paths(
            &std::env::var_os("PATH").unwrap_or_default(),
        )))
        .unwrap();
        let t = Instant::now();
        let out = Command::new(bin.join("mdbook"))
            .arg("build")
            .arg(repo().join("docs"))
            .arg("--dest-dir")
            .arg(&dest)
            .env("PATH", path)
            .env("RUST_LOG", "info")
            .output()
            .expect("run mdbook");
        let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
        assert!(out.status.success(), "mdbook build failed:\n{stderr}");
        eprintln!("mdbook build: {:.2} s", t.elapsed().as_secs_f64());
        Some((dest, stderr))
    })
    .as_ref()
}

/// The chapters of the built book (HTML pages other than mdBook's own index copy, 404, print, toc).
fn pages(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "html"))
        .filter(|p| {
            let n = p.file_name().unwrap().to_str().unwrap();
            !matches!(n, "404.html" | "print.html" | "toc.html")
        })
        .collect();
    v.sort();
    v
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// Values of the attribute `attr` (`href` or `src`) in `html`.
fn attributes<'a>(html: &'a str, attr: &str) -> Vec<&'a str> {
    let key = format!(" {attr}=\"");
    let mut out = Vec::new();
    let mut rest = html;
    while let Some(i) = rest.find(&key) {
        rest = &rest[i + key.len()..];
        let end = rest.find('"').unwrap();
        out.push(&rest[..end]);
        rest = &rest[end..];
    }
    out
}

fn unescape(s: &str) -> String {
    s.replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&#39;", "'")
        .replace("&#x27;", "'")
        .replace("&amp;", "&")
}

/// The `<main>` element of a page (the chapter's text), or the whole page if there is none.
fn main(html: &str) -> &str {
    match (html.find("<main"), html.rfind("</main>")) {
        (Some(a), Some(b)) if a < b => &html[a..b],
        _ => html,
    }
}

fn count(html: &str, needle: &str) -> usize {
    html.matches(needle).count()
}

#[test]
fn book_builds_without_warnings() {
    let Some((dir, stderr)) = built() else { return };
    let bad: Vec<&str> = stderr
        .lines()
        .filter(|l| l.contains("WARN") || l.contains("ERROR") || l.contains("rror"))
        .collect();
    assert!(
        bad.is_empty(),
        "mdbook printed warnings or errors:\n{}",
        bad.join("\n")
    );
    // every chapter SUMMARY.md lists was written
    let summary = read(&repo().join("docs/src/SUMMARY.md"));
    let listed: Vec<&str> = summary
        .split("](")
        .skip(1)
        .map(|r| r.split(')').next().unwrap())
        .collect();
    assert!(listed.len() >= 15, "{listed:?}");
    for md in listed {
        let html = dir.join(md.replace(".md", ".html"));
        assert!(html.is_file(), "{md}: {} not built", html.display());
    }
}

#[test]
fn book_links_anchors_and_images_resolve() {
    let Some((dir, _)) = built() else { return };
    let mut broken = Vec::new();
    let mut checked = BTreeMap::<&str, usize>::new();
    let mut images = BTreeSet::new();
    for page in pages(dir) {
        let html = read(&page);
        let name = page.file_name().unwrap().to_string_lossy().into_owned();
        for (attr, kind) in [("href", "link"), ("src", "image or script")] {
            for target in attributes(&html, attr) {
                let target = unescape(target);
                if target.starts_with("http://") || target.starts_with("https://") {
                    // the pages must not need the network: no stylesheet, script or image from outside
                    if attr == "src" {
                        broken.push(format!("{name}: external {kind} {target}"));
                    }
                    continue;
                }
                if target.starts_with("mailto:") || target.starts_with("javascript:") {
                    continue;
                }
                let (path, fragment) = match target.split_once('#') {
                    Some((p, f)) => (p.to_string(), Some(f.to_string())),
                    None => (target.clone(), None),
                };
                let path = path.split('?').next().unwrap().to_string();
                let file = if path.is_empty() {
                    page.clone()
                } else {
                    dir.join(&path)
                };
                if !file.is_file() {
                    broken.push(format!(
                        "{name}: {kind} {target} -> {} missing",
                        file.display()
                    ));
                    continue;
                }
                if attr == "src" && path.ends_with(".png") {
                    images.insert(path.clone());
                    let bytes = std::fs::read(&file).unwrap();
                    if !bytes.starts_with(b"\x89PNG") {
                        broken.push(format!("{name}: {target} is not a PNG"));
                    }
                }
                if let Some(f) = fragment.filter(|f| !f.is_empty()) {
                    if file.extension().is_some_and(|e| e == "html") {
                        let t = read(&file);
                        if !t.contains(&format!("id=\"{f}\"")) {
                            broken.push(format!("{name}: anchor #{f} not in {path}"));
                        }
                    }
                }
                *checked.entry(kind).or_default() += 1;
            }
        }
    }
    // the stylesheet in <head> is a <link href>: the self-hosted KaTeX CSS must be among the checked
    let katex_css = dir.join("katex/katex.min.css");
    assert!(katex_css.is_file());
    for font in ["KaTeX_Main-Regular.woff2", "KaTeX_Math-Italic.woff2"] {
        assert!(dir.join("katex/fonts").join(font).is_file(), "{font}");
    }
    eprintln!("checked: {checked:?}; {} distinct images", images.len());
    assert!(
        broken.is_empty(),
        "{} broken:\n{}",
        broken.len(),
        broken.join("\n")
    );
    // every figure a chapter's Markdown references is an image of the built book
    let mut referenced = BTreeSet::new();
    for e in std::fs::read_dir(repo().join("docs/src")).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "md") {
            for r in read(&p).split("](figures/").skip(1) {
                referenced.insert(format!("figures/{}", r.split(')').next().unwrap()));
            }
        }
    }
    let lost: Vec<_> = referenced.difference(&images).collect();
    assert!(
        !referenced.is_empty() && lost.is_empty(),
        "figures not in the built book: {lost:?}"
    );
}

/// A command shown in the book: the line as shown, its page, and why it is slow (None: cheap).
struct Shown {
    line: String,
    page: String,
    slow: Option<String>,
}

/// Every line of every `sh` block of the built book (comments and blank lines dropped).
fn commands(dir: &Path) -> Vec<Shown> {
    let mut out = Vec::new();
    for page in pages(dir) {
        let name = page.file_name().unwrap().to_string_lossy().into_owned();
        if name == "index.html" {
            continue; // the copy of introduction.html
        }
        let html = read(&page);
        let key = "<code class=\"language-sh\">";
        let mut rest = html.as_str();
        while let Some(i) = rest.find(key) {
            rest = &rest[i + key.len()..];
            let end = rest.find("</code>").unwrap();
            for raw in unescape(&rest[..end]).lines() {
                let (cmd, comment) = match raw.find(" #") {
                    Some(k) => (raw[..k].trim(), raw[k + 2..].trim()),
                    None => (raw.trim(), ""),
                };
                if cmd.is_empty() || cmd.starts_with('#') {
                    continue;
                }
                let slow = comment.find("[slow:").map(|k| {
                    comment[k + 6..]
                        .split(']')
                        .next()
                        .unwrap()
                        .trim()
                        .to_string()
                });
                out.push(Shown {
                    line: cmd.to_string(),
                    page: name.clone(),
                    slow,
                });
            }
            rest = &rest[end..];
        }
    }
    out
}

/// A scratch folder in which the book's commands run as from the root of a checkout: the inputs
/// (`paper-cases/`, `validation/`) copied and `figures/` absent, so nothing a command writes (`reproduce`
/// rewrites `figures/` and `validation/REPORT.md`) lands in the repository; the folders only read are linked.
fn scratch() -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "tether-book-{}-{:?}",
        std::process::id(),
        std::thread::current().id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for copy in ["paper-cases", "validation"] {
        let st = Command::new("cp")
            .arg("-r")
            .arg(repo().join(copy))
            .arg(&dir)
            .status()
            .unwrap();
        assert!(st.success());
    }
    for link in ["docs", "examples", "cluster", "python", "Cargo.toml", "src"] {
        std::os::unix::fs::symlink(repo().join(link), dir.join(link)).unwrap();
    }
    dir
}

/// The shell command that runs `line` here: `cargo run --release -- ARGS` is the test's binary,
/// `cargo run --release --example NAME [-- ARGS]` the example's binary (built by `cargo test` and
/// `cargo build --release --examples`), anything else as written.
fn mapped(line: &str) -> Result<String, String> {
    let bin = env!("CARGO_BIN_EXE_tether-deploy");
    if let Some(rest) = line.strip_prefix("cargo run --release --example ") {
        let (name, args) = match rest.split_once(' ') {
            Some((n, a)) => (n, a.trim().strip_prefix("--").unwrap_or(a).trim()),
            None => (rest, ""),
        };
        let exe = Path::new(bin).parent().unwrap().join("examples").join(name);
        if !exe.is_file() {
            return Err(format!(
                "{} not built (cargo build --release --examples)",
                exe.display()
            ));
        }
        return Ok(format!("{} {args}", exe.display()));
    }
    if let Some(args) = line.strip_prefix("cargo run --release -- ") {
        return Ok(format!("{bin} {args}"));
    }
    Ok(line.to_string())
}

/// Run `line` in `dir` with a time limit; Ok(seconds) or Err(what went wrong).
fn run(line: &str, dir: &Path, limit: Duration) -> Result<f64, String> {
    let cmd = mapped(line)?;
    let t = Instant::now();
    let mut child = Command::new("bash")
        .arg("-c")
        .arg(&cmd)
        .current_dir(dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| e.to_string())?;
    loop {
        if let Some(st) = child.try_wait().map_err(|e| e.to_string())? {
            let mut err = String::new();
            use std::io::Read;
            child.stderr.take().unwrap().read_to_string(&mut err).ok();
            return if st.success() {
                Ok(t.elapsed().as_secs_f64())
            } else {
                Err(format!("exit {st}: {}", err.trim()))
            };
        }
        if t.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            return Err(format!(
                "still running after {} s (killed)",
                limit.as_secs()
            ));
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn book_commands_run() {
    let Some((dir, _)) = built() else { return };
    let shown = commands(dir);
    let (slow, cheap): (Vec<&Shown>, Vec<&Shown>) = shown.iter().partition(|s| s.slow.is_some());
    // the book shows the examples and the subcommands of every chapter: if the extraction found few,
    // it is the extraction that is broken
    assert!(
        cheap.len() >= 20,
        "only {} cheap commands found",
        cheap.len()
    );
    for s in &slow {
        eprintln!(
            "slow, not run here ({}): {}  [{}]",
            s.page,
            s.line,
            s.slow.as_ref().unwrap()
        );
    }
    let work = scratch();
    let mut failed = Vec::new();
    for s in &cheap {
        // a cheap command takes seconds; a minute means it is not cheap (mark it slow)
        match run(&s.line, &work, Duration::from_secs(60)) {
            Ok(t) => eprintln!("{t:6.2} s  {}: {}", s.page, s.line),
            Err(e) => failed.push(format!("{}: {}: {e}", s.page, s.line)),
        }
    }
    let _ = std::fs::remove_dir_all(&work);
    assert!(
        failed.is_empty(),
        "{} of {} commands failed:\n{}",
        failed.len(),
        cheap.len(),
        failed.join("\n")
    );
}

#[test]
#[ignore = "slow: runs the book's commands marked [slow] (the studies, reproduce, the derivation; tens of minutes)"]
fn book_slow_commands() {
    let Some((dir, _)) = built() else { return };
    let work = scratch();
    let mut failed = Vec::new();
    for s in commands(dir).iter().filter(|s| s.slow.is_some()) {
        let why = s.slow.as_ref().unwrap();
        if why.contains("needs") || s.line.starts_with("docs/build.sh") {
            eprintln!("not run ({why}): {}", s.line);
            continue;
        }
        match run(&s.line, &work, Duration::from_secs(3600)) {
            Ok(t) => eprintln!("{t:8.1} s  {}", s.line),
            Err(e) => failed.push(format!("{}: {e}", s.line)),
        }
    }
    let _ = std::fs::remove_dir_all(&work);
    assert!(failed.is_empty(), "{}", failed.join("\n"));
}

/// Chromium, or None (skipped).
fn chromium() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("TETHER_CHROMIUM") {
        return Some(PathBuf::from(p));
    }
    for dir in std::env::split_paths(&std::env::var_os("PATH").unwrap_or_default()) {
        for name in ["chromium", "chromium-browser"] {
            if dir.join(name).is_file() {
                return Some(dir.join(name));
            }
        }
    }
    missing("chromium is not on the PATH (docs/ci.sh installs Debian's chromium)".into())
}

/// Run headless Chromium on `url` with `mode` (`--dump-dom` or `--screenshot=FILE`): the flags keep it
/// off the (closed) network, in a fresh profile of its own; killed by its PID after two minutes.
fn headless(chrome: &Path, profile: &Path, mode: &[String], url: &str) -> String {
    let mut child = Command::new(chrome)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--disable-dev-shm-usage",
            "--hide-scrollbars",
            "--virtual-time-budget=10000",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(mode)
        .arg(url)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("start chromium");
    let mut stdout = child.stdout.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        use std::io::Read;
        stdout.read_to_string(&mut s).ok();
        s
    });
    let t = Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        if t.elapsed() > Duration::from_secs(120) {
            let _ = child.kill();
            let _ = child.wait();
            panic!("chromium on {url} still running after 120 s (killed)");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    reader.join().unwrap()
}

#[test]
fn book_renders_its_mathematics_in_chromium() {
    let Some((dir, _)) = built() else { return };
    let Some(chrome) = chromium() else { return };
    let profile = repo().join(format!("target/book-chromium-{}", std::process::id()));
    let mut report = Vec::new();
    let mut failures = Vec::new();
    let mut total = 0;
    for page in pages(dir) {
        let name = page.file_name().unwrap().to_string_lossy().into_owned();
        let html = read(&page);
        let built_count = count(main(&html), "class=\"katex\"");
        let _ = std::fs::remove_dir_all(&profile);
        let dom = headless(
            &chrome,
            &profile,
            &["--dump-dom".into(), "--window-size=1100,1400".into()],
            &format!("file://{}", page.display()),
        );
        // counted in <main>: mdBook's script copies headings (some with formulas) into the sidebar
        let (n, errors) = (
            count(main(&dom), "class=\"katex\""),
            count(&dom, "katex-error"),
        );
        // the attribute theme/fontcheck.js sets once document.fonts is ready
        let fonts = dom
            .split_once("data-katex-fonts=\"")
            .map(|(_, r)| r.split('"').next().unwrap().to_string())
            .unwrap_or_else(|| "(not set: the page's script did not run)".into());
        // display formulas wider than the text column at a 1100 px window (theme/fontcheck.js)
        let wide = dom
            .split_once("data-katex-overflow=\"")
            .and_then(|(_, r)| r.split('"').next().unwrap().parse::<usize>().ok());
        report.push(format!(
            "{name:24} {n:4} formulas, {errors} errors, {} too wide, fonts: {fonts}",
            wide.map_or("?".into(), |w| w.to_string())
        ));
        // the appendix is sympy's output (validation/derivation.md), whose longest formulas scroll
        if name != "derivation.html" && wide != Some(0) {
            failures.push(format!(
                "{name}: {wide:?} display formulas wider than the page"
            ));
        }
        total += n;
        if !dom.contains("</html>") {
            failures.push(format!("{name}: no DOM from chromium"));
        }
        if errors > 0 {
            failures.push(format!("{name}: {errors} katex-error"));
        }
        if n != built_count {
            failures.push(format!(
                "{name}: {n} formulas in the browser, {built_count} in the file"
            ));
        }
        // a page with formulas must have had the KaTeX fonts loaded from the book's own files
        if n > 0 && !fonts.contains("KaTeX_Main") {
            failures.push(format!("{name}: KaTeX fonts not loaded ({fonts})"));
        }
    }
    eprintln!("{}", report.join("\n"));
    // the chapters that derive must carry their formulas (a preprocessor that silently did nothing
    // would leave $...$ as text): counts measured when the book was written, 11 to 281 a chapter
    for (page, at_least) in [
        ("equations.html", 50),
        ("stability.html", 50),
        ("derivation.html", 100),
        ("system.html", 20),
    ] {
        let html = read(&dir.join(page));
        let n = count(&html, "class=\"katex\"");
        if n < at_least {
            failures.push(format!(
                "{page}: {n} formulas, expected at least {at_least}"
            ));
        }
    }
    // one screenshot of a chapter, for a person to look at (docs/screenshots/ keeps the one the book's
    // author looked at)
    let shot = dir.join("screenshot-stability.png");
    let _ = std::fs::remove_dir_all(&profile);
    headless(
        &chrome,
        &profile,
        &[
            format!("--screenshot={}", shot.display()),
            "--window-size=1100,1400".into(),
        ],
        &format!("file://{}", dir.join("stability.html").display()),
    );
    let png = std::fs::read(&shot).unwrap_or_default();
    if !(png.starts_with(b"\x89PNG") && png.len() > 50_000) {
        failures.push(format!(
            "screenshot {}: {} bytes",
            shot.display(),
            png.len()
        ));
    }
    eprintln!("{total} formulas in all; screenshot {}", shot.display());
    let _ = std::fs::remove_dir_all(&profile);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
