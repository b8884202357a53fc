//! Validation suite of hamel against published results; the tests live in
//! `tests/validation/` at the repository root (one file per figure of the paper reproduced)
//! and run with `cargo test -p hamel-validation`.
