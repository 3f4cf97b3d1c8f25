//! A system file's monitor as a [`Plan`] (with `[faults]`: a [`BankPlan`] of every member), and
//! the plan written out as source: a Rust file of `static` arrays or a C header and source of
//! `const` arrays, each with a state struct of known size (`boundwatch export`,
//! docs/system-file.md). Needs `std`.
//!
//! Every f64 is written exactly (Rust: the shortest decimal that reads back to it; C: a
//! hexadecimal float), so the compiled constants are the runtime's bit for bit.

use super::bank::BankPlan;
use super::shield::ShieldPlan;
use super::{Plan, StagePlan};
use crate::config::SystemFile;
use crate::design::Gain;
use crate::error::{Error, Result};
use crate::interval::{AffineRef, LayoutRef, PanelColumn};
use crate::monitor::{Constraint, ConstraintRef, Monitor};
use crate::network::Activation;
use crate::observer::bank::Bank;
use crate::observer::kernel::DirectRow;
use crate::observer::{Estimator, Observer};
use crate::shield::{BackupRef, Shield, ShieldRef};
use std::collections::HashMap;
use std::fmt::Write;

/// A system file's monitor (nominal, or with `[faults]` its bank of interval observers), built
/// and checked for export.
#[derive(Debug, Clone)]
pub struct Export {
    name: String,
    observer: Observer,
    constraints: Vec<Constraint>,
    u_lower: Vec<f64>,
    u_upper: Vec<f64>,
    dims: (usize, usize, usize),
    output_names: Vec<String>,
    /// With `[faults]`: the bank of interval observers.
    bank: Option<Bank>,
    /// The bank's units' names (a group's, or its one output's).
    unit_names: Vec<String>,
    /// With `[shield]`: the shield, and the actuator range a candidate must lie in.
    shield: Option<Shield>,
    command_lower: Vec<f64>,
    command_upper: Vec<f64>,
}

impl Export {
    /// The monitor of `spec` with `gain` (verified for its model), as a plan covers it: with
    /// `[faults]`, the bank of interval observers (every member, [`Export::with_bank_plan`]);
    /// with `[shield]`, the shield ([`Export::with_shield_plan`]).
    ///
    /// Errors: a part of the system file a plan does not cover yet, named by its key
    /// (`shield` with `[faults]`, `observer.kind` (also for the tight bank), `network` for
    /// CROWN or float32 bounds, `stream.interval`), or the errors of [`Observer::new`],
    /// [`Monitor::new`], [`Bank::design`] and [`Shield::new`].
    pub fn new(spec: &SystemFile, gain: &Gain) -> Result<Export> {
        Export::build(spec, gain)
    }

    /// As [`Export::new`] for a file that must have `[faults]` (refused by that key without).
    pub fn with_bank(spec: &SystemFile, gain: &Gain) -> Result<Export> {
        if spec.faults.is_none() {
            return Err(Error::invalid("faults", "a bank plan needs the [faults] table"));
        }
        Export::build(spec, gain)
    }

    /// As [`Export::new`] for a file that must have `[shield]` (refused by that key without).
    pub fn with_shield(spec: &SystemFile, gain: &Gain) -> Result<Export> {
        if spec.shield.is_none() {
            return Err(Error::invalid("shield", "a shield plan needs the [shield] table"));
        }
        Export::build(spec, gain)
    }

    fn build(spec: &SystemFile, gain: &Gain) -> Result<Export> {
        if spec.shield.is_some() && spec.faults.is_some() {
            return Err(Error::invalid(
                "shield",
                "a plan covers the shield of the nominal monitor, not of the bank: export a file \
                 without [shield] or without [faults]",
            ));
        }
        if spec.options.estimator != Estimator::Interval {
            return Err(Error::invalid(
                "observer.kind",
                "a plan covers the interval observer only: use kind = \"interval\"",
            ));
        }
        let model = &spec.model;
        let observer = Observer::new(model, gain, spec.options)?;
        if let Err((at, problem)) = observer.plan_parts() {
            return Err(Error::invalid(at, problem));
        }
        let (n, p, m) = (model.n(), model.p(), model.m());
        Monitor::new(spec.safety.clone(), n, p)?;
        let bank = match &spec.faults {
            None => None,
            Some(faults) => {
                let bank = Bank::design(model, gain, &spec.design, spec.options, faults)?;
                for member in bank.members() {
                    if let Err((at, problem)) = member.plan_parts() {
                        return Err(Error::invalid(at, problem));
                    }
                }
                Some(bank)
            }
        };
        let unit_names = bank.as_ref().map_or_else(Vec::new, |bank| {
            (0..bank.units().len())
                .map(|u| {
                    bank.unit_name(u).map_or_else(|| spec.output_names[bank.units()[u][0]].clone(), str::to_string)
                })
                .collect()
        });
        let shield = match &spec.shield {
            None => None,
            Some(section) => {
                let shield = Shield::new(model, &spec.safety, section)?;
                // the observer's B over the commands is the shield's (the same map, built alike)
                let (_, applied_map, _) = observer.applied_parts();
                if applied_map != shield.constants().b_map {
                    return Err(Error::invalid("shield", "the observer's and the shield's B differ"));
                }
                Some(shield)
            }
        };
        let commands = model.coupling.network.outputs();
        let (command_lower, command_upper) = match model.coupling.output_clip {
            Some((lo, hi)) => (vec![lo; commands], vec![hi; commands]),
            None => (Vec::new(), Vec::new()),
        };
        let export = Export {
            name: spec.name.clone(),
            observer,
            constraints: spec.safety.clone(),
            u_lower: model.bounds.u.lower.clone(),
            u_upper: model.bounds.u.upper.clone(),
            dims: (n, p, m),
            output_names: spec.output_names.clone(),
            bank,
            unit_names,
            shield,
            command_lower,
            command_upper,
        };
        export.with_plan(|plan| plan.check()).map_err(|e| Error::invalid("plan", e.to_string()))?;
        export
            .with_shield_plan(|plan, shield| shield.map(|s| s.check(plan)))
            .transpose()
            .map_err(|e| Error::invalid("plan", e.to_string()))?;
        if export.bank.is_some() {
            export
                .with_bank_plan(|bank| bank.map(|b| b.check()))
                .transpose()
                .map_err(|e| Error::invalid("plan", e.to_string()))?;
        }
        Ok(export)
    }

    /// Calls `visit` with the plan, borrowed from this export.
    pub fn with_plan<R>(&self, visit: impl FnOnce(&Plan<'_>) -> R) -> R {
        let parts = match self.observer.plan_parts() {
            Ok(parts) => parts,
            // (checked by Export::new, and an observer does not change)
            Err((at, problem)) => unreachable!("{at}: {problem}"),
        };
        let stages: Vec<StagePlan<'_>> =
            parts.stages.iter().map(|&(affine, activation)| StagePlan { affine, activation }).collect();
        let constraints: Vec<ConstraintRef<'_>> = self.constraints.iter().map(|c| c.kind.borrowed()).collect();
        let (n, p, m) = self.dims;
        let plan = Plan {
            states: n,
            outputs: p,
            inputs: m,
            x0_lower: parts.x0.lower(),
            x0_upper: parts.x0.upper(),
            u_lower: &self.u_lower,
            u_upper: &self.u_upper,
            v_lower: parts.v.lower(),
            v_upper: parts.v.upper(),
            step_map: parts.step_map,
            output_map: parts.output_map,
            network_reads: parts.network_reads,
            network: stages.as_slice(),
            refine: parts.refine,
            direct_rows: parts.direct_rows,
            constraints: constraints.as_slice(),
        };
        visit(&plan)
    }

    /// Calls `visit` with the plan and its shield's plan (None without `[shield]`), borrowed
    /// from this export.
    pub fn with_shield_plan<R>(&self, visit: impl FnOnce(&Plan<'_>, Option<&ShieldPlan<'_>>) -> R) -> R {
        self.with_plan(|plan| {
            let Some(shield) = &self.shield else { return visit(plan, None) };
            let s = shield.constants();
            let enforced: Vec<_> = s.enforced.iter().map(|c| c.kind.borrowed()).collect();
            let terminal: Vec<_> = s.terminal.iter().map(|c| c.kind.borrowed()).collect();
            let (applied_step_map, _, drive) = self.observer.applied_parts();
            let shield = ShieldPlan {
                shield: ShieldRef {
                    states: s.states,
                    outputs: s.outputs,
                    commands: s.commands,
                    horizon: s.horizon,
                    a_map: s.a_map,
                    b_map: s.b_map,
                    c_map: s.c_map,
                    w_lower: s.w_lower,
                    w_upper: s.w_upper,
                    v_lower: s.v_lower,
                    v_upper: s.v_upper,
                    backup: s.backup,
                    enforced: &enforced[..],
                    terminal: &terminal[..],
                    invariants: s.invariants,
                },
                applied_step_map,
                drive_lower: drive.lower(),
                drive_upper: drive.upper(),
                command_lower: &self.command_lower,
                command_upper: &self.command_upper,
            };
            visit(plan, Some(&shield))
        })
    }

    /// Calls `visit` with the bank's plan (None without `[faults]`), borrowed from this
    /// export: one [`Plan`] per hypothesis, nominal first.
    pub fn with_bank_plan<R>(&self, visit: impl FnOnce(Option<&BankPlan<'_>>) -> R) -> R {
        let Some(bank) = &self.bank else { return visit(None) };
        let parts: Vec<_> = bank
            .members()
            .iter()
            .map(|m| match m.plan_parts() {
                Ok(parts) => parts,
                // (checked by Export::new, and an observer does not change)
                Err((at, problem)) => unreachable!("{at}: {problem}"),
            })
            .collect();
        let stages: Vec<Vec<StagePlan<'_>>> = parts
            .iter()
            .map(|p| p.stages.iter().map(|&(affine, activation)| StagePlan { affine, activation }).collect())
            .collect();
        let constraints: Vec<ConstraintRef<'_>> = self.constraints.iter().map(|c| c.kind.borrowed()).collect();
        let (n, p, m) = self.dims;
        let members: Vec<Plan<'_>> = parts
            .iter()
            .zip(&stages)
            .map(|(parts, stages)| Plan {
                states: n,
                outputs: p,
                inputs: m,
                x0_lower: parts.x0.lower(),
                x0_upper: parts.x0.upper(),
                u_lower: &self.u_lower,
                u_upper: &self.u_upper,
                v_lower: parts.v.lower(),
                v_upper: parts.v.upper(),
                step_map: parts.step_map,
                output_map: parts.output_map,
                network_reads: parts.network_reads,
                network: stages.as_slice(),
                refine: parts.refine,
                direct_rows: parts.direct_rows,
                constraints: constraints.as_slice(),
            })
            .collect();
        let s = bank.structure();
        let (readmit_after, tolerant_verdicts) = (s.readmit_after, s.tolerant_verdicts);
        let (unit_starts, unit_channels, ignores, trusts) = (s.unit_starts, s.unit_channels, s.ignores, s.trusts);
        let plan = BankPlan {
            members: members.as_slice(),
            readmit_after,
            tolerant_verdicts,
            unit_starts,
            unit_channels,
            ignores,
            trusts,
        };
        visit(Some(&plan))
    }

    /// Whether the plan has a shield (the file has `[shield]`).
    pub fn has_shield(&self) -> bool {
        self.shield.is_some()
    }

    /// Whether the plan is a bank's (the file has `[faults]`).
    pub fn has_bank(&self) -> bool {
        self.bank.is_some()
    }

    /// The plan's memory in bytes on this target as the Rust export writes it: (constants,
    /// state). A bank's constants count the arrays its members share once.
    pub fn memory(&self) -> (usize, usize) {
        let bank = self
            .with_bank_plan(|bank| bank.map(|b| (RustWriter::default().write_bank(b, self, "").1, b.sizes().bytes())));
        bank.unwrap_or_else(|| {
            self.with_shield_plan(|plan, shield| {
                let (mut constants, mut state) = (plan.constant_bytes(), plan.sizes().bytes());
                if let Some(shield) = shield {
                    constants += shield.constant_bytes();
                    state += shield.sizes().map_or(0, |s| s.bytes());
                }
                (constants, state)
            })
        })
    }

    /// The names of the constraints, in the order of the verdicts.
    pub fn constraint_names(&self) -> Vec<&str> {
        self.constraints.iter().map(|c| c.name.as_str()).collect()
    }

    /// The plan as Rust source: `static` arrays, `pub static PLAN`, the buffer sizes and a
    /// `PlanState` struct holding the buffers (`PlanState::new()` is `const`), for a crate
    /// that depends on `boundwatch` (with or without its default features). With `[faults]`:
    /// every member's arrays (those equal in value once), `pub static BANK` (a [`BankPlan`]),
    /// the sizes, the units' names and a `BankPlanState`. `source` names the system file in
    /// the header comment.
    pub fn rust_source(&self, source: &str) -> String {
        let bank = self.with_bank_plan(|bank| bank.map(|b| RustWriter::default().write_bank(b, self, source).0));
        bank.unwrap_or_else(|| {
            self.with_shield_plan(|plan, shield| RustWriter::default().write(plan, shield, self, source))
        })
    }

    /// The bank's units' names (a sensor group's, or its one output's), in the order of a bank
    /// step's faults, suspects and exclusions; empty without `[faults]`.
    pub fn unit_names(&self) -> &[String] {
        &self.unit_names
    }

    /// The outputs' names, in the order of the fault flags.
    pub fn output_names(&self) -> &[String] {
        &self.output_names
    }

    /// The system's name as the file gives it.
    pub fn name(&self) -> &str {
        &self.name
    }
}

/// A Rust f64 literal that reads back to exactly `v` (never NaN in a plan).
fn rust_f64(v: f64) -> String {
    if v == f64::INFINITY {
        "f64::INFINITY".into()
    } else if v == f64::NEG_INFINITY {
        "f64::NEG_INFINITY".into()
    } else if v.is_nan() {
        "f64::NAN".into()
    } else {
        // Debug writes the shortest text that reads back to v, as 0.1 or 1e-300: both are
        // float literals
        format!("{v:?}")
    }
}

/// Rust source for a plan: statics named by their part, then the plan.
#[derive(Default)]
struct RustWriter {
    statics: String,
    /// Bytes of the arrays written.
    bytes: usize,
    /// Put before every static's name (a bank member's `M{i}_`).
    prefix: String,
    /// With `Some`, an array equal in type and value to one written before borrows that one
    /// (a bank's members share their network, boxes and constraints): its text → its name.
    reuse: Option<HashMap<String, String>>,
}

impl RustWriter {
    /// A `static NAME: [T; len] = [...]` of the values (each `element_bytes` on this target),
    /// returning the expression that borrows it (`&[]` for an empty slice).
    fn array(&mut self, name: &str, ty: &str, values: &[String], element_bytes: usize) -> String {
        if values.is_empty() {
            return "&[]".into();
        }
        let key = self.reuse.as_ref().map(|_| format!("{ty}|{}", values.join(",")));
        if let (Some(reuse), Some(key)) = (&self.reuse, &key) {
            if let Some(name) = reuse.get(key) {
                return format!("&{name}");
            }
        }
        let name = format!("{}{name}", self.prefix);
        self.bytes += element_bytes * values.len();
        let _ = writeln!(self.statics, "static {name}: [{ty}; {}] = [", values.len());
        let per_line = if values.iter().any(|v| v.len() > 40) { 1 } else { 6 };
        for chunk in values.chunks(per_line) {
            let _ = writeln!(self.statics, "    {},", chunk.join(", "));
        }
        self.statics.push_str("];\n");
        if let (Some(reuse), Some(key)) = (&mut self.reuse, key) {
            reuse.insert(key, name.clone());
        }
        format!("&{name}")
    }

    fn floats(&mut self, name: &str, values: &[f64]) -> String {
        let text: Vec<String> = values.iter().map(|&v| rust_f64(v)).collect();
        self.array(name, "f64", &text, size_of::<f64>())
    }

    fn indices(&mut self, name: &str, values: &[usize]) -> String {
        let text: Vec<String> = values.iter().map(|v| v.to_string()).collect();
        self.array(name, "usize", &text, size_of::<usize>())
    }

    fn flags(&mut self, name: &str, values: &[bool]) -> String {
        let text: Vec<String> = values.iter().map(|v| v.to_string()).collect();
        self.array(name, "bool", &text, size_of::<bool>())
    }

    /// An `AffineRef { .. }` expression of `map`, its slices as statics `PREFIX_*`.
    fn affine(&mut self, prefix: &str, map: &AffineRef<'_>) -> String {
        let pairs: Vec<String> =
            map.pairs.iter().map(|[a, b]| format!("[{}, {}]", rust_f64(*a), rust_f64(*b))).collect();
        let pairs = self.array(&format!("{prefix}_PAIRS"), "[f64; 2]", &pairs, size_of::<[f64; 2]>());
        let column = |c: &PanelColumn| {
            let w: Vec<String> = c.w.iter().map(|&v| rust_f64(v)).collect();
            let a: Vec<String> = c.abs.iter().map(|&v| rust_f64(v)).collect();
            format!("::boundwatch::interval::PanelColumn {{ w: [{}], abs: [{}] }}", w.join(", "), a.join(", "))
        };
        let panels: Vec<String> = map.panels.iter().map(column).collect();
        let panels = self.array(
            &format!("{prefix}_PANELS"),
            "::boundwatch::interval::PanelColumn",
            &panels,
            size_of::<PanelColumn>(),
        );
        let layout = match map.layout {
            LayoutRef::Rows => "::boundwatch::interval::LayoutRef::Rows".to_string(),
            LayoutRef::Panels => "::boundwatch::interval::LayoutRef::Panels".to_string(),
            LayoutRef::Sparse { starts, index } => format!(
                "::boundwatch::interval::LayoutRef::Sparse {{ starts: {}, index: {} }}",
                self.indices(&format!("{prefix}_STARTS"), starts),
                self.indices(&format!("{prefix}_INDEX"), index)
            ),
            LayoutRef::Select { index, in_order } => format!(
                "::boundwatch::interval::LayoutRef::Select {{ index: {}, in_order: {in_order} }}",
                self.indices(&format!("{prefix}_INDEX"), index)
            ),
        };
        let dense = self.floats(&format!("{prefix}_DENSE"), map.dense);
        let err_row = self.floats(&format!("{prefix}_ERR_ROW"), map.err_row);
        let err = self.floats(&format!("{prefix}_ERR"), map.err);
        let bias = self.floats(&format!("{prefix}_BIAS"), map.bias);
        let bias_err = self.floats(&format!("{prefix}_BIAS_ERR"), map.bias_err);
        let row_const = self.floats(&format!("{prefix}_ROW_CONST"), map.row_const);
        format!(
            "::boundwatch::interval::AffineRef {{\n        rows: {}, cols: {},\n        pairs: {pairs}, panels: {panels},\n        \
             layout: {layout},\n        dense: {dense}, err_row: {err_row}, err_precise: {}, err: {err},\n        \
             bias: {bias}, bias_err: {bias_err}, allow: {}, has_error: {}, has_bias: {},\n        \
             row_const: {row_const}, abs_row_max: {}, const_max: {}, err_sum_max: {},\n    }}",
            map.rows,
            map.cols,
            map.err_precise,
            rust_f64(map.allow),
            map.has_error,
            map.has_bias,
            rust_f64(map.abs_row_max),
            rust_f64(map.const_max),
            rust_f64(map.err_sum_max),
        )
    }

    /// A `ConstraintRef` expression of `c`, a linear row as the static `ROW`.
    fn constraint(&mut self, row: &str, c: &ConstraintRef<'_>) -> String {
        match *c {
            ConstraintRef::State { state, lower, upper } => format!(
                "::boundwatch::monitor::ConstraintRef::State {{ state: {state}, lower: {}, upper: {} }}",
                rust_f64(lower),
                rust_f64(upper)
            ),
            ConstraintRef::Output { output, lower, upper } => format!(
                "::boundwatch::monitor::ConstraintRef::Output {{ output: {output}, lower: {}, upper: {} }}",
                rust_f64(lower),
                rust_f64(upper)
            ),
            ConstraintRef::Linear { c, d } => format!(
                "::boundwatch::monitor::ConstraintRef::Linear {{ c: {}, d: {} }}",
                self.floats(row, c),
                rust_f64(d)
            ),
        }
    }

    /// The `ShieldPlan { .. }` expression of `shield`, its slices as statics `SHIELD_*`.
    fn shield(&mut self, shield: &ShieldPlan<'_>) -> String {
        let s = &shield.shield;
        let a_map = self.affine("SHIELD_A_MAP", &s.a_map);
        let b_map = self.affine("SHIELD_B_MAP", &s.b_map);
        let c_map = match &s.c_map {
            Some(map) => format!("Some({})", self.affine("SHIELD_C_MAP", map)),
            None => "None".to_string(),
        };
        let backup = match s.backup {
            BackupRef::Constant { command, offset_lower, offset_upper } => format!(
                "::boundwatch::shield::BackupRef::Constant {{ command: {}, offset_lower: {}, offset_upper: {} }}",
                self.floats("SHIELD_BACKUP_COMMAND", command),
                self.floats("SHIELD_BACKUP_OFFSET_LOWER", offset_lower),
                self.floats("SHIELD_BACKUP_OFFSET_UPPER", offset_upper)
            ),
            BackupRef::Affine { map, lower, upper } => format!(
                "::boundwatch::shield::BackupRef::Affine {{\n        map: {},\n        lower: {}, upper: {} }}",
                self.affine("SHIELD_BACKUP_MAP", &map),
                self.floats("SHIELD_BACKUP_LOWER", lower),
                self.floats("SHIELD_BACKUP_UPPER", upper)
            ),
        };
        let mut lists = Vec::new();
        for (name, list) in [("SHIELD_ENFORCED", s.enforced), ("SHIELD_TERMINAL", s.terminal)] {
            let items: Vec<String> =
                list.iter().enumerate().map(|(k, c)| self.constraint(&format!("{name}{k}_C"), c)).collect();
            let ty = "::boundwatch::monitor::ConstraintRef<'static>";
            lists.push(self.array(name, ty, &items, size_of::<ConstraintRef<'_>>()));
        }
        let invariants: Vec<String> = s
            .invariants
            .iter()
            .map(|c| {
                format!(
                    "::boundwatch::shield::Invariant {{ state: {}, lower: {}, upper: {} }}",
                    c.state,
                    rust_f64(c.lower),
                    rust_f64(c.upper)
                )
            })
            .collect();
        let invariant_type = "::boundwatch::shield::Invariant";
        let invariants =
            self.array("SHIELD_INVARIANTS", invariant_type, &invariants, size_of::<crate::shield::Invariant>());
        let boxes = [
            self.floats("SHIELD_W_LOWER", s.w_lower),
            self.floats("SHIELD_W_UPPER", s.w_upper),
            self.floats("SHIELD_V_LOWER", s.v_lower),
            self.floats("SHIELD_V_UPPER", s.v_upper),
        ];
        let applied_step_map = self.affine("SHIELD_APPLIED_STEP_MAP", &shield.applied_step_map);
        let drive = [
            self.floats("SHIELD_DRIVE_LOWER", shield.drive_lower),
            self.floats("SHIELD_DRIVE_UPPER", shield.drive_upper),
        ];
        let range = [
            self.floats("SHIELD_COMMAND_LOWER", shield.command_lower),
            self.floats("SHIELD_COMMAND_UPPER", shield.command_upper),
        ];
        format!(
            "::boundwatch::plan::shield::ShieldPlan {{\n    shield: ::boundwatch::shield::ShieldRef {{\n    \
             states: {}, outputs: {}, commands: {}, horizon: {},\n    a_map: {a_map},\n    b_map: {b_map},\n    \
             c_map: {c_map},\n    w_lower: {}, w_upper: {}, v_lower: {}, v_upper: {},\n    backup: {backup},\n    \
             enforced: {}, terminal: {}, invariants: {invariants},\n    }},\n    \
             applied_step_map: {applied_step_map},\n    drive_lower: {}, drive_upper: {},\n    \
             command_lower: {}, command_upper: {},\n}}",
            s.states,
            s.outputs,
            s.commands,
            s.horizon,
            boxes[0],
            boxes[1],
            boxes[2],
            boxes[3],
            lists[0],
            lists[1],
            drive[0],
            drive[1],
            range[0],
            range[1],
        )
    }

    /// The `::boundwatch::plan::Plan { .. }` expression of `plan`, its arrays as statics.
    fn plan_literal(&mut self, plan: &Plan<'_>) -> String {
        let step_map = self.affine("STEP_MAP", &plan.step_map);
        let output_map = self.affine("OUTPUT_MAP", &plan.output_map);
        let mut stages = Vec::new();
        for (k, stage) in plan.network.iter().enumerate() {
            let affine = self.affine(&format!("STAGE{k}"), &stage.affine);
            let activation = match stage.activation {
                Activation::Linear => "Linear".to_string(),
                Activation::Relu => "Relu".to_string(),
                Activation::Tanh => "Tanh".to_string(),
                Activation::Sigmoid => "Sigmoid".to_string(),
                Activation::LeakyRelu { slope } => format!("LeakyRelu {{ slope: {} }}", rust_f64(slope)),
                Activation::Clip { lower, upper } => {
                    format!("Clip {{ lower: {}, upper: {} }}", rust_f64(lower), rust_f64(upper))
                }
            };
            stages.push(format!(
                "::boundwatch::plan::StagePlan {{\n    affine: {affine},\n    activation: ::boundwatch::network::Activation::{activation},\n}}"
            ));
        }
        let stage_type = "::boundwatch::plan::StagePlan<'static>";
        let network = self.array("NETWORK", stage_type, &stages, size_of::<StagePlan<'_>>());
        let rows: Vec<String> = plan
            .direct_rows
            .iter()
            .map(|d| {
                format!(
                    "::boundwatch::observer::kernel::DirectRow {{ row: {}, state: {}, coef: {} }}",
                    d.row,
                    d.state,
                    rust_f64(d.coef)
                )
            })
            .collect();
        let row_type = "::boundwatch::observer::kernel::DirectRow";
        let direct_rows = self.array("DIRECT_ROWS", row_type, &rows, size_of::<DirectRow>());
        let constraints: Vec<String> =
            plan.constraints.iter().enumerate().map(|(k, c)| self.constraint(&format!("CONSTRAINT{k}_C"), c)).collect();
        let constraint_type = "::boundwatch::monitor::ConstraintRef<'static>";
        let constraints = self.array("CONSTRAINTS", constraint_type, &constraints, size_of::<ConstraintRef<'_>>());
        let x0_lower = self.floats("X0_LOWER", plan.x0_lower);
        let x0_upper = self.floats("X0_UPPER", plan.x0_upper);
        let u_lower = self.floats("U_LOWER", plan.u_lower);
        let u_upper = self.floats("U_UPPER", plan.u_upper);
        let v_lower = self.floats("V_LOWER", plan.v_lower);
        let v_upper = self.floats("V_UPPER", plan.v_upper);
        let network_reads = match plan.network_reads {
            super::NetworkRead::Measurement => "::boundwatch::plan::NetworkRead::Measurement".to_string(),
            super::NetworkRead::State { with_noise } => {
                format!("::boundwatch::plan::NetworkRead::State {{ with_noise: {with_noise} }}")
            }
        };
        let (n, p, m) = (plan.states, plan.outputs, plan.inputs);
        format!(
            "::boundwatch::plan::Plan {{\n    \
             states: {n},\n    outputs: {p},\n    inputs: {m},\n    \
             x0_lower: {x0_lower},\n    x0_upper: {x0_upper},\n    u_lower: {u_lower},\n    u_upper: {u_upper},\n    \
             v_lower: {v_lower},\n    v_upper: {v_upper},\n    step_map: {step_map},\n    output_map: {output_map},\n    \
             network_reads: {network_reads},\n    network: {network},\n    refine: {},\n    direct_rows: {direct_rows},\n    constraints: {constraints},\n}}",
            plan.refine,
        )
    }

    fn write(mut self, plan: &Plan<'_>, shield: Option<&ShieldPlan<'_>>, export: &Export, source: &str) -> String {
        let literal = self.plan_literal(plan);
        let sizes = plan.sizes();
        let quoted = |names: &[&str]| names.iter().map(|n| format!("{n:?}")).collect::<Vec<_>>().join(", ");
        let constraint_names = quoted(&export.constraint_names());
        let output_names: Vec<&str> = export.output_names.iter().map(String::as_str).collect();
        let output_names = quoted(&output_names);
        let shield_expr = shield.map(|s| self.shield(s));
        let mut out = String::new();
        let (mut shield_items, mut fields, mut init, mut methods) = Default::default();
        match (shield, &shield_expr) {
            (Some(shield), Some(expr)) => {
                // (a checked shield's sizes do not overflow)
                let ss = shield.sizes().unwrap_or(super::shield::ShieldSizes { work: 0, pairs: 0, tube: 0 });
                let s = &shield.shield;
                let _ = writeln!(
                    out,
                    "// The verified monitor of {source} ({}) with its shield as constants: written by `boundwatch export --format rust`.\n\
                     // Constants: {} bytes; state: {} bytes (PlanState and the State and ShieldState borrowing it), on a 64-bit target;\n\
                     // of the state, the shield's two tubes are 2 × {} steps × (2·{} + 2·{}) doubles = {} bytes.\n\
                     // Every f64 reads back exactly. Use: `let mut s = PlanState::new(); let (mut state, mut shield) = s.states()?;`\n\
                     // then `SHIELD.step(&PLAN, &mut state, &mut shield, y, u, candidate, &mut now, &mut alerts)` once per sample.\n",
                    export.name(),
                    plan.constant_bytes() + shield.constant_bytes(),
                    sizes.bytes() + ss.bytes(),
                    s.horizon,
                    s.states,
                    s.commands,
                    2 * ss.tube * 8,
                );
                shield_items = format!(
                    "\n/// The shield: every constant its decision and the step with the decided command read.\n\
                     pub static SHIELD: ::boundwatch::plan::shield::ShieldPlan<'static> = {expr};\n\n\
                     /// f64 entries of the shield's work buffer (its two tubes: {} each).\npub const SHIELD_WORK: usize = {};\n\
                     /// Pairs of the shield's kernel scratch.\npub const SHIELD_PAIRS: usize = {};\n",
                    ss.tube, ss.work, ss.pairs
                );
                fields =
                    "    shield_work: [f64; SHIELD_WORK],\n    shield_pairs: [[f64; 2]; SHIELD_PAIRS],\n".to_string();
                init = ", shield_work: [0.0; SHIELD_WORK], shield_pairs: [[0.0; 2]; SHIELD_PAIRS]".to_string();
                methods = "\n    /// The plan's and the shield's states at t = 0 in these buffers (checks both once).\n    \
                           #[allow(clippy::type_complexity)]\n    \
                           pub fn states(\n        &mut self,\n    ) -> Result<(::boundwatch::plan::State<'_>, ::boundwatch::plan::shield::ShieldState<'_>), ::boundwatch::plan::PlanError> {\n        \
                           let state = ::boundwatch::plan::State::new(&PLAN, &mut self.work, &mut self.pairs, &mut self.faults)?;\n        \
                           let shield = ::boundwatch::plan::shield::ShieldState::new(&SHIELD, &PLAN, &mut self.shield_work, &mut self.shield_pairs)?;\n        \
                           Ok((state, shield))\n    }\n".to_string();
            }
            _ => {
                let _ = writeln!(
                    out,
                    "// The verified monitor of {source} ({}) as constants: written by `boundwatch export --format rust`.\n\
                     // Constants: {} bytes; state: {} bytes (PlanState and the State borrowing it), on a 64-bit target.\n\
                     // Every f64 reads back exactly. Use: `let mut s = PlanState::new(); let mut state = s.state()?;`\n\
                     // then `PLAN.step(&mut state, y, u, &mut now, &mut alerts)` once per sample.\n",
                    export.name(),
                    plan.constant_bytes(),
                    sizes.bytes()
                );
            }
        }
        let (shield_items, fields, init, methods): (String, String, String, String) =
            (shield_items, fields, init, methods);
        out.push_str(&self.statics);
        let p = plan.outputs;
        let _ = write!(
            out,
            "\n/// The plan: every constant the step reads.\n\
             pub static PLAN: ::boundwatch::plan::Plan<'static> = {literal};\n{shield_items}\n\
             /// f64 entries of the state's work buffer.\npub const WORK: usize = {};\n\
             /// Pairs of the kernel's scratch.\npub const PAIRS: usize = {};\n\
             /// Outputs (fault flags).\npub const OUTPUTS: usize = {p};\n\
             /// Constraints (verdicts and alerts).\npub const CONSTRAINTS_LEN: usize = {};\n\
             /// The constraints' names, in the order of the verdicts.\npub const CONSTRAINT_NAMES: [&str; {}] = [{constraint_names}];\n\
             /// The outputs' names, in the order of the fault flags.\npub const OUTPUT_NAMES: [&str; {p}] = [{output_names}];\n\n\
             /// The buffers of the plan's state, of fixed size (a `static` or a local).\n\
             pub struct PlanState {{\n    work: [f64; WORK],\n    pairs: [[f64; 2]; PAIRS],\n    faults: [bool; OUTPUTS],\n{fields}}}\n\n\
             impl PlanState {{\n    /// Zeroed buffers.\n    pub const fn new() -> PlanState {{\n        \
             PlanState {{ work: [0.0; WORK], pairs: [[0.0; 2]; PAIRS], faults: [false; OUTPUTS]{init} }}\n    }}\n\n    \
             /// The state at t = 0 in these buffers (checks the plan once).\n    \
             pub fn state(&mut self) -> Result<::boundwatch::plan::State<'_>, ::boundwatch::plan::PlanError> {{\n        \
             ::boundwatch::plan::State::new(&PLAN, &mut self.work, &mut self.pairs, &mut self.faults)\n    }}\n{methods}}}\n\n\
             impl Default for PlanState {{\n    fn default() -> PlanState {{\n        PlanState::new()\n    }}\n}}\n",
            sizes.work,
            sizes.pairs,
            plan.constraints.len(),
            plan.constraints.len(),
        );
        out
    }

    /// The statics of a bank plan (its members', arrays equal in value written once) and the
    /// `BankPlan { .. }` expression; returns (the expression, the constants' bytes).
    fn bank_literal(&mut self, bank: &BankPlan<'_>) -> (String, usize) {
        self.reuse = Some(HashMap::new());
        let mut members = Vec::new();
        for (i, member) in bank.members.iter().enumerate() {
            self.prefix = format!("M{i}_");
            members.push(self.plan_literal(member));
        }
        self.prefix.clear();
        let members = self.array("MEMBERS", "::boundwatch::plan::Plan<'static>", &members, size_of::<Plan<'_>>());
        let unit_starts = self.indices("UNIT_STARTS", bank.unit_starts);
        let unit_channels = self.indices("UNIT_CHANNELS", bank.unit_channels);
        let ignores = self.flags("IGNORES", bank.ignores);
        let trusts = self.flags("TRUSTS", bank.trusts);
        let literal = format!(
            "::boundwatch::plan::bank::BankPlan {{\n    members: {members},\n    readmit_after: {},\n    \
             tolerant_verdicts: {},\n    unit_starts: {unit_starts},\n    unit_channels: {unit_channels},\n    \
             ignores: {ignores},\n    trusts: {trusts},\n}}",
            bank.readmit_after, bank.tolerant_verdicts,
        );
        (literal, self.bytes + size_of::<BankPlan<'_>>())
    }

    fn write_bank(mut self, bank: &BankPlan<'_>, export: &Export, source: &str) -> (String, usize) {
        let (literal, constant_bytes) = self.bank_literal(bank);
        let sizes = bank.sizes();
        let quoted = |names: &[&str]| names.iter().map(|n| format!("{n:?}")).collect::<Vec<_>>().join(", ");
        let constraint_names = quoted(&export.constraint_names());
        let output_names: Vec<&str> = export.output_names.iter().map(String::as_str).collect();
        let output_names = quoted(&output_names);
        let unit_names: Vec<&str> = export.unit_names.iter().map(String::as_str).collect();
        let unit_names = quoted(&unit_names);
        let (h, u) = (bank.members.len(), bank.unit_starts.len().saturating_sub(1));
        let (p, k) = (export.dims.1, export.constraints.len());
        let mut out = String::new();
        let _ = writeln!(
            out,
            "// The verified bank of interval observers of {source} ({}) as constants: written by\n\
             // `boundwatch export --format rust`. {h} members: the nominal observer, then one per fault hypothesis\n\
             // (arrays equal in value are written once, named by the first member that has them).\n\
             // Constants: {constant_bytes} bytes; state: {} bytes (BankPlanState and the BankState borrowing it), on a\n\
             // 64-bit target. Every f64 reads back exactly. Use: `let mut s = BankPlanState::new();\n\
             // let mut state = s.state()?;` then `BANK.step(&mut state, y, u, &mut now, &mut alerts)` once per sample.\n",
            export.name(),
            sizes.bytes()
        );
        out.push_str(&self.statics);
        let _ = write!(
            out,
            "\n/// The bank: every constant the step reads.\n\
             pub static BANK: ::boundwatch::plan::bank::BankPlan<'static> = {literal};\n\n\
             /// f64 entries of the state's work buffer.\npub const WORK: usize = {};\n\
             /// Pairs of the kernel's scratch.\npub const PAIRS: usize = {};\n\
             /// Flags of the state.\npub const FLAGS: usize = {};\n\
             /// Counters of the state.\npub const COUNTS: usize = {};\n\
             /// Outputs.\npub const OUTPUTS: usize = {p};\n\
             /// Units (the entries of faults, suspects and exclusions).\npub const UNITS: usize = {u};\n\
             /// Hypotheses (members), the nominal first.\npub const HYPOTHESES: usize = {h};\n\
             /// Constraints (verdicts and alerts).\npub const CONSTRAINTS_LEN: usize = {k};\n\
             /// The constraints' names, in the order of the verdicts.\npub const CONSTRAINT_NAMES: [&str; {k}] = [{constraint_names}];\n\
             /// The outputs' names.\npub const OUTPUT_NAMES: [&str; {p}] = [{output_names}];\n\
             /// The units' names, in the order of faults, suspects and exclusions.\npub const UNIT_NAMES: [&str; {u}] = [{unit_names}];\n\n\
             /// The buffers of the bank's state, of fixed size (a `static` or a local).\n\
             pub struct BankPlanState {{\n    work: [f64; WORK],\n    pairs: [[f64; 2]; PAIRS],\n    flags: [bool; FLAGS],\n    counts: [u32; COUNTS],\n}}\n\n\
             impl BankPlanState {{\n    /// Zeroed buffers.\n    pub const fn new() -> BankPlanState {{\n        \
             BankPlanState {{ work: [0.0; WORK], pairs: [[0.0; 2]; PAIRS], flags: [false; FLAGS], counts: [0; COUNTS] }}\n    }}\n\n    \
             /// The state at t = 0 in these buffers (checks the bank once).\n    \
             pub fn state(&mut self) -> Result<::boundwatch::plan::bank::BankState<'_>, ::boundwatch::plan::PlanError> {{\n        \
             ::boundwatch::plan::bank::BankState::new(&BANK, &mut self.work, &mut self.pairs, &mut self.flags, &mut self.counts)\n    }}\n}}\n\n\
             impl Default for BankPlanState {{\n    fn default() -> BankPlanState {{\n        BankPlanState::new()\n    }}\n}}\n",
            sizes.work, sizes.pairs, sizes.flags, sizes.counts,
        );
        (out, constant_bytes)
    }
}
