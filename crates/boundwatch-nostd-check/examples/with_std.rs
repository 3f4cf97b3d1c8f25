//! The no_std check's run on the std build: the same step lines on stdout (CI compares them
//! with the no_std binary's, byte for byte).

fn main() {
    let mut out = String::new();
    let result = boundwatch_nostd_check::run(&mut out, &|| 0);
    print!("{out}");
    match result {
        Ok(summary) => eprintln!("std: {} steps sound, {} candidates accepted", summary.steps, summary.accepted),
        Err(failure) => {
            eprintln!("std: {failure}");
            std::process::exit(1);
        }
    }
}
