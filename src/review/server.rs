//! The review page's local web server (feature `review`, on hyper and tokio).
//!
//! It listens on 127.0.0.1 only and answers a request only when it carries the
//! session's token (`?t=TOKEN`, 256 random bits, printed in the URL) and a
//! `Host` of this address: anything else gets 403, so another local user, a
//! web page in the browser (DNS rebinding) or a guessed URL reads nothing.
//! It serves the page's embedded assets, a JSON API over the queue, and the
//! release's head images named exactly as the release lists them, nothing
//! else (no path is ever joined to a folder). Connections are served
//! concurrently and the session one request at a time; a save answers success
//! only after the corrections file is on disk ([`CorrectionsFile::save`]). What
//! no request can do to the server is in [`http`].
//!
//! (About 870 lines besides its tests, on purpose: the routes, the token check and
//! the request bounds are one security boundary, kept in one file to be read as
//! one; the page's assets are in `assets/review/`, the saves in `corrections`.)

use serde::{Deserialize, Serialize};

use super::corrections::{utc_now, Correction, CorrectionsFile, Status};
use super::queue::{rederive_one, QueueItem};
use crate::error::{Error, Result};
use crate::figures::overlay::{axis_ends, axis_length, axis_origin};
use crate::release::schema::Schema;
use crate::release::Release;
use crate::sample::{Annotation, BBox, Split};
use crate::vocab::pose::EulerAngles;

/// The page.
pub(crate) const INDEX_HTML: &str = include_str!("../../assets/review/index.html");
/// Its script.
pub(crate) const REVIEW_JS: &str = include_str!("../../assets/review/review.js");
/// Its style sheet.
pub(crate) const REVIEW_CSS: &str = include_str!("../../assets/review/review.css");

/// The longer side the page draws a head at, pixels (the canvas's size; `show
/// --upscale` of the same number draws the same geometry).
pub(crate) const DEFAULT_SIDE: u32 = 560;
/// The largest request body read, bytes.
pub(crate) const MAX_BODY_BYTES: u64 = 64 * 1024;

/// A response: status, content type, body.
#[derive(Debug, Clone, PartialEq)]
pub struct Reply {
    /// HTTP status.
    pub status: u16,
    /// Content-Type.
    pub content_type: &'static str,
    /// Body.
    pub body: Vec<u8>,
}

impl Reply {
    fn json<T: Serialize>(v: &T) -> Reply {
        match serde_json::to_vec(v) {
            Ok(body) => Reply {
                status: 200,
                content_type: "application/json",
                body,
            },
            Err(e) => Reply::error(500, &e.to_string()),
        }
    }

    fn error(status: u16, message: &str) -> Reply {
        Reply {
            status,
            content_type: "application/json",
            body: serde_json::to_vec(&serde_json::json!({ "ok": false, "error": message }))
                .unwrap_or_default(),
        }
    }

    fn text(status: u16, content_type: &'static str, body: impl Into<Vec<u8>>) -> Reply {
        Reply {
            status,
            content_type,
            body: body.into(),
        }
    }
}

/// A review session: the release, the queue, the corrections file.
pub struct Review {
    release: Release,
    schema: Schema,
    queue: Vec<QueueItem>,
    file: CorrectionsFile,
    annotator: String,
    token: String,
    side: u32,
    /// The `Host` values accepted (set by [`Review::serve`] from the bound port).
    hosts: Vec<String>,
    /// Each head's decision version: how many times this server changed it. A save
    /// names the version its page saw; one over a decision it has not seen (another
    /// tab's) is refused, showing both.
    versions: std::collections::HashMap<(Split, String), u64>,
}

/// One queue entry as the page sees it.
#[derive(Debug, Serialize)]
struct QueueEntry<'a> {
    split: Split,
    image: &'a str,
    stored: Option<EulerAngles>,
    disagreement: Option<f64>,
    status: Option<Status>,
}

/// What the page draws for one head, in the canvas's pixels.
#[derive(Debug, Serialize)]
struct Detail {
    index: usize,
    split: Split,
    image: String,
    image_url: String,
    width: u32,
    height: u32,
    canvas: (u32, u32),
    landmarks: Vec<[f64; 2]>,
    bbox: Option<[f64; 4]>,
    origin: (f64, f64),
    length: f64,
    stored: Option<EulerAngles>,
    stored_ends: Option<[(f64, f64); 3]>,
    derived: Option<EulerAngles>,
    derived_error: Option<String>,
    decision: Option<Correction>,
    /// The decision's version (see [`Review`]'s `versions`).
    version: u64,
}

/// What the page sends to save a decision.
#[derive(Debug, Deserialize)]
struct SaveRequest {
    i: usize,
    split: Split,
    image: String,
    pitch: Option<f64>,
    yaw: Option<f64>,
    roll: Option<f64>,
    /// `save` (kept or corrected, decided by comparing with the stored angles),
    /// `exclude`, or `clear` (forget the decision: "not decided" again, for undo).
    action: String,
    #[serde(default)]
    note: String,
    /// The version of the head's decision the page saw; `None`: not checked.
    #[serde(default)]
    version: Option<u64>,
}

/// A new random token: 32 bytes from the operating system's generator, as hex.
pub(crate) fn new_token() -> String {
    let mut b = [0u8; 32];
    rand::TryRngCore::try_fill_bytes(&mut rand::rngs::OsRng, &mut b)
        .unwrap_or_else(|_| rand::RngCore::fill_bytes(&mut rand::rng(), &mut b));
    hex::encode(b)
}

/// Percent-decodes a URL component (`+` is a space).
pub(crate) fn percent_decode(s: &str) -> Option<String> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        match b[i] {
            b'%' => {
                let h = std::str::from_utf8(b.get(i + 1..i + 3)?).ok()?;
                out.push(u8::from_str_radix(h, 16).ok()?);
                i += 3;
            }
            b'+' => {
                out.push(b' ');
                i += 1;
            }
            c => {
                out.push(c);
                i += 1;
            }
        }
    }
    String::from_utf8(out).ok()
}

/// Splits a request target into its path and its decoded query pairs.
fn split_url(url: &str) -> (String, Vec<(String, String)>) {
    let (path, query) = url.split_once('?').unwrap_or((url, ""));
    let pairs = query
        .split('&')
        .filter(|p| !p.is_empty())
        .filter_map(|p| {
            let (k, v) = p.split_once('=').unwrap_or((p, ""));
            Some((percent_decode(k)?, percent_decode(v)?))
        })
        .collect();
    (percent_decode(path).unwrap_or_default(), pairs)
}

fn same_secret(a: &str, b: &str) -> bool {
    a.len() == b.len()
        && a.bytes()
            .zip(b.bytes())
            .fold(0u8, |acc, (x, y)| acc | (x ^ y))
            == 0
}

/// The canvas size a `w` × `h` image is drawn at, the longer side `side`
/// (rounded as `show::fit` rounds).
pub(crate) fn canvas_size(w: u32, h: u32, side: u32) -> (u32, u32) {
    let long = w.max(h);
    if long == 0 || long == side {
        return (w, h);
    }
    let k = f64::from(side) / f64::from(long);
    (
        ((f64::from(w) * k).round() as u32).clamp(1, side),
        ((f64::from(h) * k).round() as u32).clamp(1, side),
    )
}

/// The annotation scaled to a canvas of `cw` × `ch` (as `show::fit` scales it).
pub(crate) fn scale_annotation(
    ann: &Annotation,
    (w, h): (u32, u32),
    (cw, ch): (u32, u32),
) -> Annotation {
    let (kx, ky) = (
        f64::from(cw) / f64::from(w.max(1)),
        f64::from(ch) / f64::from(h.max(1)),
    );
    let mut a = ann.clone();
    a.landmarks = ann
        .landmarks
        .iter()
        .map(|p| [p[0] * kx, p[1] * ky, p[2] * kx])
        .collect();
    a.mesh = None;
    a.bbox = ann.bbox.map(|b| BBox {
        x1: b.x1 * kx,
        y1: b.y1 * ky,
        x2: b.x2 * kx,
        y2: b.y2 * ky,
    });
    a
}

impl Review {
    /// A session over `queue`, saving into `file` as `annotator`.
    pub fn new(
        release: Release,
        schema: Schema,
        queue: Vec<QueueItem>,
        file: CorrectionsFile,
        annotator: String,
    ) -> Result<Self> {
        if queue.is_empty() {
            return Err(crate::error::OptionError::NoHeadToReview.into());
        }
        if annotator.chars().count() > super::corrections::MAX_ANNOTATOR_CHARS
            || annotator.chars().any(char::is_control)
        {
            return Err(crate::error::OptionError::AnnotatorName {
                name: crate::render::escape(&annotator),
                max: super::corrections::MAX_ANNOTATOR_CHARS,
            }
            .into());
        }
        Ok(Self {
            release,
            schema,
            queue,
            file,
            annotator,
            token: new_token(),
            side: DEFAULT_SIDE,
            hosts: Vec::new(),
            versions: Default::default(),
        })
    }

    /// The session's token.
    pub fn token(&self) -> &str {
        &self.token
    }

    /// The number of heads in the queue.
    pub fn len(&self) -> usize {
        self.queue.len()
    }

    /// True when the queue is empty (never, for a session that was made).
    pub fn is_empty(&self) -> bool {
        self.queue.is_empty()
    }

    /// How many heads of the queue the corrections file already decides.
    pub fn done(&self) -> usize {
        self.queue
            .iter()
            .filter(|q| self.file.rows().get(q.split, &q.image).is_some())
            .count()
    }

    /// Where the page starts: the first head not yet decided (the first head
    /// when all are).
    pub(crate) fn resume_at(&self) -> usize {
        self.queue
            .iter()
            .position(|q| self.file.rows().get(q.split, &q.image).is_none())
            .unwrap_or(0)
    }

    /// Accepts these `Host` header values (e.g. `127.0.0.1:PORT`).
    pub(crate) fn allow_hosts(&mut self, hosts: Vec<String>) {
        self.hosts = hosts;
    }

    /// Answers one request: `method`, the request target `url`, the `Host`
    /// header and the body.
    pub fn handle(&mut self, method: &str, url: &str, host: Option<&str>, body: &[u8]) -> Reply {
        let (path, query) = split_url(url);
        let q = |k: &str| query.iter().find(|(n, _)| n == k).map(|(_, v)| v.as_str());
        let host_ok =
            self.hosts.is_empty() || host.is_some_and(|h| self.hosts.iter().any(|a| a == h));
        if !host_ok || !q("t").is_some_and(|t| same_secret(t, &self.token)) {
            return Reply::text(
                403,
                "text/plain; charset=utf-8",
                "403 forbidden: this URL needs the token the review printed\n",
            );
        }
        match (method, path.as_str()) {
            ("GET", "/") => Reply::text(
                200,
                "text/html; charset=utf-8",
                INDEX_HTML.replace("__TOKEN__", &self.token),
            ),
            ("GET", "/review.js") => Reply::text(200, "text/javascript; charset=utf-8", REVIEW_JS),
            ("GET", "/review.css") => Reply::text(200, "text/css; charset=utf-8", REVIEW_CSS),
            ("GET", "/api/queue") => self.queue_json(),
            ("GET", "/api/item") => match q("i").and_then(|i| i.parse::<usize>().ok()) {
                Some(i) if i < self.queue.len() => self.detail(i),
                _ => Reply::error(404, "no such queue position"),
            },
            ("GET", "/image") => {
                let split = q("split").and_then(|s| s.parse::<Split>().ok());
                match (split, q("name")) {
                    (Some(s), Some(name)) => self.image(s, name),
                    _ => Reply::error(404, "no such image"),
                }
            }
            ("POST", "/api/save") => self.save(body),
            _ => Reply::error(404, "not found"),
        }
    }

    fn queue_json(&self) -> Reply {
        let items: Vec<QueueEntry> = self
            .queue
            .iter()
            .map(|q| QueueEntry {
                split: q.split,
                image: &q.image,
                stored: q.stored,
                disagreement: q.disagreement,
                status: self.file.rows().get(q.split, &q.image).map(|c| c.status),
            })
            .collect();
        Reply::json(&serde_json::json!({
            "annotator": self.annotator,
            "corrections": self.file.path().display().to_string(),
            "release": self.release.location(),
            "total": self.queue.len(),
            "done": self.done(),
            "resume": self.resume_at(),
            "items": items,
        }))
    }

    fn image(&self, split: Split, name: &str) -> Reply {
        let listed = self
            .release
            .files(split)
            .images
            .binary_search_by(|i| i.as_str().cmp(name))
            .is_ok();
        if !listed {
            return Reply::error(404, "no such head image in the release");
        }
        let content_type = if crate::vocab::names::has_extension(name, &["png"]) {
            "image/png"
        } else if crate::vocab::names::has_extension(name, &["jpg", "jpeg"]) {
            "image/jpeg"
        } else {
            "application/octet-stream"
        };
        match self.release.read(&self.release.image_path(split, name)) {
            Ok(bytes) => Reply::text(200, content_type, bytes.into_vec()),
            Err(e) => Reply::error(500, &e.to_string()),
        }
    }

    fn detail(&self, i: usize) -> Reply {
        let item = &self.queue[i];
        let (split, image) = (item.split, item.image.as_str());
        let sample = match self.release.sample(split, image, &self.schema) {
            Ok(s) => s,
            Err(e) => return Reply::error(500, &e.to_string()),
        };
        let (w, h) = match self.release.image_size(split, image) {
            Ok(s) => s,
            Err(e) => return Reply::error(500, &e.to_string()),
        };
        let canvas = canvas_size(w, h, self.side);
        let drawn = scale_annotation(&sample.annotation, (w, h), canvas);
        let origin = axis_origin(&drawn, canvas.0, canvas.1);
        let length = axis_length(&drawn, canvas.0, canvas.1);
        let stored = sample.annotation.pose;
        let (derived, derived_error) = match rederive_one(&self.release, &self.schema, split, image)
        {
            Ok(d) => (Some(d), None),
            Err(e) => (None, Some(e.to_string())),
        };
        let url = format!(
            "/image?split={split}&name={}&t={}",
            encode(image),
            self.token
        );
        Reply::json(&Detail {
            index: i,
            split,
            image: image.to_string(),
            image_url: url,
            width: w,
            height: h,
            canvas,
            landmarks: drawn.landmarks.iter().map(|p| [p[0], p[1]]).collect(),
            bbox: drawn.bbox.map(|b| [b.x1, b.y1, b.x2, b.y2]),
            origin,
            length,
            stored,
            stored_ends: stored.map(|p| axis_ends(&p, origin, length)),
            derived,
            derived_error,
            decision: self.file.rows().get(split, image).cloned(),
            version: self.version_of(split, image),
        })
    }

    fn version_of(&self, split: Split, image: &str) -> u64 {
        self.versions
            .get(&(split, image.to_string()))
            .copied()
            .unwrap_or(0)
    }

    fn save(&mut self, body: &[u8]) -> Reply {
        let req: SaveRequest = match serde_json::from_slice(body) {
            Ok(r) => r,
            Err(e) => return Reply::error(400, &format!("bad save request: {e}")),
        };
        let Some(item) = self.queue.get(req.i) else {
            return Reply::error(400, "no such queue position");
        };
        if item.split != req.split || item.image != req.image {
            return Reply::error(400, "the head named is not the one at that queue position");
        }
        let key = (item.split, item.image.clone());
        let current = self.version_of(item.split, &item.image);
        if req.version.is_some_and(|v| v != current) {
            // Another tab decided this head since this page loaded it: nothing is
            // written, and both decisions are shown.
            let theirs = self.file.rows().get(item.split, &item.image).cloned();
            return Reply {
                status: 409,
                content_type: "application/json",
                body: serde_json::to_vec(&serde_json::json!({
                    "ok": false,
                    "conflict": true,
                    "error": "this head was decided in another tab since this page showed it; \
                              nothing was saved",
                    "theirs": theirs,
                    "yours": {"action": req.action, "pitch": req.pitch, "yaw": req.yaw, "roll": req.roll},
                    "version": current,
                }))
                .unwrap_or_default(),
            };
        }
        if req.action == "clear" {
            let (split, image) = (item.split, item.image.clone());
            return match self.file.clear(split, &image) {
                Ok(_) => {
                    *self.versions.entry(key).or_insert(0) += 1;
                    Reply::json(&serde_json::json!({
                        "ok": true,
                        "row": null,
                        "done": self.done(),
                        "version": self.version_of(split, &image),
                    }))
                }
                Err(e) => Reply::error(500, &e.to_string()),
            };
        }
        let (mut pitch, mut yaw, mut roll) = (req.pitch, req.yaw, req.roll);
        let status = match req.action.as_str() {
            "exclude" => Status::Excluded,
            "save" => {
                let mine = match (pitch, yaw, roll) {
                    (Some(p), Some(y), Some(r)) => EulerAngles::new(p, y, r),
                    _ => return Reply::error(400, "a save needs pitch, yaw and roll"),
                };
                // The stored angles sent back unchanged (a JSON round trip may
                // move the last bit): kept, with the stored values exactly.
                match item.stored {
                    Some(s) if same_angles(&s, &mine) => {
                        (pitch, yaw, roll) = (Some(s.pitch), Some(s.yaw), Some(s.roll));
                        Status::Kept
                    }
                    Some(s) => {
                        // An axis left as stored keeps the stored bits (a JSON round trip
                        // may move the last one); the changed ones are saved as sent.
                        let keep = |got: f64, stored: f64| {
                            Some(if (got - stored).abs() < 1e-9 {
                                stored
                            } else {
                                got
                            })
                        };
                        (pitch, yaw, roll) = (
                            keep(mine.pitch, s.pitch),
                            keep(mine.yaw, s.yaw),
                            keep(mine.roll, s.roll),
                        );
                        Status::Corrected
                    }
                    None => Status::Corrected,
                }
            }
            other => return Reply::error(400, &format!("unknown action {other:?}")),
        };
        let note: String = req.note.chars().filter(|c| !c.is_control()).collect();
        let row = Correction {
            image: item.image.clone(),
            split: item.split,
            yaw,
            pitch,
            roll,
            status,
            annotator: self.annotator.clone(),
            utc: utc_now(),
            note,
        };
        match self.file.save(row.clone()) {
            Ok(()) => {
                *self.versions.entry(key.clone()).or_insert(0) += 1;
                Reply::json(&serde_json::json!({
                    "ok": true,
                    "row": row,
                    "done": self.done(),
                    "version": self.version_of(key.0, &key.1),
                }))
            }
            Err(e) => Reply::error(
                match e.unhinted() {
                    Error::Review(_) | Error::Options(_) => 400,
                    _ => 500,
                },
                &e.to_string(),
            ),
        }
    }

    /// Listens on `127.0.0.1:port` (0: a free port) and returns the listener and
    /// the page's URL.
    pub fn bind(&mut self, port: u16) -> Result<(std::net::TcpListener, String)> {
        let listener =
            std::net::TcpListener::bind(("127.0.0.1", port)).map_err(|e| Error::Output {
                path: format!("127.0.0.1:{port}"),
                message: format!("cannot listen: {e}"),
            })?;
        let bound = listener.local_addr().map(|a| a.port()).unwrap_or(port);
        self.allow_hosts(vec![
            format!("127.0.0.1:{bound}"),
            format!("localhost:{bound}"),
        ]);
        let url = format!("http://127.0.0.1:{bound}/?t={}", self.token);
        Ok((listener, url))
    }

    /// Serves requests until the process is stopped (see [`http`]).
    pub fn serve(self, listener: std::net::TcpListener) -> Result<()> {
        http::serve(self, listener)
    }
}

/// The HTTP side, on hyper (HTTP/1.1) and tokio: what no request may do to the server.
///
/// - A connection that has not sent its whole header within [`http::HEADER_TIMEOUT`] is
///   closed (hyper's `header_read_timeout`), and a header larger than
///   [`http::MAX_HEADER_BYTES`] is refused (hyper's `max_buf_size`): an endless header
///   line costs that bound, not memory.
/// - Connections are served concurrently (tokio tasks): a client that withholds its
///   body stalls only itself, for at most [`http::BODY_TIMEOUT`].
/// - Exactly one `Host` of this address and the token are checked before any body is
///   read; a POST also needs a same-origin `Origin` (or `Sec-Fetch-Site: same-origin`)
///   and a JSON content type; a `Content-Length` over [`MAX_BODY_BYTES`] is refused
///   unread, and a body is read under that bound (http-body-util's `Limited`).
/// - At most [`http::max_connections`] are open at once (from the open-file limit): one
///   more is closed at once, and an accept error (EMFILE) never stops the listener.
/// - The session is handled in a blocking task: a panic there is a 500 for that
///   request, and the next one is served.
pub(crate) mod http {
    use std::sync::{Arc, Mutex};
    use std::time::Duration;

    use http_body_util::{BodyExt, Full, Limited};
    use hyper::body::{Bytes, Incoming};
    use hyper::header::{HeaderValue, CONTENT_LENGTH, CONTENT_TYPE, HOST, ORIGIN};
    use hyper::{Request, Response, StatusCode};
    use hyper_util::rt::{TokioIo, TokioTimer};

    use super::{Reply, Review, MAX_BODY_BYTES};
    use crate::error::{Error, Result};

    /// A connection's whole request header must arrive within this.
    pub(crate) const HEADER_TIMEOUT: Duration = Duration::from_secs(10);
    /// A request body must arrive within this.
    pub(crate) const BODY_TIMEOUT: Duration = Duration::from_secs(10);
    /// The largest request header read, bytes (hyper's smallest allowed buffer is 8 KiB).
    pub(crate) const MAX_HEADER_BYTES: usize = 16 * 1024;

    /// Connections open at once: the open-file limit less a margin for the release's
    /// files, between 16 and 4,096.
    pub(crate) fn max_connections() -> usize {
        #[cfg(unix)]
        {
            let r = rustix::process::getrlimit(rustix::process::Resource::Nofile);
            if let Some(soft) = r.current {
                return usize::try_from(soft)
                    .unwrap_or(usize::MAX)
                    .saturating_sub(64)
                    .clamp(16, 4096);
            }
            4096
        }
        #[cfg(not(unix))]
        1024
    }

    fn plain(status: StatusCode, text: &'static str) -> Response<Full<Bytes>> {
        let mut r = Response::new(Full::new(Bytes::from_static(text.as_bytes())));
        *r.status_mut() = status;
        r.headers_mut().insert(
            CONTENT_TYPE,
            HeaderValue::from_static("text/plain; charset=utf-8"),
        );
        r
    }

    fn response(reply: Reply) -> Response<Full<Bytes>> {
        let mut r = Response::new(Full::new(Bytes::from(reply.body)));
        *r.status_mut() = StatusCode::from_u16(reply.status).unwrap_or(StatusCode::OK);
        let h = r.headers_mut();
        h.insert(CONTENT_TYPE, HeaderValue::from_static(reply.content_type));
        h.insert("cache-control", HeaderValue::from_static("no-store"));
        h.insert(
            "x-content-type-options",
            HeaderValue::from_static("nosniff"),
        );
        h.insert("referrer-policy", HeaderValue::from_static("no-referrer"));
        h.insert(
            "content-security-policy",
            HeaderValue::from_static(
                "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self'; \
                 connect-src 'self'; base-uri 'none'; form-action 'none'; frame-ancestors 'none'",
            ),
        );
        r
    }

    /// What is checked before a body is read: one allowed `Host`, the token, and for a
    /// POST a same-origin request with a JSON body of a bounded declared length.
    fn admit(
        req: &Request<Incoming>,
        hosts: &[String],
        token: &str,
    ) -> Option<Response<Full<Bytes>>> {
        let forbidden = || {
            Some(plain(
                StatusCode::FORBIDDEN,
                "403 forbidden: this URL needs the token the review printed\n",
            ))
        };
        let mut host_values = req.headers().get_all(HOST).iter();
        let host = match (host_values.next(), host_values.next()) {
            (Some(h), None) => h.to_str().ok(),
            _ => None,
        };
        let Some(host) = host.filter(|h| hosts.iter().any(|a| a == h)) else {
            return forbidden();
        };
        let query = req.uri().query().unwrap_or("");
        let token_ok = super::split_url(&format!("/?{query}"))
            .1
            .iter()
            .any(|(k, v)| k == "t" && super::same_secret(v, token));
        if !token_ok {
            return forbidden();
        }
        if req.method() == hyper::Method::POST {
            let origin = req.headers().get(ORIGIN).and_then(|o| o.to_str().ok());
            let site = req
                .headers()
                .get("sec-fetch-site")
                .and_then(|o| o.to_str().ok());
            let same_origin = match origin {
                Some(o) => o == format!("http://{host}"),
                None => site == Some("same-origin"),
            };
            if !same_origin || site.is_some_and(|s| s != "same-origin") {
                return Some(plain(
                    StatusCode::FORBIDDEN,
                    "403 forbidden: a save must come from the review page itself\n",
                ));
            }
            let json = req
                .headers()
                .get(CONTENT_TYPE)
                .and_then(|c| c.to_str().ok())
                .is_some_and(|c| {
                    c.split(';')
                        .next()
                        .is_some_and(|t| t.trim() == "application/json")
                });
            if !json {
                return Some(plain(
                    StatusCode::UNSUPPORTED_MEDIA_TYPE,
                    "415: a save is application/json\n",
                ));
            }
        }
        let declared = req
            .headers()
            .get(CONTENT_LENGTH)
            .and_then(|v| v.to_str().ok())
            .map(|v| v.trim().parse::<u64>().unwrap_or(u64::MAX));
        if declared.is_some_and(|n| n > MAX_BODY_BYTES) {
            return Some(plain(
                StatusCode::PAYLOAD_TOO_LARGE,
                "413: request too large\n",
            ));
        }
        None
    }

    async fn answer(
        state: Arc<Mutex<Review>>,
        hosts: Arc<Vec<String>>,
        token: Arc<String>,
        req: Request<Incoming>,
    ) -> std::result::Result<Response<Full<Bytes>>, std::convert::Infallible> {
        if let Some(refused) = admit(&req, &hosts, &token) {
            return Ok(refused);
        }
        let method = req.method().as_str().to_string();
        let url = req
            .uri()
            .path_and_query()
            .map(|p| p.as_str().to_string())
            .unwrap_or_else(|| "/".into());
        let host = req
            .headers()
            .get(HOST)
            .and_then(|h| h.to_str().ok())
            .map(str::to_string);
        let limited = Limited::new(req.into_body(), MAX_BODY_BYTES as usize);
        let body = match tokio::time::timeout(BODY_TIMEOUT, limited.collect()).await {
            Err(_) => {
                return Ok(plain(
                    StatusCode::REQUEST_TIMEOUT,
                    "408: the body did not come\n",
                ))
            }
            Ok(Err(_)) => {
                return Ok(plain(
                    StatusCode::PAYLOAD_TOO_LARGE,
                    "413: request too large\n",
                ))
            }
            Ok(Ok(b)) => b.to_bytes(),
        };
        let handled = tokio::task::spawn_blocking(move || {
            // A panic in an earlier request poisons the lock; the session's state is
            // what the files on disk say, so serving on is right.
            let mut review = state.lock().unwrap_or_else(|e| e.into_inner());
            review.handle(&method, &url, host.as_deref(), &body)
        })
        .await;
        Ok(match handled {
            Ok(reply) => response(reply),
            Err(_) => response(Reply::error(
                500,
                "internal error (a bug): this request failed",
            )),
        })
    }

    /// Serves `review` on `listener` until the process is stopped.
    pub(crate) fn serve(review: Review, listener: std::net::TcpListener) -> Result<()> {
        let io = |e: std::io::Error| Error::Output {
            path: "127.0.0.1".into(),
            message: format!("cannot serve: {e}"),
        };
        listener.set_nonblocking(true).map_err(io)?;
        let runtime = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(2)
            .max_blocking_threads(4)
            .enable_all()
            .build()
            .map_err(io)?;
        let hosts = Arc::new(review.hosts.clone());
        let token = Arc::new(review.token.clone());
        let state = Arc::new(Mutex::new(review));
        runtime.block_on(async move {
            let listener = tokio::net::TcpListener::from_std(listener).map_err(io)?;
            let open = Arc::new(tokio::sync::Semaphore::new(max_connections()));
            loop {
                let stream = match listener.accept().await {
                    Ok((s, _)) => s,
                    Err(_) => {
                        // EMFILE and friends: wait for connections to close, go on.
                        tokio::time::sleep(Duration::from_millis(50)).await;
                        continue;
                    }
                };
                let Ok(permit) = open.clone().try_acquire_owned() else {
                    drop(stream);
                    continue;
                };
                let (state, hosts, token) = (state.clone(), hosts.clone(), token.clone());
                tokio::spawn(async move {
                    let service = hyper::service::service_fn(move |req| {
                        answer(state.clone(), hosts.clone(), token.clone(), req)
                    });
                    let _ = hyper::server::conn::http1::Builder::new()
                        .timer(TokioTimer::new())
                        .header_read_timeout(HEADER_TIMEOUT)
                        .max_buf_size(MAX_HEADER_BYTES)
                        .serve_connection(TokioIo::new(stream), service)
                        .await;
                    drop(permit);
                });
            }
        })
    }
}

/// True when two poses differ by less than 1e-9° on every axis.
fn same_angles(a: &EulerAngles, b: &EulerAngles) -> bool {
    (a.pitch - b.pitch).abs() < 1e-9
        && (a.yaw - b.yaw).abs() < 1e-9
        && (a.roll - b.roll).abs() < 1e-9
}

/// Percent-encodes a URL component.
pub fn encode(s: &str) -> String {
    let mut out = String::new();
    for b in s.bytes() {
        if b.is_ascii_alphanumeric() || b"-_.~".contains(&b) {
            out.push(b as char);
        } else {
            out.push_str(&format!("%{b:02X}"));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn urls_decode() {
        assert_eq!(percent_decode("a%20b+c").as_deref(), Some("a b c"));
        assert_eq!(percent_decode("%E0%A6%9C").as_deref(), Some("জ"));
        assert_eq!(percent_decode("%zz"), None);
        let (p, q) = split_url("/image?split=train&name=a%2F..%2Fb.jpg&t=x");
        assert_eq!(p, "/image");
        assert_eq!(q[1], ("name".into(), "a/../b.jpg".into()));
        assert_eq!(
            percent_decode(&encode("জেলে 27.jpg")).as_deref(),
            Some("জেলে 27.jpg")
        );
    }

    #[test]
    fn canvas_rounds_as_show_fits() {
        assert_eq!(canvas_size(81, 100, 600), (486, 600));
        assert_eq!(canvas_size(400, 200, 100), (100, 50));
        assert_eq!(new_token().len(), 64);
        assert_ne!(new_token(), new_token());
    }
}
