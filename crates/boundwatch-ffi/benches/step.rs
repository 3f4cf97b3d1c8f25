//! The step through the C interface against the Rust step: the same pre-parsed ACC log (a
//! closed loop with noise inside the bounds), a fresh runtime per pass, with the example's bank
//! and shield (`acc`, candidate commands included) and nominal (`acc_nominal`: the file without
//! `[faults]` and `[shield]`).

use boundwatch::config::SystemFile;
use boundwatch::design::design;
use boundwatch::runtime::Runtime;
use boundwatch::scenario::{next_state_with_effect, Rng};
use boundwatch_ffi::*;
use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use std::hint::black_box;
use std::path::Path;
use std::ptr;

const SAMPLES: usize = 2_000;

/// (t, y, candidate) of a closed-loop ACC run.
fn acc_log(spec: &SystemFile) -> Vec<(f64, Vec<f64>, f64)> {
    let model = &spec.model;
    let mut rng = Rng::new(1);
    let u = model.bounds.u.lower.clone();
    let mut x = vec![50.0, 20.0, 0.0, 10.0, 20.0, 0.0];
    (0..SAMPLES)
        .map(|k| {
            let v: Vec<f64> = (0..6).map(|_| rng.uniform(-9e-4, 9e-4)).collect();
            let y = model.output(&x, &v);
            let t = k as f64 * model.ts;
            let command = model.network_output(&y, &u)[0];
            x = next_state_with_effect(model, &x, &model.network_effect(&y, &u), &[0.0], &[0.0; 6]);
            (t, y, command)
        })
        .collect()
}

fn step(c: &mut Criterion) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let text = std::fs::read_to_string(dir.join("acc.toml")).unwrap();
    let nominal = text[..text.find("\n[faults]").expect("acc.toml has [faults] after its other sections")].to_string();
    let network = std::fs::read(dir.join("acc_controller.json")).unwrap();
    let mut group = c.benchmark_group("runtime_update");
    group.throughput(Throughput::Elements(SAMPLES as u64));
    for (name, toml, shielded) in [("acc", &text, true), ("acc_nominal", &nominal, false)] {
        let net = boundwatch::io::parse_json_network(std::str::from_utf8(&network).unwrap(), "network").unwrap();
        let spec = SystemFile::from_parts(toml, "acc.toml", net).unwrap();
        let gain = design(&spec.model, &spec.design).unwrap();
        let log = acc_log(&spec);
        let rust = Runtime::from_system_file(&spec, &gain).unwrap();
        group.bench_function(format!("{name}_rust"), |b| {
            b.iter_batched_ref(
                || rust.clone(),
                |rt| {
                    for (t, y, command) in &log {
                        let r = if shielded {
                            rt.update_shielded(*t, y, None, std::slice::from_ref(command))
                        } else {
                            rt.update(*t, y, None)
                        };
                        black_box(r.unwrap().x().upper()[0]);
                    }
                },
                BatchSize::LargeInput,
            )
        });
        let mut system = ptr::null_mut();
        let status = bw_system_from_memory(
            toml.as_ptr().cast(),
            toml.len(),
            network.as_ptr(),
            network.len(),
            c"json".as_ptr(),
            &mut system,
        );
        assert_eq!(status, bw_status::BW_OK);
        let mut gain = ptr::null_mut();
        assert_eq!(bw_gain_design(system, &mut gain), bw_status::BW_OK);
        let mut runtime = ptr::null_mut();
        assert_eq!(bw_runtime_new(system, gain, &mut runtime), bw_status::BW_OK);
        let mut bytes = 0;
        bw_record_storage(runtime, &mut bytes);
        let mut storage = vec![0u64; bytes / 8 + 1];
        let mut record = std::mem::MaybeUninit::<bw_record>::zeroed();
        assert_eq!(
            bw_record_bind(runtime, record.as_mut_ptr(), storage.as_mut_ptr().cast(), storage.len() * 8),
            bw_status::BW_OK
        );
        let mut record = unsafe { record.assume_init() };
        bw_runtime_free(runtime);
        group.bench_function(format!("{name}_c_interface"), |b| {
            b.iter_batched(
                || {
                    let mut runtime = ptr::null_mut();
                    assert_eq!(bw_runtime_new(system, gain, &mut runtime), bw_status::BW_OK);
                    runtime
                },
                |runtime| {
                    for (t, y, command) in &log {
                        let candidate = if shielded { command as *const f64 } else { ptr::null() };
                        let status = bw_runtime_update(runtime, *t, y.as_ptr(), ptr::null(), candidate, &mut record);
                        assert_eq!(status, bw_status::BW_OK);
                        black_box(unsafe { *record.x_upper });
                    }
                    bw_runtime_free(runtime);
                },
                BatchSize::LargeInput,
            )
        });
        bw_gain_free(gain);
        bw_system_free(system);
    }
    group.finish();
}

criterion_group!(benches, step);
criterion_main!(benches);
