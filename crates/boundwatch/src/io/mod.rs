//! File formats: networks (JSON, ONNX, NNet; chosen by extension), VNN-LIB properties and the
//! decimal text of bounds. Formats depend on the network only; the system file, which
//! assembles the concepts, is read by the `config` module above them.
//!
//! Every error names the file and the key path of the offending value.

pub mod decimal;
mod json;
mod nnet;
mod onnx;
pub mod vnnlib;

pub use json::{parse_json_network, to_json};
pub use nnet::parse_nnet;
pub use onnx::{parse_onnx, to_onnx};

use crate::check::{InputError, Result};
use crate::network::Network;
use std::path::Path;

/// Loads a network, choosing the format by extension (`.json`, `.onnx`, `.nnet`).
pub fn load_network(path: &Path) -> Result<Network> {
    let shown = path.display().to_string();
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    match ext.as_str() {
        "json" => {
            let text = std::fs::read_to_string(path).map_err(|e| InputError::io(&shown, e))?;
            parse_json_network(&text, &shown)
        }
        "onnx" => {
            let bytes = std::fs::read(path).map_err(|e| InputError::io(&shown, e))?;
            parse_onnx(&bytes, &shown)
        }
        "nnet" => {
            let text = std::fs::read_to_string(path).map_err(|e| InputError::io(&shown, e))?;
            parse_nnet(&text, &shown)
        }
        other => {
            Err(InputError::invalid(shown, format!("unknown network format '.{other}' (known: .json, .onnx, .nnet)")))
        }
    }
}
