//! A real browser: headless Chromium (Debian's `chromium` and `chromium-driver`), driven
//! over the W3C WebDriver protocol by a small client (the studio's own HTTP client and
//! JSON), opens the page, enters a participant id, plays an episode with key presses
//! (arrow keys and WASD, closest-first's moves), sees the belief panel change, and reaches
//! the completion code; the database then holds the episode. It saves a screenshot of the
//! page mid-episode to `CARGO_TARGET_TMPDIR/studio.png` (the one in `docs/images/`).
//!
//! Without the browser this test skips with a `SKIPPED` line on stderr, except under CI
//! (`CI` set), where it fails: `.ci/run` installs the browser.

use std::path::PathBuf;
use std::process::{Child, Command};
use std::time::{Duration, Instant};

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use serde_json::{Value, json};
use tandem_humans::{ClosestFirst, Human};
use tandem_model::Action;
use tandem_studio::client::Client;

use crate::common::{Server, domain, observed, scratch_dir};

/// Chromium and its driver: `$TANDEM_CHROMIUM` and `$TANDEM_CHROMEDRIVER`, or Debian's.
fn browser() -> Option<(PathBuf, PathBuf)> {
    let find = |var: &str, default: &str| {
        std::env::var_os(var)
            .map(PathBuf::from)
            .unwrap_or_else(|| PathBuf::from(default))
    };
    let chromium = find("TANDEM_CHROMIUM", "/usr/bin/chromium");
    let driver = find("TANDEM_CHROMEDRIVER", "/usr/bin/chromedriver");
    if chromium.is_file() && driver.is_file() {
        return Some((chromium, driver));
    }
    assert!(
        std::env::var_os("CI").is_none(),
        "CI is set but Chromium and chromedriver are not at {} and {} (apt-get install \
         chromium chromium-driver, or set TANDEM_CHROMIUM and TANDEM_CHROMEDRIVER)",
        chromium.display(),
        driver.display()
    );
    use std::io::Write;
    let _ = writeln!(
        std::io::stderr(),
        "SKIPPED: the browser test skips: Chromium and chromedriver are not at {} and {} \
         (apt-get install chromium chromium-driver; under CI this fails)",
        chromium.display(),
        driver.display()
    );
    None
}

/// A WebDriver session over chromedriver, ended (and the driver stopped) when dropped.
struct Driver {
    child: Child,
    http: Client,
    session: String,
}

/// How long any wait for the page may take.
const WAIT: Duration = Duration::from_secs(20);

impl Driver {
    fn start(chromium: &PathBuf, driver: &PathBuf, profile: &std::path::Path) -> Driver {
        let port = std::net::TcpListener::bind("127.0.0.1:0")
            .unwrap()
            .local_addr()
            .unwrap()
            .port();
        // Its output goes to a log beside the profile, in the test's scratch directory.
        let log = std::fs::File::create(profile.with_file_name("chromedriver.log")).unwrap();
        let child = Command::new(driver)
            .arg(format!("--port={port}"))
            .stdout(log.try_clone().unwrap())
            .stderr(log)
            .spawn()
            .expect("chromedriver starts");
        let addr = format!("127.0.0.1:{port}").parse().unwrap();
        let mut http = Client::new(addr).unwrap();
        let started = Instant::now();
        while http
            .get("/status")
            .map(|r| r.json()["value"]["ready"] != json!(true))
            .unwrap_or(true)
        {
            assert!(started.elapsed() < WAIT, "chromedriver did not come up");
            std::thread::sleep(Duration::from_millis(100));
        }
        let caps = json!({ "capabilities": { "alwaysMatch": {
            "browserName": "chrome",
            "goog:chromeOptions": {
                "binary": chromium,
                "args": [
                    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                    "--no-first-run", "--disable-background-networking",
                    "--disable-component-update", "--disable-sync",
                    "--disable-dev-shm-usage", "--window-size=1100,1000",
                    format!("--user-data-dir={}", profile.display()),
                ],
            },
        }}});
        let r = http.post("/session", &caps.to_string()).unwrap();
        let session = r.json()["value"]["sessionId"]
            .as_str()
            .unwrap_or_else(|| panic!("no WebDriver session: {}", r.body))
            .to_string();
        Driver {
            child,
            http,
            session,
        }
    }

    fn call(&mut self, method: &str, path: &str, body: Value) -> Value {
        let path = format!("/session/{}{path}", self.session);
        let body = body.to_string();
        let r = self
            .http
            .request(method, &path, (method == "POST").then_some(body.as_str()))
            .unwrap();
        assert_eq!(r.status, 200, "{method} {path}: {}", r.body);
        r.json()["value"].clone()
    }

    fn script(&mut self, js: &str) -> Value {
        self.call("POST", "/execute/sync", json!({ "script": js, "args": [] }))
    }

    fn element(&mut self, css: &str) -> String {
        let v = self.call(
            "POST",
            "/element",
            json!({ "using": "css selector", "value": css }),
        );
        v.as_object()
            .and_then(|o| o.values().next())
            .and_then(Value::as_str)
            .unwrap()
            .to_string()
    }

    fn type_into(&mut self, css: &str, text: &str) {
        let e = self.element(css);
        self.call(
            "POST",
            &format!("/element/{e}/value"),
            json!({ "text": text }),
        );
    }

    fn click(&mut self, css: &str) {
        let e = self.element(css);
        self.call("POST", &format!("/element/{e}/click"), json!({}));
    }

    /// Presses and releases one key on the focused page.
    fn key(&mut self, key: &str) {
        self.call(
            "POST",
            "/actions",
            json!({ "actions": [{ "type": "key", "id": "keyboard", "actions": [
                { "type": "keyDown", "value": key }, { "type": "keyUp", "value": key }
            ]}]}),
        );
    }

    /// Waits until the script returns true.
    fn until(&mut self, js: &str, what: &str) {
        let started = Instant::now();
        while self.script(js) != json!(true) {
            assert!(started.elapsed() < WAIT, "waited too long for {what}");
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    fn screenshot(&mut self) -> Vec<u8> {
        let v = self.call("GET", "/screenshot", json!({}));
        base64_decode(v.as_str().unwrap())
    }
}

impl Drop for Driver {
    fn drop(&mut self) {
        let path = format!("/session/{}", self.session);
        let _ = self.http.request("DELETE", &path, None);
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Standard base64 (the screenshot's encoding).
fn base64_decode(s: &str) -> Vec<u8> {
    let value = |c: u8| -> Option<u32> {
        Some(match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' => 62,
            b'/' => 63,
            _ => return None,
        } as u32)
    };
    let digits: Vec<u32> = s.bytes().filter_map(value).collect();
    let mut out = Vec::with_capacity(digits.len() * 3 / 4);
    for chunk in digits.chunks(4) {
        let n = chunk.iter().fold(0u32, |acc, &d| (acc << 6) | d) << (6 * (4 - chunk.len()));
        let bytes = [(n >> 16) as u8, (n >> 8) as u8, n as u8];
        out.extend_from_slice(&bytes[..chunk.len().saturating_sub(1)]);
    }
    out
}

/// The key for a move: the arrow keys on even steps, WASD on odd ones, space to wait.
fn key_of(a: Action, t: u64) -> &'static str {
    let arrows = t.is_multiple_of(2);
    match (a, arrows) {
        (Action::North, true) => "\u{E013}",
        (Action::South, true) => "\u{E015}",
        (Action::East, true) => "\u{E014}",
        (Action::West, true) => "\u{E012}",
        (Action::North, false) => "w",
        (Action::South, false) => "s",
        (Action::East, false) => "d",
        (Action::West, false) => "a",
        (Action::Wait, _) => " ",
    }
}

#[test]
fn a_person_in_a_real_browser_plays_an_episode_to_the_completion_code() {
    let Some((chromium, chromedriver)) = browser() else {
        return;
    };
    let dir = scratch_dir("browser");
    let server = Server::start(
        "title = \"A study with tandem\"\nepisodes = 1\ncompletion_code = \"BROWSER-OK\"\n\n\
         [[conditions]]\nname = \"qmdp\"\nscenario = \"paper\"\nrobot = \"qmdp\"\n\
         show_belief = true\n",
        &dir,
    );
    let mut d = Driver::start(&chromium, &chromedriver, &dir.join("profile"));
    d.call(
        "POST",
        "/url",
        json!({ "url": format!("http://{}/", server.addr) }),
    );
    d.until(
        "return document.getElementById('instructions').textContent.length > 0",
        "the instructions",
    );
    d.type_into("#participant", "browser-1");
    d.click("#start");
    d.until(
        "return !document.getElementById('play').hidden",
        "the play screen",
    );
    let dom = domain("paper");
    let mut human = ClosestFirst::new(0.0);
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let mut state = d.script("return window.tandemStudio.state");
    human.reset(&dom, observed(&dom, &state), &mut rng);
    let belief_text = "return document.getElementById('belief').textContent";
    let mut beliefs = vec![d.script(belief_text)];
    let mut presses = 0;
    let mut shot = None;
    while state["episode_over"] != json!(true) {
        let t = state["t"].as_u64().unwrap();
        let x = observed(&dom, &state);
        let a = human.act(&dom, x, &mut rng);
        d.key(key_of(a, t));
        presses += 1;
        d.until(
            &format!("return window.tandemStudio.state.t > {t}"),
            "the step's answer",
        );
        state = d.script("return window.tandemStudio.state");
        human.observe(&dom, observed(&dom, &state), &mut rng);
        beliefs.push(d.script(belief_text));
        if presses == 1 {
            shot = Some(d.screenshot());
        }
        assert!(presses < 200, "the episode should end");
    }
    assert!(
        beliefs.windows(2).any(|w| w[0] != w[1]),
        "the belief panel changed as the person moved: {beliefs:?}"
    );
    d.until(
        "return !document.getElementById('episode-over').hidden",
        "the episode's end",
    );
    d.key("\u{E007}");
    d.until(
        "return !document.getElementById('done').hidden",
        "the end of the study",
    );
    let code = d.script("return document.getElementById('completion-code').textContent");
    assert_eq!(code, json!("BROWSER-OK"));
    let png = shot.expect("a screenshot mid-episode");
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "a PNG");
    let path = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("studio.png");
    std::fs::write(&path, &png).unwrap();
    drop(d);
    // The database holds the episode, every key press a step.
    let exported = server.export();
    assert_eq!(exported.len(), 1);
    assert_eq!(exported[0]["participant"], json!("browser-1"));
    assert_eq!(exported[0]["steps"].as_array().unwrap().len(), presses);
}
