//! Fuzz the model-file reader: any UTF-8 input must give a model or a `MechError`, never a
//! panic or a hang; a model that builds is derived by every method, each giving equations or an
//! error.
//!
//! Inputs longer than `MAX_LEN` bytes are skipped, so that a slow input is a real bug (a small
//! model that takes seconds to read, build or derive) and not just a big model.
//!
//! Run: `cargo +nightly fuzz run model corpus/model -- -timeout=10`.
#![no_main]

use hamel_mech::{derive, BuildOptions, Method, Model};
use hamel_sym::Context;
use libfuzzer_sys::fuzz_target;

/// Longest input tried, bytes (the largest built-in model, rigid-aircraft, is 3.8 kB).
const MAX_LEN: usize = 4096;

/// Most quasi-velocities derived by Boltzmann–Hamel. The symbolic inverse of a dense 6 × 6
/// quasi-velocity map takes minutes (a known slow path, `findings/quasi-*.toml`); above this
/// size only the other methods run, so the fuzzer keeps finding new things.
const MAX_QUASI: usize = 4;

fuzz_target!(|data: &[u8]| {
    if data.len() > MAX_LEN {
        return;
    }
    let Ok(src) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(model) = Model::from_toml(src, "fuzz") else {
        return;
    };
    let mut ctx = Context::new();
    let Ok(sys) = model.build(&mut ctx, &BuildOptions::default()) else {
        return;
    };
    for method in Method::ALL {
        if method == Method::Quasi && sys.quasi.len() > MAX_QUASI {
            continue;
        }
        let _ = derive(&mut ctx, &sys, method);
    }
});
