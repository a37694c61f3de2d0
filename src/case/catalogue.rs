//! Where cases come from: a file given by its path, a file in ./cases, or one of the shipped cases
//! built into the binary (with their data), so that `sphlab run dam_break` works from any folder
//! on a machine that has nothing but the binary. A file always wins over the built-in case of the
//! same name.

use super::{Case, CaseError};
use std::path::{Path, PathBuf};

/// The shipped cases, as they are in cases/ (the build embeds them).
const BUILT_IN: &[(&str, &str)] = &[
    ("dam_break", include_str!("../../cases/dam_break.toml")),
    (
        "dam_break_gate",
        include_str!("../../cases/dam_break_gate.toml"),
    ),
    (
        "dam_break_3d",
        include_str!("../../cases/dam_break_3d.toml"),
    ),
    (
        "dam_break_impact",
        include_str!("../../cases/dam_break_impact.toml"),
    ),
    (
        "dam_break_obstacle",
        include_str!("../../cases/dam_break_obstacle.toml"),
    ),
    ("diving_bell", include_str!("../../cases/diving_bell.toml")),
    (
        "diving_bell_air",
        include_str!("../../cases/diving_bell_air.toml"),
    ),
    (
        "drop_on_pool",
        include_str!("../../cases/drop_on_pool.toml"),
    ),
    (
        "floating_box",
        include_str!("../../cases/floating_box.toml"),
    ),
    (
        "floating_box_roll_decay",
        include_str!("../../cases/floating_box_roll_decay.toml"),
    ),
    (
        "floating_box_waves",
        include_str!("../../cases/floating_box_waves.toml"),
    ),
    (
        "sinking_cylinder",
        include_str!("../../cases/sinking_cylinder.toml"),
    ),
    ("sloshing", include_str!("../../cases/sloshing.toml")),
    ("still_water", include_str!("../../cases/still_water.toml")),
    ("wave_flume", include_str!("../../cases/wave_flume.toml")),
];

/// The files the shipped cases name, by the name they give them.
const BUILT_IN_DATA: &[(&str, &str)] = &[
    (
        "data/marin_2005/kleefsman_2005_water_heights.csv",
        include_str!("../../cases/data/marin_2005/kleefsman_2005_water_heights.csv"),
    ),
    (
        "data/marin_2005/kleefsman_2005_pressures.csv",
        include_str!("../../cases/data/marin_2005/kleefsman_2005_pressures.csv"),
    ),
    (
        "data/floating/moyo_greenhow_2000_cylinder_displacement.csv",
        include_str!("../../cases/data/floating/moyo_greenhow_2000_cylinder_displacement.csv"),
    ),
    (
        "data/floating/moyo_greenhow_2000_cylinder_velocity.csv",
        include_str!("../../cases/data/floating/moyo_greenhow_2000_cylinder_velocity.csv"),
    ),
    (
        "data/floating/ren_2015_floating_box_motion.csv",
        include_str!("../../cases/data/floating/ren_2015_floating_box_motion.csv"),
    ),
    (
        "data/koshizuka_oka_1996_front.csv",
        include_str!("../../cases/data/koshizuka_oka_1996_front.csv"),
    ),
    (
        "data/koshizuka_oka_1996_front_digitisation_b.csv",
        include_str!("../../cases/data/koshizuka_oka_1996_front_digitisation_b.csv"),
    ),
    (
        "data/martin_moyce_1952_front_a2.25in.csv",
        include_str!("../../cases/data/martin_moyce_1952_front_a2.25in.csv"),
    ),
    (
        "data/martin_moyce_1952_front_a1.125in.csv",
        include_str!("../../cases/data/martin_moyce_1952_front_a1.125in.csv"),
    ),
    (
        "data/buchner_2002/buchner_2002_pressure_P1.csv",
        include_str!("../../cases/data/buchner_2002/buchner_2002_pressure_P1.csv"),
    ),
    (
        "data/buchner_2002/buchner_2002_pressure_P2.csv",
        include_str!("../../cases/data/buchner_2002/buchner_2002_pressure_P2.csv"),
    ),
    (
        "data/buchner_2002/marrone_2011_delta_sph_P1.csv",
        include_str!("../../cases/data/buchner_2002/marrone_2011_delta_sph_P1.csv"),
    ),
    (
        "data/buchner_2002/marrone_2011_delta_sph_P2.csv",
        include_str!("../../cases/data/buchner_2002/marrone_2011_delta_sph_P2.csv"),
    ),
    (
        "data/decourcy_2024/decourcy_2024_pressure_6mm.csv",
        include_str!("../../cases/data/decourcy_2024/decourcy_2024_pressure_6mm.csv"),
    ),
    (
        "data/decourcy_2024/decourcy_2024_pressure_30mm.csv",
        include_str!("../../cases/data/decourcy_2024/decourcy_2024_pressure_30mm.csv"),
    ),
    (
        "data/decourcy_2024/decourcy_2024_pressure_60mm.csv",
        include_str!("../../cases/data/decourcy_2024/decourcy_2024_pressure_60mm.csv"),
    ),
    (
        "data/decourcy_2024/decourcy_2024_pressure_160mm.csv",
        include_str!("../../cases/data/decourcy_2024/decourcy_2024_pressure_160mm.csv"),
    ),
];

/// The folder that built-in cases appear to be in, in messages and results.
pub const BUILT_IN_FOLDER: &str = "(built in)";

/// Where a case comes from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Source {
    File(PathBuf),
    BuiltIn(&'static str),
}

impl Source {
    pub fn load(&self) -> Result<Case, CaseError> {
        match self {
            Source::File(path) => Case::load(path),
            Source::BuiltIn(name) => {
                let (_, text) = BUILT_IN
                    .iter()
                    .find(|(n, _)| n == name)
                    .expect("a Source::BuiltIn names a built-in case");
                let data: Vec<(String, String)> = BUILT_IN_DATA
                    .iter()
                    .map(|(f, t)| (f.to_string(), t.to_string()))
                    .collect();
                let path = Path::new(BUILT_IN_FOLDER).join(format!("{name}.toml"));
                Case::from_texts(&path, text, &data)
            }
        }
    }

    /// The file's path, or "built in".
    pub fn describe(&self) -> String {
        match self {
            Source::File(p) => p.display().to_string(),
            Source::BuiltIn(_) => "built in".to_string(),
        }
    }

    /// The name a user types for it: the file's stem, or the built-in case's name.
    pub fn stem(&self) -> String {
        match self {
            Source::File(p) => p
                .file_stem()
                .map_or_else(String::new, |s| s.to_string_lossy().into_owned()),
            Source::BuiltIn(name) => name.to_string(),
        }
    }
}

/// The names of the built-in cases.
pub fn built_in_names() -> Vec<&'static str> {
    BUILT_IN.iter().map(|(n, _)| *n).collect()
}

/// Finds the case a command line names: an existing file; else `cases_dir/ARG.toml`; else the
/// built-in case ARG. A name found nowhere is an error that says where it looked and suggests the
/// nearest name.
pub fn find(arg: &str, cases_dir: &Path) -> Result<Source, CaseError> {
    let path = PathBuf::from(arg);
    if path.is_file() {
        return Ok(Source::File(path));
    }
    let looks_like_path = arg.ends_with(".toml") || arg.contains('/') || arg.contains('\\');
    if !looks_like_path {
        let named = cases_dir.join(format!("{arg}.toml"));
        if named.is_file() {
            return Ok(Source::File(named));
        }
        if let Some((name, _)) = BUILT_IN.iter().find(|(n, _)| *n == arg) {
            return Ok(Source::BuiltIn(name));
        }
    }
    let mut known: Vec<String> = catalogue(cases_dir)
        .map(|c| c.iter().map(|(s, _)| s.stem()).collect())
        .unwrap_or_default();
    known.sort();
    known.dedup();
    let stem = path
        .file_stem()
        .map_or_else(|| arg.to_string(), |s| s.to_string_lossy().into_owned());
    let hint = nearest(&stem, &known).map_or(String::new(), |n| format!("; did you mean {n}?"));
    let message = if looks_like_path {
        format!("cannot read: no such file{hint}")
    } else {
        format!(
            "no such case: looked for the file {arg}, for {} and for a built-in case of that name \
             (built in: {}){hint}",
            cases_dir.join(format!("{arg}.toml")).display(),
            built_in_names().join(", ")
        )
    };
    Err(CaseError {
        file: path,
        field: String::new(),
        message,
    })
}

/// The cases a user can pick: the case files (`*.toml`) in `dir`, sorted by file name, then the
/// built-in cases that no file of the same name replaces; each loaded, or with why it does not
/// load. An error if `dir` exists but cannot be read; a missing `dir` lists the built-in cases.
pub fn catalogue(dir: &Path) -> std::io::Result<Vec<(Source, Result<Case, CaseError>)>> {
    let mut sources: Vec<Source> = match std::fs::read_dir(dir) {
        Ok(entries) => {
            let mut paths: Vec<PathBuf> = entries
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "toml"))
                .collect();
            paths.sort();
            paths.into_iter().map(Source::File).collect()
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Vec::new(),
        Err(e) => return Err(e),
    };
    for name in built_in_names() {
        if !sources.iter().any(|s| s.stem() == name) {
            sources.push(Source::BuiltIn(name));
        }
    }
    Ok(loaded(sources))
}

/// The built-in cases alone, loaded.
pub fn built_ins() -> Vec<(Source, Result<Case, CaseError>)> {
    loaded(built_in_names().into_iter().map(Source::BuiltIn).collect())
}

fn loaded(sources: Vec<Source>) -> Vec<(Source, Result<Case, CaseError>)> {
    sources
        .into_iter()
        .map(|s| {
            let case = s.load();
            (s, case)
        })
        .collect()
}

/// The known name closest to `name` by edit distance, if it is close enough to be a typo.
fn nearest(name: &str, known: &[String]) -> Option<String> {
    let limit = (name.chars().count() / 3).max(2);
    known
        .iter()
        .map(|k| (edit_distance(name, k), k))
        .filter(|(d, _)| *d <= limit)
        .min_by_key(|(d, _)| *d)
        .map(|(_, k)| k.clone())
}

/// Levenshtein distance.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diagonal = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let above = row[j + 1];
            row[j + 1] = (above + 1)
                .min(row[j] + 1)
                .min(diagonal + usize::from(ca != *cb));
            diagonal = above;
        }
    }
    row[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_built_in_case_loads_with_its_data() {
        for name in built_in_names() {
            let case = Source::BuiltIn(name).load().unwrap();
            assert_eq!(case.name(), name);
            // The same text as the file in cases/: the build embeds them.
            let file = std::fs::read_to_string(format!("cases/{name}.toml")).unwrap();
            assert_eq!(case.source, file);
            for r in &case.spec.references {
                assert!(case.data.iter().any(|(f, _)| f == &r.file), "{}", r.file);
            }
        }
    }

    #[test]
    fn names_resolve_to_files_first_then_built_ins_and_typos_get_a_suggestion() {
        let cases = Path::new("cases");
        assert_eq!(
            find("dam_break", cases).unwrap(),
            Source::File(cases.join("dam_break.toml"))
        );
        let nowhere = Path::new("/nonexistent/cases");
        assert_eq!(
            find("dam_break", nowhere).unwrap(),
            Source::BuiltIn("dam_break")
        );
        let e = find("dam_brake", nowhere).unwrap_err();
        assert!(
            e.message.contains("did you mean dam_break?"),
            "{}",
            e.message
        );
        assert!(
            e.message.contains("/nonexistent/cases/dam_brake.toml"),
            "{}",
            e.message
        );
        let e = find("no_such_case.toml", cases).unwrap_err();
        assert!(
            e.to_string().contains("no_such_case.toml: cannot read"),
            "{e}"
        );
        assert_eq!(edit_distance("sloshng", "sloshing"), 1);
        assert_eq!(nearest("xyz", &["sloshing".into()]), None);
    }

    #[test]
    fn the_catalogue_lists_files_then_the_built_ins_they_do_not_replace() {
        let all = catalogue(Path::new("/nonexistent/cases")).unwrap();
        let names: Vec<String> = all.iter().map(|(s, _)| s.stem()).collect();
        assert_eq!(names, built_in_names());
        let here = catalogue(Path::new("cases")).unwrap();
        assert!(here.iter().all(|(s, _)| matches!(s, Source::File(_))));
    }
}
