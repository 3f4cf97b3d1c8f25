//! One record schema: the JSON-lines writer and docs/system-file.md name exactly the fields of
//! `RECORD_FIELDS`, in its order (the Python binding's record is checked by its own tests
//! against the same list).

use boundwatch::config::SystemFile;
use boundwatch::design::design;
use boundwatch::runtime::jsonl::JsonLines;
use boundwatch::runtime::{record_field_names, Presence, Record, Runtime, RECORD_FIELDS, SHIELD_FIELDS};
use std::path::Path;

fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

fn acc() -> SystemFile {
    SystemFile::load(&root().join("examples/acc.toml"), None).expect("acc.toml loads")
}

/// The top-level keys of one JSON line, in the order written.
fn keys_in_order(line: &str) -> Vec<String> {
    let value: serde_json::Value = serde_json::from_str(line).expect("a record is JSON");
    let object = value.as_object().expect("a record is an object");
    let mut keys: Vec<(usize, String)> = object
        .keys()
        .map(|k| {
            let at = line.find(&format!("{}:", serde_json::to_string(k).unwrap())).expect("key in the text");
            (at, k.clone())
        })
        .collect();
    keys.sort();
    keys.into_iter().map(|(_, k)| k).collect()
}

fn written(writer: &mut JsonLines, record: &Record) -> String {
    let mut out = Vec::new();
    writer.write_record(&mut out, record, None);
    String::from_utf8(out).unwrap()
}

#[test]
fn the_json_writer_writes_exactly_the_schema_in_its_order() {
    let spec = acc();
    let gain = design(&spec.model, &spec.design).unwrap();
    let y = [50.0, 20.0, 0.0, 10.0, 20.0, 0.0];
    // nominal (no bank): the file without [faults]
    let mut nominal_spec = spec.clone();
    nominal_spec.faults = None;
    let mut nominal = Runtime::from_system_file(&nominal_spec, &gain).unwrap();
    let mut writer = JsonLines::new(&nominal);
    let line = written(&mut writer, nominal.update(0.0, &y, None).unwrap());
    assert_eq!(keys_in_order(&line), record_field_names(false, false).collect::<Vec<_>>(), "{line}");
    // a gap of two periods: index and missed say so
    let ts = spec.model.ts;
    let line = written(&mut writer, nominal.update(3.0 * ts, &y, None).unwrap());
    let value: serde_json::Value = serde_json::from_str(&line).unwrap();
    assert_eq!((value["index"].as_u64(), value["missed"].as_u64()), (Some(3), Some(2)), "{line}");
    // the bank, with and without a shielded sample
    let mut bank = Runtime::from_system_file(&spec, &gain).unwrap();
    let mut writer = JsonLines::new(&bank);
    let line = written(&mut writer, bank.update(0.0, &y, None).unwrap());
    assert_eq!(keys_in_order(&line), record_field_names(true, false).collect::<Vec<_>>(), "{line}");
    let line = written(&mut writer, bank.update_shielded(ts, &y, None, &[0.0]).unwrap());
    assert_eq!(keys_in_order(&line), record_field_names(true, true).collect::<Vec<_>>(), "{line}");
    let value: serde_json::Value = serde_json::from_str(&line).unwrap();
    let shield: Vec<&str> = value["shield"].as_object().unwrap().keys().map(String::as_str).collect();
    let mut expected = SHIELD_FIELDS.to_vec();
    expected.sort_unstable();
    assert_eq!(shield, expected);
}

#[test]
fn the_system_file_doc_lists_exactly_the_schema() {
    let text = std::fs::read_to_string(root().join("docs/system-file.md")).unwrap();
    let start = text.find("| field | when | what |").expect("the record table");
    let mut documented = Vec::new();
    for row in text[start..].lines().skip(2).take_while(|l| l.starts_with('|')) {
        let cells: Vec<&str> = row.split('|').map(str::trim).collect();
        let when = match cells[2] {
            "always" => Presence::Always,
            "bank" => Presence::Bank,
            "shield" => Presence::Shield,
            other => panic!("unknown presence {other:?} in {row}"),
        };
        for name in cells[1].split(',') {
            documented.push((name.trim().trim_matches('`').to_string(), when));
        }
    }
    let schema: Vec<(String, Presence)> = RECORD_FIELDS.iter().map(|f| (f.name.to_string(), f.presence)).collect();
    assert_eq!(documented, schema);
}
