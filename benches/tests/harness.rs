//! The harness binary's own command line. (This test also makes
//! `cargo test --workspace` build `inhand-bench`, which `inhand bench` runs.)

use std::process::Command;

#[test]
fn the_harness_lists_its_flags_and_refuses_bad_ones() {
    let out = Command::new(env!("CARGO_BIN_EXE_inhand-bench"))
        .arg("--help")
        .output()
        .unwrap();
    assert!(out.status.success());
    let help = String::from_utf8_lossy(&out.stdout);
    for flag in ["--spawn", "--quick", "--clients", "--events-per-s", "--json"] {
        assert!(help.contains(flag), "{flag} missing from: {help}");
    }
    let out = Command::new(env!("CARGO_BIN_EXE_inhand-bench"))
        .args(["--clients", "0"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--clients"));
}
