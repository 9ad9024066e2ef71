//! The one check of an output path, made before any work: a command that would fail
//! to write its file at the end fails at the start instead, and leaves nothing behind.
//! A target is fine when it names a file (not `.`, `..`, `/` or a path ending in a
//! separator), is not an existing directory or special file, and the nearest existing
//! ancestor of its parent is a directory (missing parents are created when the file is
//! written).

use crate::error::{Error, Result};
use std::path::{Component, Path};

/// Why a path cannot be written as an output file.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum TargetProblem {
    /// `.`, `..`, `/`, `dir/..` or a path ending in a separator.
    #[error("does not name a file: give a file name, e.g. results/map.parquet")]
    NoFileName,
    /// An existing directory.
    #[error("is a directory: give the path of a file to write (e.g. inside it)")]
    Directory,
    /// An existing file that is not a regular file (a device, a socket, a pipe).
    #[error("exists and is not a regular file: give the path of a file to write")]
    NotARegularFile,
    /// An ancestor that should be a directory is a file.
    #[error("cannot be created: {ancestor} is not a directory")]
    AncestorNotADirectory {
        /// The ancestor that is a file.
        ancestor: String,
    },
}

/// Checks that `target` can be written as an output file (see the module doc); creates
/// nothing.
pub fn check(target: &Path) -> Result<()> {
    let bad = |problem| {
        Err(Error::Target {
            path: target.to_path_buf(),
            problem,
        })
    };
    let text = target.as_os_str().to_string_lossy();
    let last = target.components().next_back();
    let names_file = matches!(last, Some(Component::Normal(_)))
        && !text.ends_with(std::path::MAIN_SEPARATOR)
        && !text.ends_with('/')
        && !text.ends_with("/.");
    if !names_file {
        return bad(TargetProblem::NoFileName);
    }
    match std::fs::metadata(target) {
        Ok(m) if m.is_dir() => return bad(TargetProblem::Directory),
        Ok(m) if !m.is_file() => return bad(TargetProblem::NotARegularFile),
        _ => {}
    }
    let mut dir = target.parent();
    while let Some(d) = dir.filter(|d| !d.as_os_str().is_empty()) {
        match std::fs::metadata(d) {
            Ok(m) if m.is_dir() => return Ok(()),
            Ok(_) => {
                return bad(TargetProblem::AncestorNotADirectory {
                    ancestor: d.display().to_string(),
                })
            }
            Err(_) => dir = d.parent(),
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn problem(p: &Path) -> Option<TargetProblem> {
        match check(p) {
            Ok(()) => None,
            Err(Error::Target { problem, .. }) => Some(problem),
            Err(e) => panic!("{e}"),
        }
    }

    #[test]
    fn only_paths_of_writable_files_pass() {
        let dir = std::env::temp_dir().join(format!("drillsweep-target-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("sub.parquet")).unwrap();
        std::fs::write(dir.join("file"), b"x").unwrap();
        for p in [".", "..", "/", "a/..", "a/", "a/."] {
            assert_eq!(
                problem(Path::new(p)),
                Some(TargetProblem::NoFileName),
                "{p}"
            );
        }
        assert_eq!(
            problem(&dir.join("sub.parquet")),
            Some(TargetProblem::Directory)
        );
        assert!(matches!(
            problem(&dir.join("file/x.parquet")),
            Some(TargetProblem::AncestorNotADirectory { .. })
        ));
        assert!(matches!(
            problem(&dir.join("file/deeper/x.parquet")),
            Some(TargetProblem::AncestorNotADirectory { .. })
        ));
        assert_eq!(
            problem(Path::new("/dev/null")),
            Some(TargetProblem::NotARegularFile)
        );
        // A new file, an existing file, a file in missing directories.
        for ok in [
            "new.parquet",
            "file",
            "f/g/t.parquet",
            "sub.parquet/x.parquet",
        ] {
            assert_eq!(problem(&dir.join(ok)), None, "{ok}");
        }
        assert_eq!(problem(Path::new("plain.parquet")), None);
        assert!(!dir.join("f").exists(), "the check creates nothing");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
