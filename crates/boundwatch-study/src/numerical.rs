//! The paper's numerical example (§5.1, docs/method.md §6.1): the system file and the network
//! the project made for it (the paper does not publish its weights), the values the paper
//! reports, and the run: Theorem 4's gain and the simulation of the file's `[simulation]`
//! section beside open-loop interval propagation.

use boundwatch::config::SystemFile;
use boundwatch::design::{design, Gain};
use boundwatch::io::parse_json_network;
use boundwatch::scenario::{simulate_at, SampleTimes, Simulation};
use boundwatch::{Error, Result};

/// The example's system file (`examples/numerical.toml`).
pub const SYSTEM_TOML: &str = include_str!("../../../examples/numerical.toml");
/// Where [`SYSTEM_TOML`] comes from, as error messages name it.
pub const SYSTEM_PATH: &str = "examples/numerical.toml";
/// The example's 3-5-2 tanh network Φ (`examples/numerical_net.json`).
pub const NETWORK_JSON: &str = include_str!("../../../examples/numerical_net.json");
/// Where [`NETWORK_JSON`] comes from.
pub const NETWORK_PATH: &str = "examples/numerical_net.json";

/// ρ of Theorem 4 as the paper reports it.
pub const PAPER_RHO: f64 = 2.905;
/// L⁺ as the paper prints it (row-major); its L⁻ is printed as −L⁺, so its L = 2·L⁺.
pub const PAPER_L_POS: [[f64; 2]; 2] = [[0.45, 0.025], [0.0275, 0.375]];

/// The example's system file with its network.
pub fn system_file() -> Result<SystemFile> {
    let network = parse_json_network(NETWORK_JSON, NETWORK_PATH)?;
    SystemFile::from_parts(SYSTEM_TOML, SYSTEM_PATH, network)
}

/// The example's outcome: the verified gain and the simulation.
#[derive(Debug, Clone)]
pub struct Numerical {
    /// Theorem 4's verified gain.
    pub gain: Gain,
    /// The simulated run with the observer and the open-loop comparison.
    pub sim: Simulation,
}

impl Numerical {
    /// Steps simulated.
    pub fn steps(&self) -> usize {
        self.sim.trace.time.len()
    }

    /// Every containment check passed: the observer's and the open loop's (both must hold
    /// under the file's bounds).
    pub fn passed(&self) -> bool {
        self.sim.violations == 0 && self.sim.open_violations == 0
    }
}

/// Designs the gain of the example's file `spec` ([`system_file`]) and simulates its
/// `[simulation]` section at the regular instants k·ts. Errors: no `[simulation]` section, or
/// what the design and the simulation report.
pub fn run(spec: &SystemFile) -> Result<Numerical> {
    let sim_spec = spec
        .simulation
        .as_ref()
        .ok_or_else(|| Error::invalid("simulation", "the system file has no [simulation] section"))?;
    let gain = design(&spec.model, &spec.design)?;
    let instants = SampleTimes::Regular.instants(spec.model.ts, sim_spec.steps, sim_spec.seed)?;
    let sim =
        simulate_at(&spec.model, &gain, spec.options, sim_spec, sim_spec.steps, &instants, spec.continuous.as_ref())?;
    Ok(Numerical { gain, sim })
}
