//! Reading user files: the system file (TOML) and networks (JSON; ONNX and NNet by extension).
//!
//! Every error names the file and the key path of the offending value.

pub mod decimal;
mod json;
mod nnet;
mod onnx;
mod stream;

pub use json::{parse_json_network, to_json};
pub use nnet::parse_nnet;
pub use onnx::parse_onnx;
pub use stream::{run_stream, StreamStats};

use crate::bounds::BoundMethod;
use crate::design::{DesignMethod, HinfSettings};
use crate::error::{Error, Result};
use crate::monitor::Constraint;
use crate::network::Network;
use crate::observer::ObserverOptions;
use crate::scenario::SimulationSpec;
use crate::shield::ShieldSpec;
use crate::system::{matrix_from_rows, zoh, Bounds, BoxBounds, Coupling, Model, NetworkInput};
use nalgebra::DMatrix;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// Loads a network, choosing the format by extension (`.json`, `.onnx`, `.nnet`).
pub fn load_network(path: &Path) -> Result<Network> {
    let shown = path.display().to_string();
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    match ext.as_str() {
        "json" => {
            let text = std::fs::read_to_string(path).map_err(|e| Error::io(&shown, e))?;
            parse_json_network(&text, &shown)
        }
        "onnx" => {
            let bytes = std::fs::read(path).map_err(|e| Error::io(&shown, e))?;
            parse_onnx(&bytes, &shown)
        }
        "nnet" => {
            let text = std::fs::read_to_string(path).map_err(|e| Error::io(&shown, e))?;
            parse_nnet(&text, &shown)
        }
        other => Err(Error::invalid(shown, format!("unknown network format '.{other}' (known: .json, .onnx, .nnet)"))),
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    #[serde(default)]
    name: String,
    plant: RawPlant,
    network: RawNetwork,
    bounds: RawBounds,
    #[serde(default)]
    design: Option<RawDesign>,
    #[serde(default)]
    observer: Option<RawObserver>,
    #[serde(default)]
    safety: Vec<Constraint>,
    #[serde(default)]
    simulation: Option<SimulationSpec>,
    #[serde(default)]
    shield: Option<ShieldSpec>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPlant {
    a: Option<Vec<Vec<f64>>>,
    c: Vec<Vec<f64>>,
    e: Option<Vec<Vec<f64>>>,
    ts: Option<f64>,
    continuous: Option<RawContinuous>,
    #[serde(default)]
    state_names: Vec<String>,
    #[serde(default)]
    output_names: Vec<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawContinuous {
    a: Vec<Vec<f64>>,
    /// input matrix of the network's output
    b: Vec<Vec<f64>>,
    /// input matrix of the exogenous disturbance d
    e: Option<Vec<Vec<f64>>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawNetwork {
    file: Option<PathBuf>,
    #[serde(default)]
    source: NetworkInput,
    from_y: Option<Vec<Vec<f64>>>,
    from_u: Option<Vec<Vec<f64>>>,
    offset: Option<Vec<f64>>,
    output_matrix: Option<Vec<Vec<f64>>>,
    clip: Option<[f64; 2]>,
    #[serde(default)]
    bound_method: BoundMethod,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBox {
    lower: Vec<f64>,
    upper: Vec<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBounds {
    x0: RawBox,
    u: Option<RawBox>,
    w: Option<RawBox>,
    v: RawBox,
    d: Option<RawBox>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
enum RawMethod {
    Hinf,
    Fixed,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDesign {
    method: RawMethod,
    margin: Option<f64>,
    nonnegativity_margin: Option<f64>,
    gain: Option<Vec<Vec<f64>>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawObserver {
    #[serde(default)]
    refine_with_measurement: bool,
}

/// A parsed and validated system file.
#[derive(Debug, Clone)]
pub struct SystemFile {
    pub name: String,
    pub model: Model,
    pub design: DesignMethod,
    pub options: ObserverOptions,
    pub safety: Vec<Constraint>,
    pub simulation: Option<SimulationSpec>,
    /// The `[shield]` section (runtime assurance), validated against the model and `safety`.
    pub shield: Option<ShieldSpec>,
    pub state_names: Vec<String>,
    pub output_names: Vec<String>,
}

impl SystemFile {
    /// Reads a system file; `network` replaces the file's `network.file` when given.
    pub fn load(path: &Path, network: Option<&Path>) -> Result<SystemFile> {
        let shown = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(&shown, e))?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let network = network.map(load_network).transpose()?;
        Self::parse(&text, &shown, dir, network)
    }

    /// Parses system-file text; relative network paths resolve against `dir`.
    pub fn from_toml_str(text: &str, dir: &Path) -> Result<SystemFile> {
        Self::parse(text, "system file", dir, None)
    }

    /// Parses system-file text named `shown` with an already loaded network (which replaces
    /// the file's `network.file`).
    pub fn from_parts(text: &str, shown: &str, network: Network) -> Result<SystemFile> {
        Self::parse(text, shown, Path::new("."), Some(network))
    }

    fn parse(text: &str, shown: &str, dir: &Path, network_override: Option<Network>) -> Result<SystemFile> {
        let raw: RawFile =
            toml::from_str(text).map_err(|e| Error::parse(shown, e.to_string().trim_end().to_string()))?;
        let at = |key: &str| format!("{shown}: {key}");
        let rows = |key: &str, r: &[Vec<f64>]| matrix_from_rows(&at(key), r);
        let wrap = |e: Error| match e {
            Error::Invalid { at: a, problem } if !a.starts_with(shown) => {
                Error::invalid(format!("{shown}: {a}"), problem)
            }
            other => other,
        };

        // plant
        let c = rows("plant.c", &raw.plant.c)?;
        let (a, b_from_plant, e, ts) = match (&raw.plant.a, &raw.plant.continuous) {
            (Some(_), Some(_)) => {
                return Err(Error::invalid(at("plant"), "give either a (discrete) or [plant.continuous], not both"))
            }
            (None, None) => {
                return Err(Error::invalid(at("plant"), "missing: give a (discrete) or [plant.continuous]"))
            }
            (Some(a), None) => {
                let a = rows("plant.a", a)?;
                let e = match &raw.plant.e {
                    Some(e) => rows("plant.e", e)?,
                    None => DMatrix::zeros(a.nrows(), 0),
                };
                (a, None, e, raw.plant.ts.unwrap_or(1.0))
            }
            (None, Some(cont)) => {
                let ts = raw
                    .plant
                    .ts
                    .ok_or_else(|| Error::invalid(at("plant.ts"), "is required with [plant.continuous]"))?;
                if raw.plant.e.is_some() {
                    return Err(Error::invalid(at("plant.e"), "give the disturbance matrix as plant.continuous.e"));
                }
                let ac = rows("plant.continuous.a", &cont.a)?;
                let bc = rows("plant.continuous.b", &cont.b)?;
                let ec = match &cont.e {
                    Some(e) => rows("plant.continuous.e", e)?,
                    None => DMatrix::zeros(ac.nrows(), 0),
                };
                if ec.ncols() > 0 && ec.nrows() != bc.nrows() {
                    return Err(Error::invalid(
                        at("plant.continuous.e"),
                        format!("must have {} rows like b", bc.nrows()),
                    ));
                }
                let mut both = DMatrix::zeros(bc.nrows(), bc.ncols() + ec.ncols());
                if bc.nrows() > 0 {
                    both.view_mut((0, 0), (bc.nrows(), bc.ncols())).copy_from(&bc);
                    both.view_mut((0, bc.ncols()), (ec.nrows(), ec.ncols())).copy_from(&ec);
                }
                let (a, bd) = zoh(&ac, &both, ts).map_err(wrap)?;
                let b = bd.columns(0, bc.ncols()).into_owned();
                let e = bd.columns(bc.ncols(), ec.ncols()).into_owned();
                (a, Some(b), e, ts)
            }
        };
        let n = a.nrows();
        let p = c.nrows();

        // network
        let rn = &raw.network;
        let network = match (network_override, &rn.file) {
            (Some(net), _) => net,
            (None, Some(file)) => load_network(&dir.join(file))?,
            (None, None) => return Err(Error::invalid(at("network.file"), "missing (or pass --network PATH)")),
        };
        let k = network.inputs();
        let outs = network.outputs();
        let u_len = raw.bounds.u.as_ref().map(|u| u.lower.len()).unwrap_or(0);
        let from_y = match &rn.from_y {
            Some(r) => rows("network.from_y", r)?,
            None if k == p + u_len => DMatrix::from_fn(k, p, |i, j| if i == j { 1.0 } else { 0.0 }),
            None => {
                return Err(Error::invalid(
                    at("network.from_y"),
                    format!("missing: the network reads {k} inputs, so give how they come from the {p} outputs"),
                ))
            }
        };
        let from_u = match &rn.from_u {
            Some(r) if r.is_empty() => DMatrix::zeros(k, u_len),
            Some(r) => rows("network.from_u", r)?,
            None if k == p + u_len => DMatrix::from_fn(k, u_len, |i, j| if i == p + j { 1.0 } else { 0.0 }),
            None => DMatrix::zeros(k, u_len),
        };
        let output_matrix = match (&rn.output_matrix, b_from_plant) {
            (Some(_), Some(_)) => {
                return Err(Error::invalid(
                    at("network.output_matrix"),
                    "is given by plant.continuous.b already; remove one",
                ))
            }
            (Some(r), None) => rows("network.output_matrix", r)?,
            (None, Some(b)) => b,
            (None, None) if outs == n => DMatrix::identity(n, n),
            (None, None) => {
                return Err(Error::invalid(
                    at("network.output_matrix"),
                    format!("missing: the network has {outs} outputs and the plant {n} states"),
                ))
            }
        };
        let coupling = Coupling {
            network,
            input_from_y: from_y,
            input_from_u: from_u,
            input_offset: rn.offset.clone().unwrap_or_else(|| vec![0.0; k]),
            output_matrix,
            output_clip: rn.clip.map(|[l, u]| (l, u)),
            source: rn.source,
        };

        // bounds
        let to_box = |b: &Option<RawBox>, len: usize| match b {
            Some(b) => BoxBounds { lower: b.lower.clone(), upper: b.upper.clone() },
            None => BoxBounds::symmetric(0.0, len),
        };
        let rb = &raw.bounds;
        let bounds = Bounds {
            x0: BoxBounds { lower: rb.x0.lower.clone(), upper: rb.x0.upper.clone() },
            u: to_box(&rb.u, 0),
            w: to_box(&rb.w, n),
            v: BoxBounds { lower: rb.v.lower.clone(), upper: rb.v.upper.clone() },
            d: to_box(&rb.d, e.ncols()),
        };
        let model = Model::new(a, c, e, ts, coupling, bounds).map_err(wrap)?;

        // design
        let design = match &raw.design {
            None => DesignMethod::default(),
            Some(d) => match d.method {
                RawMethod::Hinf => {
                    if d.gain.is_some() {
                        return Err(Error::invalid(at("design.gain"), "is only used with method = \"fixed\""));
                    }
                    let mut s = HinfSettings::default();
                    if let Some(m) = d.margin {
                        s.margin = m;
                    }
                    if let Some(m) = d.nonnegativity_margin {
                        s.nonnegativity_margin = m;
                    }
                    DesignMethod::Hinf(s)
                }
                RawMethod::Fixed => {
                    if d.margin.is_some() || d.nonnegativity_margin.is_some() {
                        return Err(Error::invalid(at("design"), "margins are only used with method = \"hinf\""));
                    }
                    let g = d
                        .gain
                        .as_ref()
                        .ok_or_else(|| Error::invalid(at("design.gain"), "is required with method = \"fixed\""))?;
                    DesignMethod::Fixed(rows("design.gain", g)?)
                }
            },
        };
        let options = ObserverOptions {
            refine_with_measurement: raw.observer.as_ref().map(|o| o.refine_with_measurement).unwrap_or(false),
            bound_method: rn.bound_method,
        };
        for (i, s) in raw.safety.iter().enumerate() {
            s.validate(n, p, &at(&format!("safety[{i}]")))?;
        }
        if let Some(sim) = &raw.simulation {
            sim.validate(&model, &at("simulation"))?;
        }
        if let Some(shield) = &raw.shield {
            shield.validate(&model, &raw.safety, &at("shield"))?;
        }
        let names = |given: &[String], len: usize, key: &str, prefix: &str| -> Result<Vec<String>> {
            if given.is_empty() {
                Ok((0..len).map(|i| format!("{prefix}{}", i + 1)).collect())
            } else if given.len() != len {
                Err(Error::invalid(at(key), format!("has {} names, expected {len}", given.len())))
            } else {
                Ok(given.to_vec())
            }
        };
        Ok(SystemFile {
            name: raw.name,
            state_names: names(&raw.plant.state_names, n, "plant.state_names", "x")?,
            output_names: names(&raw.plant.output_names, p, "plant.output_names", "y")?,
            model,
            design,
            options,
            safety: raw.safety,
            simulation: raw.simulation,
            shield: raw.shield,
        })
    }
}
