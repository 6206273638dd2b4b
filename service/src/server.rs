//! Running the service: logging, the listener, graceful shutdown, and `redres serve`.
//!
//! Why it exists: `redres serve` and the socket tests start the same way — build the
//! [`AppState`] (store recovery, worker pool), serve the router of [`crate::api::app`], and on
//! SIGTERM drain: stop accepting, let running jobs finish up to the grace period, requeue what is
//! left, close the store.

use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::time::Duration;

use axum::http::{header, HeaderValue};
use axum::response::Response;

pub use crate::api::app;
pub use crate::state::AppState;

use crate::cli::CliError;
use crate::config::{Config, LogFormat};

/// Initialise logging (text or JSON lines; `RUST_LOG` filters, default `info`).
pub fn init_logging(format: LogFormat) {
    use tracing_subscriber::EnvFilter;
    let filter = EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new("info"));
    // colour only on a terminal: a log redirected to a file or a journal gets plain text
    let ansi = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let b = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_ansi(ansi)
        .with_writer(std::io::stderr);
    let _ = match format {
        LogFormat::Json => b.json().flatten_event(true).try_init(),
        LogFormat::Text => b.try_init(),
    };
}

async fn shutdown_signal() {
    use tokio::signal::unix::{signal, SignalKind};
    let mut term = signal(SignalKind::terminate()).expect("SIGTERM handler");
    tokio::select! {
        _ = term.recv() => tracing::info!("SIGTERM: shutting down"),
        _ = tokio::signal::ctrl_c() => tracing::info!("interrupt: shutting down"),
    }
}

/// How `serve` speaks to clients: plain HTTP, or TLS terminated here with a reloadable identity.
pub enum Transport {
    Plain,
    Tls(crate::tls::Reloadable),
}

/// Serve `state` on `listener` over plain HTTP until `shutdown` resolves, then drain (see
/// [`serve_with`]).
pub async fn serve(
    listener: tokio::net::TcpListener,
    state: AppState,
    shutdown: impl std::future::Future<Output = ()> + Send + 'static,
) -> std::io::Result<()> {
    serve_with(listener, state, Transport::Plain, shutdown).await
}

/// Serve `state` on `listener` until `shutdown` resolves, then drain: stop accepting, let
/// running jobs finish up to the grace period, requeue what is left, close the store. With
/// [`Transport::Tls`], SIGHUP re-reads the certificate and key for new connections.
pub async fn serve_with(
    listener: tokio::net::TcpListener,
    state: AppState,
    transport: Transport,
    shutdown: impl std::future::Future<Output = ()> + Send + 'static,
) -> std::io::Result<()> {
    let pool = state.pool.clone();
    let store = state.store.clone();
    let grace = Duration::from_secs_f64(state.config.shutdown_grace_s);
    let (tx, rx) = tokio::sync::oneshot::channel::<()>();
    let drain = tokio::spawn({
        let pool = pool.clone();
        async move {
            shutdown.await;
            // stop claiming at once; running jobs go on while the HTTP side drains
            let pool2 = pool.clone();
            let jobs = tokio::spawn(async move { pool2.shutdown(grace).await });
            let _ = tx.send(());
            let _ = jobs.await;
        }
    });
    let make_service = app(state).into_make_service_with_connect_info::<SocketAddr>();
    match transport {
        Transport::Plain => {
            axum::serve(listener, make_service)
                .with_graceful_shutdown(async move {
                    let _ = rx.await;
                })
                .await?
        }
        Transport::Tls(tls) => {
            let handle = axum_server::Handle::new();
            tokio::spawn({
                let handle = handle.clone();
                async move {
                    let _ = rx.await;
                    handle.graceful_shutdown(None);
                }
            });
            let reloader = tls.reload_on_sighup()?;
            let served = axum_server::from_tcp_rustls(listener.into_std()?, tls.rustls())?
                .handle(handle)
                .serve(make_service)
                .await;
            reloader.abort();
            served?
        }
    }
    let _ = drain.await;
    pool.shutdown(Duration::ZERO).await;
    store.close().await;
    tracing::info!("stopped; every record is in the store");
    Ok(())
}

/// `redres serve`. `tls` (certificate, key) from the command line overrides the configuration.
fn config_error(e: impl std::fmt::Display) -> CliError {
    CliError::Input(crate::input::InputError {
        file: "config".into(),
        field: None,
        message: e.to_string(),
    })
}

/// `redres serve` options from the command line.
#[derive(Debug, Default, Clone)]
pub struct ServeArgs {
    /// `--bind`.
    pub bind: Option<String>,
    /// `--data-dir`.
    pub data_dir: Option<PathBuf>,
    /// `--config`.
    pub config: Option<PathBuf>,
    /// `--tls-cert`, `--tls-key`: override the configuration.
    pub tls: Option<(PathBuf, PathBuf)>,
    /// `--check`: validate and exit (see [`check_from_cli`]).
    pub check: bool,
}

/// `redres serve`: load the configuration (file, environment, flags), then [`check_from_cli`]
/// or serve.
pub fn run_from_cli(args: ServeArgs) -> Result<(), CliError> {
    let ServeArgs {
        bind,
        data_dir,
        config,
        tls,
        check,
    } = args;
    let mut cfg =
        Config::load(config.as_deref(), |k| std::env::var(k).ok()).map_err(config_error)?;
    if let Some(b) = bind {
        cfg.bind = b;
    }
    if let Some(d) = data_dir {
        cfg.data_dir = d;
    }
    if let Some((cert, key)) = tls {
        cfg.tls_cert = Some(cert);
        cfg.tls_key = Some(key);
    }
    cfg.check_client_ca().map_err(config_error)?;
    if check {
        return check_from_cli(&cfg, config.as_deref());
    }
    init_logging(cfg.log_format);
    // Load the TLS identity before anything else starts, so a bad file is a startup error
    // naming it, not a failure of the first handshake.
    let transport = match cfg.tls_files() {
        Some(files) => Transport::Tls(crate::tls::Reloadable::load(files).map_err(config_error)?),
        None => Transport::Plain,
    };
    let scheme = match transport {
        Transport::Plain => "http",
        Transport::Tls(_) => "https",
    };
    let rt = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .thread_name("redres-http")
        .build()
        .map_err(|e| CliError::Internal(e.to_string()))?;
    rt.block_on(async move {
        let listener = tokio::net::TcpListener::bind(&cfg.bind)
            .await
            .map_err(|e| CliError::Internal(format!("cannot listen on {}: {e}", cfg.bind)))?;
        let addr = listener
            .local_addr()
            .map_err(|e| CliError::Internal(e.to_string()))?;
        cfg.check_transport(addr).map_err(config_error)?;
        if cfg.behind_tls_proxy && cfg.tls_cert.is_none() && !addr.ip().is_loopback() {
            tracing::info!(%addr, "plain HTTP: TLS is terminated by the proxy in front (behind_tls_proxy)");
        }
        let data_dir = cfg.data_dir.clone();
        let first_start = first_start_tokens(&mut cfg, addr)?;
        let state = AppState::open(cfg)
            .await
            .map_err(|e| CliError::Internal(e.to_string()))?;
        // SIGHUP re-reads the tokens on every transport (and, with TLS, the certificate): a
        // reload never ends the process, whose default action on SIGHUP would be to exit
        let reload = reload_tokens_on_sighup(
            state.tokens.clone(),
            config,
            first_start.file().map(Path::to_path_buf),
        )
        .map_err(|e| CliError::Internal(format!("SIGHUP handler: {e}")))?;
        // machine-readable line for scripts and tests that bind port 0
        println!("listening on {scheme}://{addr}");
        first_start.announce(&format!("{scheme}://{addr}"));
        // the last line of the start (tests read the start's output up to it)
        tracing::info!(%addr, %scheme, data_dir = %data_dir.display(), workers = state.pool.workers(),
            queue_capacity = state.pool.capacity(), "redres serving");
        let served = serve_with(listener, state, transport, shutdown_signal())
            .await
            .map_err(|e| CliError::Internal(e.to_string()));
        reload.abort();
        served
    })
}

/// On every SIGHUP, load the configuration again (the file `config`, if any, and the
/// environment, as at startup) and replace the tokens by its tokens; a configuration that no
/// longer loads leaves the tokens as they were. Each outcome is logged.
/// With `first_start` (the service runs on the first-start token, [`first_start_tokens`]), a
/// configuration that still has no tokens keeps that token (read again from its file).
fn reload_tokens_on_sighup(
    tokens: std::sync::Arc<crate::auth::Tokens>,
    config: Option<PathBuf>,
    first_start: Option<PathBuf>,
) -> std::io::Result<tokio::task::JoinHandle<()>> {
    use tokio::signal::unix::{signal, SignalKind};
    let mut hup = signal(SignalKind::hangup())?;
    Ok(tokio::spawn(async move {
        while hup.recv().await.is_some() {
            let loaded =
                Config::load(config.as_deref(), |k| std::env::var(k).ok()).and_then(|mut c| {
                    if let (true, Some(f)) = (c.tokens.is_empty(), &first_start) {
                        c.tokens = read_first_start_file(f)?;
                    }
                    Ok(c)
                });
            match loaded {
                Ok(c) => {
                    let n = tokens.replace(&c.tokens);
                    tracing::info!(tokens = n, "SIGHUP: tokens re-read from the configuration");
                }
                Err(e) => tracing::error!(
                    error = %e,
                    "SIGHUP: the configuration does not load; the previous tokens stay in use"
                ),
            }
        }
    }))
}

/// The file, in the data directory, that holds the SHA-256 of the first-start admin token.
pub const FIRST_START_FILE: &str = "first-start-token.toml";

/// The first-start admin token's holder name (recorded in approvals made with it).
pub const FIRST_START_NAME: &str = "first-start-admin";

/// What [`first_start_tokens`] did.
#[derive(Debug)]
pub enum FirstStart {
    /// Tokens are configured, or the bind is not loopback: nothing changed.
    Off,
    /// No token anywhere: a fresh admin token was made; its digest is in `file`.
    Minted {
        /// The token (printed once by [`FirstStart::announce`], never stored).
        token: String,
        /// Where its digest is.
        file: PathBuf,
    },
    /// The digest made at an earlier first start was loaded from `file`.
    Loaded {
        /// Where the digest is.
        file: PathBuf,
    },
}

impl FirstStart {
    /// The digest file, when the service runs on the first-start token.
    pub fn file(&self) -> Option<&Path> {
        match self {
            FirstStart::Off => None,
            FirstStart::Minted { file, .. } | FirstStart::Loaded { file } => Some(file),
        }
    }

    /// Tell the person at the terminal (standard error, not only the log): the review page's URL
    /// with a new token in its fragment (a browser never sends a fragment to the server, so the
    /// token appears in no request line and no access log), or where the earlier digest is.
    pub fn announce(&self, base: &str) {
        match self {
            FirstStart::Off => {}
            FirstStart::Minted { token, file } => {
                tracing::warn!(file = %file.display(),
                    "no token configured: made an admin token for this first start (its SHA-256 is in the file; the token is printed once, on standard error)");
                eprintln!(
                    "\nredres: first start with no token configured: made an admin token, shown this once.\n\
                     redres: the service keeps only its SHA-256, in {file}.\n\
                     redres: open the review page with it (the token is in the URL's fragment, which the\n\
                     redres: browser keeps to itself; the page stores it and removes it from the address bar):\n\
                     \n    {base}/ui/#token={token}\n\n\
                     redres: for the API: export REDRES_TOKEN={token}\n",
                    file = file.display(),
                );
            }
            FirstStart::Loaded { file } => {
                tracing::info!(file = %file.display(), "no token configured: the first-start admin token's SHA-256 is loaded from the file");
                eprintln!(
                    "redres: no token configured: the admin token made at the first start is in force (its\n\
                     redres: SHA-256 is in {file}). For a new one, stop the service, delete that\n\
                     redres: file and start again; or configure tokens (`redres token new --role admin\n\
                     redres: --append lab.toml`, then `redres serve --config lab.toml`).",
                    file = file.display(),
                );
            }
        }
    }
}

/// Read the `[[tokens]]` of a first-start file.
fn read_first_start_file(
    file: &Path,
) -> Result<Vec<crate::auth::TokenConfig>, crate::config::ConfigError> {
    let c = Config::from_file(file)?;
    c.check()?;
    if c.tokens.is_empty() {
        return Err(crate::config::ConfigError::File {
            path: file.into(),
            message: "holds no [[tokens]] entry (delete the file for a new first-start token)"
                .into(),
        });
    }
    Ok(c.tokens)
}

/// Deliver 1 of issue 25, as Jupyter does: with no token configured (no `[[tokens]]`, no
/// `REDRES_TOKENS`) on a loopback address, the service makes one admin token at its first start
/// and keeps only its SHA-256, in `data_dir/first-start-token.toml` (mode 0600, the same
/// `[[tokens]]` lines as a configuration); later starts load that digest. Off loopback, or with
/// tokens configured, nothing changes (and the file is not read).
pub fn first_start_tokens(cfg: &mut Config, addr: SocketAddr) -> Result<FirstStart, CliError> {
    if !cfg.tokens.is_empty() || !addr.ip().is_loopback() {
        return Ok(FirstStart::Off);
    }
    let file = cfg.data_dir.join(FIRST_START_FILE);
    if file.exists() {
        cfg.tokens = read_first_start_file(&file).map_err(config_error)?;
        return Ok(FirstStart::Loaded { file });
    }
    let token = crate::cli::new_token();
    let lines = crate::cli::token_config_lines(FIRST_START_NAME, crate::auth::Role::Admin, &token)?;
    let text = format!(
        "# The admin token `redres serve` made at its first start, with no token configured, on a\n\
         # loopback address: only its SHA-256 (the token was printed once). Delete this file and\n\
         # restart for a new one. Ignored once tokens are configured.\n{lines}"
    );
    let io =
        |e: std::io::Error| CliError::Internal(format!("{}: cannot write: {e}", file.display()));
    std::fs::create_dir_all(&cfg.data_dir).map_err(io)?;
    {
        use std::io::Write;
        use std::os::unix::fs::OpenOptionsExt;
        let mut f = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .mode(0o600)
            .open(&file)
            .map_err(io)?;
        f.write_all(text.as_bytes()).map_err(io)?;
        f.sync_all().map_err(io)?;
    }
    cfg.tokens = read_first_start_file(&file).map_err(config_error)?;
    Ok(FirstStart::Minted { token, file })
}

/// `redres serve --check`: everything `serve` checks before it starts, then exit — the
/// configuration loads (file, environment, flags), the TLS files load, the address can be bound
/// (and is free), plain HTTP only on loopback. Errors go to standard error with exit status 2,
/// so a script can check before it sends the service to the background. A PostgreSQL store is
/// not contacted.
pub fn check_from_cli(cfg: &Config, file: Option<&Path>) -> Result<(), CliError> {
    if let Some(files) = cfg.tls_files() {
        crate::tls::Reloadable::load(files).map_err(config_error)?;
    }
    let listener = std::net::TcpListener::bind(&cfg.bind).map_err(|e| {
        CliError::Input(crate::input::InputError {
            file: "bind".into(),
            field: None,
            message: format!("cannot listen on {}: {e}", cfg.bind),
        })
    })?;
    let addr = listener
        .local_addr()
        .map_err(|e| CliError::Internal(e.to_string()))?;
    drop(listener);
    cfg.check_transport(addr).map_err(config_error)?;
    if cfg.data_dir.exists() && !cfg.data_dir.is_dir() {
        return Err(config_error(format!(
            "data_dir: {} is not a directory",
            cfg.data_dir.display()
        )));
    }
    let tokens = if cfg.tokens.is_empty() {
        if addr.ip().is_loopback() {
            "no token configured: the first-start admin token".to_string()
        } else {
            "no token configured: every /v1 call will answer 401".to_string()
        }
    } else {
        format!("{} token(s)", cfg.tokens.len())
    };
    eprintln!(
        "redres: {}: configuration OK (listens on {}, {}, store {})",
        file.map_or_else(|| "defaults".to_string(), |f| f.display().to_string()),
        cfg.bind,
        tokens,
        match cfg.store.kind {
            crate::config::StoreKind::Sqlite => format!("SQLite in {}", cfg.data_dir.display()),
            crate::config::StoreKind::Postgres => "PostgreSQL (not contacted)".to_string(),
        }
    );
    Ok(())
}

/// `Retry-After` value helper for tests.
pub fn retry_after(resp: &Response) -> Option<&HeaderValue> {
    resp.headers().get(header::RETRY_AFTER)
}
