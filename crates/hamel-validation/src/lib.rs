//! Validation suite of hamel: published results (Abramowitz & Stegun Table 20.1, the paper's
//! verdicts), closed forms and independent methods, plus a few regression values computed by
//! hamel and labelled as such; the tests live in
//! `tests/validation/` at the repository root (one file per figure of the paper reproduced)
//! and run with `cargo test -p hamel-validation`. Published tables are data files in
//! `tests/data/` (citation, units and tolerance in their header), read by [`tables`].

pub mod tables;
