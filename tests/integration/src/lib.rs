//! Test-only crate: its tests are in `tests/`, the leak-check harness in `examples/`.
