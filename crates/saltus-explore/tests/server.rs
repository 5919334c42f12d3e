//! The server over real sockets, without a browser (the browser tests are tests/browser/): what
//! it refuses, that a streamed map is the library's whole map whatever the chunks and threads,
//! that a cancel stops a map while other requests are answered, and that downloads land only in
//! the output directory under fixed names.

use saltus::engine::watch::Unwatched;
use serde_json::{Value, json};
use std::io::{BufRead, BufReader, Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::time::{Duration, Instant};

fn start() -> (SocketAddr, std::path::PathBuf) {
    let (addr, out) = start_with(None);
    (addr, std::fs::canonicalize(out).unwrap())
}

/// A server on the paper's model and the scenario file at `scenario` (relative to this crate),
/// if any, its output directory a fresh one.
fn start_with(scenario: Option<&str>) -> (SocketAddr, std::path::PathBuf) {
    let out = std::env::temp_dir().join(format!(
        "saltus-explore-test-{}-{}",
        std::process::id(),
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap()
            .as_nanos()
    ));
    let e = saltus_explore::start(&saltus_explore::Options {
        out_dir: out.clone(),
        open_browser: false,
        scenario: scenario.map(Into::into),
        ..Default::default()
    })
    .expect("the server starts");
    let addr = e.addr();
    assert!(addr.ip().is_loopback(), "binds to localhost by default");
    assert!(e.notice().contains("reachable from this machine alone"));
    e.spawn();
    (addr, out)
}

/// The page's assessment (`v["assessment"]`) is the library's `a`, as JSON: equal but for the
/// echoed inputs (`describe`, which name the file as the page's text reads it).
fn assert_is_the_library(v: &Value, a: &impl serde::Serialize, what: &str) {
    let mut expected = serde_json::to_value(a).unwrap();
    let mut got = v["assessment"].clone();
    for x in [&mut expected, &mut got] {
        x.as_object_mut().unwrap().remove("describe");
    }
    assert_eq!(got, expected, "{what}");
}

/// One request (`Connection: close`); the status, the headers (lower-case names) and the body,
/// de-chunked.
fn request(
    addr: SocketAddr,
    method: &str,
    path: &str,
    host: Option<&str>,
    content_type: &str,
    body: &str,
) -> (u16, Vec<(String, String)>, Vec<u8>) {
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(120))).unwrap();
    let host = host.map_or(format!("127.0.0.1:{}", addr.port()), str::to_string);
    write!(
        s,
        "{method} {path} HTTP/1.1\r\nHost: {host}\r\nContent-Type: {content_type}\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{body}",
        body.len()
    )
    .unwrap();
    let mut r = BufReader::new(s);
    let (status, headers) = head(&mut r);
    let chunked = headers
        .iter()
        .any(|(k, v)| k == "transfer-encoding" && v.contains("chunked"));
    let mut out = Vec::new();
    if chunked {
        while let Some(chunk) = next_chunk(&mut r) {
            out.extend(chunk);
        }
    } else {
        r.read_to_end(&mut out).unwrap();
    }
    (status, headers, out)
}

fn head(r: &mut impl BufRead) -> (u16, Vec<(String, String)>) {
    let mut line = String::new();
    r.read_line(&mut line).unwrap();
    let status: u16 = line.split(' ').nth(1).unwrap().parse().unwrap();
    let mut headers = Vec::new();
    loop {
        let mut h = String::new();
        r.read_line(&mut h).unwrap();
        let h = h.trim_end();
        if h.is_empty() {
            break;
        }
        let (k, v) = h.split_once(':').unwrap();
        headers.push((k.trim().to_ascii_lowercase(), v.trim().to_string()));
    }
    (status, headers)
}

fn next_chunk(r: &mut impl BufRead) -> Option<Vec<u8>> {
    let mut size = String::new();
    r.read_line(&mut size).ok()?;
    let n = usize::from_str_radix(size.trim(), 16).ok()?;
    if n == 0 {
        return None;
    }
    let mut buf = vec![0; n + 2];
    r.read_exact(&mut buf).ok()?;
    buf.truncate(n);
    Some(buf)
}

fn post(addr: SocketAddr, path: &str, v: &Value) -> (u16, Value) {
    let (status, _, body) = request(addr, "POST", path, None, "application/json", &v.to_string());
    (status, serde_json::from_slice(&body).unwrap())
}

/// The lines of a streamed job, as they arrive.
fn stream(addr: SocketAddr, path: &str, v: &Value) -> impl Iterator<Item = Value> + use<> {
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(120))).unwrap();
    let body = v.to_string();
    write!(
        s,
        "POST {path} HTTP/1.1\r\nHost: 127.0.0.1:{}\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{body}",
        addr.port(),
        body.len()
    )
    .unwrap();
    let mut r = BufReader::new(s);
    let (status, _) = head(&mut r);
    assert_eq!(status, 200);
    std::iter::from_fn(move || {
        let chunk = next_chunk(&mut r)?;
        Some(serde_json::from_slice(&chunk).unwrap())
    })
}

#[test]
fn refuses_what_the_page_does_not_send() {
    let (addr, _) = start();
    let page = request(addr, "GET", "/", None, "text/plain", "");
    assert_eq!(page.0, 200);
    let csp = page
        .1
        .iter()
        .find(|(k, _)| k == "content-security-policy")
        .unwrap();
    assert!(csp.1.contains("default-src 'none'") && csp.1.contains("connect-src 'self'"));
    // Another name for this server (DNS rebinding).
    assert_eq!(
        request(addr, "GET", "/", Some("attacker.example"), "text/plain", "").0,
        403
    );
    // No file is served but the four assets.
    for path in [
        "/../Cargo.toml",
        "/src/lib.rs",
        "/etc/passwd",
        "/assets/app.js",
    ] {
        assert_eq!(
            request(addr, "GET", path, None, "text/plain", "").0,
            404,
            "{path}"
        );
    }
    // A form post from another site cannot be JSON without a preflight: refused.
    let (status, _, body) = request(
        addr,
        "POST",
        "/api/simulate",
        None,
        "application/x-www-form-urlencoded",
        "eta=1",
    );
    assert_eq!(status, 400);
    assert!(String::from_utf8_lossy(&body).contains("application/json"));
    assert_eq!(
        request(addr, "PUT", "/api/simulate", None, "text/plain", "").0,
        405
    );
}

#[test]
fn a_bad_value_gets_the_library_message_and_its_field() {
    let (addr, _) = start();
    let (status, v) = post(
        addr,
        "/api/simulate",
        &json!({"gamma": "0.1", "omega": "0.9", "eta": "-1"}),
    );
    assert_eq!(status, 400);
    let expected = saltus::models::jumper_floor::model::Params::new(0.1, 0.9, -1.0)
        .unwrap_err()
        .to_string();
    assert_eq!(v, json!({"error": expected, "field": "eta"}));
    let (status, v) = post(
        addr,
        "/api/map",
        &json!({"gamma": "0.1", "omega_from": "0.5", "omega_to": "1.5", "nx": "1",
                "map_eta_from": "0", "map_eta_to": "3", "ny": "4"}),
    );
    assert_eq!(status, 400);
    assert_eq!(v["field"], "omega_from");
}

#[test]
fn a_streamed_map_is_the_whole_map_of_the_library() {
    use saltus::analysis::simulate::Admissibility;
    use saltus::models::jumper_floor::map::{Axis, MapConfig};
    use saltus::models::jumper_floor::model::{Params, SweepParam};
    let (addr, _) = start();
    let (nx, ny) = (7, 5);
    let lines: Vec<Value> = stream(
        addr,
        "/api/map",
        &json!({"gamma": "0.1", "omega_from": "0.6", "omega_to": "1.4", "nx": nx.to_string(),
                "map_eta_from": "0.2", "map_eta_to": "2.6", "ny": ny.to_string()}),
    )
    .collect();
    assert_eq!(lines[0]["total"], nx * ny);
    assert!(
        lines.last().unwrap()["done"].is_object(),
        "{:?}",
        lines.last()
    );
    let mut codes = vec![Value::Null; ny];
    let mut lambda = vec![Value::Null; ny];
    for l in &lines {
        for row in l["rows"].as_array().into_iter().flatten() {
            let iy = row["iy"].as_u64().unwrap() as usize;
            codes[iy] = row["code"].clone();
            lambda[iy] = row["lambda1"].clone();
        }
    }
    // The oracle: the CLI's map, computed in one call (all rows in parallel).
    let axis = |param, from, to, n| Axis { param, from, to, n };
    let cfg = MapConfig {
        x: axis(SweepParam::Omega, 0.6, 1.4, nx),
        y: axis(SweepParam::Eta, 0.2, 2.6, ny),
        base: Params {
            gamma: 0.1,
            omega: 0.9,
            eta: 1.0,
        },
        transient: 200,
        keep: 100,
        fresh: false,
        admissibility: Admissibility::default(),
        tolerance: 1e-6,
    };
    let whole = saltus::models::jumper_floor::map::compute_rows(&cfg, 0..ny, &|| {}).unwrap();
    for (iy, row) in whole.iter().enumerate() {
        let c: Vec<u32> = row.iter().map(|c| c.regime.code()).collect();
        let l: Vec<f64> = row.iter().map(|c| c.lambda1).collect();
        assert_eq!(codes[iy], json!(c), "row {iy}");
        assert_eq!(lambda[iy], json!(l), "row {iy}: lambda1 to the last bit");
    }
    // The grazing curve is the closed form, from one end of the Omega axis to the other.
    let g = &lines[0]["frame"]["grazing"];
    let omega = g["omega"].as_array().unwrap();
    assert_eq!(omega.first().unwrap(), &json!(0.6));
    assert_eq!(omega.last().unwrap(), &json!(1.4));
    for (w, eta) in omega.iter().zip(g["eta"].as_array().unwrap()) {
        let w = w.as_f64().unwrap();
        assert_eq!(
            eta,
            &json!(saltus::models::jumper_floor::bobbing::grazing_eta(w, 0.1).unwrap())
        );
    }
}

#[test]
fn a_cancel_stops_a_map_and_other_requests_are_answered_meanwhile() {
    let (addr, _) = start();
    let mut lines = stream(
        addr,
        "/api/map",
        &json!({"gamma": "0.1", "omega_from": "0.5", "omega_to": "1.5", "nx": "100",
                "map_eta_from": "0", "map_eta_to": "3", "ny": "100"}),
    );
    let first = lines.next().unwrap();
    let job = first["job"].as_u64().unwrap();
    assert_eq!(first["total"], 10_000);
    // The first rows arrive; meanwhile a run of the paper's model is answered.
    let rows = lines.find(|l| l.get("rows").is_some()).unwrap();
    assert!(!rows["rows"].as_array().unwrap().is_empty());
    let t = Instant::now();
    let (status, v) = post(
        addr,
        "/api/simulate",
        &json!({"gamma": "0.1", "omega": "0.9", "eta": "1"}),
    );
    assert_eq!(status, 200);
    assert_eq!(v["shown"]["period"], "1");
    assert!(t.elapsed() < Duration::from_secs(5), "{:?}", t.elapsed());
    let (status, v) = post(addr, "/api/cancel", &json!({"job": job}));
    assert_eq!((status, v), (200, json!({"cancelled": job})));
    let last = lines.last().unwrap();
    assert_eq!(last, json!({"cancelled": true}));
    // The job is gone: a second cancel finds nothing.
    assert_eq!(
        post(addr, "/api/cancel", &json!({"job": job})).1,
        json!({"cancelled": null})
    );
}

#[test]
fn downloads_are_written_only_into_the_output_directory_under_fixed_names() {
    let (addr, out) = start();
    let req = json!({"gamma": "0.1", "omega": "0.9", "eta": "1", "view": "timeseries",
                     "format": "csv"});
    let (status, headers, body) = request(
        addr,
        "POST",
        "/api/download",
        None,
        "application/json",
        &req.to_string(),
    );
    assert_eq!(status, 200);
    let disposition = &headers
        .iter()
        .find(|(k, _)| k == "content-disposition")
        .unwrap()
        .1;
    assert_eq!(disposition, "attachment; filename=\"timeseries.csv\"");
    // The library's samples table of the CLI's run.
    let run = saltus::models::jumper_floor::run::simulate(
        saltus::models::jumper_floor::model::Params::new(0.1, 0.9, 1.0).unwrap(),
        saltus::models::jumper_floor::model::State::at_rest(0.0),
        &saltus::analysis::simulate::RunConfig::default(),
        &Unwatched,
    )
    .unwrap();
    let mut expected = Vec::new();
    run.samples_table(None)
        .unwrap()
        .write_csv(&mut expected)
        .unwrap();
    assert_eq!(body, expected);
    assert_eq!(std::fs::read(out.join("timeseries.csv")).unwrap(), body);
    // A view or format outside the fixed lists names no file.
    for (view, format) in [
        ("../../evil", "csv"),
        ("timeseries", "../x"),
        ("map", "csv"),
    ] {
        let (status, v) = post(
            addr,
            "/api/download",
            &json!({"gamma": "0.1", "omega": "0.9", "eta": "1", "view": view, "format": format}),
        );
        assert_eq!(status, 400, "{view} {format}: {v}");
    }
    let names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, ["timeseries.csv"]);
}

#[test]
fn a_server_bound_to_all_interfaces_says_so_and_takes_ip_hosts() {
    let out = std::env::temp_dir().join(format!("saltus-explore-any-{}", std::process::id()));
    let e = saltus_explore::start(&saltus_explore::Options {
        bind: "0.0.0.0".parse().unwrap(),
        out_dir: out,
        open_browser: false,
        ..Default::default()
    })
    .unwrap();
    assert!(e.notice().contains("reachable from other machines"));
    let port = e.addr().port();
    let addr: SocketAddr = format!("127.0.0.1:{port}").parse().unwrap();
    e.spawn();
    // A client elsewhere names the machine by its address: accepted; by a domain name: not.
    let ok = format!("192.0.2.7:{port}");
    assert_eq!(
        request(addr, "GET", "/api/info", Some(&ok), "text/plain", "").0,
        200
    );
    let named = format!("rebind.example:{port}");
    assert_eq!(
        request(addr, "GET", "/api/info", Some(&named), "text/plain", "").0,
        403
    );
    let other_port = format!("127.0.0.1:{}", port.wrapping_add(1));
    assert_eq!(
        request(
            addr,
            "GET",
            "/api/info",
            Some(&other_port),
            "text/plain",
            ""
        )
        .0,
        403
    );
}

#[test]
fn a_scenario_of_several_modes_is_assessed_as_the_library_assesses_it() {
    let path = "../../examples/scenarios/two_mode_tier.toml";
    let (addr, _) = start_with(Some(path));
    let (status, _, body) = request(addr, "GET", "/api/info", None, "", "");
    assert_eq!(status, 200);
    let info: Value = serde_json::from_slice(&body).unwrap();
    let sc = &info["scenario"];
    // The modes of the file (two_mode_tier.csv), shown as the JSON writes them.
    assert_eq!(
        sc["modes"],
        json!([
            {"natural_hz": "3.2", "damping_ratio": "0.015"},
            {"natural_hz": "5.1", "damping_ratio": "0.02"}
        ])
    );
    let req = json!({"rate_hz": sc["rate_hz"], "structure_hz": sc["structure_hz"],
                     "structure_damping": sc["structure_damping"], "people": sc["people"]});
    let (status, v) = post(addr, "/api/assess", &req);
    assert_eq!(status, 200, "{v}");
    // The library's assessment of the file (the page's text reads the same CSV by its absolute
    // path: the inputs echoed in `describe` name it, nothing else differs).
    let file = saltus::engineering::scenario::Scenario::load(std::path::Path::new(path)).unwrap();
    let a = saltus::engineering::modes::assess(&file, &Default::default(), &Unwatched).unwrap();
    assert_is_the_library(&v, &a, "");
    // Every point drawn (the zones where people stand, then the tip), with its envelope; the
    // modes empty and occupied; each group's force.
    let names: Vec<&str> = v["points"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["name"].as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        a.points.iter().map(|p| p.name.as_str()).collect::<Vec<_>>()
    );
    assert_eq!(names.len(), 3);
    for (i, p) in v["points"].as_array().unwrap().iter().enumerate() {
        let hi = p["rms_wb"]["hi"].as_array().unwrap();
        let top = hi.iter().map(|x| x.as_f64().unwrap()).fold(0.0, f64::max);
        let history = a.histories.rms_wb[i].iter().copied().fold(0.0, f64::max);
        assert_eq!(top, history, "{}", names[i]);
    }
    assert_eq!(v["empty_modes"].as_array().unwrap().len(), 2);
    assert_eq!(v["forces"].as_array().unwrap().len(), 2);
    assert_eq!(v["notice"], Value::Null);
    // The summary: the largest RMS and peak over the points; a check at each point.
    let largest = a
        .points
        .iter()
        .map(|p| p.vibration.max_rms_wb)
        .fold(0.0, f64::max);
    assert_eq!(
        v["shown"]["max_rms_wb"],
        json!(serde_json::to_string(&largest).unwrap())
    );
    let checks = v["shown"]["checks"].as_array().unwrap();
    assert_eq!(checks.len(), a.checks.len());
    for (c, e) in checks.iter().zip(&a.checks) {
        assert_eq!(c["key"], json!(e.check.limit.key));
        assert_eq!(c["point"], json!(e.point));
        assert_eq!(c["pass"], json!(e.check.pass));
    }
    // The structure's keys are the file's: the page's values of them are not read.
    let (status, _) = post(
        addr,
        "/api/assess",
        &json!({"rate_hz": "2.2", "structure_hz": "-1", "structure_damping": "x",
                "people": ["150", "100"]}),
    );
    assert_eq!(status, 200);
    // A rate sweep: the danger bands of each structural mode's occupied mode, then its rows.
    let mut lines = stream(
        addr,
        "/api/rate-sweep",
        &json!({"rate_hz": "2.0", "structure_hz": "", "structure_damping": "",
                "people": ["150", "100"], "sweep_from": "1.8", "sweep_to": "2.2", "sweep_n": "3"}),
    );
    let frame = lines.next().unwrap();
    let modes: Vec<i64> = frame["frame"]["resonances"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["mode"].as_i64().unwrap())
        .collect();
    assert_eq!(modes, [1, 1, 1, 1, 2, 2, 2, 2]);
    let rows: usize = lines
        .filter_map(|l| l.get("rows").map(|r| r.as_array().unwrap().len()))
        .sum();
    assert_eq!(rows, 3);
}

/// One mode given as a modes file (a zone per group) or as a list of one mode: the page's
/// frequency and damping replace the file's (the mode written as [structure]'s own keys, each
/// zone as its value), and at the file's values the assessment is the library's of the file.
#[test]
fn one_mode_from_a_modes_file_or_a_list_is_assessed_and_its_controls_apply() {
    let dir = std::env::temp_dir().join(format!("saltus-explore-one-mode-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("modes.csv"),
        "natural_hz,damping_ratio,modal_mass_kg,tip,back\n4.0,0.02,60000,1.0,0.6\n",
    )
    .unwrap();
    let groups = "[[groups]]\nname = \"jumpers\"\npeople = 150\nnatural_hz = 3.0\n\
                  damping_ratio = 0.1\nSHAPE1\n[[groups.actuator]]\nn = 1\namplitude_bw = 1.0\n\
                  [[groups]]\nname = \"spectators\"\npeople = 100\nnatural_hz = 5.0\n\
                  damping_ratio = 0.4\nSHAPE2\n";
    let csv = format!(
        "rate_hz = 2.0\n[structure]\nmodes_csv = \"modes.csv\"\n{}",
        groups
            .replace("SHAPE1", "zone = \"tip\"")
            .replace("SHAPE2", "zone = \"back\"")
    );
    let list = format!(
        "rate_hz = 2.0\n[[structure.modes]]\nnatural_hz = 4.0\ndamping_ratio = 0.02\n\
         modal_mass_kg = 60000.0\n{}",
        groups
            .replace("SHAPE1", "mode_shape = [1.0]")
            .replace("SHAPE2", "mode_shape = [0.6]")
    );
    for (name, text) in [("csv.toml", csv), ("list.toml", list)] {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        let (addr, _) = start_with(Some(path.to_str().unwrap()));
        let req = |hz: &str| {
            json!({"rate_hz": "2.0", "structure_hz": hz, "structure_damping": "0.02",
                   "people": ["150", "100"]})
        };
        let (status, v) = post(addr, "/api/assess", &req("4.0"));
        assert_eq!(status, 200, "{name}: {v}");
        let file = saltus::engineering::scenario::Scenario::load(&path).unwrap();
        let a =
            saltus::engineering::assess::assess(&file, &Default::default(), &Unwatched).unwrap();
        assert_is_the_library(&v, &a, name);
        // Another structure frequency: another answer, the frequency the page gave.
        let (status, w) = post(addr, "/api/assess", &req("4.4"));
        assert_eq!(status, 200, "{name}: {w}");
        assert_eq!(
            w["assessment"]["modes"]["empty"]["natural_hz"],
            json!(4.4),
            "{name}"
        );
        assert_ne!(w["shown"]["max_rms_wb"], v["shown"]["max_rms_wb"], "{name}");
    }
}

/// Several modes the file lists (`[[structure.modes]]`): each mode's frequency and damping are
/// controls; the assessment at the page's values is the library's of the file written with
/// them (loaded afresh: the parser's path), and a bad value names its control.
#[test]
fn the_modes_a_file_lists_are_controls() {
    let path = "../../examples/scenarios/two_mode_crosscheck.toml";
    let (addr, _) = start_with(Some(path));
    let (_, _, body) = request(addr, "GET", "/api/info", None, "", "");
    let info: Value = serde_json::from_slice(&body).unwrap();
    let sc = &info["scenario"];
    assert_eq!(sc["mode_controls"], json!(true));
    let req = |f1: &str, z2: &str| {
        json!({"rate_hz": sc["rate_hz"], "structure_hz": "", "structure_damping": "",
               "people": sc["people"], "mode_hz_1": f1, "mode_damping_1": "0.02",
               "mode_hz_2": "10.8", "mode_damping_2": z2})
    };
    let text = std::fs::read_to_string(path).unwrap();
    for (f1, z2) in [("6.9", "0.03"), ("6.5", "0.05")] {
        let (status, v) = post(addr, "/api/assess", &req(f1, z2));
        assert_eq!(status, 200, "{v}");
        let edited = text
            .replacen("natural_hz = 6.9", &format!("natural_hz = {f1}"), 1)
            .replacen("damping_ratio = 0.03", &format!("damping_ratio = {z2}"), 1);
        let file = saltus::engineering::scenario::Scenario::parse(&edited, path).unwrap();
        let a = saltus::engineering::modes::assess(&file, &Default::default(), &Unwatched).unwrap();
        assert_is_the_library(&v, &a, &format!("{f1} Hz, {z2}"));
        assert_eq!(
            v["assessment"]["modes"]["empty"][0]["natural_hz"],
            json!(f1.parse::<f64>().unwrap())
        );
    }
    let (status, v) = post(addr, "/api/assess", &req("6.9", "-0.1"));
    assert_eq!(status, 400);
    assert_eq!(v["field"], "mode_damping_2", "{v}");
    assert!(
        v["error"]
            .as_str()
            .unwrap()
            .contains("structure.modes[2].damping_ratio"),
        "{v}"
    );
}

/// One mode on the crowd engine (`[run] engine = "crowd"`, the mode as [structure]'s own keys):
/// its mode's controls (`mode_hz_1`, `mode_damping_1`) set [structure]'s frequency and damping,
/// and at the file's values the assessment is the library's (the crowd engine's) of the file.
#[test]
fn one_mode_on_the_crowd_engine_takes_its_modes_controls() {
    let dir = std::env::temp_dir().join(format!("saltus-explore-crowd-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("crowd.toml");
    std::fs::write(
        &path,
        "rate_hz = 2.0\n[structure]\nnatural_hz = 4.0\ndamping_ratio = 0.02\n\
         modal_mass_kg = 60000.0\n[[groups]]\npeople = 150\nnatural_hz = 3.0\n\
         damping_ratio = 0.1\n[[groups.actuator]]\nn = 1\namplitude_bw = 1.0\n\
         [run]\nengine = \"crowd\"\n",
    )
    .unwrap();
    let (addr, _) = start_with(Some(path.to_str().unwrap()));
    let (_, _, body) = request(addr, "GET", "/api/info", None, "", "");
    let info: Value = serde_json::from_slice(&body).unwrap();
    assert_eq!(info["scenario"]["mode_controls"], json!(true));
    let req = |hz: &str| {
        json!({"rate_hz": "2.0", "structure_hz": "", "structure_damping": "",
               "people": ["150"], "mode_hz_1": hz, "mode_damping_1": "0.02"})
    };
    let (status, v) = post(addr, "/api/assess", &req("4.0"));
    assert_eq!(status, 200, "{v}");
    let file = saltus::engineering::scenario::Scenario::load(&path).unwrap();
    let a = saltus::engineering::modes::assess(&file, &Default::default(), &Unwatched).unwrap();
    assert_is_the_library(&v, &a, "");
    let (status, w) = post(addr, "/api/assess", &req("4.4"));
    assert_eq!(status, 200, "{w}");
    assert_eq!(
        w["assessment"]["modes"]["empty"][0]["natural_hz"],
        json!(4.4)
    );
    // A bad value: the message names the file's key, the field is the mode's control (the
    // structure's controls are hidden on this page).
    let (status, e) = post(addr, "/api/assess", &req("-4"));
    assert_eq!(status, 400);
    assert_eq!(e["field"], "mode_hz_1", "{e}");
    assert!(
        e["error"]
            .as_str()
            .unwrap()
            .contains("structure.natural_hz = -4"),
        "{e}"
    );
}

/// A scenario of crowds (`[[crowd]]`): one people control per crowd (its `people`, not one per
/// individual, which set nothing), written into the crowd; at the file's values the library's
/// assessment of the file, at others the crowd's people shared out among its individuals.
#[test]
fn a_crowds_people_are_one_control() {
    let path = "../../examples/scenarios/crowd_tier.toml";
    let (addr, _) = start_with(Some(path));
    let (_, _, body) = request(addr, "GET", "/api/info", None, "", "");
    let info: Value = serde_json::from_slice(&body).unwrap();
    let sc = &info["scenario"];
    assert_eq!(sc["people"], json!(["600", "300"]));
    assert_eq!(sc["groups"], json!(["fans (crowd)", "spectators (crowd)"]));
    let req = |people: [&str; 2]| {
        json!({"rate_hz": sc["rate_hz"], "structure_hz": "", "structure_damping": "",
               "people": people})
    };
    let (status, v) = post(addr, "/api/assess", &req(["600", "300"]));
    assert_eq!(status, 200, "{v}");
    let file = saltus::engineering::scenario::Scenario::load(std::path::Path::new(path)).unwrap();
    let a = saltus::engineering::modes::assess(&file, &Default::default(), &Unwatched).unwrap();
    assert_is_the_library(&v, &a, "");
    // One force curve per crowd: the mean per person of its individuals' forces, each weighted
    // by the people it stands for (the library's run of the file, the last 4 periods).
    let forces = v["forces"].as_array().unwrap();
    let names: Vec<&str> = forces.iter().map(|f| f["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["fans (crowd)", "spectators (crowd)"]);
    let (run, _) = file.simulate(&file.run.config(), &Unwatched).unwrap();
    let keep = 4 * file.run.samples_per_period as usize;
    let tail = &run.samples[run.samples.len() - keep..];
    for (c, f) in forces.iter().enumerate() {
        let members: Vec<usize> = (0..file.input.groups.len())
            .filter(|&k| file.input.groups[k].crowd == Some(c as u32 + 1))
            .collect();
        let people: f64 = members
            .iter()
            .map(|&k| f64::from(file.input.groups[k].people))
            .sum();
        for (s, got) in tail.iter().zip(f["force_n"].as_array().unwrap()) {
            let sum: f64 = members
                .iter()
                .map(|&k| {
                    let i = run
                        .extra_names
                        .iter()
                        .position(|n| *n == format!("f{}", k + 1))
                        .unwrap();
                    f64::from(file.input.groups[k].people) * file.si.person_newtons(k, s.extras[i])
                })
                .sum();
            let want = sum / people;
            let got = got.as_f64().unwrap();
            assert!(
                (got - want).abs() <= 1e-9 * want.abs().max(1.0),
                "{got} vs {want}"
            );
        }
    }
    let (status, w) = post(addr, "/api/assess", &req(["300", "300"]));
    assert_eq!(status, 200, "{w}");
    let people: u64 = w["assessment"]["groups"]
        .as_array()
        .unwrap()
        .iter()
        .map(|g| g["people"].as_u64().unwrap())
        .sum();
    assert_eq!(people, 600);
    let (status, e) = post(addr, "/api/assess", &req(["many", "300"]));
    assert_eq!(status, 400);
    assert_eq!(e["field"], "people_1", "{e}");
    assert!(
        e["error"].as_str().unwrap().contains("crowd[1].people"),
        "{e}"
    );
}

/// A one-mode scenario the one-mode engine cannot solve (an undamped mode shaken at its
/// frequency, the crowd leaving the floor): the page's assessment says it ran on the crowd
/// engine; a rate sweep whose first rate fails runs wholly on the crowd engine; one whose later
/// rate fails, after rates the one-mode engine solved, says so in one line with what to do.
#[test]
fn a_scenario_the_one_mode_engine_cannot_solve_falls_back_as_the_cli_does() {
    let dir = std::env::temp_dir().join(format!("saltus-explore-undamped-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("undamped.toml");
    std::fs::write(
        &path,
        "rate_hz = 4.0\n[structure]\nnatural_hz = 4.0\ndamping_ratio = 0.0\n\
         modal_mass_kg = 40000.0\n[[structure.shaker]]\nn = 1\namplitude_n = 2000.0\n\
         [[groups]]\npeople = 50\nnatural_hz = 3.0\ndamping_ratio = 0.1\n\
         [[groups.actuator]]\nn = 1\namplitude_bw = 1.5\n",
    )
    .unwrap();
    let (addr, _) = start_with(Some(path.to_str().unwrap()));
    let base = json!({"rate_hz": "4.0", "structure_hz": "4.0", "structure_damping": "0.0",
                      "people": ["50"]});
    let (status, v) = post(addr, "/api/assess", &base);
    assert_eq!(status, 200, "{v}");
    assert!(
        v["notice"]
            .as_str()
            .unwrap()
            .contains("assessed on the crowd engine"),
        "{v}"
    );
    let sweep = |from: &str, to: &str, n: &str| -> Vec<Value> {
        let mut req = base.clone();
        req["sweep_from"] = json!(from);
        req["sweep_to"] = json!(to);
        req["sweep_n"] = json!(n);
        stream(addr, "/api/rate-sweep", &req).collect()
    };
    let lines = sweep("4.0", "4.2", "3");
    let rows: usize = lines
        .iter()
        .filter_map(|l| l.get("rows").map(|r| r.as_array().unwrap().len()))
        .sum();
    assert_eq!(rows, 3, "{lines:?}");
    assert!(lines.iter().all(|l| l.get("error").is_none()), "{lines:?}");
    // The failing rate last of 11 (the chunks hold as many rates as the server has threads).
    let lines = sweep("3.0", "4.0", "11");
    let last = lines.last().unwrap();
    assert!(
        last.to_string().contains("engine = \\\"crowd\\\""),
        "{lines:?}"
    );
}
