//! `heterosph convergence` on a tiny spacing study (three spacings a factor 2 apart, a larger time
//! step and the other kernel): one table row per run with its cost and errors against the finest
//! run, the Richardson section, the cheapest run within 2 %, a PNG of its size, and a rerun that
//! rewrites only its own section.

use crate::support::{heterosph, temp_dir};

#[test]
fn a_results_directory_without_a_plan_is_refused_naming_it() {
    let dir = temp_dir("convergence-empty");
    let made = heterosph().arg("convergence").arg(&dir).arg("--out").arg(dir.join("x.md")).output().unwrap();
    assert_ne!(made.status.code(), Some(0));
    let stderr = String::from_utf8_lossy(&made.stderr);
    assert!(stderr.contains("plan.json"), "{stderr}");
}
