//! The demo's tightness section (docs/method.md §9): on the streams the demo simulates, the
//! widths of the paper's interval observer, of the set-membership estimator and of the exact
//! hull of x\[K\] (`boundwatch::limit`) at the K's of [`KS`], with their ratios; a figure of the
//! bands; and Case 2's isolation by the bank the system file configures. Every estimate comes
//! from the [`Runtime`] built from the system file, so a different `[observer] kind` or bank
//! shows here without changes.
//!
//! Each estimator's interval of x\[K\] is the one it holds before sample K arrives (the
//! `x_pred` of sample K − 1's record), from the same samples 0..K−1 as the hull; the bank's
//! fault-tolerant interval is the `x_tolerant` of sample K's record, compared with the hull
//! through sample K (`limit::hull_through`) when it is narrower than the hull before it (its
//! members have then read sample K). By soundness each contains its hull: every ratio is ≥ 1 up
//! to the solver's tolerance. The demo fails (after writing this section's files) when one is
//! not, when an interval misses the truth, or when the bank names a healthy unit.

use crate::numerical;
use crate::plot::{self, Figure, Panel, Series};
use crate::report::{esc, table, Section};
use crate::{csv_text, write_file, CliError};
use boundwatch::config::SystemFile;
use boundwatch::design::Gain;
use boundwatch::io::parse_json_network;
use boundwatch::limit::{hull, hull_through, Hull, LimitSettings, Sample};
use boundwatch::observer::setmember::DEFAULT_GENERATORS_PER_STATE;
use boundwatch::observer::Estimator;
use boundwatch::runtime::{Runtime, RuntimeConfig};
use boundwatch::system::NetworkInput;
use boundwatch_study::acc::study::AccStudy;
use boundwatch_study::acc::{FAULT_DURATION_S, FAULT_ONSETS_S, P_L, V_E};
use rayon::prelude::*;
use serde::Serialize;
use std::path::Path;
use std::time::Instant;

const NUMERICAL_TOML: &str = include_str!("../../../examples/numerical.toml");
const NUMERICAL_NET: &str = include_str!("../../../examples/numerical_net.json");

/// The K's of the widths table: the hull of x\[K\] given samples 0..K−1.
pub const KS: [u64; 2] = [150, 400];

/// The absolute tolerance of a hull end: the solver's primal point satisfies the constraints up
/// to `violation`; the ends are compared with this margin.
fn end_tolerance(violation: f64) -> f64 {
    1e-9 + 10.0 * violation
}

/// One simulated stream: per sample its time, measurement and true state.
struct Stream<'a> {
    name: &'static str,
    time: &'a [f64],
    measured: Vec<&'a [f64]>,
    truth: Vec<&'a [f64]>,
}

impl<'a> Stream<'a> {
    fn new<R: AsRef<[f64]>>(name: &'static str, time: &'a [f64], measured: &'a [R], truth: &'a [R]) -> Self {
        Stream {
            name,
            time,
            measured: measured.iter().map(AsRef::as_ref).collect(),
            truth: truth.iter().map(AsRef::as_ref).collect(),
        }
    }

    /// Samples 0..k as the limit reads them (u is left to its bounds, as the runtime's is).
    fn samples(&self, k: u64) -> Vec<Sample> {
        (0..(k as usize).min(self.time.len()))
            .map(|i| Sample { index: i as u64, y: self.measured[i].to_vec(), u: None })
            .collect()
    }
}

/// What a runtime recorded over a stream, per sample.
#[derive(Default)]
struct Pass {
    /// The record's `x_pred` (the interval of the next sample's state).
    pred_lower: Vec<Vec<f64>>,
    pred_upper: Vec<Vec<f64>>,
    /// With the bank: the record's `x_tolerant`.
    tolerant_lower: Vec<Vec<f64>>,
    tolerant_upper: Vec<Vec<f64>>,
    /// The record's `faults` (with the bank: the units it proves faulty).
    faults: Vec<Vec<String>>,
    /// Sample × state checks of the truth against `x` and `x_pred` (without the bank) or
    /// `x_tolerant` (with it, where the fault assumption is not refuted), and the misses.
    checks: usize,
    violations: usize,
}

impl Pass {
    /// The interval of x\[k\] held before sample k: the prediction of sample k − 1.
    fn prior(&self, k: u64) -> Option<(&[f64], &[f64])> {
        let i = (k as usize).checked_sub(1)?;
        Some((self.pred_lower.get(i)?, self.pred_upper.get(i)?))
    }

    fn tolerant(&self, k: u64) -> Option<(&[f64], &[f64])> {
        let i = k as usize;
        Some((self.tolerant_lower.get(i)?, self.tolerant_upper.get(i)?))
    }
}

fn outside(x: &[f64], lower: &[f64], upper: &[f64]) -> usize {
    x.iter().zip(lower.iter().zip(upper)).filter(|(x, (l, u))| !(*l <= *x && *x <= *u)).count()
}

/// Runs `runtime` over the whole stream.
fn pass(mut runtime: Runtime, stream: &Stream<'_>, what: &str) -> Result<Pass, CliError> {
    let mut out = Pass::default();
    let bank = runtime.bank().is_some();
    for k in 0..stream.time.len() {
        let r = runtime
            .update(stream.time[k], stream.measured[k], None)
            .map_err(|e| CliError::Msg(format!("tightness, {what} on {}, sample {k}: {e}", stream.name)))?;
        let truth = stream.truth[k];
        if let Some(t) = r.x_tolerant() {
            if !r.assumption_refuted() {
                out.checks += truth.len();
                out.violations += outside(truth, t.lower(), t.upper());
            }
            out.tolerant_lower.push(t.lower().to_vec());
            out.tolerant_upper.push(t.upper().to_vec());
        }
        if !bank {
            out.checks += truth.len();
            out.violations += outside(truth, r.x().lower(), r.x().upper());
            if let Some(next) = stream.truth.get(k + 1) {
                out.checks += next.len();
                out.violations += outside(next, r.x_pred().lower(), r.x_pred().upper());
            }
        }
        out.pred_lower.push(r.x_pred().lower().to_vec());
        out.pred_upper.push(r.x_pred().upper().to_vec());
        out.faults.push(r.faults().map(str::to_string).collect());
    }
    Ok(out)
}

/// The system file with `estimator` as its `[observer] kind`.
fn with_estimator(spec: &SystemFile, estimator: Estimator) -> SystemFile {
    let mut s = spec.clone();
    s.options.estimator = estimator;
    s
}

/// The file's set-membership estimator, or the default one when it runs the interval observer.
fn zonotope(spec: &SystemFile) -> Estimator {
    match spec.options.estimator {
        z @ Estimator::Zonotope { .. } => z,
        Estimator::Interval => Estimator::Zonotope { generators: DEFAULT_GENERATORS_PER_STATE * spec.model.n() },
    }
}

/// The nominal monitor of `spec` (no bank, no shield).
fn nominal_runtime(spec: &SystemFile, gain: &Gain) -> Result<Runtime, CliError> {
    Ok(Runtime::new(RuntimeConfig::from_system_file(spec, gain))?.with_timing(spec.stream)?)
}

/// The hull of one K against the estimates.
#[derive(Serialize)]
struct HullEnds {
    lower: Vec<f64>,
    upper: Vec<f64>,
    widths: Vec<f64>,
    /// Absolute margin of each end (from the largest constraint violation of the LPs).
    tolerance: f64,
    /// Every LP reached the requested accuracy.
    solved: bool,
}

#[derive(Serialize)]
struct Estimate {
    name: String,
    lower: Vec<f64>,
    upper: Vec<f64>,
    widths: Vec<f64>,
    /// Width over the hull's, per state (None without a hull).
    ratios: Option<Vec<f64>>,
    /// How far below 1 a ratio may be from the hull's tolerance alone.
    ratio_tolerance: Option<Vec<f64>>,
    /// The interval contains the hull up to its tolerance (None without a hull).
    contains_hull: Option<bool>,
    /// Compared with the hull through sample K (`hull_through`): the estimate has read
    /// sample K, being narrower than the hull before it.
    uses_sample_k: bool,
}

#[derive(Serialize)]
struct AtK {
    k: u64,
    hull: Option<HullEnds>,
    /// The hull through sample K, when an estimate needs it (see `Estimate::uses_sample_k`).
    hull_through: Option<HullEnds>,
    /// Why there is no hull.
    hull_note: Option<String>,
    estimates: Vec<Estimate>,
}

#[derive(Serialize)]
struct WidthTable {
    case: String,
    /// "nominal" (every channel trusted) or "fault-tolerant" (any one unit may be faulty).
    hypothesis: String,
    states: Vec<String>,
    units: Vec<String>,
    at: Vec<AtK>,
}

fn widths(lower: &[f64], upper: &[f64]) -> Vec<f64> {
    lower.iter().zip(upper).map(|(l, u)| u - l).collect()
}

fn estimate(name: &str, (lower, upper): (&[f64], &[f64]), hull: Option<&HullEnds>) -> Estimate {
    let w = widths(lower, upper);
    let (ratios, ratio_tolerance, contains_hull) = match hull {
        Some(h) => {
            let ratios = w.iter().zip(&h.widths).map(|(w, hw)| w / hw).collect();
            let tol = h.widths.iter().map(|hw| 2.0 * h.tolerance / hw).collect();
            let contains =
                (0..w.len()).all(|i| lower[i] <= h.lower[i] + h.tolerance && upper[i] >= h.upper[i] - h.tolerance);
            (Some(ratios), Some(tol), Some(contains))
        }
        None => (None, None, None),
    };
    Estimate {
        name: name.into(),
        lower: lower.to_vec(),
        upper: upper.to_vec(),
        widths: w,
        ratios,
        ratio_tolerance,
        contains_hull,
        uses_sample_k: false,
    }
}

/// The interval hull of the union of `hulls` (one per hypothesis; None: refuted) with the
/// largest margin of theirs; None when every hypothesis is refuted.
fn hull_ends(hulls: &[Option<Hull>]) -> Option<HullEnds> {
    let standing: Vec<&Hull> = hulls.iter().flatten().collect();
    let first = standing.first()?;
    let mut lower: Vec<f64> = first.lower.iter().map(|b| b.value).collect();
    let mut upper: Vec<f64> = first.upper.iter().map(|b| b.value).collect();
    for h in &standing[1..] {
        for i in 0..lower.len() {
            lower[i] = lower[i].min(h.lower[i].value);
            upper[i] = upper[i].max(h.upper[i].value);
        }
    }
    let violation = standing.iter().map(|h| h.violation()).fold(0.0, f64::max);
    Some(HullEnds {
        widths: widths(&lower, &upper),
        lower,
        upper,
        tolerance: end_tolerance(violation),
        solved: standing.iter().all(|h| h.solved()),
    })
}

/// The units of one faulty sensor: the `[faults]` groups, then every channel in no group.
fn units(spec: &SystemFile) -> Vec<(String, Vec<usize>)> {
    let mut units: Vec<(String, Vec<usize>)> = Vec::new();
    if let Some(faults) = &spec.faults {
        units.extend(faults.groups.iter().map(|g| (g.name.clone(), g.channels.clone())));
    }
    for c in 0..spec.model.p() {
        if !units.iter().any(|(_, ch)| ch.contains(&c)) {
            units.push((spec.output_names[c].clone(), vec![c]));
        }
    }
    units
}

/// Case 2's isolation of one offset by the bank.
#[derive(Serialize)]
struct Isolated {
    magnitude: f64,
    onset_s: f64,
    /// First sample from the onset (until the next onset) at which the bank proves the faulty
    /// unit faulty, and how many samples after the onset that is.
    named_at_s: Option<f64>,
    samples_to_name: Option<usize>,
    /// Proven while the offset is on.
    named_while_on: bool,
}

#[derive(Serialize)]
struct IsolationRun {
    channel: String,
    index: usize,
    faults: Vec<Isolated>,
    /// Samples at which a healthy unit is proven faulty, over the whole run.
    healthy_named: usize,
    /// Sample × state checks of the truth against `x_tolerant` over the whole run (faults
    /// included, where the assumption is not refuted) and the misses.
    tolerant_checks: usize,
    tolerant_violations: usize,
}

#[derive(Serialize)]
struct Report {
    ks: Vec<u64>,
    tables: Vec<WidthTable>,
    /// What the bank's members are.
    bank: String,
    isolation: Vec<IsolationRun>,
    seconds: f64,
}

/// Runs the section: `acc_spec` is the demo's ACC system file (with its controller), `num` and
/// `study` the demo's outcomes whose streams are measured again. Writes `tightness.json`,
/// `tightness_case1.csv` and `figure_tightness.svg/.png` into `out`, prints the tables.
pub fn run(acc_spec: &SystemFile, num: &numerical::Outcome, study: &AccStudy, out: &Path) -> Result<Section, CliError> {
    let started = Instant::now();
    let net = parse_json_network(NUMERICAL_NET, "examples/numerical_net.json")?;
    let num_spec = SystemFile::from_parts(NUMERICAL_TOML, "examples/numerical.toml", net)?;
    let tr = &num.sim.trace;
    let num_stream = Stream::new("the numerical example", &tr.time, &tr.measured, &tr.truth);
    let c1 = &study.case1.run;
    let case1 = Stream::new("ACC Case 1", &c1.time, &c1.measured, &c1.truth);
    let case2: Vec<Stream<'_>> =
        study.case2.iter().map(|c| Stream::new("ACC Case 2", &c.run.time, &c.run.measured, &c.run.truth)).collect();
    let first_case2 = case2.first().ok_or_else(|| CliError::Msg("tightness: the study has no Case 2 run".into()))?;
    let acc_units = units(acc_spec);
    let unit_channels: Vec<Vec<usize>> = acc_units.iter().map(|(_, c)| c.clone()).collect();

    // the exact hulls, one LP set per hypothesis (independent: in parallel, beside the runtime
    // passes): Case 1 nominal; Case 2 with each unit ignored (the nominal hypothesis lies inside
    // each of those, so their union is the hull over all of them)
    let jobs: Vec<(&Stream<'_>, u64, &[usize])> = KS
        .iter()
        .map(|&k| (&case1, k, &[][..]))
        .chain(KS.iter().flat_map(|&k| unit_channels.iter().map(move |u| (first_case2, k, &u[..]))))
        .collect();
    let settings = LimitSettings::default();
    let (hulls, passes) = rayon::join(
        || {
            jobs.par_iter()
                .map(|(s, k, ignored)| hull(&acc_spec.model, &s.samples(*k), *k, ignored, &settings))
                .collect::<Result<Vec<Option<Hull>>, _>>()
        },
        || -> Result<_, CliError> {
            let interval = |spec: &SystemFile| with_estimator(spec, Estimator::Interval);
            let num_gain = &num.gain;
            let num_paper =
                pass(nominal_runtime(&interval(&num_spec), num_gain)?, &num_stream, "the interval observer")?;
            let num_z_spec = with_estimator(&num_spec, zonotope(&num_spec));
            let num_z = pass(nominal_runtime(&num_z_spec, num_gain)?, &num_stream, "the set-membership estimator")?;
            // the same with the network's term as the box of its commands (no linear relaxation)
            let mut boxed = nominal_runtime(&num_z_spec, num_gain)?;
            boxed.set_relaxation(false);
            let num_z_box = pass(boxed, &num_stream, "the set-membership estimator, the network as a box")?;
            let gain = &study.gain;
            let acc_z = with_estimator(acc_spec, zonotope(acc_spec));
            let paper = pass(nominal_runtime(&interval(acc_spec), gain)?, &case1, "the interval observer")?;
            let z = pass(nominal_runtime(&acc_z, gain)?, &case1, "the set-membership estimator")?;
            // the bank as the system file configures it, with the estimator; where the bank
            // does not run it, the bank of the file's interval observers
            let (bank_runtime, bank) = match Runtime::from_system_file(&acc_z, gain) {
                Ok(r) => (r, "set-membership estimators (`[observer] kind = \"zonotope\"`)".to_string()),
                Err(e) => (
                    Runtime::from_system_file(&interval(acc_spec), gain)?,
                    format!(
                        "interval observers, one per hypothesis (the runtime does not run the set-membership estimator with \
                         [faults] so far: \"{e}\")"
                    ),
                ),
            };
            if bank_runtime.bank().is_none() {
                return Err(CliError::Msg(
                    "tightness: the ACC system file has no [faults] section (Case 2's bank)".into(),
                ));
            }
            let bank_passes = case2
                .iter()
                .map(|s| pass(bank_runtime.clone(), s, "the bank"))
                .collect::<Result<Vec<Pass>, CliError>>()?;
            Ok((num_paper, num_z, num_z_box, paper, z, bank_passes, bank))
        },
    );
    let hulls = hulls?;
    let (case1_hulls, case2_hulls) = hulls.split_at(KS.len());
    let (num_paper, num_z, num_z_box, paper, z, bank_passes, bank) = passes?;

    let paper_name = "paper's interval observer";
    let z_name = "set-membership estimator (kind = \"zonotope\")";
    let mut tables = Vec::new();
    // the numerical example: its network reads the state interval, and enters the estimator's
    // time update through CROWN's linear relaxation (docs/method.md §9.2)
    let z_box_name = "set-membership, network as a box of f";
    let z_relaxed_name = "set-membership, network relaxed (default)";
    let num_note = (num_spec.model.coupling.source == NetworkInput::StateInterval).then(|| {
        "not a linear program: the network reads the state interval (network.source = \"state_interval\"), \
         so the consistent set is not a polytope"
            .to_string()
    });
    let num_at = KS
        .iter()
        .map(|&k| -> Result<AtK, CliError> {
            let hull = match &num_note {
                Some(_) => None,
                None => hull_ends(&[hull(&num_spec.model, &num_stream.samples(k), k, &[], &settings)?]),
            };
            Ok(AtK {
                k,
                estimates: vec![
                    estimate(paper_name, prior(&num_paper, k)?, hull.as_ref()),
                    estimate(z_box_name, prior(&num_z_box, k)?, hull.as_ref()),
                    estimate(z_relaxed_name, prior(&num_z, k)?, hull.as_ref()),
                ],
                hull_note: num_note.clone(),
                hull,
                hull_through: None,
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    tables.push(WidthTable {
        case: "numerical example (paper §5.1), its 2000-sample stream".into(),
        hypothesis: "nominal".into(),
        states: num_spec.state_names.clone(),
        units: vec![],
        at: num_at,
    });
    let no_hull = "the data contradict the model (no consistent history)";
    let case1_at = KS
        .iter()
        .zip(case1_hulls)
        .map(|(&k, h)| -> Result<AtK, CliError> {
            let hull = hull_ends(std::slice::from_ref(h));
            Ok(AtK {
                k,
                estimates: vec![
                    estimate(paper_name, prior(&paper, k)?, hull.as_ref()),
                    estimate(z_name, prior(&z, k)?, hull.as_ref()),
                ],
                hull_note: hull.is_none().then(|| no_hull.to_string()),
                hull,
                hull_through: None,
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    tables.push(WidthTable {
        case: "ACC Case 1 (the fault-free run)".into(),
        hypothesis: "nominal".into(),
        states: acc_spec.state_names.clone(),
        units: vec![],
        at: case1_at,
    });
    let first_bank = bank_passes.first().ok_or_else(|| CliError::Msg("tightness: no Case 2 run".into()))?;
    let case2_at = KS
        .iter()
        .zip(case2_hulls.chunks(unit_channels.len().max(1)))
        .map(|(&k, hs)| -> Result<AtK, CliError> {
            let hull = hull_ends(hs);
            let t =
                first_bank.tolerant(k).ok_or_else(|| CliError::Msg(format!("tightness: Case 2 has no sample {k}")))?;
            let mut e = estimate("the bank's x_tolerant", t, hull.as_ref());
            // narrower than the hull before sample K: a bank whose members have read sample K
            // (intersected its strips), which must contain the hull through it
            let mut through = None;
            if e.contains_hull == Some(false) {
                let samples = first_case2.samples(k + 1);
                let hs = unit_channels
                    .par_iter()
                    .map(|u| hull_through(&acc_spec.model, &samples, k, u, &settings))
                    .collect::<Result<Vec<_>, _>>()?;
                through = hull_ends(&hs);
                e = estimate("the bank's x_tolerant (it has read sample K)", t, through.as_ref());
                e.uses_sample_k = true;
            }
            Ok(AtK {
                k,
                estimates: vec![e],
                hull_note: hull.is_none().then(|| "every hypothesis is refuted".to_string()),
                hull,
                hull_through: through,
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    tables.push(WidthTable {
        case: format!(
            "ACC Case 2 (the {} run, before its faults from {} s)",
            study.case2[0].channel, FAULT_ONSETS_S[0]
        ),
        hypothesis: "fault-tolerant".into(),
        states: acc_spec.state_names.clone(),
        units: acc_units.iter().map(|(n, _)| n.clone()).collect(),
        at: case2_at,
    });

    let isolation: Vec<IsolationRun> = study
        .case2
        .iter()
        .zip(&bank_passes)
        .zip(&case2)
        .map(|((c, p), s)| isolation(acc_spec, &acc_units, c.index, &c.channel, &c.faults, p, s))
        .collect();

    let report = Report { ks: KS.to_vec(), tables, bank, isolation, seconds: started.elapsed().as_secs_f64() };
    write_file(
        &out.join("tightness.json"),
        &format!("{}\n", serde_json::to_string_pretty(&report).map_err(|e| CliError::Msg(e.to_string()))?),
    )?;
    write_file(&out.join("tightness_case1.csv"), &case1_csv(acc_spec, &case1, &paper, &z)?)?;
    let hull_points: Vec<(u64, &HullEnds)> =
        report.tables[1].at.iter().filter_map(|a| a.hull.as_ref().map(|h| (a.k, h))).collect();
    let fig = figure(&case1, &paper, &z, &hull_points, [P_L, V_E], acc_spec);
    let svg = plot::write(&fig, &out.join("figure_tightness")).map_err(CliError::Msg)?;
    print(&report);

    // the checks: containment of the truth, and of the hull
    let misses = num_paper.violations
        + num_z.violations
        + num_z_box.violations
        + paper.violations
        + z.violations
        + bank_passes.iter().map(|p| p.violations).sum::<usize>();
    let below: Vec<String> = report
        .tables
        .iter()
        .flat_map(|t| t.at.iter().map(move |a| (t, a)))
        .flat_map(|(t, a)| a.estimates.iter().filter(|e| e.contains_hull == Some(false)).map(move |e| (t, a, e)))
        .map(|(t, a, e)| format!("{}, K = {}: {}", t.case, a.k, e.name))
        .collect();
    let wrongly_named: usize = report.isolation.iter().map(|r| r.healthy_named).sum();
    if misses > 0 || !below.is_empty() || wrongly_named > 0 {
        return Err(CliError::Msg(format!(
            "tightness: {misses} sample × state checks where an interval misses the true state; \
             {wrongly_named} samples where the bank names a healthy unit; narrower than the exact hull: [{}]",
            below.join("; ")
        )));
    }
    Ok(Section { heading: HEADING.into(), html: html(&report), figures: vec![svg] })
}

/// The section's heading in the report.
pub const HEADING: &str = "Tightness: the paper's observer and the set-membership estimator against the exact limit";

fn prior(p: &Pass, k: u64) -> Result<(&[f64], &[f64]), CliError> {
    p.prior(k).ok_or_else(|| CliError::Msg(format!("tightness: the stream has no sample {k}")))
}

fn isolation(
    spec: &SystemFile,
    units: &[(String, Vec<usize>)],
    channel: usize,
    name: &str,
    faults: &[boundwatch_study::acc::FaultOutcome],
    p: &Pass,
    s: &Stream<'_>,
) -> IsolationRun {
    let faulty = units
        .iter()
        .find(|(_, c)| c.contains(&channel))
        .map(|(n, _)| n.clone())
        .unwrap_or_else(|| spec.output_names[channel].clone());
    let rows = faults
        .iter()
        .enumerate()
        .map(|(j, f)| {
            let until = FAULT_ONSETS_S.get(j + 1).copied().unwrap_or(f64::INFINITY);
            let first = (0..s.time.len())
                .find(|&k| s.time[k] >= f.onset_s - 1e-9 && s.time[k] < until - 1e-9 && p.faults[k].contains(&faulty));
            let onset = s.time.iter().position(|t| *t >= f.onset_s - 1e-9).unwrap_or(0);
            Isolated {
                magnitude: f.magnitude,
                onset_s: f.onset_s,
                named_at_s: first.map(|k| s.time[k]),
                samples_to_name: first.map(|k| k - onset),
                named_while_on: first.is_some_and(|k| s.time[k] < f.onset_s + FAULT_DURATION_S - 1e-9),
            }
        })
        .collect();
    IsolationRun {
        channel: name.to_string(),
        index: channel,
        faults: rows,
        healthy_named: p.faults.iter().filter(|f| f.iter().any(|u| *u != faulty)).count(),
        tolerant_checks: p.checks,
        tolerant_violations: p.violations,
    }
}

fn fmt_width(w: f64) -> String {
    format!("{w:.3e}")
}

/// A table's cells per estimate: "width (ratio×)".
fn cells(e: &Estimate) -> Vec<String> {
    (0..e.widths.len())
        .map(|i| match &e.ratios {
            Some(r) => format!("{} ({:.2}×)", fmt_width(e.widths[i]), r[i]),
            None => fmt_width(e.widths[i]),
        })
        .collect()
}

fn rows(t: &WidthTable) -> Vec<Vec<String>> {
    let mut rows = Vec::new();
    for a in &t.at {
        let label = |what: &str| vec![a.k.to_string(), what.to_string()];
        match (&a.hull, &a.hull_note) {
            (Some(h), _) => {
                let what =
                    if t.hypothesis == "nominal" { "exact hull" } else { "exact hull over \"any one unit ignored\"" };
                rows.push([label(what), h.widths.iter().map(|w| fmt_width(*w)).collect()].concat());
            }
            (None, Some(note)) => rows.push([label("exact hull"), vec![note.clone()]].concat()),
            (None, None) => {}
        }
        if let Some(h) = &a.hull_through {
            rows.push(
                [label("exact hull through sample K"), h.widths.iter().map(|w| fmt_width(*w)).collect()].concat(),
            );
        }
        for e in &a.estimates {
            rows.push([label(&e.name), cells(e)].concat());
        }
    }
    rows
}

fn html(r: &Report) -> String {
    let mut s = format!(
        "<p>{}</p>",
        esc(&format!(
            "How close a sound estimate comes to the physical limit on the demo's own streams (the same seeds). The exact hull of x[K] \
             is the interval hull of every state history consistent with the model, its stated boxes (x0, w, v, d) and the \
             measurements of samples 0..K−1 (docs/method.md §9.1, `boundwatch limit`): no sound estimator can be narrower. \
             Each estimator's interval of x[K] is the one it holds before sample K (the x_pred of sample K − 1), from the same \
             data; cells are widths with the ratio to the hull's. The set-membership estimator is the record's interval with \
             `[observer] kind = \"zonotope\"` (the intersection with the paper's observer). On the numerical example, whose \
             network reads the state, its time update takes B f through CROWN's linear relaxation over the state's hull \
             (\"network relaxed\", the default: per row its lines, whose part along the state joins the time map and keeps \
             its correlation, or its box of B f, whichever is narrower; with u only known in its box the box, docs/method.md \
             §9.2); \"network as a box of f\" is the same estimator with the network's term the box of its commands from the \
             file's bound method. Fault-tolerant: the hull over the \
             hypotheses \"every sensor healthy\" and \"unit i ignored\" for each unit, against the bank's x_tolerant at sample K \
             (its members: {}). Every ratio is ≥ 1 up to the LPs' tolerance (checked); an estimate narrower than the hull \
             before sample K has read sample K, and is compared with the hull through it instead (marked so).",
            r.bank
        ))
    );
    for t in &r.tables {
        let mut header = vec!["K", "interval"];
        header.extend(t.states.iter().map(String::as_str));
        s += &format!("<h3>{}</h3>{}", esc(&format!("{}: {}", t.case, t.hypothesis)), table(&header, &rows(t)));
    }
    let iso_rows: Vec<Vec<String>> = r
        .isolation
        .iter()
        .flat_map(|run| run.faults.iter().map(move |f| (run, f)))
        .map(|(run, f)| {
            vec![
                run.channel.clone(),
                crate::acc::with_unit(f.magnitude, run.index),
                format!("{}", f.onset_s),
                f.named_at_s.map(|t| format!("{t:.2}")).unwrap_or_else(|| "never".into()),
                f.samples_to_name.map(|k| k.to_string()).unwrap_or_else(|| "—".into()),
                run.healthy_named.to_string(),
                format!("{} in {}", run.tolerant_violations, run.tolerant_checks),
            ]
        })
        .collect();
    s += &format!(
        "<h3>{}</h3><p>{}</p>{}",
        esc("Case 2: isolation by the bank through the runtime"),
        esc(&format!(
            "The Case 2 streams through `boundwatch monitor`'s runtime with the system file's [faults] (bank members: {}). \
             A unit is named when the bank proves it faulty (the record's faults). The last two columns are over the whole \
             run, faults included.",
            r.bank
        )),
        table(
            &[
                "faulty channel",
                "offset",
                "onset (s)",
                "named at (s)",
                "samples after onset",
                "samples with a healthy unit named",
                "x_tolerant misses the truth (sample × state)",
            ],
            &iso_rows
        )
    );
    s + &format!("<p>{}</p>", esc(&format!("This section took {:.1} s (wall clock).", r.seconds)))
}

/// The tables on the console.
fn print(r: &Report) {
    println!("Tightness (widths of the interval of x[K] from samples 0..K−1; the ratio to the exact hull)");
    for t in &r.tables {
        println!("  {}, {}:", t.case, t.hypothesis);
        print!("    {:<4} {:<44}", "K", "interval");
        for s in &t.states {
            print!(" {s:>18}");
        }
        println!();
        for row in rows(t) {
            print!("    {:<4} {:<44}", row[0], row[1]);
            for c in &row[2..] {
                print!(" {c:>18}");
            }
            println!();
        }
    }
    println!("  Case 2 through the runtime, bank members: {}", r.bank);
    for run in &r.isolation {
        let named: Vec<String> = run
            .faults
            .iter()
            .map(|f| match (f.named_at_s, f.samples_to_name) {
                (Some(t), Some(k)) => {
                    format!(
                        "{} at {} s: named at {t:.2} s ({k} samples)",
                        crate::acc::with_unit(f.magnitude, run.index),
                        f.onset_s
                    )
                }
                _ => format!("{} at {} s: never named", crate::acc::with_unit(f.magnitude, run.index), f.onset_s),
            })
            .collect();
        println!(
            "    {}: {}; healthy unit named in {} samples; x_tolerant misses {} of {}",
            run.channel,
            named.join(", "),
            run.healthy_named,
            run.tolerant_violations,
            run.tolerant_checks
        );
    }
    println!("  (tightness section: {:.1} s; tightness.json has every number)", r.seconds);
}

/// The Case 1 data behind the figure: per state the truth and both intervals of x\[k\] held
/// before sample k.
fn case1_csv(spec: &SystemFile, s: &Stream<'_>, paper: &Pass, z: &Pass) -> Result<String, CliError> {
    let mut header = vec!["t".to_string()];
    for name in &spec.state_names {
        for suffix in ["", "_observer_lower", "_observer_upper", "_estimator_lower", "_estimator_upper"] {
            header.push(format!("{name}{suffix}"));
        }
    }
    let rows = (1..s.time.len()).map(|k| {
        let mut row = vec![s.time[k].to_string()];
        for i in 0..spec.state_names.len() {
            row.push(s.truth[k][i].to_string());
            for p in [paper, z] {
                row.push(p.pred_lower[k - 1][i].to_string());
                row.push(p.pred_upper[k - 1][i].to_string());
            }
        }
        row
    });
    csv_text(std::iter::once(header).chain(rows))
}

/// The bands of two states from 5 s to 25 s relative to the truth, the hull at the K's drawn
/// as short bars (±3 samples).
fn figure(
    s: &Stream<'_>,
    paper: &Pass,
    z: &Pass,
    hulls: &[(u64, &HullEnds)],
    states: [usize; 2],
    spec: &SystemFile,
) -> Figure {
    let keep: Vec<usize> = (1..s.time.len()).filter(|&k| s.time[k] >= 5.0 - 1e-9 && s.time[k] <= 25.0 + 1e-9).collect();
    let time: Vec<f64> = keep.iter().map(|&k| s.time[k]).collect();
    let panels = states
        .iter()
        .map(|&i| {
            let name = &spec.state_names[i];
            let unit = crate::acc::unit(i);
            let rel = |v: &[Vec<f64>]| keep.iter().map(|&k| v[k - 1][i] - s.truth[k][i]).collect::<Vec<f64>>();
            let mut series = vec![
                Series::Band {
                    name: "paper's interval observer".into(),
                    lower: rel(&paper.pred_lower),
                    upper: rel(&paper.pred_upper),
                    color: plot::COMPARISON,
                    fill: 0.25,
                },
                Series::Band {
                    name: "set-membership estimator".into(),
                    lower: rel(&z.pred_lower),
                    upper: rel(&z.pred_upper),
                    color: plot::OBSERVER,
                    fill: 0.45,
                },
            ];
            for (k, h) in hulls {
                let bar = |end: f64| {
                    keep.iter()
                        .map(|&j| if j.abs_diff(*k as usize) <= 3 { end - s.truth[*k as usize][i] } else { f64::NAN })
                        .collect::<Vec<f64>>()
                };
                series.push(Series::Band {
                    name: format!("exact hull of x[{k}]"),
                    lower: bar(h.lower[i]),
                    upper: bar(h.upper[i]),
                    color: plot::ALERT,
                    fill: 0.7,
                });
            }
            series.push(Series::Line {
                name: "truth".into(),
                values: vec![0.0; time.len()],
                color: plot::TRUTH,
                width: 1,
            });
            Panel {
                title: format!("{name}: the interval of x[k] before sample k, minus the true value (Case 1)"),
                y_label: format!("bound − {name} ({unit})"),
                time: time.clone(),
                series,
                y_range: None,
            }
        })
        .collect();
    Figure { title: "Tightness: the paper's observer, the set-membership estimator and the exact hull".into(), panels }
}
