//! The system file (TOML): plant, network coupling, bounds, design, observer options, safety
//! constraints and an optional simulation; one function per section. It sits above every
//! concept it assembles (the network formats of [`crate::io`], the model, the design, the
//! observer, the bank, the monitor and the shield) and below the runtime and the scenarios.
//!
//! Every error names the file and the key path of the offending value.

use crate::bounds::BoundMethod;
use crate::design::{DesignMethod, Formulation, HinfSettings, LpSettings};
use crate::error::{Error, Result};
use crate::io::load_network;
use crate::monitor::Constraint;
use crate::network::{Activation, Layer, Network, Precision};
use crate::observer::bank::FaultModel;
use crate::observer::{Estimator, ObserverOptions};
use crate::shield::ShieldSpec;
use crate::system::signal::SimulationSpec;
use crate::system::{matrix_from_rows, zoh, zoh_over, Bounds, BoxBounds, Coupling, Model, NetworkInput, Timing};
use nalgebra::DMatrix;
use serde::Deserialize;
use std::path::{Path, PathBuf};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    #[serde(default)]
    name: String,
    plant: RawPlant,
    /// Absent: a linear plant (no network; the observer sees f = 0).
    #[serde(default)]
    network: Option<RawNetwork>,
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
    faults: Option<FaultModel>,
    shield: Option<ShieldSpec>,
    #[serde(default)]
    stream: Option<RawStream>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawStream {
    jitter: Option<f64>,
    interval: Option<[f64; 2]>,
    rate: Option<Vec<f64>>,
    max_gap: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPlant {
    a: Option<Vec<Vec<f64>>>,
    /// B: the input matrix of the network's (clipped) output, discrete form
    b: Option<Vec<Vec<f64>>>,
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

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawNetwork {
    file: Option<PathBuf>,
    #[serde(default)]
    source: NetworkInput,
    from_y: Option<Vec<Vec<f64>>>,
    from_u: Option<Vec<Vec<f64>>>,
    offset: Option<Vec<f64>>,
    /// the former place of B, now `plant.b`: read only to say so
    output_matrix: Option<toml::Value>,
    clip: Option<[f64; 2]>,
    #[serde(default)]
    bound_method: BoundMethod,
    /// how the network is executed (absent: as the network given, f64 for a file)
    precision: Option<Precision>,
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
    Lp,
    Fixed,
}

#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
enum RawFormulation {
    Socp,
    Lmi,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDesign {
    method: RawMethod,
    formulation: Option<RawFormulation>,
    margin: Option<f64>,
    nonnegativity_margin: Option<f64>,
    fallback_formulation: Option<bool>,
    fallback_lp: Option<bool>,
    gain: Option<Vec<Vec<f64>>>,
}

/// The largest zonotope generator budget a system file may ask for.
const MAX_GENERATORS: usize = 100_000;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawObserver {
    #[serde(default)]
    refine_with_measurement: bool,
    /// "interval" (default) or "zonotope".
    kind: Option<String>,
    /// The zonotope's generator budget (default 2 n).
    generators: Option<usize>,
}

/// A parsed and validated system file.
#[derive(Debug, Clone)]
pub struct SystemFile {
    /// The system's name (`name`, may be empty).
    pub name: String,
    /// The validated plant model with its network and bounds.
    pub model: Model,
    /// How the gain is obtained (`[design]`).
    pub design: DesignMethod,
    /// Observer options (`[observer]`, `network.bound_method`).
    pub options: ObserverOptions,
    /// The safety constraints (`[[safety]]`), validated against the dimensions.
    pub safety: Vec<Constraint>,
    /// The `[simulation]` section, validated against the bounds.
    pub simulation: Option<SimulationSpec>,
    /// The `[faults]` table, when the file has one: what the bank of observers assumes. The
    /// run-time monitor runs the bank exactly when it is present.
    pub faults: Option<FaultModel>,
    /// The `[shield]` section (runtime assurance), validated against the model and `safety`.
    pub shield: Option<ShieldSpec>,
    /// One name per state (`plant.state_names`, or x1, x2, …).
    pub state_names: Vec<String>,
    /// One name per output (`plant.output_names`, or y1, y2, …).
    pub output_names: Vec<String>,
    /// The stream's timing rules (`[stream]`; the default grid without it). The model is valid
    /// for every sampling interval they admit: a continuous plant is discretised for the
    /// range [`Timing::interval_range`], and a discrete plant's `bounds.v` is widened for
    /// `stream.jitter` by `stream.rate`.
    pub stream: Timing,
    /// The plant as given in continuous time (`[plant.continuous]`), for simulating it at
    /// irregular sampling instants.
    pub continuous: Option<ContinuousPlant>,
}

/// ẋ = A_c x + B_c a + E_c d (a the network's clipped output, d the disturbance input).
#[derive(Debug, Clone, PartialEq)]
pub struct ContinuousPlant {
    /// A_c (n × n).
    pub a: DMatrix<f64>,
    /// B_c (n × network outputs).
    pub b: DMatrix<f64>,
    /// E_c (n × q).
    pub e: DMatrix<f64>,
}

impl ContinuousPlant {
    /// The sampled matrices (midpoints of the rigorous enclosure) for one interval τ:
    /// (A, B, E) with A = e^{A_c τ}, [B E] = ∫₀^τ e^{A_c s} ds [B_c E_c]; for simulating.
    pub fn sampled(&self, tau: f64) -> Result<(DMatrix<f64>, DMatrix<f64>, DMatrix<f64>)> {
        let (n, outs, q) = (self.a.nrows(), self.b.ncols(), self.e.ncols());
        let mut both = DMatrix::zeros(n, outs + q);
        both.view_mut((0, 0), (n, outs)).copy_from(&self.b);
        both.view_mut((0, outs), (n, q)).copy_from(&self.e);
        let z = zoh(&self.a, &both, tau)?;
        Ok((z.a, z.b.columns(0, outs).into_owned(), z.b.columns(outs, q).into_owned()))
    }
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
        let ctx = Context { shown };
        let stream = ctx.stream(&raw)?;
        // a stated jitter or range of intervals: the plant is discretised for every interval
        let stated = raw.stream.as_ref().is_some_and(|s| s.jitter.is_some() || s.interval.is_some());
        let plant = ctx.plant(&raw.plant, stated.then(|| stream.interval_range(raw.plant.ts.unwrap_or(1.0))))?;
        let (n, p) = (plant.a.nrows(), plant.c.nrows());
        let u_len = raw.bounds.u.as_ref().map(|u| u.lower.len()).unwrap_or(0);
        let linear = RawNetwork::default();
        let network = match (network_override, &raw.network) {
            (Some(net), _) => net,
            (None, Some(RawNetwork { file: Some(file), .. })) => {
                load_network(&dir.join(file)).map_err(|e| match Error::from(e) {
                    Error::Io { path, source } => {
                        Error::Io { path: format!("{path} (network.file of {shown})"), source }
                    }
                    other => other,
                })?
            }
            (None, Some(_)) => return Err(Error::invalid(ctx.at("network.file"), "missing (or pass --network PATH)")),
            // a linear plant: a network of zero weights (its bounds are exactly 0)
            (None, None) => {
                // B multiplies the network's output: without one it has nothing to carry, and a
                // B meant for another input would silently be ignored
                const NO_INPUT: &str =
                    "a plant without [network] has no input through B (B carries the network's output; \
                     a known input enters only through the network, a disturbance through e): ";
                if raw.plant.b.is_some() {
                    return Err(Error::invalid(
                        ctx.at("plant.b"),
                        format!("{NO_INPUT}remove it, or add the [network]"),
                    ));
                }
                if raw.plant.continuous.as_ref().is_some_and(|c| c.b.iter().flatten().any(|v| *v != 0.0)) {
                    return Err(Error::invalid(
                        ctx.at("plant.continuous.b"),
                        format!("{NO_INPUT}give zeros, or add the [network]"),
                    ));
                }
                let outs = plant.b.as_ref().map(|b| b.ncols()).unwrap_or(n);
                Layer::new(
                    vec![0.0; outs * (p + u_len)],
                    vec![0.0; outs],
                    p + u_len,
                    Activation::Linear,
                    "linear plant",
                )
                .and_then(|l| Network::new(vec![l]))
                .map_err(|e| ctx.wrap(e))?
            }
        };
        let raw_network = raw.network.as_ref().unwrap_or(&linear);
        let network = match raw_network.precision {
            Some(precision) => network.with_precision(precision),
            None => network,
        };
        let coupling = ctx.coupling(raw_network, network, n, p, u_len, plant.b)?;
        let mut bounds = bounds(&raw.bounds, n, plant.e.ncols());
        if let Some(rate) = raw.stream.as_ref().and_then(|s| s.rate.as_ref()) {
            widen_for_offset(&mut bounds.v, &plant.c, rate, stream.jitter).map_err(|e| ctx.wrap(e))?;
        }
        let mut model = Model::new(plant.a, plant.c, plant.e, plant.ts, coupling, bounds).map_err(|e| ctx.wrap(e))?;
        if let Some((a_error, b_error, e_error)) = plant.errors {
            model = model.with_matrix_errors(a_error, b_error, e_error).map_err(|e| ctx.wrap(e))?;
        }
        let design = ctx.design(raw.design.as_ref())?;
        let options = ObserverOptions {
            refine_with_measurement: raw.observer.as_ref().map(|o| o.refine_with_measurement).unwrap_or(false),
            bound_method: raw_network.bound_method,
            estimator: ctx.estimator(raw.observer.as_ref(), n)?,
        };
        for (i, s) in raw.safety.iter().enumerate() {
            s.validate(n, p, &ctx.at(&format!("safety[{i}]")))?;
        }
        if let Some(sim) = &raw.simulation {
            sim.validate(&model, &ctx.at("simulation"))?;
        }
        if let Some(faults) = &raw.faults {
            faults.validate(p).map_err(|e| ctx.wrap(e))?;
        }
        if let Some(shield) = &raw.shield {
            shield.validate(&model, &raw.safety, &ctx.at("shield"))?;
        }
        Ok(SystemFile {
            name: raw.name,
            state_names: ctx.names(&raw.plant.state_names, n, "plant.state_names", "x")?,
            output_names: ctx.names(&raw.plant.output_names, p, "plant.output_names", "y")?,
            model,
            design,
            options,
            safety: raw.safety,
            simulation: raw.simulation,
            faults: raw.faults,
            shield: raw.shield,
            stream,
            continuous: plant.continuous,
        })
    }
}

/// The discrete plant of the `[plant]` section; `b` is the input matrix of the network's
/// output when the plant was given in continuous time.
struct Plant {
    a: DMatrix<f64>,
    b: Option<DMatrix<f64>>,
    c: DMatrix<f64>,
    e: DMatrix<f64>,
    ts: f64,
    /// Elementwise error radii of (A, B, E) when they come from the rigorous discretisation.
    errors: Option<(DMatrix<f64>, DMatrix<f64>, DMatrix<f64>)>,
    /// The continuous-time plant it was sampled from.
    continuous: Option<ContinuousPlant>,
}

/// The file being parsed, for error paths.
struct Context<'a> {
    shown: &'a str,
}

impl Context<'_> {
    /// The key path `key` in this file.
    fn at(&self, key: &str) -> String {
        format!("{}: {key}", self.shown)
    }

    /// The `[observer]` estimator: `kind` and the zonotope's `generators` (n states).
    fn estimator(&self, raw: Option<&RawObserver>, n: usize) -> Result<Estimator> {
        let kind = raw.and_then(|o| o.kind.as_deref()).unwrap_or("interval");
        let generators = raw.and_then(|o| o.generators);
        match kind {
            "interval" => {
                if generators.is_some() {
                    return Err(Error::invalid(
                        self.at("observer.generators"),
                        "is the zonotope's generator budget: give it with kind = \"zonotope\" only",
                    ));
                }
                Ok(Estimator::Interval)
            }
            "zonotope" => {
                let default = crate::observer::setmember::DEFAULT_GENERATORS_PER_STATE * n;
                let generators = generators.unwrap_or(default);
                if generators < 2 * n || generators > MAX_GENERATORS {
                    return Err(Error::invalid(
                        self.at("observer.generators"),
                        format!("must be between 2 n = {} and {MAX_GENERATORS}, got {generators}", 2 * n),
                    ));
                }
                Ok(Estimator::Zonotope { generators })
            }
            other => Err(Error::invalid(
                self.at("observer.kind"),
                format!("unknown estimator \"{other}\" (expected \"interval\" or \"zonotope\")"),
            )),
        }
    }

    fn rows(&self, key: &str, r: &[Vec<f64>]) -> Result<DMatrix<f64>> {
        Ok(matrix_from_rows(&self.at(key), r)?)
    }

    /// Prefixes the file name to an error from model validation.
    fn wrap(&self, e: impl Into<Error>) -> Error {
        match e.into() {
            Error::Invalid { at: a, problem } if !a.starts_with(self.shown) => {
                Error::invalid(format!("{}: {a}", self.shown), problem)
            }
            other => other,
        }
    }

    /// `[stream]`: the timing rules, checked against the plant (see [`Timing`]).
    fn stream(&self, raw: &RawFile) -> Result<Timing> {
        let continuous = raw.plant.continuous.is_some();
        let ts = raw.plant.ts.unwrap_or(1.0);
        let mut timing = Timing::grid(ts);
        let Some(s) = &raw.stream else { return Ok(timing) };
        if let Some(j) = s.jitter {
            timing.jitter = j;
        }
        if let Some([shortest, longest]) = s.interval {
            if !continuous {
                return Err(Error::invalid(
                    self.at("stream.interval"),
                    "needs [plant.continuous]: a discrete plant's matrices are for one sampling period \
                     (give stream.jitter for times near the grid)",
                ));
            }
            if s.jitter.is_some() {
                return Err(Error::invalid(self.at("stream"), "give either jitter (the grid) or interval, not both"));
            }
            if !(shortest <= ts && ts <= longest) {
                return Err(Error::invalid(
                    self.at("stream.interval"),
                    format!("[{shortest}, {longest}] must contain plant.ts = {ts}"),
                ));
            }
            timing.intervals = Some((shortest, longest));
        }
        if let Some(gap) = s.max_gap {
            timing.max_gap = gap;
        }
        timing.validate(ts).map_err(|e| self.wrap(e))?;
        match (&s.rate, continuous, s.jitter.is_some()) {
            (Some(_), true, _) => Err(Error::invalid(
                self.at("stream.rate"),
                "is for discrete plants: with [plant.continuous] the times are the sampling instants and the \
                 model is discretised for the actual intervals",
            )),
            (Some(_), false, false) => Err(Error::invalid(self.at("stream.rate"), "is only used with stream.jitter")),
            (None, false, true) => Err(Error::invalid(
                self.at("stream.jitter"),
                "needs stream.rate for a discrete plant: a bound on |dx_i/dt| (one per state) between a sample's \
                 instant and its row's time, by which bounds.v is widened",
            )),
            _ => Ok(timing),
        }
    }

    /// `[plant]`: a discrete `a` (with `b`, `e`, `ts`), or `[plant.continuous]` discretised by
    /// ZOH at `ts`, or for every sampling interval in `intervals` when the stream states them.
    fn plant(&self, raw: &RawPlant, intervals: Option<(f64, f64)>) -> Result<Plant> {
        let c = self.rows("plant.c", &raw.c)?;
        match (&raw.a, &raw.continuous) {
            (Some(_), Some(_)) => {
                Err(Error::invalid(self.at("plant"), "give either a (discrete) or [plant.continuous], not both"))
            }
            (None, None) => Err(Error::invalid(self.at("plant"), "missing: give a (discrete) or [plant.continuous]")),
            (Some(a), None) => {
                let a = self.rows("plant.a", a)?;
                let e = match &raw.e {
                    Some(e) => self.rows("plant.e", e)?,
                    None => DMatrix::zeros(a.nrows(), 0),
                };
                let b = raw.b.as_ref().map(|b| self.rows("plant.b", b)).transpose()?;
                Ok(Plant { a, b, c, e, ts: raw.ts.unwrap_or(1.0), errors: None, continuous: None })
            }
            (None, Some(cont)) => {
                let ts =
                    raw.ts.ok_or_else(|| Error::invalid(self.at("plant.ts"), "is required with [plant.continuous]"))?;
                if raw.b.is_some() {
                    return Err(Error::invalid(
                        self.at("plant.b"),
                        "give B as plant.continuous.b with [plant.continuous]",
                    ));
                }
                if raw.e.is_some() {
                    return Err(Error::invalid(
                        self.at("plant.e"),
                        "give the disturbance matrix as plant.continuous.e",
                    ));
                }
                let ac = self.rows("plant.continuous.a", &cont.a)?;
                let bc = self.rows("plant.continuous.b", &cont.b)?;
                let ec = match &cont.e {
                    Some(e) => self.rows("plant.continuous.e", e)?,
                    None => DMatrix::zeros(ac.nrows(), 0),
                };
                if ec.ncols() > 0 && ec.nrows() != bc.nrows() {
                    return Err(Error::invalid(
                        self.at("plant.continuous.e"),
                        format!("must have {} rows like b", bc.nrows()),
                    ));
                }
                let mut both = DMatrix::zeros(bc.nrows(), bc.ncols() + ec.ncols());
                if bc.nrows() > 0 {
                    both.view_mut((0, 0), (bc.nrows(), bc.ncols())).copy_from(&bc);
                    both.view_mut((0, bc.ncols()), (ec.nrows(), ec.ncols())).copy_from(&ec);
                }
                let sampled = match intervals {
                    None => zoh(&ac, &both, ts),
                    Some((shortest, longest)) => zoh_over(&ac, &both, shortest, longest),
                }
                .map_err(|e| self.wrap(e))?;
                let (bd, bd_error) = (&sampled.b, &sampled.b_error);
                let b = bd.columns(0, bc.ncols()).into_owned();
                let e = bd.columns(bc.ncols(), ec.ncols()).into_owned();
                let errors = (
                    sampled.a_error.clone(),
                    bd_error.columns(0, bc.ncols()).into_owned(),
                    bd_error.columns(bc.ncols(), ec.ncols()).into_owned(),
                );
                let continuous = Some(ContinuousPlant { a: ac, b: bc, e: ec });
                Ok(Plant { a: sampled.a, b: Some(b), c, e, ts, errors: Some(errors), continuous })
            }
        }
    }

    /// `[network]`: how the network reads y and u; its output enters the state through the
    /// plant's B (`plant.b` or `plant.continuous.b`; I when absent and the network has n outputs).
    fn coupling(
        &self,
        rn: &RawNetwork,
        network: Network,
        n: usize,
        p: usize,
        u_len: usize,
        b_from_plant: Option<DMatrix<f64>>,
    ) -> Result<Coupling> {
        let k = network.inputs();
        let outs = network.outputs();
        let from_y = match &rn.from_y {
            Some(r) => self.rows("network.from_y", r)?,
            None if k == p + u_len => DMatrix::from_fn(k, p, |i, j| if i == j { 1.0 } else { 0.0 }),
            None => {
                return Err(Error::invalid(
                    self.at("network.from_y"),
                    format!("missing: the network reads {k} inputs, so give how they come from the {p} outputs"),
                ))
            }
        };
        let from_u = match &rn.from_u {
            Some(r) if r.is_empty() => DMatrix::zeros(k, u_len),
            Some(r) => self.rows("network.from_u", r)?,
            None if k == p + u_len => DMatrix::from_fn(k, u_len, |i, j| if i == p + j { 1.0 } else { 0.0 }),
            None => DMatrix::zeros(k, u_len),
        };
        if rn.output_matrix.is_some() {
            return Err(Error::invalid(
                self.at("network.output_matrix"),
                "B is part of the plant now: give it as plant.b (or plant.continuous.b)",
            ));
        }
        let b = match b_from_plant {
            Some(b) => b,
            None if outs == n => DMatrix::identity(n, n),
            None => {
                return Err(Error::invalid(
                    self.at("plant.b"),
                    format!("missing: the network has {outs} outputs and the plant {n} states"),
                ))
            }
        };
        Ok(Coupling {
            network,
            input_from_y: from_y,
            input_from_u: from_u,
            input_offset: rn.offset.clone().unwrap_or_else(|| vec![0.0; k]),
            b,
            output_clip: rn.clip.map(|[l, u]| (l, u)),
            source: rn.source,
        })
    }

    /// `[design]`: Theorem 4 (`hinf`, the default), the positive-systems LP (`lp`) or a `fixed` gain.
    fn design(&self, raw: Option<&RawDesign>) -> Result<DesignMethod> {
        let Some(d) = raw else { return Ok(DesignMethod::default()) };
        if d.gain.is_some() && !matches!(d.method, RawMethod::Fixed) {
            return Err(Error::invalid(self.at("design.gain"), "is only used with method = \"fixed\""));
        }
        for (key, given) in [
            ("design.formulation", d.formulation.is_some()),
            ("design.fallback_formulation", d.fallback_formulation.is_some()),
            ("design.fallback_lp", d.fallback_lp.is_some()),
        ] {
            if given && !matches!(d.method, RawMethod::Hinf) {
                return Err(Error::invalid(self.at(key), "is only used with method = \"hinf\""));
            }
        }
        match d.method {
            RawMethod::Hinf => {
                let mut s = HinfSettings::default();
                if let Some(m) = d.margin {
                    s.margin = m;
                }
                if let Some(m) = d.nonnegativity_margin {
                    s.nonnegativity_margin = m;
                }
                if let Some(f) = d.formulation {
                    s.formulation = match f {
                        RawFormulation::Socp => Formulation::Socp,
                        RawFormulation::Lmi => Formulation::Lmi,
                    };
                    s.formulation.check_available(self.at("design.formulation"))?;
                }
                if let Some(f) = d.fallback_formulation {
                    s.fallback_formulation = f;
                }
                if let Some(f) = d.fallback_lp {
                    s.fallback_lp = f;
                }
                Ok(DesignMethod::Hinf(s))
            }
            RawMethod::Lp => {
                let mut s = LpSettings::default();
                if let Some(m) = d.margin {
                    s.margin = m;
                }
                if let Some(m) = d.nonnegativity_margin {
                    s.nonnegativity_margin = m;
                }
                Ok(DesignMethod::Lp(s))
            }
            RawMethod::Fixed => {
                if d.margin.is_some() || d.nonnegativity_margin.is_some() {
                    return Err(Error::invalid(
                        self.at("design"),
                        "margins are only used with method = \"hinf\" or \"lp\"",
                    ));
                }
                let g = d
                    .gain
                    .as_ref()
                    .ok_or_else(|| Error::invalid(self.at("design.gain"), "is required with method = \"fixed\""))?;
                Ok(DesignMethod::Fixed(self.rows("design.gain", g)?))
            }
        }
    }

    /// Names of states or outputs: as given (len of them), or `prefix1`, `prefix2`, ….
    fn names(&self, given: &[String], len: usize, key: &str, prefix: &str) -> Result<Vec<String>> {
        if given.is_empty() {
            Ok((0..len).map(|i| format!("{prefix}{}", i + 1)).collect())
        } else if given.len() != len {
            Err(Error::invalid(self.at(key), format!("has {} names, expected {len}", given.len())))
        } else {
            Ok(given.to_vec())
        }
    }
}

/// `[bounds]`: x0 and v are required; u, w, d default to empty or zero boxes (validated with
/// the model).
fn bounds(rb: &RawBounds, n: usize, q: usize) -> Bounds {
    let to_box = |b: &Option<RawBox>, len: usize| match b {
        Some(b) => BoxBounds { lower: b.lower.clone(), upper: b.upper.clone() },
        None => BoxBounds::symmetric(0.0, len),
    };
    Bounds {
        x0: BoxBounds { lower: rb.x0.lower.clone(), upper: rb.x0.upper.clone() },
        u: to_box(&rb.u, 0),
        w: to_box(&rb.w, n),
        v: BoxBounds { lower: rb.v.lower.clone(), upper: rb.v.upper.clone() },
        d: to_box(&rb.d, q),
    }
}

/// Widens the noise box v for a row read up to `jitter` seconds away from its sample's instant:
/// y = C x(t_row) + v = C x(t_k) + C (x(t_row) − x(t_k)) + v, and |x_i(t_row) − x_i(t_k)| ≤
/// rate_i · jitter, so v ± |C| rate · jitter (rounded outward) contains the offset's effect.
fn widen_for_offset(v: &mut BoxBounds, c: &DMatrix<f64>, rate: &[f64], jitter: f64) -> Result<()> {
    let n = c.ncols();
    if rate.len() != n {
        return Err(Error::invalid("stream.rate", format!("has {} entries, expected {n} (one per state)", rate.len())));
    }
    if let Some(i) = (0..n).find(|&i| !(rate[i].is_finite() && rate[i] >= 0.0)) {
        return Err(Error::invalid(format!("stream.rate[{i}]"), format!("must be finite and ≥ 0, got {}", rate[i])));
    }
    for i in 0..c.nrows().min(v.len()) {
        let mut drift = 0.0f64;
        for j in 0..n {
            drift = (drift + (c[(i, j)].abs() * rate[j]).next_up() * jitter).next_up().next_up();
        }
        if drift > 0.0 {
            v.lower[i] = (v.lower[i] - drift).next_down();
            v.upper[i] = (v.upper[i] + drift).next_up();
        }
    }
    Ok(())
}
