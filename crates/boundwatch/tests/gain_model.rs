//! A gain is bound to the model it was verified for: every user of a gain refuses one verified
//! for another model of the same dimensions, and a serialised gain comes back only through a
//! check against its model.

use boundwatch::config::SystemFile;
use boundwatch::design::{design, Gain, GainReport};
use boundwatch::observer::bank::{Bank, FaultModel};
use boundwatch::observer::Observer;
use boundwatch::runtime::{Runtime, RuntimeConfig};
use boundwatch::scenario::simulate;
use boundwatch::system::{BoxBounds, Model, ModelFingerprint};
use std::path::Path;

fn example() -> SystemFile {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/numerical.toml");
    SystemFile::load(&path, None).expect("numerical.toml loads")
}

/// The numerical example with one entry of A changed (same n, p, m and network).
fn other_plant(model: &Model) -> Model {
    let mut other = model.clone();
    other.a[(0, 1)] = 0.04;
    other
}

fn assert_refused(result: boundwatch::Result<impl Sized>, what: &str) {
    match result {
        Ok(_) => panic!("{what}: a gain of another model was accepted"),
        Err(e) => {
            let text = e.to_string();
            assert!(text.contains("another model"), "{what}: {text}");
        }
    }
}

#[test]
fn every_user_of_a_gain_refuses_one_for_another_model_of_the_same_dimensions() {
    let spec = example();
    let gain = design(&spec.model, &spec.design).unwrap();
    let other = other_plant(&spec.model);
    assert_eq!((other.n(), other.p(), other.m()), (spec.model.n(), spec.model.p(), spec.model.m()));
    let e = gain.check_model(&other).unwrap_err().to_string();
    assert!(e.starts_with("gain: ") && e.contains("A, ΔA or C differ"), "{e}");
    assert_refused(Observer::new(&other, &gain, spec.options), "Observer::new");
    let config = RuntimeConfig { model: &other, ..RuntimeConfig::from_system_file(&spec, &gain) };
    assert_refused(Runtime::new(config), "Runtime::new");
    let sim = spec.simulation.clone().unwrap();
    assert_refused(simulate(&other, &gain, spec.options, &sim, 10), "simulate");
    assert_refused(Bank::design(&other, &gain, &spec.design, spec.options, &FaultModel::default()), "Bank::design");
    // a bank of one model into the runtime of another
    let other_gain = design(&other, &spec.design).unwrap();
    let bank = Bank::design(&other, &other_gain, &spec.design, spec.options, &FaultModel::default()).unwrap();
    let runtime = Runtime::new(RuntimeConfig::from_system_file(&spec, &gain)).unwrap();
    assert_refused(runtime.with_bank(bank), "Runtime::with_bank");
    // the matching pairs are accepted
    Observer::new(&spec.model, &gain, spec.options).unwrap();
    Observer::new(&other, &other_gain, spec.options).unwrap();
}

#[test]
fn the_network_coupling_is_part_of_the_model_and_the_bounds_are_not() {
    let spec = example();
    let gain = design(&spec.model, &spec.design).unwrap();
    // another network of the same shape (the first weight changed)
    let mut layers = spec.model.coupling.network.layers().to_vec();
    layers[0].weights[0] += 1e-12;
    let network = boundwatch::network::Network::new(layers).unwrap();
    let renetworked = spec.model.with_network(network).unwrap();
    let e = Observer::new(&renetworked, &gain, spec.options).unwrap_err().to_string();
    assert!(e.contains("network coupling") && !e.contains("A, ΔA or C"), "{e}");
    // the same weights executed in float32: the network's interval gain differs
    let f32_network = spec.model.coupling.network.with_precision(boundwatch::network::Precision::F32);
    let in_f32 = spec.model.with_network(f32_network).unwrap();
    assert_refused(Observer::new(&in_f32, &gain, spec.options), "precision");
    let mut reclipped = spec.model.clone();
    reclipped.coupling.output_clip = Some((-1.0, 1.0));
    assert_refused(Observer::new(&reclipped, &gain, spec.options), "clip");
    let mut resourced = spec.model.clone();
    resourced.coupling.source = boundwatch::system::NetworkInput::Measurement;
    assert_refused(Observer::new(&resourced, &gain, spec.options), "source");
    let mut noisy = spec.model.clone();
    noisy.a_error[(1, 1)] = 1e-12;
    assert_refused(Observer::new(&noisy, &gain, spec.options), "ΔA");
    // no verified quantity depends on the bounds: a restart from another x0 box keeps the gain
    let mut restarted = spec.model.clone();
    restarted.bounds.x0 = BoxBounds { lower: vec![0.4, 0.4], upper: vec![0.5, 0.5] };
    restarted.bounds.w = BoxBounds::symmetric(0.2, 2);
    assert_eq!(ModelFingerprint::of(&restarted), gain.model());
    Observer::new(&restarted, &gain, spec.options).unwrap();
}

#[test]
fn the_fingerprint_is_stable_across_builds() {
    // a stored gain must keep matching its model: the hash of the numerical example is fixed
    // by its encoding (FNV-1a over tags, shapes and IEEE bits), not by the compiler or platform
    let net = r#"{"layers": [{"weights": [[0.1, -0.2], [0.3, 0.4]], "bias": [0.0, 0.5], "activation": "tanh"},
                             {"weights": [[1.0, 0.5]], "bias": [-0.25], "activation": "linear"}]}"#;
    let text = r#"
[plant]
a = [[0.9, 0.05], [0.15, 0.75]]
c = [[1.0, 0.0], [0.0, 1.0]]
b = [[0.05], [0.0]]
[network]
source = "measurement"
clip = [-1.0, 1.0]
[bounds]
x0 = { lower = [-1.0, -1.0], upper = [1.0, 1.0] }
w = { lower = [-0.1, -0.1], upper = [0.1, 0.1] }
v = { lower = [-0.01, -0.01], upper = [0.01, 0.01] }
"#;
    let network = boundwatch::io::parse_json_network(net, "net.json").unwrap();
    let spec = SystemFile::from_parts(text, "sys.toml", network).unwrap();
    let f = ModelFingerprint::of(&spec.model);
    assert_eq!(f, ModelFingerprint::of(&spec.model.clone()));
    assert_eq!(f.to_string(), "3665c5d5995c9495-39c8fbf558124319");
}

#[test]
fn a_serialised_gain_comes_back_only_for_its_model() {
    let spec = example();
    let gain = design(&spec.model, &spec.design).unwrap();
    let text = serde_json::to_string(&GainReport::from(&gain)).unwrap();
    let report: GainReport = serde_json::from_str(&text).unwrap();
    assert_eq!(report.model, Some(gain.model()));
    let back = Gain::from_report(&spec.model, &report).unwrap();
    assert_eq!(back, gain, "every verified value is recomputed to the same bits");
    // another model
    let e = Gain::from_report(&other_plant(&spec.model), &report).unwrap_err().to_string();
    assert!(e.starts_with("gain.model: ") && e.contains("A, ΔA or C differ"), "{e}");
    // no fingerprint
    let e = Gain::from_report(&spec.model, &GainReport { model: None, ..report.clone() }).unwrap_err().to_string();
    assert!(e.starts_with("gain.model: is missing"), "{e}");
    // an edited A − L C or L⁺ is not taken on trust
    let mut edited = report.clone();
    edited.ao[0][0] += 0.5;
    let e = Gain::from_report(&spec.model, &edited).unwrap_err().to_string();
    assert!(e.starts_with("gain.ao: "), "{e}");
    let mut edited = report.clone();
    edited.gain_pos[1][1] = 0.0;
    assert!(Gain::from_report(&spec.model, &edited).unwrap_err().to_string().starts_with("gain.gain_pos: "));
    // an L that does not verify (A − L C < 0) is rejected like any gain; a ragged one is named
    let mut edited = report.clone();
    edited.gain[0][0] = 5.0;
    assert!(Gain::from_report(&spec.model, &edited).is_err());
    let mut edited = report;
    edited.gain[1].pop();
    assert!(Gain::from_report(&spec.model, &edited).unwrap_err().to_string().starts_with("gain.gain[1]: "));
}
