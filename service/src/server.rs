//! Running the service: logging, the listener, graceful shutdown, and `redres serve`.
//!
//! Why it exists: `redres serve` and the socket tests start the same way — build the
//! [`AppState`] (store recovery, worker pool), serve the router of [`crate::api::app`], and on
//! SIGTERM drain: stop accepting, let running jobs finish up to the grace period, requeue what is
//! left, close the store.

use std::net::SocketAddr;
use std::path::PathBuf;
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
pub fn run_from_cli(
    bind: Option<String>,
    data_dir: Option<PathBuf>,
    config: Option<PathBuf>,
    tls: Option<(PathBuf, PathBuf)>,
) -> Result<(), CliError> {
    fn config_error(e: impl std::fmt::Display) -> CliError {
        CliError::Input(crate::input::InputError {
            file: "config".into(),
            field: None,
            message: e.to_string(),
        })
    }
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
        let state = AppState::open(cfg)
            .await
            .map_err(|e| CliError::Internal(e.to_string()))?;
        tracing::info!(%addr, %scheme, data_dir = %data_dir.display(), workers = state.pool.workers(),
            queue_capacity = state.pool.capacity(), "redres serving");
        // SIGHUP re-reads the tokens on every transport (and, with TLS, the certificate): a
        // reload never ends the process, whose default action on SIGHUP would be to exit
        let reload = reload_tokens_on_sighup(state.tokens.clone(), config)
            .map_err(|e| CliError::Internal(format!("SIGHUP handler: {e}")))?;
        // machine-readable line for scripts and tests that bind port 0
        println!("listening on {scheme}://{addr}");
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
fn reload_tokens_on_sighup(
    tokens: std::sync::Arc<crate::auth::Tokens>,
    config: Option<PathBuf>,
) -> std::io::Result<tokio::task::JoinHandle<()>> {
    use tokio::signal::unix::{signal, SignalKind};
    let mut hup = signal(SignalKind::hangup())?;
    Ok(tokio::spawn(async move {
        while hup.recv().await.is_some() {
            match Config::load(config.as_deref(), |k| std::env::var(k).ok()) {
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

/// `Retry-After` value helper for tests.
pub fn retry_after(resp: &Response) -> Option<&HeaderValue> {
    resp.headers().get(header::RETRY_AFTER)
}
