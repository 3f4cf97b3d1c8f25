//! ONNX import of feed-forward networks.
//!
//! The few protobuf messages needed are declared here with `prost` from the ONNX schema's
//! field numbers. The graph must be a chain from its one real input (the graph input that is
//! not an initializer) to its output through: Gemm (transA, transB, alpha, beta), MatMul,
//! Add/Sub/Mul/Div by constants, Relu, Tanh, Sigmoid, LeakyRelu, Clip (attribute or input
//! form), Flatten/Reshape/Identity/Squeeze/Unsqueeze/Dropout, Constant, and Conv whose
//! kernel covers the whole input (a dense layer, as MATLAB exports it). Anything else is an
//! error naming the operator and the node. Weights are read as f32 or f64 (typed or raw
//! fields) and converted to f64 exactly.

use crate::check::{InputError, Result};
use crate::network::{Activation, Layer, Network};
use prost::Message;
use std::collections::HashMap;

#[derive(Clone, PartialEq, Message)]
struct ModelProto {
    #[prost(message, optional, tag = "7")]
    graph: Option<GraphProto>,
}

#[derive(Clone, PartialEq, Message)]
struct GraphProto {
    #[prost(message, repeated, tag = "1")]
    node: Vec<NodeProto>,
    #[prost(string, tag = "2")]
    name: String,
    #[prost(message, repeated, tag = "5")]
    initializer: Vec<TensorProto>,
    #[prost(message, repeated, tag = "11")]
    input: Vec<ValueInfoProto>,
    #[prost(message, repeated, tag = "12")]
    output: Vec<ValueInfoProto>,
}

#[derive(Clone, PartialEq, Message)]
struct NodeProto {
    #[prost(string, repeated, tag = "1")]
    input: Vec<String>,
    #[prost(string, repeated, tag = "2")]
    output: Vec<String>,
    #[prost(string, tag = "3")]
    name: String,
    #[prost(string, tag = "4")]
    op_type: String,
    #[prost(message, repeated, tag = "5")]
    attribute: Vec<AttributeProto>,
}

#[derive(Clone, PartialEq, Message)]
struct AttributeProto {
    #[prost(string, tag = "1")]
    name: String,
    #[prost(float, tag = "2")]
    f: f32,
    #[prost(int64, tag = "3")]
    i: i64,
    #[prost(message, optional, tag = "5")]
    t: Option<TensorProto>,
    #[prost(float, repeated, tag = "7")]
    floats: Vec<f32>,
    #[prost(int64, repeated, tag = "8")]
    ints: Vec<i64>,
}

#[derive(Clone, PartialEq, Message)]
struct TensorProto {
    #[prost(int64, repeated, tag = "1")]
    dims: Vec<i64>,
    #[prost(int32, tag = "2")]
    data_type: i32,
    #[prost(float, repeated, tag = "4")]
    float_data: Vec<f32>,
    #[prost(int32, repeated, tag = "5")]
    int32_data: Vec<i32>,
    #[prost(int64, repeated, tag = "7")]
    int64_data: Vec<i64>,
    #[prost(string, tag = "8")]
    name: String,
    #[prost(bytes = "vec", tag = "9")]
    raw_data: Vec<u8>,
    #[prost(double, repeated, tag = "10")]
    double_data: Vec<f64>,
}

#[derive(Clone, PartialEq, Message)]
struct ValueInfoProto {
    #[prost(string, tag = "1")]
    name: String,
    #[prost(message, optional, tag = "2")]
    r#type: Option<TypeProto>,
}

#[derive(Clone, PartialEq, Message)]
struct TypeProto {
    #[prost(message, optional, tag = "1")]
    tensor_type: Option<TensorTypeProto>,
}

#[derive(Clone, PartialEq, Message)]
struct TensorTypeProto {
    #[prost(int32, tag = "1")]
    elem_type: i32,
    #[prost(message, optional, tag = "2")]
    shape: Option<TensorShapeProto>,
}

#[derive(Clone, PartialEq, Message)]
struct TensorShapeProto {
    #[prost(message, repeated, tag = "1")]
    dim: Vec<Dimension>,
}

#[derive(Clone, PartialEq, Message)]
struct Dimension {
    #[prost(int64, tag = "1")]
    dim_value: i64,
    #[prost(string, tag = "2")]
    dim_param: String,
}

/// A constant tensor: shape and values in f64.
#[derive(Debug, Clone)]
struct Constant {
    dims: Vec<usize>,
    values: Vec<f64>,
}

fn tensor_values(t: &TensorProto, at: &str) -> Result<Constant> {
    let mut dims = Vec::with_capacity(t.dims.len());
    for d in &t.dims {
        if *d < 0 {
            return Err(InputError::parse(at, format!("tensor '{}' has a negative dimension {d}", t.name)));
        }
        dims.push(*d as usize);
    }
    let count = dims.iter().try_fold(1usize, |acc, d| acc.checked_mul(*d));
    let Some(count) = count.filter(|c| *c <= 1 << 24) else {
        return Err(InputError::parse(at, format!("tensor '{}' is too large", t.name)));
    };
    let values: Vec<f64> = match t.data_type {
        1 if !t.raw_data.is_empty() => {
            t.raw_data.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]) as f64).collect()
        }
        1 => t.float_data.iter().map(|v| *v as f64).collect(),
        11 if !t.raw_data.is_empty() => t
            .raw_data
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]))
            .collect(),
        11 => t.double_data.clone(),
        7 if !t.raw_data.is_empty() => t
            .raw_data
            .chunks_exact(8)
            .map(|c| i64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]) as f64)
            .collect(),
        7 => t.int64_data.iter().map(|v| *v as f64).collect(),
        6 if !t.raw_data.is_empty() => {
            t.raw_data.chunks_exact(4).map(|c| i32::from_le_bytes([c[0], c[1], c[2], c[3]]) as f64).collect()
        }
        6 => t.int32_data.iter().map(|v| *v as f64).collect(),
        other => {
            return Err(InputError::parse(
                at,
                format!(
                    "tensor '{}' has data type {other}; supported: float32 (1), float64 (11), int64 (7), int32 (6)",
                    t.name
                ),
            ))
        }
    };
    if values.len() != count {
        return Err(InputError::parse(
            at,
            format!("tensor '{}' holds {} values but its shape {:?} needs {count}", t.name, values.len(), dims),
        ));
    }
    if let Some(i) = values.iter().position(|v| !v.is_finite()) {
        return Err(InputError::parse(at, format!("tensor '{}' has a non-finite value at index {i}", t.name)));
    }
    Ok(Constant { dims, values })
}

/// The chain being built: finished layers, and an affine map (rows × cols, row-major)
/// applied to the last layer's output that has not met an activation yet.
struct Builder {
    layers: Vec<Layer>,
    width: usize,
    w: Vec<f64>,
    b: Vec<f64>,
    cols: usize,
    /// Whether the current value is a column vector ([n, 1]); row ([1, n]) otherwise.
    column: bool,
}

impl Builder {
    fn new(n: usize) -> Self {
        let mut w = vec![0.0; n * n];
        for i in 0..n {
            w[i * n + i] = 1.0;
        }
        Builder { layers: Vec::new(), width: n, w, b: vec![0.0; n], cols: n, column: false }
    }

    /// current ← M current + c, with M (rows × width) row-major.
    fn affine(&mut self, m: &[f64], c: &[f64], rows: usize) {
        let (width, cols) = (self.width, self.cols);
        let mut w = vec![0.0; rows * cols];
        let mut b = c.to_vec();
        for i in 0..rows {
            for k in 0..width {
                let mik = m[i * width + k];
                if mik != 0.0 {
                    for j in 0..cols {
                        w[i * cols + j] += mik * self.w[k * cols + j];
                    }
                    b[i] += mik * self.b[k];
                }
            }
        }
        self.w = w;
        self.b = b;
        self.width = rows;
    }

    /// current ← current ⊙ s + c (elementwise, broadcast).
    fn scale_shift(&mut self, scale: &[f64], shift: &[f64]) {
        let n = self.width;
        let mut m = vec![0.0; n * n];
        for i in 0..n {
            m[i * n + i] = scale[if scale.len() == 1 { 0 } else { i }];
        }
        let c: Vec<f64> = (0..n).map(|i| shift[if shift.len() == 1 { 0 } else { i }]).collect();
        self.affine(&m, &c, n);
    }

    fn activation(&mut self, act: Activation, at: &str) -> Result<()> {
        let layer = Layer::new(std::mem::take(&mut self.w), std::mem::take(&mut self.b), self.cols, act, at)?;
        self.layers.push(layer);
        let n = self.width;
        *self = Builder { layers: std::mem::take(&mut self.layers), ..Builder::new(n) };
        Ok(())
    }

    fn finish(mut self, at: &str) -> Result<Network> {
        let is_identity = self.layers.last().is_some()
            && self.cols == self.width
            && self.b.iter().all(|v| *v == 0.0)
            && (0..self.width)
                .all(|i| (0..self.cols).all(|j| self.w[i * self.cols + j] == if i == j { 1.0 } else { 0.0 }));
        if !is_identity {
            self.activation(Activation::Linear, at)?;
        }
        Network::new(self.layers)
    }
}

fn attr<'a>(node: &'a NodeProto, name: &str) -> Option<&'a AttributeProto> {
    node.attribute.iter().find(|a| a.name == name)
}

/// Parses an ONNX model from bytes; `source` names it in errors.
pub fn parse_onnx(bytes: &[u8], source: &str) -> Result<Network> {
    let model =
        ModelProto::decode(bytes).map_err(|e| InputError::parse(source, format!("not a valid ONNX file: {e}")))?;
    let graph = model.graph.ok_or_else(|| InputError::parse(source, "the model has no graph"))?;
    let mut constants: HashMap<String, Constant> = HashMap::new();
    for t in &graph.initializer {
        constants.insert(t.name.clone(), tensor_values(t, source)?);
    }
    let (mut current, width) = graph_input(&graph, &constants, source)?;
    let mut b = Builder::new(width);
    for (k, node) in graph.node.iter().enumerate() {
        let at = format!("{source}: node {k} ('{}', {})", node.name, node.op_type);
        let out = node.output.first().cloned().unwrap_or_default();
        if node.op_type == "Constant" {
            let t = attr(node, "value")
                .and_then(|a| a.t.as_ref())
                .ok_or_else(|| InputError::parse(&at, "Constant without a tensor 'value'"))?;
            constants.insert(out, tensor_values(t, &at)?);
            continue;
        }
        let Some(first_use) = node.input.iter().position(|i| *i == current) else {
            return Err(InputError::parse(
                &at,
                format!("does not read the network's running value '{current}': only chains are supported"),
            ));
        };
        let node = Node { node, at, constants: &constants, first_use };
        node.apply(&mut b)?;
        current = out;
    }
    if let Some(o) = graph.output.first() {
        if o.name != current {
            return Err(InputError::parse(
                source,
                format!("the graph output '{}' is not the end of the chain ('{current}')", o.name),
            ));
        }
    }
    b.finish(source)
}

/// The graph's one input that is not an initializer: its name and its width (a vector of any
/// shape with at most one non-unit dimension).
fn graph_input(graph: &GraphProto, constants: &HashMap<String, Constant>, source: &str) -> Result<(String, usize)> {
    let real: Vec<&ValueInfoProto> = graph.input.iter().filter(|i| !constants.contains_key(&i.name)).collect();
    let input = match real.as_slice() {
        [one] => *one,
        [] => return Err(InputError::parse(source, "the graph has no input that is not an initializer")),
        many => {
            return Err(InputError::parse(
                source,
                format!(
                    "the graph has {} real inputs ({}); one is supported",
                    many.len(),
                    many.iter().map(|i| i.name.as_str()).collect::<Vec<_>>().join(", ")
                ),
            ))
        }
    };
    let dims: Vec<i64> = input
        .r#type
        .as_ref()
        .and_then(|t| t.tensor_type.as_ref())
        .and_then(|t| t.shape.as_ref())
        .map(|s| s.dim.iter().map(|d| if d.dim_param.is_empty() { d.dim_value } else { 1 }).collect())
        .ok_or_else(|| InputError::parse(source, format!("input '{}' has no tensor shape", input.name)))?;
    let n: i64 = dims.iter().map(|d| (*d).max(1)).product();
    let non_unit = dims.iter().filter(|d| **d > 1).count();
    if n < 1 || non_unit > 1 || n > 4096 {
        return Err(InputError::parse(
            source,
            format!("input '{}' has shape {dims:?}; a vector ([1, n], [n], [1, 1, 1, n], …) is supported", input.name),
        ));
    }
    Ok((input.name.clone(), n as usize))
}

/// One operator of the chain: where it is (for errors), the constants it may read, and the
/// input position where the running value enters.
struct Node<'a> {
    node: &'a NodeProto,
    at: String,
    constants: &'a HashMap<String, Constant>,
    first_use: usize,
}

impl Node<'_> {
    /// Input i, which must be a constant.
    fn konst(&self, i: usize) -> Result<&Constant> {
        let node = self.node;
        node.input.get(i).and_then(|name| self.constants.get(name)).ok_or_else(|| {
            InputError::parse(
                &self.at,
                format!("input {i} ('{}') must be a constant", node.input.get(i).cloned().unwrap_or_default()),
            )
        })
    }

    /// The optional constant input i (absent or named "").
    fn optional(&self, i: usize) -> Result<Option<&Constant>> {
        match self.node.input.get(i) {
            Some(name) if !name.is_empty() => self.konst(i).map(Some),
            _ => Ok(None),
        }
    }

    fn error(&self, problem: impl Into<String>) -> InputError {
        InputError::parse(&self.at, problem)
    }

    /// Appends the operator's effect on the running value to `b`.
    fn apply(&self, b: &mut Builder) -> Result<()> {
        let (node, at) = (self.node, self.at.as_str());
        match node.op_type.as_str() {
            "Gemm" | "MatMul" => self.gemm(b),
            "Conv" => self.conv(b),
            "Add" | "Sub" | "Mul" | "Div" => self.elementwise(b),
            "Relu" => b.activation(Activation::Relu, at),
            "Tanh" => b.activation(Activation::Tanh, at),
            "Sigmoid" => b.activation(Activation::Sigmoid, at),
            "LeakyRelu" => {
                let slope = attr(node, "alpha").map(|a| a.f as f64).unwrap_or(0.01);
                b.activation(Activation::LeakyRelu { slope }, at)
            }
            "Clip" => {
                // the bounds as inputs (opset ≥ 11) or attributes (older)
                let bound = |i: usize, name: &str| -> Result<Option<f64>> {
                    match self.optional(i)? {
                        Some(c) => Ok(Some(*c.values.first().ok_or_else(|| self.error("empty clip bound"))?)),
                        None => Ok(attr(node, name).map(|a| a.f as f64)),
                    }
                };
                let lower = bound(1, "min")?.unwrap_or(f64::NEG_INFINITY);
                let upper = bound(2, "max")?.unwrap_or(f64::INFINITY);
                b.activation(Activation::Clip { lower, upper }, at)
            }
            "Identity" | "Flatten" | "Squeeze" | "Unsqueeze" | "Dropout" => Ok(()),
            "Reshape" => {
                let shape = self.konst(1)?;
                b.column = shape.values.len() == 2 && shape.values[1] == 1.0 && b.width > 1;
                Ok(())
            }
            other => Err(self.error(format!("unsupported operator '{other}'"))),
        }
    }

    /// Gemm (alpha, beta, transA, transB) or MatMul with a constant weight, on either side of
    /// the running value.
    fn gemm(&self, b: &mut Builder) -> Result<()> {
        let node = self.node;
        let width = b.width;
        let gemm = node.op_type == "Gemm";
        let int = |name: &str| attr(node, name).map(|a| a.i).unwrap_or(0);
        let float = |name: &str| attr(node, name).map(|a| a.f as f64).unwrap_or(1.0);
        let (ta, tb) = if gemm { (int("transA") != 0, int("transB") != 0) } else { (false, false) };
        let (alpha, beta) = if gemm { (float("alpha"), float("beta")) } else { (1.0, 1.0) };
        // x·op(W) (running value first, a row) or op(W)·x (running value second, a column)
        let value_first = self.first_use == 0;
        let w = self.konst(if value_first { 1 } else { 0 })?;
        if w.dims.len() != 2 {
            return Err(self.error(format!("weight has shape {:?}; a matrix is needed", w.dims)));
        }
        let (r, c) = (w.dims[0], w.dims[1]);
        // M (out × width) with current ← M current; op(W) is W transposed when its flag is set
        let (transposed, (m_rows, m_cols)) =
            if value_first { (!tb, if tb { (r, c) } else { (c, r) }) } else { (ta, if ta { (c, r) } else { (r, c) }) };
        if (value_first && ta != b.column) || (!value_first && gemm && tb == b.column) {
            return Err(self.error("transA/transB do not match the orientation of the running vector"));
        }
        if m_cols != width {
            return Err(self.error(format!("weight has shape {:?} but the running value has {width} entries", w.dims)));
        }
        let m: Vec<f64> = (0..m_rows)
            .flat_map(|i| (0..m_cols).map(move |j| (i, j)))
            .map(|(i, j)| alpha * if transposed { w.values[j * c + i] } else { w.values[i * c + j] })
            .collect();
        let bias = match self.optional(2)?.filter(|_| gemm) {
            Some(cst) => {
                if cst.values.len() != 1 && cst.values.len() != m_rows {
                    return Err(self.error(format!("bias has {} values, expected {m_rows}", cst.values.len())));
                }
                (0..m_rows).map(|i| beta * cst.values[if cst.values.len() == 1 { 0 } else { i }]).collect()
            }
            None => vec![0.0; m_rows],
        };
        b.affine(&m, &bias, m_rows);
        b.column = !value_first;
        Ok(())
    }

    /// Conv whose kernel covers the whole input: a dense layer.
    fn conv(&self, b: &mut Builder) -> Result<()> {
        let node = self.node;
        let width = b.width;
        let w = self.konst(1)?;
        if w.dims.len() < 3 || w.dims[1..].iter().product::<usize>() != width {
            return Err(self.error(format!(
                "kernel {:?} does not cover the whole input of {width} values: only Conv as a dense layer is supported",
                w.dims
            )));
        }
        if attr(node, "pads").map(|a| a.ints.iter().any(|p| *p != 0)).unwrap_or(false)
            || attr(node, "group").map(|a| a.i > 1).unwrap_or(false)
        {
            return Err(self.error("padding or groups are not supported for Conv as a dense layer"));
        }
        let rows = w.dims[0];
        let bias = self.optional(2)?.map(|c| c.values.clone()).unwrap_or_else(|| vec![0.0; rows]);
        if bias.len() != rows {
            return Err(self.error(format!("bias has {} values, expected {rows}", bias.len())));
        }
        b.affine(&w.values, &bias, rows);
        Ok(())
    }

    /// Add, Sub, Mul or Div of the running value and a constant (scalar or one per entry).
    fn elementwise(&self, b: &mut Builder) -> Result<()> {
        let width = b.width;
        let value_first = self.first_use == 0;
        let other = self.konst(if value_first { 1 } else { 0 })?;
        let v = &other.values;
        if v.len() != 1 && v.len() != width {
            return Err(self.error(format!("constant has {} values; 1 or {width} are needed", v.len())));
        }
        match (self.node.op_type.as_str(), value_first) {
            ("Add", _) => b.scale_shift(&[1.0], v),
            ("Sub", true) => b.scale_shift(&[1.0], &v.iter().map(|x| -x).collect::<Vec<_>>()),
            ("Sub", false) => b.scale_shift(&[-1.0], v),
            ("Mul", _) => b.scale_shift(v, &[0.0]),
            ("Div", true) => {
                if v.contains(&0.0) {
                    return Err(self.error("division by zero"));
                }
                b.scale_shift(&v.iter().map(|x| 1.0 / x).collect::<Vec<_>>(), &[0.0])
            }
            _ => return Err(self.error("dividing a constant by the running value is not affine")),
        }
        Ok(())
    }
}

/// A value of the graph's signature (input or output) with the given shape.
fn value(name: &str, dims: &[i64]) -> ValueInfoProto {
    let dim = dims.iter().map(|d| Dimension { dim_value: *d, dim_param: String::new() }).collect();
    ValueInfoProto {
        name: name.into(),
        r#type: Some(TypeProto {
            tensor_type: Some(TensorTypeProto { elem_type: 1, shape: Some(TensorShapeProto { dim }) }),
        }),
    }
}

fn node(op: &str, inputs: &[&str], output: &str, attribute: Vec<AttributeProto>) -> NodeProto {
    NodeProto {
        input: inputs.iter().map(|s| s.to_string()).collect(),
        output: vec![output.into()],
        name: format!("{op}_{output}"),
        op_type: op.into(),
        attribute,
    }
}

/// A float64 constant (ONNX data type 11): weights are written exactly.
fn double_tensor(name: &str, dims: &[i64], values: &[f64]) -> TensorProto {
    TensorProto {
        name: name.into(),
        dims: dims.to_vec(),
        data_type: 11,
        double_data: values.to_vec(),
        ..Default::default()
    }
}

/// The network as an ONNX model: per layer a Gemm (x · Wᵀ + b, float64 weights, so exact)
/// followed by its activation node (`Relu`, `Tanh`, `Sigmoid`, `LeakyRelu`, `Clip` with
/// float64 bounds as inputs). [`parse_onnx`] reads it back to the same network, except that a
/// leaky ReLU's slope is an ONNX float32 attribute.
pub fn to_onnx(network: &Network) -> Vec<u8> {
    let mut nodes = Vec::new();
    let mut inits = Vec::new();
    let mut current = "x".to_string();
    for (k, layer) in network.layers().iter().enumerate() {
        let (w, b, z) = (format!("W{k}"), format!("b{k}"), format!("z{k}"));
        inits.push(double_tensor(&w, &[layer.outputs as i64, layer.inputs as i64], &layer.weights));
        inits.push(double_tensor(&b, &[layer.outputs as i64], &layer.bias));
        let trans_b = AttributeProto { name: "transB".into(), i: 1, ..Default::default() };
        nodes.push(node("Gemm", &[&current, &w, &b], &z, vec![trans_b]));
        let a = format!("a{k}");
        let activation = match layer.activation {
            Activation::Linear => None,
            Activation::Relu => Some(node("Relu", &[&z], &a, vec![])),
            Activation::Tanh => Some(node("Tanh", &[&z], &a, vec![])),
            Activation::Sigmoid => Some(node("Sigmoid", &[&z], &a, vec![])),
            Activation::LeakyRelu { slope } => {
                let alpha = AttributeProto { name: "alpha".into(), f: slope as f32, ..Default::default() };
                Some(node("LeakyRelu", &[&z], &a, vec![alpha]))
            }
            Activation::Clip { lower, upper } => {
                let (lo, hi) = (format!("clip_lower{k}"), format!("clip_upper{k}"));
                inits.push(double_tensor(&lo, &[], &[lower]));
                inits.push(double_tensor(&hi, &[], &[upper]));
                Some(node("Clip", &[&z, &lo, &hi], &a, vec![]))
            }
        };
        current = match activation {
            Some(n) => {
                nodes.push(n);
                a
            }
            None => z,
        };
    }
    // the last value is the graph's output "y"
    nodes.push(node("Identity", &[&current], "y", vec![]));
    let graph = GraphProto {
        node: nodes,
        name: "boundwatch".into(),
        initializer: inits,
        input: vec![value("x", &[1, network.inputs() as i64])],
        output: vec![value("y", &[1, network.outputs() as i64])],
    };
    ModelProto { graph: Some(graph) }.encode_to_vec()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tensor(name: &str, dims: &[i64], values: &[f64], double: bool, raw: bool) -> TensorProto {
        let mut t = TensorProto {
            name: name.into(),
            dims: dims.to_vec(),
            data_type: if double { 11 } else { 1 },
            ..Default::default()
        };
        match (double, raw) {
            (false, false) => t.float_data = values.iter().map(|v| *v as f32).collect(),
            (false, true) => t.raw_data = values.iter().flat_map(|v| (*v as f32).to_le_bytes()).collect(),
            (true, false) => t.double_data = values.to_vec(),
            (true, true) => t.raw_data = values.iter().flat_map(|v| v.to_le_bytes()).collect(),
        }
        t
    }

    fn int_attr(name: &str, i: i64) -> AttributeProto {
        AttributeProto { name: name.into(), i, ..Default::default() }
    }

    fn float_attr(name: &str, f: f32) -> AttributeProto {
        AttributeProto { name: name.into(), f, ..Default::default() }
    }

    fn encode(nodes: Vec<NodeProto>, inits: Vec<TensorProto>, inputs: Vec<ValueInfoProto>, output: &str) -> Vec<u8> {
        let graph = GraphProto {
            node: nodes,
            name: "g".into(),
            initializer: inits,
            input: inputs,
            output: vec![value(output, &[1, 1])],
        };
        ModelProto { graph: Some(graph) }.encode_to_vec()
    }

    #[test]
    fn a_written_network_reads_back_exactly() {
        let layers = vec![
            Layer::new(vec![0.1, -0.2, 1.0 / 3.0, 4.0, 5.5, -6.25], vec![0.7, -1e-17], 3, Activation::Tanh, "a")
                .unwrap(),
            Layer::new(vec![1.0, -2.0, 0.5, 0.25], vec![0.0, 1.0], 2, Activation::Relu, "b").unwrap(),
            Layer::new(vec![2.0, 1.0], vec![0.1], 2, Activation::Clip { lower: -0.3, upper: 2.0 }, "c").unwrap(),
            Layer::new(vec![3.0], vec![-0.5], 1, Activation::Sigmoid, "d").unwrap(),
        ];
        let net = Network::new(layers).unwrap();
        let back = parse_onnx(&to_onnx(&net), "written").unwrap();
        for z in [[0.0, 0.0, 0.0], [1.0, -2.0, 0.5], [-3.0, 0.25, 7.0]] {
            assert_eq!(net.eval(&z), back.eval(&z), "{z:?}");
        }
    }

    #[test]
    fn gemm_tanh_gemm_with_transb_alpha_beta() {
        // hidden = tanh(2 · x W1ᵀ + 0.5 · b1), W1 (2×3) stored transposed; out = h W2 + b2
        let w1 = [1.0, -1.0, 0.5, 0.25, 2.0, -0.5];
        let bytes = encode(
            vec![
                node(
                    "Gemm",
                    &["x", "W1", "b1"],
                    "h",
                    vec![int_attr("transB", 1), float_attr("alpha", 2.0), float_attr("beta", 0.5)],
                ),
                node("Tanh", &["h"], "t", vec![]),
                node("MatMul", &["t", "W2"], "m", vec![]),
                node("Add", &["m", "b2"], "y", vec![]),
            ],
            vec![
                tensor("W1", &[2, 3], &w1, false, true),
                tensor("b1", &[2], &[0.2, -0.4], true, false),
                tensor("W2", &[2, 1], &[1.5, -2.0], true, true),
                tensor("b2", &[1], &[0.125], false, false),
            ],
            // an old exporter lists initializers among the inputs
            vec![value("x", &[1, 3]), value("W1", &[2, 3]), value("b1", &[2])],
            "y",
        );
        let net = parse_onnx(&bytes, "t.onnx").unwrap();
        let x = [0.3, -0.7, 1.1];
        let h: Vec<f64> = (0..2)
            .map(|i| (2.0 * (0..3).map(|j| w1[i * 3 + j] * x[j]).sum::<f64>() + 0.5 * [0.2, -0.4][i]).tanh())
            .collect();
        let expect = 1.5 * h[0] - 2.0 * h[1] + 0.125;
        assert!((net.eval(&x)[0] - expect).abs() < 1e-12, "{} vs {expect}", net.eval(&x)[0]);
    }

    #[test]
    fn normalisation_clip_leaky_and_conv_dense() {
        // x in [1,1,1,3]: (x − mean) / std, Conv 2×(1×1×3) kernel, LeakyRelu, Clip(min, max inputs)
        let k = [1.0, 0.0, -1.0, 0.5, 0.5, 0.5];
        let bytes = encode(
            vec![
                node("Sub", &["x", "mean"], "a", vec![]),
                node("Div", &["a", "std"], "b", vec![]),
                node("Conv", &["b", "K", "kb"], "c", vec![]),
                node("LeakyRelu", &["c"], "d", vec![float_attr("alpha", 0.1)]),
                node(
                    "Constant",
                    &[],
                    "hi",
                    vec![AttributeProto {
                        name: "value".into(),
                        t: Some(tensor("", &[], &[0.75], false, false)),
                        ..Default::default()
                    }],
                ),
                node("Clip", &["d", "lo", "hi"], "e", vec![]),
                node("Flatten", &["e"], "y", vec![]),
            ],
            vec![
                tensor("mean", &[3], &[1.0, 2.0, 3.0], false, false),
                tensor("std", &[1], &[2.0], false, false),
                tensor("K", &[2, 1, 1, 3], &k, false, false),
                tensor("kb", &[2], &[0.1, -0.1], false, false),
                tensor("lo", &[], &[-0.25], false, false),
            ],
            vec![value("x", &[1, 1, 1, 3])],
            "y",
        );
        let net = parse_onnx(&bytes, "t.onnx").unwrap();
        let x = [2.0, 1.0, 7.0];
        let z: Vec<f64> = x.iter().zip([1.0, 2.0, 3.0]).map(|(v, m)| (v - m) / 2.0).collect();
        let expect: Vec<f64> = (0..2)
            .map(|i| {
                let c = (0..3).map(|j| k[i * 3 + j] * z[j]).sum::<f64>() + [0.1, -0.1][i];
                let d = if c >= 0.0 { c } else { 0.1 * c };
                d.clamp(-0.25, 0.75)
            })
            .collect();
        let got = net.eval(&x);
        for i in 0..2 {
            assert!((got[i] - expect[i]).abs() < 1e-7, "{got:?} vs {expect:?}");
        }
    }

    #[test]
    fn errors_name_operator_and_node() {
        let bytes = encode(vec![node("Softmax", &["x"], "y", vec![])], vec![], vec![value("x", &[1, 2])], "y");
        let e = parse_onnx(&bytes, "t.onnx").unwrap_err().to_string();
        assert!(e.contains("node 0 ('Softmax_y', Softmax)") && e.contains("unsupported operator 'Softmax'"), "{e}");
        let e = parse_onnx(b"definitely not protobuf \xff\xff", "bad.onnx").unwrap_err().to_string();
        assert!(e.starts_with("bad.onnx:"), "{e}");
        let bytes = encode(
            vec![node("MatMul", &["x", "W"], "y", vec![])],
            vec![tensor("W", &[3, 1], &[1.0, 2.0, 3.0], false, false)],
            vec![value("x", &[1, 2])],
            "y",
        );
        let e = parse_onnx(&bytes, "t.onnx").unwrap_err().to_string();
        assert!(e.contains("MatMul") && e.contains("running value has 2 entries"), "{e}");
        let bytes = encode(vec![], vec![], vec![value("x", &[1, 2]), value("z", &[1, 2])], "x");
        assert!(parse_onnx(&bytes, "t.onnx").unwrap_err().to_string().contains("2 real inputs"));
        let mut t = tensor("W", &[2, 2], &[1.0, 2.0, 3.0], false, false);
        t.dims = vec![2, 2];
        let bytes = encode(vec![node("MatMul", &["x", "W"], "y", vec![])], vec![t], vec![value("x", &[1, 2])], "y");
        assert!(parse_onnx(&bytes, "t.onnx").unwrap_err().to_string().contains("holds 3 values"));
    }
}
