//! The study's inputs as shipped in `examples/`: the ACC system file, the project's tanh
//! controller (the file's own) and its ReLU controller (compared in Case 3).

use super::study::Controller;
use boundwatch::config::SystemFile;
use boundwatch::io::parse_json_network;
use boundwatch::network::Network;
use boundwatch::Result;

/// The ACC system file (`examples/acc.toml`).
pub const SYSTEM_TOML: &str = include_str!("../../../../examples/acc.toml");
/// Where [`SYSTEM_TOML`] comes from, as error messages name it.
pub const SYSTEM_PATH: &str = "examples/acc.toml";
/// The project's 5-20-1 tanh controller (`examples/acc_controller.json`), the file's own.
pub const CONTROLLER_JSON: &str = include_str!("../../../../examples/acc_controller.json");
/// Where [`CONTROLLER_JSON`] comes from.
pub const CONTROLLER_PATH: &str = "examples/acc_controller.json";
/// The name of [`CONTROLLER_JSON`] in the report.
pub const CONTROLLER_NAME: &str = "project tanh 5-20-1 (examples/acc_controller.json)";
/// The project's 5-20-20-1 ReLU controller (`examples/acc_controller_relu.json`).
pub const RELU_CONTROLLER_JSON: &str = include_str!("../../../../examples/acc_controller_relu.json");
/// Where [`RELU_CONTROLLER_JSON`] comes from.
pub const RELU_CONTROLLER_PATH: &str = "examples/acc_controller_relu.json";
/// The name of [`RELU_CONTROLLER_JSON`] in the report.
pub const RELU_CONTROLLER_NAME: &str = "project ReLU 5-20-20-1 (examples/acc_controller_relu.json)";

/// The ACC system file with `controller`, or with the project's tanh controller without one.
pub fn system_file(controller: Option<Network>) -> Result<SystemFile> {
    let network = match controller {
        Some(network) => network,
        None => parse_json_network(CONTROLLER_JSON, CONTROLLER_PATH)?,
    };
    SystemFile::from_parts(SYSTEM_TOML, SYSTEM_PATH, network)
}

/// The project's ReLU controller, named for the report.
pub fn relu_controller() -> Result<Controller> {
    Ok(Controller {
        name: RELU_CONTROLLER_NAME.into(),
        network: parse_json_network(RELU_CONTROLLER_JSON, RELU_CONTROLLER_PATH)?,
    })
}
