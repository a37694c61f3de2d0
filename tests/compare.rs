//! `sphlab compare` as a user runs it: the pictures and tables it writes, runs reused from the
//! cache with the same pictures, and clear errors for variants that cannot be compared.

mod common;

use std::path::{Path, PathBuf};
use std::process::Output;
use tiny_skia::Pixmap;

fn sphlab(args: &[&str]) -> Output {
    common::sphlab_command().args(args).output().unwrap()
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sphlab-compare-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn compare(out: &Path, cache: &Path, variants: &[&str]) -> Output {
    let mut args = vec![
        "compare",
        "dam_break",
        "--times",
        "0.05,0.1",
        "--width",
        "320",
        "--out",
        out.to_str().unwrap(),
        "--cache",
        cache.to_str().unwrap(),
    ];
    args.extend(variants);
    sphlab(&args)
}

#[test]
fn compare_writes_its_pictures_and_reuses_its_runs() {
    let dir = scratch("vary");
    let (out, cache) = (dir.join("out"), dir.join("cache"));
    let variants = ["--vary", "density_diffusion=on,off", "--dx", "0.0146"];
    let first = compare(&out, &cache, &variants);
    let err = String::from_utf8_lossy(&first.stderr);
    assert!(first.status.success(), "{err}");
    for f in [
        "compare.png",
        "outlines.png",
        "front.png",
        "study.csv",
        "study.md",
    ] {
        assert!(out.join(f).exists(), "{f} missing: {err}");
    }
    // Two columns of 320 px beside the colour bar; a header and two rows of panels.
    let grid = Pixmap::load_png(out.join("compare.png")).unwrap();
    assert!((780..=820).contains(&grid.width()), "{}", grid.width());
    assert!(grid.height() > 2 * 250, "{}", grid.height());
    // Both variants' curves on the front chart: the legend names them.
    let md = std::fs::read_to_string(out.join("study.md")).unwrap();
    assert!(md.contains("density_diffusion = off"), "{md}");
    let pictures = |d: &Path| {
        ["compare.png", "outlines.png", "front.png"].map(|f| std::fs::read(d.join(f)).unwrap())
    };
    let before = pictures(&out);
    // Again: both runs come from the cache, with their snapshots, and draw the same pictures.
    let again = compare(&out, &cache, &variants);
    let err = String::from_utf8_lossy(&again.stderr);
    assert!(again.status.success(), "{err}");
    assert_eq!(err.matches("reused from").count(), 2, "{err}");
    assert!(
        before == pictures(&out),
        "the cached runs drew other pictures"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn variants_that_cannot_be_compared_are_one_line_errors() {
    let dir = scratch("bad");
    let (out, cache) = (dir.join("out"), dir.join("cache"));
    for (variants, needle) in [
        (vec![], "needs variants"),
        (vec!["--dx-list", "0.0146"], "needs variants"),
        (vec!["--vary", "colour=red,blue"], "unknown knob"),
        (
            vec!["--crop", "5,6,0,1", "--dx-list", "0.0146,0.0073"],
            "outside the tank",
        ),
        (vec!["--view", "dots", "--dx-list", "0.0146,0.0073"], "dots"),
    ] {
        let o = compare(&out, &cache, &variants);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{variants:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{variants:?}: {err}");
        assert!(err.contains(needle), "{variants:?}: {err}");
    }
    // Case files of different tanks cannot share a picture.
    let o = sphlab(&["compare", "--cases", "dam_break,sloshing"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("same tank"), "{err}");
    assert!(!out.exists(), "nothing is written for a bad command line");
}

#[test]
fn two_case_files_of_one_tank_are_compared() {
    let dir = scratch("cases");
    let out = dir.join("out");
    let o = sphlab(&[
        "compare",
        "--cases",
        "dam_break,dam_break_gate",
        "--dx",
        "0.0146",
        "--times",
        "0.05",
        "--width",
        "320",
        "--out",
        out.to_str().unwrap(),
        "--cache",
        dir.join("cache").to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    // One column per file; the gate's run is another run than the instant release's.
    let grid = Pixmap::load_png(out.join("compare.png")).unwrap();
    assert!((780..=820).contains(&grid.width()), "{}", grid.width());
    let md = std::fs::read_to_string(out.join("study.md")).unwrap();
    assert!(md.contains("dam_break_gate (dx = 0.0146 m)"), "{md}");
    assert_eq!(err.matches("fluid particles").count(), 2, "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
