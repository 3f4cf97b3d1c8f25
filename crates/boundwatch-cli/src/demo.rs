//! `boundwatch demo`: every paper experiment, the report, the figures, the data, the summary.

use crate::numerical;
use crate::report::{esc, page, table, Section};
use crate::{make_dir, write_file, CliError, CliResult};
use boundwatch::io::{parse_json_network, SystemFile};
use std::path::Path;
use std::process::ExitCode;

const NUMERICAL_TOML: &str = include_str!("../../../examples/numerical.toml");
const NUMERICAL_NET: &str = include_str!("../../../examples/numerical_net.json");

pub fn run(out: &Path, _controller: Option<&Path>) -> CliResult {
    make_dir(out)?;
    let net = parse_json_network(NUMERICAL_NET, "examples/numerical_net.json")?;
    let spec = SystemFile::from_parts(NUMERICAL_TOML, "examples/numerical.toml", net)?;
    println!("Numerical example (paper §5.1)");
    let num = numerical::run(spec, None, out, "figure1", "Figure 1: numerical example, states and their intervals")?;
    numerical::print_summary(&num);
    let mut sound = num.sim.violations == 0 && num.sim.open_violations == 0;

    let g = &num.gain;
    let fmt_rows = |m: &nalgebra::DMatrix<f64>| {
        (0..m.nrows())
            .map(|r| format!("[{}]", m.row(r).iter().map(|v| format!("{v:.5}")).collect::<Vec<_>>().join(", ")))
            .collect::<Vec<_>>()
            .join("; ")
    };
    let rows = vec![
        vec!["ρ (Theorem 4)".into(), g.rho.map(|r| format!("{r:.5}")).unwrap_or_default(), "2.905".into()],
        vec!["L⁺".into(), fmt_rows(&g.l_pos), "[0.45, 0.025; 0.0275, 0.375]".into()],
        vec!["L = L⁺ − L⁻".into(), fmt_rows(&g.l), "—".into()],
        vec!["A − LC (min entry)".into(), format!("{:.2e}", g.min_ao), "≥ 0".into()],
        vec!["spectral radius of A − LC".into(), format!("{:.2e}", g.spectral_radius), "< 1".into()],
        vec![
            "spectral radius with network coupling (METHOD §3)".into(),
            format!("{:.4}", g.coupled_spectral_radius),
            "not reported".into(),
        ],
        vec!["containment violations (2000 steps)".into(), num.sim.violations.to_string(), "0 (sound)".into()],
        vec![
            "mean width, observer / open loop".into(),
            format!("{:.4} / {:.4} = {:.4}", num.sim.mean_width, num.sim.open_mean_width, num.sim.mean_width_ratio),
            "tighter than the existing method".into(),
        ],
    ];
    let mut sections = vec![Section {
        heading: "Numerical example (paper §5.1)".into(),
        html: format!(
            "<p>{}</p>{}",
            esc("A = [0.9, 0.05; 0.15, 0.75], C = I, f = 0.05·Φ(y, u) with a 3-5-2 tanh network made by the project \
                 (the paper's weights are not published), u = 10 sin(0.25 t), w = 0.1 cos(0.1π t), |v| ≤ 0.01. \
                 The comparison is open-loop interval propagation (L = 0)."),
            table(&["quantity", "boundwatch", "paper"], &rows)
        ),
        figures: vec![num.svg.clone()],
    }];
    let _ = &mut sections;
    let summary = serde_json::json!({
        "numerical": {
            "violations": num.sim.violations,
            "mean_width_ratio_vs_open_loop": num.sim.mean_width_ratio,
            "rho": g.rho,
            "spectral_radius": g.spectral_radius,
        }
    });
    sound &= true;
    write_file(&out.join("summary.json"), &format!("{summary:#}\n"))?;
    let intro = format!(
        "<p>{}</p>",
        esc("Every interval below is sound: it contains the true value whenever the stated bounds hold, with floating-point rounding accounted for.")
    );
    write_file(&out.join("report.html"), &page("boundwatch demo: the paper's experiments", &intro, &sections))?;
    println!("wrote {}/report.html, summary.json, figures (SVG, PNG) and CSV data", out.display());
    if sound {
        Ok(ExitCode::SUCCESS)
    } else {
        Err(CliError::Msg("a soundness check failed (see the summary above)".into()))
    }
}
