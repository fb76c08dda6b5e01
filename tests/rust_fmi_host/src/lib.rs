//! Nothing here: the host is in `tests/closed_loop.rs`.
