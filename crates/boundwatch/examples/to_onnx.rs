//! Converts a network file (JSON, ONNX or NNet) to ONNX with float64 weights.
//!
//! `cargo run --release -p boundwatch --example to_onnx -- examples/acc_controller.json examples/acc_controller.onnx`

use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1).map(PathBuf::from);
    let (Some(input), Some(output)) = (args.next(), args.next()) else {
        return Err("usage: to_onnx INPUT OUTPUT.onnx".into());
    };
    let network = boundwatch::io::load_network(&input)?;
    std::fs::write(&output, boundwatch::io::to_onnx(&network))?;
    println!("wrote {} ({} → {})", output.display(), network.inputs(), network.outputs());
    Ok(())
}
