//! The project's JSON weights format:
//! `{"layers": [{"weights": [[..]..], "bias": [..], "activation": "tanh"}, ..]}`,
//! weights row-major (outputs × inputs). `leaky_relu` takes `"slope"`, `clip` takes
//! `"lower"` and `"upper"`. Optional metadata keys: `description`, `inputs` and `outputs`
//! (names), `training_input_range`, `training_output_range`.

use crate::check::{InputError, Result};
use crate::network::{Activation, Layer, Network};
use serde::{Deserialize, Serialize};

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct JsonNetwork {
    layers: Vec<JsonLayer>,
    /// Optional metadata, kept out of the way of the weights.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    description: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    inputs: Option<Vec<String>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    outputs: Option<Vec<String>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    training_input_range: Option<serde_json::Value>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    training_output_range: Option<serde_json::Value>,
}

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct JsonLayer {
    weights: Vec<Vec<f64>>,
    bias: Vec<f64>,
    activation: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    slope: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    lower: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    upper: Option<f64>,
}

/// Parses a network from JSON text; `source` names it in errors.
pub fn parse_json_network(text: &str, source: &str) -> Result<Network> {
    let raw: JsonNetwork = serde_json::from_str(text).map_err(|e| InputError::parse(source, e.to_string()))?;
    let mut layers = Vec::with_capacity(raw.layers.len());
    for (k, l) in raw.layers.into_iter().enumerate() {
        let at = format!("{source}: layers[{k}]");
        let activation = match l.activation.to_ascii_lowercase().as_str() {
            "leaky_relu" | "leakyrelu" => Activation::LeakyRelu {
                slope: l.slope.ok_or_else(|| InputError::invalid(format!("{at}.slope"), "leaky_relu needs a slope"))?,
            },
            "clip" => Activation::Clip {
                lower: l
                    .lower
                    .ok_or_else(|| InputError::invalid(format!("{at}.lower"), "clip needs lower and upper"))?,
                upper: l
                    .upper
                    .ok_or_else(|| InputError::invalid(format!("{at}.upper"), "clip needs lower and upper"))?,
            },
            name => Activation::from_name(name, &format!("{at}.activation"))?,
        };
        let inputs = l.weights.first().map(|r| r.len()).unwrap_or(0);
        if let Some(r) = l.weights.iter().position(|row| row.len() != inputs) {
            return Err(InputError::invalid(
                format!("{at}.weights[{r}]"),
                format!("has {} entries, expected {inputs} like row 0", l.weights[r].len()),
            ));
        }
        if l.weights.len() != l.bias.len() {
            return Err(InputError::invalid(
                format!("{at}.bias"),
                format!("has {} entries but weights has {} rows", l.bias.len(), l.weights.len()),
            ));
        }
        let flat: Vec<f64> = l.weights.into_iter().flatten().collect();
        layers.push(Layer::new(flat, l.bias, inputs, activation, &at)?);
    }
    Network::new(layers).map_err(|e| match e {
        InputError::Invalid { at, problem } => InputError::invalid(format!("{source}: {at}"), problem),
        other => other,
    })
}

/// Writes a network in the JSON format (round-trips through [`parse_json_network`]).
pub fn to_json(network: &Network) -> String {
    let layers = network
        .layers()
        .iter()
        .map(|l| {
            let (slope, lower, upper) = match l.activation {
                Activation::LeakyRelu { slope } => (Some(slope), None, None),
                Activation::Clip { lower, upper } => (None, Some(lower), Some(upper)),
                _ => (None, None, None),
            };
            JsonLayer {
                weights: l.weights.chunks(l.inputs).map(|r| r.to_vec()).collect(),
                bias: l.bias.clone(),
                activation: l.activation.name().to_string(),
                slope,
                lower,
                upper,
            }
        })
        .collect();
    let doc = JsonNetwork {
        layers,
        description: None,
        inputs: None,
        outputs: None,
        training_input_range: None,
        training_output_range: None,
    };
    serde_json::to_string_pretty(&doc).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seventeen_digit_weights_are_read_to_the_nearest_f64() {
        // each of these is read one ulp off by serde_json's default (fast, inexact) float
        // parser; the workspace asks for its `float_roundtrip` feature
        for text in ["0.76407620303134488", "0.37334821103137157", "0.22780213362657402e-2", "0.20262160341149186e-3"] {
            let json = format!(
                r#"{{"layers": [{{"weights": [[{text}, -{text}]], "bias": [{text}], "activation": "linear"}}]}}"#
            );
            let net = parse_json_network(&json, "w.json").unwrap();
            let nearest: f64 = text.parse().unwrap();
            let layer = &net.layers()[0];
            assert_eq!(layer.weights[0].to_bits(), nearest.to_bits(), "{text}");
            assert_eq!(layer.weights[1].to_bits(), (-nearest).to_bits(), "-{text}");
            assert_eq!(layer.bias[0].to_bits(), nearest.to_bits(), "{text}");
            // and it survives the writer
            let back = parse_json_network(&to_json(&net), "back.json").unwrap();
            assert_eq!(back.layers()[0].weights[0].to_bits(), nearest.to_bits());
        }
    }
}
