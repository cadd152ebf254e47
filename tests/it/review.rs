//! `bengal-hp review` and `apply`: the server's token and paths, durable saves
//! across a `kill -9`, one writer per file, apply → diff → verify, and the
//! agreement report against figures numpy computed
//! (fixtures/review/make_agreement.py).

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

use super::support::{mini, mini_profile};

fn bin() -> Command {
    Command::new(crate::support::bin_path())
}

/// A running `review` server, killed (SIGKILL) when dropped.
struct Server {
    child: Child,
    port: u16,
    token: String,
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn start(corrections: &Path, extra: &[&str]) -> Server {
    start_with(bin(), corrections, extra)
}

/// `start` through `cmd` (the binary, or a shell that sets limits and execs it).
fn start_with(mut cmd: Command, corrections: &Path, extra: &[&str]) -> Server {
    let mut child = cmd
        .arg("review")
        .arg(mini())
        .arg("--corrections")
        .arg(corrections)
        .args(["--annotator", "tester"])
        .args(extra)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let url = line.trim();
    let rest = url
        .strip_prefix("http://127.0.0.1:")
        .unwrap_or_else(|| panic!("no URL printed: {url:?}"));
    let (port, token) = rest.split_once("/?t=").unwrap();
    assert_eq!(token.len(), 64, "a 256-bit token: {token}");
    Server {
        child,
        port: port.parse().unwrap(),
        token: token.to_string(),
    }
}

/// One HTTP request; the status and the body.
fn http(port: u16, method: &str, target: &str, host: Option<&str>, body: &[u8]) -> (u16, Vec<u8>) {
    let mut s = TcpStream::connect(("127.0.0.1", port)).unwrap();
    let host = host.map_or(format!("127.0.0.1:{port}"), str::to_string);
    // A browser's fetch from the page sends its Origin with a POST.
    let origin = if method == "POST" {
        format!("Origin: http://{host}\r\n")
    } else {
        String::new()
    };
    write!(
        s,
        "{method} {target} HTTP/1.1\r\nHost: {host}\r\n{origin}Connection: close\r\nContent-Type: application/json\r\nContent-Length: {}\r\n\r\n",
        body.len()
    )
    .unwrap();
    s.write_all(body).unwrap();
    let mut raw = Vec::new();
    s.read_to_end(&mut raw).unwrap();
    let split = raw.windows(4).position(|w| w == b"\r\n\r\n").unwrap();
    let head = String::from_utf8_lossy(&raw[..split]).to_string();
    let status = head.split_whitespace().nth(1).unwrap().parse().unwrap();
    (status, raw[split + 4..].to_vec())
}

fn get(s: &Server, target: &str) -> (u16, Vec<u8>) {
    http(s.port, "GET", target, None, b"")
}

fn json(body: &[u8]) -> serde_json::Value {
    serde_json::from_slice(body).unwrap()
}

#[test]
fn every_request_needs_the_token_and_the_host() {
    let dir = tempfile::tempdir().unwrap();
    let s = start(&dir.path().join("c.csv"), &[]);
    let t = s.token.clone();
    for target in ["/", "/review.js", "/api/queue", "/api/item?i=0", "/nothing"] {
        assert_eq!(get(&s, target).0, 403, "{target} without the token");
        let wrong = format!(
            "{target}{}t={}",
            if target.contains('?') { '&' } else { '?' },
            "0".repeat(64)
        );
        assert_eq!(get(&s, &wrong).0, 403, "{target} with a wrong token");
    }
    assert_eq!(http(s.port, "POST", "/api/save", None, b"{}").0, 403);
    let (status, page) = get(&s, &format!("/?t={t}"));
    assert_eq!(status, 200);
    let page = String::from_utf8(page).unwrap();
    assert!(page.contains(&format!("data-token=\"{t}\"")) && page.contains("review.js"));
    for asset in ["/review.js", "/review.css"] {
        assert_eq!(get(&s, &format!("{asset}?t={t}")).0, 200, "{asset}");
    }
    // A page on another origin resolving to 127.0.0.1 (DNS rebinding) sends its own Host.
    let (status, _) = http(
        s.port,
        "GET",
        &format!("/api/queue?t={t}"),
        Some("evil.example:80"),
        b"",
    );
    assert_eq!(status, 403);
    let (status, _) = http(
        s.port,
        "GET",
        &format!("/api/queue?t={t}"),
        Some(&format!("localhost:{}", s.port)),
        b"",
    );
    assert_eq!(status, 200);
}

#[test]
fn only_the_release_images_are_served() {
    let dir = tempfile::tempdir().unwrap();
    let s = start(&dir.path().join("c.csv"), &[]);
    let t = &s.token;
    let (status, item) = get(&s, &format!("/api/item?i=0&t={t}"));
    assert_eq!(status, 200);
    let item = json(&item);
    let image = item["image"].as_str().unwrap();
    let (status, bytes) = get(&s, item["image_url"].as_str().unwrap());
    assert_eq!(status, 200);
    let on_disk = std::fs::read(mini().join("train/images_train").join(image)).unwrap();
    assert_eq!(
        bytes, on_disk,
        "the image served is the release's, byte for byte"
    );
    for target in [
        "/image?split=train&name=..%2F..%2Ftrain.csv",
        "/image?split=train&name=..%2Fnpz_train%2FDSC_4190_0.npz",
        "/image?split=train&name=%2Fetc%2Fpasswd",
        "/image?split=train&name=train.csv",
        "/image?split=train&name=DSC_4190_0.npz",
        "/image?split=test&name=Ashik_Karim_%28cropped%29_0.jpg",
        "/image?split=..&name=train.csv",
        "/../train.csv",
        "/train.csv",
        "/train/images_train/Ashik_Karim_%28cropped%29_0.jpg",
        "/%2e%2e/%2e%2e/etc/passwd",
        "/api/item?i=72",
        "/api/item?i=-1",
    ] {
        let (status, _) = get(
            &s,
            &format!(
                "{target}{}t={t}",
                if target.contains('?') { '&' } else { '?' }
            ),
        );
        assert_eq!(status, 404, "{target}");
    }
}

fn save_body(item: &serde_json::Value, i: usize, yaw_delta: f64, action: &str) -> Vec<u8> {
    let st = &item["stored"];
    serde_json::to_vec(&serde_json::json!({
        "i": i,
        "split": item["split"],
        "image": item["image"],
        "pitch": st["pitch"],
        "yaw": st["yaw"].as_f64().unwrap() + yaw_delta,
        "roll": st["roll"],
        "action": action,
        "note": "checked",
    }))
    .unwrap()
}

#[test]
fn an_acknowledged_save_survives_kill_9_and_the_queue_resumes() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("c.csv");
    let mut s = start(&csv, &[]);
    let t = s.token.clone();
    let item0 = json(&get(&s, &format!("/api/item?i=0&t={t}")).1);
    let (status, reply) = http(
        s.port,
        "POST",
        &format!("/api/save?t={t}"),
        None,
        &save_body(&item0, 0, 4.5, "save"),
    );
    assert_eq!(status, 200, "{}", String::from_utf8_lossy(&reply));
    assert_eq!(json(&reply)["row"]["status"], "corrected");
    let item1 = json(&get(&s, &format!("/api/item?i=1&t={t}")).1);
    let (status, reply) = http(
        s.port,
        "POST",
        &format!("/api/save?t={t}"),
        None,
        &save_body(&item1, 1, 0.0, "save"),
    );
    assert_eq!(status, 200);
    assert_eq!(json(&reply)["row"]["status"], "kept");
    // A second server on the same file is refused while this one runs.
    let second = bin()
        .arg("review")
        .arg(mini())
        .arg("--corrections")
        .arg(&csv)
        .output()
        .unwrap();
    assert_eq!(second.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&second.stderr).contains("another review"));
    // Bad saves are refused and change nothing.
    let mut bad = save_body(&item1, 1, 0.0, "save");
    bad = String::from_utf8(bad)
        .unwrap()
        .replace("\"i\":1", "\"i\":0")
        .into_bytes();
    assert_eq!(
        http(s.port, "POST", &format!("/api/save?t={t}"), None, &bad).0,
        400
    );
    assert_eq!(
        http(
            s.port,
            "POST",
            &format!("/api/save?t={t}"),
            None,
            &save_body(&item1, 1, 400.0, "save")
        )
        .0,
        400
    );
    // kill -9 right after the acknowledgement.
    s.child.kill().unwrap();
    s.child.wait().unwrap();
    let text = std::fs::read_to_string(&csv).unwrap();
    let rows: Vec<&str> = text.lines().collect();
    assert_eq!(rows.len(), 3, "{text}");
    assert_eq!(
        rows[0],
        "image,split,yaw,pitch,roll,status,annotator,utc,note"
    );
    let yaw0 = item0["stored"]["yaw"].as_f64().unwrap() + 4.5;
    assert!(
        rows[1].starts_with(&format!(
            "{},train,{yaw0},",
            item0["image"].as_str().unwrap()
        )),
        "{}",
        rows[1]
    );
    assert!(rows[1].contains(",corrected,tester,") && rows[1].ends_with(",checked"));
    assert!(rows[2].contains(",kept,tester,"));
    // No temporary file is left beside it.
    let names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        names.iter().all(|n| n == "c.csv" || n == "c.csv.lock"),
        "{names:?}"
    );
    // A save killed half-way leaves its temporary file (`.c.csv.PID.N.tmp`): the next
    // start removes it, once it holds the lock.
    let stale = dir.path().join(".c.csv.424242.3.tmp");
    std::fs::write(&stale, b"image,split,yaw").unwrap();
    // Started again, it resumes at the third head with two done.
    let s2 = start(&csv, &[]);
    assert!(
        !stale.exists(),
        "a killed save's temporary file is removed at start"
    );
    let q = json(&get(&s2, &format!("/api/queue?t={}", s2.token)).1);
    assert_eq!(q["done"], 2);
    assert_eq!(q["resume"], 2);
    assert_eq!(q["items"][0]["status"], "corrected");
}

#[test]
fn the_corrections_file_may_not_be_inside_the_release() {
    let out = bin()
        .arg("review")
        .arg(mini())
        .arg("--corrections")
        .arg(mini().join("c.csv"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("inside the release"));
    assert!(!mini().join("c.csv").exists());
}

#[test]
fn the_queue_follows_filter_split_order_and_limit() {
    let dir = tempfile::tempdir().unwrap();
    let s = start(
        &dir.path().join("c.csv"),
        &[
            "--filter",
            "disagreement",
            "--split",
            "train",
            "--limit",
            "5",
        ],
    );
    let q = json(&get(&s, &format!("/api/queue?t={}", s.token)).1);
    let items = q["items"].as_array().unwrap();
    assert_eq!(items.len(), 5);
    // rederive --worst 5 on the mini release lists these first (max error 7.75 … 7.31).
    assert_eq!(items[0]["image"], "Fisherman_in_Barisal,_2022_1.jpg");
    assert_eq!(items[4]["image"], "DSC_4190_0.jpg");
    let d: Vec<f64> = items
        .iter()
        .map(|i| i["disagreement"].as_f64().unwrap())
        .collect();
    assert!(d.windows(2).all(|w| w[0] >= w[1]), "{d:?}");
    assert!((d[0] - 7.75).abs() < 0.01, "{d:?}");
    drop(s);
    let s = start(
        &dir.path().join("d.csv"),
        &["--filter", "yaw:30:", "--order", "random", "--seed", "3"],
    );
    let q = json(&get(&s, &format!("/api/queue?t={}", s.token)).1);
    let items = q["items"].as_array().unwrap();
    assert!(!items.is_empty());
    assert!(items
        .iter()
        .all(|i| i["stored"]["yaw"].as_f64().unwrap() >= 30.0));
}

fn corrections_for(dir: &Path) -> (PathBuf, [String; 3]) {
    let names = [
        "Ashik_Karim_(cropped)_0.jpg".to_string(),
        "Boy_at_Rajshahi_(2010)_0.jpg".to_string(),
        "DSC_4190_1.jpg".to_string(),
    ];
    let csv = dir.join("fix.csv");
    std::fs::write(
        &csv,
        format!(
            "image,split,yaw,pitch,roll,status,annotator,utc,note\n\
             {},train,40.5,-3.25,2,corrected,A,2026-12-22T00:00:00Z,\n\
             {},train,,,,excluded,A,2026-12-22T00:00:00Z,blurred\n\
             {},train,10,10,10,kept,A,2026-12-22T00:00:00Z,\n",
            names[0], names[1], names[2]
        ),
    )
    .unwrap();
    (csv, names)
}

fn npz_members(path: &Path) -> Vec<(String, Vec<u8>)> {
    let mut z = zip::ZipArchive::new(std::fs::File::open(path).unwrap()).unwrap();
    (0..z.len())
        .map(|i| {
            let mut f = z.by_index(i).unwrap();
            let mut b = Vec::new();
            f.read_to_end(&mut b).unwrap();
            (f.name().unwrap().to_string(), b)
        })
        .collect()
}

#[test]
fn apply_then_diff_names_exactly_the_corrected_and_excluded_heads_and_verify_passes() {
    let dir = tempfile::tempdir().unwrap();
    let (csv, names) = corrections_for(dir.path());
    let new = dir.path().join("fixed");
    let profile = dir.path().join("fixed.json");
    let out = bin()
        .arg("apply")
        .arg(mini())
        .arg(&csv)
        .arg("--out")
        .arg(&new)
        .arg("--expect")
        .arg(mini_profile())
        .arg("--expect-out")
        .arg(&profile)
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // The corrected annotation: the angle members rewritten, the others byte-identical.
    let stem = |n: &str| n.trim_end_matches(".jpg").to_string();
    let old_npz = mini()
        .join("train/npz_train")
        .join(format!("{}.npz", stem(&names[0])));
    let new_npz = new
        .join("train/npz_train")
        .join(format!("{}.npz", stem(&names[0])));
    let (a, b) = (npz_members(&old_npz), npz_members(&new_npz));
    assert_eq!(
        a.iter().map(|m| &m.0).collect::<Vec<_>>(),
        b.iter().map(|m| &m.0).collect::<Vec<_>>(),
        "same members, same order"
    );
    for ((name, x), (_, y)) in a.iter().zip(&b) {
        match name.as_str() {
            "pitch.npy" | "yaw.npy" | "roll.npy" => {
                assert_eq!(x.len(), y.len(), "{name}: same header and dtype");
                assert_eq!(x[..x.len() - 8], y[..y.len() - 8], "{name}: same header");
            }
            _ => assert_eq!(x, y, "{name} is byte-identical"),
        }
    }
    let value = |m: &[(String, Vec<u8>)], k: &str| {
        let v = &m.iter().find(|e| e.0 == k).unwrap().1;
        f64::from_le_bytes(v[v.len() - 8..].try_into().unwrap())
    };
    assert_eq!(value(&b, "yaw.npy"), 40.5);
    assert_eq!(value(&b, "pitch.npy"), -3.25);
    assert_eq!(value(&b, "roll.npy"), 2.0);
    // The kept head and the other files are untouched; the excluded one is gone.
    assert_eq!(
        std::fs::read(mini().join("train.csv")).unwrap(),
        std::fs::read(new.join("train.csv")).unwrap()
    );
    let kept = format!("train/npz_train/{}.npz", stem(&names[2]));
    assert_eq!(
        std::fs::read(mini().join(&kept)).unwrap(),
        std::fs::read(new.join(&kept)).unwrap()
    );
    assert!(!new.join("train/images_train").join(&names[1]).exists());
    assert!(!new
        .join(format!("train/npz_train/{}.npz", stem(&names[1])))
        .exists());

    // diff names exactly the corrected head (changed) and the excluded one (removed).
    let d = bin()
        .arg("diff")
        .arg(mini())
        .arg(&new)
        .args(["--format", "json"])
        .output()
        .unwrap();
    assert_eq!(d.status.code(), Some(1), "differences found");
    let r = json(&d.stdout);
    assert_eq!(
        r["heads"]["removed"],
        serde_json::json!([format!("train/{}", names[1])])
    );
    assert_eq!(r["heads"]["added"], serde_json::json!([]));
    assert_eq!(r["heads_changed"], 1);
    let changes = r["changes"].as_array().unwrap();
    assert_eq!(changes.len(), 1, "{changes:?}");
    assert_eq!(changes[0]["image"], names[0]);
    let stored_yaw = 25.12791998008936; // the mini fixture's stored yaw of this head
    assert!((changes[0]["d_yaw"].as_f64().unwrap() - (40.5 - stored_yaw)).abs() < 1e-9);

    // verify passes with the figures apply wrote (one head fewer in train)…
    let p = json(&std::fs::read(&profile).unwrap());
    assert_eq!(
        p["head_images"],
        serde_json::json!({"train": 55, "test": 16})
    );
    assert_eq!(
        p["source_images"],
        serde_json::json!({"train": 28, "test": 7})
    );
    let v = bin()
        .arg("verify")
        .arg(&new)
        .arg("--expect")
        .arg(&profile)
        .arg("--quiet")
        .output()
        .unwrap();
    assert_eq!(
        v.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&v.stdout)
    );
    // …and not with the original release's.
    let v = bin()
        .arg("verify")
        .arg(&new)
        .arg("--expect")
        .arg(mini_profile())
        .arg("--quiet")
        .output()
        .unwrap();
    assert_eq!(v.status.code(), Some(1));
}

#[test]
fn apply_refuses_unknown_heads_and_out_of_range_values() {
    let dir = tempfile::tempdir().unwrap();
    for (row, what) in [
        ("nobody.jpg,train,1,2,3,corrected", "no such head image"),
        (
            "Ashik_Karim_(cropped)_0.jpg,test,1,2,3,corrected",
            "no such head image",
        ),
        (
            "Ashik_Karim_(cropped)_0.jpg,train,1,2,300,corrected",
            "out of range",
        ),
        (
            "Ashik_Karim_(cropped)_0.jpg,train,1,,3,corrected",
            "missing",
        ),
    ] {
        let csv = dir.path().join("bad.csv");
        std::fs::write(&csv, format!("image,split,yaw,pitch,roll,status\n{row}\n")).unwrap();
        let new = dir.path().join("new");
        let out = bin()
            .arg("apply")
            .arg(mini())
            .arg(&csv)
            .arg("--out")
            .arg(&new)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{row}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(what), "{row}: {err}");
        assert!(!new.exists(), "nothing written for {row}");
    }
    // Never into the release.
    let (csv, _) = corrections_for(dir.path());
    let out = bin()
        .arg("apply")
        .arg(mini())
        .arg(&csv)
        .arg("--out")
        .arg(mini().join("fixed"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(!mini().join("fixed").exists());
}

#[test]
fn agreement_matches_numpy() {
    let fixtures = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/review");
    let want = json(&std::fs::read(fixtures.join("agreement_expected.json")).unwrap());
    let out = bin()
        .arg("review")
        .arg(mini())
        .arg("--corrections")
        .arg(fixtures.join("second_annotator.csv"))
        .args([
            "--report",
            "--annotator",
            "B",
            "--top",
            "3",
            "--format",
            "json",
        ])
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let r = json(&out.stdout);
    assert_eq!(r["compared"], want["compared"]);
    assert_eq!(r["excluded"], want["excluded"]);
    let close = |a: &serde_json::Value, b: &serde_json::Value| {
        (a.as_f64().unwrap() - b.as_f64().unwrap()).abs() < 1e-9
    };
    for k in 0..3 {
        let axis = &r["axes"][k];
        for (mine, theirs) in [
            ("mean_abs", "mean_abs"),
            ("within_5", "within_5"),
            ("within_10", "within_10"),
            ("mean_signed", "mean_signed"),
        ] {
            assert!(
                close(&axis[mine], &want[theirs][k]),
                "{} {mine}: {} vs {}",
                axis["axis"],
                axis[mine],
                want[theirs][k]
            );
        }
        // The interval holds the estimate and lies within the differences' range.
        let ci = axis["mean_abs_ci"].as_array().unwrap();
        let (lo, hi, m) = (
            ci[0].as_f64().unwrap(),
            ci[1].as_f64().unwrap(),
            axis["mean_abs"].as_f64().unwrap(),
        );
        assert!(lo <= m && m <= hi && lo >= 0.0, "{lo} {m} {hi}");
    }
    assert!(close(&r["all_within_5"], &want["all_within_5"]));
    assert!(close(&r["all_within_10"], &want["all_within_10"]));
    let mut got: Vec<String> = r["most_different"]
        .as_array()
        .unwrap()
        .iter()
        .map(|h| h["image"].as_str().unwrap().to_string())
        .collect();
    let mut exp: Vec<String> = want["most_different"]
        .as_array()
        .unwrap()
        .iter()
        .map(|h| h.as_str().unwrap().to_string())
        .collect();
    for (h, m) in r["most_different"]
        .as_array()
        .unwrap()
        .iter()
        .zip(want["most_different_max"].as_array().unwrap())
    {
        assert!(close(&h["max_abs"], m));
    }
    got.sort();
    exp.sort();
    assert_eq!(got, exp);
}

/// The server's resident set size now, KiB (VmRSS).
fn rss_kib(pid: u32) -> u64 {
    let t = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap();
    t.lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .unwrap()
}

/// No request can stall, kill or bloat the server (issue 34): under `ulimit -n 1024`,
/// while one client withholds a body it announced (with and without the token), one
/// sends a `Content-Length` of 2⁶⁴ − 1, one an endless 1 MiB header line, and 900 sit
/// idle, a request with the token is answered within 2 s, the server stays under 200 MB
/// and is alive afterwards.
#[cfg(target_os = "linux")]
#[test]
fn no_request_can_stall_kill_or_bloat_the_server() {
    use std::time::{Duration, Instant};
    // This process opens a thousand sockets too: its own soft limit up to the hard one.
    unsafe {
        let mut r: libc::rlimit = std::mem::zeroed();
        libc::getrlimit(libc::RLIMIT_NOFILE, &mut r);
        r.rlim_cur = r.rlim_max.min(8192);
        libc::setrlimit(libc::RLIMIT_NOFILE, &r);
    }
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("c.csv");
    let mut sh = Command::new("sh");
    sh.arg("-c")
        .arg("ulimit -n 1024 && exec \"$0\" \"$@\"")
        .arg(crate::support::bin_path());
    let s = start_with(sh, &csv, &[]);
    let (port, t) = (s.port, s.token.clone());
    let connect = || TcpStream::connect(("127.0.0.1", port)).unwrap();
    let mut held = Vec::new();
    // A POST from another Host announcing 60,000 bytes, then nothing.
    let mut c = connect();
    write!(
        c,
        "POST /api/save HTTP/1.1\r\nHost: evil.com\r\nContent-Length: 60000\r\n\r\n"
    )
    .unwrap();
    held.push(c);
    // The same with the token and this Host (admitted, then its body never comes).
    let mut c = connect();
    write!(
        c,
        "POST /api/save?t={t} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nOrigin: http://127.0.0.1:{port}\r\n\
         Content-Type: application/json\r\nContent-Length: 60000\r\n\r\n{{"
    )
    .unwrap();
    held.push(c);
    // 2^64 - 1 bytes announced, no token.
    let mut c = connect();
    write!(c, "POST /api/save HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nContent-Length: 18446744073709551615\r\n\r\n").unwrap();
    held.push(c);
    // A 1 MiB header line without its end.
    let mut c = connect();
    c.set_write_timeout(Some(Duration::from_secs(5))).unwrap();
    let _ = write!(c, "GET / HTTP/1.1\r\nX-Long: ");
    let _ = c.write_all(&vec![b'a'; 1 << 20]);
    held.push(c);
    // 900 idle connections.
    for _ in 0..900 {
        held.push(connect());
    }
    std::thread::sleep(Duration::from_millis(300));
    let asked = Instant::now();
    let (status, body) = http(port, "GET", &format!("/api/queue?t={t}"), None, b"");
    let took = asked.elapsed();
    assert_eq!(status, 200);
    assert!(json(&body)["items"]
        .as_array()
        .is_some_and(|a| !a.is_empty()));
    assert!(took < Duration::from_secs(2), "answered in {took:?}");
    let rss = rss_kib(s.child.id());
    eprintln!("answered in {took:?} beside 904 hostile connections; server RSS {rss} KiB");
    assert!(rss < 200 * 1024, "RSS {rss} KiB");
    drop(held);
    std::thread::sleep(Duration::from_millis(200));
    let (status, _) = http(port, "GET", &format!("/api/queue?t={t}"), None, b"");
    assert_eq!(status, 200, "alive afterwards");
    let mut s = s;
    assert!(s.child.try_wait().unwrap().is_none(), "still running");
}

/// A POST from another origin, or without a JSON type, or with two Hosts, writes
/// nothing even with the token.
#[test]
fn a_cross_origin_post_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("c.csv");
    let s = start(&csv, &[]);
    let (port, t) = (s.port, s.token.clone());
    let (_, q) = get(&s, &format!("/api/queue?t={t}"));
    let item = &json(&q)["items"][0];
    let body = save_body(item, 0, 1.0, "save");
    let raw = |head: String| {
        let mut c = TcpStream::connect(("127.0.0.1", port)).unwrap();
        write!(
            c,
            "{head}Content-Length: {}\r\nConnection: close\r\n\r\n",
            body.len()
        )
        .unwrap();
        c.write_all(&body).unwrap();
        let mut out = Vec::new();
        c.read_to_end(&mut out).unwrap();
        String::from_utf8_lossy(&out)
            .split_whitespace()
            .nth(1)
            .unwrap()
            .to_string()
    };
    let base = format!("POST /api/save?t={t} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\n");
    for (what, head) in [
        ("evil Origin, text/plain", format!("{base}Origin: http://evil.com\r\nContent-Type: text/plain\r\n")),
        ("evil Origin, JSON", format!("{base}Origin: http://evil.com\r\nContent-Type: application/json\r\n")),
        ("no Origin, cross-site", format!("{base}Sec-Fetch-Site: cross-site\r\nContent-Type: application/json\r\n")),
        ("no Origin at all", format!("{base}Content-Type: application/json\r\n")),
        ("text/plain from the page", format!("{base}Origin: http://127.0.0.1:{port}\r\nContent-Type: text/plain\r\n")),
        ("two Hosts", format!("{base}Host: 127.0.0.1:{port}\r\nOrigin: http://127.0.0.1:{port}\r\nContent-Type: application/json\r\n")),
    ] {
        let status = raw(head);
        assert!(status == "403" || status == "415", "{what}: {status}");
        let rows = std::fs::read_to_string(&csv).unwrap_or_default();
        assert!(rows.lines().count() <= 1, "{what}: written: {rows}");
    }
    // The page's own request is written.
    let (status, _) = http(port, "POST", &format!("/api/save?t={t}"), None, &body);
    assert_eq!(status, 200);
    assert_eq!(std::fs::read_to_string(&csv).unwrap().lines().count(), 2);
}

/// Each head's decision carries a version: a save naming a version the server has moved
/// past (another tab saved) is refused with 409, showing the other decision, and writes
/// nothing; `clear` makes a head "not decided" again (undo).
#[test]
fn a_save_over_a_decision_not_seen_is_refused_and_clear_undoes() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("c.csv");
    let s = start(&csv, &[]);
    let t = s.token.clone();
    let (_, q) = get(&s, &format!("/api/queue?t={t}"));
    let item = json(&q)["items"][0].clone();
    let (_, d) = get(&s, &format!("/api/item?i=0&t={t}"));
    let seen = json(&d)["version"].as_u64().unwrap();
    let with_version = |delta: f64, action: &str, version: u64| {
        let mut v: serde_json::Value =
            serde_json::from_slice(&save_body(&item, 0, delta, action)).unwrap();
        v["version"] = version.into();
        serde_json::to_vec(&v).unwrap()
    };
    // Tab B saves first, from the same version.
    let (status, body) = http(
        s.port,
        "POST",
        &format!("/api/save?t={t}"),
        None,
        &with_version(5.0, "save", seen),
    );
    assert_eq!(status, 200);
    let after = json(&body)["version"].as_u64().unwrap();
    assert_eq!(after, seen + 1);
    let written = std::fs::read_to_string(&csv).unwrap();
    // Tab A, still at the old version: refused, both shown, nothing written.
    let (status, body) = http(
        s.port,
        "POST",
        &format!("/api/save?t={t}"),
        None,
        &with_version(-5.0, "save", seen),
    );
    assert_eq!(status, 409);
    let v = json(&body);
    assert_eq!(v["conflict"], true);
    let stored_yaw = item["stored"]["yaw"].as_f64().unwrap();
    assert_eq!(v["theirs"]["yaw"].as_f64().unwrap(), stored_yaw + 5.0);
    assert_eq!(v["yours"]["yaw"].as_f64().unwrap(), stored_yaw - 5.0);
    assert_eq!(
        std::fs::read_to_string(&csv).unwrap(),
        written,
        "nothing written"
    );
    // Clear (undo) at the current version: not decided again.
    let (status, body) = http(
        s.port,
        "POST",
        &format!("/api/save?t={t}"),
        None,
        &with_version(0.0, "clear", after),
    );
    assert_eq!(status, 200, "{}", String::from_utf8_lossy(&body));
    assert_eq!(json(&body)["done"], 0);
    assert_eq!(
        std::fs::read_to_string(&csv).unwrap().lines().count(),
        1,
        "header only"
    );
}

/// A file whose name is not UTF-8 cannot be listed, so a copy would silently lack it:
/// `apply` refuses, naming it, and writes nothing.
#[cfg(unix)]
#[test]
fn apply_refuses_a_release_holding_a_name_that_is_not_utf8() {
    use std::os::unix::ffi::OsStrExt;
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path().join("Bengal-HP_RU");
    crate::support::copy_tree(&mini(), &root);
    let odd = root
        .join("train")
        .join(std::ffi::OsStr::from_bytes(b"notes_\xff\xfe.txt"));
    std::fs::write(&odd, b"the annotator's notes").unwrap();
    let (corrections, _) = corrections_for(dir.path());
    let out = dir.path().join("fixed");
    let o = bin()
        .arg("apply")
        .arg(&root)
        .arg(&corrections)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("not UTF-8") && stderr.contains("notes_"),
        "{stderr}"
    );
    assert!(!out.exists(), "nothing written");
}
