//! # saltus explore
//!
//! A local web server with one page on which a person drags a parameter and watches the exact
//! answer of the `saltus` library follow: for the paper's model (Alexander, Macdonald &
//! Champneys 2017; `u0 = eta cos(Omega tau)`, `z = u1 - u0`, `h = 2 gamma z' + z`,
//! `f = min(0, h)`, `u1'' = -1 - f`) the time series and phase portrait of the attractor from
//! rest as `eta`, `Omega`, `gamma` move, the bifurcation diagram of a sweep of `eta` with the
//! continued branches and located bifurcations, the Poincare section (`(z, z')` at
//! `tau = n T`, `T = 2 pi / Omega`), the regime map of `(Omega, eta)` with the grazing curve
//! `eta_g(Omega, gamma)`; for a scenario file (a crowd on a structure that responds) the
//! structure's acceleration with its 1-s running RMS (Wb) against the limit, each group's
//! contact force, the assessment's checks, and a sweep of the jumping rate with the danger band
//! where a harmonic of the rate meets the occupied structure's mode.
//!
//! [`serve`] runs it until the process ends; [`start`] binds and returns the running server
//! (for tests). Every call into the library is in the private module `api`, so the library's
//! refactoring touches that file alone.
//!
//! The page is plain HTML, CSS and JavaScript written here (with a small canvas plotting module,
//! `assets/plot.js`), embedded in the binary with `include_str!`: it works offline, fetches
//! nothing but this server, and its Content-Security-Policy forbids any other origin.

mod api;
mod server;

use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::path::PathBuf;

/// How `saltus explore` runs.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// A scenario file (TOML, docs/scenario.md) to explore beside the paper's model, if any.
    pub scenario: Option<PathBuf>,
    /// The port; a free one is chosen when `None`.
    pub port: Option<u16>,
    /// The address to bind: 127.0.0.1 (this machine only) unless told otherwise.
    pub bind: IpAddr,
    /// The directory downloads are also written to (created if missing); nothing is written
    /// anywhere else.
    pub out_dir: PathBuf,
    /// Open the page in a browser, where one can be started (a display is set).
    pub open_browser: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            scenario: None,
            port: None,
            bind: IpAddr::V4(Ipv4Addr::LOCALHOST),
            out_dir: PathBuf::from("saltus-explore"),
            open_browser: true,
        }
    }
}

/// Why the server could not start.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// The scenario file is unreadable or invalid (the library's message).
    #[error("{0}")]
    Scenario(String),
    /// The address could not be bound.
    #[error("cannot listen on {addr}: {message}")]
    Bind {
        /// The address asked for.
        addr: String,
        /// The system's reason.
        message: String,
    },
    /// The output directory cannot be created or written.
    #[error("cannot use the output directory {path}: {message}")]
    OutDir {
        /// The directory.
        path: String,
        /// The system's reason.
        message: String,
    },
}

/// A bound, running server: [`Explorer::url`] is its page; [`Explorer::run`] serves until the
/// process ends, [`Explorer::spawn`] in a thread of its own.
pub struct Explorer {
    inner: server::Server,
}

impl Explorer {
    /// The address bound.
    pub fn addr(&self) -> SocketAddr {
        self.inner.addr()
    }

    /// The page's address, `http://127.0.0.1:PORT/`.
    pub fn url(&self) -> String {
        let a = self.addr();
        match a.ip() {
            IpAddr::V6(ip) => format!("http://[{ip}]:{}/", a.port()),
            IpAddr::V4(ip) => format!("http://{ip}:{}/", a.port()),
        }
    }

    /// The lines printed at start: the address, and who can reach it.
    pub fn notice(&self) -> String {
        let ip = self.addr().ip();
        let reach = if ip.is_loopback() {
            format!("bound to {ip} only: reachable from this machine alone")
        } else {
            format!(
                "bound to {ip}: reachable from other machines on the network (pass 127.0.0.1 to \
                 keep it to this one)"
            )
        };
        format!(
            "saltus explore: serving {} ({reach}); downloads are also written to {}; Ctrl-C stops",
            self.url(),
            self.inner.out_dir().display()
        )
    }

    /// Serves requests until the process ends, each in a thread of its own.
    pub fn run(self) {
        self.inner.run()
    }

    /// Serves requests in a background thread; the server lives as long as the process.
    pub fn spawn(self) -> std::thread::JoinHandle<()> {
        std::thread::spawn(move || self.inner.run())
    }
}

/// Binds the address, loads the scenario and prepares the output directory: every check that
/// can fail happens here, before anything is served.
pub fn start(options: &Options) -> Result<Explorer, Error> {
    Ok(Explorer {
        inner: server::Server::start(options)?,
    })
}

/// `saltus explore`: [`start`], print [`Explorer::notice`], open the page in a browser if asked
/// and one is there, and serve until the process ends.
pub fn serve(options: Options) -> Result<(), Error> {
    let explorer = start(&options)?;
    println!("{}", explorer.notice());
    if options.open_browser {
        open_browser(&explorer.url());
    }
    explorer.run();
    Ok(())
}

/// Starts the desktop's browser on `url` where there is a desktop (`DISPLAY` or
/// `WAYLAND_DISPLAY` set on Linux; always on macOS and Windows); silently does nothing
/// otherwise, or if the opener is missing. Written here: a crate for this (`webbrowser`,
/// `open`) would add more than these lines.
fn open_browser(url: &str) {
    use std::process::{Command, Stdio};
    let opener: Option<(&str, Vec<&str>)> = if cfg!(target_os = "macos") {
        Some(("open", vec![url]))
    } else if cfg!(windows) {
        Some(("cmd", vec!["/C", "start", "", url]))
    } else if std::env::var_os("DISPLAY").is_some() || std::env::var_os("WAYLAND_DISPLAY").is_some()
    {
        Some(("xdg-open", vec![url]))
    } else {
        None
    };
    if let Some((program, args)) = opener {
        let _ = Command::new(program)
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn();
    }
}
