//! The Rust loop `Observer.run` is measured against (bench/speed.py): the same ACC steps over
//! the same T × 6 log, (a) keeping every field of every step as `run` does, (b) stepping only.
//! CPU time, best of three.
//!
//! ```sh
//! python crates/boundwatch-py/bench/speed.py --save target/acc_y.f64
//! cargo run --release -p boundwatch-py --example rust_loop -- target/acc_y.f64
//! ```

use boundwatch::{config::SystemFile, design, observer::Observer};
use std::path::Path;

/// CPU time of this process in seconds.
fn cpu_seconds() -> f64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: clock_gettime writes one timespec through a valid pointer
    unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut ts) };
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let log = std::env::args().nth(1).ok_or("usage: rust_loop LOG.f64 (raw float64, T × 6)")?;
    let bytes = std::fs::read(&log)?;
    let y: Vec<f64> =
        bytes.chunks_exact(8).map(|c| f64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]])).collect();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/acc.toml");
    let spec = SystemFile::load(&root, None)?;
    let gain = design::design(&spec.model, &spec.design)?;
    let (lo, hi) = (&spec.model.bounds.u.lower, &spec.model.bounds.u.upper);
    let (p, rows) = (spec.model.p(), y.len() / spec.model.p());
    let (mut keeping, mut stepping) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..3 {
        let mut observer = Observer::new(&spec.model, &gain, spec.options)?;
        let start = cpu_seconds();
        let mut fields: [Vec<f64>; 8] = std::array::from_fn(|_| Vec::with_capacity(rows * p));
        let mut faults = Vec::with_capacity(rows * p);
        for t in 0..rows {
            let s = observer.step(&y[t * p..(t + 1) * p], lo, hi)?;
            let parts = [
                s.x().lower(),
                s.x().upper(),
                s.x_pred().lower(),
                s.x_pred().upper(),
                s.y_pred().lower(),
                s.y_pred().upper(),
                s.y().lower(),
                s.y().upper(),
            ];
            for (field, part) in fields.iter_mut().zip(parts) {
                field.extend_from_slice(part);
            }
            faults.extend_from_slice(s.faults());
        }
        keeping = keeping.min(cpu_seconds() - start);
        std::hint::black_box((&fields, &faults));

        let mut observer = Observer::new(&spec.model, &gain, spec.options)?;
        let start = cpu_seconds();
        let mut sum = 0.0;
        for t in 0..rows {
            sum += observer.step(&y[t * p..(t + 1) * p], lo, hi)?.x().lower()[0];
        }
        stepping = stepping.min(cpu_seconds() - start);
        std::hint::black_box(sum);
    }
    println!("Rust loop, {rows} steps (CPU): keeping every field {keeping:.3} s, stepping only {stepping:.3} s");
    Ok(())
}
