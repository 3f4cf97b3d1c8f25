//! The NNet text format (ACAS Xu benchmarks).
//!
//! Layout: `//` comment lines; then `layers, inputs, outputs, max width`; the layer sizes
//! (inputs first); a flag line (unused); input minima; input maxima; means (inputs, then the
//! output); ranges (likewise); then per layer its weight rows and its biases, one row per
//! line. Hidden layers use ReLU, the output is linear. As the format documents, an input is
//! clamped to [min, max] and normalised as (x − mean)/range, and an output is de-normalised as
//! y · range + mean. The clamp is built as a [0, 1]-clip layer on (x − min)/(max − min), so the
//! returned network is the whole documented map from raw inputs to raw outputs.

use crate::check::{InputError, Result};
use crate::network::{Activation, Layer, Network};

/// Parses NNet text; `source` names it in errors (with line numbers).
pub fn parse_nnet(text: &str, source: &str) -> Result<Network> {
    let mut r = Reader {
        lines: Box::new(
            text.lines()
                .enumerate()
                .map(|(i, l)| (i + 1, l.trim()))
                .filter(|(_, l)| !l.is_empty() && !l.starts_with("//")),
        ),
        source,
    };
    let (inputs, sizes) = r.header()?;
    let (layers, outputs) = (sizes.len() - 1, sizes[sizes.len() - 1]);
    r.next("the symmetric flag")?;
    let mins = r.exact("the input minima", inputs)?;
    let maxs = r.exact("the input maxima", inputs)?;
    let means = r.exact("the means", inputs + 1)?;
    let ranges = r.exact("the ranges", inputs + 1)?;
    let mut net_layers = input_layers(&mins, &maxs, &means, &ranges, source)?;
    for k in 0..layers {
        let (rows, cols) = (sizes[k + 1], sizes[k]);
        let mut w = Vec::with_capacity(rows * cols);
        for row in 0..rows {
            w.extend(r.exact(&format!("layer {k} weight row {row}"), cols)?);
        }
        let mut b = Vec::with_capacity(rows);
        for row in 0..rows {
            b.extend(r.exact(&format!("layer {k} bias {row}"), 1)?);
        }
        let act = if k + 1 == layers { Activation::Linear } else { Activation::Relu };
        net_layers.push(Layer::new(w, b, cols, act, &format!("{source}: layer {k}"))?);
    }
    // de-normalise the outputs
    net_layers.push(Layer::new(
        diagonal(&vec![ranges[inputs]; outputs]),
        vec![means[inputs]; outputs],
        outputs,
        Activation::Linear,
        &format!("{source}: output de-normalisation"),
    )?);
    Network::new(net_layers)
}

/// The NNet text as numbered lines of numbers (comments and blank lines skipped).
struct Reader<'a> {
    lines: Box<dyn Iterator<Item = (usize, &'a str)> + 'a>,
    source: &'a str,
}

impl Reader<'_> {
    /// The next line's comma-separated values, all finite, and its line number.
    fn next(&mut self, what: &str) -> Result<(usize, Vec<f64>)> {
        let source = self.source;
        let (no, line) = self.lines.next().ok_or_else(|| InputError::parse(source, format!("ends before {what}")))?;
        let values: std::result::Result<Vec<f64>, _> =
            line.split(',').map(str::trim).filter(|s| !s.is_empty()).map(str::parse::<f64>).collect();
        let values = values.map_err(|e| InputError::parse(format!("{source}:{no}"), format!("{what}: {e}")))?;
        if let Some(i) = values.iter().position(|v| !v.is_finite()) {
            return Err(InputError::parse(format!("{source}:{no}"), format!("{what}: value {} is not finite", i + 1)));
        }
        Ok((no, values))
    }

    /// The first `len` values of the next line (a line may carry a trailing extra).
    fn exact(&mut self, what: &str, len: usize) -> Result<Vec<f64>> {
        let (no, v) = self.next(what)?;
        if v.len() < len {
            return Err(InputError::parse(
                format!("{}:{no}", self.source),
                format!("{what}: {} values, expected {len}", v.len()),
            ));
        }
        Ok(v[..len].to_vec())
    }

    /// The header line and the layer sizes: the input count and the sizes (inputs first,
    /// outputs last, one more than the layer count), consistent with each other.
    fn header(&mut self) -> Result<(usize, Vec<usize>)> {
        let source = self.source;
        let (no, head) = self.next("the header (layers, inputs, outputs, max width)")?;
        let count = |no: usize, v: f64, what: &str| -> Result<usize> {
            if (1.0..=1e6).contains(&v) && v.fract() == 0.0 {
                Ok(v as usize)
            } else {
                Err(InputError::parse(
                    format!("{source}:{no}"),
                    format!("{what} must be a positive whole number, got {v}"),
                ))
            }
        };
        if head.len() < 3 {
            return Err(InputError::parse(format!("{source}:{no}"), "the header needs layers, inputs, outputs"));
        }
        let (layers, inputs, outputs) =
            (count(no, head[0], "layers")?, count(no, head[1], "inputs")?, count(no, head[2], "outputs")?);
        let (no, sizes) = self.next("the layer sizes")?;
        let sizes: Vec<usize> = sizes.iter().map(|v| count(no, *v, "a layer size")).collect::<Result<_>>()?;
        if sizes.len() != layers + 1 || sizes[0] != inputs || sizes[layers] != outputs {
            return Err(InputError::parse(
                format!("{source}:{no}"),
                format!("layer sizes {sizes:?} do not match {layers} layers, {inputs} inputs, {outputs} outputs"),
            ));
        }
        Ok((inputs, sizes))
    }
}

/// The input clamp (x − min)/(max − min) clipped to [0, 1], then back to the clamped x,
/// normalised: (min + span·c − mean)/range.
fn input_layers(mins: &[f64], maxs: &[f64], means: &[f64], ranges: &[f64], source: &str) -> Result<Vec<Layer>> {
    let inputs = mins.len();
    let spans: Vec<f64> = (0..inputs).map(|i| maxs[i] - mins[i]).collect();
    if let Some(i) = spans.iter().position(|s| s.is_nan() || *s <= 0.0) {
        return Err(InputError::parse(
            source,
            format!("input {i}: maximum {} is not above minimum {}", maxs[i], mins[i]),
        ));
    }
    if let Some(i) = ranges.iter().position(|r| *r == 0.0) {
        return Err(InputError::parse(source, format!("range {i} is zero")));
    }
    Ok(vec![
        Layer::new(
            diagonal(&spans.iter().map(|s| 1.0 / s).collect::<Vec<_>>()),
            (0..inputs).map(|i| -mins[i] / spans[i]).collect(),
            inputs,
            Activation::Clip { lower: 0.0, upper: 1.0 },
            &format!("{source}: input clamp"),
        )?,
        Layer::new(
            diagonal(&(0..inputs).map(|i| spans[i] / ranges[i]).collect::<Vec<_>>()),
            (0..inputs).map(|i| (mins[i] - means[i]) / ranges[i]).collect(),
            inputs,
            Activation::Linear,
            &format!("{source}: input normalisation"),
        )?,
    ])
}

/// The row-major n × n matrix with `d` on its diagonal.
fn diagonal(d: &[f64]) -> Vec<f64> {
    let n = d.len();
    let mut w = vec![0.0; n * n];
    for i in 0..n {
        w[i * n + i] = d[i];
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;

    const SMALL: &str = "// a 2-2-1 network
2,2,1,2,
2,2,1,
0,
-1.0,0.0,
1.0,10.0,
0.0,5.0,0.0,
2.0,10.0,1.0,
1.0,-1.0,
0.5,0.5,
0.0,
0.1,
1.0,2.0,
-0.5,
";

    fn reference(x: [f64; 2]) -> f64 {
        let mins = [-1.0, 0.0];
        let maxs = [1.0, 10.0];
        let (means, ranges) = ([0.0, 5.0], [2.0, 10.0]);
        let z: Vec<f64> = (0..2).map(|i| (x[i].clamp(mins[i], maxs[i]) - means[i]) / ranges[i]).collect();
        let h = [(z[0] - z[1]).max(0.0), (0.5 * z[0] + 0.5 * z[1] + 0.1).max(0.0)];
        (h[0] + 2.0 * h[1] - 0.5) * 1.0 + 0.0
    }

    #[test]
    fn normalisation_is_applied_as_documented() {
        let net = parse_nnet(SMALL, "s.nnet").unwrap();
        for x in [[0.3, 4.0], [5.0, -3.0], [-2.0, 20.0], [0.0, 5.0]] {
            assert!((net.eval(&x)[0] - reference(x)).abs() < 1e-12, "{x:?}");
        }
    }

    #[test]
    fn errors_name_the_line() {
        let e = parse_nnet(&SMALL.replace("1.0,-1.0,", "1.0,abc,"), "s.nnet").unwrap_err().to_string();
        assert!(e.starts_with("s.nnet:9") && e.contains("layer 0 weight row 0"), "{e}");
        let e = parse_nnet(&SMALL.replace("2,2,1,\n", "3,2,1,\n"), "s.nnet").unwrap_err().to_string();
        assert!(e.contains("do not match"), "{e}");
        let e = parse_nnet("2,2,1,2,\n", "s.nnet").unwrap_err().to_string();
        assert!(e.contains("ends before the layer sizes"), "{e}");
    }
}
