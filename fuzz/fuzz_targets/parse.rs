//! Fuzz the parser: any UTF-8 input must give `Ok` or a `ParseError`, never a panic; an
//! accepted input must print (text and LaTeX) and the text must read back to the same id.
//!
//! Run: `cargo +nightly fuzz run parse corpus/parse` (add `-a` for overflow checks).
#![no_main]

use hamel_sym::parse::parse;
use hamel_sym::print::{to_latex, to_text};
use hamel_sym::Context;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(src) = std::str::from_utf8(data) else {
        return;
    };
    let mut ctx = Context::new();
    let Ok(e) = parse(&mut ctx, src) else {
        return;
    };
    let text = to_text(&ctx, e);
    let _ = to_latex(&ctx, e);
    // the printer reproduces what the constructors reproduce: skip forms that rebuilding
    // through the constructors does not give back (an engine matter, not the printer's)
    let rebuilt = ctx.map_bottom_up(&[e], |c, n, kids| c.rebuild(n, kids))[0];
    if rebuilt != e {
        return;
    }
    match parse(&mut ctx, &text) {
        Ok(back) => assert_eq!(
            back,
            e,
            "{src:?} printed as {text:?} read back as {:?}",
            to_text(&ctx, back)
        ),
        // printing may add parentheses, so a text near the depth limit may exceed it
        Err(err) if err.message.contains("depth limit") => {}
        Err(err) => panic!("{src:?} printed as {text:?} does not parse: {err}"),
    }
});
