//! hamel: unified flight mechanics and aeroelasticity — models, analyses, results and plots.
//!
//! Modules so far:
//! * [`plot`]: PNG / SVG plots (time histories, x–y curves, root loci, stability charts)
//!   with an embedded font, so they render on machines without system fonts;
//! * [`results`]: output folders that appear whole or not at all, CSV / JSON / text writers;
//! * [`progress`]: a terminal progress bar and a dependency-free progress callback type.

pub mod plot;
pub mod progress;
pub mod results;
pub mod session;
pub mod spec;
pub mod analysis;
pub mod case;
pub mod period;
pub mod system;
