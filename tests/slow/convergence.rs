//! `heterosph convergence` on a tiny spacing study (three spacings a factor 2 apart, a larger time
//! step and the other kernel): one table row per run with its cost and errors against the finest
//! run, the Richardson section, the cheapest run within 2 %, a PNG of its size, and a rerun that
//! rewrites only its own section.

use crate::support::{heterosph, repo_path, temp_dir};
use heterosph::export::convergence::{self, BEGIN, END};

#[test]
fn convergence_writes_the_speed_accuracy_table_between_its_markers() {
    let dir = temp_dir("convergence");
    let campaign = dir.join("tiny.toml");
    // The paper target's rod through a 100 x 100 x 60 mm block, 3 to 12 particles deep (75 to 4,800
    // particles), each run until the rod's fate is known; G_F 200 J/m^2 keeps the 20 mm crack band
    // below the snap-back limit (14.6 mm at the paper's 83.25).
    std::fs::write(
        &campaign,
        format!(
            "name = \"tiny-convergence\"\nscene = {:?}\n[set]\n\"block.size_m\" = [0.1, 0.1, 0.06]\n\
             \"material.concrete.fracture_energy_j_m2\" = 200.0\n\"numerics.stop\" = \"residual_velocity\"\n\
             \"numerics.end_time_s\" = 4e-4\n\"numerics.output_interval_s\" = 2e-6\n[zip]\n\
             \"block.spacing_m\" = [0.005, 0.01, 0.02, 0.01, 0.01]\n\
             \"numerics.dt_safety\" = [0.1, 0.1, 0.1, 0.2, 0.1]\n\
             \"numerics.kernel\" = [\"cubic_spline\", \"cubic_spline\", \"cubic_spline\", \"cubic_spline\", \"wendland_c2\"]\n",
            repo_path("campaigns/scenes/paper-target.toml").display().to_string()
        ),
    )
    .unwrap();
    let out = dir.join("out");
    let run = heterosph().args(["submit", "--threads", "2", "--out"]).arg(&out).arg(&campaign).output().unwrap();
    assert_eq!(run.status.code(), Some(0), "{}", String::from_utf8_lossy(&run.stderr));
    let markdown = dir.join("SPEED_VS_ERROR.md");
    std::fs::write(&markdown, format!("# Before\n\n{BEGIN}\nold table\n{END}\n\n## After\nkept\n")).unwrap();
    let write = || {
        let made = heterosph()
            .arg("convergence")
            .arg(&out)
            .arg("--out")
            .arg(&markdown)
            .arg("--picture")
            .arg(dir.join("front.png"))
            .args(["--picture-link", "front.png"])
            .output()
            .unwrap();
        assert_eq!(made.status.code(), Some(0), "{}", String::from_utf8_lossy(&made.stderr));
        std::fs::read_to_string(&markdown).unwrap()
    };
    let text = write();
    println!("{text}");
    assert!(text.starts_with("# Before\n\n") && text.ends_with("\n\n## After\nkept\n"), "{text}");
    assert!(!text.contains("old table"));
    assert!(text.contains("5 of 5 jobs ok, 0 failed, 0 pending"), "{text}");
    assert!(text.contains("the finest run (5.000 mm, cubic spline, C 0.1)"), "{text}");
    // One row per run; the reference's errors are zero, and it is on the front (nothing beats it).
    let is_run = |l: &&str| ["| 5.000 |", "| 10.000 |", "| 20.000 |"].iter().any(|p| l.starts_with(p));
    assert_eq!(text.lines().filter(is_run).count(), 5, "{text}");
    let reference = text.lines().find(|l| l.starts_with("| 5.000 |")).unwrap();
    assert!(reference.contains("| +0.00 % |") && reference.ends_with("| projectile_exited | yes |"), "{reference}");
    assert!(text.contains("| 10.000 | Wendland C2 | 0.1 | 600 |"), "{text}");
    assert!(text.contains("| 10.000 | cubic spline | 0.2 | 600 |"), "{text}");
    // The three cubic-spline spacings at C 0.1 are a factor 2 apart: a Richardson row for each
    // quantity, an estimate or the reason there is none.
    for quantity in
        ["| V_r (m/s) |", "| damaged fraction |", "| damaged volume / spacing (m^2) |", "| asymmetry (smoothed) |"]
    {
        assert!(text.contains(quantity), "no Richardson row {quantity:?} in\n{text}");
    }
    // The runs within 2 % of the converged value, as the table gives their V_r: the count the text
    // states, and the run it names among them.
    let converged: f64 = text
        .split("Converged residual velocity: ")
        .nth(1)
        .and_then(|rest| rest.split(' ').next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no converged residual velocity in\n{text}"));
    let within: Vec<String> = text
        .lines()
        .filter(is_run)
        .filter_map(|l| {
            let cells: Vec<&str> = l.split('|').map(str::trim).collect();
            let residual: f64 = cells[9].parse().unwrap();
            ((residual / converged - 1.0).abs() <= 0.02)
                .then(|| format!("{} mm, {}, C {}", cells[1], cells[2], cells[3]))
        })
        .collect();
    if within.is_empty() {
        assert!(text.contains("**No run is within 2 % of it.**"), "{text}");
    } else {
        assert!(text.contains(&format!("runs within it: {} of 5.", within.len())), "{within:?} in\n{text}");
        let named = within.iter().any(|label| text.contains(&format!("within 2 % of it: {label}**")));
        assert!(named, "{within:?} in\n{text}");
    }
    let file = std::fs::File::open(dir.join("front.png")).unwrap();
    let info = png::Decoder::new(std::io::BufReader::new(file)).read_info().unwrap().info().clone();
    assert_eq!((info.width, info.height), convergence::PLOT_SIZE);
    // A rerun from the same committed results writes the same section.
    assert_eq!(write(), text);
}
