//! redres-agent's integration tests, one binary (one link, one run) with a module per
//! concern: execution on the in-process simulated rig, over cannelloni TCP, and the HTTP
//! client against a local server.

mod calibration;
mod cli;
mod execute_sim;
mod execute_tcp;
mod http_service;
