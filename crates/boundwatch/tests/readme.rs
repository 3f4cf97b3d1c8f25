//! The README's library example, as written there (paths relative to the repository root),
//! with its values checked.

#[test]
fn readme_example_runs() -> Result<(), boundwatch::Error> {
    use boundwatch::runtime::{Runtime, RuntimeConfig};
    use boundwatch::{config::SystemFile, design, monitor::Verdict};
    std::env::set_current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../..")).unwrap();

    let spec = SystemFile::load("examples/acc.toml".as_ref(), None)?;
    let gain = design::design(&spec.model, &spec.design)?; // verified: Ao ≥ 0, ρ(Ao) < 1
    let mut monitor = Runtime::new(RuntimeConfig::from_system_file(&spec, &gain))?;
    let y = [50.0, 20.0, 0.0, 10.0, 20.0, 0.0]; // one measurement at t = 0
    let record = monitor.update(0.0, &y, None)?; // allocation-free
    println!("x ∈ {:?}", record.x());
    for (name, verdict) in record.verdicts() {
        println!("{name}: {verdict:?}");
    }
    println!("alerts: {:?}, faults: {:?}", record.alerts().collect::<Vec<_>>(), record.faults().collect::<Vec<_>>());

    // the measurement lies in x[0]'s box: it is consistent, and the gap p_l − p_e = 40 m is safe
    assert!(record.x().contains(&y), "{:?}", record.x());
    assert_eq!(record.faults().count(), 0);
    assert!(!record.degraded());
    let verdicts: Vec<(&str, Verdict)> = record.verdicts().collect();
    assert_eq!(verdicts.len(), spec.safety.len());
    assert_eq!(verdicts[0], ("gap", Verdict::Safe), "{verdicts:?}");
    // one sampling period later, with a measurement 1 m off in p_l: a certain fault on p_l
    let x_pred = record.x_pred().to_interval_vec();
    let mut y1: Vec<f64> = x_pred.lower().iter().zip(x_pred.upper()).map(|(l, u)| 0.5 * (l + u)).collect();
    y1[0] = x_pred.upper()[0] + 1.0;
    let record = monitor.update(spec.model.ts, &y1, None)?;
    assert_eq!(record.faults().collect::<Vec<_>>(), [spec.output_names[0].as_str()]);
    Ok(())
}
