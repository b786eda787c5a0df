//! The HTTP side: routes, the JSON API of `docs/web.md`, the WebSocket feed and the page.
//!
//! Owns the open program (its text, sampled toolpath and last check), and every slow step
//! before a command reaches the machine thread: interpreting, the whole-program preflight (on
//! a blocking worker, from where the machine stands), MDI and jog checks. The machine thread
//! then only has to verify that the machine still stands where the check was made.

use std::path::{Component, Path, PathBuf};
use std::sync::Arc;
use std::sync::mpsc;
use std::time::Duration;

use axum::Router;
use axum::body::Bytes;
use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::extract::{DefaultBodyLimit, Request as HttpRequest, State};
use axum::http::{HeaderValue, StatusCode, header};
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use controller::preflight;
use gcode::geometry::Motion;
use gcode::{Interpreter, Op};
use kinematics::{Joints, Pose};
use machine::Machine;
use serde::Deserialize;
use serde::de::DeserializeOwned;
use serde_json::{Value, json};
use tokio::sync::{Mutex, broadcast, oneshot, watch};
use tower_http::services::ServeDir;

use crate::auth::{Access, Verdict};
use crate::station::{Command, Refusal, Request};
use crate::status::{CheckInfo, Event, JobKind, MachineInfo, Standing, Status};

/// Largest program accepted (bytes).
const MAX_PROGRAM: usize = 64 << 20;
/// Most toolpath points sent to the page (beyond, the path is cut short and flagged).
const MAX_POINTS: usize = 400_000;

/// The open program.
struct Loaded {
    name: String,
    text: Arc<str>,
    toolpath: Vec<[f64; 3]>,
    rapid: Vec<bool>,
    truncated: bool,
    /// The last check and the commanded counts it was made from.
    check: Option<(CheckInfo, [i32; 6])>,
}

impl Loaded {
    fn json(&self) -> Value {
        json!({
            "name": self.name,
            "text": &*self.text,
            "lines": self.text.lines().count(),
            "toolpath": self.toolpath,
            "rapid": self.rapid,
            "truncated": self.truncated,
            "check": self.check.as_ref().map(|c| &c.0),
        })
    }
}

/// What every handler shares.
pub struct App {
    pub(crate) tx: mpsc::Sender<Request>,
    pub(crate) status: watch::Receiver<Arc<Status>>,
    pub(crate) events: broadcast::Sender<Event>,
    pub(crate) machine: Arc<Machine>,
    pub(crate) info: Value,
    pub(crate) setup: gcode::Setup,
    pub(crate) programs: Option<PathBuf>,
    pub(crate) access: Access,
    pub(crate) vendor: PathBuf,
    pub(crate) tick_hz: u32,
    pub(crate) shutdown: watch::Receiver<bool>,
    program: Mutex<Option<Loaded>>,
    /// The modal state MDI lines leave behind (`Interpreter::modal_block`), prepended to the
    /// next line: `G91` on one line makes the next one incremental, as in LinuxCNC's MDI.
    mdi_modes: Mutex<String>,
}

impl App {
    /// The shared state.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn new(
        tx: mpsc::Sender<Request>,
        status: watch::Receiver<Arc<Status>>,
        events: broadcast::Sender<Event>,
        machine: Arc<Machine>,
        setup: gcode::Setup,
        programs: Option<PathBuf>,
        access: Access,
        vendor: PathBuf,
        tick_hz: u32,
        shutdown: watch::Receiver<bool>,
    ) -> App {
        let info = serde_json::to_value(MachineInfo::of(&machine)).unwrap_or(Value::Null);
        App {
            tx,
            status,
            events,
            machine,
            info,
            setup,
            programs,
            access,
            vendor,
            tick_hz,
            shutdown,
            program: Mutex::new(None),
            mdi_modes: Mutex::new(String::new()),
        }
    }

    fn event(&self, e: Event) {
        let _ = self.events.send(e);
    }

    fn standing(&self) -> Result<Standing, Fail> {
        self.status.borrow().standing.ok_or_else(|| {
            Fail::new(
                StatusCode::CONFLICT,
                "the machine is not standing idle (a job, a fault or an e-stop): wait, abort or reset",
            )
        })
    }

    /// Sends a command to the machine thread and waits for its answer.
    async fn ask(&self, cmd: Command) -> Result<Value, Fail> {
        let (reply, rx) = oneshot::channel();
        self.tx.send(Request { cmd, reply }).map_err(|_| {
            Fail::new(
                StatusCode::SERVICE_UNAVAILABLE,
                "the machine thread has ended",
            )
        })?;
        match tokio::time::timeout(Duration::from_secs(5), rx).await {
            Ok(Ok(r)) => r.map_err(Fail::from),
            _ => Err(Fail::new(
                StatusCode::SERVICE_UNAVAILABLE,
                "the machine thread did not answer",
            )),
        }
    }
}

/// A failed request: status and JSON body with at least `error`.
#[derive(Debug)]
pub struct Fail {
    status: StatusCode,
    body: Value,
}

impl Fail {
    fn new(status: StatusCode, error: impl Into<String>) -> Fail {
        Fail {
            status,
            body: json!({"error": error.into()}),
        }
    }
    fn bad(error: impl Into<String>) -> Fail {
        Fail::new(StatusCode::BAD_REQUEST, error)
    }
    fn refused(error: impl Into<String>) -> Fail {
        Fail::new(StatusCode::UNPROCESSABLE_ENTITY, error)
    }
    fn with(mut self, key: &str, v: Value) -> Fail {
        self.body[key] = v;
        self
    }
}

impl From<Refusal> for Fail {
    fn from(r: Refusal) -> Fail {
        Fail::new(
            StatusCode::from_u16(r.status).unwrap_or(StatusCode::CONFLICT),
            r.error,
        )
    }
}

impl IntoResponse for Fail {
    fn into_response(self) -> Response {
        (self.status, axum::Json(self.body)).into_response()
    }
}

type Answer = Result<axum::Json<Value>, Fail>;

fn parse<T: DeserializeOwned>(body: &Bytes) -> Result<T, Fail> {
    serde_json::from_slice(body).map_err(|e| Fail::bad(format!("bad request body: {e}")))
}

/// Runs `f` on a blocking worker (interpretation and preflight can take a second on a large
/// program; the async workers must keep serving the WebSocket meanwhile).
async fn blocking<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> Result<T, Fail> {
    tokio::task::spawn_blocking(f).await.map_err(|e| {
        Fail::new(
            StatusCode::INTERNAL_SERVER_ERROR,
            format!("worker failed: {e}"),
        )
    })
}

/// The router with every route and the access guard.
pub fn router(app: Arc<App>) -> Router {
    let vendor = ServeDir::new(app.vendor.join("three"));
    Router::new()
        .route("/", get(index))
        .route("/ui/{*file}", get(asset))
        .nest_service("/vendor/three", vendor)
        .route("/api/status", get(status))
        .route("/api/machine", get(machine_info))
        .route("/api/programs", get(programs))
        .route("/api/program", get(program))
        .route("/api/program/open", post(open))
        .route("/api/program/upload", post(upload))
        .route("/api/check", post(check))
        .route("/api/start", post(start))
        .route("/api/hold", post(|s| simple(s, Command::Hold)))
        .route("/api/resume", post(|s| simple(s, Command::Resume)))
        .route("/api/abort", post(|s| simple(s, Command::Abort)))
        .route("/api/estop", post(|s| simple(s, Command::EStop)))
        .route("/api/reset", post(|s| simple(s, Command::Reset)))
        .route("/api/override", post(override_))
        .route("/api/optional-stop", post(optional_stop))
        .route("/api/jog", post(jog))
        .route("/api/mdi", post(mdi))
        .route("/api/params", get(params).post(set_param))
        .route("/api/ws", get(ws))
        .fallback(|| async { Fail::new(StatusCode::NOT_FOUND, "no such page or API") })
        .layer(DefaultBodyLimit::max(MAX_PROGRAM + 4096))
        .layer(middleware::from_fn_with_state(app.clone(), guard))
        .with_state(app)
}

/// The access rule (crate::auth), then headers every answer carries.
async fn guard(State(app): State<Arc<App>>, req: HttpRequest, next: Next) -> Response {
    let mut r = match app.access.judge(req.headers(), req.uri().query()) {
        Verdict::Refuse(code, why) => Fail::new(code, why).into_response(),
        Verdict::Pass(cookie) => {
            let mut r = next.run(req).await;
            if let Some(c) = cookie {
                r.headers_mut().append(header::SET_COOKIE, c);
            }
            r
        }
    };
    let h = r.headers_mut();
    // No other page may frame the controls (clickjacking) or sniff types.
    h.insert(header::X_FRAME_OPTIONS, HeaderValue::from_static("DENY"));
    h.insert(
        header::X_CONTENT_TYPE_OPTIONS,
        HeaderValue::from_static("nosniff"),
    );
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-store"));
    r
}

fn content_type(name: &str) -> &'static str {
    match name.rsplit('.').next() {
        Some("html") => "text/html; charset=utf-8",
        Some("js") | Some("mjs") => "text/javascript; charset=utf-8",
        Some("css") => "text/css; charset=utf-8",
        Some("svg") => "image/svg+xml",
        Some("png") => "image/png",
        Some("json") => "application/json",
        _ => "application/octet-stream",
    }
}

fn serve_asset(name: &str) -> Response {
    match crate::assets::ASSETS.iter().find(|(n, _)| *n == name) {
        Some((n, bytes)) => ([(header::CONTENT_TYPE, content_type(n))], *bytes).into_response(),
        None => Fail::new(StatusCode::NOT_FOUND, format!("no file {name}")).into_response(),
    }
}

async fn index() -> Response {
    serve_asset("index.html")
}

async fn asset(axum::extract::Path(file): axum::extract::Path<String>) -> Response {
    serve_asset(&file)
}

async fn status(State(app): State<Arc<App>>) -> Answer {
    let st = app.status.borrow().clone();
    Ok(axum::Json(
        serde_json::to_value(&*st).unwrap_or(Value::Null),
    ))
}

async fn machine_info(State(app): State<Arc<App>>) -> Answer {
    Ok(axum::Json(app.info.clone()))
}

/// File names a program folder lists.
fn is_program(p: &Path) -> bool {
    let ext = p
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase());
    matches!(
        ext.as_deref(),
        Some("ngc" | "nc" | "gc" | "gcode" | "tap" | "cnc")
    )
}

async fn programs(State(app): State<Arc<App>>) -> Answer {
    let Some(dir) = &app.programs else {
        return Ok(axum::Json(json!({"folder": null, "files": []})));
    };
    let mut files: Vec<String> = std::fs::read_dir(dir)
        .map_err(|e| {
            Fail::new(
                StatusCode::INTERNAL_SERVER_ERROR,
                format!("{}: {e}", dir.display()),
            )
        })?
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.is_file() && is_program(p))
        .filter_map(|p| p.file_name().and_then(|n| n.to_str()).map(String::from))
        .collect();
    files.sort();
    Ok(axum::Json(
        json!({"folder": dir.display().to_string(), "files": files}),
    ))
}

async fn program(State(app): State<Arc<App>>) -> Answer {
    match &*app.program.lock().await {
        Some(p) => Ok(axum::Json(p.json())),
        None => Err(Fail::new(StatusCode::NOT_FOUND, "no program is open")),
    }
}

#[derive(Deserialize)]
struct OpenBody {
    path: String,
}

async fn open(State(app): State<Arc<App>>, body: Bytes) -> Answer {
    let b: OpenBody = parse(&body)?;
    let Some(dir) = app.programs.clone() else {
        return Err(Fail::refused(
            "no program folder (start the server with --programs DIR)",
        ));
    };
    // Only plain names inside the folder: no absolute paths, no `..`.
    let rel = Path::new(&b.path);
    if b.path.is_empty() || !rel.components().all(|c| matches!(c, Component::Normal(_))) {
        return Err(Fail::refused(format!(
            "{}: not a file in the program folder",
            b.path
        )));
    }
    let path = dir.join(rel);
    // …and not out of it through a link.
    let inside = match (path.canonicalize(), dir.canonicalize()) {
        (Ok(p), Ok(d)) => p.starts_with(d),
        _ => true, // a missing file: the read below says so
    };
    if !inside {
        return Err(Fail::refused(format!(
            "{}: not a file in the program folder",
            b.path
        )));
    }
    let text = tokio::fs::read(&path)
        .await
        .map_err(|e| Fail::refused(format!("{}: {e}", b.path)))?;
    load(app, b.path, text).await
}

#[derive(Deserialize)]
struct UploadBody {
    name: String,
    text: String,
}

async fn upload(State(app): State<Arc<App>>, body: Bytes) -> Answer {
    let b: UploadBody = parse(&body)?;
    // Only the file name is kept: it names the program in messages.
    let name = Path::new(&b.name)
        .file_name()
        .and_then(|n| n.to_str())
        .unwrap_or("upload.ngc")
        .to_string();
    load(app, name, b.text.into_bytes()).await
}

async fn load(app: Arc<App>, name: String, bytes: Vec<u8>) -> Answer {
    if bytes.len() > MAX_PROGRAM {
        return Err(Fail::refused(format!(
            "{name}: {} bytes; the limit is {MAX_PROGRAM}",
            bytes.len()
        )));
    }
    let text: Arc<str> = String::from_utf8(bytes)
        .map_err(|e| Fail::refused(format!("{name}: not UTF-8 text ({e})")))?
        .into();
    let start = app.status.borrow().standing.map_or_else(
        || app.machine.kinematics.home_pose().to_mm_deg(),
        |s| s.pose,
    );
    let (setup, n, t) = (app.setup.clone(), name.clone(), text.clone());
    let (toolpath, rapid, truncated) = blocking(move || toolpath(setup, &n, &t, start)).await?;
    let loaded = Loaded {
        name: name.clone(),
        text,
        toolpath,
        rapid,
        truncated,
        check: None,
    };
    let answer = loaded.json();
    *app.program.lock().await = Some(loaded);
    app.event(Event::info(format!("{name}: opened")));
    Ok(axum::Json(answer))
}

/// The programmed tool-tip path, sampled (arcs every 1 mm and 1°), as far as the interpreter
/// gets: feeds and rapids, with the point count capped at [`MAX_POINTS`].
fn toolpath(
    mut setup: gcode::Setup,
    name: &str,
    text: &str,
    start: [f64; 6],
) -> (Vec<[f64; 3]>, Vec<bool>, bool) {
    setup.start_position = Some(start);
    let mut at = gcode::Pose(start);
    let (mut pts, mut rapid) = (vec![[start[0], start[1], start[2]]], vec![false]);
    for item in Interpreter::new(name, text, setup) {
        let Ok(c) = item else { break };
        let Some(m) = Motion::of(&c.op, at) else {
            continue;
        };
        let is_rapid = matches!(c.op, Op::StraightTraverse(_));
        let n = if matches!(c.op, Op::ArcFeed { .. }) {
            m.parts(1.0, 1.0)
        } else {
            1
        };
        for k in 1..=n {
            if pts.len() >= MAX_POINTS {
                return (pts, rapid, true);
            }
            let p = m.at(k as f64 / n as f64).0;
            pts.push([p[0], p[1], p[2]]);
            rapid.push(is_rapid);
        }
        at = m.to();
    }
    (pts, rapid, false)
}

/// The preflight of `text` from where the machine stands.
async fn preflight_from(
    app: &App,
    name: &str,
    text: Arc<str>,
    stand: &Standing,
) -> Result<CheckInfo, Fail> {
    let m = app.machine.clone();
    let mut setup = app.setup.clone();
    let start = stand.pose;
    setup.start_position = Some(start);
    let name = name.to_string();
    blocking(move || {
        let rep = preflight::check(
            &m.kinematics,
            &name,
            &text,
            setup,
            start,
            preflight::Options::default(),
        );
        CheckInfo::of(&rep)
    })
    .await
}

/// Checks the open program (cached per standing position).
async fn checked(app: &App, stand: &Standing) -> Result<(String, Arc<str>, CheckInfo), Fail> {
    let mut guard = app.program.lock().await;
    let Some(p) = guard.as_mut() else {
        return Err(Fail::new(StatusCode::CONFLICT, "no program is open"));
    };
    if let Some((c, from)) = &p.check
        && *from == stand.counts
    {
        return Ok((p.name.clone(), p.text.clone(), c.clone()));
    }
    let c = preflight_from(app, &p.name, p.text.clone(), stand).await?;
    p.check = Some((c.clone(), stand.counts));
    app.event(if c.ok {
        Event::info(format!(
            "{}: check passed ({} motions, {:.1} mm)",
            p.name, c.motions, c.path_mm
        ))
    } else {
        Event::warn(format!(
            "{}: {} problem(s); first: {}",
            p.name,
            c.problems.len() + c.more,
            c.summary()
        ))
    });
    Ok((p.name.clone(), p.text.clone(), c))
}

async fn check(State(app): State<Arc<App>>) -> Answer {
    let stand = app.standing()?;
    let (_, _, c) = checked(&app, &stand).await?;
    Ok(axum::Json(serde_json::to_value(c).unwrap_or(Value::Null)))
}

async fn start(State(app): State<Arc<App>>) -> Answer {
    let stand = app.standing()?;
    let (name, text, c) = checked(&app, &stand).await?;
    if !c.ok {
        return Err(Fail::refused(format!(
            "{name} cannot run: {} problem(s); first: {}",
            c.problems.len() + c.more,
            c.summary()
        ))
        .with("check", serde_json::to_value(&c).unwrap_or(Value::Null)));
    }
    let r = app
        .ask(Command::Run {
            kind: JobKind::Program,
            name,
            text,
            from: stand.counts,
        })
        .await?;
    Ok(axum::Json(r))
}

async fn simple(State(app): State<Arc<App>>, cmd: Command) -> Answer {
    app.ask(cmd).await.map(axum::Json)
}

#[derive(Deserialize)]
struct OverrideBody {
    percent: f64,
}

async fn override_(State(app): State<Arc<App>>, body: Bytes) -> Answer {
    let b: OverrideBody = parse(&body)?;
    app.ask(Command::Override(b.percent)).await.map(axum::Json)
}

#[derive(Deserialize)]
struct SwitchBody {
    on: bool,
}

async fn optional_stop(State(app): State<Arc<App>>, body: Bytes) -> Answer {
    let b: SwitchBody = parse(&body)?;
    app.ask(Command::OptionalStop(b.on)).await.map(axum::Json)
}

#[derive(Deserialize)]
struct JogBody {
    mode: String,
    axis: Value,
    distance: f64,
    feed: Option<f64>,
}

async fn jog(State(app): State<Arc<App>>, body: Bytes) -> Answer {
    let b: JogBody = parse(&body)?;
    let stand = app.standing()?;
    let max_feed = controller::moves::planner_limits(&app.machine).max_feed * 60.0;
    let feed = b.feed.unwrap_or(1000.0);
    if !(feed.is_finite() && feed > 0.0 && feed <= max_feed) {
        return Err(Fail::refused(format!(
            "jog feed {feed} mm/min: must be > 0 and ≤ {max_feed:.0}"
        )));
    }
    if !(b.distance.is_finite() && b.distance != 0.0 && b.distance.abs() <= 5000.0) {
        return Err(Fail::refused(format!(
            "jog distance {}: must be non-zero, ≤ 5000",
            b.distance
        )));
    }
    match b.mode.as_str() {
        "cartesian" => {
            let axis = b
                .axis
                .as_str()
                .map(|a| a.to_ascii_uppercase())
                .filter(|a| ["X", "Y", "Z", "A", "B", "C"].contains(&a.as_str()))
                .ok_or_else(|| Fail::refused(format!("jog axis {}: one of x y z a b c", b.axis)))?;
            let name = format!("jog {axis}{:+}", b.distance);
            // A one-line incremental program: the interpreter, preflight and planner treat it
            // as any other move (straight in Cartesian space, every limit checked).
            let text: Arc<str> =
                format!("G21 G91 G1 {axis}{:.6} F{feed:.3}\nM2\n", b.distance).into();
            let c = preflight_from(&app, &name, text.clone(), &stand).await?;
            if !c.ok {
                return Err(Fail::refused(format!("jog refused: {}", c.first_message())));
            }
            app.ask(Command::Run {
                kind: JobKind::Jog,
                name,
                text,
                from: stand.counts,
            })
            .await
            .map(axum::Json)
        }
        "joint" => {
            let n = b
                .axis
                .as_u64()
                .filter(|n| (1..=6).contains(n))
                .ok_or_else(|| Fail::refused(format!("jog slider {}: one of 1 … 6", b.axis)))?;
            let from = Joints::from_fn(|i, _| stand.joints[i]);
            let pose = Pose::from_mm_deg(stand.pose);
            let (m, d, tick) = (app.machine.clone(), b.distance, app.tick_hz);
            let segments = blocking(move || {
                controller::jog::slider_move(&m, &from, &pose, n as usize - 1, d, feed / 60.0, tick)
            })
            .await?
            .map_err(|e| Fail::refused(e.to_string()))?;
            app.ask(Command::Segments {
                name: format!("jog slider {n} {:+} mm", b.distance),
                segments,
                from: stand.counts,
            })
            .await
            .map(axum::Json)
        }
        other => Err(Fail::refused(format!(
            "jog mode {other}: cartesian or joint"
        ))),
    }
}

#[derive(Deserialize)]
struct MdiBody {
    line: String,
}

async fn mdi(State(app): State<Arc<App>>, body: Bytes) -> Answer {
    let b: MdiBody = parse(&body)?;
    let line = b.line.trim();
    if line.is_empty() || line.contains(['\n', '\r']) || line.len() > 1000 {
        return Err(Fail::refused(
            "MDI: one line of G-code, at most 1000 characters",
        ));
    }
    let stand = app.standing()?;
    // A program of its own: the modes the previous lines left, the line, then the end the
    // interpreter requires.
    let modes = app.mdi_modes.lock().await.clone();
    let text: Arc<str> = format!("{modes}{line}\nM2\n").into();
    let c = preflight_from(&app, "MDI", text.clone(), &stand).await?;
    if !c.ok {
        let first = c.first_message();
        app.event(Event::warn(format!("MDI {line}: refused: {first}")));
        return Err(Fail::refused(format!("MDI refused: {first}")).with(
            "problems",
            serde_json::to_value(&c.problems).unwrap_or(Value::Null),
        ));
    }
    let (setup, upto) = (app.setup.clone(), format!("{modes}{line}\n"));
    let after = blocking(move || {
        let mut it = Interpreter::new("MDI", &upto, setup);
        // Up to the end of the text (the missing program end is the error that stops it).
        for c in it.by_ref() {
            if c.is_err() {
                break;
            }
        }
        it.modal_block()
    })
    .await?;
    let mut r = app
        .ask(Command::Run {
            kind: JobKind::Mdi,
            name: format!("MDI {line}"),
            text,
            from: stand.counts,
        })
        .await?;
    r["modes"] = json!(after.trim_end().replace('\n', " "));
    *app.mdi_modes.lock().await = after;
    Ok(axum::Json(r))
}

async fn params(State(app): State<Arc<App>>) -> Answer {
    app.ask(Command::Params).await.map(axum::Json)
}

#[derive(Deserialize)]
struct ParamBody {
    axis: Option<usize>,
    name: String,
    value: f64,
}

async fn set_param(State(app): State<Arc<App>>, body: Bytes) -> Answer {
    let b: ParamBody = parse(&body)?;
    app.ask(Command::SetParam {
        axis: b.axis,
        name: b.name,
        value: b.value,
    })
    .await
    .map(axum::Json)
}

async fn ws(ws: WebSocketUpgrade, State(app): State<Arc<App>>) -> Response {
    ws.on_upgrade(move |socket| feed(socket, app))
}

fn status_message(st: &Status) -> String {
    let mut v = serde_json::to_value(st).unwrap_or(Value::Null);
    v["type"] = json!("status");
    v.to_string()
}

/// One browser's feed: hello and the current status at once (a reconnecting page has the
/// whole picture), then the newest status every 20 ms (latest value only: a slow client
/// skips samples and never falls behind) and every event.
async fn feed(mut socket: WebSocket, app: Arc<App>) {
    let mut events = app.events.subscribe();
    let mut shutdown = app.shutdown.clone();
    let name = app.program.lock().await.as_ref().map(|p| p.name.clone());
    let hello = json!({"type": "hello", "program": name}).to_string();
    if socket.send(Message::Text(hello.into())).await.is_err() {
        return;
    }
    let mut last = 0;
    let mut tick = tokio::time::interval(Duration::from_millis(20));
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
    loop {
        tokio::select! {
            _ = tick.tick() => {
                let st = app.status.borrow().clone();
                if st.seq != last {
                    last = st.seq;
                    if socket.send(Message::Text(status_message(&st).into())).await.is_err() {
                        break;
                    }
                }
            }
            ev = events.recv() => match ev {
                Ok(e) => {
                    let text = serde_json::to_string(&e).unwrap_or_default();
                    if socket.send(Message::Text(text.into())).await.is_err() {
                        break;
                    }
                }
                Err(broadcast::error::RecvError::Lagged(_)) => {}
                Err(broadcast::error::RecvError::Closed) => break,
            },
            m = socket.recv() => match m {
                None | Some(Err(_)) | Some(Ok(Message::Close(_))) => break,
                Some(Ok(_)) => {}
            },
            _ = shutdown.changed() => break,
        }
    }
}
