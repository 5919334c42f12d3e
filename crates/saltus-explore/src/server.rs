//! The HTTP side: routes, the page's assets, streamed jobs with cancellation, downloads.
//!
//! Each request is answered in a thread of its own, so a long job never blocks the others. Long
//! jobs (a sweep, a map, a rate sweep) run on a pool of one thread fewer than the machine has
//! (at least one), so that a slider's request always finds a core; they stream newline-delimited
//! JSON (one object a line, HTTP chunked transfer, flushed line by line) and stop when the page
//! asks (`/api/cancel`) or goes away.
//!
//! What is accepted: `GET` of the page's four assets and `/api/info`, and `POST` of JSON
//! (`Content-Type: application/json`, at most [`MAX_BODY`] bytes) to the API routes, whose
//! fields are numbers as text; a `Host` header naming another server (DNS rebinding) is
//! refused. No request names a file: downloads are written into the output directory under
//! names fixed here (`timeseries.png`, `map.csv`, ...).

use crate::api::{self, Failure, Format};
use crate::{Error, Options};
use serde_json::{Value, json};
use std::collections::HashMap;
use std::io::{Read, Write};
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, mpsc};
use std::time::Duration;

/// Largest request body, bytes.
pub const MAX_BODY: usize = 1 << 20;

/// Most requests answered at once (beyond it: 503).
const MAX_IN_FLIGHT: usize = 64;

/// How often a streamed job reports its progress when it has nothing else to say.
const PROGRESS_EVERY: Duration = Duration::from_millis(100);

const INDEX_HTML: &str = include_str!("../assets/index.html");
const APP_JS: &str = include_str!("../assets/app.js");
const PLOT_JS: &str = include_str!("../assets/plot.js");
const STYLE_CSS: &str = include_str!("../assets/style.css");

/// The page may load nothing but this server's assets, and talk to nothing else.
const CSP: &str = "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self' data: \
                   blob:; connect-src 'self'; base-uri 'none'; form-action 'none'; \
                   frame-ancestors 'none'";

/// The last finished result of each long job, by job id (for its downloads).
#[derive(Default)]
struct Finished {
    sweep: Option<(u64, Arc<api::SweepDone>)>,
    map: Option<(u64, Arc<api::MapDone>)>,
    assess: Option<(u64, Arc<api::AssessDone>)>,
    rate_sweep: Option<(u64, Arc<api::AssessSweepDone>)>,
}

struct State {
    scenario: Option<api::ScenarioSource>,
    out_dir: PathBuf,
    port: u16,
    jobs: Mutex<HashMap<u64, Arc<AtomicBool>>>,
    next_id: AtomicU64,
    finished: Mutex<Finished>,
    pool: rayon::ThreadPool,
    in_flight: AtomicUsize,
}

/// The bound server.
pub struct Server {
    http: Arc<tiny_http::Server>,
    state: Arc<State>,
    addr: SocketAddr,
}

impl Server {
    /// Loads the scenario, prepares the output directory, binds.
    pub fn start(o: &Options) -> Result<Server, Error> {
        let scenario = match &o.scenario {
            Some(p) => Some(api::load_scenario(p).map_err(|f| Error::Scenario(f.message))?),
            None => None,
        };
        let out_err = |e: std::io::Error| Error::OutDir {
            path: o.out_dir.display().to_string(),
            message: e.to_string(),
        };
        std::fs::create_dir_all(&o.out_dir).map_err(out_err)?;
        let out_dir = o.out_dir.canonicalize().map_err(out_err)?;
        let probe = out_dir.join(format!(".saltus-explore-probe-{}", std::process::id()));
        std::fs::write(&probe, b"").map_err(out_err)?;
        let _ = std::fs::remove_file(&probe);
        let addr = SocketAddr::new(o.bind, o.port.unwrap_or(0));
        let http = listen(addr)
            .and_then(|l| tiny_http::Server::from_listener(l, None).map_err(std::io::Error::other))
            .map_err(|e| Error::Bind {
                addr: addr.to_string(),
                message: e.to_string(),
            })?;
        let addr = http.server_addr().to_ip().ok_or_else(|| Error::Bind {
            addr: addr.to_string(),
            message: "not an IP address".into(),
        })?;
        let threads = std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(2)
            .saturating_sub(1)
            .max(1);
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|i| format!("saltus-explore-job-{i}"))
            .build()
            .map_err(|e| Error::Bind {
                addr: addr.to_string(),
                message: format!("cannot start the job threads: {e}"),
            })?;
        Ok(Server {
            http: Arc::new(http),
            state: Arc::new(State {
                scenario,
                out_dir,
                port: addr.port(),
                jobs: Mutex::new(HashMap::new()),
                next_id: AtomicU64::new(1),
                finished: Mutex::new(Finished::default()),
                pool,
                in_flight: AtomicUsize::new(0),
            }),
            addr,
        })
    }

    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    pub fn out_dir(&self) -> &Path {
        &self.state.out_dir
    }

    /// Answers every request in a thread of its own, until the process ends.
    pub fn run(self) {
        loop {
            let request = match self.http.recv() {
                Ok(r) => r,
                Err(_) => continue,
            };
            let state = Arc::clone(&self.state);
            if state.in_flight.fetch_add(1, Ordering::SeqCst) >= MAX_IN_FLIGHT {
                state.in_flight.fetch_sub(1, Ordering::SeqCst);
                let _ = request.respond(plain(503, "busy: too many requests at once"));
                continue;
            }
            std::thread::spawn(move || {
                // A bug must not take the server down: the request's thread ends, the page gets
                // no answer to that request and says so, the others go on.
                let _ = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    handle(&state, request)
                }));
                state.in_flight.fetch_sub(1, Ordering::SeqCst);
            });
        }
    }
}

/// A listening socket on `addr` with `TCP_NODELAY` set, which the connections it accepts inherit
/// (so that no reply waits on Nagle's algorithm; see the dependency note in Cargo.toml).
fn listen(addr: SocketAddr) -> std::io::Result<std::net::TcpListener> {
    use socket2::{Domain, Protocol, Socket, Type};
    let socket = Socket::new(Domain::for_address(addr), Type::STREAM, Some(Protocol::TCP))?;
    socket.set_reuse_address(true)?;
    socket.set_tcp_nodelay(true)?;
    socket.bind(&addr.into())?;
    socket.listen(128)?;
    Ok(socket.into())
}

fn header(name: &str, value: &str) -> tiny_http::Header {
    tiny_http::Header::from_bytes(name.as_bytes(), value.as_bytes())
        .unwrap_or_else(|_| tiny_http::Header::from_bytes(&b"X-Bad"[..], &b"1"[..]).unwrap())
}

type Reply = tiny_http::Response<std::io::Cursor<Vec<u8>>>;

/// Every reply but a stream: its length sent (`Content-Length`; tiny_http would switch a body
/// above 32 KiB to chunked transfer in 8 KiB chunks, which costs a browser's fetch tens of
/// milliseconds), and the headers that keep the page to itself.
fn with_common(r: Reply) -> Reply {
    r.with_chunked_threshold(usize::MAX)
        .with_header(header("Cache-Control", "no-store"))
        .with_header(header("X-Content-Type-Options", "nosniff"))
        .with_header(header("Content-Security-Policy", CSP))
        .with_header(header("Referrer-Policy", "no-referrer"))
}

fn plain(status: u16, text: &str) -> Reply {
    with_common(
        tiny_http::Response::from_data(text.as_bytes().to_vec())
            .with_status_code(status)
            .with_header(header("Content-Type", "text/plain; charset=utf-8")),
    )
}

fn json_reply(status: u16, v: &Value) -> Reply {
    with_common(
        tiny_http::Response::from_data(serde_json::to_vec(v).unwrap_or_default())
            .with_status_code(status)
            .with_header(header("Content-Type", "application/json")),
    )
}

fn failure(f: &Failure) -> Reply {
    json_reply(400, &f.to_json())
}

fn asset(body: &str, kind: &str) -> Reply {
    with_common(
        tiny_http::Response::from_data(body.as_bytes().to_vec())
            .with_header(header("Content-Type", kind)),
    )
}

fn header_value<'a>(r: &'a tiny_http::Request, name: &str) -> Option<&'a str> {
    r.headers()
        .iter()
        .find(|h| h.field.as_str().as_str().eq_ignore_ascii_case(name))
        .map(|h| h.value.as_str())
}

/// Reads a JSON body (at most [`MAX_BODY`] bytes, `Content-Type: application/json`).
fn body(r: &mut tiny_http::Request) -> Result<Value, Failure> {
    let bad = |m: &str| Failure {
        field: None,
        message: m.to_string(),
    };
    let json_type = header_value(r, "Content-Type")
        .is_some_and(|v| v.split(';').next().unwrap_or("").trim() == "application/json");
    if !json_type {
        return Err(bad("the body must be application/json"));
    }
    let mut buf = Vec::new();
    r.as_reader()
        .take(MAX_BODY as u64 + 1)
        .read_to_end(&mut buf)
        .map_err(|e| bad(&format!("cannot read the request: {e}")))?;
    if buf.len() > MAX_BODY {
        return Err(bad("the request is too large"));
    }
    let v: Value = serde_json::from_slice(&buf).map_err(|e| bad(&format!("not JSON: {e}")))?;
    if !v.is_object() {
        return Err(bad("the body must be a JSON object"));
    }
    Ok(v)
}

fn handle(state: &Arc<State>, mut request: tiny_http::Request) {
    // A page served by another name (DNS rebinding) is not ours: the Host must be an IP
    // address or `localhost`, with this server's port.
    let host_ok = header_value(&request, "Host").is_some_and(|h| host_ok(h, state.port));
    if !host_ok {
        let _ = request.respond(plain(403, "unknown Host"));
        return;
    }
    let path = request.url().split('?').next().unwrap_or("").to_string();
    let get = *request.method() == tiny_http::Method::Get;
    let post = *request.method() == tiny_http::Method::Post;
    let reply = match (get, post, path.as_str()) {
        (true, _, "/" | "/index.html") => asset(INDEX_HTML, "text/html; charset=utf-8"),
        (true, _, "/app.js") => asset(APP_JS, "text/javascript; charset=utf-8"),
        (true, _, "/plot.js") => asset(PLOT_JS, "text/javascript; charset=utf-8"),
        (true, _, "/style.css") => asset(STYLE_CSS, "text/css; charset=utf-8"),
        (true, _, "/api/info") => json_reply(200, &info(state)),
        (
            _,
            true,
            "/api/simulate" | "/api/lyapunov" | "/api/assess" | "/api/cancel" | "/api/download",
        ) => {
            let req = match body(&mut request) {
                Ok(v) => v,
                Err(f) => {
                    let _ = request.respond(failure(&f));
                    return;
                }
            };
            match path.as_str() {
                "/api/simulate" => match api::simulate(&req) {
                    Ok(v) => json_reply(200, &v),
                    Err(f) => failure(&f),
                },
                "/api/lyapunov" => match api::lyapunov(&req) {
                    Ok(v) => json_reply(200, &v),
                    Err(f) => failure(&f),
                },
                "/api/assess" => assess(state, &req),
                "/api/cancel" => cancel(state, &req),
                _ => download(state, &req),
            }
        }
        (_, true, "/api/sweep" | "/api/map" | "/api/rate-sweep") => {
            let req = match body(&mut request) {
                Ok(v) => v,
                Err(f) => {
                    let _ = request.respond(failure(&f));
                    return;
                }
            };
            match path.as_str() {
                "/api/sweep" => sweep(state, request, &req),
                "/api/map" => map(state, request, &req),
                _ => rate_sweep(state, request, &req),
            }
            return;
        }
        (false, false, _) => plain(405, "method not allowed"),
        _ => plain(404, "not found"),
    };
    let _ = request.respond(reply);
}

/// Whether a `Host` header names this server: an IP literal (`127.0.0.1`, `[::1]`, the address
/// of a server bound to all interfaces) or `localhost`, and `port`. A domain name that resolves
/// here (DNS rebinding) is refused.
fn host_ok(host: &str, port: u16) -> bool {
    let Some((name, p)) = host.rsplit_once(':') else {
        return false;
    };
    let name = name.trim_start_matches('[').trim_end_matches(']');
    p.parse::<u16>() == Ok(port)
        && (name.eq_ignore_ascii_case("localhost") || name.parse::<std::net::IpAddr>().is_ok())
}

fn info(state: &State) -> Value {
    json!({
        "scenario": state.scenario.as_ref().map(|s| s.defaults()),
        "out_dir": state.out_dir.display().to_string(),
        "section_periods": api::SECTION_PERIODS,
    })
}

fn assess(state: &State, req: &Value) -> Reply {
    let Some(sc) = &state.scenario else {
        return failure(&Failure {
            field: None,
            message: "no scenario: start with `saltus explore SCENARIO`".into(),
        });
    };
    match sc.assess(req) {
        Ok((mut v, done)) => {
            let id = state.next_id.fetch_add(1, Ordering::SeqCst);
            lock(&state.finished).assess = Some((id, Arc::new(done)));
            v["job"] = json!(id);
            json_reply(200, &v)
        }
        Err(f) => failure(&f),
    }
}

fn cancel(state: &State, req: &Value) -> Reply {
    let id = req.get("job").and_then(Value::as_u64);
    match id.and_then(|id| lock(&state.jobs).get(&id).cloned()) {
        Some(flag) => {
            flag.store(true, Ordering::SeqCst);
            json_reply(200, &json!({"cancelled": id}))
        }
        None => json_reply(200, &json!({"cancelled": Value::Null})),
    }
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

// ---------------------------------------------------------------------------------------------
// Streamed jobs.
// ---------------------------------------------------------------------------------------------

/// The payload of the unwinding that stops a cancelled job (`resume_unwind`: no panic hook
/// prints it), caught in [`Stream::run`].
struct Cancelled;

/// A streamed response: chunked transfer written by hand on the connection, flushed line by line
/// (tiny_http's own chunked writer buffers 8 KiB, which would hold progress back).
struct Stream {
    out: Box<dyn Write + Send>,
    ok: bool,
}

impl Stream {
    fn open(request: tiny_http::Request) -> Stream {
        let mut out = request.into_writer();
        let head = format!(
            "HTTP/1.1 200 OK\r\nContent-Type: application/x-ndjson\r\nTransfer-Encoding: \
             chunked\r\nCache-Control: no-store\r\nX-Content-Type-Options: nosniff\r\n\
             Content-Security-Policy: {CSP}\r\nConnection: close\r\n\r\n"
        );
        let ok = out
            .write_all(head.as_bytes())
            .and_then(|_| out.flush())
            .is_ok();
        Stream { out, ok }
    }

    /// Writes one JSON line as a chunk; false once the page has gone.
    fn line(&mut self, v: &Value) -> bool {
        if self.ok {
            let mut text = serde_json::to_vec(v).unwrap_or_default();
            text.push(b'\n');
            let r = write!(self.out, "{:x}\r\n", text.len())
                .and_then(|_| self.out.write_all(&text))
                .and_then(|_| self.out.write_all(b"\r\n"))
                .and_then(|_| self.out.flush());
            self.ok = r.is_ok();
        }
        self.ok
    }

    fn close(mut self) {
        if self.ok {
            let _ = self.out.write_all(b"0\r\n\r\n");
            let _ = self.out.flush();
        }
    }
}

/// A job's messages to its stream.
enum Msg {
    Line(Value),
}

/// Runs `work` on the job pool with a tick that counts progress and unwinds once the job is
/// cancelled, streaming what `work` sends and a progress line every [`PROGRESS_EVERY`]; the
/// first line names the job (`{"job": id, "total": n, "frame": ...}`), the last is
/// `{"done": ...}`, `{"cancelled": true}` or `{"error": ...}`.
fn run_job<T: Send + 'static>(
    state: &Arc<State>,
    request: tiny_http::Request,
    total: usize,
    frame: Value,
    work: impl FnOnce(&(dyn Fn() + Sync), &dyn Fn(Value)) -> Result<T, Failure> + Send + 'static,
    finish: impl FnOnce(&State, u64, T) -> Value,
) {
    let id = state.next_id.fetch_add(1, Ordering::SeqCst);
    let cancel = Arc::new(AtomicBool::new(false));
    lock(&state.jobs).insert(id, Arc::clone(&cancel));
    let progress = Arc::new(AtomicUsize::new(0));
    let mut stream = Stream::open(request);
    stream.line(&json!({"job": id, "total": total, "frame": frame}));
    let (tx, rx) = mpsc::channel::<Msg>();
    let worker = {
        let cancel = Arc::clone(&cancel);
        let progress = Arc::clone(&progress);
        let state = Arc::clone(state);
        std::thread::spawn(move || {
            let tick = move || {
                progress.fetch_add(1, Ordering::Relaxed);
                if cancel.load(Ordering::Relaxed) {
                    std::panic::resume_unwind(Box::new(Cancelled));
                }
            };
            let send = move |v: Value| {
                let _ = tx.send(Msg::Line(v));
            };
            state.pool.install(|| {
                std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| work(&tick, &send)))
            })
        })
    };
    let mut last = usize::MAX;
    loop {
        match rx.recv_timeout(PROGRESS_EVERY) {
            Ok(Msg::Line(v)) => {
                if !stream.line(&v) {
                    cancel.store(true, Ordering::SeqCst);
                }
            }
            Err(mpsc::RecvTimeoutError::Timeout) => {
                let now = progress.load(Ordering::Relaxed);
                if now != last {
                    last = now;
                    if !stream.line(&json!({"progress": now, "total": total})) {
                        cancel.store(true, Ordering::SeqCst);
                    }
                }
            }
            Err(mpsc::RecvTimeoutError::Disconnected) => break,
        }
    }
    let outcome = worker.join();
    lock(&state.jobs).remove(&id);
    let last_line = match outcome {
        Ok(Ok(Ok(value))) => {
            json!({"done": finish(state, id, value), "progress": progress.load(Ordering::Relaxed)})
        }
        Ok(Ok(Err(f))) => f.to_json(),
        Ok(Err(payload)) if payload.is::<Cancelled>() => json!({"cancelled": true}),
        Ok(Err(_)) | Err(_) => json!({"error": "the computation failed (a bug: please report it)"}),
    };
    stream.line(&last_line);
    stream.close();
}

fn sweep(state: &Arc<State>, request: tiny_http::Request, req: &Value) {
    let job = match api::sweep_job(req) {
        Ok(j) => j,
        Err(f) => {
            let _ = request.respond(failure(&f));
            return;
        }
    };
    let total = job.total();
    run_job(
        state,
        request,
        total,
        Value::Null,
        move |tick, _send| job.run(tick),
        |state, id, (value, done)| {
            lock(&state.finished).sweep = Some((id, Arc::new(done)));
            value
        },
    );
}

fn map(state: &Arc<State>, request: tiny_http::Request, req: &Value) {
    let job = match api::map_job(req) {
        Ok(j) => j,
        Err(f) => {
            let _ = request.respond(failure(&f));
            return;
        }
    };
    let (total, frame) = (job.cells(), job.frame());
    let chunk = state.pool.current_num_threads().max(1);
    run_job(
        state,
        request,
        total,
        frame,
        move |tick, send| {
            let mut parts = Vec::new();
            let mut start = 0;
            while start < job.rows() {
                let end = (start + chunk).min(job.rows());
                let (rows, cells) = job.compute(start..end, tick)?;
                send(json!({"rows": rows}));
                parts.push(cells);
                start = end;
            }
            Ok(job.done(parts))
        },
        |state, id, done| {
            lock(&state.finished).map = Some((id, Arc::new(done)));
            json!({})
        },
    );
}

fn rate_sweep(state: &Arc<State>, request: tiny_http::Request, req: &Value) {
    let Some(sc) = &state.scenario else {
        let _ = request.respond(failure(&Failure {
            field: None,
            message: "no scenario: start with `saltus explore SCENARIO`".into(),
        }));
        return;
    };
    let job = match sc.sweep_job(req).and_then(|j| Ok((j.frame()?, j))) {
        Ok(j) => j,
        Err(f) => {
            let _ = request.respond(failure(&f));
            return;
        }
    };
    let (frame, job) = job;
    let total = job.total();
    let chunk = state.pool.current_num_threads().max(1);
    run_job(
        state,
        request,
        total,
        frame,
        move |tick, send| {
            let mut parts = Vec::new();
            let mut start = 0;
            while start < job.total() {
                let end = (start + chunk).min(job.total());
                let (rows, part) = job.compute(start..end, tick)?;
                send(json!({"rows": rows, "start": start}));
                parts.push(part);
                start = end;
            }
            Ok(job.done(parts))
        },
        |state, id, done| {
            lock(&state.finished).rate_sweep = Some((id, Arc::new(done)));
            json!({})
        },
    );
}

// ---------------------------------------------------------------------------------------------
// Downloads.
// ---------------------------------------------------------------------------------------------

/// The file names of the downloads, fixed here: `(view, file stem)`.
const VIEWS: [(&str, &str); 10] = [
    ("timeseries", "timeseries"),
    ("phase", "phase_portrait"),
    ("section", "poincare_section"),
    ("sweep", "sweep"),
    ("branches", "branches"),
    ("map", "map"),
    ("assess", "assessment"),
    ("rate-sweep", "rate_sweep"),
    ("scenario", "scenario"),
    ("forces", "scenario_run"),
];

/// Writes `bytes` (or the file the library drew at the temporary path) into the output
/// directory as `stem.ext` (atomically: a temporary file renamed into place) and sends it.
fn download(state: &State, req: &Value) -> Reply {
    let bad = |m: String| {
        failure(&Failure {
            field: Some("download".into()),
            message: m,
        })
    };
    let view = req.get("view").and_then(Value::as_str).unwrap_or("");
    let Some(&(_, stem)) = VIEWS.iter().find(|(v, _)| *v == view) else {
        return bad(format!("unknown view '{view}'"));
    };
    let format_name = req.get("format").and_then(Value::as_str).unwrap_or("");
    let job = req.get("job").and_then(Value::as_u64);
    let ext;
    let tmp;
    let result: Result<Option<Vec<u8>>, Failure> = if view == "scenario" {
        ext = "toml";
        tmp = temp_path(&state.out_dir, ext);
        match &state.scenario {
            Some(sc) => sc.text_with(req).map(|t| Some(t.into_bytes())),
            None => Err(Failure {
                field: None,
                message: "no scenario".into(),
            }),
        }
    } else if view == "forces" {
        let format = match Format::parse(format_name) {
            Some(f @ (Format::Csv | Format::Parquet)) => f,
            _ => return bad(format!("no {format_name} download of the forces")),
        };
        ext = format.extension();
        tmp = temp_path(&state.out_dir, ext);
        match &state.scenario {
            Some(sc) => sc.run_download(req, format).map(Some),
            None => Err(Failure {
                field: None,
                message: "no scenario".into(),
            }),
        }
    } else {
        let Some(format) = Format::parse(format_name) else {
            return bad(format!("unknown format '{format_name}'"));
        };
        ext = format.extension();
        tmp = temp_path(&state.out_dir, ext);
        let f = lock(&state.finished);
        let stale = || Failure {
            field: Some("download".into()),
            message: "that result is gone (a newer one replaced it): compute it again".into(),
        };
        fn pick<T>(slot: &Option<(u64, Arc<T>)>, job: Option<u64>) -> Option<Arc<T>> {
            slot.as_ref()
                .filter(|(id, _)| Some(*id) == job)
                .map(|(_, d)| Arc::clone(d))
        }
        match view {
            "timeseries" | "phase" | "section" => {
                drop(f);
                api::run_download(view, format, req, &tmp)
            }
            "sweep" | "branches" => match pick(&f.sweep, job) {
                Some(d) => {
                    drop(f);
                    api::sweep_download(&d, view, format, &tmp)
                }
                None => Err(stale()),
            },
            "map" => match pick(&f.map, job) {
                Some(d) => {
                    drop(f);
                    api::map_download(&d, format, &tmp)
                }
                None => Err(stale()),
            },
            "assess" => match pick(&f.assess, job) {
                Some(d) => {
                    drop(f);
                    api::assess_download(&d, format, &tmp)
                }
                None => Err(stale()),
            },
            _ => match pick(&f.rate_sweep, job) {
                Some(d) => {
                    drop(f);
                    api::assess_sweep_download(&d, format, &tmp)
                }
                None => Err(stale()),
            },
        }
    };
    let name = format!("{stem}.{ext}");
    let target = state.out_dir.join(&name);
    let bytes = match result {
        Ok(Some(bytes)) => std::fs::write(&tmp, &bytes).map(|_| bytes),
        Ok(None) => std::fs::read(&tmp),
        Err(f) => {
            let _ = std::fs::remove_file(&tmp);
            return failure(&f);
        }
    };
    let bytes = match bytes.and_then(|b| std::fs::rename(&tmp, &target).map(|_| b)) {
        Ok(b) => b,
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            return bad(format!("cannot write {}: {e}", target.display()));
        }
    };
    let kind = match ext {
        "png" => "image/png",
        "svg" => "image/svg+xml",
        "csv" => "text/csv; charset=utf-8",
        "json" => "application/json",
        "toml" => "application/toml",
        _ => "application/octet-stream",
    };
    with_common(
        tiny_http::Response::from_data(bytes)
            .with_header(header("Content-Type", kind))
            .with_header(header(
                "Content-Disposition",
                &format!("attachment; filename=\"{name}\""),
            ))
            .with_header(header("X-Saltus-File", &target.display().to_string())),
    )
}

/// A fresh hidden temporary path in the output directory, ending in `.ext` (the library's
/// plots choose the format by extension).
fn temp_path(dir: &Path, ext: &str) -> PathBuf {
    static N: AtomicU64 = AtomicU64::new(0);
    let n = N.fetch_add(1, Ordering::SeqCst);
    dir.join(format!(
        ".saltus-explore-{}-{n}.tmp.{ext}",
        std::process::id()
    ))
}
