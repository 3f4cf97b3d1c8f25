//! The `boundwatch` binary end to end: outputs, JSON keys, exit statuses, error messages.

use std::io::Write;
use std::path::PathBuf;
use std::process::{Command, Output, Stdio};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_boundwatch")).args(args).current_dir(root()).output().expect("the binary runs")
}

fn run_with_input(args: &[&str], input: &str) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_boundwatch"))
        .args(args)
        .current_dir(root())
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary runs");
    child.stdin.take().unwrap().write_all(input.as_bytes()).unwrap();
    child.wait_with_output().unwrap()
}

#[test]
fn design_json_has_the_documented_keys() {
    let out = run(&["design", "examples/numerical.toml", "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["gain"].as_array().unwrap().len(), 2);
    assert!((v["rho"].as_f64().unwrap() - 2.905).abs() < 2e-3);
    assert!(v["spectral_radius"].as_f64().unwrap() < 1.0);
}

/// `design --formulation` replaces the file's `[design] formulation`: "socp" designs and the
/// solve record says so; "lmi" designs with the same ρ in a build with the `lmi` feature and
/// otherwise exits with status 2 naming the option and the feature; an unknown name is refused.
#[test]
fn design_formulation_option() {
    let design =
        |formulation: &str| run(&["design", "examples/numerical.toml", "--json", "--formulation", formulation]);
    let out = design("socp");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let socp: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(socp["solve"]["formulation"], "socp");
    let out = design("lmi");
    if cfg!(feature = "lmi") {
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let lmi: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(lmi["solve"]["formulation"], "lmi");
        let (rs, rl) = (socp["rho"].as_f64().unwrap(), lmi["rho"].as_f64().unwrap());
        assert!((rs - rl).abs() <= 1e-4 * rl, "ρ socp {rs}, lmi {rl}");
    } else {
        assert_eq!(out.status.code(), Some(2));
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("--formulation") && err.contains("`lmi` feature"), "{err}");
        assert!(out.stdout.is_empty());
    }
    let out = design("sdp");
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--formulation"));
}

#[test]
fn bounds_json_contains_the_evaluation() {
    let out = run(&[
        "bounds",
        "examples/acc_controller.json",
        "--lower",
        "30,1.4,20,40,-1",
        "--upper",
        "30,1.4,21,41,1",
        "--json",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let (lo, hi) = (v["lower"][0].as_f64().unwrap(), v["upper"][0].as_f64().unwrap());
    // the values are the library's, and they contain the network's output over the box
    let net = boundwatch::io::load_network(&root().join("examples/acc_controller.json")).unwrap();
    let (lower, upper) = ([30.0, 1.4, 20.0, 40.0, -1.0], [30.0, 1.4, 21.0, 41.0, 1.0]);
    let (l, u) =
        boundwatch::bounds::compute_bounds(&net, &lower, &upper, boundwatch::bounds::BoundMethod::Ibp).unwrap();
    assert_eq!((lo, hi), (l[0], u[0]));
    for k in 0..=20 {
        let s = k as f64 / 20.0;
        let z: Vec<f64> = lower.iter().zip(&upper).map(|(a, b)| a + s * (b - a)).collect();
        let out = net.eval(&z)[0];
        assert!(lo <= out && out <= hi, "{out} ∉ [{lo}, {hi}] at {z:?}");
    }
    let bad = run(&["bounds", "examples/acc_controller.json", "--lower", "1,2", "--upper", "3,4"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("expected 5"));
    let bad =
        run(&["bounds", "examples/acc_controller.json", "--lower", "30,1.4,22,40,-1", "--upper", "30,1.4,21,41,1"]);
    assert!(String::from_utf8_lossy(&bad.stderr).contains("exceeds upper bound"));
    let bad = run(&[
        "bounds",
        "examples/acc_controller.json",
        "--lower",
        "30,1.4,20,40,-1",
        "--upper",
        "30,1.4,21,41,1",
        "--method",
        "deeppoly",
    ]);
    assert!(String::from_utf8_lossy(&bad.stderr).contains("unknown bound method 'deeppoly'"));
}

#[test]
fn bounds_with_crown_and_a_vnnlib_spec() {
    let dir = std::env::temp_dir().join(format!("boundwatch-cli-vnnlib-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let spec = dir.join("box.vnnlib");
    let mut text = String::from("; the box of bounds_json_contains_the_evaluation\n");
    for (i, (lo, hi)) in [(30.0, 30.0), (1.4, 1.4), (20.0, 21.0), (40.0, 41.0), (-1.0, 1.0)].iter().enumerate() {
        text += &format!("(declare-const X_{i} Real)\n(assert (and (>= X_{i} {lo}) (<= X_{i} {hi})))\n");
    }
    text += "(declare-const Y_0 Real)\n(assert (<= Y_0 0.0))\n";
    std::fs::write(&spec, text).unwrap();
    let spec_arg = spec.display().to_string();
    let mut widths = Vec::new();
    for method in ["ibp", "crown"] {
        let out = run(&["bounds", "examples/acc_controller.json", "--spec", &spec_arg, "--method", method, "--json"]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let (lo, hi) = (v["lower"][0].as_f64().unwrap(), v["upper"][0].as_f64().unwrap());
        assert!(lo < hi);
        widths.push(hi - lo);
    }
    assert!(widths[1] <= widths[0], "CROWN {} wider than IBP {}", widths[1], widths[0]);
    // a disjunction of two input regions is not one box: the line is named
    std::fs::write(&spec, "(declare-const X_0 Real)\n(assert (or (<= X_0 1) (>= X_0 2)))\n").unwrap();
    let bad = run(&["bounds", "examples/acc_controller.json", "--spec", &spec_arg]);
    assert_eq!(bad.status.code(), Some(2));
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(err.contains("box.vnnlib:2") && err.contains("disjunction"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn file_level_problems_exit_with_status_2() {
    for (args, needle) in [
        (vec!["design", "examples/missing.toml"], "examples/missing.toml"),
        (vec!["design", "examples/acc.toml", "--network", "nowhere.onnx"], "nowhere.onnx"),
        (vec!["design", "examples/acc.toml", "--network", "README.md"], "unknown network format"),
        (vec!["design", "examples/acc.toml", "--network", "examples/numerical_net.json"], "network.from_y"),
    ] {
        let out = run(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "{args:?}: {err}");
    }
}

#[test]
fn monitor_streams_records_and_error_records() {
    let input = "t,p_l,v_l,a_l,p_e,v_e,a_e\n0,50,20,0,10,20,0\nbad\n0.05,51,20,0,11,20,0\n";
    let out = run_with_input(&["monitor", "examples/acc.toml", "--input", "-"], input);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let lines: Vec<serde_json::Value> =
        String::from_utf8_lossy(&out.stdout).lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(lines.len(), 3);
    // examples/acc.toml has [faults]: the record schema with the bank's fields, nothing else
    let mut keys: Vec<&str> = lines[0].as_object().unwrap().keys().map(String::as_str).collect();
    let mut schema: Vec<&str> = boundwatch::runtime::record_field_names(true, false).collect();
    keys.sort_unstable();
    schema.sort_unstable();
    assert_eq!(keys, schema);
    assert_eq!(lines[0]["unbounded"], false);
    assert_eq!(lines[1]["line"], 3);
    assert!(lines[1]["error"].as_str().unwrap().contains("'bad'"));
    // the bounds are the library's run-time monitor's, on the same samples
    let spec = boundwatch::config::SystemFile::load(&root().join("examples/acc.toml"), None).unwrap();
    let gain = boundwatch::design::design(&spec.model, &spec.design).unwrap();
    // examples/acc.toml declares [faults]: the monitor runs the bank of observers
    let mut monitor = boundwatch::runtime::Runtime::from_system_file(&spec, &gain).unwrap();
    for (line, (t, y)) in
        [(0, (0.0, [50.0, 20.0, 0.0, 10.0, 20.0, 0.0])), (2, (0.05, [51.0, 20.0, 0.0, 11.0, 20.0, 0.0]))]
    {
        let record = monitor.update(t, &y, None).unwrap();
        for (key, values, down) in [("x_lower", record.x().lower(), true), ("x_upper", record.x().upper(), false)] {
            let written: Vec<f64> = lines[line][key].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
            for (w, v) in written.iter().zip(values) {
                // written on the safe side of the computed bound, and close to it
                assert!(if down { w <= v } else { w >= v }, "{key}: {w} vs {v}");
                assert!((w - v).abs() <= 1e-12 * v.abs().max(1.0), "{key}: {w} vs {v}");
            }
        }
        assert_eq!(lines[line]["degraded"], false);
    }
}

#[test]
fn simulate_writes_csv_figures_and_summary() {
    let dir = std::env::temp_dir().join(format!("boundwatch-sim-{}", std::process::id()));
    let out = run(&["simulate", "examples/numerical.toml", "--steps", "300", "--out", dir.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    for f in ["simulation.csv", "simulation.svg", "simulation.png", "summary.json"] {
        assert!(dir.join(f).exists(), "{f}");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["violations"], 0);
    let csv = std::fs::read_to_string(dir.join("simulation.csv")).unwrap();
    assert_eq!(csv.lines().count(), 301);
    let _ = std::fs::remove_dir_all(dir);
}

/// A demo with a controller that cannot be read fails before it writes anything.
#[test]
fn demo_checks_its_controller_before_writing() {
    let out = std::env::temp_dir().join(format!("boundwatch-demo-bad-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_boundwatch"))
        .args(["demo", "--controller", "nope.onnx", "--out"])
        .arg(&out)
        .output()
        .expect("runs");
    assert_eq!(status.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&status.stderr).contains("nope.onnx"));
    assert!(!out.exists(), "the demo wrote {} before checking its inputs", out.display());
}

#[test]
fn csv_outputs_quote_names_and_the_monitor_reads_them_back() {
    // state and output names with a comma and a quote stay one column each
    let dir = std::env::temp_dir().join(format!("boundwatch-cli-csv-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(root().join("examples/numerical.toml")).unwrap().replace(
        "state_names = [\"x1\", \"x2\"]",
        "state_names = [\"x,1\", \"x\\\"2\"]\noutput_names = [\"y,1\", \"y2\"]",
    );
    assert!(text.contains("output_names"), "the example's state_names line changed");
    std::fs::write(dir.join("sys.toml"), text).unwrap();
    std::fs::copy(root().join("examples/numerical_net.json"), dir.join("numerical_net.json")).unwrap();
    let (file, out) = (dir.join("sys.toml"), dir.join("out"));
    let out_text = out.to_str().unwrap();
    let sim = run(&["simulate", file.to_str().unwrap(), "--steps", "20", "--out", out_text]);
    assert!(sim.status.success(), "{}", String::from_utf8_lossy(&sim.stderr));
    let read = |name: &str| -> Vec<csv::StringRecord> {
        let mut reader = csv::ReaderBuilder::new().has_headers(false).from_path(out.join(name)).unwrap();
        reader.records().map(|r| r.unwrap()).collect()
    };
    let simulation = read("simulation.csv");
    assert_eq!(&simulation[0][1], "x,1");
    assert_eq!(&simulation[0][6], "x\"2");
    assert!(simulation.iter().all(|r| r.len() == 11) && simulation.len() == 21);
    let measurements = read("measurements.csv");
    assert_eq!(measurements[0].iter().collect::<Vec<_>>(), ["t", "y,1", "y2"]);
    // the monitor takes the quoted header: one record per row, no error record
    let monitor = run(&["monitor", file.to_str().unwrap(), "--input", out.join("measurements.csv").to_str().unwrap()]);
    assert!(monitor.status.success(), "{}", String::from_utf8_lossy(&monitor.stderr));
    let records: Vec<serde_json::Value> =
        String::from_utf8_lossy(&monitor.stdout).lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(records.len(), 20);
    assert!(records.iter().all(|r| r.get("error").is_none()), "{:?}", records[0]);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn simulate_with_jitter_or_irregular_intervals_then_monitor_accepts_every_row() {
    let dir = std::env::temp_dir().join(format!("boundwatch-cli-timing-{}", std::process::id()));
    for (file, flag, value) in
        [("examples/acc_jitter.toml", "--jitter", "0.002"), ("examples/acc_irregular.toml", "--intervals", "0.04,0.06")]
    {
        let out = dir.join(flag.trim_start_matches('-'));
        let out_text = out.to_str().unwrap();
        let sim = run(&["simulate", file, flag, value, "--steps", "120", "--out", out_text]);
        assert!(sim.status.success(), "{}", String::from_utf8_lossy(&sim.stderr));
        let log = out.join("measurements.csv");
        let monitor = run(&["monitor", file, "--input", log.to_str().unwrap()]);
        assert!(monitor.status.success(), "{}", String::from_utf8_lossy(&monitor.stderr));
        let records = String::from_utf8(monitor.stdout).unwrap();
        assert_eq!(records.lines().count(), 120);
        assert!(!records.contains("\"error\""), "{file}: {records}");
        // the same log against the regular file: most rows are off its grid
        let regular = run(&["monitor", "examples/acc.toml", "--input", log.to_str().unwrap()]);
        assert!(String::from_utf8(regular.stdout).unwrap().matches("\"error\"").count() > 60);
    }
    let bad = run(&["simulate", "examples/acc.toml", "--intervals", "0.04", "--out", dir.to_str().unwrap()]);
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--intervals needs two numbers"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn design_reports_certified_steady_widths() {
    let out = run(&["design", "examples/acc.toml", "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let current = v["steady_width"]["current"]["width"].as_array().unwrap();
    let designed = &v["steady_width"]["designed"];
    assert_eq!(designed["gain"].as_array().unwrap().len(), 6);
    let widths = designed["width"].as_array().unwrap();
    for (c, d) in current.iter().zip(widths) {
        assert!(d.as_f64().unwrap() <= c.as_f64().unwrap() * (1.0 + 1e-9));
    }
    assert!(widths[5].as_f64().unwrap() < 2.2e-5, "{widths:?}");
}

#[test]
fn limit_prints_the_exact_hull_beside_the_monitor() {
    let dir = std::env::temp_dir().join(format!("boundwatch-limit-{}", std::process::id()));
    let out = run(&["simulate", "examples/acc.toml", "--steps", "41", "--out", dir.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let csv = dir.join("measurements.csv");
    let out = run(&["limit", "examples/acc.toml", "--input", csv.to_str().unwrap(), "--at", "20,40", "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["units"].as_array().unwrap().len(), 6);
    for at in v["at"].as_array().unwrap() {
        for key in ["x", "x_tolerant"] {
            for r in at[key]["ratio"].as_array().unwrap() {
                assert!(r.as_f64().unwrap() >= 1.0 - 1e-6, "{key}: {r}");
            }
        }
        assert_eq!(at["detail"]["nominal"]["lower"][0]["status"], "solved");
    }
    let text = run(&["limit", "examples/acc.toml", "--input", csv.to_str().unwrap(), "--at", "40"]);
    assert!(String::from_utf8_lossy(&text.stdout).contains("x_tolerant"));
    let missing = run(&["limit", "examples/acc.toml", "--input", csv.to_str().unwrap(), "--at", "400"]);
    assert_eq!(missing.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&missing.stderr).contains("no accepted row at sample 400"));
    // the numerical example's network reads the state interval: no LP limit
    let state =
        run_with_input(&["limit", "examples/numerical.toml", "--input", "-", "--at", "1"], "0,0.5,0.5\n0.05,0.5,0.5\n");
    assert_eq!(state.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&state.stderr).contains("network.source"),
        "{}",
        String::from_utf8_lossy(&state.stderr)
    );
    let _ = std::fs::remove_dir_all(dir);
}

/// `campaign --shield` prints what the study's runner computes (the same runs merged, for each
/// assurance), and its shards add up to the whole campaign.
#[test]
fn shield_campaign_is_the_study_runner_and_shards_add_up() {
    use boundwatch::config::SystemFile;
    use boundwatch_study::acc::{AccShieldRunner, Assurance, ShieldSummary};
    let args = ["campaign", "examples/acc.toml", "--shield", "--runs", "4", "--steps", "150", "--seed", "3", "--json"];
    let out = run(&args);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let whole: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let spec = SystemFile::load(&root().join("examples/acc.toml"), None).unwrap();
    let gain = boundwatch::design::design(&spec.model, &spec.design).unwrap();
    let shield = spec.shield.clone().unwrap();
    let mut runner = AccShieldRunner::new(&spec.model, &gain, spec.options, &spec.safety, &shield).unwrap();
    for (assurance, json) in
        [(Assurance::Shield, &whole), (Assurance::PaperRule, &whole["paper_rule"]), (Assurance::None, &whole["none"])]
    {
        let direct = (0..4)
            .fold(ShieldSummary::default(), |acc, index| acc.merge(&runner.run(3, index, 150, assurance).unwrap()));
        for key in ["runs", "steps", "safety_violations", "collisions", "interventions", "intervention_steps"] {
            assert_eq!(json[key], serde_json::to_value(&direct).unwrap()[key], "{assurance:?}: {key}");
        }
        assert_eq!(json["min_margin"].as_f64(), Some(direct.min_margin), "{assurance:?}");
    }
    assert_eq!(whole["runs"], 4);
    let mut steps = 0;
    for shard in ["0/2", "1/2"] {
        let mut sharded = args.to_vec();
        sharded.extend(["--shard", shard]);
        let out = run(&sharded);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(v["runs"], 2, "{shard}");
        steps += v["steps"].as_u64().unwrap();
    }
    assert_eq!(Some(steps), whole["steps"].as_u64());
}

/// `export` writes the plan's Rust source, and its C source (the committed
/// examples/c/acc_plan), and prints its memory; with [faults] (examples/acc_bank.toml) the bank
/// of every member; an unknown format is refused by name.
#[test]
fn export_writes_the_plan_and_names_what_it_refuses() {
    let out_dir = std::env::temp_dir().join(format!("boundwatch-export-{}", std::process::id()));
    let dir = out_dir.to_str().unwrap();
    let out = run(&["export", "examples/acc_nominal.toml", "--format", "rust", "--out", dir]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let bytes = |key: &str| -> usize {
        let line = stdout.lines().find(|l| l.starts_with(key)).unwrap_or_else(|| panic!("no {key} in {stdout}"));
        line[key.len()..].trim().parse().unwrap()
    };
    assert!(bytes("constant bytes:") > 1000 && bytes("state bytes:") > 100, "{stdout}");
    let source = std::fs::read_to_string(out_dir.join("boundwatch_plan.rs")).unwrap();
    assert!(
        source.contains("pub static PLAN: ::boundwatch::plan::Plan<'static>")
            && source.contains("pub struct PlanState")
    );
    std::fs::remove_dir_all(&out_dir).unwrap();
    // C: the committed examples/c/acc_plan, and the bytes the header states
    let out = run(&["export", "examples/acc_nominal.toml", "--format", "c", "--out", dir]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let bytes = |key: &str| -> usize {
        let line = stdout.lines().find(|l| l.starts_with(key)).unwrap_or_else(|| panic!("no {key} in {stdout}"));
        line[key.len()..].trim().parse().unwrap()
    };
    for name in ["boundwatch_plan.h", "boundwatch_plan.c"] {
        let written = std::fs::read_to_string(out_dir.join(name)).unwrap();
        let committed = std::fs::read_to_string(root().join("examples/c/acc_plan").join(name)).unwrap();
        assert!(written == committed, "{name} differs from examples/c/acc_plan/{name}");
    }
    let header = std::fs::read_to_string(out_dir.join("boundwatch_plan.h")).unwrap();
    assert!(header.contains(&format!("#define BOUNDWATCH_PLAN_CONSTANT_BYTES {}\n", bytes("constant bytes:"))));
    assert!(header.contains(&format!("#define BOUNDWATCH_PLAN_STATE_BYTES {}\n", bytes("state bytes:"))));
    std::fs::remove_dir_all(&out_dir).unwrap();
    // the bank: every member, its memory larger than the nominal plan's
    let out = run(&["export", "examples/acc_bank.toml", "--format", "rust", "--out", dir]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let bank_bytes = |key: &str| -> usize {
        let line = stdout.lines().find(|l| l.starts_with(key)).unwrap_or_else(|| panic!("no {key} in {stdout}"));
        line[key.len()..].trim().parse().unwrap()
    };
    assert!(bank_bytes("constant bytes:") > 12_000 && bank_bytes("state bytes:") > 7 * 2_000, "{stdout}");
    let source = std::fs::read_to_string(out_dir.join("boundwatch_plan.rs")).unwrap();
    assert!(
        source.contains("pub static BANK: ::boundwatch::plan::bank::BankPlan<'static>")
            && source.contains("pub struct BankPlanState")
            && source.contains("static M6_STEP_MAP_DENSE")
    );
    std::fs::remove_dir_all(&out_dir).unwrap();
    let out = run(&["export", "examples/acc_bank.toml", "--format", "c", "--out", dir]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("faults: export --format c does not write the bank"));
    let out = run(&["export", "examples/acc_nominal.toml", "--format", "ada", "--out", dir]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--format: unknown format 'ada'"));
}
