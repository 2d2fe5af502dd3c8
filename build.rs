//! Records the commit the binary is built from, and whether the tree differed from it, so that every
//! result record and manifest names the code that produced it (not the directory the user stands in).
//! Outside a git checkout (a source tarball) both are "unknown".

use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    out.status.success().then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

fn main() {
    let commit = git(&["rev-parse", "HEAD"]);
    // Tracked files that differ from the commit, untracked files that git does not ignore.
    // --no-optional-locks: status would otherwise refresh and rewrite the index.
    let dirty =
        git(&["--no-optional-locks", "status", "--porcelain", "--untracked-files=normal"]).map(|s| !s.is_empty());
    println!("cargo:rustc-env=HETEROSPH_BUILD_COMMIT={}", commit.as_deref().unwrap_or("unknown"));
    println!("cargo:rustc-env=HETEROSPH_BUILD_DIRTY={}", dirty.map_or("unknown", |d| if d { "true" } else { "false" }));
    // Rebuilt when the sources change (they make the tree dirty) or the checkout moves to another
    // commit (HEAD, the branch refs). Not on the index, which any `git status` may rewrite.
    for path in ["src", "tests", "Cargo.toml", "Cargo.lock", "build.rs"] {
        println!("cargo:rerun-if-changed={path}");
    }
    // A worktree has a HEAD of its own; the refs live in the common directory. A path that does not
    // exist would count as changed on every build.
    for (flag, names) in [("--git-dir", &["HEAD"][..]), ("--git-common-dir", &["refs", "packed-refs"][..])] {
        if let Some(dir) = git(&["rev-parse", flag]) {
            for path in names.iter().map(|name| std::path::Path::new(&dir).join(name)).filter(|p| p.exists()) {
                println!("cargo:rerun-if-changed={}", path.display());
            }
        }
    }
}
