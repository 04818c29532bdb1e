//! quirk-merge: event files in and out (LHE, HepMC2, HepMC3), the quirk
//! signal (thermal pion radiation plus annihilation jets) merged into them,
//! and the track observables of the quirk search.
//!
//! The library is organised as the data flows:
//! - [`event`]: the format-neutral event model (arenas of particles and vertices),
//! - [`io`]: one reader and one writer per format, plus format detection and gzip,
//! - [`kinematics`] and [`pdg`]: four-vectors, boosts and the particle table,
//! - [`radiation`] and [`merge`]: the quirk signal,
//! - the binaries in `src/bin/` are thin layers over these modules.
#![forbid(unsafe_code)]
// println!/eprintln! panic when the stream cannot be written (a closed pipe, 2>/dev/full):
// messages go through cli::stderr_line, outputs through io::Output.
#![deny(clippy::print_stdout, clippy::print_stderr)]

pub mod cli;
pub mod convert;
pub mod error;
pub mod event;
pub mod io;
pub mod kinematics;
pub mod merge;
pub mod observe;
pub mod pdg;
pub mod pipeline;
pub mod radiation;

pub use error::{Error, Result};
pub use event::{Event, Particle, ParticleId, RunInfo, Vertex, VertexId};
pub use kinematics::FourVector;
