//! Scene files: every shipped scene validates, and every bad fixture fails with the message it
//! carries in its first line (`# expect: ...`), naming the file and the key.

use crate::support::repo_path;
use heterosph::scene::Scene;

#[test]
fn shipped_scenes_validate() {
    let dir = repo_path("campaigns/scenes");
    let mut count = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
            count += 1;
        }
    }
    assert!(count > 0, "no scenes in {}", dir.display());
}

#[test]
fn bad_scene_files_give_their_expected_message() {
    let dir = repo_path("tests/fixtures/bad");
    let mut checked = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        let expected = text
            .lines()
            .next()
            .and_then(|l| l.strip_prefix("# expect: "))
            .unwrap_or_else(|| panic!("{}: first line must be '# expect: <message>'", path.display()));
        let message = match Scene::load(&path) {
            Ok(_) => panic!("{} was accepted", path.display()),
            Err(e) => e.to_string(),
        };
        assert!(message.contains(expected), "{}:\n  got:      {message}\n  expected: {expected}", path.display());
        assert!(message.starts_with(&path.display().to_string()), "the message must name the file: {message}");
        checked += 1;
    }
    assert!(checked >= 8, "only {checked} fixtures");
}
