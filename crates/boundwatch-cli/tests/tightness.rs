//! The demo's tightness section end to end: the report has it, and every estimate contains the
//! exact hull (each ratio ≥ 1 up to the LPs' tolerance), on the demo's own streams.

use std::path::PathBuf;
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The demo's output directory: `BOUNDWATCH_DEMO_OUT` when set (CI points it at the output of
/// its own `demo` run, which has already exited successfully), else a fresh `demo --out` run
/// here (about a minute), whose stdout must have the tightness tables; true when it is this
/// test's own (to be removed).
fn demo_output() -> (PathBuf, bool) {
    if let Some(dir) = std::env::var_os("BOUNDWATCH_DEMO_OUT") {
        return (PathBuf::from(dir), false);
    }
    let out = std::env::temp_dir().join(format!("boundwatch-demo-tightness-{}", std::process::id()));
    let status = Command::new(env!("CARGO_BIN_EXE_boundwatch"))
        .args(["demo", "--out"])
        .arg(&out)
        .current_dir(root())
        .output()
        .expect("the binary runs");
    let stdout = String::from_utf8_lossy(&status.stdout);
    assert!(status.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&status.stderr));
    assert!(stdout.contains("Tightness (widths of the interval of x[K]"), "{stdout}");
    (out, true)
}

#[test]
#[ignore = "runs the whole demo (about a minute); CI runs it with --ignored on its own demo's output (BOUNDWATCH_DEMO_OUT)"]
fn demo_tightness_section_has_its_tables_and_every_ratio_is_at_least_one() {
    let (out, own) = demo_output();
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    let at = html.find("<h2>Tightness: the paper").expect("the report has the tightness section");
    let section = &html[at..html[at..].find("</section>").map_or(html.len(), |e| at + e)];
    assert!(section.matches("<table>").count() >= 4, "the widths tables and the isolation table");
    assert!(section.contains("exact hull") && section.contains("×)"), "widths with their ratios");
    assert!(section.contains("<svg"), "the bands figure");
    for f in ["figure_tightness.svg", "figure_tightness.png", "tightness_case1.csv"] {
        assert!(out.join(f).is_file(), "{f} written");
    }

    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("tightness.json")).unwrap()).unwrap();
    let ks: Vec<u64> = report["ks"].as_array().unwrap().iter().map(|k| k.as_u64().unwrap()).collect();
    assert_eq!(ks, [150, 400]);
    let tables = report["tables"].as_array().unwrap();
    assert_eq!(tables.len(), 3, "the numerical example, ACC Case 1 and Case 2");
    // the numerical example's network reads the state: no LP, said so
    for a in tables[0]["at"].as_array().unwrap() {
        assert!(a["hull"].is_null());
        assert!(a["hull_note"].as_str().unwrap().contains("not a linear program"));
        // the paper's observer, the estimator with the network's term as a box, with its linear
        // relaxation: the relaxation is never wider and narrower on some state
        let estimates = a["estimates"].as_array().unwrap();
        assert_eq!(estimates.len(), 3);
        let widths = |e: &serde_json::Value| -> Vec<f64> {
            e["widths"].as_array().unwrap().iter().map(|w| w.as_f64().unwrap()).collect()
        };
        let (boxed, relaxed) = (widths(&estimates[1]), widths(&estimates[2]));
        assert!(estimates[2]["name"].as_str().unwrap().contains("relaxed"), "{}", estimates[2]["name"]);
        assert!(relaxed.iter().zip(&boxed).all(|(r, b)| r <= &(b * (1.0 + 1e-9))), "{relaxed:?} {boxed:?}");
        assert!(relaxed.iter().zip(&boxed).any(|(r, b)| r < &(b * 0.99)), "{relaxed:?} {boxed:?}");
    }
    let mut ratios = 0;
    for t in &tables[1..] {
        let at = t["at"].as_array().unwrap();
        assert_eq!(at.len(), 2, "{}", t["case"]);
        for a in at {
            let hull = &a["hull"];
            let widths = hull["widths"].as_array().unwrap();
            assert_eq!(widths.len(), 6);
            assert!(widths.iter().all(|w| w.as_f64().unwrap() > 0.0), "{}: {hull}", t["case"]);
            for e in a["estimates"].as_array().unwrap() {
                assert_eq!(e["contains_hull"], true, "{}, K = {}: {}", t["case"], a["k"], e["name"]);
                let r = e["ratios"].as_array().unwrap();
                let tol = e["ratio_tolerance"].as_array().unwrap();
                for (r, tol) in r.iter().zip(tol) {
                    let (r, tol) = (r.as_f64().unwrap(), tol.as_f64().unwrap());
                    assert!(tol < 1e-2, "the hull's tolerance is small against its width ({tol})");
                    assert!(r >= 1.0 - tol, "{}, K = {}, {}: ratio {r}", t["case"], a["k"], e["name"]);
                    ratios += 1;
                }
            }
        }
    }
    // 2 K's × (6 states × 2 estimators nominal + 6 fault-tolerant)
    assert_eq!(ratios, 36);
    let isolation = report["isolation"].as_array().unwrap();
    assert_eq!(isolation.len(), 3);
    for run in isolation {
        assert_eq!(run["healthy_named"], 0, "{run}");
        assert_eq!(run["tolerant_violations"], 0, "{run}");
        assert!(run["tolerant_checks"].as_u64().unwrap() >= 30_000, "{run}");
        assert_eq!(run["faults"].as_array().unwrap().len(), 3);
    }
    if own {
        std::fs::remove_dir_all(&out).ok();
    }
}
