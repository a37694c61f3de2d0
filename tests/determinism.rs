//! Gather-style parallel loops: the same numbers bit for bit on 1 and 2 threads.

mod common;

#[test]
fn one_and_two_threads_write_identical_probes() {
    let base = std::env::temp_dir().join(format!("sphlab_threads_{}", std::process::id()));
    let mut outputs = Vec::new();
    for threads in ["1", "2"] {
        let dir = base.join(threads);
        let status = common::sphlab_command()
            .args([
                "run",
                "cases/dam_break.toml",
                "--dx",
                "0.0073",
                "--until",
                "0.15",
            ])
            .args(["--threads", threads, "--out", dir.to_str().unwrap()])
            .status()
            .unwrap();
        assert!(status.success());
        outputs.push(std::fs::read(dir.join("probes.csv")).unwrap());
    }
    assert!(
        outputs[0].len() > 1000,
        "probes.csv too short to mean anything"
    );
    assert!(
        outputs[0] == outputs[1],
        "probes.csv differs between 1 and 2 threads"
    );
    std::fs::remove_dir_all(base).ok();
}
