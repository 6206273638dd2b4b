//! Typed API structs (being written).
