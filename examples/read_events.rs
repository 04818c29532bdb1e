//! Read an event file of any supported format (LHE, HepMC2, HepMC3, gzip or
//! not) and print the number of events, particles and the summed momentum of
//! the final state. The smallest use of the library's readers:
//!
//!     cargo run --release --example read_events -- file.hepmc2.gz

use quirk_merge::{io, Event};

fn main() {
    let Some(path) = std::env::args().nth(1) else {
        eprintln!("usage: read_events FILE");
        std::process::exit(1);
    };
    let run = || -> quirk_merge::Result<(u64, u64, [f64; 4])> {
        let mut reader = io::open_reader(&path)?;
        let mut event = Event::new();
        let (mut events, mut particles) = (0u64, 0u64);
        let mut sum = [0.0f64; 4];
        while reader.read_event(&mut event)? {
            events += 1;
            particles += event.particles.len() as u64;
            for p in event.particles.iter().filter(|p| p.status == 1) {
                sum[0] += p.momentum.px;
                sum[1] += p.momentum.py;
                sum[2] += p.momentum.pz;
                sum[3] += p.momentum.e;
            }
        }
        Ok((events, particles, sum))
    };
    match run() {
        Ok((events, particles, sum)) => {
            println!("{path}: {events} events, {particles} particles, final state sum (px, py, pz, E) = {sum:?}")
        }
        Err(e) => {
            eprintln!("read_events: {e}");
            std::process::exit(e.exit_code());
        }
    }
}
