//! ParaView output: frames written by `simulate --vtk-every` and by campaign jobs read back as XML,
//! their binary arrays decoded and checked against the run's own result; the projectile mesh is a
//! closed surface of the projectile's volume; the stress measures on known states.

use crate::support::{heterosph, repo_path, temp_dir};
use base64::Engine;
use heterosph::export::vtk;
use heterosph::solver::tensor::Mat3;
use heterosph::solver::{Nose, ProjectileShape};
use quick_xml::events::Event;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The paper target on the 10 mm lattice (45 x 45 x 5 particles) for `end_time_s`: about 20 steps
/// a microsecond of a second of wall time.
fn coarse_target(dir: &Path, end_time_s: f64) -> PathBuf {
    let text = std::fs::read_to_string(repo_path("campaigns/scenes/paper-target.toml"))
        .unwrap()
        .replace("spacing_m = 0.005", "spacing_m = 0.01")
        .replace("end_time_s = 300e-6", &format!("end_time_s = {end_time_s:e}"));
    let path = dir.join("coarse-target.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// An element of a VTK file: its attributes and, for a DataArray, its text.
#[derive(Debug)]
struct Element {
    name: String,
    attributes: BTreeMap<String, String>,
    text: String,
}

/// Every element of an XML file, in document order (the XML must parse).
fn elements(path: &Path) -> Vec<Element> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut reader = quick_xml::Reader::from_str(&text);
    let mut out: Vec<Element> = Vec::new();
    let mut open: Option<usize> = None;
    loop {
        match reader.read_event().unwrap_or_else(|e| panic!("{}: {e}", path.display())) {
            Event::Start(e) | Event::Empty(e) => {
                let attributes = e
                    .attributes()
                    .map(|a| {
                        let a = a.unwrap();
                        (String::from_utf8(a.key.as_ref().to_vec()).unwrap(), a.unescape_value().unwrap().into_owned())
                    })
                    .collect();
                out.push(Element {
                    name: String::from_utf8(e.name().as_ref().to_vec()).unwrap(),
                    attributes,
                    text: String::new(),
                });
                open = Some(out.len() - 1);
            }
            Event::Text(t) => {
                if let Some(k) = open {
                    out[k].text += t.decode().unwrap().trim();
                }
            }
            Event::End(_) => open = None,
            Event::Eof => break,
            _ => {}
        }
    }
    out
}

/// A binary DataArray's values: the UInt64 byte count must match the data that follows.
fn decode(e: &Element) -> Vec<f64> {
    assert_eq!(e.attributes["format"], "binary", "{:?}", e.attributes);
    let bytes = base64::engine::general_purpose::STANDARD.decode(&e.text).unwrap();
    let count = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
    assert_eq!(count, bytes.len() - 8, "{}: header byte count", e.attributes["Name"]);
    let data = &bytes[8..];
    match e.attributes["type"].as_str() {
        "Float32" => data.chunks_exact(4).map(|c| f32::from_le_bytes(c.try_into().unwrap()) as f64).collect(),
        "Int32" => data.chunks_exact(4).map(|c| i32::from_le_bytes(c.try_into().unwrap()) as f64).collect(),
        other => panic!("unexpected type {other}"),
    }
}

/// A `.vtp` read back: points, arrays by name, cell counts and the TimeValue.
struct PolyData {
    points: usize,
    verts: usize,
    polys: usize,
    time_s: f64,
    arrays: BTreeMap<String, (usize, Vec<f64>)>,
}

fn read_vtp(path: &Path) -> PolyData {
    let all = elements(path);
    assert_eq!(all[0].name, "VTKFile");
    assert_eq!(all[0].attributes["type"], "PolyData");
    assert_eq!(all[0].attributes["header_type"], "UInt64");
    let piece = all.iter().find(|e| e.name == "Piece").unwrap();
    let count = |k: &str| piece.attributes[k].parse::<usize>().unwrap();
    let time = all.iter().find(|e| e.attributes.get("Name").is_some_and(|n| n == "TimeValue")).unwrap();
    let mut arrays = BTreeMap::new();
    for e in all.iter().filter(|e| e.name == "DataArray" && e.attributes["format"] == "binary") {
        let components = e.attributes.get("NumberOfComponents").map_or(1, |c| c.parse().unwrap());
        arrays.insert(e.attributes["Name"].clone(), (components, decode(e)));
    }
    PolyData {
        points: count("NumberOfPoints"),
        verts: count("NumberOfVerts"),
        polys: count("NumberOfPolys"),
        time_s: time.text.parse().unwrap(),
        arrays,
    }
}

/// A `.pvd` read back: (time, file) per dataset.
fn read_pvd(path: &Path) -> Vec<(f64, String)> {
    let all = elements(path);
    assert_eq!(all[0].attributes["type"], "Collection");
    all.iter()
        .filter(|e| e.name == "DataSet")
        .map(|e| (e.attributes["timestep"].parse().unwrap(), e.attributes["file"].clone()))
        .collect()
}

#[test]
fn simulate_frames_read_back_with_the_runs_times_and_final_damage() {
    let dir = temp_dir("vtk-simulate");
    let scene = coarse_target(&dir, 2e-5);
    let out = dir.join("out");
    let run = heterosph()
        .args(["simulate", "--threads", "2", "--vtk-every", "10", "--out"])
        .arg(&out)
        .arg(&scene)
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(0), "{}", String::from_utf8_lossy(&run.stderr));
    let result: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("result.json")).unwrap()).unwrap();
    let steps = result["summary"]["steps"].as_u64().unwrap();
    let n = result["summary"]["discretisation"]["particles"].as_u64().unwrap() as usize;
    assert_eq!(n, 45 * 45 * 5);
    let vtk_dir = out.join("vtk");
    let frames = read_pvd(&vtk_dir.join("particles.pvd"));
    // Step 0, every 10th step, and the last.
    let expected: Vec<u64> = (0..=steps).filter(|s| s % 10 == 0 || *s == steps).collect();
    assert_eq!(frames.len(), expected.len(), "{frames:?}");
    assert_eq!(frames[0].0, 0.0);
    // The last frame's time is the run's end time, exactly ({:e} writes the shortest exact form).
    assert_eq!(frames.last().unwrap().0, result["summary"]["simulated_time_s"].as_f64().unwrap());
    assert!(frames.windows(2).all(|w| w[1].0 > w[0].0), "times must increase: {frames:?}");
    // Times of intermediate frames agree with the history rows of those steps, where there are any.
    let history: Vec<(u64, f64)> = result["summary"]["history"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| (s["step"].as_u64().unwrap(), s["time_s"].as_f64().unwrap()))
        .collect();
    let mut matched = 0;
    for ((time, _), step) in frames.iter().zip(&expected) {
        if let Some((_, t)) = history.iter().find(|(s, _)| s == step) {
            assert_eq!(time, t, "step {step}");
            matched += 1;
        }
    }
    assert!(matched >= 2, "frames and history share at least the first and last step");
    for ((time, file), step) in frames.iter().zip(&expected) {
        assert_eq!(*file, format!("particles_{step:08}.vtp"));
        let frame = read_vtp(&vtk_dir.join(file));
        assert_eq!((frame.points, frame.verts, frame.polys), (n, n, 0), "{file}");
        assert_eq!(frame.time_s, *time, "{file}: TimeValue");
        for (name, components) in [
            ("Points", 3),
            ("velocity_m_s", 3),
            ("displacement_m", 3),
            ("damage_1", 1),
            ("mass_kg", 1),
            ("mass_factor_1", 1),
            ("pressure_pa", 1),
            ("von_mises_stress_pa", 1),
            ("active_1", 1),
            ("comminuted_1", 1),
            ("connectivity", 1),
            ("offsets", 1),
        ] {
            let (c, values) = &frame.arrays[name];
            assert_eq!((*c, values.len()), (components, components * n), "{file}: {name}");
        }
        assert_eq!(frame.arrays["connectivity"].1, (0..n).map(|i| i as f64).collect::<Vec<_>>());
        assert_eq!(frame.arrays["offsets"].1, (1..=n).map(|i| i as f64).collect::<Vec<_>>());
        // A homogeneous target: every mass factor is 1.
        assert!(frame.arrays["mass_factor_1"].1.iter().all(|&f| (f - 1.0).abs() < 1e-6));
    }
    // The frames are the run's own states: the last frame's damage is the run's final
    // damage field (to f32 rounding), and the first frame has none.
    let first = read_vtp(&vtk_dir.join(&frames[0].1));
    assert!(first.arrays["damage_1"].1.iter().all(|&d| d == 0.0));
    assert!(first.arrays["displacement_m"].1.iter().all(|&u| u == 0.0));
    let last = read_vtp(&vtk_dir.join(&frames.last().unwrap().1));
    let damage: Vec<f64> =
        result["metrics"]["damage_field"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    assert!(damage.iter().any(|&d| d > 0.5), "the projectile has damaged the block by 20 us");
    for (i, (a, b)) in last.arrays["damage_1"].1.iter().zip(&damage).enumerate() {
        assert!((a - b).abs() <= 1e-7, "particle {i}: frame {a} vs result {b}");
    }
    // The projectile: one mesh per frame, at the tip of the history's last sample.
    let bodies = read_pvd(&vtk_dir.join("projectile.pvd"));
    assert_eq!(bodies.iter().map(|b| b.0).collect::<Vec<_>>(), frames.iter().map(|f| f.0).collect::<Vec<_>>());
    let body = read_vtp(&vtk_dir.join(&bodies.last().unwrap().1));
    let rings = vtk::NOSE_RINGS + 1;
    assert_eq!(body.points, 2 + rings * vtk::PROJECTILE_SEGMENTS);
    assert_eq!(body.polys, 2 * vtk::PROJECTILE_SEGMENTS * rings);
    assert_eq!(body.arrays["connectivity"].1.len(), 3 * body.polys);
    assert_eq!(body.arrays["velocity_m_s"].1.len(), 3 * body.points);
    let tip = &result["summary"]["history"].as_array().unwrap().last().unwrap()["projectile"]["tip_m"];
    let points = &body.arrays["Points"].1;
    for a in 0..3 {
        assert!((points[a] - tip[a].as_f64().unwrap()).abs() < 1e-6, "tip component {a}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn vtk_every_zero_is_refused_with_the_flag_named() {
    let out = heterosph()
        .args(["simulate", "--vtk-every", "0"])
        .arg(repo_path("campaigns/scenes/confined-wave.toml"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("'0' for '--vtk-every <N>': must be at least 1"), "{stderr}");
}

#[test]
fn campaign_frames_go_to_the_named_jobs_only_and_keep_the_job_ids() {
    use heterosph::campaign::{Campaign, plan};
    let dir = temp_dir("vtk-campaign");
    let scene = coarse_target(&dir, 1e-5);
    let base = format!(
        "name = \"frames\"\nmaster_seed = 3\nreplicates = 2\nscene = {:?}\n[set]\n\"heterogeneity.distribution\" = \"uniform\"\n\
         \"heterogeneity.amplitude\" = 0.2\n[grid]\nfield = [\"random\"]\n",
        scene.file_name().unwrap().to_str().unwrap()
    );
    let path = dir.join("frames.toml");
    std::fs::write(&path, &base).unwrap();
    let without = plan::expand(&Campaign::load(&path).unwrap()).unwrap();
    let with_frames = format!("{base}[output]\nvtk_every = 1000\nvtk_jobs = 1\n");
    std::fs::write(&path, &with_frames).unwrap();
    let with = plan::expand(&Campaign::load(&path).unwrap()).unwrap();
    // Output settings are not physics: the same jobs, the same plan.
    assert_eq!(without.hash, with.hash);
    assert_eq!(
        without.jobs.iter().map(|j| &j.id).collect::<Vec<_>>(),
        with.jobs.iter().map(|j| &j.id).collect::<Vec<_>>()
    );
    let out = dir.join("out");
    let run = heterosph().args(["submit", "--out"]).arg(&out).arg(&path).output().unwrap();
    assert_eq!(run.status.code(), Some(0), "{}", String::from_utf8_lossy(&run.stderr));
    let (first, second) = (out.join("jobs").join(&with.jobs[0].id), out.join("jobs").join(&with.jobs[1].id));
    assert!(second.join("result.json").is_file() && !second.join("vtk").exists(), "only the first job writes frames");
    let frames = read_pvd(&first.join("vtk/particles.pvd"));
    // Fewer than 1000 steps: the first and the last.
    assert_eq!(frames.len(), 2);
    let frame = read_vtp(&first.join("vtk").join(&frames[1].1));
    assert_eq!(frame.points, 45 * 45 * 5);
    // A random field of amplitude 0.2: uniform factors on [0.8, 1.2], renormalised to keep the total
    // mass (mean factor 1; the renormalisation moves the bounds by the sample mean's ~0.1 %).
    let factors = &frame.arrays["mass_factor_1"].1;
    let mean = factors.iter().sum::<f64>() / factors.len() as f64;
    assert!((mean - 1.0).abs() < 1e-5, "mean mass factor {mean}");
    assert!(factors.iter().all(|f| (0.79..=1.21).contains(f)));
    assert!(factors.iter().any(|&f| f < 0.85) && factors.iter().any(|&f| f > 1.15));
    // Naming an id the plan does not have is refused before anything runs, with the key named.
    std::fs::write(&path, format!("{base}[output]\nvtk_every = 5\nvtk_jobs = [\"0123456789abcdef\"]\n")).unwrap();
    let refused = heterosph().args(["submit", "--out"]).arg(dir.join("other")).arg(&path).output().unwrap();
    assert_eq!(refused.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&refused.stderr);
    assert!(stderr.contains("[output] vtk_jobs: \"0123456789abcdef\" is not a job id"), "{stderr}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Every directed edge of a closed, consistently oriented mesh appears exactly once, and its
/// reverse once; the enclosed volume (divergence theorem) is the solid's.
#[test]
fn projectile_mesh_is_a_closed_surface_of_the_projectiles_volume() {
    for nose in [Nose::Flat, Nose::Ogive { crh: 0.5 }, Nose::Ogive { crh: 3.0 }] {
        let shape = ProjectileShape { nose, radius: 0.0127, length: 0.1437 };
        let axis = [0.6, 0.0, -0.8];
        let (points, triangles) = vtk::projectile_mesh(&shape, [0.1, 0.2, 0.3], axis);
        let mut edges = std::collections::BTreeMap::new();
        for t in &triangles {
            for k in 0..3 {
                *edges.entry((t[k], t[(k + 1) % 3])).or_insert(0) += 1;
            }
        }
        for (&(a, b), &count) in &edges {
            assert_eq!(count, 1, "{nose:?}: edge {a}-{b} repeated");
            assert_eq!(edges.get(&(b, a)), Some(&1), "{nose:?}: edge {a}-{b} has no twin: the mesh is open");
        }
        let volume: f64 = triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|k| points[k as usize]);
                let cross = [b[1] * c[2] - b[2] * c[1], b[2] * c[0] - b[0] * c[2], b[0] * c[1] - b[1] * c[0]];
                (a[0] * cross[0] + a[1] * cross[1] + a[2] * cross[2]) / 6.0
            })
            .sum();
        // Outward orientation gives a positive volume; 32 segments inscribe the circle with an area
        // ratio sin(2 pi / 32) 32 / (2 pi) = 0.9936, and 16 nose rings cut the ogive's arc by less.
        let ratio = volume / shape.volume();
        assert!((0.985..=1.0).contains(&ratio), "{nose:?}: mesh volume / solid volume = {ratio}");
    }
}

#[test]
fn pressure_and_von_mises_stress_of_known_states() {
    // Uniaxial tension sigma: p = -sigma / 3, von Mises = sigma.
    let sigma = 3.0e6;
    let uniaxial = Mat3([[sigma, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]);
    assert!((vtk::pressure(&uniaxial) + sigma / 3.0).abs() < 1e-9);
    assert!((vtk::von_mises(&uniaxial) - sigma).abs() < 1e-9);
    // Pure shear tau: no pressure, von Mises = sqrt(3) tau.
    let tau = 2.0e6;
    let shear = Mat3([[0.0, tau, 0.0], [tau, 0.0, 0.0], [0.0, 0.0, 0.0]]);
    assert_eq!(vtk::pressure(&shear), 0.0);
    assert!((vtk::von_mises(&shear) - 3f64.sqrt() * tau).abs() < 1e-6);
    // Hydrostatic compression: pressure positive, no equivalent stress.
    let hydrostatic = Mat3::diagonal(-5.0e6);
    assert!((vtk::pressure(&hydrostatic) - 5.0e6).abs() < 1e-9);
    assert!(vtk::von_mises(&hydrostatic).abs() < 1e-9);
}

/// ParaView itself (Debian's `paraview` + `python3-paraview`, headless `pvbatch`) opens the `.pvd`
/// collections and sees every frame, time and array.
#[test]
fn paraview_opens_the_collections() {
    if Command::new("pvbatch").arg("--version").output().is_err() {
        // Where .ci/run installs ParaView it sets HETEROSPH_REQUIRE_PVBATCH, and there it must run.
        assert!(std::env::var("HETEROSPH_REQUIRE_PVBATCH").is_err(), "pvbatch is missing but required");
        eprintln!(
            "pvbatch is not installed: the ParaView check is skipped \
             (apt-get install --no-install-recommends paraview python3-paraview)"
        );
        return;
    }
    let dir = temp_dir("vtk-paraview");
    let scene = coarse_target(&dir, 1e-5);
    let out = dir.join("out");
    let run = heterosph().args(["simulate", "--vtk-every", "5", "--out"]).arg(&out).arg(&scene).output().unwrap();
    assert_eq!(run.status.code(), Some(0), "{}", String::from_utf8_lossy(&run.stderr));
    let expected = read_pvd(&out.join("vtk/particles.pvd"));
    let script = dir.join("check.py");
    std::fs::write(
        &script,
        "import sys\nfrom paraview.simple import PVDReader, UpdatePipeline, servermanager\n\
         for name in ['particles', 'projectile']:\n\
         \x20   r = PVDReader(FileName=sys.argv[1] + '/' + name + '.pvd')\n\
         \x20   times = list(r.TimestepValues)\n\
         \x20   UpdatePipeline(time=times[-1], proxy=r)\n\
         \x20   d = servermanager.Fetch(r)\n\
         \x20   pd = d.GetPointData()\n\
         \x20   names = sorted(pd.GetArrayName(k) for k in range(pd.GetNumberOfArrays()))\n\
         \x20   print(name, len(times), repr(times[-1]), d.GetNumberOfPoints(), d.GetNumberOfCells(), ','.join(names))\n",
    )
    .unwrap();
    let check = Command::new("pvbatch").arg(&script).arg(out.join("vtk")).output().unwrap();
    let stdout = String::from_utf8_lossy(&check.stdout);
    assert!(check.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&check.stderr));
    let n = 45 * 45 * 5;
    let mesh = 2 + (vtk::NOSE_RINGS + 1) * vtk::PROJECTILE_SEGMENTS;
    let triangles = 2 * vtk::PROJECTILE_SEGMENTS * (vtk::NOSE_RINGS + 1);
    let particle_arrays = "active_1,comminuted_1,damage_1,displacement_m,mass_factor_1,mass_kg,pressure_pa,velocity_m_s,von_mises_stress_pa";
    for (name, points, cells, arrays) in
        [("particles", n, n, particle_arrays), ("projectile", mesh, triangles, "contact_force_n,velocity_m_s")]
    {
        let line = stdout.lines().find(|l| l.starts_with(name)).unwrap_or_else(|| panic!("no {name} line:\n{stdout}"));
        let f: Vec<&str> = line.split_whitespace().collect();
        // Frames, last time (parsed: Python and Rust spell floats differently), points, cells, arrays.
        assert_eq!(f[1].parse::<usize>().unwrap(), expected.len(), "{line}");
        assert_eq!(f[2].parse::<f64>().unwrap(), expected.last().unwrap().0, "{line}");
        assert_eq!((f[3].parse::<usize>().unwrap(), f[4].parse::<usize>().unwrap()), (points, cells), "{line}");
        assert_eq!(f[5], arrays, "{line}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
