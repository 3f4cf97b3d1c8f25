//! The runtime's records in the exact form of examples/c/plan_monitor.c: `runtime_records
//! SYSTEM_FILE CSV` runs `boundwatch monitor`'s runtime over the CSV (the same rules for rows)
//! and prints one line per record with every double as its 16 hex digits, so that a C plan's
//! output can be compared with `cmp`. With `[faults]` each line has the bank's fields too (the
//! form of plan_bank_monitor): the tolerant interval, faults, suspects and exclusions per unit,
//! refuted hypotheses, the assumption and degraded flags, and every hypothesis's interval.

use boundwatch::config::SystemFile;
use boundwatch::design::design;
use boundwatch::interval::Intervals;
use boundwatch::monitor::Verdict;
use boundwatch::runtime::csv::collect_stream;
use boundwatch::runtime::Runtime;
use std::fmt::Write;
use std::process::ExitCode;

fn intervals(out: &mut String, name: &str, v: Intervals<'_>) {
    let _ = write!(out, " {name}=");
    for (i, (lo, hi)) in v.lower().iter().zip(v.upper()).enumerate() {
        let sep = if i > 0 { "," } else { "" };
        let _ = write!(out, "{sep}{:016x}:{:016x}", lo.to_bits(), hi.to_bits());
    }
}

fn flags(out: &mut String, name: &str, v: impl IntoIterator<Item = bool>) {
    let _ = write!(out, " {name}=");
    out.extend(v.into_iter().map(|f| if f { '1' } else { '0' }));
}

fn run(file: &str, csv: &str) -> Result<String, String> {
    let spec = SystemFile::load(std::path::Path::new(file), None).map_err(|e| e.to_string())?;
    let gain = design(&spec.model, &spec.design).map_err(|e| e.to_string())?;
    let runtime = Runtime::from_system_file(&spec, &gain).map_err(|e| e.to_string())?;
    let input = std::fs::File::open(csv).map_err(|e| format!("{csv}: {e}"))?;
    let (records, _) = collect_stream(runtime, std::io::BufReader::new(input)).map_err(|e| e.to_string())?;
    let bank = spec.faults.is_some();
    let mut out = String::new();
    for c in &records {
        let r = &c.record;
        let _ = write!(out, "{}", r.index());
        intervals(&mut out, "x", r.x());
        intervals(&mut out, "x_pred", r.x_pred());
        intervals(&mut out, "y", r.y());
        intervals(&mut out, "y_pred", r.y_pred());
        if let Some(tolerant) = r.x_tolerant().filter(|_| bank) {
            intervals(&mut out, "x_tolerant", tolerant);
            flags(&mut out, "faults", r.fault_flags().iter().copied());
            flags(&mut out, "suspects", r.suspect_flags().iter().copied());
            flags(&mut out, "excluded", r.excluded_flags().iter().copied());
            flags(&mut out, "refuted", r.hypotheses().map(|h| h.refuted));
            let _ = write!(out, " assumption={} degraded={}", u8::from(r.assumption_refuted()), u8::from(r.degraded()));
        } else {
            flags(&mut out, "faults", r.fault_flags().iter().copied());
        }
        out.push_str(" now=");
        out.extend(r.verdict_values().iter().map(|v| match v {
            Verdict::Safe => '0',
            Verdict::Unknown => '1',
            Verdict::Unsafe => '2',
        }));
        flags(&mut out, "alerts", r.alert_flags().iter().copied());
        if bank {
            for (h, hypothesis) in r.hypotheses().enumerate() {
                intervals(&mut out, &format!("h{h}"), hypothesis.x);
            }
        }
        out.push('\n');
    }
    Ok(out)
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [file, csv] = args.as_slice() else {
        eprintln!("usage: runtime_records SYSTEM_FILE CSV");
        return ExitCode::from(2);
    };
    match run(file, csv) {
        Ok(text) => {
            print!("{text}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("{e}");
            ExitCode::FAILURE
        }
    }
}
