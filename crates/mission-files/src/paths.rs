//! The one rule for file names written in mission files (documented in the README, "Paths").
//!
//! * A **relative name written in a file** (`behaviors =`, `nets =`, `rescue_bhv =`,
//!   `swim_file =`, a `.bhv` file's `csv_directory`, a training config's `scenario:`) is
//!   relative to the **folder of the file that names it**. For a `.bhv` file read for a
//!   mission (the helm's `behaviors =`, a scenario's templates), that is the mission file's
//!   folder, where pAntler starts the apps.
//! * A **relative name given on the command line** (`--nets DIR`, a scenario file, `--out`)
//!   is relative to the **working directory**.
//! * A name is resolved **once**: the result is absolute (lexically, without touching the
//!   file system), so handing it on (e.g. as the `NET_FILE` macro of a template) never
//!   resolves it a second time.

use std::path::{Path, PathBuf};

/// `name` as written in a file whose folder is `base` (`None` or empty: the working
/// directory), resolved to an absolute path. An absolute `name` is kept as it is.
pub fn resolve_in(base: Option<&Path>, name: &Path) -> PathBuf {
    let joined = match base.filter(|b| !b.as_os_str().is_empty()) {
        Some(b) if name.is_relative() => b.join(name),
        _ => name.to_path_buf(),
    };
    absolute(&joined)
}

/// `name` as given on the command line: relative to the working directory, made absolute.
pub fn resolve_arg(name: &Path) -> PathBuf {
    absolute(name)
}

/// The folder of `file`, absolute (the working directory for a bare file name).
pub fn folder_of(file: &Path) -> PathBuf {
    match file.parent().filter(|p| !p.as_os_str().is_empty()) {
        Some(d) => absolute(d),
        None => std::env::current_dir().unwrap_or_default(),
    }
}

fn absolute(p: &Path) -> PathBuf {
    // Only fails for an empty path or without a working directory; keep the name then.
    std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_names_resolve_against_the_naming_files_folder_once() {
        let cwd = std::env::current_dir().expect("cwd");
        let a = resolve_in(Some(Path::new("missions")), Path::new("nets/team4"));
        assert_eq!(a, cwd.join("missions/nets/team4"));
        // Resolving the result again (as a template macro would) changes nothing.
        assert_eq!(resolve_in(Some(Path::new("missions")), &a), a);
        assert_eq!(resolve_in(None, Path::new("x.bhv")), cwd.join("x.bhv"));
        assert_eq!(resolve_in(Some(Path::new("")), Path::new("x.bhv")), cwd.join("x.bhv"));
        assert_eq!(resolve_arg(Path::new("/abs/dir")), PathBuf::from("/abs/dir"));
        assert_eq!(folder_of(Path::new("m.moos")), cwd);
        assert_eq!(folder_of(Path::new("d/m.moos")), cwd.join("d"));
    }
}
