//! The README's library example, as written there (paths relative to the repository root).

#[test]
fn readme_example_runs() -> Result<(), boundwatch::Error> {
    use boundwatch::{design, io::SystemFile, monitor::Monitor, observer::Observer};
    std::env::set_current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../..")).unwrap();

    let spec = SystemFile::load("examples/acc.toml".as_ref(), None)?;
    let gain = design::design(&spec.model, &spec.design)?;
    let mut observer = Observer::new(&spec.model, &gain, spec.options)?;
    let mut monitor = Monitor::new(spec.safety.clone(), spec.model.n(), spec.model.p())?;
    let (u_lo, u_hi) = (&spec.model.bounds.u.lower, &spec.model.bounds.u.upper);
    let y = [50.0, 20.0, 0.0, 10.0, 20.0, 0.0];
    let step = observer.step(&y, u_lo, u_hi)?;
    println!("x ∈ [{:?}, {:?}]", step.x_lower, step.x_upper);
    let report = monitor.evaluate(&step);
    assert_eq!(report.now.len(), 2);
    Ok(())
}
