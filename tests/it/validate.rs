//! `heterosph validate` on a tiny campaign over two striking velocities: the table holds both,
//! the picture is a PNG of its size, the text around the generated part survives a rerun, and bad
//! experiment files are refused with the file, line and what was expected.

use crate::support::{heterosph, repo_path, temp_dir};
use heterosph::export::validation::{self, BEGIN, END};

#[test]
fn validate_writes_the_comparison_between_its_markers() {
    let dir = temp_dir("validate");
    let campaign = dir.join("tiny.toml");
    // The paper target at 10 mm, 200 x 200 x 50 mm: a fast rod that perforates and a slow one still
    // inside at the end time (its nose has not reached the particle columns), homogeneous and random
    // x 2 seeds; each run stops as soon as the rod's fate is known.
    std::fs::write(
        &campaign,
        format!(
            "name = \"tiny-validation\"\nmaster_seed = 3\nreplicates = 2\nscene = {:?}\n[set]\n\
             \"block.spacing_m\" = 0.01\n\"block.size_m\" = [0.2, 0.2, 0.05]\n\"numerics.end_time_s\" = 4e-4\n\
             \"numerics.output_interval_s\" = 2e-6\n\"numerics.stop\" = \"residual_velocity\"\n\
             \"heterogeneity.distribution\" = \"uniform\"\n\"heterogeneity.amplitude\" = 0.2\n\
             [grid]\nfield = [\"homogeneous\", \"random\"]\n[zip]\n\"projectile.speed_m_s\" = [500.0, 40.0]\n",
            repo_path("campaigns/scenes/paper-target.toml").display().to_string()
        ),
    )
    .unwrap();
    let out = dir.join("out");
    let run = heterosph().args(["submit", "--out"]).arg(&out).arg(&campaign).output().unwrap();
    assert_eq!(run.status.code(), Some(0), "{}", String::from_utf8_lossy(&run.stderr));
    let markdown = dir.join("VALIDATION.md");
    std::fs::write(&markdown, format!("# Before\n\n{BEGIN}\nold table\n{END}\n\n## After\nkept\n")).unwrap();
    let validate = || {
        let made = heterosph()
            .arg("validate")
            .arg(&out)
            .arg("--experiment")
            .arg(repo_path("tests/fixtures/validation/two-points.csv"))
            .arg("--convergence")
            .arg(&out)
            .arg("--out")
            .arg(&markdown)
            .arg("--picture")
            .arg(dir.join("v.png"))
            .args(["--picture-link", "v.png"])
            .output()
            .unwrap();
        assert_eq!(made.status.code(), Some(0), "{}", String::from_utf8_lossy(&made.stderr));
        std::fs::read_to_string(&markdown).unwrap()
    };
    let text = validate();
    println!("{text}");
    assert!(text.starts_with("# Before\n\n") && text.ends_with("\n\n## After\nkept\n"), "{text}");
    assert!(!text.contains("old table"));
    assert!(
        text.contains("4 of 8 jobs ok, 4 with the rod still inside at the end time, 0 failed, 0 pending"),
        "{text}"
    );
    // One row per striking velocity with an experiment or a decided run (the experiment's 150 has no
    // simulation; the 40 m/s runs are undecided, listed by name, and no number is made up for them).
    for row in ["| 150 | 0 | pending |", "| 500 | 400 |"] {
        assert!(text.contains(row), "no row {row:?} in\n{text}");
    }
    assert!(!text.contains("| 40 |"), "{text}");
    let undecided = text.split("Jobs whose rod was still inside at the end time").nth(1).expect("the undecided list");
    assert_eq!(undecided.matches("at 40 m/s)").count(), 4, "{text}");
    // The 500 m/s rod perforates in every run.
    assert!(text.contains("| 2 of 2 |"), "{text}");
    assert!(text.contains("| experiment | no fit: 1 perforating striking velocity"), "{text}");
    assert!(text.contains("Convergence"), "{text}");
    let file = std::fs::File::open(dir.join("v.png")).unwrap();
    let info = png::Decoder::new(std::io::BufReader::new(file)).read_info().unwrap().info().clone();
    assert_eq!((info.width, info.height), validation::PLOT_SIZE);
    // Rerunning rewrites the same section.
    assert_eq!(validate(), text);
}

#[test]
fn bad_experiment_files_are_refused_with_file_line_and_expectation() {
    let dir = temp_dir("validate-bad");
    let cases = [
        ("speed,vr\n300,0\n", "the header must be \"striking_velocity_m_s,residual_velocity_m_s\""),
        ("striking_velocity_m_s,residual_velocity_m_s\n300,zero\n", ":2: expected two numbers"),
        ("striking_velocity_m_s,residual_velocity_m_s\n300,-5\n", ":2: expected two numbers, a positive striking"),
        ("striking_velocity_m_s,residual_velocity_m_s\n300,0,1\n", ":2: expected two numbers"),
        ("# only a comment\nstriking_velocity_m_s,residual_velocity_m_s\n", "no data rows"),
    ];
    for (k, (text, expected)) in cases.iter().enumerate() {
        let path = dir.join(format!("bad-{k}.csv"));
        std::fs::write(&path, text).unwrap();
        let message = format!("{:#}", validation::read_experiment(&path).unwrap_err());
        assert!(message.contains(&path.display().to_string()) && message.contains(expected), "{message}");
    }
    let points = validation::read_experiment(&repo_path("campaigns/validation/hanchak1992_48mpa.csv")).unwrap();
    assert_eq!(points.len(), 7);
    assert_eq!(points[0], (301.0, 0.0));
}
