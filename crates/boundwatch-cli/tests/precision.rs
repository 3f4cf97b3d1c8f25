//! `boundwatch bounds --precision`: f32 bounds contain the f64 ones and float32 evaluations;
//! an unknown precision is an error naming the option.

use std::path::PathBuf;
use std::process::{Command, Output};

fn run(args: &[&str]) -> Output {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    Command::new(env!("CARGO_BIN_EXE_boundwatch")).args(args).current_dir(root).output().expect("the binary runs")
}

fn bounds(z: &str, method: &str, precision: &str) -> (f64, f64) {
    let out = run(&[
        "bounds",
        "examples/acc_controller.json",
        "--lower",
        z,
        "--upper",
        z,
        "--method",
        method,
        "--precision",
        precision,
        "--json",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    (v["lower"][0].as_f64().unwrap(), v["upper"][0].as_f64().unwrap())
}

#[test]
fn f32_bounds_contain_the_float32_evaluation_at_a_point() {
    let z = [30.0, 1.4, 20.5, 40.25, -0.3];
    let text = z.map(|v| v.to_string()).join(",");
    let net = boundwatch::io::load_network(
        &PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples/acc_controller.json"),
    )
    .unwrap();
    let f32_value = net.with_precision(boundwatch::network::Precision::F32).eval(&z)[0];
    for method in ["ibp", "crown"] {
        let (lo64, hi64) = bounds(&text, method, "f64");
        let (lo32, hi32) = bounds(&text, method, "f32");
        assert!(lo32 <= lo64 && hi64 <= hi32, "{method}: f32 [{lo32}, {hi32}] ⊉ f64 [{lo64}, {hi64}]");
        assert!(lo32 <= f32_value && f32_value <= hi32, "{method}: {f32_value} not in [{lo32}, {hi32}]");
        assert!(hi32 - lo32 < 1e-3, "{method}: f32 point bounds [{lo32}, {hi32}]");
    }
}

#[test]
fn unknown_precision_is_named() {
    let out = run(&[
        "bounds",
        "examples/acc_controller.json",
        "--lower",
        "0,0,0,0,0",
        "--upper",
        "0,0,0,0,0",
        "--precision",
        "half",
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--precision") && err.contains("half"), "{err}");
}
