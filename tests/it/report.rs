//! `heterosph report` on a tiny campaign: every picture is a valid PNG of its size with something
//! drawn on it, and report.md shows each picture, the statistics table and every job.

use crate::support::repo_path;
use heterosph::export::report;
use std::path::Path;
use std::process::Command;

fn heterosph() -> Command {
    Command::new(env!("CARGO_BIN_EXE_heterosph"))
}

/// Decodes a PNG fully; returns its size and the number of distinct colours.
fn decode_png(path: &Path) -> ((u32, u32), usize) {
    let file = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut reader = png::Decoder::new(std::io::BufReader::new(file)).read_info().unwrap();
    let mut pixels = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut pixels).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let channels = info.color_type.samples();
    let colours: std::collections::BTreeSet<&[u8]> = pixels[..info.buffer_size()].chunks_exact(channels).collect();
    ((info.width, info.height), colours.len())
}

#[test]
fn report_draws_every_picture_of_a_tiny_campaign() {
    let dir = std::env::temp_dir().join(format!("heterosph-report-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    // The coarse paper target (10 mm, 20 us): two field types x 2 replicates, well under a second a job.
    let path = dir.join("tiny.toml");
    std::fs::write(
        &path,
        format!(
            "name = \"tiny\"\nmaster_seed = 11\nreplicates = 2\nscene = {:?}\n[set]\n\"block.spacing_m\" = 0.01\n\
             \"numerics.end_time_s\" = 2e-5\n\"numerics.output_interval_s\" = 1e-6\n\
             \"heterogeneity.distribution\" = \"uniform\"\n\"heterogeneity.amplitude\" = 0.2\n\
             [grid]\nfield = [\"homogeneous\", \"random\"]\n",
            repo_path("campaigns/scenes/paper-target.toml").display().to_string()
        ),
    )
    .unwrap();
    let out = dir.join("out");
    let run = heterosph().args(["submit", "--out"]).arg(&out).arg(&path).output().unwrap();
    assert_eq!(run.status.code(), Some(0), "{}", String::from_utf8_lossy(&run.stderr));
    let made = heterosph().arg("report").arg(&out).output().unwrap();
    assert_eq!(made.status.code(), Some(0), "{}", String::from_utf8_lossy(&made.stderr));
    let expected = [
        ("velocity.png", report::VELOCITY_SIZE),
        ("residual_velocity.png", report::RESIDUAL_SIZE),
        ("symmetry_damage_boxplots.png", report::BOX_SIZE),
        ("damage_homogeneous.png", report::DAMAGE_SIZE),
        ("damage_random.png", report::DAMAGE_SIZE),
        ("mass_factor_homogeneous.png", report::MASS_FACTOR_SIZE),
        ("mass_factor_random.png", report::MASS_FACTOR_SIZE),
    ];
    let pictures: Vec<String> = std::fs::read_dir(out.join("report"))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.ends_with(".png"))
        .collect();
    assert_eq!(pictures.len(), expected.len(), "{pictures:?}: no temporary or extra pictures");
    for (file, size) in expected {
        let (got, colours) = decode_png(&out.join("report").join(file));
        assert_eq!(got, size, "{file}");
        // Text, axes and data in several colours: not a blank canvas (white and black alone are 2).
        assert!(colours > 20, "{file}: only {colours} colours");
    }
    let md = std::fs::read_to_string(out.join("report/report.md")).unwrap();
    for (file, _) in expected {
        assert!(md.contains(&format!("]({file})")), "report.md does not show {file}");
    }
    // One table per metric. The tiny runs end with the rod still inside: V_r is not known, and the
    // damage is.
    let section = |metric: &str| md.split(&format!("### {metric}\n")).nth(1).map(|s| s.split("### ").next().unwrap());
    assert!(section("damaged_fraction_1").is_some_and(|s| s.contains("| random |  | 2 |")), "{md}");
    assert!(section("residual_velocity_m_s").is_none(), "{md}");
    // Without a null group the report says that no difference can be told from the discretisation's.
    assert!(md.contains("**No null group**"), "{md}");
    let plan = heterosph::campaign::results::read_plan(&out).unwrap();
    for job in &plan.jobs {
        assert!(md.contains(&format!("| {} | {} | {} |", job.index, job.id, job.field)), "job {} missing", job.id);
    }
    // A directory without results is refused, naming it.
    let empty = dir.join("empty");
    let refused = heterosph().arg("report").arg(&empty).output().unwrap();
    assert_eq!(refused.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&refused.stderr).contains(&empty.join("plan.json").display().to_string()));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The report groups as the statistics do, field type x grid point: two striking speeds are two
/// groups with their own pictures and rows, never one band over both.
#[test]
fn report_draws_each_grid_point_apart() {
    let dir = std::env::temp_dir().join(format!("heterosph-report-grid-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("speeds.toml");
    std::fs::write(
        &path,
        format!(
            "name = \"speeds\"\nmaster_seed = 11\nreplicates = 1\nscene = {:?}\n[set]\n\"block.spacing_m\" = 0.01\n\
             \"numerics.end_time_s\" = 2e-5\n[grid]\nfield = [\"homogeneous\"]\n\"projectile.speed_m_s\" = [300.0, 700.0]\n",
            repo_path("campaigns/scenes/paper-target.toml").display().to_string()
        ),
    )
    .unwrap();
    let out = dir.join("out");
    let run = heterosph().args(["submit", "--out"]).arg(&out).arg(&path).output().unwrap();
    assert_eq!(run.status.code(), Some(0), "{}", String::from_utf8_lossy(&run.stderr));
    // The progress lines name the point too.
    let log = String::from_utf8_lossy(&run.stderr);
    assert!(log.contains("(homogeneous, projectile.speed_m_s=300.0, replicate 0)"), "{log}");
    let made = heterosph().arg("report").arg(&out).output().unwrap();
    assert_eq!(made.status.code(), Some(0), "{}", String::from_utf8_lossy(&made.stderr));
    let md = std::fs::read_to_string(out.join("report/report.md")).unwrap();
    for speed in ["300-0", "700-0"] {
        let file = format!("damage_homogeneous--projectile-speed-m-s-{speed}.png");
        assert!(out.join("report").join(&file).exists() && md.contains(&format!("]({file})")), "{file}: {md}");
    }
    assert!(!out.join("report/damage_homogeneous.png").exists(), "one picture for both speeds");
    assert!(md.contains("| homogeneous | projectile.speed_m_s=300.0 | 0 |"), "the job table's point: {md}");
    std::fs::remove_dir_all(&dir).unwrap();
}
