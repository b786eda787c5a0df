//! `hexaglide serve`: the controller as a web service — one machine (the simulator in real
//! time, or an MCU on a serial port), watched and driven from a browser (`docs/web.md`).
//!
//! Two threads: the machine thread ([`station`]) owns the session with the MCU and is the only
//! one that talks to it; the HTTP thread runs a tokio runtime with the axum router ([`api`]),
//! which hands commands to the machine thread over a channel and reads its status samples from
//! a watch channel. The access rule is in [`auth`]; the page's files are embedded at build time
//! ([`assets`]); three.js is served from `node_modules`, installed by `npm ci --prefix
//! crates/web`.
//!
//! Boundary: this crate is a front end. It never plans or interprets on its own: programs,
//! MDI lines and Cartesian jogs go through `controller` (preflight, trajectory, job), slider
//! jogs through `controller::jog`.

pub mod api;
pub mod auth;
pub mod params;
pub mod station;
pub mod status;

/// The page's files, embedded by `build.rs` from `ui/`.
pub mod assets {
    include!(concat!(env!("OUT_DIR"), "/assets.rs"));
}

use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, mpsc};
use std::thread::JoinHandle;

use controller::hardware;
use controller::link::{SerialLink, Session, SimLink};
use machine::Machine;
use sim::{LinkFaults, Rig};
use tokio::sync::{broadcast, watch};

use crate::station::{Outputs, Station};
use crate::status::Status;

/// Why the server could not start.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The listen address could not be bound.
    #[error("cannot listen on {addr}: {source}")]
    Bind {
        /// The address.
        addr: SocketAddr,
        /// Why.
        source: std::io::Error,
    },
    /// The tool table is malformed.
    #[error("tool table: {0}")]
    Tools(String),
    /// The MCU could not be reached or brought up.
    #[error("{0}")]
    Machine(String),
    /// A thread or the runtime could not start.
    #[error("starting the server: {0}")]
    Io(#[from] std::io::Error),
}

/// How to run the server.
#[derive(Debug, Clone)]
pub struct Options {
    /// The machine.
    pub machine: Machine,
    /// Serial port of a real MCU; None = the simulator.
    pub port: Option<String>,
    /// Where to listen.
    pub listen: SocketAddr,
    /// The token; required (generated when None) unless `listen` is 127.0.0.1 or ::1.
    pub token: Option<String>,
    /// The folder of programs the page lists.
    pub programs: Option<PathBuf>,
    /// Tool table text (LinuxCNC format, mm).
    pub tools: String,
    /// Simulator speed against the wall clock (1.0 = real time).
    pub time_scale: f64,
    /// Where three.js is (`node_modules`, holding `three/`).
    pub vendor: PathBuf,
}

impl Options {
    /// Defaults: the simulator in real time, no token on loopback, no program folder, the
    /// built-in tool table, three.js from this crate's `node_modules`.
    pub fn new(machine: Machine, listen: SocketAddr) -> Options {
        Options {
            machine,
            port: None,
            listen,
            token: None,
            programs: None,
            tools: controller::program::DEFAULT_TOOL_TABLE.to_string(),
            time_scale: 1.0,
            vendor: std::env::var_os("HEXAGLIDE_WEB_VENDOR")
                .map(PathBuf::from)
                .unwrap_or_else(|| {
                    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/node_modules"))
                }),
        }
    }
}

/// A running server.
pub struct Running {
    addr: SocketAddr,
    token: Option<String>,
    stop: Arc<AtomicBool>,
    shutdown: Option<watch::Sender<bool>>,
    http: Option<JoinHandle<()>>,
    machine: Option<JoinHandle<()>>,
}

impl Running {
    /// The bound address.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// The token, if one is required.
    pub fn token(&self) -> Option<&str> {
        self.token.as_deref()
    }

    /// The URL to open (with the token, if any).
    pub fn url(&self) -> String {
        match &self.token {
            Some(t) => format!("http://{}/?token={t}", self.addr),
            None => format!("http://{}/", self.addr),
        }
    }

    /// Blocks until the server ends on its own (it only does on a fatal error).
    pub fn wait(mut self) {
        if let Some(h) = self.http.take() {
            let _ = h.join();
        }
        self.stop();
    }

    /// Stops the server: a running job is aborted (the machine stops on the path), the
    /// threads are joined.
    pub fn stop(mut self) {
        self.signal();
        for h in [self.http.take(), self.machine.take()]
            .into_iter()
            .flatten()
        {
            let _ = h.join();
        }
    }

    fn signal(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(s) = self.shutdown.take() {
            let _ = s.send(true);
        }
    }
}

impl Drop for Running {
    fn drop(&mut self) {
        self.signal();
    }
}

/// Starts the server: binds, brings the machine up on its own thread, serves HTTP on another.
pub fn spawn(opt: Options) -> Result<Running, Error> {
    let token = match (&opt.token, auth::is_local(opt.listen.ip())) {
        (Some(t), _) => Some(t.clone()),
        (None, true) => None,
        (None, false) => Some(auth::generate()),
    };
    let listener = std::net::TcpListener::bind(opt.listen).map_err(|source| Error::Bind {
        addr: opt.listen,
        source,
    })?;
    listener.set_nonblocking(true)?;
    let addr = listener.local_addr()?;
    let machine = Arc::new(opt.machine);
    let setup = controller::program::setup(&machine, &opt.tools).map_err(Error::Tools)?;

    let (status_tx, status_rx) = watch::channel(Arc::new(Status {
        state: "connecting".into(),
        ..Status::default()
    }));
    let (events, _) = broadcast::channel(256);
    let (cmd_tx, cmd_rx) = mpsc::channel();
    let stop = Arc::new(AtomicBool::new(false));
    let (ready_tx, ready_rx) = mpsc::channel::<Result<u32, String>>();
    let st = station::Setup {
        machine: machine.clone(),
        setup: setup.clone(),
        rx: cmd_rx,
        out: Outputs {
            status: status_tx,
            events: events.clone(),
        },
        pace: opt.port.is_none().then_some(opt.time_scale),
        stop: stop.clone(),
    };
    let port = opt.port.clone();
    let machine_thread = std::thread::Builder::new()
        .name("machine".into())
        .spawn(move || match port {
            None => {
                let rig = Rig::new(hardware::sim_config(&st.machine), LinkFaults::NONE, 1);
                run_station(Session::new(SimLink::new(rig)), st, ready_tx);
            }
            Some(dev) => match SerialLink::open(&dev, 115_200) {
                Ok(link) => run_station(Session::new(link), st, ready_tx),
                Err(e) => {
                    let _ = ready_tx.send(Err(format!("{dev}: {e}")));
                }
            },
        })?;
    let tick_hz = match ready_rx.recv() {
        Ok(Ok(hz)) => hz,
        Ok(Err(e)) => return Err(Error::Machine(e)),
        Err(_) => return Err(Error::Machine("the machine thread ended".into())),
    };

    let (shutdown_tx, shutdown_rx) = watch::channel(false);
    let app = Arc::new(api::App::new(
        cmd_tx,
        status_rx,
        events,
        machine,
        setup,
        opt.programs,
        auth::Access {
            token: token.clone(),
            addr,
        },
        opt.vendor,
        tick_hz,
        shutdown_rx.clone(),
    ));
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()?;
    let router = api::router(app);
    let mut done = shutdown_rx;
    let http = std::thread::Builder::new()
        .name("http".into())
        .spawn(move || {
            rt.block_on(async move {
                let Ok(l) = tokio::net::TcpListener::from_std(listener) else {
                    return;
                };
                let _ = axum::serve(l, router)
                    .with_graceful_shutdown(async move {
                        let _ = done.wait_for(|&d| d).await;
                    })
                    .await;
            });
        })?;
    Ok(Running {
        addr,
        token,
        stop,
        shutdown: Some(shutdown_tx),
        http: Some(http),
        machine: Some(machine_thread),
    })
}

fn run_station<L: controller::link::Link>(
    session: Session<L>,
    st: station::Setup,
    ready: mpsc::Sender<Result<u32, String>>,
) {
    match Station::new(session, st) {
        Ok(s) => {
            let _ = ready.send(Ok(s.tick_hz()));
            s.run();
        }
        Err(e) => {
            let _ = ready.send(Err(e.to_string()));
        }
    }
}
