//! The integration tests of redres-service, in one binary (one link instead of one per file).
//!
//! Each module is one suite: run one with `cargo nextest run -p redres-service -E 'test(/^router::/)'`
//! or `cargo test -p redres-service --test it router::`.

mod common;
mod pg;

mod cli;
mod conventions;
mod first_start;
mod identify;
mod identity_and_evaluate;
mod openapi;
mod process;
mod replicas;
mod router;
mod sighup;
mod socket;
mod store_conformance;
mod studies;
mod study_conformance;
mod tls;
