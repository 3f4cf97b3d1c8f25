//! The plan as C source (`boundwatch export --format c`; with `[faults]` the bank), and a
//! plan's or a bank's descriptor built in memory over a Rust plan's slices (for hosts and
//! tests). Needs `std`.
//!
//! Every double is written as a hexadecimal floating constant (C99), so the compiled constants
//! are the runtime's bit for bit; every array has its length in its declaration and the
//! descriptor takes the lengths from `sizeof`.

use crate::bank::{bw_bank, bw_bank_state, BW_BANK_ABI};
use crate::desc::*;
use crate::{bw_plan_state, BW_PLAN_MESSAGE_BYTES};
use boundwatch::interval::{AffineRef, LayoutRef};
use boundwatch::monitor::ConstraintRef;
use boundwatch::network::Activation;
use boundwatch::plan::bank::BankPlan;
use boundwatch::plan::export::Export;
use boundwatch::plan::{NetworkRead, Plan};
use std::collections::HashMap;
use std::fmt::Write;
use std::marker::PhantomData;

/// A C double constant equal to `v` (a hexadecimal float; ±HUGE_VAL for infinities).
pub fn c_f64(v: f64) -> String {
    if v.is_nan() {
        return "NAN".into();
    }
    if v.is_infinite() {
        return if v > 0.0 { "HUGE_VAL".into() } else { "-HUGE_VAL".into() };
    }
    let bits = v.to_bits();
    let sign = if bits >> 63 == 1 { "-" } else { "" };
    let exponent = ((bits >> 52) & 0x7ff) as i64;
    let mantissa = bits & ((1u64 << 52) - 1);
    match (exponent, mantissa) {
        (0, 0) => format!("{sign}0x0p+0"),
        (0, m) => format!("{sign}0x0.{m:013x}p-1022"),
        (e, m) => format!("{sign}0x1.{m:013x}p{:+}", e - 1023),
    }
}

/// C string literals of `texts`, separated by commas (an array's initialiser).
fn c_strings<'t>(texts: impl IntoIterator<Item = &'t str>) -> String {
    texts.into_iter().map(c_string).collect::<Vec<_>>().join(", ")
}

/// The texts a written plan quotes: the system file and its name inside comments (with no
/// comment terminator), the constraints' and the outputs' names as initialisers.
struct Texts {
    source: String,
    name: String,
    constraint_names: String,
    output_names: String,
}

impl Texts {
    fn new(export: &Export, source: &str) -> Texts {
        Texts {
            source: source.replace("*/", "* /"),
            name: export.name().replace("*/", "* /"),
            constraint_names: c_strings(export.constraint_names().iter().copied()),
            output_names: c_strings(export.output_names().iter().map(String::as_str)),
        }
    }
}

/// A C string literal of `text` (printable ASCII as is, every other byte in octal).
fn c_string(text: &str) -> String {
    let mut out = String::from("\"");
    for &b in text.as_bytes() {
        match b {
            b'"' | b'\\' => {
                out.push('\\');
                out.push(b as char);
            }
            0x20..=0x7e => out.push(b as char),
            _ => {
                let _ = write!(out, "\\{b:03o}");
            }
        }
    }
    out.push('"');
    out
}

/// The C files of an exported plan and its memory.
#[derive(Debug, Clone, PartialEq)]
pub struct CSource {
    /// boundwatch_plan.h: the sizes, the plan's declaration, the buffers' struct.
    pub header: String,
    /// boundwatch_plan.c: the constants.
    pub source: String,
    /// Bytes of the constants: every array and descriptor (the names' text excluded).
    pub constant_bytes: usize,
    /// Bytes of `boundwatch_plan_buffers` (the state and its buffers).
    pub state_bytes: usize,
}

/// The bytes of `boundwatch_plan_buffers` with these buffer sizes on this target: the state,
/// the doubles, the pairs and the flags, padded to the doubles' alignment.
pub fn buffers_bytes(work: usize, pairs: usize, flags: usize) -> usize {
    let bytes = size_of::<bw_plan_state>() + 8 * work + 16 * pairs + flags;
    bytes.div_ceil(align_of::<bw_plan_state>()) * align_of::<bw_plan_state>()
}

/// C source for a plan: file-local arrays named by their part, then the descriptor.
#[derive(Default)]
struct CWriter {
    arrays: String,
    bytes: usize,
    /// Put before every array's name (a bank member's `m{i}_`).
    prefix: String,
    /// With `Some`, an array equal in type and value to one written before is that one (a
    /// bank's members share their network, boxes and constraints): its text → its name.
    reuse: Option<HashMap<String, String>>,
}

impl CWriter {
    /// A `static const TYPE NAME[len] = {...};`, returning the descriptor's `pointer, length`
    /// (`NULL, 0` for an empty array); `per` values make one element (a pair: 2).
    fn array(&mut self, name: &str, ty: &str, values: &[String], per: usize, element_bytes: usize) -> String {
        if values.is_empty() {
            return "NULL, 0".into();
        }
        let key = self.reuse.as_ref().map(|_| format!("{ty}|{per}|{}", values.join(",")));
        let name = match (&self.reuse, &key) {
            (Some(reuse), Some(key)) if reuse.contains_key(key) => reuse[key].clone(),
            _ => {
                let name = format!("{}{name}", self.prefix);
                self.write_array(&name, ty, values, per, element_bytes);
                if let (Some(reuse), Some(key)) = (&mut self.reuse, key) {
                    reuse.insert(key, name.clone());
                }
                name
            }
        };
        if per == 1 {
            format!("{name}, BW_COUNT({name})")
        } else {
            format!("{name}, BW_COUNT({name}) / {per}")
        }
    }

    /// The array's definition (see [`CWriter::array`]).
    fn write_array(&mut self, name: &str, ty: &str, values: &[String], per: usize, element_bytes: usize) {
        let elements = values.len() / per;
        self.bytes += elements * element_bytes;
        let dims = if per == 1 { format!("[{elements}]") } else { format!("[{}]", values.len()) };
        let _ = writeln!(self.arrays, "static const {ty} {name}{dims} = {{");
        let per_line = if values.iter().any(|v| v.len() > 40) { 1 } else { 4 };
        for chunk in values.chunks(per_line) {
            let _ = writeln!(self.arrays, "    {},", chunk.join(", "));
        }
        self.arrays.push_str("};\n");
    }

    fn floats(&mut self, name: &str, values: &[f64]) -> String {
        let text: Vec<String> = values.iter().map(|&v| c_f64(v)).collect();
        self.array(name, "double", &text, 1, 8)
    }

    fn sizes(&mut self, name: &str, values: &[usize]) -> String {
        let text: Vec<String> = values.iter().map(|v| v.to_string()).collect();
        self.array(name, "size_t", &text, 1, size_of::<usize>())
    }

    /// A `bw_plan_affine` initialiser of `map`, its arrays named `PREFIX_*`.
    fn affine(&mut self, prefix: &str, map: &AffineRef<'_>) -> String {
        let pairs: Vec<String> = map.pairs.iter().flat_map(|[a, b]| [c_f64(*a), c_f64(*b)]).collect();
        let pairs = self.array(&format!("{prefix}_pairs"), "double", &pairs, 2, 16);
        let panels: Vec<String> = map
            .panels
            .iter()
            .map(|c| {
                let w: Vec<String> = c.w.iter().map(|&v| c_f64(v)).collect();
                let a: Vec<String> = c.abs.iter().map(|&v| c_f64(v)).collect();
                format!("{{ {{ {} }}, {{ {} }} }}", w.join(", "), a.join(", "))
            })
            .collect();
        let panels = self.array(
            &format!("{prefix}_panels"),
            "bw_plan_panel_column",
            &panels,
            1,
            size_of::<bw_plan_panel_column>(),
        );
        let (layout, in_order, starts, index) = match map.layout {
            LayoutRef::Rows => ("BW_PLAN_LAYOUT_ROWS", false, "NULL, 0".to_string(), "NULL, 0".to_string()),
            LayoutRef::Panels => ("BW_PLAN_LAYOUT_PANELS", false, "NULL, 0".to_string(), "NULL, 0".to_string()),
            LayoutRef::Sparse { starts, index } => (
                "BW_PLAN_LAYOUT_SPARSE",
                false,
                self.sizes(&format!("{prefix}_starts"), starts),
                self.sizes(&format!("{prefix}_index"), index),
            ),
            LayoutRef::Select { index, in_order } => (
                "BW_PLAN_LAYOUT_SELECT",
                in_order,
                "NULL, 0".to_string(),
                self.sizes(&format!("{prefix}_index"), index),
            ),
        };
        let dense = self.floats(&format!("{prefix}_dense"), map.dense);
        let err_row = self.floats(&format!("{prefix}_err_row"), map.err_row);
        let err = self.floats(&format!("{prefix}_err"), map.err);
        let bias = self.floats(&format!("{prefix}_bias"), map.bias);
        let bias_err = self.floats(&format!("{prefix}_bias_err"), map.bias_err);
        let row_const = self.floats(&format!("{prefix}_row_const"), map.row_const);
        let flag = |b: bool| u8::from(b);
        format!(
            "{{\n        {rows}, {cols},\n        {pairs},\n        {panels},\n        {layout}, {},\n        {starts},\n        \
             {index},\n        {dense},\n        {err_row}, {},\n        {err},\n        {bias},\n        {bias_err},\n        \
             {}, {}, {},\n        {row_const},\n        {}, {}, {},\n    }}",
            flag(in_order),
            flag(map.err_precise),
            c_f64(map.allow),
            flag(map.has_error),
            flag(map.has_bias),
            c_f64(map.abs_row_max),
            c_f64(map.const_max),
            c_f64(map.err_sum_max),
            rows = map.rows,
            cols = map.cols,
        )
    }

    /// A `bw_plan` initialiser of `plan`, its arrays written before it.
    fn plan_initializer(&mut self, plan: &Plan<'_>) -> String {
        let step_map = self.affine("step_map", &plan.step_map);
        let output_map = self.affine("output_map", &plan.output_map);
        let mut stages = Vec::new();
        for (k, stage) in plan.network.iter().enumerate() {
            let affine = self.affine(&format!("stage{k}"), &stage.affine);
            let (code, a, b) = match stage.activation {
                Activation::Linear => ("BW_PLAN_LINEAR", 0.0, 0.0),
                Activation::Relu => ("BW_PLAN_RELU", 0.0, 0.0),
                Activation::Tanh => ("BW_PLAN_TANH", 0.0, 0.0),
                Activation::Sigmoid => ("BW_PLAN_SIGMOID", 0.0, 0.0),
                Activation::LeakyRelu { slope } => ("BW_PLAN_LEAKY_RELU", slope, 0.0),
                Activation::Clip { lower, upper } => ("BW_PLAN_CLIP", lower, upper),
            };
            stages.push(format!("{{\n    {affine},\n    {code}, {}, {},\n}}", c_f64(a), c_f64(b)));
        }
        let network = self.array("network", "bw_plan_stage", &stages, 1, size_of::<bw_plan_stage>());
        let rows: Vec<String> =
            plan.direct_rows.iter().map(|d| format!("{{ {}, {}, {} }}", d.row, d.state, c_f64(d.coef))).collect();
        let direct_rows = self.array("direct_rows", "bw_plan_direct_row", &rows, 1, size_of::<bw_plan_direct_row>());
        let mut constraints = Vec::new();
        for (k, c) in plan.constraints.iter().enumerate() {
            constraints.push(match *c {
                ConstraintRef::State { state, lower, upper } => format!(
                    "{{ BW_PLAN_CONSTRAINT_STATE, {state}, {}, {}, NULL, 0, 0x0p+0 }}",
                    c_f64(lower),
                    c_f64(upper)
                ),
                ConstraintRef::Output { output, lower, upper } => format!(
                    "{{ BW_PLAN_CONSTRAINT_OUTPUT, {output}, {}, {}, NULL, 0, 0x0p+0 }}",
                    c_f64(lower),
                    c_f64(upper)
                ),
                ConstraintRef::Linear { c, d } => format!(
                    "{{ BW_PLAN_CONSTRAINT_LINEAR, 0, 0x0p+0, 0x0p+0, {}, {} }}",
                    self.floats(&format!("constraint{k}_c"), c),
                    c_f64(d)
                ),
            });
        }
        let constraints =
            self.array("constraints", "bw_plan_constraint", &constraints, 1, size_of::<bw_plan_constraint>());
        let x0_lower = self.floats("x0_lower", plan.x0_lower);
        let x0_upper = self.floats("x0_upper", plan.x0_upper);
        let u_lower = self.floats("u_lower", plan.u_lower);
        let u_upper = self.floats("u_upper", plan.u_upper);
        let v_lower = self.floats("v_lower", plan.v_lower);
        let v_upper = self.floats("v_upper", plan.v_upper);
        let network_reads = match plan.network_reads {
            NetworkRead::Measurement => "BW_PLAN_READS_MEASUREMENT",
            NetworkRead::State { with_noise: false } => "BW_PLAN_READS_STATE",
            NetworkRead::State { with_noise: true } => "BW_PLAN_READS_STATE_WITH_NOISE",
        };
        let (n, p, m) = (plan.states, plan.outputs, plan.inputs);
        format!(
            "{{\n    BW_PLAN_ABI,\n    {n}, {p}, {m},\n    {x0_lower},\n    {x0_upper},\n    \
             {u_lower},\n    {u_upper},\n    {v_lower},\n    {v_upper},\n    {step_map},\n    {output_map},\n    \
             {network_reads},\n    {network},\n    {},\n    {direct_rows},\n    {constraints},\n}}",
            u8::from(plan.refine),
        )
    }

    fn write(mut self, plan: &Plan<'_>, export: &Export, source: &str) -> CSource {
        let init = self.plan_initializer(plan);
        let constant_bytes = self.bytes + size_of::<bw_plan>();
        let sizes = plan.sizes();
        let state_bytes = buffers_bytes(sizes.work, sizes.pairs, sizes.flags);
        let (n, p, m, k) = (plan.states, plan.outputs, plan.inputs, plan.constraints.len());
        let Texts { source, name, constraint_names, output_names } = Texts::new(export, source);

        let mut h = String::new();
        let _ = write!(
            h,
            "/* The verified monitor of {source} ({name}) as constants: written by `boundwatch export --format c`.\n \
             * Constants: {constant_bytes} bytes; state: {state_bytes} bytes (boundwatch_plan_buffers), on a 64-bit target.\n \
             * Link with boundwatch_plan.c and libboundwatch_plan_c.a (include/bw_plan.h). Use:\n \
             *   static boundwatch_plan_buffers b;  boundwatch_plan_start(&b);\n \
             * then bw_plan_step(&boundwatch_plan, &b.state, y, BOUNDWATCH_PLAN_OUTPUTS, u or NULL,\n \
             * BOUNDWATCH_PLAN_INPUTS, verdicts, alerts, BOUNDWATCH_PLAN_CONSTRAINTS, &record) once per sample. */\n\
             #ifndef BOUNDWATCH_PLAN_EXPORT_H\n#define BOUNDWATCH_PLAN_EXPORT_H\n\n#include \"bw_plan.h\"\n\n\
             /* the dimensions and the state's buffer sizes */\n\
             #define BOUNDWATCH_PLAN_STATES {n}\n#define BOUNDWATCH_PLAN_OUTPUTS {p}\n#define BOUNDWATCH_PLAN_INPUTS {m}\n\
             #define BOUNDWATCH_PLAN_CONSTRAINTS {k}\n#define BOUNDWATCH_PLAN_WORK {}\n#define BOUNDWATCH_PLAN_PAIRS {}\n\
             /* the memory: the constants (names excluded) and sizeof(boundwatch_plan_buffers), on a 64-bit target */\n\
             #define BOUNDWATCH_PLAN_CONSTANT_BYTES {constant_bytes}\n#define BOUNDWATCH_PLAN_STATE_BYTES {state_bytes}\n\n\
             #ifdef __cplusplus\nextern \"C\" {{\n#endif\n\n\
             /* the plan (every constant the step reads) */\nextern const bw_plan boundwatch_plan;\n\
             /* the constraints' names, in the order of the verdicts; the outputs', in the order of the faults */\n\
             extern const char *const boundwatch_plan_constraint_names[BOUNDWATCH_PLAN_CONSTRAINTS];\n\
             extern const char *const boundwatch_plan_output_names[BOUNDWATCH_PLAN_OUTPUTS];\n\n\
             /* a state and its buffers, of fixed size (a static or a local) */\n\
             typedef struct boundwatch_plan_buffers {{\n    bw_plan_state state;\n    double work[BOUNDWATCH_PLAN_WORK];\n    \
             double pairs[BOUNDWATCH_PLAN_PAIRS][2];\n    bool faults[BOUNDWATCH_PLAN_OUTPUTS];\n}} boundwatch_plan_buffers;\n\n\
             /* the state at t = 0 in `b` (checks the plan once) */\n\
             static inline bw_plan_status boundwatch_plan_start(boundwatch_plan_buffers *b) {{\n    \
             return bw_plan_init(&boundwatch_plan, &b->state, b->work, BOUNDWATCH_PLAN_WORK, &b->pairs[0][0],\n                        \
             BOUNDWATCH_PLAN_PAIRS, b->faults, BOUNDWATCH_PLAN_OUTPUTS);\n}}\n\n\
             #ifdef __cplusplus\n}}\nstatic_assert(sizeof(boundwatch_plan_buffers) == BOUNDWATCH_PLAN_STATE_BYTES || sizeof(void *) != 8,\n              \
             \"the state's size\");\n#else\n_Static_assert(sizeof(boundwatch_plan_buffers) == BOUNDWATCH_PLAN_STATE_BYTES || sizeof(void *) != 8,\n               \
             \"the state's size\");\n#endif\n\n#endif\n",
            sizes.work,
            sizes.pairs,
        );
        debug_assert_eq!(BW_PLAN_MESSAGE_BYTES, 128);

        let mut c = String::new();
        let _ = write!(
            c,
            "/* The verified monitor of {source} ({name}): its constants, written by `boundwatch export --format c`.\n \
             * Every double is a hexadecimal constant, the runtime's bit for bit. */\n\
             #include <math.h>\n#include <stddef.h>\n\n#include \"boundwatch_plan.h\"\n\n\
             #define BW_COUNT(a) (sizeof(a) / sizeof((a)[0]))\n\n{}\n\
             const bw_plan boundwatch_plan = {init};\n\n\
             const char *const boundwatch_plan_constraint_names[BOUNDWATCH_PLAN_CONSTRAINTS] = {{ {constraint_names} }};\n\
             const char *const boundwatch_plan_output_names[BOUNDWATCH_PLAN_OUTPUTS] = {{ {output_names} }};\n",
            self.arrays,
        );
        CSource { header: h, source: c, constant_bytes, state_bytes }
    }

    fn write_bank(mut self, bank: &BankPlan<'_>, export: &Export, source: &str) -> CSource {
        self.reuse = Some(HashMap::new());
        let mut members = Vec::new();
        for (i, member) in bank.members.iter().enumerate() {
            self.prefix = format!("m{i}_");
            members.push(self.plan_initializer(member));
        }
        self.prefix.clear();
        let members = self.array("members", "bw_plan", &members, 1, size_of::<bw_plan>());
        let unit_starts = self.sizes("unit_starts", bank.unit_starts);
        let unit_channels = self.sizes("unit_channels", bank.unit_channels);
        let flags = |v: &[bool]| v.iter().map(|&b| u8::from(b).to_string()).collect::<Vec<_>>();
        let ignores = self.array("ignores", "uint8_t", &flags(bank.ignores), 1, 1);
        let trusts = self.array("trusts", "uint8_t", &flags(bank.trusts), 1, 1);
        let constant_bytes = self.bytes + size_of::<bw_bank>();
        let sizes = bank.sizes();
        let state_bytes = bank_buffers_bytes(sizes.work, sizes.pairs, sizes.flags, sizes.counts);
        let first = &bank.members[0];
        let (n, p, m, k) = (first.states, first.outputs, first.inputs, first.constraints.len());
        let (h, units) = (bank.members.len(), bank.unit_count());
        let Texts { source, name, constraint_names, output_names } = Texts::new(export, source);
        let unit_names = c_strings(export.unit_names().iter().map(String::as_str));

        let mut hd = String::new();
        let _ = write!(
            hd,
            "/* The verified bank of interval observers of {source} ({name}) as constants: written by\n \
             * `boundwatch export --format c`. {h} members: the nominal observer, then one per fault hypothesis\n \
             * (arrays equal in value are written once, named by the first member that has them).\n \
             * Constants: {constant_bytes} bytes; state: {state_bytes} bytes (boundwatch_bank_buffers), on a 64-bit target.\n \
             * Link with boundwatch_plan.c and libboundwatch_plan_c.a (include/bw_plan.h). Use:\n \
             *   static boundwatch_bank_buffers b;  boundwatch_bank_start(&b);\n \
             * then bw_bank_step(&boundwatch_bank, &b.state, y, BOUNDWATCH_BANK_OUTPUTS, u or NULL,\n \
             * BOUNDWATCH_BANK_INPUTS, verdicts, alerts, BOUNDWATCH_BANK_CONSTRAINTS, &record) once per sample. */\n\
             #ifndef BOUNDWATCH_BANK_EXPORT_H\n#define BOUNDWATCH_BANK_EXPORT_H\n\n#include \"bw_plan.h\"\n\n\
             /* the dimensions and the state's buffer sizes */\n\
             #define BOUNDWATCH_BANK_STATES {n}\n#define BOUNDWATCH_BANK_OUTPUTS {p}\n#define BOUNDWATCH_BANK_INPUTS {m}\n\
             #define BOUNDWATCH_BANK_CONSTRAINTS {k}\n#define BOUNDWATCH_BANK_UNITS {units}\n#define BOUNDWATCH_BANK_HYPOTHESES {h}\n\
             #define BOUNDWATCH_BANK_WORK {}\n#define BOUNDWATCH_BANK_PAIRS {}\n#define BOUNDWATCH_BANK_FLAGS {}\n#define BOUNDWATCH_BANK_COUNTS {}\n\
             /* the memory: the constants (names excluded) and sizeof(boundwatch_bank_buffers), on a 64-bit target */\n\
             #define BOUNDWATCH_BANK_CONSTANT_BYTES {constant_bytes}\n#define BOUNDWATCH_BANK_STATE_BYTES {state_bytes}\n\n\
             #ifdef __cplusplus\nextern \"C\" {{\n#endif\n\n\
             /* the bank (every constant the step reads) */\nextern const bw_bank boundwatch_bank;\n\
             /* the constraints' names, in the order of the verdicts; the outputs'; the units', in the order of\n   \
             the record's faults, suspects and exclusions */\n\
             extern const char *const boundwatch_bank_constraint_names[BOUNDWATCH_BANK_CONSTRAINTS];\n\
             extern const char *const boundwatch_bank_output_names[BOUNDWATCH_BANK_OUTPUTS];\n\
             extern const char *const boundwatch_bank_unit_names[BOUNDWATCH_BANK_UNITS];\n\n\
             /* a state and its buffers, of fixed size (a static or a local) */\n\
             typedef struct boundwatch_bank_buffers {{\n    bw_bank_state state;\n    double work[BOUNDWATCH_BANK_WORK];\n    \
             double pairs[BOUNDWATCH_BANK_PAIRS][2];\n    bool flags[BOUNDWATCH_BANK_FLAGS];\n    \
             uint32_t counts[BOUNDWATCH_BANK_COUNTS];\n}} boundwatch_bank_buffers;\n\n\
             /* the state at t = 0 in `b` (checks the bank once) */\n\
             static inline bw_plan_status boundwatch_bank_start(boundwatch_bank_buffers *b) {{\n    \
             return bw_bank_init(&boundwatch_bank, &b->state, b->work, BOUNDWATCH_BANK_WORK, &b->pairs[0][0],\n                        \
             BOUNDWATCH_BANK_PAIRS, b->flags, BOUNDWATCH_BANK_FLAGS, b->counts, BOUNDWATCH_BANK_COUNTS);\n}}\n\n\
             #ifdef __cplusplus\n}}\nstatic_assert(sizeof(boundwatch_bank_buffers) == BOUNDWATCH_BANK_STATE_BYTES || sizeof(void *) != 8,\n              \
             \"the state's size\");\n#else\n_Static_assert(sizeof(boundwatch_bank_buffers) == BOUNDWATCH_BANK_STATE_BYTES || sizeof(void *) != 8,\n               \
             \"the state's size\");\n#endif\n\n#endif\n",
            sizes.work,
            sizes.pairs,
            sizes.flags,
            sizes.counts,
        );

        let mut c = String::new();
        let _ = write!(
            c,
            "/* The verified bank of interval observers of {source} ({name}): its constants, written by\n \
             * `boundwatch export --format c`. Every double is a hexadecimal constant, the runtime's bit for bit. */\n\
             #include <math.h>\n#include <stddef.h>\n#include <stdint.h>\n\n#include \"boundwatch_plan.h\"\n\n\
             #define BW_COUNT(a) (sizeof(a) / sizeof((a)[0]))\n\n{}\n\
             const bw_bank boundwatch_bank = {{\n    BW_BANK_ABI,\n    {members},\n    {}, {},\n    {unit_starts},\n    \
             {unit_channels},\n    {ignores},\n    {trusts},\n}};\n\n\
             const char *const boundwatch_bank_constraint_names[BOUNDWATCH_BANK_CONSTRAINTS] = {{ {constraint_names} }};\n\
             const char *const boundwatch_bank_output_names[BOUNDWATCH_BANK_OUTPUTS] = {{ {output_names} }};\n\
             const char *const boundwatch_bank_unit_names[BOUNDWATCH_BANK_UNITS] = {{ {unit_names} }};\n",
            self.arrays,
            bank.readmit_after,
            u8::from(bank.tolerant_verdicts),
        );
        CSource { header: hd, source: c, constant_bytes, state_bytes }
    }
}

/// The bytes of `boundwatch_bank_buffers` with these buffer sizes on this target: the state,
/// the doubles, the pairs, the flags and the counters, each at its alignment.
pub fn bank_buffers_bytes(work: usize, pairs: usize, flags: usize, counts: usize) -> usize {
    let bytes = size_of::<bw_bank_state>() + 8 * work + 16 * pairs + flags;
    let bytes = bytes.div_ceil(align_of::<u32>()) * align_of::<u32>() + 4 * counts;
    bytes.div_ceil(align_of::<bw_bank_state>()) * align_of::<bw_bank_state>()
}

/// The plan of `export` as C source (with `[faults]`: the bank, `boundwatch_bank`); `source`
/// names the system file in the comments.
pub fn c_source(export: &Export, source: &str) -> CSource {
    let bank = export.with_bank_plan(|bank| bank.map(|b| CWriter::default().write_bank(b, export, source)));
    bank.unwrap_or_else(|| export.with_plan(|plan| CWriter::default().write(plan, export, source)))
}

/// A bank's descriptor over a Rust bank plan's slices, with the members' descriptors it points
/// to (on the heap, so the descriptor stays valid when this value moves).
#[derive(Debug)]
pub struct BankDescriptor<'a> {
    bank: bw_bank,
    _members: Vec<Descriptor<'a>>,
    _plans: Vec<bw_plan>,
}

impl<'a> BankDescriptor<'a> {
    /// The descriptor of `bank`, pointing to its slices.
    pub fn new(bank: &BankPlan<'a>) -> BankDescriptor<'a> {
        let members: Vec<Descriptor<'a>> = bank.members.iter().map(Descriptor::new).collect();
        let plans: Vec<bw_plan> = members.iter().map(|d| *d.plan()).collect();
        let desc = bw_bank {
            abi: BW_BANK_ABI,
            members: plans.as_ptr(),
            members_len: plans.len(),
            readmit_after: bank.readmit_after,
            tolerant_verdicts: u8::from(bank.tolerant_verdicts),
            unit_starts: bank.unit_starts.as_ptr(),
            unit_starts_len: bank.unit_starts.len(),
            unit_channels: bank.unit_channels.as_ptr(),
            unit_channels_len: bank.unit_channels.len(),
            // a bool is one byte, 0 or 1
            ignores: bank.ignores.as_ptr().cast(),
            ignores_len: bank.ignores.len(),
            trusts: bank.trusts.as_ptr().cast(),
            trusts_len: bank.trusts.len(),
        };
        BankDescriptor { bank: desc, _members: members, _plans: plans }
    }

    /// The descriptor (valid while `self` lives).
    pub fn bank(&self) -> &bw_bank {
        &self.bank
    }
}

/// A plan's descriptor over a Rust plan's slices, with the stage and constraint descriptors it
/// points to (on the heap, so the descriptor stays valid when this value moves).
#[derive(Debug)]
pub struct Descriptor<'a> {
    plan: bw_plan,
    _stages: Vec<bw_plan_stage>,
    _constraints: Vec<bw_plan_constraint>,
    _borrow: PhantomData<&'a [f64]>,
}

fn affine_desc(map: &AffineRef<'_>) -> bw_plan_affine {
    let (layout, in_order, starts, index): (u32, bool, &[usize], &[usize]) = match map.layout {
        LayoutRef::Rows => (BW_PLAN_LAYOUT_ROWS, false, &[], &[]),
        LayoutRef::Panels => (BW_PLAN_LAYOUT_PANELS, false, &[], &[]),
        LayoutRef::Sparse { starts, index } => (BW_PLAN_LAYOUT_SPARSE, false, starts, index),
        LayoutRef::Select { index, in_order } => (BW_PLAN_LAYOUT_SELECT, in_order, &[], index),
    };
    bw_plan_affine {
        rows: map.rows,
        cols: map.cols,
        pairs: map.pairs.as_ptr().cast(),
        pairs_len: map.pairs.len(),
        panels: map.panels.as_ptr().cast(),
        panels_len: map.panels.len(),
        layout,
        in_order: u8::from(in_order),
        starts: starts.as_ptr(),
        starts_len: starts.len(),
        index: index.as_ptr(),
        index_len: index.len(),
        dense: map.dense.as_ptr(),
        dense_len: map.dense.len(),
        err_row: map.err_row.as_ptr(),
        err_row_len: map.err_row.len(),
        err_precise: u8::from(map.err_precise),
        err: map.err.as_ptr(),
        err_len: map.err.len(),
        bias: map.bias.as_ptr(),
        bias_len: map.bias.len(),
        bias_err: map.bias_err.as_ptr(),
        bias_err_len: map.bias_err.len(),
        allow: map.allow,
        has_error: u8::from(map.has_error),
        has_bias: u8::from(map.has_bias),
        row_const: map.row_const.as_ptr(),
        row_const_len: map.row_const.len(),
        abs_row_max: map.abs_row_max,
        const_max: map.const_max,
        err_sum_max: map.err_sum_max,
    }
}

impl<'a> Descriptor<'a> {
    /// The descriptor of `plan`, pointing to its slices.
    pub fn new(plan: &Plan<'a>) -> Descriptor<'a> {
        let stages: Vec<bw_plan_stage> = plan
            .network
            .iter()
            .map(|s| {
                let (activation, a, b) = match s.activation {
                    Activation::Linear => (BW_PLAN_LINEAR, 0.0, 0.0),
                    Activation::Relu => (BW_PLAN_RELU, 0.0, 0.0),
                    Activation::Tanh => (BW_PLAN_TANH, 0.0, 0.0),
                    Activation::Sigmoid => (BW_PLAN_SIGMOID, 0.0, 0.0),
                    Activation::LeakyRelu { slope } => (BW_PLAN_LEAKY_RELU, slope, 0.0),
                    Activation::Clip { lower, upper } => (BW_PLAN_CLIP, lower, upper),
                };
                bw_plan_stage { affine: affine_desc(&s.affine), activation, activation_a: a, activation_b: b }
            })
            .collect();
        let constraints: Vec<bw_plan_constraint> = plan
            .constraints
            .iter()
            .map(|c| {
                let empty = bw_plan_constraint {
                    kind: 0,
                    index: 0,
                    lower: 0.0,
                    upper: 0.0,
                    c: core::ptr::null(),
                    c_len: 0,
                    d: 0.0,
                };
                match *c {
                    ConstraintRef::State { state, lower, upper } => {
                        bw_plan_constraint { kind: BW_PLAN_CONSTRAINT_STATE, index: state, lower, upper, ..empty }
                    }
                    ConstraintRef::Output { output, lower, upper } => {
                        bw_plan_constraint { kind: BW_PLAN_CONSTRAINT_OUTPUT, index: output, lower, upper, ..empty }
                    }
                    ConstraintRef::Linear { c, d } => bw_plan_constraint {
                        kind: BW_PLAN_CONSTRAINT_LINEAR,
                        c: c.as_ptr(),
                        c_len: c.len(),
                        d,
                        ..empty
                    },
                }
            })
            .collect();
        let network_reads = match plan.network_reads {
            NetworkRead::Measurement => BW_PLAN_READS_MEASUREMENT,
            NetworkRead::State { with_noise: false } => BW_PLAN_READS_STATE,
            NetworkRead::State { with_noise: true } => BW_PLAN_READS_STATE_WITH_NOISE,
        };
        let slice = |v: &[f64]| (v.as_ptr(), v.len());
        let ((x0l, x0ll), (x0u, x0ul)) = (slice(plan.x0_lower), slice(plan.x0_upper));
        let ((ul, ull), (uu, uul)) = (slice(plan.u_lower), slice(plan.u_upper));
        let ((vl, vll), (vu, vul)) = (slice(plan.v_lower), slice(plan.v_upper));
        let desc = bw_plan {
            abi: BW_PLAN_ABI,
            states: plan.states,
            outputs: plan.outputs,
            inputs: plan.inputs,
            x0_lower: x0l,
            x0_lower_len: x0ll,
            x0_upper: x0u,
            x0_upper_len: x0ul,
            u_lower: ul,
            u_lower_len: ull,
            u_upper: uu,
            u_upper_len: uul,
            v_lower: vl,
            v_lower_len: vll,
            v_upper: vu,
            v_upper_len: vul,
            step_map: affine_desc(&plan.step_map),
            output_map: affine_desc(&plan.output_map),
            network_reads,
            network: stages.as_ptr(),
            network_len: stages.len(),
            refine: u8::from(plan.refine),
            direct_rows: plan.direct_rows.as_ptr().cast(),
            direct_rows_len: plan.direct_rows.len(),
            constraints: constraints.as_ptr(),
            constraints_len: constraints.len(),
        };
        Descriptor { plan: desc, _stages: stages, _constraints: constraints, _borrow: PhantomData }
    }

    /// The descriptor (valid while `self` lives).
    pub fn plan(&self) -> &bw_plan {
        &self.plan
    }
}
