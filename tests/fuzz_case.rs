//! Property test over the case parser and set-up: any edit of a shipped case file, however
//! malformed, is either rejected with an error naming the file or builds a simulation that can
//! take a few steps. Nothing may panic (a panic fails the property).

mod common;

use proptest::prelude::*;
use sphlab::case::Case;
use std::sync::atomic::{AtomicUsize, Ordering};

const CASES: [&str; 4] = ["dam_break", "dam_break_obstacle", "sloshing", "still_water"];

/// Values that break things: wrong types, signs, zeros, huge and tiny numbers, non-numbers.
fn value() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<f64>().prop_map(|v| format!("{v:?}")),
        (-2.0f64..2.0).prop_map(|v| format!("{v}")),
        Just("0".to_string()),
        Just("-0.0".to_string()),
        Just("1e300".to_string()),
        Just("1e-300".to_string()),
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("\"text\"".to_string()),
        Just("true".to_string()),
        Just("[]".to_string()),
        Just("[1.0]".to_string()),
        Just("[0.5, 0.1]".to_string()),
        Just("[-1.0, 1e9]".to_string()),
        Just("{}".to_string()),
        any::<i64>().prop_map(|v| v.to_string()),
    ]
}

#[derive(Debug, Clone)]
enum Edit {
    /// Replace the value of the n-th `key = value` line.
    Value(usize, String),
    /// Delete the n-th line.
    Delete(usize),
    /// Duplicate the n-th line.
    Duplicate(usize),
    /// Cut the file at byte n (a truncated save).
    Truncate(usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        4 => (any::<usize>(), value()).prop_map(|(n, v)| Edit::Value(n, v)),
        1 => any::<usize>().prop_map(Edit::Delete),
        1 => any::<usize>().prop_map(Edit::Duplicate),
        1 => any::<usize>().prop_map(Edit::Truncate),
    ]
}

fn apply(text: &str, edit: &Edit) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    if lines.is_empty() {
        return text.to_string();
    }
    match edit {
        Edit::Value(n, v) => {
            let assignments: Vec<usize> = (0..lines.len())
                .filter(|&i| lines[i].contains(" = ") && !lines[i].trim_start().starts_with('#'))
                .collect();
            let Some(&i) = assignments.get(n % assignments.len().max(1)) else {
                return text.to_string();
            };
            let key = lines[i].split(" = ").next().unwrap().to_string();
            lines[i] = format!("{key} = {v}");
        }
        Edit::Delete(n) => {
            let i = n % lines.len();
            lines.remove(i);
        }
        Edit::Duplicate(n) => {
            let i = n % lines.len();
            let line = lines[i].clone();
            lines.insert(i, line);
        }
        Edit::Truncate(n) => {
            let mut cut = n % text.len();
            while !text.is_char_boundary(cut) {
                cut -= 1;
            }
            return text[..cut].to_string();
        }
    }
    lines.join("\n")
}

static FILES: AtomicUsize = AtomicUsize::new(0);

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    #[test]
    fn malformed_cases_never_panic(which in 0..CASES.len(), edits in prop::collection::vec(edit(), 1..4)) {
        let path = common::case_path(CASES[which]);
        let original = std::fs::read_to_string(&path).unwrap();
        let data = path.parent().unwrap().join("data");
        let mut text = original.replace("file = \"data/", &format!("file = \"{}/", data.display()));
        for e in &edits {
            text = apply(&text, e);
        }
        let dir = std::env::temp_dir().join(format!("sphlab_fuzz_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join(format!("case_{}.toml", FILES.fetch_add(1, Ordering::Relaxed)));
        std::fs::write(&file, &text).unwrap();
        match Case::load(&file) {
            Err(e) => {
                let message = e.to_string();
                prop_assert!(message.contains(file.to_str().unwrap()), "{message}");
                prop_assert!(!message.contains('\n'), "one line: {message}");
            }
            Ok(case) => {
                // Accepted: it must set up and step (a coarse copy, to keep the test fast).
                let coarse = case.with_dx(0.02);
                if let Ok(case) = coarse {
                    let mut sim = case.build();
                    for _ in 0..3 {
                        sim.step();
                    }
                }
            }
        }
        std::fs::remove_file(&file).ok();
    }
}
