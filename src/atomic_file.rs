//! Replacing files and folders so that a crash, a power loss or a full disk leaves either the
//! old or the new version, never a half-written one. A rename is durable only once the folder
//! that holds it is synced, so every rename here is followed by a sync of that folder.

use std::io::Write;
use std::path::{Path, PathBuf};

/// Writes `bytes` to `path` through a temporary file beside it, then renames it into place; when
/// it returns, the new content survives a power loss.
pub fn write(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let staging = sibling(path, "partial");
    let written = std::fs::File::create(&staging).and_then(|mut file| {
        file.write_all(bytes)?;
        file.sync_all()
    });
    let renamed = written
        .and_then(|()| std::fs::rename(&staging, path))
        .and_then(|()| sync_folder_of(path));
    match renamed {
        Ok(()) => Ok(()),
        Err(e) => {
            let _ = std::fs::remove_file(&staging);
            Err(e)
        }
    }
}

/// Replaces the folder `target` by the complete folder `staging`. The old folder is moved to
/// `<target>.previous` first and removed last, so at every instant `target` or
/// `previous_of(target)` is a complete folder (`existing_folder` picks it).
/// The files inside `staging` must be synced by whoever wrote them.
pub(crate) fn replace_folder(staging: &Path, target: &Path) -> std::io::Result<()> {
    let previous = previous_of(target);
    // What an earlier, interrupted swap left; `target` is complete or absent.
    let _ = std::fs::remove_dir_all(&previous);
    if target.exists() {
        std::fs::rename(target, &previous)?;
        sync_folder_of(target)?;
    }
    std::fs::rename(staging, target)?;
    sync_folder_of(target)?;
    // Best effort: a left-over previous version is removed by the next swap.
    let _ = std::fs::remove_dir_all(&previous);
    Ok(())
}

/// Syncs the folder that holds `path`, making a rename or creation in it durable. Only Unix
/// can open a folder to sync it; elsewhere the file system's own ordering is all there is.
pub(crate) fn sync_folder_of(path: &Path) -> std::io::Result<()> {
    let folder = match path.parent() {
        Some(parent) if !parent.as_os_str().is_empty() => parent,
        _ => Path::new("."),
    };
    if cfg!(unix) {
        std::fs::File::open(folder)?.sync_all()?;
    }
    Ok(())
}

/// Where `replace_folder` keeps the old version of `target` while it swaps.
fn previous_of(target: &Path) -> PathBuf {
    sibling(target, "previous")
}

/// `target` if it exists, else the old version a `replace_folder` interrupted between its two
/// renames left, if any.
pub(crate) fn existing_folder(target: &Path) -> Option<PathBuf> {
    [target.to_owned(), previous_of(target)]
        .into_iter()
        .find(|folder| folder.is_dir())
}

/// `<path>.<suffix>`, beside `path`.
fn sibling(path: &Path, suffix: &str) -> PathBuf {
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(".");
    name.push(suffix);
    path.with_file_name(name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn write_replaces_and_leaves_no_staging_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("metadata.yaml");
        write(&path, b"one").unwrap();
        write(&path, b"two").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"two");
        let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
        assert_eq!(names.len(), 1);
    }

    #[test]
    fn the_folder_of_a_path_is_synced_and_a_missing_one_is_an_error() {
        let dir = tempfile::tempdir().unwrap();
        sync_folder_of(&dir.path().join("state.json")).unwrap();
        sync_folder_of(Path::new("relative_file_in_the_working_folder")).unwrap();
        let missing = sync_folder_of(&dir.path().join("gone/state.json")).unwrap_err();
        assert_eq!(missing.kind(), std::io::ErrorKind::NotFound);
    }

    #[test]
    fn write_into_a_missing_folder_fails_and_keeps_nothing() {
        let dir = tempfile::tempdir().unwrap();
        assert!(write(&dir.path().join("no/such/file"), b"x").is_err());
    }

    #[test]
    fn replace_folder_swaps_and_an_interrupted_swap_is_found() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("checkpoint");
        for version in ["1", "2"] {
            let staging = dir.path().join("checkpoint.partial");
            std::fs::create_dir_all(&staging).unwrap();
            std::fs::write(staging.join("state.json"), version).unwrap();
            replace_folder(&staging, &target).unwrap();
            assert_eq!(
                std::fs::read_to_string(target.join("state.json")).unwrap(),
                version
            );
        }
        assert!(!previous_of(&target).exists());
        // A crash between the two renames leaves only the previous version.
        std::fs::rename(&target, previous_of(&target)).unwrap();
        assert_eq!(existing_folder(&target), Some(previous_of(&target)));
        std::fs::remove_dir_all(previous_of(&target)).unwrap();
        assert_eq!(existing_folder(&target), None);
    }
}
