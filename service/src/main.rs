//! `redres`: the command-line entry point (plan, evaluate, serve, openapi, token).
//!
//! Why it exists: one binary for lab scripts and for the service; all logic lives in the
//! `redres_service` library so tests drive the same code.

use clap::Parser;
use redres_service::cli::{self, Cli, Command, TokenCommand};

fn main() {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Plan {
            robot,
            task,
            strategy,
            settings,
            output,
        } => cli::run_plan(
            robot.as_deref(),
            &task,
            &strategy,
            settings.as_deref(),
            &output,
        ),
        Command::Identify {
            robot,
            record,
            check,
            inertial,
            window,
            out,
            report,
        } => cli::run_identify(
            robot.as_deref(),
            &record,
            &check,
            inertial,
            window,
            &out,
            report.as_deref(),
        ),
        Command::Excitation {
            robot,
            settings,
            center,
            duration,
            seed,
            task_out,
            carriage_out,
        } => cli::run_excitation(
            robot.as_deref(),
            settings.as_deref(),
            &center,
            duration,
            seed,
            &task_out,
            &carriage_out,
        ),
        Command::Evaluate {
            robot,
            task,
            carriage,
            settings,
            output,
        } => cli::run_evaluate(
            robot.as_deref(),
            &task,
            &carriage,
            settings.as_deref(),
            &output,
        ),
        Command::Serve {
            bind,
            data_dir,
            config,
            tls_cert,
            tls_key,
            check,
        } => redres_service::server::run_from_cli(redres_service::server::ServeArgs {
            bind,
            data_dir,
            config,
            tls: tls_cert.zip(tls_key),
            check,
        }),
        Command::Token {
            command: TokenCommand::New { role, name, append },
        } => cli::run_token_new(&role, name.as_deref(), append.as_deref()),
        Command::Openapi => {
            println!("{}", redres_service::api::openapi_json());
            Ok(())
        }
    };
    if let Err(e) = result {
        eprintln!("redres: {e}");
        std::process::exit(e.exit_code());
    }
}
