//! The shield's guarantee as property tests: random linear plants with random, adversarial
//! candidate controllers never leave the safe set under the shield, with disturbances at the
//! vertices of their box; the backup's own command is accepted whenever the state is
//! recoverable; degenerate inputs give errors, never panics; the ACC file's `[shield]` section
//! is read and a bad one named.

use boundwatch::config::SystemFile;
use boundwatch::monitor::{Constraint, ConstraintKind};
use boundwatch::network::{Activation, Layer, Network};
use boundwatch::scenario::Rng;
use boundwatch::shield::{Backup, Shield, ShieldSpec};
use boundwatch::system::{Bounds, BoxBounds, Coupling, Model};
use nalgebra::DMatrix;
use proptest::prelude::*;

/// A random plant x⁺ = A x + B a + w (C = I) with ‖A‖∞ = `rho` < 1, the safe box |x_i| ≤ s,
/// the terminal box |x_i| ≤ 1 and the backup's command range |a_j| ≤ c chosen so that every
/// command in it keeps the terminal box invariant: ρ + ‖B‖∞ c + w ≤ 0.99 (assumption A4 holds).
struct RandomPlant {
    model: Model,
    safety: Vec<Constraint>,
    spec: ShieldSpec,
    /// the largest command the backup may give
    c: f64,
    a: Vec<f64>,
    b: Vec<f64>,
    w: f64,
}

fn state_box(name: &str, state: usize, r: f64) -> Constraint {
    Constraint { name: name.into(), kind: ConstraintKind::State { state, lower: -r, upper: r } }
}

fn random_plant(rng: &mut Rng, affine: bool) -> RandomPlant {
    let n = 2 + (rng.next_u64() % 3) as usize;
    let m = 1 + (rng.next_u64() % 2) as usize;
    let rho = rng.uniform(0.5, 0.95);
    let mut a: Vec<f64> = (0..n * n).map(|_| rng.uniform(-1.0, 1.0)).collect();
    for i in 0..n {
        let row: f64 = a[i * n..(i + 1) * n].iter().map(|v| v.abs()).sum();
        a[i * n..(i + 1) * n].iter_mut().for_each(|v| *v *= rho / row);
    }
    let b: Vec<f64> = (0..n * m).map(|_| rng.uniform(-1.0, 1.0)).collect();
    let b_norm = (0..n).map(|i| b[i * m..(i + 1) * m].iter().map(|v| v.abs()).sum::<f64>()).fold(0.0, f64::max);
    let w = 0.02 * (1.0 - rho);
    let c = (0.99 - rho - w) / b_norm.max(1e-9);
    let s = rng.uniform(1.2, 3.0);
    let net =
        Network::new(vec![Layer::new(vec![0.0; m * n], vec![0.0; m], n, Activation::Linear, "net").unwrap()]).unwrap();
    let coupling = Coupling::reading_measurement(net, DMatrix::from_row_slice(n, m, &b));
    let bounds = Bounds {
        x0: BoxBounds::symmetric(1.0, n),
        u: BoxBounds::symmetric(0.0, 0),
        w: BoxBounds::symmetric(w, n),
        v: BoxBounds::symmetric(0.0, n),
        d: BoxBounds::symmetric(0.0, 0),
    };
    let model = Model::new(
        DMatrix::from_row_slice(n, n, &a),
        DMatrix::identity(n, n),
        DMatrix::zeros(n, 0),
        1.0,
        coupling,
        bounds,
    )
    .unwrap();
    let safety: Vec<Constraint> = (0..n).map(|i| state_box(&format!("x{i}"), i, s)).collect();
    let backup = if affine {
        let gain = (0..m).map(|_| (0..n).map(|_| rng.uniform(-1.0, 1.0)).collect()).collect();
        Backup::Affine { gain, offset: vec![rng.uniform(-0.1, 0.1); m], lower: vec![-c; m], upper: vec![c; m] }
    } else {
        Backup::Constant { command: (0..m).map(|_| rng.uniform(-c, c)).collect() }
    };
    let spec = ShieldSpec {
        horizon: 1 + (rng.next_u64() % 40) as usize,
        enforce: vec![],
        backup,
        terminal: (0..n).map(|i| state_box(&format!("t{i}"), i, 1.0)).collect(),
        invariants: (0..n).map(|i| state_box(&format!("i{i}"), i, 100.0 * s)).collect(),
    };
    RandomPlant { model, safety, spec, c, a, b, w }
}

/// An adversarial candidate: full command pushing the state outward, a random vertex of a
/// large command box, or a huge command.
fn adversary(rng: &mut Rng, plant: &RandomPlant, x: &[f64], out: &mut [f64]) {
    let (n, m) = (x.len(), out.len());
    let big = 5.0 * plant.c.max(0.1);
    match rng.next_u64() % 4 {
        0 => {
            for (j, o) in out.iter_mut().enumerate() {
                let push: f64 = (0..n).map(|i| plant.b[i * m + j] * x[i]).sum();
                *o = big * push.signum();
            }
        }
        1 => out.iter_mut().for_each(|v| *v = if rng.next_u64() & 1 == 0 { -big } else { big }),
        2 => out.iter_mut().for_each(|v| *v = rng.uniform(-big, big)),
        _ => out.iter_mut().for_each(|v| *v = rng.uniform(-plant.c, plant.c)),
    }
}

/// x ← A x + B a + w, w at a vertex of its box (10⁻⁴ of its width inside: the f64 rounding of
/// the simulated truth acts like extra disturbance).
fn advance(plant: &RandomPlant, rng: &mut Rng, x: &mut Vec<f64>, applied: &[f64]) {
    let (n, m) = (x.len(), applied.len());
    let w = plant.w * (1.0 - 1e-4);
    *x = (0..n)
        .map(|i| {
            let ax: f64 = (0..n).map(|j| plant.a[i * n + j] * x[j]).sum();
            let bu: f64 = (0..m).map(|j| plant.b[i * m + j] * applied[j]).sum();
            ax + bu + if rng.next_u64() & 1 == 0 { -w } else { w }
        })
        .collect();
}

/// Runs `steps` steps from a start in the terminal box; returns (steps outside the safe box,
/// interventions, steps uncertified).
fn closed_loop(plant: &RandomPlant, seed: u64, shielded: bool, steps: usize) -> (usize, usize, usize) {
    let mut rng = Rng::new(seed);
    let n = plant.model.n();
    let m = plant.model.coupling.network.outputs();
    let mut shield = Shield::new(&plant.model, &plant.safety, &plant.spec).unwrap();
    let mut x: Vec<f64> = (0..n).map(|_| rng.uniform(-0.9, 0.9)).collect();
    let (mut outside, mut interventions, mut uncertified) = (0, 0, 0);
    let mut candidate = vec![0.0; m];
    let s = match plant.safety[0].kind {
        ConstraintKind::State { upper, .. } => upper,
        _ => unreachable!(),
    };
    for _ in 0..steps {
        // a sound box around the truth, sometimes with the truth at its corner
        let lower: Vec<f64> = x.iter().map(|v| v - rng.uniform(0.0, 0.04) * (rng.next_u64() % 2) as f64).collect();
        let upper: Vec<f64> = x.iter().map(|v| v + rng.uniform(0.0, 0.04) * (rng.next_u64() % 2) as f64).collect();
        adversary(&mut rng, plant, &x, &mut candidate);
        let applied = if shielded {
            let d = shield.decide(&lower, &upper, &candidate).unwrap();
            interventions += usize::from(!d.accept);
            uncertified += usize::from(!d.certified);
            d.command.to_vec()
        } else {
            candidate.clone()
        };
        advance(plant, &mut rng, &mut x, &applied);
        outside += usize::from(x.iter().any(|v| v.abs() > s));
    }
    (outside, interventions, uncertified)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// The guarantee: an adversarial candidate under the shield never leaves the safe set.
    #[test]
    fn shielded_adversary_stays_safe(seed in any::<u64>(), affine in any::<bool>()) {
        let mut rng = Rng::new(seed);
        let plant = random_plant(&mut rng, affine);
        let (outside, _, uncertified) = closed_loop(&plant, seed ^ 1, true, 150);
        prop_assert_eq!(outside, 0);
        prop_assert_eq!(uncertified, 0);
    }

    /// A recoverable box accepts the backup's own command (constant backup: the candidate tube
    /// is the backup tube; affine: the command at the box midpoint, inside the backup's box).
    #[test]
    fn backup_command_is_accepted_when_recoverable(seed in any::<u64>(), affine in any::<bool>()) {
        let mut rng = Rng::new(seed);
        let plant = random_plant(&mut rng, affine);
        let n = plant.model.n();
        let mut shield = Shield::new(&plant.model, &plant.safety, &plant.spec).unwrap();
        let centre: Vec<f64> = (0..n).map(|_| rng.uniform(-2.5, 2.5)).collect();
        let r = rng.uniform(0.0, 0.3);
        let lower: Vec<f64> = centre.iter().map(|c| c - r).collect();
        let upper: Vec<f64> = centre.iter().map(|c| c + r).collect();
        let recoverable = shield.recoverable(&lower, &upper).unwrap();
        let own = shield.backup_command(&lower, &upper).unwrap().to_vec();
        let decision = shield.decide(&lower, &upper, &own).unwrap();
        if recoverable {
            prop_assert!(decision.accept, "recoverable box {lower:?}..{upper:?} rejected its backup command {own:?}");
        }
        // every start inside the terminal box is recoverable (A4 holds by construction)
        let inside_lo = vec![-0.9; n];
        let inside_hi = vec![0.9; n];
        prop_assert!(shield.recoverable(&inside_lo, &inside_hi).unwrap());
    }

    /// Degenerate input: errors or decisions, never a panic; errors leave the shield usable.
    #[test]
    fn degenerate_inputs_do_not_panic(seed in any::<u64>(), scale in prop_oneof![Just(0.0), Just(1e-300), Just(1e300), Just(f64::MAX)]) {
        let mut rng = Rng::new(seed);
        let plant = random_plant(&mut rng, seed % 2 == 0);
        let (n, m) = (plant.model.n(), plant.model.coupling.network.outputs());
        let mut shield = Shield::new(&plant.model, &plant.safety, &plant.spec).unwrap();
        let x: Vec<f64> = (0..n).map(|_| rng.uniform(-1.0, 1.0) * scale).collect();
        let u: Vec<f64> = (0..m).map(|_| rng.uniform(-1.0, 1.0) * scale).collect();
        if let Ok(d) = shield.decide(&x, &x, &u) {
            prop_assert!(d.command.iter().all(|c| c.is_finite()), "{:?}", d.command);
        }
        prop_assert!(shield.decide(&x[..n - 1], &x, &u).is_err());
        prop_assert!(shield.decide(&x, &x, &u[..m - 1]).is_err());
        let mut bad = x.clone();
        bad[0] = f64::NAN;
        prop_assert!(shield.decide(&bad, &x, &u).is_err());
        bad[0] = f64::INFINITY;
        prop_assert!(shield.decide(&x, &bad, &u).is_err());
        let mut inverted = x.clone();
        inverted[0] = x[0] - 1.0;
        if inverted[0] < x[0] {
            prop_assert!(shield.decide(&x, &inverted, &u).is_err());
        }
        let mut nan_u = u.clone();
        nan_u[0] = f64::NAN;
        prop_assert!(shield.decide(&x, &x, &nan_u).is_err());
        let zero = vec![0.0; n];
        prop_assert!(shield.decide(&zero, &zero, &vec![0.0; m]).is_ok());
    }
}

/// The safety property is not vacuous: without the shield, the same adversaries leave the
/// safe set on many of the same random plants.
#[test]
fn unshielded_adversary_leaves_the_safe_set() {
    let mut unsafe_runs = 0;
    let mut interventions = 0;
    for seed in 0..60u64 {
        let mut rng = Rng::new(seed);
        let plant = random_plant(&mut rng, seed % 2 == 0);
        if closed_loop(&plant, seed ^ 1, false, 150).0 > 0 {
            unsafe_runs += 1;
        }
        interventions += closed_loop(&plant, seed ^ 1, true, 150).1;
    }
    assert!(unsafe_runs >= 10, "only {unsafe_runs} of 60 unshielded runs left the safe set");
    assert!(interventions > 0);
}

#[test]
fn bad_shield_sections_are_named() {
    let mut rng = Rng::new(7);
    let plant = random_plant(&mut rng, false);
    let check = |edit: &dyn Fn(&mut ShieldSpec), needle: &str| {
        let mut spec = plant.spec.clone();
        edit(&mut spec);
        let e = Shield::new(&plant.model, &plant.safety, &spec).unwrap_err().to_string();
        assert!(e.contains(needle), "{e}");
    };
    check(&|s| s.horizon = 0, "shield.horizon");
    check(&|s| s.enforce = vec!["nope".into()], "shield.enforce[0]");
    check(&|s| s.terminal.clear(), "shield.terminal");
    check(&|s| s.backup = Backup::Constant { command: vec![] }, "shield.backup.command");
    check(&|s| s.backup = Backup::Constant { command: vec![f64::NAN; 2] }, "shield.backup.command");
    check(
        &|s| {
            s.invariants = vec![Constraint {
                name: "lin".into(),
                kind: ConstraintKind::Linear { c: vec![1.0; plant.model.n()], d: 0.0 },
            }]
        },
        "only kind = \"state\"",
    );
    check(&|s| s.terminal = vec![state_box("t", 99, 1.0)], "shield.terminal[0] (t).state");
    assert!(Shield::new(&plant.model, &[], &plant.spec).unwrap_err().to_string().contains("no safety constraint"));
}

#[test]
fn acc_file_declares_a_shield_and_rejects_a_bad_one() {
    let spec = SystemFile::load("../../examples/acc.toml".as_ref(), None).unwrap();
    let shield = spec.shield.as_ref().expect("examples/acc.toml has a [shield] section");
    assert_eq!(shield.enforced(&spec.safety).len(), 1);
    let text = std::fs::read_to_string("../../examples/acc.toml").unwrap();
    let bad = text.replace("command = [-3.0]", "command = [-4.0]");
    let net = spec.model.coupling.network.clone();
    let e = SystemFile::from_parts(&bad, "acc.toml", net.clone()).unwrap_err().to_string();
    assert!(e.contains("acc.toml: shield.backup.command[0]") && e.contains("network.clip"), "{e}");
    let bad = text.replace("enforce = [\"gap\"]", "enforce = [\"gapp\"]");
    let e = SystemFile::from_parts(&bad, "acc.toml", net).unwrap_err().to_string();
    assert!(e.contains("shield.enforce[0]") && e.contains("gapp"), "{e}");
}
