//! The HTTP server: one page, its live updates, the images, and the two actions (answer a
//! review, stop), each behind the run's token, this console's origin and host.

use crate::decision::{DecisionBody, parse_decision};
use crate::state::Shared;
use crate::{ConsoleError, RecordEntry, Result};
use axum::Router;
use axum::body::Bytes;
use axum::extract::{ConnectInfo, Query, Request, State};
use axum::http::{HeaderMap, Method, StatusCode, header};
use axum::middleware::Next;
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::response::{Html, IntoResponse, Response};
use axum::routing::{get, post};
use futures_util::StreamExt;
use serde::Deserialize;
use std::net::SocketAddr;
use std::sync::Arc;
use tokio_stream::wrappers::WatchStream;

/// The page: one file, no other host.
const PAGE: &str = include_str!("page.html");
/// Header carrying the token on actions.
pub(crate) const TOKEN_HEADER: &str = "x-carina-token";

/// The server thread and how to end it.
pub(crate) struct Server {
    pub addr: SocketAddr,
    shutdown: Option<tokio::sync::oneshot::Sender<()>>,
    thread: Option<std::thread::JoinHandle<()>>,
}

#[derive(Clone)]
struct App {
    shared: Arc<Shared>,
    addr: SocketAddr,
}

impl Server {
    pub fn start(bind: SocketAddr, shared: Arc<Shared>) -> Result<Server> {
        let rt = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(1)
            .thread_name("carina-console")
            .enable_all()
            .build()
            .map_err(|e| ConsoleError::Runtime(e.to_string()))?;
        let bind_err = |source| ConsoleError::Bind { addr: bind, source };
        let listener = rt
            .block_on(tokio::net::TcpListener::bind(bind))
            .map_err(bind_err)?;
        let addr = listener.local_addr().map_err(bind_err)?;
        let app = router(App { shared, addr });
        let (tx, rx) = tokio::sync::oneshot::channel::<()>();
        let thread = std::thread::Builder::new()
            .name("carina-console".into())
            .spawn(move || {
                rt.block_on(async move {
                    let serve = axum::serve(
                        listener,
                        app.into_make_service_with_connect_info::<SocketAddr>(),
                    );
                    tokio::select! {
                        r = serve => if let Err(e) = r { eprintln!("console: server stopped: {e}") },
                        _ = rx => {}
                    }
                });
                // Dropping the runtime ends the live-update streams still open.
                rt.shutdown_background();
            })
            .map_err(|e| ConsoleError::Runtime(e.to_string()))?;
        Ok(Server {
            addr,
            shutdown: Some(tx),
            thread: Some(thread),
        })
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        if let Some(tx) = self.shutdown.take() {
            let _ = tx.send(());
        }
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn router(app: App) -> Router {
    Router::new()
        .route("/", get(page))
        .route("/api/state", get(state))
        .route("/api/events", get(events))
        .route("/capture.png", get(capture))
        .route("/overlay.png", get(overlay))
        .route("/api/decision", post(decision))
        .route("/api/stop", post(stop))
        .layer(axum::middleware::from_fn_with_state(app.clone(), guard))
        .with_state(app)
}

#[derive(Debug, Deserialize)]
struct TokenQuery {
    token: Option<String>,
}

/// Equal strings in time independent of where they differ.
fn same(a: &str, b: &str) -> bool {
    a.len() == b.len() && a.bytes().zip(b.bytes()).fold(0u8, |d, (x, y)| d | (x ^ y)) == 0
}

impl App {
    /// The origins (and hosts) this console answers to.
    fn hosts(&self) -> Vec<String> {
        let port = self.addr.port();
        let mut h = vec![self.addr.to_string()];
        if self.addr.ip().is_loopback() {
            h.push(format!("localhost:{port}"));
            h.push(format!("127.0.0.1:{port}"));
        }
        h
    }

    /// Why a request may not go on, if it may not: the token (header or query), the Host
    /// header (a name that only resolves here, for a page of another site, is refused) and,
    /// on an action, the Origin header.
    fn refusal(&self, headers: &HeaderMap, query: Option<&str>, action: bool) -> Option<String> {
        let hosts = self.hosts();
        let host = headers.get(header::HOST).and_then(|v| v.to_str().ok());
        if let Some(h) = host
            && !hosts.iter().any(|x| x == h)
        {
            return Some(format!("host {h} is not this console's"));
        }
        if let Some(o) = headers.get(header::ORIGIN) {
            let o = o.to_str().unwrap_or("(not text)");
            if !hosts.iter().any(|x| o == format!("http://{x}")) {
                return Some(format!("origin {o} is not this console's"));
            }
        } else if action
            && let Some(site) = headers.get("sec-fetch-site").and_then(|v| v.to_str().ok())
            && site != "same-origin"
            && site != "none"
        {
            return Some(format!("a {site} request"));
        }
        let token = headers
            .get(TOKEN_HEADER)
            .and_then(|v| v.to_str().ok())
            .or(query);
        match token {
            None => Some("no token".into()),
            Some(t) if !same(t, &self.shared.token) => Some("wrong token".into()),
            Some(_) => None,
        }
    }
}

/// Every route goes through here: a request that may not go on is answered 403 and recorded.
/// Actions (POST) take the token from the header only; reads also from `?token=` (the page's
/// own URL, its images and its event stream).
async fn guard(
    State(app): State<App>,
    ConnectInfo(peer): ConnectInfo<SocketAddr>,
    Query(q): Query<TokenQuery>,
    req: Request,
    next: Next,
) -> Response {
    let action = req.method() == Method::POST;
    let query = if action { None } else { q.token.as_deref() };
    match app.refusal(req.headers(), query, action) {
        None => next.run(req).await,
        Some(why) => {
            let request = format!("{} {} from {peer}", req.method(), req.uri().path());
            app.shared.record.refused(&request, &why);
            error(StatusCode::FORBIDDEN, &format!("refused: {why}"))
        }
    }
}

fn error(code: StatusCode, message: &str) -> Response {
    (code, axum::Json(serde_json::json!({ "error": message }))).into_response()
}

async fn page() -> Response {
    (
        [
            (header::CONTENT_SECURITY_POLICY, "default-src 'self'; img-src 'self' data: blob:; style-src 'self' 'unsafe-inline'; script-src 'self' 'unsafe-inline'; connect-src 'self'; frame-ancestors 'none'"),
            (header::CACHE_CONTROL, "no-store"),
        ],
        Html(PAGE),
    )
        .into_response()
}

async fn state(State(app): State<App>) -> Response {
    axum::Json(crate::snapshot::snapshot(&app.shared)).into_response()
}

async fn events(State(app): State<App>) -> Response {
    let shared = app.shared.clone();
    let stream = WatchStream::new(app.shared.version.subscribe()).map(move |_| {
        let body = crate::snapshot::snapshot(&shared);
        Ok::<_, std::convert::Infallible>(Event::default().event("state").data(body.to_string()))
    });
    Sse::new(stream)
        .keep_alive(KeepAlive::default())
        .into_response()
}

fn image(app: &App, overlay: bool) -> Response {
    let s = app.shared.lock();
    let png = if overlay {
        s.images.overlay_png.clone()
    } else {
        s.images.capture_png.clone()
    };
    drop(s);
    match png {
        Some(b) => (
            [
                (header::CONTENT_TYPE, "image/png"),
                (header::CACHE_CONTROL, "no-store"),
            ],
            b,
        )
            .into_response(),
        None => error(StatusCode::NOT_FOUND, "no image yet"),
    }
}

async fn capture(State(app): State<App>) -> Response {
    image(&app, false)
}

async fn overlay(State(app): State<App>) -> Response {
    image(&app, true)
}

async fn decision(State(app): State<App>, body: Bytes) -> Response {
    let (width, height, pending) = {
        let s = app.shared.lock();
        (
            s.images.width_px,
            s.images.height_px,
            s.pending.as_ref().map(|p| (p.id, p.kind)),
        )
    };
    let parsed: DecisionBody = match parse_decision(&body, pending, (width, height)) {
        Ok(p) => p,
        Err(e) => return error(StatusCode::BAD_REQUEST, &e),
    };
    match app.shared.answer(parsed.review, parsed.decision.clone()) {
        Ok((kind, cycle)) => {
            app.shared.record.add(RecordEntry {
                t_s: app.shared.record.now_s(),
                what: "decision".into(),
                review: Some(parsed.review),
                kind: Some(kind),
                cycle: Some(cycle),
                detail: parsed.action.clone(),
                reason: parsed.reason.clone(),
                boxes: parsed.boxes.clone(),
            });
            axum::Json(serde_json::json!({ "ok": true, "review": parsed.review })).into_response()
        }
        Err(e) => error(StatusCode::CONFLICT, &e),
    }
}

async fn stop(State(app): State<App>, ConnectInfo(peer): ConnectInfo<SocketAddr>) -> Response {
    app.shared.stop();
    app.shared.record.add(RecordEntry {
        t_s: app.shared.record.now_s(),
        what: "stop".into(),
        review: None,
        kind: None,
        cycle: None,
        detail: format!("stop button (from {peer})"),
        reason: None,
        boxes: None,
    });
    eprintln!("console: stop requested from the page");
    axum::Json(serde_json::json!({ "ok": true })).into_response()
}
