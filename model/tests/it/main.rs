//! The planning core's integration tests, one binary with a module per concern (issue 14: one
//! link instead of eight). Each module's doc says what it checks and against which independent
//! formulation; `common` holds the test robots, `support` the counting allocator and the exact
//! stage-2 QP.

mod common;
mod support;

mod alloc;
mod at_rest;
mod bad_input;
mod ddp_alloc;
mod ddp_qp;
mod default_task;
mod derivatives;
mod identify;
mod identities;
mod lanes;
mod limits;
mod metrics_closed_form;
mod time_limit;
mod trig_free;

/// Counts the calling thread's heap allocations while `support::counting::count` runs (per
/// thread, so the other tests of this binary running in parallel are not counted).
#[global_allocator]
static GLOBAL: support::counting::Counting = support::counting::Counting;
