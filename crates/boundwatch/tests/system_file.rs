//! Every validation error path of the system file names the key and the problem.

use boundwatch::config::SystemFile;
use boundwatch::design::design;
use boundwatch::io::parse_json_network;
use boundwatch::network::Network;

const NET: &str = r#"{"layers": [{"weights": [[0.1, 0.2, 0.3]], "bias": [0.0], "activation": "tanh"},
                                 {"weights": [[1.0], [0.5]], "bias": [0.0, 0.0], "activation": "linear"}]}"#;

const BASE: &str = r#"
[plant]
a = [[0.9, 0.05], [0.15, 0.75]]
c = [[1.0, 0.0], [0.0, 1.0]]
ts = 0.05
b = [[0.05, 0.0], [0.0, 0.05]]

[network]
from_y = [[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]]
from_u = [[0.0], [0.0], [1.0]]

[bounds]
x0 = { lower = [-0.6, -0.6], upper = [0.6, 0.6] }
u = { lower = [-10.0], upper = [10.0] }
w = { lower = [-0.1, -0.1], upper = [0.1, 0.1] }
v = { lower = [-0.01, -0.01], upper = [0.01, 0.01] }
"#;

fn net() -> Network {
    parse_json_network(NET, "net.json").unwrap()
}

fn parse(text: &str) -> Result<SystemFile, String> {
    SystemFile::from_parts(text, "sys.toml", net()).map_err(|e| e.to_string())
}

fn err(text: &str) -> String {
    match parse(text) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e,
    }
}

#[test]
fn base_file_is_valid_and_designs() {
    let spec = parse(BASE).unwrap();
    assert!(design(&spec.model, &spec.design).is_ok());
}

#[test]
fn unknown_key_is_named() {
    let e = err(&BASE.replace("ts = 0.05", "ts = 0.05\nsampling = 1"));
    assert!(e.contains("sys.toml") && e.contains("unknown field `sampling`"), "{e}");
}

#[test]
fn dimension_errors_are_named() {
    let e = err(&BASE.replace("c = [[1.0, 0.0], [0.0, 1.0]]", "c = [[1.0, 0.0, 0.0]]"));
    assert!(e.contains("plant.c") && e.contains("p×2"), "{e}");
    let e = err(&BASE.replace("a = [[0.9, 0.05], [0.15, 0.75]]", "a = [[0.9, 0.05], [0.15]]"));
    assert!(e.contains("sys.toml: plant.a[1]"), "{e}");
    let e = err(&BASE.replace("b = [[0.05, 0.0], [0.0, 0.05]]", "b = [[0.05, 0.0]]"));
    assert!(e.contains("sys.toml: plant.b") && e.contains("must be 2×2"), "{e}");
    // B's former key says where it went
    let e =
        err(&BASE.replace("from_u = [[0.0], [0.0], [1.0]]", "from_u = [[0.0], [0.0], [1.0]]\noutput_matrix = [[1.0]]"));
    assert!(e.contains("network.output_matrix") && e.contains("plant.b"), "{e}");
    // absent, with a network of fewer outputs than states
    let one = parse_json_network(
        r#"{"layers": [{"weights": [[0.1, 0.2, 0.3]], "bias": [0.0], "activation": "tanh"}]}"#,
        "one.json",
    )
    .unwrap();
    let e = SystemFile::from_parts(&BASE.replace("b = [[0.05, 0.0], [0.0, 0.05]]\n", ""), "sys.toml", one)
        .unwrap_err()
        .to_string();
    assert!(e.contains("plant.b") && e.contains("missing: the network has 1 outputs"), "{e}");
    let e = err(&BASE.replace("from_u = [[0.0], [0.0], [1.0]]", "from_u = [[0.0], [1.0]]"));
    assert!(e.contains("network.from_u") && e.contains("3 rows"), "{e}");
    let e = err(&BASE.replace("x0 = { lower = [-0.6, -0.6]", "x0 = { lower = [-0.6]"));
    assert!(e.contains("bounds.x0.lower") && e.contains("expected 2"), "{e}");
}

#[test]
fn non_finite_and_inverted_bounds_are_named() {
    let e = err(&BASE.replace("a = [[0.9, 0.05]", "a = [[nan, 0.05]"));
    assert!(e.contains("plant.a[0][0]") && e.contains("finite"), "{e}");
    let e = err(&BASE.replace(
        "w = { lower = [-0.1, -0.1], upper = [0.1, 0.1] }",
        "w = { lower = [-0.1, 0.2], upper = [0.1, 0.1] }",
    ));
    assert!(e.contains("bounds.w[1]") && e.contains("exceeds"), "{e}");
    let e = err(&BASE.replace("v = { lower = [-0.01, -0.01]", "v = { lower = [-inf, -0.01]"));
    assert!(e.contains("bounds.v.lower[0]") && e.contains("finite"), "{e}");
}

#[test]
fn unobservable_pair_is_accepted_for_a_fixed_gain() {
    // observability is not needed for a fixed gain's soundness: L = 0 gives Ao = A ≥ 0, Schur
    let text = BASE
        .replace("a = [[0.9, 0.05], [0.15, 0.75]]", "a = [[0.9, 0.0], [0.0, 0.75]]")
        .replace("c = [[1.0, 0.0], [0.0, 1.0]]", "c = [[1.0, 0.0]]")
        .replace("from_y = [[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]]", "from_y = [[1.0], [0.0], [0.0]]")
        .replace("v = { lower = [-0.01, -0.01], upper = [0.01, 0.01] }", "v = { lower = [-0.01], upper = [0.01] }");
    let spec = parse(&format!("{text}\n[design]\nmethod = \"fixed\"\ngain = [[0.0], [0.0]]\n")).unwrap();
    let gain = design(&spec.model, &spec.design).unwrap();
    assert!((gain.spectral_radius() - 0.9).abs() < 1e-9, "{}", gain.spectral_radius());
}

#[test]
fn plant_given_twice_or_not_at_all() {
    let e = err(&BASE.replace("b = [[0.05, 0.0], [0.0, 0.05]]", "[plant.continuous]\na = [[0.0]]\nb = [[1.0]]"));
    assert!(e.contains("plant") && e.contains("not both"), "{e}");
    let e = err(&BASE.replace("a = [[0.9, 0.05], [0.15, 0.75]]\n", ""));
    assert!(e.contains("plant") && e.contains("missing"), "{e}");
    // a continuous plant takes B as plant.continuous.b
    let e = err(&BASE.replace("a = [[0.9, 0.05], [0.15, 0.75]]\n", "").replace(
        "b = [[0.05, 0.0], [0.0, 0.05]]",
        "b = [[0.05, 0.0], [0.0, 0.05]]\n[plant.continuous]\na = [[0.0, 0.0], [0.0, 0.0]]\nb = [[1.0, 0.0], [0.0, 1.0]]",
    ));
    assert!(e.contains("sys.toml: plant.b") && e.contains("plant.continuous.b"), "{e}");
}

#[test]
fn design_section_is_checked() {
    let e = err(&format!("{BASE}\n[design]\nmethod = \"fixed\"\n"));
    assert!(e.contains("design.gain") && e.contains("required"), "{e}");
    let e = err(&format!("{BASE}\n[design]\nmethod = \"lqr\"\n"));
    assert!(e.contains("unknown variant `lqr`"), "{e}");
    let fixed = parse(&format!("{BASE}\n[design]\nmethod = \"fixed\"\ngain = [[0.9, 0.05], [0.15, 0.75]]\n")).unwrap();
    let g = design(&fixed.model, &fixed.design).unwrap();
    assert_eq!(g.ao().amax(), 0.0);
    let bad = parse(&format!("{BASE}\n[design]\nmethod = \"fixed\"\ngain = [[1.0, 0.5], [0.5, 1.0]]\n")).unwrap();
    let e = design(&bad.model, &bad.design).unwrap_err().to_string();
    assert!(e.contains("non-negative") && e.contains("entry (0, 0)"), "{e}");
    // Theorem 4's two formulations give the same ρ (the LMI with the `lmi` feature; without it
    // the key names the feature); the key belongs to hinf only
    let rho = |f: &str| {
        let spec = parse(&format!("{BASE}\n[design]\nmethod = \"hinf\"\nformulation = \"{f}\"\n")).unwrap();
        design(&spec.model, &spec.design).unwrap().rho().unwrap()
    };
    let socp = rho("socp");
    if cfg!(feature = "lmi") {
        let lmi = rho("lmi");
        assert!((socp - lmi).abs() <= 1e-6 * lmi, "{socp} vs {lmi}");
    } else {
        let e = err(&format!("{BASE}\n[design]\nmethod = \"hinf\"\nformulation = \"lmi\"\n"));
        assert!(e.contains("sys.toml: design.formulation") && e.contains("`lmi` feature"), "{e}");
    }
    let e = err(&format!("{BASE}\n[design]\nmethod = \"lp\"\nformulation = \"lmi\"\n"));
    assert!(e.contains("design.formulation") && e.contains("hinf"), "{e}");
    let e = err(&format!("{BASE}\n[design]\nmethod = \"hinf\"\nformulation = \"sdp\"\n"));
    assert!(e.contains("unknown variant `sdp`"), "{e}");
    // the fallbacks are on by default and belong to hinf only
    let spec =
        parse(&format!("{BASE}\n[design]\nmethod = \"hinf\"\nfallback_lp = false\nfallback_formulation = false\n"))
            .unwrap();
    match &spec.design {
        boundwatch::design::DesignMethod::Hinf(s) => assert!(!s.fallback_lp && !s.fallback_formulation),
        other => panic!("{other:?}"),
    }
    match &parse(&format!("{BASE}\n[design]\nmethod = \"hinf\"\n")).unwrap().design {
        boundwatch::design::DesignMethod::Hinf(s) => assert!(s.fallback_lp && s.fallback_formulation),
        other => panic!("{other:?}"),
    }
    for key in ["fallback_lp", "fallback_formulation"] {
        let e = err(&format!("{BASE}\n[design]\nmethod = \"lp\"\n{key} = true\n"));
        assert!(e.contains(&format!("design.{key}")) && e.contains("hinf"), "{e}");
    }
}

#[test]
fn infeasible_design_says_which_condition() {
    let text = BASE
        .replace("a = [[0.9, 0.05], [0.15, 0.75]]", "a = [[0.5, -0.3], [0.4, 0.2]]")
        .replace("c = [[1.0, 0.0], [0.0, 1.0]]", "c = [[1.0, 0.0]]")
        .replace("from_y = [[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]]", "from_y = [[1.0], [0.0], [0.0]]")
        .replace("v = { lower = [-0.01, -0.01], upper = [0.01, 0.01] }", "v = { lower = [-0.01], upper = [0.01] }");
    let spec = parse(&text).unwrap();
    let e = design(&spec.model, &spec.design).unwrap_err().to_string();
    assert!(e.contains("design failed") && e.contains("(9b)"), "{e}");
}

#[test]
fn simulation_section_must_respect_the_bounds() {
    let e = err(&format!("{BASE}\n[simulation]\nx0 = [0.7, 0.0]\n"));
    assert!(e.contains("simulation.x0") && e.contains("outside bounds.x0"), "{e}");
    let e = err(&format!(
        "{BASE}\n[simulation]\nx0 = [0.0, 0.0]\nu = {{ kind = \"sine\", amplitude = [11.0], omega = 0.1 }}\n"
    ));
    assert!(e.contains("simulation.u.amplitude[0]") && e.contains("outside the bounds"), "{e}");
}

#[test]
fn network_errors_are_named() {
    let e =
        parse_json_network(r#"{"layers": [{"weights": [[1.0]], "bias": [0.0], "activation": "softplus"}]}"#, "n.json")
            .unwrap_err()
            .to_string();
    assert!(e.contains("n.json: layers[0].activation") && e.contains("unknown activation 'softplus'"), "{e}");
    let e = parse_json_network(
        r#"{"layers": [{"weights": [[1.0, 2.0]], "bias": [0.0, 1.0], "activation": "relu"}]}"#,
        "n.json",
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("layers[0].bias") && e.contains("2 entries but weights has 1 rows"), "{e}");
    let e = parse_json_network("{\"layers\": [", "n.json").unwrap_err().to_string();
    assert!(e.starts_with("n.json:"), "{e}");
    let e = parse_json_network(
        r#"{"layers": [{"weights": [[1.0]], "bias": [0.0], "activation": "leaky_relu"}]}"#,
        "n.json",
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("slope"), "{e}");
    let e = parse_json_network(
        r#"{"layers": [{"weights": [[1.0]], "bias": [0.0], "activation": "tanh"}, {"weights": [[1.0, 1.0]], "bias": [0.0], "activation": "linear"}]}"#,
        "n.json",
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("n.json: network.layers[1]") && e.contains("takes 2 inputs"), "{e}");
    let e = SystemFile::load(std::path::Path::new("/nonexistent/sys.toml"), None).unwrap_err().to_string();
    assert!(e.contains("/nonexistent/sys.toml"), "{e}");
}

#[test]
#[ignore = "needs ../shared/models (the paper's controller); CI runs it with --ignored where present"]
fn the_shared_acc_controller_matches_its_reference_value() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/models/acc_tanh20_xiang.json");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let net = parse_json_network(&text, "acc_tanh20_xiang.json").unwrap();
    let out = net.eval(&[30.0, 1.4, 30.1, 89.5, 2.0]);
    assert!((out[0] - 0.00194007).abs() < 1e-8, "{}", out[0]);
}

#[test]
#[ignore = "needs ../shared/models (the paper's controller); CI runs it with --ignored where present"]
fn the_shared_onnx_controller_loads_and_matches() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/models");
    let onnx = dir.join("acc_tanh20_xiang.onnx");
    assert!(onnx.exists(), "{} is not present", onnx.display());
    let net = boundwatch::io::load_network(&onnx).unwrap();
    assert_eq!((net.inputs(), net.outputs(), net.layers().len()), (5, 1, 2));
    let out = net.eval(&[30.0, 1.4, 30.1, 89.5, 2.0])[0];
    // float32 weights evaluated in f64: within float32 rounding of the reference 0.00193977
    assert!((out - 0.00193977).abs() < 2e-6, "{out}");
    let json = boundwatch::io::load_network(&dir.join("acc_tanh20_xiang.json")).unwrap();
    assert!((out - json.eval(&[30.0, 1.4, 30.1, 89.5, 2.0])[0]).abs() < 1e-6);
}

/// A linear plant needs no `[network]`: the observer sees f = 0 and stays sound.
#[test]
fn a_linear_plant_needs_no_network_section() {
    let text = r#"
[plant]
a = [[0.5, 0.1], [0.0, 0.4]]
c = [[1.0, 0.0]]
[bounds]
x0 = { lower = [-1.0, -1.0], upper = [1.0, 1.0] }
v = { lower = [-0.01], upper = [0.01] }
w = { lower = [-0.001, -0.001], upper = [0.001, 0.001] }
[design]
method = "fixed"
gain = [[0.4], [0.0]]
"#;
    let spec = SystemFile::from_toml_str(text, std::path::Path::new(".")).expect("a linear plant loads");
    let gain = boundwatch::design::design(&spec.model, &spec.design).expect("the fixed gain verifies");
    let mut observer = boundwatch::observer::Observer::new(&spec.model, &gain, spec.options).expect("observer");
    // x[t+1] = A x[t] + w from x = 0 with w = 0: the truth stays 0
    for _ in 0..50 {
        let step = observer.step(&[0.0], &[], &[]).expect("step");
        assert!(step.x().contains(&[0.0, 0.0]));
        assert!(step.x_pred().upper()[1] - step.x_pred().lower()[1] < 1.0);
    }
    // a B without a network to carry is refused, not silently multiplied by f = 0
    let with_b = text.replace("c = [[1.0, 0.0]]", "b = [[1.0], [0.0]]\nc = [[1.0, 0.0]]");
    let e = SystemFile::from_toml_str(&with_b, std::path::Path::new(".")).unwrap_err().to_string();
    assert!(e.contains("plant.b") && e.contains("without [network]"), "{e}");
    let continuous = text.replace(
        "a = [[0.5, 0.1], [0.0, 0.4]]\nc = [[1.0, 0.0]]",
        "c = [[1.0, 0.0]]\nts = 0.1\n[plant.continuous]\na = [[-1.0, 0.0], [0.0, -2.0]]\nb = [[B]]",
    );
    let e = SystemFile::from_toml_str(&continuous.replace("[[B]]", "[[1.0], [0.0]]"), std::path::Path::new("."))
        .unwrap_err()
        .to_string();
    assert!(e.contains("plant.continuous.b") && e.contains("give zeros"), "{e}");
    let zero_b =
        continuous.replace("[[B]]", "[[0.0], [0.0]]").replace("gain = [[0.4], [0.0]]", "gain = [[0.1], [0.0]]");
    SystemFile::from_toml_str(&zero_b, std::path::Path::new(".")).expect("a continuous linear plant with B = 0 loads");
}

/// A network file that cannot be read is named together with the system file and key.
#[test]
fn a_missing_network_file_names_the_system_file_and_key() {
    let text = r#"
[plant]
a = [[0.5]]
c = [[1.0]]
[network]
file = "nonexistent.json"
[bounds]
x0 = { lower = [-1.0], upper = [1.0] }
v = { lower = [-0.01], upper = [0.01] }
"#;
    let e = SystemFile::from_toml_str(text, std::path::Path::new(".")).unwrap_err().to_string();
    assert!(e.contains("nonexistent.json") && e.contains("network.file of system file"), "{e}");
}

/// Issue case: C = I with entries 1e7 in A is observable (rank 3 exactly) and must not be
/// rejected; a fixed gain with A − LC = 0.25 I verifies, and the design runs.
#[test]
fn a_badly_scaled_full_rank_pair_is_accepted() {
    let plant = r#"
[plant]
a = [[0.5, 1e7, 0.0], [0.0, 0.5, 1e7], [0.0, 0.0, 0.5]]
c = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
[bounds]
x0 = { lower = [-1.0, -1.0, -1.0], upper = [1.0, 1.0, 1.0] }
v = { lower = [-0.01, -0.01, -0.01], upper = [0.01, 0.01, 0.01] }
"#;
    let fixed =
        format!("{plant}[design]\nmethod = \"fixed\"\ngain = [[0.25, 1e7, 0.0], [0.0, 0.25, 1e7], [0.0, 0.0, 0.25]]\n");
    let spec = SystemFile::from_toml_str(&fixed, std::path::Path::new(".")).expect("a full-rank pair loads");
    let gain = design(&spec.model, &spec.design).expect("A − LC = 0.25 I verifies");
    assert!(gain.spectral_radius() >= 0.25 && gain.spectral_radius() < 0.2501, "{}", gain.spectral_radius());
    let spec = SystemFile::from_toml_str(plant, std::path::Path::new(".")).expect("loads for a design");
    let gain = design(&spec.model, &spec.design).expect("Theorem 4 designs the badly scaled plant");
    assert!(gain.spectral_radius() < 1.0 && gain.min_ao() >= 0.0);
}
